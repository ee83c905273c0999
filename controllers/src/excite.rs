//! The exciting trajectory of the least-squares identification ([`crate::identify_ls`]), and
//! the law that drives the arm along it. Beyond the paper, which swings one joint at a time
//! on a virtual spring (section 3.3, [`crate::identify`]).
//!
//! **The trajectory.** Each joint, in its own encoder coordinate (θ2; φ = θ3 − θ2), runs up
//! and down a stroke [c − A, c + A] at a sequence of plateau speeds v_1 … v_n, each once up and
//! once down, with ramps of constant acceleration a between them (a triangle profile where the
//! stroke is too short for the plateau), and repeats the sequence until the run ends. The
//! plateaus separate viscous from Coulomb friction (τ ≈ D v + Cf sgn v at constant v, in both
//! directions); the ramps carry the inertia. The two joints get different strokes and speeds,
//! so that their reversals do not coincide and their parameters are not confounded
//! (Swevers et al. 1997 design the excitation to condition the regressor; here the plateaus and
//! the ramps condition it by construction).
//!
//! **The law.** Gravity from the model (its masses, centres of mass and lengths — what the
//! identification takes as known) plus a PD servo per motor on its own encoder coordinate:
//!
//!   τa = motor_torques(g(θ)) + Kp (θd − θ̂) + Kd (θ̇d − θ̂̇),
//!
//! and nothing of the inertia or friction being identified, so the excitation does not lean
//! on the numbers it is meant to find. The identification uses the motion the arm actually
//! made, not the plan: tracking errors cost nothing but excitation. The law runs on the chain
//! (`ChainLaw::Excite` in [`crate::controller`]); its closed form is the tests' oracle.

/// The most plateau speeds a joint's cycle has.
pub const MAX_SPEEDS: usize = 4;

/// One joint's exciting motion, in its encoder coordinate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointExcitation {
    /// Middle of the stroke.
    pub center_rad: f64,
    /// Half the stroke, A.
    pub half_stroke_rad: f64,
    /// Plateau speeds, each run up and down the stroke in turn; 0 entries are skipped.
    pub speeds_rad_s: [f64; MAX_SPEEDS],
    /// The ramps' acceleration.
    pub accel_rad_s2: f64,
    /// PD gains of the servo on this joint's encoder coordinate.
    pub kp_nm_rad: f64,
    /// The servo's derivative gain, N·m·s/rad.
    pub kd_nms_rad: f64,
}

/// The whole arm's exciting motion: both joints at once, from `start_s` (held at the stroke's
/// lower end before it).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Excitation {
    /// Joint 2's and joint 3's (φ = θ3 − θ2) strokes.
    pub joints: [JointExcitation; 2],
    /// When the motion starts, s.
    pub start_s: f64,
}

/// One stroke of length `s` at cruise speed `v` with ramps of acceleration `a`: its duration,
/// and the position (from the stroke's start), speed and acceleration at time `t` into it.
fn stroke(s: f64, v: f64, a: f64, t: f64) -> (f64, f64, f64, f64) {
    let (v, d_acc) = if v * v / a <= s {
        (v, v * v / (2.0 * a))
    } else {
        let vp = (a * s).sqrt();
        (vp, 0.5 * s)
    };
    let t_acc = v / a;
    let t_cruise = (s - 2.0 * d_acc) / v;
    let total = 2.0 * t_acc + t_cruise;
    let t = t.clamp(0.0, total);
    if t < t_acc {
        (total, 0.5 * a * t * t, a * t, a)
    } else if t < t_acc + t_cruise {
        (total, d_acc + v * (t - t_acc), v, 0.0)
    } else {
        let r = total - t;
        (total, s - 0.5 * a * r * r, a * r, -a)
    }
}

impl JointExcitation {
    fn speeds(&self) -> impl Iterator<Item = f64> + '_ {
        self.speeds_rad_s.iter().copied().filter(|v| *v > 0.0)
    }

    /// Duration of one cycle (every speed once up and once down).
    pub fn cycle_s(&self) -> f64 {
        let s = 2.0 * self.half_stroke_rad;
        self.speeds()
            .map(|v| 2.0 * stroke(s, v, self.accel_rad_s2, 0.0).0)
            .sum()
    }

    /// The planned (θ, θ̇, θ̈) at `t` since the motion started (before it: at rest at the
    /// stroke's lower end).
    pub fn at(&self, t: f64) -> (f64, f64, f64) {
        let low = self.center_rad - self.half_stroke_rad;
        let cycle = self.cycle_s();
        if t <= 0.0 || cycle <= 0.0 || !cycle.is_finite() {
            return (low, 0.0, 0.0);
        }
        let s = 2.0 * self.half_stroke_rad;
        let mut rest = t % cycle;
        for v in self.speeds() {
            let (d, ..) = stroke(s, v, self.accel_rad_s2, 0.0);
            for up in [true, false] {
                if rest < d {
                    let (_, x, xd, xdd) = stroke(s, v, self.accel_rad_s2, rest);
                    return if up {
                        (low + x, xd, xdd)
                    } else {
                        (low + s - x, -xd, -xdd)
                    };
                }
                rest -= d;
            }
        }
        (low, 0.0, 0.0)
    }
}

impl Excitation {
    /// The planned motion of both joints at `t_s`, in encoder coordinates.
    pub fn at(&self, t_s: f64) -> [(f64, f64, f64); 2] {
        let t = t_s - self.start_s;
        [self.joints[0].at(t), self.joints[1].at(t)]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn joint() -> JointExcitation {
        JointExcitation {
            center_rad: 0.0,
            half_stroke_rad: 0.5,
            speeds_rad_s: [0.2, 1.0, 3.0, 0.0],
            accel_rad_s2: 4.0,
            kp_nm_rad: 1.0,
            kd_nms_rad: 0.1,
        }
    }

    /// The plan's position is the integral of its speed, and its speed of its acceleration,
    /// over a whole cycle (triangle profile included: 3 rad/s does not fit a 1 rad stroke at 4
    /// rad/s²), and it is continuous at every joint of segments.
    #[test]
    fn the_plan_is_consistent_and_continuous() {
        let j = joint();
        let (cycle, h) = (j.cycle_s(), 1e-5);
        let (mut x, mut v) = (j.at(0.0).0, 0.0);
        let mut t = 0.0;
        while t < cycle {
            let (_, xd, xdd) = j.at(t + 0.5 * h);
            x += xd * h;
            v += xdd * h;
            t += h;
            let (xp, vp, _) = j.at(t);
            assert!((x - xp).abs() < 1e-3, "x at {t}: {x} vs {xp}");
            assert!((v - vp).abs() < 1e-3, "v at {t}: {v} vs {vp}");
        }
        let (lo, hi) = (-0.5 - 1e-12, 0.5 + 1e-12);
        for k in 0..1000 {
            let (p, s, _) = j.at(cycle * k as f64 / 1000.0);
            assert!(p >= lo && p <= hi && s.abs() <= 3.0 + 1e-12);
        }
    }
}
