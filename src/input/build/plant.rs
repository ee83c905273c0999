//! `[plant]`: the true plant's links (Table 2/3 values where the file gives none), gravity and
//! joint ranges.

use crate::input::check::{check_pos, checked_links};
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
    Ok(PlantParams {
        link2,
        link3,
        gravity_m_s2: g,
        joint_range_rad: s.plant.joint_range_rad,
        breakaway_nm,
    })
}
