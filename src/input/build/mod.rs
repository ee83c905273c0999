//! From a [`World`] plus command-line [`Knobs`] to a checked [`RunConfig`], one world section
//! per file: every time converted to integer nanoseconds (1 µs, 0.25 ms and 2 ms stay exact),
//! every number range-checked, the controller's model set apart from the plant. The sections
//! are checked in the order below, so a file with several mistakes reports the first.

mod actuation;
mod actuators;
mod environment;
mod initial;
mod law;
mod loads;
mod model;
mod path;
mod plant;
mod rates;

use super::file::{AccelSource, ForceSource, Predict};
use super::{World, WorldError};
use crate::params::{Knobs, Provenance, RunConfig, SpatialControl};
use controllers::kalman::KalmanConfig;
use controllers::ControllerSettings;

impl World {
    /// The controller's belief of the delay from a tick to its torque acting: `[estimator]
    /// output_delay_s`, else what its own `[controller.drive]` implies (never the plant's
    /// `[actuation]`).
    pub fn output_delay_s(&self) -> Result<f64, WorldError> {
        law::output_delay_s(self)
    }

    /// The checked configuration of a run of this world.
    pub fn config(&self, knobs: &Knobs) -> Result<RunConfig, WorldError> {
        let world = self;
        let s = &world.spec;
        let plant = plant::plant(world, knobs)?;
        let model = model::model(world, knobs, &plant)?;
        let r = rates::rates(world, knobs)?;
        let estimator = law::estimator(world)?;
        let law = law::law(world, &plant, &model)?;
        path::check_x0(world)?;
        let env = environment::environment(world)?;
        let piece_s = r.physics_step_ns as f64 * 1e-9 / f64::from(s.rates.contact_pieces.max(1));
        environment::check_soft_contact(world, &env, piece_s)?;
        let plane = path::plane(world, &plant)?;
        let path = path::path(world, &env, &law, &plant, &plane, r.duration_s)?;
        let (q0_abs_rad, q0_axis1_rad, q0_urdf_rad) = match &plant.urdf {
            Some(u) => ([0.0; 2], 0.0, initial::initial_urdf(world, u)?),
            None => {
                let (q, q1) = initial::initial(world, &plant, &path, &plane)?;
                (q, q1, Vec::new())
            }
        };
        let q0_chain: Vec<f64> = if plant.urdf.is_some() {
            q0_urdf_rad.clone()
        } else {
            let [t2, t3] = q0_abs_rad;
            std::iter::once(q0_axis1_rad).chain([t2, t3 - t2]).collect()
        };
        let spatial =
            spatial_control(world, knobs, &plant, &model, plane, &q0_urdf_rad, &q0_chain)?;
        let collision = law::collision(world, plant.joints(), r.control_ns as f64 * 1e-9)?;
        // Ω's torque layer along the path is the planar arm's (analysis::space); the 3-DOF arm
        // is not checked against it.
        if !knobs.allow_saturation && spatial.is_none() {
            actuators::check_actuators(
                world,
                &plant,
                &model,
                &law,
                s.controller.acceleration_term,
                &path,
                q0_abs_rad,
                r.duration_ns,
            )?;
        }
        let external = loads::loads(world, &plant)?;
        let actuation = actuation::actuation(world)?;
        let est = &s.estimator;
        let c = &s.controller;
        let controller = ControllerSettings {
            model,
            law,
            feed_forward: c.feed_forward,
            path,
            shape: est.shape,
            control: controllers::ControlSettings {
                acceleration_term: c.acceleration_term,
                encoder: r.encoder,
                estimator,
                period_s: r.control_ns as f64 * 1e-9,
                force_cutoff_hz: est.force_cutoff_hz,
                coulomb_sign: est.coulomb_sign,
                observer_hz: (est.acceleration == AccelSource::Observer).then_some(est.observer_hz),
                lead_s: est.lead_s,
                kalman: (est.acceleration == AccelSource::Kalman).then_some(KalmanConfig {
                    disturbance_psd: est.kalman_disturbance_psd,
                    accel_psd: est.kalman_accel_psd,
                    edge_sigma_rad: est.kalman_edge_sigma_rad,
                    no_edge: est.kalman_no_edge,
                    rate_relax_s: est.kalman_rate_relax_s,
                }),
                output_delay_s: law::output_delay_s(world)?,
                dac_bits: law::command_dac_bits(world)?,
                mid_hold: est.predict == Predict::MidHold,
                feedback: c.feedback,
                momentum_hz: (est.force == ForceSource::Momentum).then_some(est.momentum_hz),
                force_bandwidth: law::force_bandwidth(world)?,
                fallback: law::fallback(world)?,
                force_window_s: law::force_window(world)?,
                adapt_coulomb: law::adapt_coulomb(world)?,
            },
        };
        Ok(RunConfig {
            name: world.name.clone(),
            description: s.description.clone(),
            plant,
            controller,
            sensing: knobs.sensing.unwrap_or(c.sensing),
            encoder: r.encoder,
            control_ns: r.control_ns,
            physics_step_ns: r.physics_step_ns,
            record_ns: r.record_ns,
            scene_ns: r.scene_ns,
            duration_ns: r.duration_ns,
            solver_substeps: s.rates.solver_substeps as usize,
            contact_pieces: s.rates.contact_pieces as usize,
            q0_abs_rad,
            q0_axis1_rad,
            q0_urdf_rad,
            spatial,
            collision,
            external,
            env,
            actuation,
            provenance: Provenance {
                world_file: world.path.display().to_string(),
                case: world.case.as_ref().map(|c| c.name.clone()),
                overrides: world.overrides.clone(),
                model_file: s.model.as_ref().and_then(|m| m.file.clone()).filter(|f| !f.is_empty()),
                perfect_model: s.model.is_none() || knobs.perfect_model,
                plant_deviation: s.plant.deviation.as_ref().filter(|_| s.arm.kind == crate::input::file::ArmKind::Urdf).map(|d| {
                    format!(
                        "the URDF under [plant.deviation] seed {}: mass ±{} %, centre of mass ±{} mm, principal second moments ±{} %, armature ±{} %, friction ±{} % ({})",
                        d.seed, d.mass_pct, d.com_mm, d.inertia_pct, d.armature_pct, d.friction_pct, d.source
                    )
                }),
            },
        })
    }
}

/// The chain controller's side of a 3-DOF or URDF arm (None on the 2-DOF arm): its model (link
/// 1, or the URDF's chain under `[model]`), its law, the path's plane and a redundant arm's
/// posture.
fn spatial_control(
    world: &World,
    knobs: &Knobs,
    plant: &crate::params::PlantParams,
    model: &controllers::ArmModel,
    plane: crate::params::PathPlane,
    q0_urdf_rad: &[f64],
    q0_chain: &[f64],
) -> Result<Option<SpatialControl>, WorldError> {
    let p = &world.spec.controller.posture;
    if plant.urdf.is_none() && !(p.stiffness_nm_rad.is_empty() && p.damping_nms_rad.is_empty()) {
        return Err(world.invalid(
            "controller.posture",
            "acts in the null space of a redundant arm (a URDF arm with more joints than the task's three axes); the paper's arms have none: delete the section",
        ));
    }
    let (model_chain, posture, model_link1) =
        match (&plant.urdf, model::model_link1(world, knobs, plant)?) {
            (Some(u), _) => {
                let band = model.coulomb_band_rad_s;
                let chain = model::model_chain(world, knobs, u, band)?;
                (
                    Some(std::sync::Arc::new(chain)),
                    law::posture(world, q0_urdf_rad)?,
                    // Not used by a URDF arm's chain (SpatialControl::chain).
                    controllers::LinkParams::paper_link1(),
                )
            }
            (None, Some(link1)) => {
                // An identified chain file (`[[joint]]` tables) is the 3-DOF arm's model over
                // its chain; link tables are the paper's.
                let file = if knobs.perfect_model {
                    None
                } else {
                    world.model_file()?.filter(|f| !f.joint.is_empty())
                };
                let chain = match file {
                    Some(f) => {
                        let mut c =
                            controllers::chain::SerialChain::dd3(model, &link1, plant.rod_radius_m);
                        model::apply_chain_file(world, &f, &mut c)?;
                        Some(std::sync::Arc::new(c))
                    }
                    None => None,
                };
                (chain, None, link1)
            }
            (None, None) => return Ok(None),
        };
    let law = if world.spec.controller.law == crate::input::file::LawKind::Excite {
        let chain = match &model_chain {
            Some(c) => (**c).clone(),
            None => controllers::chain::SerialChain::dd3(model, &model_link1, plant.rod_radius_m),
        };
        let urdf_range = plant.urdf.as_ref().map(|u| u.range_rad.as_slice());
        law::excite_chain(world, &chain, q0_chain, urdf_range)?
    } else if world.spec.controller.law == crate::input::file::LawKind::Motion {
        let chain = match &model_chain {
            Some(c) => (**c).clone(),
            None => controllers::chain::SerialChain::dd3(model, &model_link1, plant.rod_radius_m),
        };
        let urdf_range = plant.urdf.as_ref().map(|u| u.range_rad.as_slice());
        law::motion_chain(world, &chain, q0_chain, urdf_range)?
    } else {
        law::spatial_law(world)?
    };
    Ok(Some(SpatialControl {
        model_chain,
        posture,
        model_link1,
        rod_radius_m: plant.rod_radius_m,
        law,
        plane,
    }))
}
