//! The plant integrated open loop, for the accuracy-against-cost curve (issue 37,
//! docs/performance.md): the world's own plant — its Rapier multibody, its viscous friction,
//! its torque application — with no contacts, stepped at a chosen physics step and solver
//! substep count under a torque sequence held over each period (or none: a passive release).
//! MuJoCo integrates the same arm (`ddarm export`) under the same sequence
//! (`tests/xcheck/accuracy.py`), so the two integrators' errors can be compared against one
//! converged reference with no controller in the loop to hide them.

use super::plant::Plant;
use crate::params::{Environment, PlantParams, MAX_JOINTS};
use std::time::Instant;

/// An open-loop integration: the joint coordinates at each sample and the wall time of the
/// stepping alone.
#[derive(Clone, Debug)]
pub struct OpenLoop {
    /// Sample times, s (every `sample_every` holds from t = 0).
    pub t_s: Vec<f64>,
    /// The relative joint coordinates at each sample, rad (chain order).
    pub q_rad: Vec<Vec<f64>>,
    /// Wall time of the physics steps (actuation included, sampling excluded), s.
    pub wall_s: f64,
}

/// A step size that the integration cannot use, named.
#[derive(Debug, thiserror::Error)]
pub enum OpenLoopError {
    /// The step does not divide the hold period.
    #[error("a physics step of {step_ns} ns does not divide the torque's hold period of {hold_ns} ns: choose a step of hold/k")]
    Step {
        /// The step asked for, ns.
        step_ns: u64,
        /// The hold period, ns.
        hold_ns: u64,
    },
    /// The plant could not be built.
    #[error(transparent)]
    Plant(#[from] super::PlantError),
}

/// How an open-loop integration steps: integer time, as the schedule's.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Stepping {
    /// The torque's hold period, ns.
    pub hold_ns: u64,
    /// Periods integrated.
    pub holds: usize,
    /// The physics step, ns (a divisor of the hold).
    pub step_ns: u64,
    /// Rapier solver substeps per physics step.
    pub substeps: usize,
    /// Holds between samples of q.
    pub sample_every: usize,
}

/// Integrates the arm of `plant` (its contacts left out) from the relative joint angles
/// `q0_rad` at rest for `s.holds` periods of `s.hold_ns`, applying `tau_nm[k]` (one torque per
/// joint, as the plant's actuators apply it) over the k-th period — zero where the sequence is
/// shorter — at physics steps of `s.step_ns` split into `s.substeps` Rapier solver substeps.
pub fn open_loop(
    plant: &PlantParams,
    q0_rad: &[f64],
    tau_nm: &[Vec<f64>],
    s: Stepping,
) -> Result<OpenLoop, OpenLoopError> {
    let Stepping {
        hold_ns,
        holds,
        step_ns,
        substeps,
        sample_every,
    } = s;
    if step_ns == 0 || !hold_ns.is_multiple_of(step_ns) {
        return Err(OpenLoopError::Step { step_ns, hold_ns });
    }
    let steps_per_hold = (hold_ns / step_ns) as usize;
    let mut p = Plant::new(
        plant,
        &Environment::default(),
        q0_rad,
        step_ns as f64 * 1e-9,
        substeps,
        1,
    )?;
    let n = p.joints();
    let every = sample_every.max(1);
    let mut out = OpenLoop {
        t_s: Vec::with_capacity(holds / every + 1),
        q_rad: Vec::with_capacity(holds / every + 1),
        wall_s: 0.0,
    };
    let mut tau = [0.0; MAX_JOINTS];
    for k in 0..=holds {
        if k % every == 0 {
            out.t_s.push(k as f64 * hold_ns as f64 * 1e-9);
            out.q_rad.push(p.state().q_rel_rad[..n].to_vec());
        }
        if k == holds {
            break;
        }
        let start = Instant::now();
        tau.fill(0.0);
        if let Some(row) = tau_nm.get(k) {
            for (t, &v) in tau.iter_mut().zip(row).take(n) {
                *t = v;
            }
        }
        p.actuate(tau, &[]);
        for _ in 0..steps_per_hold {
            p.step();
        }
        out.wall_s += start.elapsed().as_secs_f64();
    }
    Ok(out)
}
