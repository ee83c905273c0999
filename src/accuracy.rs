//! Accuracy against cost (issue 37, docs/performance.md): a world's plant integrated open loop
//! ([`crate::sim::open_loop`]) over a grid of physics steps and Rapier solver substeps, passive
//! and under the torque sequence the world's own run applied, so that MuJoCo's integrators can
//! be run on the same arm with the same torques (`tests/xcheck/accuracy.py`) and each step's
//! error read against its wall time.
//!
//! The plant here is the world's with its dry friction (Coulomb and stiction) and its contacts
//! off: MuJoCo's frictionloss is a soft constraint of its own, and no contact is the same in
//! both, so what is compared is the rigid-body arm with its viscous friction — the part both
//! integrate by the same equations.

use crate::channels::TAU_APPLIED_NM;
use crate::experiment::{simulate, Case};
use crate::sim::{open_loop, OpenLoop, OpenLoopError, SimError, Stepping};

/// The torque sequence of a world's run: what its actuators applied at the start of each
/// control period, held over the period.
#[derive(Clone, Debug)]
pub struct Sequence {
    /// The hold period (the world's control period), ns.
    pub hold_ns: u64,
    /// One row per period, one torque per joint (chain order), N·m.
    pub tau_nm: Vec<Vec<f64>>,
}

/// Why the sequence could not be taken.
#[derive(Debug, thiserror::Error)]
pub enum AccuracyError {
    /// The world's run failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// An open-loop run could not be set up.
    #[error(transparent)]
    OpenLoop(#[from] OpenLoopError),
    /// The record period does not divide the control period.
    #[error("{world}: rates.record_period_s ({record_ns} ns) must divide the control period ({control_ns} ns) to read the torque at each period's start")]
    Rows {
        /// The world (and case).
        world: String,
        /// Its record period, ns.
        record_ns: u64,
        /// Its control period, ns.
        control_ns: u64,
    },
}

/// Runs `case` as the world runs it and takes its applied torques at each control period.
pub fn recorded_torques(case: &Case) -> Result<Sequence, AccuracyError> {
    let cfg = &case.cfg;
    if cfg.record_ns == 0 || !cfg.control_ns.is_multiple_of(cfg.record_ns) {
        return Err(AccuracyError::Rows {
            world: case.label(),
            record_ns: cfg.record_ns,
            control_ns: cfg.control_ns,
        });
    }
    let out = simulate(cfg, |_| {})?;
    let per = (cfg.control_ns / cfg.record_ns) as usize;
    let first = cfg.plant.first_joint();
    let cols: Vec<&[f64]> = (0..cfg.plant.joints())
        .filter_map(|i| out.trace.channel(TAU_APPLIED_NM.joint(first + i)))
        .collect();
    let rows = out.trace.len().saturating_sub(1) / per;
    let tau_nm = (0..rows)
        .map(|k| cols.iter().map(|c| c[k * per]).collect())
        .collect();
    Ok(Sequence {
        hold_ns: cfg.control_ns,
        tau_nm,
    })
}

/// One point of the curve: a step, a substep count, and its integration.
#[derive(Clone, Debug)]
pub struct Point {
    /// `passive` or `torques`.
    pub case: &'static str,
    /// The physics step, ns.
    pub step_ns: u64,
    /// Rapier solver substeps per step.
    pub substeps: usize,
    /// Whether this is the world's own setting.
    pub world: bool,
    /// The integration.
    pub run: OpenLoop,
}

/// The grid: every physics step hold/2^k for k in 0..=`halvings`, each at every substep count
/// of `substeps`, plus the world's own (step, substeps); passive and under `seq`, for
/// `duration_ns`, q sampled every `sample_every` holds. `case` is the world without its dry
/// friction (`--no-coulomb`).
pub fn curve(
    case: &Case,
    seq: &Sequence,
    halvings: u32,
    substeps: &[usize],
    duration_ns: u64,
    sample_every: usize,
) -> Result<Vec<Point>, AccuracyError> {
    let cfg = &case.cfg;
    let mut plant = cfg.plant.clone();
    plant.breakaway_nm = [None; 2];
    let q0 = cfg.q0_joint_rad();
    let own = (cfg.physics_step_ns, cfg.solver_substeps);
    let mut grid: Vec<(u64, usize)> = (0..=halvings)
        .flat_map(|k| substeps.iter().map(move |&s| (seq.hold_ns >> k, s)))
        .collect();
    if !grid.contains(&own) {
        grid.push(own);
    }
    let holds = (duration_ns / seq.hold_ns) as usize;
    let mut out = Vec::new();
    for (name, tau) in [("passive", &[][..]), ("torques", &seq.tau_nm[..])] {
        for &(step_ns, substeps) in &grid {
            let s = Stepping {
                hold_ns: seq.hold_ns,
                holds,
                step_ns,
                substeps,
                sample_every,
            };
            out.push(Point {
                case: name,
                step_ns,
                substeps,
                world: (step_ns, substeps) == own,
                run: open_loop(&plant, &q0, tau, s)?,
            });
        }
    }
    Ok(out)
}
