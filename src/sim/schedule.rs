//! The schedule of one pass (bevy_ecs), in four named phases run in this order:
//!
//! 1. [`Phase::Control`] — `control_tick`, only when t is a control tick: sample the encoder
//!    registers as they stand at t (every edge up to t is latched), estimate, evaluate the law,
//!    and set the **held** command: the torque is held (zero-order hold) until the next tick.
//!    The actuators' saturation of it is computed here, once per tick ([`Held`]). **This is
//!    where the torque is computed** (in `controllers`; here it is only called).
//! 2. [`Phase::Record`] — `record`, on its own grids: the plant state at t, the latest
//!    estimates and the torque held from t on (a scalar row every `record_ns`, a scene frame
//!    every `scene_ns`).
//! 3. [`Phase::Physics`] — `physics_step`: apply the held torque with the world's loads at t
//!    (`plant.rs`, **where the torque is applied**); one Rapier step, t → t + h; then the
//!    watchdog checks the state reached (finite, joint range, energy books).
//! 4. [`Phase::Sensors`] — `sensor_emulation`: find the encoder edges crossed during the step
//!    (`encoder.rs`, **where encoder edges are made**).
//!
//! The driver ([`super::Simulation`]) then advances the clock, t += h. Phases 3–4 do nothing at
//! the final time, so a run ends with a sample at exactly t_end. Each system checks its own
//! grid from the clock (no run conditions: with physics at a few µs a step, every system the
//! executor visits per pass is measurable, ~45 ns each).
//!
//! The bare-physics replay (the benchmark's baseline) is the same schedule with the control,
//! record and sensor phases left out and `replay_hold` in the control phase: it holds the
//! torques a full run applied, row by row, open loop.

use super::actuation::OutputChain;
use super::control::{ArmControl, ControlOut};
use super::encoder::Encoder;
use super::plant::{loads_at, Joints, Load, Plant};
use super::recorder::{ContactMean, Recorder, RowInputs};
use super::timing::Timing;
use super::watchdog::Watch;
use crate::outcome::CommandTick;
use crate::params::{total_external, RunConfig, Sensing, MAX_JOINTS};
use bevy_ecs::prelude::*;
use bevy_ecs::schedule::{ScheduleLabel, SingleThreadedExecutor};
use controllers::sensor::EncoderSample;
use controllers::JointEstimate;
use std::time::Instant;

/// One pass of the simulation at time t: control, record, physics step, sensors.
#[derive(ScheduleLabel, Debug, Clone, PartialEq, Eq, Hash)]
pub struct Pass;

/// The phases of a pass, in order.
#[derive(SystemSet, Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Phase {
    /// The controller's tick (every control period).
    Control,
    /// Recording the channels.
    Record,
    /// Rapier's step.
    Physics,
    /// The encoders' edges found over the step.
    Sensors,
}

/// The run's checked configuration: read-only for every system.
#[derive(Resource)]
pub struct Config(pub RunConfig);

#[derive(Resource, Debug, Clone)]
pub struct Clock {
    pub t_ns: u64,
    /// When the run ends (earlier than planned once the watchdog has stopped it).
    pub end_ns: u64,
    /// Set by the driver before each pass: t < t_end, so this pass steps the physics (else it
    /// is the final sample at t_end).
    pub stepping: bool,
    pub finished: bool,
}

impl Clock {
    fn on(&self, period_ns: u64) -> bool {
        self.t_ns.is_multiple_of(period_ns)
    }
}

#[derive(Resource)]
pub struct PlantRes(pub Plant);

#[derive(Resource)]
pub struct Encoders(pub Vec<Encoder>);

#[derive(Resource)]
pub struct Ctrl {
    pub controller: ArmControl,
    pub last: ControlOut,
    pub ticks: u64,
    /// Every tick's command and the controller's clamp of it.
    pub commands: Vec<CommandTick>,
}

/// The zero-order hold: the command of the last control tick, held until the next, and the
/// torque the actuators deliver over the coming physics step — with an ideal output chain the
/// command clipped at the joints' limits (computed once per tick), else the chain's output
/// (`actuation.rs`) clipped — and whether it was clipped.
#[derive(Resource, Default)]
pub struct Held {
    pub cmd_nm: Joints<f64>,
    pub applied_nm: Joints<f64>,
    pub clipped: Joints<bool>,
}

impl Held {
    /// The actuators deliver `torque_nm` (the command, or the output chain's): clipped at
    /// their limits, and which joints were clipped — the delivered torque, or the held command
    /// itself (the D/A's full scale is the actuator's range, so with an output chain a command
    /// beyond it is clamped there, before the amplifier).
    fn deliver(&mut self, plant: &Plant, torque_nm: Joints<f64>) {
        self.applied_nm = plant.saturate(torque_nm);
        let cmd_in_range = plant.saturate(self.cmd_nm);
        self.clipped = std::array::from_fn(|i| {
            self.applied_nm[i] != torque_nm[i] || cmd_in_range[i] != self.cmd_nm[i]
        });
    }
}

/// The output chain (computation delay, D/A, amplifier), when the world has one.
#[derive(Resource, Default)]
pub struct Chain(pub Option<OutputChain>);

/// Physics steps in which each joint's command was clipped at its torque limit.
#[derive(Resource, Default)]
pub struct Saturation {
    pub steps: Joints<u64>,
}

/// A buffer for the world's loads at one instant (the step loop allocates nothing).
#[derive(Resource, Default)]
pub struct Loads(pub Vec<Load>);

/// Joint angles and rates at the start of the step.
#[derive(Resource, Default)]
pub struct PrevJoints {
    q_rel_rad: Joints<f64>,
    qd_rel_rad_s: Joints<f64>,
}

/// The torques a full run applied, replayed by the bare-physics schedule: one per record row.
#[derive(Resource)]
pub struct Replay {
    /// One column per joint.
    pub tau_nm: Vec<Vec<f64>>,
}

/// The schedule of a full run, or (`replay`) of the bare-physics replay.
pub fn build(replay: bool) -> Schedule {
    let mut schedule = Schedule::new(Pass);
    schedule.set_executor(SingleThreadedExecutor::new());
    schedule.configure_sets(
        (
            Phase::Control,
            Phase::Record,
            Phase::Physics,
            Phase::Sensors,
        )
            .chain(),
    );
    if replay {
        schedule.add_systems((
            replay_hold.in_set(Phase::Control),
            physics_step.in_set(Phase::Physics),
        ));
    } else {
        schedule.add_systems((
            control_tick.in_set(Phase::Control),
            record.in_set(Phase::Record),
            physics_step.in_set(Phase::Physics),
            sensor_emulation.in_set(Phase::Sensors),
        ));
    }
    schedule
}

#[allow(clippy::too_many_arguments)]
fn control_tick(
    clock: Res<Clock>,
    cfg: Res<Config>,
    mut plant: ResMut<PlantRes>,
    enc: Res<Encoders>,
    mut ctrl: ResMut<Ctrl>,
    mut held: ResMut<Held>,
    mut chain: ResMut<Chain>,
    mut timing: ResMut<Timing>,
) {
    let cfg = &cfg.0;
    if clock.on(cfg.control_ns) {
        let t0 = timing.start();
        let (out, now_clock, samples) = tick(&clock, cfg, &plant.0, &enc.0, &mut ctrl.controller);
        held.cmd_nm = out.tau_cmd_nm;
        match chain.0.as_mut() {
            Some(c) => c.write(clock.t_ns, out.tau_cmd_nm),
            None => held.deliver(&plant.0, out.tau_cmd_nm),
        }
        ctrl.commands.push(CommandTick {
            tau_nm: out.tau_cmd_nm,
            clamped: out.clamped,
            clock: now_clock,
            samples,
        });
        ctrl.last = out;
        ctrl.ticks += 1;
        Timing::add(&mut timing.times.control, t0);
    }
    if let (Some(c), true) = (chain.0.as_mut(), clock.stepping) {
        // The span centred on the step's semi-implicit sub-steps (sim::actuation).
        let sub = plant.0.plan_step() as u64;
        let end = clock.t_ns + cfg.physics_step_ns - cfg.physics_step_ns / (2 * sub.max(1));
        let out = c.mean_until(end);
        held.deliver(&plant.0, out);
    }
}

/// One call of the controller at the clock's time, fed what the world's sensing gives it; with
/// the counter-clock time and the encoder registers it read (the controller's own log).
fn tick(
    clock: &Clock,
    cfg: &RunConfig,
    plant: &Plant,
    enc: &[Encoder],
    controller: &mut ArmControl,
) -> (ControlOut, u64, Joints<EncoderSample>) {
    let now_clock = (clock.t_ns as u128 * cfg.encoder.clock_hz as u128 / 1_000_000_000) as u64;
    let mut samples = [EncoderSample::default(); MAX_JOINTS];
    for (s, e) in samples.iter_mut().zip(enc) {
        *s = e.sample();
    }
    let out = match cfg.sensing {
        Sensing::Encoders | Sensing::ForceSensor => {
            // A force sensor at the tip reads the contact force and the applied loads.
            let force = (cfg.sensing == Sensing::ForceSensor).then(|| {
                let c = plant.state().contact_force_n;
                let ext = total_external(&cfg.external, clock.t_ns as f64 * 1e-9);
                [c[0], c[1] + ext[0], c[2] + ext[1]]
            });
            controller.tick(now_clock, &samples[..enc.len()], None, force)
        }
        Sensing::Reference => {
            let s = plant.state();
            let states: Vec<JointEstimate> = (0..plant.joints().max(2))
                .map(|i| JointEstimate {
                    q_rad: s.q_abs_rad[i],
                    qd_rad_s: s.qd_abs_rad_s[i],
                    qdd_rad_s2: s.qdd_abs_rad_s2[i],
                })
                .collect();
            controller.tick(now_clock, &samples[..enc.len()], Some(&states), None)
        }
    };
    (out, now_clock, samples)
}

/// The replay's control phase: the torque the full run applied at this row, held.
fn replay_hold(clock: Res<Clock>, cfg: Res<Config>, replay: Res<Replay>, mut held: ResMut<Held>) {
    let cfg = &cfg.0;
    let rows = replay.tau_nm.first().map_or(0, Vec::len);
    let per_row = (cfg.record_ns / cfg.physics_step_ns).max(1);
    let row = ((clock.t_ns / cfg.physics_step_ns / per_row) as usize).min(rows.saturating_sub(1));
    let mut tau = [0.0; MAX_JOINTS];
    if rows > 0 {
        for (t, col) in tau.iter_mut().zip(&replay.tau_nm) {
            *t = col[row];
        }
    }
    held.cmd_nm = tau;
    held.applied_nm = tau;
    held.clipped = [false; MAX_JOINTS];
}

#[allow(clippy::too_many_arguments)]
fn record(
    clock: Res<Clock>,
    cfg: Res<Config>,
    plant: Res<PlantRes>,
    enc: Res<Encoders>,
    ctrl: Res<Ctrl>,
    held: Res<Held>,
    mut contact: ResMut<ContactMean>,
    mut rec: ResMut<Recorder>,
    mut timing: ResMut<Timing>,
) {
    let cfg = &cfg.0;
    let (row, scene) = (clock.on(cfg.record_ns), clock.on(cfg.scene_ns));
    if !(row || scene) {
        return;
    }
    let t0 = timing.start();
    let ext = total_external(&cfg.external, clock.t_ns as f64 * 1e-9);
    if row {
        let inputs = RowInputs {
            plant: &plant.0,
            encoders: &enc.0,
            tick: &ctrl.last,
            tau_cmd_nm: held.cmd_nm,
            tau_applied_nm: held.applied_nm,
            clipped: held.clipped,
            external_n: ext,
        };
        rec.record_row(clock.t_ns, &inputs, &mut contact);
    }
    if scene {
        rec.record_scene(clock.t_ns, &plant.0, &ctrl.last, ext);
    }
    Timing::add(&mut timing.times.recording, t0);
}

/// Apply the held torque with the world's loads at t (the plant applies them: `plant.rs`); one
/// Rapier step, t → t + h; then the watchdog's check of the state reached.
#[allow(clippy::too_many_arguments)]
fn physics_step(
    mut clock: ResMut<Clock>,
    cfg: Res<Config>,
    mut plant: ResMut<PlantRes>,
    held: Res<Held>,
    mut loads: ResMut<Loads>,
    mut saturation: ResMut<Saturation>,
    mut prev: ResMut<PrevJoints>,
    mut contact: ResMut<ContactMean>,
    mut timing: ResMut<Timing>,
    watch: Option<ResMut<Watch>>,
) {
    if !clock.stepping {
        return;
    }
    let cfg = &cfg.0;
    let t0 = Instant::now();
    loads_at(&cfg.external, clock.t_ns as f64 * 1e-9, &mut loads.0);
    plant.0.actuate(held.applied_nm, &loads.0);
    for i in 0..plant.0.joints() {
        if held.clipped[i] {
            saturation.steps[i] += 1;
        }
    }
    let s0 = plant.0.state();
    prev.q_rel_rad = s0.q_rel_rad;
    prev.qd_rel_rad_s = s0.qd_rel_rad_s;
    plant.0.step();
    contact.add(plant.0.state());
    timing.times.physics += t0.elapsed();
    if let Some(mut watch) = watch {
        let (t, h) = (clock.t_ns, cfg.physics_step_ns);
        if let Some(end_ns) =
            watch.check(t, h, &plant.0, held.applied_nm, &cfg.external, &mut loads.0)
        {
            clock.end_ns = end_ns;
        }
    }
}

fn sensor_emulation(
    clock: Res<Clock>,
    cfg: Res<Config>,
    plant: Res<PlantRes>,
    prev: Res<PrevJoints>,
    mut enc: ResMut<Encoders>,
    mut timing: ResMut<Timing>,
) {
    if !clock.stepping {
        return;
    }
    let cfg = &cfg.0;
    let t0 = timing.start();
    // With Rapier's solver substeps the inside of a step is a curve, else a line.
    let cubic = cfg.solver_substeps > 1;
    // Piece by piece (one piece unless the step was split near soft contact).
    let h = cfg.physics_step_ns as f64;
    let (mut ta, mut qa, mut va) = (clock.t_ns, prev.q_rel_rad, prev.qd_rel_rad_s);
    for piece in plant.0.pieces() {
        let tb = clock.t_ns + (piece.end_frac * h).round() as u64;
        let (qb, vb) = (piece.q_rel_rad, piece.qd_rel_rad_s);
        for (i, e) in enc.0.iter_mut().enumerate() {
            if cubic {
                e.advance_cubic(ta, qa[i], va[i], tb, qb[i], vb[i]);
            } else {
                e.advance(ta, qa[i], tb, qb[i]);
            }
        }
        (ta, qa, va) = (tb, qb, vb);
    }
    Timing::add(&mut timing.times.sensors, t0);
}
