//! The actuator-limit check of the planned path: Appendix 5's impedance-controllable space Ω
//! (`controllers::space`) along the plan.

use crate::input::{World, WorldError};
use crate::params::PlantParams;
use controllers::chain::{relative_angles, SerialChain};
use controllers::space::Space;
use controllers::task_law::{TaskAxes, TaskTarget};
use controllers::Path;
use controllers::{ArmModel, Law};
use nalgebra::Vector2;

/// Along the planned X0 path (every 10 ms), the torque the law needs with the tip on the plan
/// (its X0, Ẋ0, Ẍ0, no contact force: Ω's torque layer, `controllers::space`) against each
/// actuator's limit; for the 1-DOF law, gravity plus the target damper on the planned
/// velocity. The first offending time and joint is an error. `cargo run -- controllable-space`
/// maps the same computation over the workspace.
#[allow(clippy::too_many_arguments)] // the checked pieces of one world, each named
pub fn check_actuators(
    world: &World,
    plant: &PlantParams,
    model: &ArmModel,
    law: &Law,
    acceleration_term: bool,
    path: &Path,
    q0: [f64; 2],
    duration_ns: u64,
) -> Result<(), WorldError> {
    let limits = [
        plant.link2.torque_limit_nm,
        plant.link3.map_or(f64::INFINITY, |l| l.torque_limit_nm),
    ];
    let elbow = if q0[1] - q0[0] >= 0.0 { 1.0 } else { -1.0 };
    let space = match law {
        Law::Cartesian(target) if model.link3.is_some() => {
            let space = Space::new(
                SerialChain::dd2(model),
                TaskAxes::PLANAR,
                TaskTarget::from(target),
                acceleration_term,
            );
            // Two links on (y, z): square by construction.
            space.ok().map(|s| Space {
                limits_nm: Vector2::from(limits),
                ..s
            })
        }
        _ => None,
    };
    let mut data = space.as_ref().map(Space::data);
    let steps = duration_ns / 10_000_000;
    for k in 0..=steps {
        let t = k as f64 * 0.01;
        let r = path.at(t);
        let (tau, what) = match law {
            Law::Cartesian(_) => {
                let (Some(space), Some(data)) = (&space, &mut data) else {
                    return Ok(()); // a one-link arm has no Cartesian task
                };
                let Some(q) = model.inverse_kinematics(r.x0, elbow) else {
                    continue; // the reach check has its own message
                };
                let q = relative_angles(q);
                let Some(tau) = space.torque(data, &q, &r.xd0, &r.xdd0, &Vector2::zeros()) else {
                    continue; // singular: the reach check has its own message
                };
                (
                    [tau[0], tau[1]],
                    format!("X0 = ({:.3}, {:.3}) m", r.x0[0], r.x0[1]),
                )
            }
            Law::Joint(target) => {
                let a = model.link2;
                let tau = a.mass_kg * model.gravity_m_s2 * a.com_m * r.x0[0].sin()
                    + target.damping_nms_rad * r.xd0[0];
                ([tau, 0.0], format!("θ0 = {:.3} rad", r.x0[0]))
            }
            _ => return Ok(()),
        };
        for i in 0..2 {
            if tau[i].abs() > limits[i] {
                return Err(world.invalid(
                    "x0",
                    format!(
                        "at t = {t:.2} s joint {} needs {:.3} N·m to follow {what}, over its {:.3} N·m limit (plant.link{}.torque_limit_nm); change the path or the limit, or pass --allow-saturation to run anyway",
                        i + 2,
                        tau[i].abs(),
                        limits[i],
                        i + 2
                    ),
                ));
            }
        }
    }
    Ok(())
}
