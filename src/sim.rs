//! The simulation schedule (bevy_ecs), run single-threaded from an exclusive driver loop.
//!
//! Time is integer nanoseconds. One pass of the [`Substep`] schedule at time t does, in order:
//!
//! 1. `control_tick` — only when t is a control tick: sample the encoder registers as they
//!    stand at t (every edge up to t is latched), estimate, compute the law, and set the
//!    **held** torque command. It is held (zero-order hold) until the next tick. **This is where
//!    the torque is computed** (in `controllers`; here it is only called).
//! 2. `record` — on its own grids: the plant state at t, the latest estimates, and the torque
//!    held from t on (a scalar row every `record_ns`, a scene frame every `scene_ns`).
//! 3. `physics_step` — saturate the held command and apply it, with the world's external forces
//!    at t (`plant.rs`, where the torque is applied); one Rapier step, t → t + h; then the
//!    watchdog checks the state reached (finite, joint range, energy books).
//! 4. `sensor_emulation` — find the encoder edges crossed during the step (`encoder.rs`).
//!
//! The driver ([`Simulation::step`]) then advances the clock, t += h. Steps 3–4 are skipped at
//! the final time, so the run ends with a sample at exactly t_end. Each system checks its own
//! grid from the clock (no run conditions: with physics at a few µs per step, every extra
//! system the executor visits per pass is measurable).

use crate::config::{ExternalForce, RunConfig};
use crate::encoder::Encoder;
use crate::plant::{Load, Plant, PlantError};
use crate::trace::{SceneFrame, Trace};
use crate::world::Sensing as SensingMode;
use bevy_ecs::prelude::*;
use bevy_ecs::schedule::{ScheduleLabel, SingleThreadedExecutor};
use controllers::controller::Sensing;
use controllers::sensor::EncoderSample;
use controllers::{Controller, ControllerError, JointEstimate, TickOutput};
use std::time::{Duration, Instant};

#[derive(ScheduleLabel, Debug, Clone, PartialEq, Eq, Hash)]
pub struct Substep;

#[derive(Resource, Debug, Clone)]
pub struct Clock {
    pub t_ns: u64,
    pub substep_ns: u64,
    pub control_ns: u64,
    pub record_ns: u64,
    pub scene_ns: u64,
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
    pub controller: Controller,
    pub sensing: SensingMode,
    pub clock_hz: u64,
    pub last: TickOutput,
    pub ticks: u64,
}

/// Physics steps in which each joint's command was clipped at its torque limit.
#[derive(Resource, Default)]
pub struct Saturation {
    pub steps: [u64; 2],
}

/// The world's applied forces, and a buffer for their values at one instant.
#[derive(Resource)]
pub struct Loads {
    pub forces: Vec<ExternalForce>,
    now: Vec<Load>,
}

#[derive(Resource)]
pub struct Recorder {
    pub trace: Trace,
    pub scene: Vec<SceneFrame>,
    pub joints: usize,
    pub pendulum: bool,
    row: Vec<f64>,
}

/// Passes per timed pass: see [`Timing`].
pub const TIMING_SAMPLE: u32 = 8;

/// Wall time spent per stage. The physics step is timed on every pass; the small stages
/// (sensors, control, recording) are estimated from a sample of the passes: each pass is timed
/// with probability 1/[`TIMING_SAMPLE`] (a fixed-seed xorshift, so the sample neither lines up
/// with the control, record or scene grids nor changes from run to run), and a timed pass
/// counts [`TIMING_SAMPLE`]-fold. Timing every stage of every pass would take eight clock reads
/// (~25 ns each) per 2 ms physics step of a few µs; a sampled physics step would be too noisy
/// (its cost varies tenfold between free motion and a split contact step).
#[derive(Resource, Debug, Clone, Copy)]
pub struct Timing {
    pub physics: Duration,
    pub sensors: Duration,
    pub control: Duration,
    pub recording: Duration,
    /// This pass is timed.
    sampled: bool,
    rng: u64,
}

impl Default for Timing {
    fn default() -> Self {
        Self {
            physics: Duration::ZERO,
            sensors: Duration::ZERO,
            control: Duration::ZERO,
            recording: Duration::ZERO,
            sampled: false,
            rng: 0x9E37_79B9_7F4A_7C15,
        }
    }
}

impl Timing {
    /// Draws whether the coming pass is timed.
    fn next_pass(&mut self) {
        let mut x = self.rng;
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        self.rng = x;
        self.sampled = x.is_multiple_of(u64::from(TIMING_SAMPLE));
    }

    /// The start of a stage, if this pass is timed.
    fn start(&self) -> Option<Instant> {
        self.sampled.then(Instant::now)
    }

    /// Adds a timed stage's wall time, scaled up for the passes not timed.
    fn add(stage: &mut Duration, start: Option<Instant>) {
        if let Some(t0) = start {
            *stage += t0.elapsed() * TIMING_SAMPLE;
        }
    }
}

#[derive(Debug, thiserror::Error)]
pub enum SimError {
    #[error(transparent)]
    Plant(#[from] PlantError),
    #[error("controller: {0}")]
    Controller(#[from] ControllerError),
}

/// The channel names recorded for a plant with `joints` joints (and a pendulum).
pub fn channel_names(joints: usize, pendulum: bool) -> Vec<String> {
    let js: Vec<u32> = if joints == 2 { vec![2, 3] } else { vec![2] };
    let mut names = Vec::new();
    for (prefix, leaf) in [
        ("plant", "q_rad"),
        ("plant", "qd_rad_s"),
        ("plant", "qdd_rad_s2"),
        ("sensor", "count"),
        ("estimate", "q_rad"),
        ("estimate", "qd_rad_s"),
        ("estimate", "qdd_rad_s2"),
        ("control", "tau_cmd_nm"),
        ("plant", "tau_applied_nm"),
        ("plant", "saturated"),
    ] {
        for j in &js {
            names.push(format!("{prefix}/joint{j}/{leaf}"));
        }
    }
    for v in [
        "plant/tip/pos_m",
        "control/x0_m",
        "plant/external/force_n",
        "estimate/external/force_n",
    ] {
        names.push(format!("{v}:y"));
        names.push(format!("{v}:z"));
    }
    names.push("plant/contact/normal_force_n".into());
    names.push("plant/contact/point_m:y".into());
    names.push("plant/contact/point_m:z".into());
    names.push("estimate/surface/path_m:y".into());
    names.push("estimate/surface/path_m:z".into());
    if pendulum {
        names.push("plant/pendulum/angle_rad".into());
        names.push("plant/pendulum/rate_rad_s".into());
    }
    names
}

fn control_tick(
    clock: Res<Clock>,
    plant: Res<PlantRes>,
    enc: Res<Encoders>,
    mut ctrl: ResMut<Ctrl>,
    mut timing: ResMut<Timing>,
) {
    if !clock.on(clock.control_ns) {
        return;
    }
    let t0 = timing.start();
    let now_tick = (clock.t_ns as u128 * ctrl.clock_hz as u128 / 1_000_000_000) as u64;
    let out = match ctrl.sensing {
        SensingMode::Paper => {
            let mut samples = [EncoderSample::default(); 2];
            for (s, e) in samples.iter_mut().zip(&enc.0) {
                *s = e.sample();
            }
            ctrl.controller
                .tick(now_tick, Sensing::Encoders(&samples[..enc.0.len()]))
        }
        SensingMode::Reference => {
            let s = plant.0.state();
            let states: Vec<JointEstimate> = (0..2)
                .map(|i| JointEstimate {
                    q_rad: s.q_rad[i],
                    qd_rad_s: s.qd_rad_s[i],
                    qdd_rad_s2: s.qdd_rad_s2[i],
                })
                .collect();
            ctrl.controller.tick(now_tick, Sensing::Reference(&states))
        }
    };
    ctrl.last = out;
    ctrl.ticks += 1;
    Timing::add(&mut timing.control, t0);
}

#[allow(clippy::too_many_arguments)]
fn record(
    clock: Res<Clock>,
    plant: Res<PlantRes>,
    enc: Res<Encoders>,
    ctrl: Res<Ctrl>,
    loads: Res<Loads>,
    mut contact: ResMut<ContactMean>,
    mut rec: ResMut<Recorder>,
    mut timing: ResMut<Timing>,
) {
    let (row, scene) = (clock.on(clock.record_ns), clock.on(clock.scene_ns));
    if !(row || scene) {
        return;
    }
    let t0 = timing.start();
    let ext = total_external(&loads.forces, clock.t_ns as f64 * 1e-9);
    if row {
        record_row(
            clock.t_ns,
            &plant.0,
            &enc.0,
            &ctrl.last,
            ext,
            &mut contact,
            &mut rec,
        );
    }
    if scene {
        record_scene(clock.t_ns, &plant.0, &ctrl.last, ext, &mut rec);
    }
    Timing::add(&mut timing.recording, t0);
}

/// One scalar row at `t_ns`, in [`channel_names`] order.
fn record_row(
    t_ns: u64,
    plant: &Plant,
    enc: &[Encoder],
    o: &TickOutput,
    ext: [f64; 2],
    contact: &mut ContactMean,
    rec: &mut Recorder,
) {
    let s = plant.state();
    let n = rec.joints;
    let tau_applied = plant.saturate(o.tau_cmd_nm);
    let mut row = std::mem::take(&mut rec.row);
    row.clear();
    let per_joint: [&dyn Fn(usize) -> f64; 10] = [
        &|i| s.q_rad[i],
        &|i| s.qd_rad_s[i],
        &|i| s.qdd_rad_s2[i],
        &|i| enc[i].sample().count as f64,
        &|i| o.estimate[i].q_rad,
        &|i| o.estimate[i].qd_rad_s,
        &|i| o.estimate[i].qdd_rad_s2,
        &|i| o.tau_cmd_nm[i],
        &|i| tau_applied[i],
        &|i| f64::from(u8::from(tau_applied[i] != o.tau_cmd_nm[i])),
    ];
    for f in per_joint {
        for i in 0..n {
            row.push(f(i));
        }
    }
    row.extend_from_slice(&s.tip_m);
    row.extend_from_slice(&[o.reference.x0[0], o.reference.x0[1]]);
    let (contact_f, contact_n, contact_p) = contact.take();
    row.extend_from_slice(&[ext[0] + contact_f[0], ext[1] + contact_f[1]]);
    row.extend_from_slice(&o.force_est_n);
    row.push(contact_n);
    row.extend_from_slice(&contact_p);
    row.extend_from_slice(&o.surface_point_m);
    if rec.pendulum {
        row.push(s.pendulum_angle_rad);
        row.push(s.pendulum_rate_rad_s);
    }
    rec.trace.push(t_ns, &row);
    rec.row = row;
}

/// One scene frame at `t_ns`.
fn record_scene(t_ns: u64, plant: &Plant, o: &TickOutput, ext: [f64; 2], rec: &mut Recorder) {
    let s = plant.state();
    rec.scene.push(SceneFrame {
        t_ns,
        links: plant.link_segments(),
        x0_m: [o.reference.x0[0], o.reference.x0[1]],
        tip_m: s.tip_m,
        force_true_n: [ext[0] + s.contact_force_n[0], ext[1] + s.contact_force_n[1]],
        force_est_n: o.force_est_n,
        bob_m: plant.bob_m(),
        surface_point_m: o.surface_point_m,
    });
}

/// The world's applied forces at `t_s`, as the plant takes them: body, point, (Fy, Fz).
/// Written into `out` (cleared first), so the step loop allocates nothing.
pub fn loads_at(loads: &[ExternalForce], t_s: f64, out: &mut Vec<Load>) {
    out.clear();
    out.extend(loads.iter().map(|l| (l.body, l.at_m, l.at(t_s))));
}

/// Sum of the world's applied forces at `t_s`, (Fy, Fz).
pub fn total_external(loads: &[ExternalForce], t_s: f64) -> [f64; 2] {
    loads.iter().fold([0.0; 2], |acc, l| {
        let f = l.at(t_s);
        [acc[0] + f[0], acc[1] + f[1]]
    })
}

/// Joint angles and rates at the start of the step, and whether the step's inside is a curve
/// (Rapier's internal substeps) or a line (one semi-implicit Euler step).
#[derive(Resource, Default)]
struct PrevJoints {
    q_rad: [f64; 2],
    v_rad_s: [f64; 2],
    cubic: bool,
}

/// Contact force averaged over the physics steps since the last record: the impulse over the
/// record period divided by its length. A rigid contact's per-step impulse alternates from step
/// to step; its mean over the interval is the force the interval saw.
#[derive(Resource, Default)]
pub struct ContactMean {
    steps: u32,
    force: [f64; 2],
    normal: f64,
    weighted_point: [f64; 2],
}

impl ContactMean {
    fn add(&mut self, s: &crate::plant::PlantState) {
        self.steps += 1;
        self.force[0] += s.contact_force_n[0];
        self.force[1] += s.contact_force_n[1];
        self.normal += s.contact_normal_n;
        if s.contact_normal_n > 0.0 {
            self.weighted_point[0] += s.contact_normal_n * s.contact_point_m[0];
            self.weighted_point[1] += s.contact_normal_n * s.contact_point_m[1];
        }
    }

    /// (force, normal force, point) averaged since the last call; resets.
    fn take(&mut self) -> ([f64; 2], f64, [f64; 2]) {
        let n = f64::from(self.steps.max(1));
        let point = if self.normal > 0.0 {
            [
                self.weighted_point[0] / self.normal,
                self.weighted_point[1] / self.normal,
            ]
        } else {
            [f64::NAN; 2]
        };
        let out = (
            [self.force[0] / n, self.force[1] / n],
            self.normal / n,
            point,
        );
        *self = Self::default();
        out
    }
}

/// Step 3: apply the held command, saturated, with the world's loads at t (the plant applies
/// them: `plant.rs`); one Rapier step, t → t + h; then the watchdog's check of the state
/// reached.
#[allow(clippy::too_many_arguments)]
fn physics_step(
    mut clock: ResMut<Clock>,
    mut plant: ResMut<PlantRes>,
    ctrl: Res<Ctrl>,
    mut loads: ResMut<Loads>,
    mut saturation: ResMut<Saturation>,
    mut prev: ResMut<PrevJoints>,
    mut contact: ResMut<ContactMean>,
    mut timing: ResMut<Timing>,
    mut watch: ResMut<Watch>,
) {
    if !clock.stepping {
        return;
    }
    let t0 = Instant::now();
    let Loads { forces, now } = &mut *loads;
    loads_at(forces, clock.t_ns as f64 * 1e-9, now);
    let cmd = ctrl.last.tau_cmd_nm;
    let tau = plant.0.actuate(cmd, now);
    for i in 0..2 {
        if tau[i] != cmd[i] {
            saturation.steps[i] += 1;
        }
    }
    let s0 = plant.0.state();
    prev.q_rad = s0.joint_rad;
    prev.v_rad_s = s0.joint_vel_rad_s;
    plant.0.step();
    contact.add(plant.0.state());
    timing.physics += t0.elapsed();
    if let Some(end_ns) = watch.check(clock.t_ns, clock.substep_ns, &plant.0, tau, &mut loads) {
        clock.end_ns = end_ns;
    }
}

fn sensor_emulation(
    clock: Res<Clock>,
    plant: Res<PlantRes>,
    prev: Res<PrevJoints>,
    mut enc: ResMut<Encoders>,
    mut timing: ResMut<Timing>,
) {
    if !clock.stepping {
        return;
    }
    let t0 = timing.start();
    // Piece by piece (one piece unless the step was split in soft contact).
    let h = clock.substep_ns as f64;
    let (mut ta, mut qa, mut va) = (clock.t_ns, prev.q_rad, prev.v_rad_s);
    for &(frac, qb, vb) in plant.0.pieces() {
        let tb = clock.t_ns + (frac * h).round() as u64;
        for (i, e) in enc.0.iter_mut().enumerate() {
            if prev.cubic {
                e.advance_cubic(ta, qa[i], va[i], tb, qb[i], vb[i]);
            } else {
                e.advance(ta, qa[i], tb, qb[i]);
            }
        }
        (ta, qa, va) = (tb, qb, vb);
    }
    Timing::add(&mut timing.sensors, t0);
}

/// Set by a Ctrl-C handler: the run stops at the next physics step as if it had faulted.
pub static INTERRUPT: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

/// Why a run stopped before its end.
#[derive(Clone, Debug, PartialEq)]
pub enum FaultKind {
    NonFinite,
    JointRange {
        joint: u8,
        angle_rad: f64,
        limit_rad: f64,
    },
    /// The arm and pendulum gained more energy than the motors and loads put in.
    EnergyGrowth {
        gain_j: f64,
        input_j: f64,
    },
    Interrupted,
}

#[derive(Clone, Debug, PartialEq)]
pub struct Fault {
    pub t_s: f64,
    pub kind: FaultKind,
    /// The plant's state when it stopped, in words.
    pub state: String,
}

impl std::fmt::Display for Fault {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let what = match &self.kind {
            FaultKind::NonFinite => "the plant's state is not finite".to_string(),
            FaultKind::JointRange { joint, angle_rad, limit_rad } => format!(
                "joint {joint} left its range: {angle_rad:.4} rad beyond ±{limit_rad:.4} rad (plant.joint_range_rad)"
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

/// Energy bookkeeping and limits for the watchdog.
#[derive(Resource)]
struct Watch {
    e0_j: Option<f64>,
    input_j: f64,
    abs_input_j: f64,
    range_rad: [f64; 2],
    fault: Option<Fault>,
    /// Largest energy − start − input seen, and that slack at the time.
    max_excess_j: f64,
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
    fn check(
        &mut self,
        t_ns: u64,
        h_ns: u64,
        p: &Plant,
        tau_applied_nm: [f64; 2],
        loads: &mut Loads,
    ) -> Option<u64> {
        if self.fault.is_some() {
            return None;
        }
        let s = p.state();
        let t_end_ns = t_ns + h_ns;
        let t_s = t_end_ns as f64 * 1e-9;
        let h = h_ns as f64 * 1e-9;
        let Loads { forces, now } = loads;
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
        let finite = s
            .joint_rad
            .iter()
            .chain(&s.joint_vel_rad_s)
            .chain(&s.tip_m)
            .all(|v| v.is_finite())
            && e.is_finite()
            && s.pendulum_angle_rad.is_finite();
        let kind = if !finite {
            FaultKind::NonFinite
        } else if let Some(i) = (0..n).find(|&i| s.joint_rad[i].abs() > self.range_rad[i]) {
            FaultKind::JointRange {
                joint: i as u8 + 2,
                angle_rad: s.joint_rad[i],
                limit_rad: self.range_rad[i],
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
                &s.joint_rad[..n],
                &s.joint_vel_rad_s[..n],
                s.tip_m,
                e,
                e0
            ),
        });
        Some(t_end_ns)
    }
}

/// Everything a run produced.
pub struct RunOutput {
    pub trace: Trace,
    pub scene: Vec<SceneFrame>,
    pub timing: Timing,
    pub wall: Duration,
    pub control_ticks: u64,
    pub physics_steps: u64,
    pub encoder_edges: Vec<u64>,
    pub saturated_steps: [u64; 2],
    pub joints: usize,
    /// Why the run stopped early, if it did (the trace ends there).
    pub fault: Option<Fault>,
    /// The energy books: the largest excess of (energy − start − work put in) over the run, and
    /// the total |work| exchanged, J.
    pub max_energy_excess_j: f64,
    pub work_exchanged_j: f64,
}

/// A simulation ready to run: the ECS world and its schedule.
pub struct Simulation {
    world: World,
    schedule: Schedule,
}

impl Simulation {
    pub fn new(cfg: &RunConfig) -> Result<Self, SimError> {
        let dt_s = cfg.substep_ns as f64 * 1e-9;
        let plant = Plant::new(
            &cfg.plant,
            &cfg.env,
            cfg.q0_rad,
            dt_s,
            cfg.solver_iterations,
            cfg.contact_substeps,
        )?;
        let joints = plant.joints();
        let enc = plant.state().joint_rad[..joints]
            .iter()
            .map(|&q| Encoder::new(cfg.encoder, q))
            .collect();
        let controller = Controller::new(cfg.controller.clone())?;
        let mut world = World::new();
        world.insert_resource(Clock {
            t_ns: 0,
            substep_ns: cfg.substep_ns,
            control_ns: cfg.control_ns,
            record_ns: cfg.record_ns,
            scene_ns: cfg.scene_ns,
            end_ns: cfg.duration_ns,
            stepping: false,
            finished: false,
        });
        world.insert_resource(PlantRes(plant));
        world.insert_resource(Encoders(enc));
        world.insert_resource(Ctrl {
            controller,
            sensing: cfg.sensing,
            clock_hz: cfg.encoder.clock_hz,
            last: TickOutput::default(),
            ticks: 0,
        });
        world.insert_resource(Saturation::default());
        world.insert_resource(Loads {
            forces: cfg.external.clone(),
            now: Vec::with_capacity(cfg.external.len()),
        });
        let pendulum = cfg.env.pendulum.is_some();
        let names = channel_names(joints, pendulum);
        // Room for every row and frame of the run up front (the columns never reallocate).
        let rows = (cfg.duration_ns / cfg.record_ns + 1) as usize;
        let frames = (cfg.duration_ns / cfg.scene_ns + 1) as usize;
        world.insert_resource(Recorder {
            row: Vec::with_capacity(names.len()),
            trace: Trace::with_capacity(names, rows),
            scene: Vec::with_capacity(frames),
            joints,
            pendulum,
        });
        world.insert_resource(Timing::default());
        world.insert_resource(PrevJoints {
            cubic: cfg.solver_iterations > 1,
            ..Default::default()
        });
        world.insert_resource(ContactMean::default());
        world.insert_resource(Watch {
            e0_j: None,
            input_j: 0.0,
            abs_input_j: 0.0,
            range_rad: cfg.plant.joint_range_rad,
            fault: None,
            max_excess_j: 0.0,
        });
        let mut schedule = Schedule::new(Substep);
        schedule.set_executor(SingleThreadedExecutor::new());
        schedule.add_systems((control_tick, record, physics_step, sensor_emulation).chain());
        Ok(Self { world, schedule })
    }

    /// Simulated time now, ns.
    pub fn t_ns(&self) -> u64 {
        self.world.resource::<Clock>().t_ns
    }

    /// When the run ends, ns (earlier than planned once it has faulted).
    pub fn end_ns(&self) -> u64 {
        self.world.resource::<Clock>().end_ns
    }

    /// Runs one pass of the schedule and advances the clock by one substep; false once the
    /// run is over (the pass at t_end only samples).
    pub fn step(&mut self) -> bool {
        let mut clock = self.world.resource_mut::<Clock>();
        if clock.finished {
            return false;
        }
        clock.stepping = clock.t_ns < clock.end_ns;
        self.world.resource_mut::<Timing>().next_pass();
        self.schedule.run(&mut self.world);
        let mut clock = self.world.resource_mut::<Clock>();
        if clock.stepping {
            clock.t_ns += clock.substep_ns;
        } else {
            clock.finished = true;
        }
        !clock.finished
    }

    /// What has been recorded so far: the scalar rows and the scene frames (for streaming).
    pub fn recorded(&self) -> Option<(&Trace, &[SceneFrame])> {
        self.world
            .get_resource::<Recorder>()
            .map(|r| (&r.trace, r.scene.as_slice()))
    }

    /// Runs to the end, calling `progress(&self)` every `every` substeps.
    pub fn run(mut self, every: u64, mut progress: impl FnMut(&Self)) -> RunOutput {
        let start = Instant::now();
        let mut n = 0u64;
        while self.step() {
            n += 1;
            if every > 0 && n.is_multiple_of(every) {
                progress(&self);
            }
        }
        let wall = start.elapsed();
        self.finish(n, wall)
    }

    fn finish(mut self, physics_steps: u64, wall: Duration) -> RunOutput {
        let rec = self.world.remove_resource::<Recorder>();
        let timing = *self.world.resource::<Timing>();
        let ctrl = self.world.resource::<Ctrl>();
        let control_ticks = ctrl.ticks;
        let encoder_edges = self
            .world
            .resource::<Encoders>()
            .0
            .iter()
            .map(Encoder::edges)
            .collect();
        let saturated_steps = self.world.resource::<Saturation>().steps;
        let watch = self.world.resource::<Watch>();
        let (fault, max_energy_excess_j, work_exchanged_j) =
            (watch.fault.clone(), watch.max_excess_j, watch.abs_input_j);
        let (trace, scene, joints) = match rec {
            Some(r) => (r.trace, r.scene, r.joints),
            None => (Trace::default(), Vec::new(), 0),
        };
        RunOutput {
            trace,
            scene,
            timing,
            wall,
            control_ticks,
            physics_steps,
            encoder_edges,
            saturated_steps,
            joints,
            fault,
            max_energy_excess_j,
            work_exchanged_j,
        }
    }
}
