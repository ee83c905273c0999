//! What a run produced ([`RunOutput`]): its recorded channels and scene, its counters, the
//! wall time each stage took, and why it stopped early if it did ([`Fault`]).

use crate::channels::{SceneFrame, Trace};
use crate::params::MAX_JOINTS;
use std::time::Duration;

/// Wall time spent per stage of the schedule (see `sim::timing` for how it is sampled).
#[derive(Debug, Clone, Copy, Default)]
pub struct StageTimes {
    /// Rapier's steps.
    pub physics: Duration,
    /// The encoder emulation.
    pub sensors: Duration,
    /// The controller.
    pub control: Duration,
    /// Recording the channels and the scene.
    pub recording: Duration,
}

/// Why a run stopped before its end.
#[derive(Clone, Debug, PartialEq)]
pub enum FaultKind {
    /// A state or a torque went NaN or infinite.
    NonFinite,
    /// A joint left its range (`plant.joint_range_rad`).
    JointRange {
        /// Its number (1–3 on the paper's arms, 1…N from the base on a URDF arm).
        joint: u8,
        /// Its encoder coordinate, rad.
        angle_rad: f64,
        /// The range (lower, upper), rad.
        range_rad: [f64; 2],
    },
    /// The arm and pendulum gained more energy than the motors and loads put in.
    EnergyGrowth {
        /// The energy gained beyond the work put in, J.
        gain_j: f64,
        /// The work the motors and loads put in, J.
        input_j: f64,
    },
    /// The user pressed Ctrl-C.
    Interrupted,
}

/// How and when a run stopped early.
#[derive(Clone, Debug, PartialEq)]
pub struct Fault {
    /// When, s.
    pub t_s: f64,
    /// Why.
    pub kind: FaultKind,
    /// The plant's state when it stopped, in words.
    pub state: String,
}

impl std::fmt::Display for Fault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let what = match &self.kind {
            FaultKind::NonFinite => "the plant's state is not finite".to_string(),
            FaultKind::JointRange { joint, angle_rad, range_rad: [lo, hi] } if *lo == -*hi => format!(
                "joint {joint} left its range: {angle_rad:.4} rad beyond ±{hi:.4} rad (plant.joint_range_rad)"
            ),
            FaultKind::JointRange { joint, angle_rad, range_rad: [lo, hi] } => format!(
                "joint {joint} left its range: {angle_rad:.4} rad outside [{lo:.4}, {hi:.4}] rad (the URDF's <limit>)"
            ),
            FaultKind::EnergyGrowth { gain_j, input_j } => format!(
                "energy grew by {gain_j:.4} J more than the {input_j:.4} J the motors and loads put in"
            ),
            FaultKind::Interrupted => "interrupted (Ctrl-C)".to_string(),
        };
        write!(
            f,
            "stopped at t = {:.4} s: {what}; state: {}",
            self.t_s, self.state
        )
    }
}

/// What the controller commanded at one control tick: the torque it held, and whether its own
/// clamp (the model's torque limits) cut the law's torque down to it.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CommandTick {
    /// The commanded torque per motor (chain order, the arm's joints first), N·m.
    pub tau_nm: [f64; MAX_JOINTS],
    /// Whether the controller's own clamp cut it, per motor.
    pub clamped: [bool; MAX_JOINTS],
    /// The counter-clock time of the tick (in clock counts, not control ticks) and the encoder
    /// registers the controller read there (its own log; the least-squares identification works
    /// on it).
    pub clock: u64,
    /// The encoder registers at that tick (count, last edge's time and direction).
    pub samples: [controllers::sensor::EncoderSample; MAX_JOINTS],
}

/// Everything a run produced.
pub struct RunOutput {
    /// The scalar channels.
    pub trace: Trace,
    /// The 3D scene's frames.
    pub scene: Vec<SceneFrame>,
    /// Wall time per stage.
    pub timing: StageTimes,
    /// The run's wall time.
    pub wall: Duration,
    /// Control ticks run.
    pub control_ticks: u64,
    /// Physics steps run.
    pub physics_steps: u64,
    /// Encoder edges per joint.
    pub encoder_edges: Vec<u64>,
    /// Physics steps at which each actuator clipped the torque (chain order).
    pub saturated_steps: [u64; MAX_JOINTS],
    /// Every control tick's command, in order (the torque-quality figures are computed from
    /// these: `analysis::torque`).
    pub commands: Vec<CommandTick>,
    /// Joints the controller drives (1 or 2; 3 with axis 1 active).
    pub joints: usize,
    /// The paper's number of the first of them: 2, or 1 with axis 1 active.
    pub first_joint: usize,
    /// The controller model's Coulomb friction per motor at the end of the run (what the
    /// online adaptation learnt, `estimator.adapt_coulomb_tau_s`; else the model's own), chain
    /// order.
    pub model_coulomb_end_nm: [f64; MAX_JOINTS],
    /// Why the run stopped early, if it did (the trace ends there).
    pub fault: Option<Fault>,
    /// The energy books: the largest excess of (energy − start − work put in) over the run, and
    /// the total |work| exchanged, J.
    pub max_energy_excess_j: f64,
    /// The total |work| exchanged, J.
    pub work_exchanged_j: f64,
}

impl RunOutput {
    /// Control ticks at which the controller's own clamp (its model's torque limits) cut the
    /// law's torque, per motor.
    pub fn clamped_ticks(&self) -> [u64; MAX_JOINTS] {
        std::array::from_fn(|j| self.commands.iter().filter(|t| t.clamped[j]).count() as u64)
    }

    /// Every clip of the run: physics steps the actuators saturated plus ticks the controller
    /// clamped, every motor. Zero means the law's torque reached the joints as computed.
    pub fn clipped(&self) -> u64 {
        let c = self.clamped_ticks();
        self.saturated_steps.iter().sum::<u64>() + c.iter().sum::<u64>()
    }
}
