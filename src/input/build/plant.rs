//! `[plant]`: the true plant's links (Table 2/3 values where the file gives none), gravity and
//! joint ranges.

use crate::input::check::{check_link, check_pos, checked_links};
use crate::input::file::ArmKind;
use crate::input::{World, WorldError};
use crate::params::{Knobs, PlantParams};
use controllers::LinkParams;

pub fn plant(world: &World, knobs: &Knobs) -> Result<PlantParams, WorldError> {
    let s = &world.spec;
    let g = s.plant.gravity_m_s2;
    if !(g.is_finite() && g >= 0.0) {
        return Err(world.invalid(
            "plant.gravity_m_s2",
            format!("must be finite and ≥ 0 (got {g})"),
        ));
    }
    let link2 = s.plant.link2.over(&LinkParams::paper_link2());
    let link3 = s
        .plant
        .with_link3
        .then(|| s.plant.link3.over(&LinkParams::paper_link3()));
    if !s.plant.with_link3 && !s.plant.link3.is_empty() {
        return Err(world.invalid("plant.link3", "given, but plant.with_link3 = false"));
    }
    let (link2, link3) = checked_links(world, "plant", link2, link3, knobs.no_coulomb)?;
    for r in s.plant.joint_range_rad {
        check_pos(world, "plant.joint_range_rad", r)?;
    }
    let breakaway = |key: &str, spec: Option<f64>, sliding: Option<f64>| {
        match (spec, sliding) {
        (None, _) | (_, None) => Ok(None),
        (Some(b), Some(c)) if b.is_finite() && b >= c => Ok(Some(b)),
        (Some(b), Some(c)) => Err(world.invalid(
            key,
            format!("must be finite and ≥ the sliding coulomb_nm {c} N·m (got {b}): a joint breaks away at or above the torque it slides at"),
        )),
    }
    };
    let breakaway_nm = [
        breakaway(
            "plant.link2.static_coulomb_nm",
            s.plant.link2.static_coulomb_nm,
            Some(link2.coulomb_nm),
        )?,
        breakaway(
            "plant.link3.static_coulomb_nm",
            s.plant.link3.static_coulomb_nm,
            link3.map(|l| l.coulomb_nm),
        )?,
    ];
    let link1 = match s.arm.kind {
        ArmKind::Dd2 => {
            if !s.plant.link1.is_empty() {
                return Err(world.invalid(
                    "plant.link1",
                    "given, but axis 1 is fixed on the 2-DOF arm: set arm.kind = \"dd3\"",
                ));
            }
            None
        }
        ArmKind::Dd3 => {
            if link3.is_none() {
                return Err(world.invalid(
                    "arm.kind",
                    "\"dd3\" needs link 3: set plant.with_link3 = true",
                ));
            }
            if s.plant.link1.static_coulomb_nm.is_some() {
                return Err(world.invalid(
                    "plant.link1.static_coulomb_nm",
                    "stiction is modelled on joints 2 and 3 only: remove it",
                ));
            }
            let mut l1 = s.plant.link1.over(&LinkParams::paper_link1());
            if knobs.no_coulomb {
                l1.coulomb_nm = 0.0;
            }
            check_link(world, "plant.link1", &l1)?;
            Some(l1)
        }
    };
    let rod_radius_m = check_pos(world, "arm.rod_radius_m", s.arm.rod_radius_m)?;
    let joint1_range_rad = check_pos(world, "arm.joint1_range_rad", s.arm.joint1_range_rad)?;
    Ok(PlantParams {
        link1,
        rod_radius_m,
        joint1_range_rad,
        link2,
        link3,
        gravity_m_s2: g,
        joint_range_rad: s.plant.joint_range_rad,
        breakaway_nm,
    })
}
