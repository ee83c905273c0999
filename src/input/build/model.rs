//! `[model]`: the controller's model of the arm — the plant's numbers, under a model file
//! (`model.file`, as `ddarm identify` writes one), under the section's own link values, then
//! the mismatch scale factors.

use crate::input::check::checked_links;
use crate::input::{World, WorldError};
use crate::params::{Knobs, PlantParams};
use controllers::{ArmModel, LinkParams};

pub fn model(world: &World, knobs: &Knobs, plant: &PlantParams) -> Result<ArmModel, WorldError> {
    let s = &world.spec;
    let model = if knobs.perfect_model {
        None
    } else {
        s.model.as_ref()
    };
    let (m2, m3) = match model {
        None => (plant.link2, plant.link3),
        Some(m) => {
            for (k, v) in [
                ("model.inertia_scale", m.inertia_scale),
                ("model.friction_scale", m.friction_scale),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(world.invalid(k, format!("must be finite and > 0 (got {v})")));
                }
            }
            let file = world.model_file()?.unwrap_or_default();
            for (key, link) in [
                ("model.link2.static_coulomb_nm", &m.link2),
                ("model.link3.static_coulomb_nm", &m.link3),
                ("model.file: link2.static_coulomb_nm", &file.link2),
                ("model.file: link3.static_coulomb_nm", &file.link3),
            ] {
                if link.static_coulomb_nm.is_some() {
                    return Err(world.invalid(key, "stiction is the plant's: the controller's model knows only the sliding coulomb_nm (give it as plant.linkN.static_coulomb_nm)"));
                }
            }
            let a = scale_model(
                m.link2.over(&file.link2.over(&plant.link2)),
                m.inertia_scale,
                m.friction_scale,
            );
            let b = plant.link3.map(|l| {
                scale_model(
                    m.link3.over(&file.link3.over(&l)),
                    m.inertia_scale,
                    m.friction_scale,
                )
            });
            (a, b)
        }
    };
    let (m2, m3) = checked_links(world, "model", m2, m3, knobs.no_coulomb)?;
    let band = s.estimator.coulomb_band_rad_s;
    if !(band.is_finite() && band >= 0.0) {
        return Err(world.invalid(
            "estimator.coulomb_band_rad_s",
            format!("must be finite and ≥ 0 (got {band})"),
        ));
    }
    Ok(ArmModel {
        link2: m2,
        link3: m3,
        gravity_m_s2: plant.gravity_m_s2,
        coulomb_band_rad_s: band,
    })
}

/// The controller's model of link 1 on the 3-DOF arm: the plant's numbers under the model
/// file's and `[model.link1]`, scaled like the others (None on the 2-DOF arm).
pub fn model_link1(
    world: &World,
    knobs: &Knobs,
    plant: &PlantParams,
) -> Result<Option<LinkParams>, WorldError> {
    let Some(truth) = plant.link1 else {
        return Ok(None);
    };
    let model = if knobs.perfect_model {
        None
    } else {
        world.spec.model.as_ref()
    };
    let l1 = match model {
        None => truth,
        Some(m) => {
            let file = world.model_file()?.unwrap_or_default();
            if m.link1.static_coulomb_nm.is_some() || file.link1.static_coulomb_nm.is_some() {
                return Err(world.invalid("model.link1.static_coulomb_nm", "stiction is the plant's: the controller's model knows only the sliding coulomb_nm"));
            }
            scale_model(
                m.link1.over(&file.link1.over(&truth)),
                m.inertia_scale,
                m.friction_scale,
            )
        }
    };
    let mut l1 = l1;
    if knobs.no_coulomb {
        l1.coulomb_nm = 0.0;
    }
    crate::input::check::check_link(world, "model.link1", &l1)?;
    Ok(Some(l1))
}

fn scale_model(l: LinkParams, inertia: f64, friction: f64) -> LinkParams {
    LinkParams {
        inertia_kgm2: l.inertia_kgm2 * inertia,
        viscous_nms_rad: l.viscous_nms_rad * friction,
        coulomb_nm: l.coulomb_nm * friction,
        ..l
    }
}

/// A URDF arm's model: the plant's chain (the same file) under `[model]` — `mass_scale` on every
/// link's mass and inertia tensor, `inertia_scale` on the tensors, `friction_scale` and
/// `[model.joints]` on the friction — with the estimator's Coulomb band. The plant's own chain
/// with no `[model]` section (a perfect model, labelled as such).
pub fn model_chain(
    world: &World,
    knobs: &Knobs,
    plant: &controllers::chain::SerialChain,
    coulomb_band_rad_s: f64,
) -> Result<controllers::chain::SerialChain, WorldError> {
    let mut chain = plant.clone();
    chain.coulomb_band_rad_s = coulomb_band_rad_s;
    let model = if knobs.perfect_model {
        None
    } else {
        world.spec.model.as_ref()
    };
    let Some(m) = model else {
        return Ok(chain);
    };
    if m.file.is_some() {
        return Err(world.invalid(
            "model.file",
            "a URDF arm's model is its file's chain under [model]'s scales (identified model files are the paper's arms'): remove it",
        ));
    }
    let mass = crate::input::check::check_pos(world, "model.mass_scale", m.mass_scale)?;
    let inertia = crate::input::check::check_pos(world, "model.inertia_scale", m.inertia_scale)?;
    let friction =
        crate::input::check::check_nonneg(world, "model.friction_scale", m.friction_scale)?;
    super::plant::apply_joints(world, "model.joints", &m.joints, &mut chain)?;
    for j in &mut chain.joints {
        j.mass_kg *= mass;
        j.inertia_com_kgm2 *= mass * inertia;
        j.viscous_nms_rad *= friction;
        j.coulomb_nm *= friction;
    }
    if knobs.no_coulomb {
        for j in &mut chain.joints {
            j.coulomb_nm = 0.0;
        }
    }
    Ok(chain)
}
