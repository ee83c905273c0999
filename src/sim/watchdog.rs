//! The watchdog: after every physics step, the state reached must be finite, inside each joint's
//! range, and the energy books must balance — the arm and pendulum may not gain more energy
//! than the motors and the known loads put in. The first violation (or a Ctrl-C) stops the run
//! at that step, with the time and the state in words; what was simulated is kept.

use super::plant::{loads_at, Joints, Load, Plant};
use crate::outcome::{Fault, FaultKind};
use crate::params::ExternalForce;
use bevy_ecs::prelude::*;

/// Set by a Ctrl-C handler: the run stops at the next physics step as if it had faulted.
pub static INTERRUPT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Energy bookkeeping and limits for the watchdog.
#[derive(Resource, Default)]
pub struct Watch {
    e0_j: Option<f64>,
    input_j: f64,
    /// Total |work| exchanged, J.
    pub abs_input_j: f64,
    pub fault: Option<Fault>,
    /// Largest energy − start − input seen, J.
    pub max_excess_j: f64,
}

/// Energy the books may be off by before it counts as growth: 0.05 J, plus 5 % of all the work
/// exchanged (the semi-implicit integrator's energy error, contact corrections and the padding's
/// stored spring energy are well inside this on every shipped world).
const ENERGY_SLACK_J: f64 = 0.05;
const ENERGY_SLACK_REL: f64 = 0.05;

/// The energy rule: `excess` = energy − start − work put in, against the slack.
pub fn energy_grew(excess_j: f64, work_exchanged_j: f64) -> bool {
    excess_j > ENERGY_SLACK_J + ENERGY_SLACK_REL * work_exchanged_j
}

impl Watch {
    /// Checks the state the step from `t_ns` just reached, at t + h: finite, inside the joint
    /// range, energy books balanced (`tau_applied_nm`: the torque the actuators delivered over
    /// the step). Returns the fault's time (the run ends there) if one appeared.
    /// Each joint's range is the plant's, `forces` the world's loads (`now` a buffer for them).
    pub fn check(
        &mut self,
        t_ns: u64,
        h_ns: u64,
        p: &Plant,
        tau_applied_nm: Joints<f64>,
        forces: &[ExternalForce],
        now: &mut Vec<Load>,
    ) -> Option<u64> {
        if self.fault.is_some() {
            return None;
        }
        let s = p.state();
        let t_end_ns = t_ns + h_ns;
        let t_s = t_end_ns as f64 * 1e-9;
        let h = h_ns as f64 * 1e-9;
        loads_at(forces, t_s, now);
        let power = p.input_power_w(tau_applied_nm, now);
        self.input_j += power * h;
        self.abs_input_j += power.abs() * h;
        let e = p.mechanical_energy_j();
        let e0 = *self.e0_j.get_or_insert(e);
        let excess = e - e0 - self.input_j;
        if excess > self.max_excess_j {
            self.max_excess_j = excess;
        }
        let n = p.joints();
        let range_rad = p.range_rad();
        let finite = s
            .q_rel_rad
            .iter()
            .chain(&s.qd_rel_rad_s)
            .chain(&s.tip_m)
            .all(|v| v.is_finite())
            && e.is_finite()
            && s.pendulum_angle_rad.is_finite();
        let kind = if !finite {
            FaultKind::NonFinite
        } else if let Some(i) = (0..n).find(|&i| {
            let [lo, hi] = range_rad[i];
            s.q_rel_rad[i] < lo || s.q_rel_rad[i] > hi
        }) {
            FaultKind::JointRange {
                joint: (p.first_joint() + i) as u8,
                angle_rad: s.q_rel_rad[i],
                range_rad: range_rad[i],
            }
        } else if energy_grew(excess, self.abs_input_j) {
            FaultKind::EnergyGrowth {
                gain_j: e - e0 - self.input_j,
                input_j: self.input_j,
            }
        } else if INTERRUPT.load(std::sync::atomic::Ordering::Relaxed) {
            FaultKind::Interrupted
        } else {
            return None;
        };
        self.fault = Some(Fault {
            t_s,
            kind,
            state: format!(
                "joints {:?} rad, rates {:?} rad/s, tip {:?} m, energy {:.4} J (start {:.4} J)",
                &s.q_rel_rad[..n],
                &s.qd_rel_rad_s[..n],
                p.tip_for_words(),
                e,
                e0
            ),
        });
        Some(t_end_ns)
    }
}
