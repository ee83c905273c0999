//! The planned virtual equilibrium X0(t), with its exact Ẋ0(t) and Ẍ0(t) for the law's
//! feed-forward terms JᵀB Ẋ0 and JᵀM Ẍ0 of (12)/(A17).
//!
//! Two forms:
//!
//! - **The ramp** (the paper's surface, obstacle and collision motions):
//!   X0 = start + step·H(t − step_at_s) + velocity·clamp(t − move_start_s, 0, move_duration_s).
//!   Ẋ0 = velocity while moving, Ẍ0 = 0: the start and stop are steps in Ẋ0 whose impulses are not
//!   fed forward. It is the uniform time law s(u) = u on one segment of a [`Plan`], kept in its
//!   own closed form so that the worlds written for it run exactly as before.
//! - **A [`Plan`]**: a geometry X(φ) traversed under a time law φ = φ(s(u)), u = (t − t_start)/T,
//!   so that by the chain rule
//!
//!   Ẋ0 = X′(φ) φ̇,   Ẍ0 = X″(φ) φ̇² + X′(φ) φ̈,
//!
//!   exact at every t (no differencing). Geometries: waypoints (straight segments, each
//!   rest-to-rest), a circle through the start point about a centre, a figure-eight (a 1:2
//!   Lissajous curve) centred on the start point, and a line to an end point bent by a sine
//!   series (the least-energy path's form). Time laws on u ∈ [0, 1]:
//!
//!   - quintic: s = 10u³ − 15u⁴ + 6u⁵ (zero velocity and acceleration at both ends);
//!   - trapezoid with acceleration fraction a: ṡ rises linearly to v = 1/(1 − a) over u < a,
//!     holds, and falls over u > 1 − a (piecewise-constant s̈ = ±v/a: Ẍ0 steps, Ẋ0 is continuous).

use crate::impedance::Reference;
use nalgebra::Vector2;
use std::f64::consts::TAU;

/// The normalized time law s(u) on u ∈ [0, 1], s(0) = 0, s(1) = 1.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TimeLaw {
    /// s = u: constant speed, Ẋ0 steps at both ends (the ramp's law).
    Uniform,
    /// s = 10u³ − 15u⁴ + 6u⁵.
    Quintic,
    /// Trapezoidal speed, accelerating over the first `accel_fraction` of the time and
    /// decelerating over the last (0 < a ≤ 0.5).
    /// Trapezoidal speed with ramps over `accel_fraction` of the time at each end.
    Trapezoid {
        /// The share of the time spent on each ramp, 0 < a ≤ 0.5.
        accel_fraction: f64,
    },
}

impl TimeLaw {
    /// (s, ds/du, d²s/du²) at u, clamped to [0, 1] (at rest outside).
    pub fn eval(&self, u: f64) -> (f64, f64, f64) {
        if u <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        if u >= 1.0 {
            return (1.0, 0.0, 0.0);
        }
        match *self {
            TimeLaw::Uniform => (u, 1.0, 0.0),
            TimeLaw::Quintic => (
                u * u * u * (10.0 + u * (-15.0 + 6.0 * u)),
                30.0 * u * u * (1.0 + u * (-2.0 + u)),
                60.0 * u * (1.0 + u * (-3.0 + 2.0 * u)),
            ),
            TimeLaw::Trapezoid { accel_fraction: a } => {
                let v = 1.0 / (1.0 - a);
                if u < a {
                    (0.5 * v * u * u / a, v * u / a, v / a)
                } else if u <= 1.0 - a {
                    (v * (u - 0.5 * a), v, 0.0)
                } else {
                    let r = 1.0 - u;
                    (1.0 - 0.5 * v * r * r / a, v * r / a, -v / a)
                }
            }
        }
    }

    /// The largest |ds/du| and |d²s/du²| over [0, 1].
    pub fn peaks(&self) -> (f64, f64) {
        match *self {
            TimeLaw::Uniform => (1.0, 0.0),
            // s′ peaks at u = ½ (15/8); s″ at u = ½ ∓ √3/6 (10/√3).
            TimeLaw::Quintic => (1.875, 10.0 / 3f64.sqrt()),
            TimeLaw::Trapezoid { accel_fraction: a } => {
                let v = 1.0 / (1.0 - a);
                (v, v / a)
            }
        }
    }
}

/// The curve a [`Plan`] follows, through the path's start point.
#[derive(Clone, Debug, PartialEq)]
pub enum Geometry {
    /// Straight segments from the start through each point, each rest-to-rest over `segment_s`.
    Waypoints {
        /// The points after the start, m.
        points: Vec<Vector2<f64>>,
        /// Each segment's duration, s.
        segment_s: f64,
    },
    /// `cycles` turns (negative: clockwise) about `center` through the start point, over
    /// `duration_s`: X = c + r (cos φ, sin φ), φ = φ0 + 2π·cycles·s(u).
    Circle {
        /// The circle's centre, m.
        center: Vector2<f64>,
        /// Turns (negative: clockwise).
        cycles: f64,
        /// The whole motion's duration, s.
        duration_s: f64,
    },
    /// From the start to `end` over `duration_s`, bent by a sine series:
    /// X = start + (end − start) s + Σ_k c_k sin(kπ s), k = 1, 2, …, with s = s(u) the time law
    /// (no coefficients: the straight line). The least-energy path's form.
    SineSeries {
        /// The end point, m.
        end: Vector2<f64>,
        /// c_k, m.
        coeffs: Vec<Vector2<f64>>,
        /// The motion's duration, s.
        duration_s: f64,
    },
    /// A figure-eight (a 1:2 Lissajous curve) centred on the start point, half-widths (a, b):
    /// X = start + (a sin φ, b sin 2φ), φ = 2π·cycles·s(u).
    FigureEight {
        /// Half-widths (a, b), m.
        half_size: Vector2<f64>,
        /// Loops of the eight.
        cycles: f64,
        /// The motion's duration, s.
        duration_s: f64,
    },
}

/// A geometry and a time law, starting at `start_s`.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan {
    /// The curve.
    pub geometry: Geometry,
    /// How the curve is traversed in time.
    pub law: TimeLaw,
    /// When the motion starts, s.
    pub start_s: f64,
}

impl Plan {
    /// When the motion ends.
    pub fn end_s(&self) -> f64 {
        self.start_s
            + match &self.geometry {
                Geometry::Waypoints { points, segment_s } => points.len() as f64 * segment_s,
                Geometry::Circle { duration_s, .. }
                | Geometry::FigureEight { duration_s, .. }
                | Geometry::SineSeries { duration_s, .. } => *duration_s,
            }
    }

    /// X0, Ẋ0, Ẍ0 at t for a plan starting from `start`.
    pub fn at(&self, start: Vector2<f64>, t_s: f64) -> Reference {
        let tau = t_s - self.start_s;
        match &self.geometry {
            Geometry::Waypoints { points, segment_s } => {
                let n = points.len();
                if n == 0 || *segment_s <= 0.0 {
                    return still(start);
                }
                let k = if tau <= 0.0 {
                    0
                } else {
                    ((tau / segment_s).floor() as usize).min(n - 1)
                };
                let from = if k == 0 { start } else { points[k - 1] };
                let d = points[k] - from;
                let u = (tau - k as f64 * segment_s) / segment_s;
                let (s, ds, dds) = self.law.eval(u);
                Reference {
                    x0: from + d * s,
                    xd0: d * (ds / segment_s),
                    xdd0: d * (dds / (segment_s * segment_s)),
                }
            }
            Geometry::Circle {
                center,
                cycles,
                duration_s,
            } => {
                let rel = start - center;
                let (r, phi0) = (rel.norm(), rel[1].atan2(rel[0]));
                let (phi, w, a) = self.phase(tau, *cycles, *duration_s);
                let (c, s) = ((phi0 + phi).cos(), (phi0 + phi).sin());
                let d1 = Vector2::new(-s, c) * r;
                let d2 = Vector2::new(-c, -s) * r;
                Reference {
                    x0: center + Vector2::new(c, s) * r,
                    xd0: d1 * w,
                    xdd0: d2 * (w * w) + d1 * a,
                }
            }
            Geometry::SineSeries {
                end,
                coeffs,
                duration_s,
            } => {
                if *duration_s <= 0.0 {
                    return still(start);
                }
                let (s, ds, dds) = self.law.eval(tau / duration_s);
                let (sd, sdd) = (ds / duration_s, dds / (duration_s * duration_s));
                let mut x = start + (end - start) * s;
                let mut d1 = end - start;
                let mut d2 = Vector2::zeros();
                for (i, c) in coeffs.iter().enumerate() {
                    let w = (i + 1) as f64 * std::f64::consts::PI;
                    let (sn, cs) = (w * s).sin_cos();
                    x += c * sn;
                    d1 += c * (w * cs);
                    d2 -= c * (w * w * sn);
                }
                Reference {
                    x0: x,
                    xd0: d1 * sd,
                    xdd0: d2 * (sd * sd) + d1 * sdd,
                }
            }
            Geometry::FigureEight {
                half_size,
                cycles,
                duration_s,
            } => {
                let (phi, w, a) = self.phase(tau, *cycles, *duration_s);
                let (c, s) = (phi.cos(), phi.sin());
                let (c2, s2) = ((2.0 * phi).cos(), (2.0 * phi).sin());
                let x = Vector2::new(half_size[0] * s, half_size[1] * s2);
                let d1 = Vector2::new(half_size[0] * c, 2.0 * half_size[1] * c2);
                let d2 = Vector2::new(-half_size[0] * s, -4.0 * half_size[1] * s2);
                Reference {
                    x0: start + x,
                    xd0: d1 * w,
                    xdd0: d2 * (w * w) + d1 * a,
                }
            }
        }
    }

    /// φ, φ̇, φ̈ of a closed curve traversed `cycles` times over `duration_s`.
    fn phase(&self, tau: f64, cycles: f64, duration_s: f64) -> (f64, f64, f64) {
        if duration_s <= 0.0 {
            return (0.0, 0.0, 0.0);
        }
        let (s, ds, dds) = self.law.eval(tau / duration_s);
        let span = TAU * cycles;
        (
            span * s,
            span * ds / duration_s,
            span * dds / (duration_s * duration_s),
        )
    }
}

fn still(x0: Vector2<f64>) -> Reference {
    Reference {
        x0,
        xd0: Vector2::zeros(),
        xdd0: Vector2::zeros(),
    }
}

/// A planned reference (X0 in metres for the Cartesian law, θ0 in radians for the 1-DOF law):
/// the ramp `start + step·H(t − step_at_s) + velocity·clamp(t − move_start_s, 0,
/// move_duration_s)`, or, when `plan` is given, the [`Plan`] from `start` (the ramp's other
/// keys are then zero).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Path {
    /// X0 at t = 0.
    pub start: Vector2<f64>,
    /// The step's size.
    pub step: Vector2<f64>,
    /// When the step happens, s.
    pub step_at_s: f64,
    /// The ramp's velocity (per second).
    pub velocity: Vector2<f64>,
    /// When the ramp starts, s.
    pub move_start_s: f64,
    /// How long the ramp lasts, s.
    pub move_duration_s: f64,
    /// A planned motion from `start` in place of the ramp.
    pub plan: Option<Plan>,
}

impl Path {
    /// A reference that stays at `x0`.
    pub fn fixed(x0: Vector2<f64>) -> Self {
        Self {
            start: x0,
            ..Default::default()
        }
    }

    /// X0, Ẋ0 and Ẍ0 at time `t_s`.
    pub fn at(&self, t_s: f64) -> Reference {
        if let Some(plan) = &self.plan {
            return plan.at(self.start, t_s);
        }
        let moving = t_s >= self.move_start_s && t_s < self.move_start_s + self.move_duration_s;
        let travelled = (t_s - self.move_start_s).clamp(0.0, self.move_duration_s.max(0.0));
        let stepped = if t_s >= self.step_at_s && self.step != Vector2::zeros() {
            self.step
        } else {
            Vector2::zeros()
        };
        Reference {
            x0: self.start + stepped + self.velocity * travelled,
            xd0: if moving {
                self.velocity
            } else {
                Vector2::zeros()
            },
            xdd0: Vector2::zeros(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Ẋ0 and Ẍ0 are the derivatives of X0: central differences of `at` agree to O(h²).
    fn check_derivatives(path: &Path, t_end: f64) {
        let h = 1e-5;
        let mut t = 0.013;
        while t < t_end {
            let (m, p, c) = (path.at(t - h), path.at(t + h), path.at(t));
            let v = (p.x0 - m.x0) / (2.0 * h);
            let a = (p.xd0 - m.xd0) / (2.0 * h);
            let scale_v = 1.0 + c.xd0.norm();
            let scale_a = 1.0 + c.xdd0.norm();
            assert!(
                (v - c.xd0).norm() < 1e-6 * scale_v,
                "Ẋ0 at {t}: {v} vs {}",
                c.xd0
            );
            assert!(
                (a - c.xdd0).norm() < 1e-4 * scale_a,
                "Ẍ0 at {t}: {a} vs {}",
                c.xdd0
            );
            t += 0.0371;
        }
    }

    #[test]
    fn time_laws_run_rest_to_rest_with_their_peaks() {
        for law in [
            TimeLaw::Quintic,
            TimeLaw::Trapezoid {
                accel_fraction: 0.25,
            },
        ] {
            assert_eq!(law.eval(0.0), (0.0, 0.0, 0.0));
            assert_eq!(law.eval(1.0), (1.0, 0.0, 0.0));
            let (mut vmax, mut amax) = (0.0f64, 0.0f64);
            let n = 100_000;
            for i in 0..n {
                let u = (i as f64 + 0.5) / n as f64;
                let (_, v, a) = law.eval(u);
                vmax = vmax.max(v.abs());
                amax = amax.max(a.abs());
            }
            let (pv, pa) = law.peaks();
            assert!(
                (vmax - pv).abs() < 1e-6 && (amax - pa).abs() < 1e-3,
                "{law:?}"
            );
        }
    }

    #[test]
    fn every_plan_has_exact_derivatives() {
        let start = Vector2::new(0.15, -0.3);
        for law in [
            TimeLaw::Quintic,
            TimeLaw::Trapezoid {
                accel_fraction: 0.2,
            },
        ] {
            for geometry in [
                Geometry::Waypoints {
                    points: vec![Vector2::new(0.2, -0.25), Vector2::new(0.1, -0.35)],
                    segment_s: 0.8,
                },
                Geometry::Circle {
                    center: Vector2::new(0.15, -0.25),
                    cycles: 2.0,
                    duration_s: 3.0,
                },
                Geometry::FigureEight {
                    half_size: Vector2::new(0.08, 0.05),
                    cycles: 1.0,
                    duration_s: 2.5,
                },
                Geometry::SineSeries {
                    end: Vector2::new(0.1, -0.2),
                    coeffs: vec![Vector2::new(0.02, -0.01), Vector2::new(-0.01, 0.005)],
                    duration_s: 1.2,
                },
            ] {
                let plan = Plan {
                    geometry,
                    law,
                    start_s: 0.2,
                };
                let end = plan.end_s();
                let path = Path {
                    start,
                    plan: Some(plan),
                    ..Default::default()
                };
                assert_eq!(path.at(0.0).x0, start);
                check_derivatives(&path, end + 0.3);
            }
        }
    }

    #[test]
    fn a_circle_keeps_its_radius_and_closes() {
        let start = Vector2::new(0.2, -0.3);
        let center = Vector2::new(0.15, -0.3);
        let path = Path {
            start,
            plan: Some(Plan {
                geometry: Geometry::Circle {
                    center,
                    cycles: 3.0,
                    duration_s: 4.0,
                },
                law: TimeLaw::Trapezoid {
                    accel_fraction: 0.25,
                },
                start_s: 0.0,
            }),
            ..Default::default()
        };
        for i in 0..100 {
            let x = path.at(i as f64 * 0.04).x0;
            assert!(((x - center).norm() - 0.05).abs() < 1e-12);
        }
        assert!((path.at(4.0).x0 - start).norm() < 1e-12);
        // Cruise: speed r·2π·cycles·v/T with v = 1/(1 − a).
        let v = path.at(2.0).xd0.norm();
        assert!((v - 0.05 * TAU * 3.0 / 0.75 / 4.0).abs() < 1e-12);
    }
}
