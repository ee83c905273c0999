//! `[x0]`: the planned virtual equilibrium, checked finite and inside the arm's reach.

use crate::input::check::check_finite;
use crate::input::file::{PlanSpec, ShapeKind, TimeLawKind};
use crate::input::{World, WorldError};
use crate::params::{Environment, PathPlane, PlantParams};
use controllers::{Geometry, Law, Path, Plan, TimeLaw};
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

/// `[x0.plane]`, checked: u and v unit vectors, normal to each other; only on the 3-DOF arm.
/// Absent: the vertical plane of the 2-DOF arm.
pub fn plane(world: &World, plant: &PlantParams) -> Result<PathPlane, WorldError> {
    let Some(p) = world.spec.x0.plane else {
        return Ok(PathPlane::VERTICAL);
    };
    if plant.link1.is_none() && plant.urdf.is_none() {
        return Err(world.invalid(
            "x0.plane",
            "the 2-DOF arm moves in its vertical plane only: remove [x0.plane], or set arm.kind = \"dd3\"",
        ));
    }
    let all = p.origin_m.iter().chain(&p.u).chain(&p.v);
    if !all.clone().all(|v| v.is_finite()) {
        return Err(world.invalid("x0.plane", "every number must be finite"));
    }
    let dot = |a: [f64; 3], b: [f64; 3]| a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    let unit = |a| (dot(a, a) - 1.0).abs() < 1e-9;
    if !(unit(p.u) && unit(p.v) && dot(p.u, p.v).abs() < 1e-9) {
        return Err(world.invalid(
            "x0.plane",
            format!(
                "u and v must be unit vectors normal to each other (got u = {:?}, v = {:?}; e.g. u = [1, 0, 0], v = [0, 1, 0] for a horizontal plane)",
                p.u, p.v
            ),
        ));
    }
    Ok(PathPlane {
        origin_m: p.origin_m,
        u: p.u,
        v: p.v,
    })
}

/// The planned path (z0 put under the surface by `below_surface_m`) in the coordinates of its
/// plane; for the Cartesian law every X0 over `duration_s` must be inside the arm's reach.
pub fn path(
    world: &World,
    env: &Environment,
    law: &Law,
    plant: &PlantParams,
    plane: &PathPlane,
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
    let plan = p.path.as_ref().map(|spec| plan(world, spec)).transpose()?;
    if plan.is_some() && (p.step != [0.0; 2] || p.velocity != [0.0; 2] || p.move_duration_s != 0.0)
    {
        return Err(world.invalid(
            "x0.path",
            "replaces the ramp: leave x0.step, x0.velocity and x0.move_duration_s at 0 (a waypoint is a step or a move)",
        ));
    }
    let path = Path {
        start: Vector2::from(start),
        step: Vector2::from(p.step),
        step_at_s: p.step_at_s,
        velocity: Vector2::from(p.velocity),
        move_start_s: p.move_start_s,
        move_duration_s: p.move_duration_s,
        plan,
    };
    if let (Some(u), true) = (&plant.urdf, matches!(law, Law::Cartesian(_))) {
        // A URDF arm reaches no farther from its first joint than its links' lengths summed.
        let c = &u.chain;
        let reach: f64 = c
            .joints
            .iter()
            .skip(1)
            .map(|j| j.origin_m.norm())
            .sum::<f64>()
            + c.tip_m.norm();
        let o = c
            .joints
            .first()
            .map_or(nalgebra::Vector3::zeros(), |j| j.origin_m);
        for i in 0..=200 {
            let ts = duration_s * f64::from(i) / 200.0;
            let x = path.at(ts).x0;
            let w = nalgebra::Vector3::from(plane.point(x[0], x[1]));
            if (w - o).norm() >= reach {
                return Err(world.invalid(
                    "x0",
                    format!(
                        "X0 = ({:.4}, {:.4}, {:.4}) m at t = {ts:.3} s is {:.4} m from joint 1, beyond the arm's reach {reach:.3} m",
                        w[0], w[1], w[2], (w - o).norm()
                    ),
                ));
            }
        }
    } else if matches!(law, Law::Cartesian(_)) {
        // Every planned X0 must be inside the arm's reach.
        let reach_hi = plant.link2.length_m + plant.link3.map_or(0.0, |l| l.length_m);
        let reach_lo = (plant.link2.length_m - plant.link3.map_or(0.0, |l| l.length_m)).abs();
        let n = 200;
        for i in 0..=n {
            let ts = duration_s * i as f64 / n as f64;
            let x = path.at(ts).x0;
            let w = plane.point(x[0], x[1]);
            let r = (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt();
            if r >= reach_hi || r <= reach_lo {
                let at = if plant.link1.is_some() {
                    format!("({:.4}, {:.4}, {:.4})", w[0], w[1], w[2])
                } else {
                    format!("({:.4}, {:.4})", x[0], x[1])
                };
                return Err(world.invalid(
                    "x0",
                    format!(
                        "X0 = {at} m at t = {ts:.3} s is {r:.4} m from joint 2, outside the reach ({reach_lo:.3}, {reach_hi:.3}) m"
                    ),
                ));
            }
        }
    }
    Ok(path)
}

/// `[x0.path]` checked: the time law's fraction in (0, 0.5], times finite and ≥ 0, the geometry's
/// own keys present (and only those).
fn plan(world: &World, p: &PlanSpec) -> Result<Plan, WorldError> {
    let law = match p.law {
        TimeLawKind::Quintic => TimeLaw::Quintic,
        TimeLawKind::Trapezoid => {
            let a = p.accel_fraction;
            if !(a.is_finite() && a > 0.0 && a <= 0.5) {
                return Err(world.invalid(
                    "x0.path.accel_fraction",
                    format!("must be in (0, 0.5]: the share of the time spent accelerating, as much again decelerating (got {a})"),
                ));
            }
            TimeLaw::Trapezoid { accel_fraction: a }
        }
    };
    let start_s = check_finite(world, "x0.path.start_s", p.start_s)?;
    if start_s < 0.0 {
        return Err(world.invalid("x0.path.start_s", format!("must be ≥ 0 (got {start_s})")));
    }
    let timed = |key: &str, v: f64| -> Result<f64, WorldError> {
        if v.is_finite() && v > 0.0 {
            Ok(v)
        } else {
            Err(world.invalid(key, format!("must be a time > 0 s (got {v})")))
        }
    };
    let vec = |key: &str, v: [f64; 2]| -> Result<Vector2<f64>, WorldError> {
        for x in v {
            check_finite(world, key, x)?;
        }
        Ok(Vector2::from(v))
    };
    let cycles = |world: &World| -> Result<f64, WorldError> {
        let c = check_finite(world, "x0.path.cycles", p.cycles)?;
        if c == 0.0 {
            return Err(world.invalid("x0.path.cycles", "must not be 0 (negative turns clockwise)"));
        }
        Ok(c)
    };
    let geometry = match p.shape {
        ShapeKind::Waypoints => {
            if p.waypoints_m.is_empty() {
                return Err(world.invalid(
                    "x0.path.waypoints_m",
                    "needs at least one point [y, z] after x0.start (or set shape = \"circle\" / \"figure-eight\")",
                ));
            }
            let points = p
                .waypoints_m
                .iter()
                .map(|&w| vec("x0.path.waypoints_m", w))
                .collect::<Result<Vec<_>, _>>()?;
            Geometry::Waypoints {
                points,
                segment_s: timed("x0.path.segment_s", p.segment_s)?,
            }
        }
        ShapeKind::Circle => {
            let Some(c) = p.center_m else {
                return Err(world.invalid(
                    "x0.path.center_m",
                    "a circle needs its centre [y, z]; it passes through x0.start",
                ));
            };
            Geometry::Circle {
                center: vec("x0.path.center_m", c)?,
                cycles: cycles(world)?,
                duration_s: timed("x0.path.duration_s", p.duration_s)?,
            }
        }
        ShapeKind::SineSeries => {
            let Some(end) = p.end_m else {
                return Err(world.invalid(
                    "x0.path.end_m",
                    "a sine-series path needs its end point [y, z] (it starts at x0.start)",
                ));
            };
            let coeffs = p
                .coeffs_m
                .iter()
                .map(|&c| vec("x0.path.coeffs_m", c))
                .collect::<Result<Vec<_>, _>>()?;
            Geometry::SineSeries {
                end: vec("x0.path.end_m", end)?,
                coeffs,
                duration_s: timed("x0.path.duration_s", p.duration_s)?,
            }
        }
        ShapeKind::FigureEight => {
            let Some(h) = p.half_size_m else {
                return Err(world.invalid(
                    "x0.path.half_size_m",
                    "a figure-eight needs its half-widths [a_y, a_z] about x0.start",
                ));
            };
            Geometry::FigureEight {
                half_size: vec("x0.path.half_size_m", h)?,
                cycles: cycles(world)?,
                duration_s: timed("x0.path.duration_s", p.duration_s)?,
            }
        }
    };
    Ok(Plan {
        geometry,
        law,
        start_s,
    })
}
