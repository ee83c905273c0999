//! `[initial]`: the arm's starting absolute angles (θ2, θ3), at rest — given, or from the tip's
//! offset to X0(0) on the chosen elbow branch — inside each joint's range. On the 3-DOF arm
//! also axis 1's angle q1 (`controllers::chain::dd3_paper_angles`).

use crate::input::check::finite_vec_any;
use crate::input::file::Elbow;
use crate::input::{World, WorldError};
use crate::params::{PathPlane, PlantParams, UrdfArm};
use controllers::Path;
use nalgebra::Vector2;

/// The initial absolute angles (θ2, θ3) and, on the 3-DOF arm, axis 1's angle (else 0).
pub fn initial(
    world: &World,
    plant: &PlantParams,
    path: &Path,
    plane: &PathPlane,
) -> Result<([f64; 2], f64), WorldError> {
    let s = &world.spec;
    let n = plant.joints();
    let spatial = plant.link1.is_some();
    let mut q1 = 0.0;
    if !spatial && s.initial.tip_offset_normal_m != 0.0 {
        return Err(world.invalid(
            "initial.tip_offset_normal_m",
            "the 2-DOF arm's tip stays in its plane: remove it, or set arm.kind = \"dd3\"",
        ));
    }
    // The elbow branch of the inverse kinematics: the sign of θ3 − θ2.
    let sign = if s.initial.elbow == Elbow::Positive {
        1.0
    } else {
        -1.0
    };
    let q0_abs_rad = match (&s.initial.q_rad, &s.initial.tip_offset_m) {
        (Some(_), Some(_)) => {
            return Err(world.invalid("initial", "give either q_rad or tip_offset_m, not both"))
        }
        (Some(q), None) if spatial => {
            let q = finite_vec_any(world, "initial.q_rad", q, n)?;
            q1 = q[0];
            [q[1], q[2]]
        }
        (Some(q), None) => {
            let q = finite_vec_any(world, "initial.q_rad", q, n)?;
            [q[0], if n == 2 { q[1] } else { 0.0 }]
        }
        (None, Some(off)) if spatial => {
            let x0 = path.at(0.0).x0;
            let p = plane.point(x0[0] + off[0], x0[1] + off[1]);
            let nrm = plane.normal();
            let w = [0, 1, 2].map(|i| p[i] + nrm[i] * s.initial.tip_offset_normal_m);
            let (axis1, q) = controllers::chain::dd3_paper_angles(
                &plant.arm_model(),
                nalgebra::Vector3::from(w),
                sign,
            )
            .ok_or_else(|| {
                world.invalid(
                    "initial.tip_offset_m",
                    format!(
                        "puts the tip at ({:.4}, {:.4}, {:.4}) m, out of reach",
                        w[0], w[1], w[2]
                    ),
                )
            })?;
            q1 = axis1;
            [q[0], q[1]]
        }
        (None, Some(off)) => {
            if n == 1 {
                return Err(world.invalid(
                    "initial.tip_offset_m",
                    "needs link 3; for link 2 alone give initial.q_rad = [θ2]",
                ));
            }
            let x = path.at(0.0).x0 + Vector2::new(off[0], off[1]);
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
    if q1.abs() > plant.joint1_range_rad {
        return Err(world.invalid(
            "initial",
            format!(
                "joint 1 starts at {q1:.4} rad, outside its range ±{:.4} rad (arm.joint1_range_rad)",
                plant.joint1_range_rad
            ),
        ));
    }
    let rel0 = [q0_abs_rad[0], q0_abs_rad[1] - q0_abs_rad[0]];
    for i in 0..n.min(2) {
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
    Ok((q0_abs_rad, q1))
}

/// A URDF arm's initial joint coordinates: `initial.q_rad`, one per joint (the URDF's zero where
/// it is absent), inside each joint's `<limit>`.
pub fn initial_urdf(world: &World, arm: &UrdfArm) -> Result<Vec<f64>, WorldError> {
    let s = &world.spec.initial;
    let n = arm.chain.dof();
    if s.tip_offset_m.is_some() || s.tip_offset_normal_m != 0.0 {
        return Err(world.invalid(
            "initial.tip_offset_m",
            "a URDF arm starts from its joint angles: give initial.q_rad, one per joint",
        ));
    }
    let q = match &s.q_rad {
        Some(q) => finite_vec_any(world, "initial.q_rad", q, n)?,
        None => vec![0.0; n],
    };
    for (i, (&qi, [lo, hi])) in q.iter().zip(&arm.range_rad).enumerate() {
        if qi < *lo || qi > *hi {
            return Err(world.invalid(
                "initial.q_rad",
                format!(
                    "joint {} ({}) starts at {qi:.4} rad, outside its <limit> [{lo:.4}, {hi:.4}] rad",
                    i + 1,
                    arm.chain.joints[i].name
                ),
            ));
        }
    }
    Ok(q)
}
