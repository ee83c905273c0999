//! `[x0]`: the planned virtual equilibrium, checked finite and inside the arm's reach.

use crate::input::check::check_finite;
use crate::input::{World, WorldError};
use crate::params::{Environment, PlantParams};
use controllers::impedance::Path;
use controllers::Law;
use nalgebra::Vector2;

/// Every number of `[x0]` finite, the move's duration ≥ 0.
pub fn check_x0(world: &World) -> Result<(), WorldError> {
    let s = &world.spec;
    let p = &s.x0;
    for (k, v) in [
        ("x0.start", p.start[0]),
        ("x0.start", p.start[1]),
        ("x0.step", p.step[0]),
        ("x0.step", p.step[1]),
        ("x0.velocity", p.velocity[0]),
        ("x0.velocity", p.velocity[1]),
        ("x0.step_at_s", p.step_at_s),
        ("x0.move_start_s", p.move_start_s),
        ("x0.move_duration_s", p.move_duration_s),
    ] {
        if !v.is_finite() {
            return Err(world.invalid(k, format!("must be finite (got {v})")));
        }
    }
    if p.move_duration_s < 0.0 {
        return Err(world.invalid("x0.move_duration_s", "must be ≥ 0"));
    }
    Ok(())
}

/// The planned path (z0 put under the surface by `below_surface_m`); for the Cartesian law
/// every X0 over `duration_s` must be inside the arm's reach.
pub fn path(
    world: &World,
    env: &Environment,
    law: &Law,
    plant: &PlantParams,
    duration_s: f64,
) -> Result<Path, WorldError> {
    let p = &world.spec.x0;
    let mut start = p.start;
    if let Some(depth) = p.below_surface_m {
        let (Some(surf), Some(c)) = (env.surface, env.contact) else {
            return Err(world.invalid("x0.below_surface_m", "needs [surface] and [contact]"));
        };
        start[1] =
            surf.height_m + c.tip_radius_m - check_finite(world, "x0.below_surface_m", depth)?;
    }
    let path = Path {
        start: Vector2::from(start),
        step: Vector2::from(p.step),
        step_at_s: p.step_at_s,
        velocity: Vector2::from(p.velocity),
        move_start_s: p.move_start_s,
        move_duration_s: p.move_duration_s,
    };
    if matches!(law, Law::Cartesian(_)) {
        // Every planned X0 must be inside the arm's reach.
        let reach_hi = plant.link2.length_m + plant.link3.map_or(0.0, |l| l.length_m);
        let reach_lo = (plant.link2.length_m - plant.link3.map_or(0.0, |l| l.length_m)).abs();
        let n = 200;
        for i in 0..=n {
            let ts = duration_s * i as f64 / n as f64;
            let x = path.at(ts).x0;
            let r = x.norm();
            if r >= reach_hi || r <= reach_lo {
                return Err(world.invalid(
                    "x0",
                    format!(
                        "X0 = ({:.4}, {:.4}) m at t = {ts:.3} s is {r:.4} m from joint 2, outside the reach ({reach_lo:.3}, {reach_hi:.3}) m",
                        x[0], x[1]
                    ),
                ));
            }
        }
    }
    Ok(path)
}
