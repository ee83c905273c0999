//! `[[external_force]]`: known forces on a link's axis (ramp, hold, release).

use crate::input::{World, WorldError};
use crate::params::{Body, ExternalForce, PlantParams};

pub fn loads(world: &World, plant: &PlantParams) -> Result<Vec<ExternalForce>, WorldError> {
    let s = &world.spec;
    let mut external = Vec::new();
    if plant.urdf.is_some() && !s.external_force.is_empty() {
        return Err(world.invalid(
            "external_force",
            "names the paper's links 2 and 3; a URDF arm takes no [[external_force]] yet: remove it",
        ));
    }
    for (i, f) in s.external_force.iter().enumerate() {
        let key = format!("external_force[{i}]");
        let (body, len) = match (f.body.as_str(), &plant.link3) {
            ("link2", _) => (Body::Link2, plant.link2.length_m),
            ("link3", Some(l)) => (Body::Link3, l.length_m),
            (other, _) => {
                let have = if plant.link3.is_some() {
                    "`link2` or `link3`"
                } else {
                    "`link2` (link 3 is removed)"
                };
                return Err(world.invalid(
                    &format!("{key}.body"),
                    format!("no body `{other}` in this plant; use {have}"),
                ));
            }
        };
        let at_m = f.at_m.unwrap_or(len);
        for (k, v, ok) in [
            ("at_m", at_m, (0.0..=len).contains(&at_m)),
            ("start_s", f.start_s, f.start_s >= 0.0),
            ("ramp_s", f.ramp_s, f.ramp_s >= 0.0),
            ("hold_s", f.hold_s, f.hold_s >= 0.0),
            ("force_n", f.force_n[0], f.force_n[0].abs() <= 1e4),
            ("force_n", f.force_n[1], f.force_n[1].abs() <= 1e4),
        ] {
            if !v.is_finite() || !ok {
                return Err(world.invalid(&format!("{key}.{k}"), format!("must be finite and in range (got {v}; at_m within the link's length {len} m, times ≥ 0, |force| ≤ 10 kN)")));
            }
        }
        external.push(ExternalForce {
            body,
            at_m,
            start_s: f.start_s,
            ramp_s: f.ramp_s,
            hold_s: f.hold_s,
            force_n: f.force_n,
        });
    }
    Ok(external)
}
