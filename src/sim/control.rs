//! The controller the schedule calls at its seam: the 2-DOF [`Controller`], or — with
//! `controller.generic` — the N-joint [`ChainController`] running the same chain on the
//! serial-chain model of the same arm (relative coordinates inside; the recording keeps the
//! paper's absolute angles either way). Both answer as a [`TickOutput`].

use crate::params::RunConfig;
use controllers::chain_controller::{ChainController, ChainControllerConfig, ChainMeasurements};
use controllers::controller::Measurements;
use controllers::sensor::EncoderSample;
use controllers::task_law::TaskReference;
use controllers::{ArmModel, Controller, ControllerError, JointEstimate, Path, TickOutput};
use nalgebra::Vector2;

/// One of the two controllers.
pub enum ArmControl {
    /// The 2-DOF controller (`controllers::controller`).
    Planar(Box<Controller>),
    /// The chain controller on the 2-DOF arm, with the plan it follows.
    Chain(Box<GenericArm>),
}

/// The chain controller and what the 2-DOF configuration gives it beside its own settings.
pub struct GenericArm {
    /// The controller.
    controller: ChainController<2, 2>,
    /// X0(t), as the 2-DOF controller's configuration gives it.
    path: Path,
    /// Whether Ẍ0 is fed forward.
    feed_forward: bool,
    /// The target and the method the surface path is recovered with, (29)–(31).
    shape: (
        controllers::CartesianTarget,
        controllers::shape::ShapeMethod,
    ),
    /// The controller's model (for the run's end report).
    model: ArmModel,
}

impl ArmControl {
    /// The controller `cfg` asks for.
    pub fn new(cfg: &RunConfig) -> Result<Self, ControllerError> {
        if !cfg.generic_controller {
            return Ok(Self::Planar(Box::new(Controller::new(
                cfg.controller.clone(),
            )?)));
        }
        let c = &cfg.controller;
        let controllers::Law::Cartesian(target) = c.law else {
            return Err(ControllerError::Invalid {
                field: "controller.generic",
                requirement: "the Cartesian law",
                value: 0.0,
            });
        };
        Ok(Self::Chain(Box::new(GenericArm {
            shape: (target, c.shape),
            controller: ChainController::new(ChainControllerConfig::from_planar(c)?)?,
            path: c.path.clone(),
            feed_forward: c.feed_forward,
            model: c.model,
        })))
    }

    /// The controller's model of the arm.
    pub fn model(&self) -> ArmModel {
        match self {
            Self::Planar(c) => c.config().model,
            Self::Chain(g) => {
                // The Coulomb friction as the controller has it now (learnt, if adapting).
                let mut m = g.model;
                let joints = &g.controller.chain().joints;
                m.link2.coulomb_nm = joints[0].coulomb_nm;
                if let (Some(l3), Some(j)) = (m.link3.as_mut(), joints.get(1)) {
                    l3.coulomb_nm = j.coulomb_nm;
                }
                m
            }
        }
    }

    /// One tick at counter-clock value `now_clock`: from the encoder registers `samples`, or
    /// from the plant's true state (absolute angles) when given; a force sensor's reading
    /// (Fy, Fz) as the law's F̂ when given (a labelled bound).
    pub fn tick(
        &mut self,
        now_clock: u64,
        samples: &[EncoderSample],
        true_state: Option<&[JointEstimate]>,
        force_sensor_n: Option<[f64; 2]>,
    ) -> TickOutput {
        match self {
            Self::Planar(c) => match true_state {
                Some(states) => c.tick(now_clock, Measurements::TrueState(states)),
                None => c.tick_sensed(now_clock, Measurements::Encoders(samples), force_sensor_n),
            },
            Self::Chain(g) => {
                let GenericArm {
                    controller,
                    path,
                    feed_forward,
                    shape,
                    ..
                } = g.as_mut();
                let plan = |t_s: f64| {
                    let r = path.at(t_s);
                    TaskReference {
                        x0: r.x0,
                        xd0: r.xd0,
                        xdd0: if *feed_forward {
                            r.xdd0
                        } else {
                            Vector2::zeros()
                        },
                    }
                };
                let rel;
                let measured = match true_state {
                    Some(s) => {
                        rel = [s[0], s[1] - s[0]];
                        ChainMeasurements::TrueState(&rel)
                    }
                    None => ChainMeasurements::Encoders(samples),
                };
                let o = controller.tick_sensed(now_clock, measured, &plan, force_sensor_n);
                let r = o.reference;
                let reference = controllers::Reference {
                    x0: r.x0,
                    xd0: r.xd0,
                    xdd0: r.xdd0,
                };
                let p = controllers::shape::recover(
                    shape.1,
                    &shape.0,
                    &reference,
                    Vector2::from(o.force_est_n),
                    Vector2::from(o.tip_velocity_m_s),
                    Vector2::from(o.tip_acceleration_m_s2),
                );
                let e = o.estimate;
                TickOutput {
                    tau_cmd_nm: o.tau_cmd_nm,
                    clamped: o.clamped,
                    estimate: [e[0], e[1] + e[0]],
                    force_est_n: o.force_est_n,
                    reference,
                    surface_point_m: [p[0], p[1]],
                }
            }
        }
    }
}
