//! `[initial]`: the arm's starting absolute angles (θ2, θ3), at rest — given, or from the tip's
//! offset to X0(0) on the chosen elbow branch — inside each joint's range.

use crate::input::check::finite_vec_any;
use crate::input::file::Elbow;
use crate::input::{World, WorldError};
use crate::params::PlantParams;
use controllers::Path;
use nalgebra::Vector2;

pub fn initial(world: &World, plant: &PlantParams, path: &Path) -> Result<[f64; 2], WorldError> {
    let s = &world.spec;
    let n = plant.joints();
    let q0_abs_rad = match (&s.initial.q_rad, &s.initial.tip_offset_m) {
        (Some(_), Some(_)) => {
            return Err(world.invalid("initial", "give either q_rad or tip_offset_m, not both"))
        }
        (Some(q), None) => {
            let q = finite_vec_any(world, "initial.q_rad", q, n)?;
            [q[0], if n == 2 { q[1] } else { 0.0 }]
        }
        (None, Some(off)) => {
            if n == 1 {
                return Err(world.invalid(
                    "initial.tip_offset_m",
                    "needs link 3; for link 2 alone give initial.q_rad = [θ2]",
                ));
            }
            let x = path.at(0.0).x0 + Vector2::new(off[0], off[1]);
            let sign = if s.initial.elbow == Elbow::Positive {
                1.0
            } else {
                -1.0
            };
            let pm = plant.arm_model();
            let q = pm.inverse_kinematics(x, sign).ok_or_else(|| {
                world.invalid(
                    "initial.tip_offset_m",
                    format!("puts the tip at ({:.4}, {:.4}) m, out of reach", x[0], x[1]),
                )
            })?;
            [q[0], q[1]]
        }
        (None, None) => [0.0, 0.0],
    };
    let rel0 = [q0_abs_rad[0], q0_abs_rad[1] - q0_abs_rad[0]];
    for i in 0..n {
        if rel0[i].abs() > s.plant.joint_range_rad[i] {
            return Err(world.invalid(
                "initial",
                format!(
                    "joint {} starts at {:.4} rad, outside its range ±{:.4} rad (plant.joint_range_rad)",
                    i + 2,
                    rel0[i],
                    s.plant.joint_range_rad[i]
                ),
            ));
        }
    }
    Ok(q0_abs_rad)
}
