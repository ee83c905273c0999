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
            if !file.joint.is_empty() && plant.link1.is_none() && plant.urdf.is_none() {
                return Err(world.invalid(
                    "model.file",
                    "is a chain's model file ([[joint]] tables, from `identify` on a 3-DOF or URDF arm); the 2-DOF arm's model takes link tables ([link2], [link3]), as `identify --method least-squares` writes them",
                ));
            }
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

/// A URDF arm's model: the chain as described (the file's numbers under `[plant.joints]`, not
/// the plant's deviations: the controller's prior), under an identified chain file
/// (`model.file`, as `ddarm identify` writes one), under `[model]`'s scales — `mass_scale` on
/// every link's mass and inertia tensor, `inertia_scale` on the tensors, `friction_scale` and
/// `[model.joints]` on the friction — with the estimator's Coulomb band. With no `[model]`
/// section, or `--perfect-model`, the plant's own chain (a perfect model, labelled as such).
pub fn model_chain(
    world: &World,
    knobs: &Knobs,
    arm: &crate::params::UrdfArm,
    coulomb_band_rad_s: f64,
) -> Result<controllers::chain::SerialChain, WorldError> {
    let model = if knobs.perfect_model {
        None
    } else {
        world.spec.model.as_ref()
    };
    let Some(m) = model else {
        let mut chain = arm.chain.clone();
        chain.coulomb_band_rad_s = coulomb_band_rad_s;
        return Ok(chain);
    };
    let mut chain = arm.nominal.clone();
    chain.coulomb_band_rad_s = coulomb_band_rad_s;
    if let Some(file) = world.model_file()? {
        apply_chain_file(world, &file, &mut chain)?;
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

/// An identified chain file's `[[joint]]` tables over `chain`: one per joint, by name and in
/// order, each value finite, masses > 0, the inertia about the centre of mass positive
/// definite; a file of link tables (the paper's arm's) refused by name.
pub fn apply_chain_file(
    world: &World,
    file: &crate::input::file::ModelFile,
    chain: &mut controllers::chain::SerialChain,
) -> Result<(), WorldError> {
    let names: Vec<&str> = chain.joints.iter().map(|j| j.name.as_str()).collect();
    if file.joint.is_empty() {
        return Err(world.invalid(
            "model.file",
            format!("has no [[joint]] tables: this arm's model file is a chain's, one table per joint ({names:?}), as `ddarm identify` writes for it (link tables are the paper's 2-DOF arm's)"),
        ));
    }
    let given: Vec<&str> = file.joint.iter().map(|j| j.name.as_str()).collect();
    if given != names {
        return Err(world.invalid(
            "model.file",
            format!("its [[joint]] tables name {given:?}; this arm's joints are {names:?}, base first: identify this arm (`ddarm identify --world NAME`)"),
        ));
    }
    for (j, f) in chain.joints.iter_mut().zip(&file.joint) {
        let key = format!("model.file: joint {}", f.name);
        let numbers = f.com_m.iter().chain(&f.inertia_kgm2).chain([
            &f.mass_kg,
            &f.armature_kgm2,
            &f.viscous_nms_rad,
            &f.coulomb_nm,
        ]);
        if numbers.into_iter().any(|v| !v.is_finite()) {
            return Err(world.invalid(&key, "every value must be a finite number"));
        }
        let [xx, xy, yy, xz, yz, zz] = f.inertia_kgm2;
        let inertia = nalgebra::Matrix3::new(xx, xy, xz, xy, yy, yz, xz, yz, zz);
        if f.mass_kg <= 0.0 || inertia.cholesky().is_none() {
            return Err(world.invalid(
                &key,
                format!(
                    "mass_kg must be > 0 and inertia_kgm2 positive definite (got {} kg, {:?})",
                    f.mass_kg, f.inertia_kgm2
                ),
            ));
        }
        if f.armature_kgm2 < 0.0 || f.viscous_nms_rad < 0.0 || f.coulomb_nm < 0.0 {
            return Err(world.invalid(
                &key,
                "armature_kgm2, viscous_nms_rad and coulomb_nm must be ≥ 0",
            ));
        }
        j.mass_kg = f.mass_kg;
        j.com_m = nalgebra::Vector3::from(f.com_m);
        j.inertia_com_kgm2 = inertia;
        j.armature_kgm2 = f.armature_kgm2;
        j.viscous_nms_rad = f.viscous_nms_rad;
        j.coulomb_nm = f.coulomb_nm;
    }
    Ok(())
}
