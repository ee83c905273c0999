//! On the 2-DOF arm the N-joint controller is the paper's chain: fed the same encoder registers
//! (or the same true state), it commands the same motor torques as `Controller` configured as
//! the paper's chain, tick by tick, to 1e-12 — with acceleration feedback and with inertia
//! shaping, while the plan moves and the clamp acts — and records the same tip force; with the
//! improved chain (the edge Kalman filter, mid-hold, the edge-rate force filter, the planned
//! Coulomb sign, the contact fallback and its force window) it gives Controller's torques to
//! the filter's rounding, open loop and in closed loop on the model.

use controllers::chain::SerialChain;
use controllers::chain_controller::{
    ChainController, ChainControllerConfig, ChainLaw, ChainMeasurements, ChainTick,
};
use controllers::controller::{ControllerConfig, CoulombSign, Feedback, Measurements};
use controllers::edge_rate::EdgeRateBandwidth;
use controllers::fallback::ContactFallback;
use controllers::impedance::CartesianTarget;
use controllers::kalman::{KalmanConfig, NoEdge};
use controllers::path::{Geometry, Plan, TimeLaw};
use controllers::sensor::{EncoderSample, EncoderSpec};
use controllers::shape::ShapeMethod;
use controllers::task_law::{TaskAxes, TaskReference, TaskTarget};
use controllers::{ArmModel, Controller, EstimatorConfig, JointEstimate, Law, Path};
use nalgebra::Vector2;

const PERIOD_S: f64 = 0.002;
const CLOCK_HZ: u64 = 1_000_000;

fn spec() -> EncoderSpec {
    EncoderSpec {
        pulses_per_rev: 8000,
        clock_hz: CLOCK_HZ,
    }
}

/// A moving plan with Ẋ0 and Ẍ0: quintic segments through two points.
fn path() -> Path {
    Path {
        start: Vector2::new(0.125, -0.36),
        plan: Some(Plan {
            geometry: Geometry::Waypoints {
                points: vec![Vector2::new(0.05, -0.40), Vector2::new(0.15, -0.33)],
                segment_s: 0.8,
            },
            law: TimeLaw::Quintic,
            start_s: 0.2,
        }),
        ..Default::default()
    }
}

fn configs(
    model: &ArmModel,
    feedback: Feedback,
    delay_s: f64,
) -> (ControllerConfig, ChainControllerConfig<2>) {
    let target = CartesianTarget::from_ratios(4.727, [20.0, 75.0], [1.0, 2.0], [0.3, 0.3]);
    let paper = ControllerConfig {
        model: *model,
        law: Law::Cartesian(target),
        acceleration_term: true,
        feed_forward: true,
        encoder: spec(),
        estimator: EstimatorConfig::default(),
        period_s: PERIOD_S,
        force_cutoff_hz: 20.0,
        path: path(),
        shape: ShapeMethod::Paper,
        coulomb_sign: CoulombSign::Estimate,
        observer_hz: None,
        lead_s: 0.0,
        kalman: None,
        output_delay_s: delay_s,
        mid_hold: false,
        feedback,
        momentum_hz: None,
        force_bandwidth: None,
        fallback: None,
        force_window_s: None,
        adapt_coulomb: None,
    };
    let chain = ChainControllerConfig {
        chain: SerialChain::from_arm(model),
        axes: TaskAxes::PLANAR,
        law: ChainLaw::Cartesian(TaskTarget {
            mass_kg: target.mass_kg,
            damping_n_s_m: target.damping_n_s_m,
            stiffness_n_m: target.stiffness_n_m,
        }),
        acceleration_term: true,
        feedback,
        encoder: spec(),
        estimator: EstimatorConfig::default(),
        period_s: PERIOD_S,
        force_cutoff_hz: 20.0,
        output_delay_s: delay_s,
        kalman: None,
        mid_hold: false,
        force_bandwidth: None,
        coulomb_sign: CoulombSign::Estimate,
        fallback: None,
        force_window_s: None,
        momentum_hz: None,
        observer_hz: None,
        lead_s: 0.0,
        adapt_coulomb: None,
        posture: None,
        collision: None,
    };
    (paper, chain)
}

/// The joints' relative angles over time: a swing about a pose near the paper's working point.
fn motion(t: f64) -> [f64; 2] {
    [
        0.35 + 0.25 * (2.1 * t).sin() + 0.05 * (9.0 * t).sin(),
        1.1 + 0.4 * (1.3 * t + 0.4).sin(),
    ]
}

/// Up/down counters latched on the 1 MHz clock: an edge crossed upward at level kΔ leaves count
/// k, downward k − 1 (controllers::sensor).
struct Encoders {
    level: [i64; 2],
    sample: [EncoderSample; 2],
}

impl Encoders {
    fn new(q: [f64; 2]) -> Self {
        let d = spec().pulse_rad();
        let level = q.map(|a| (a / d).floor() as i64);
        let sample = level.map(|l| EncoderSample {
            count: l,
            ..Default::default()
        });
        Self { level, sample }
    }
    fn advance(&mut self, clock: u64, q: [f64; 2]) {
        let d = spec().pulse_rad();
        for i in 0..2 {
            let l = (q[i] / d).floor() as i64;
            while self.level[i] != l {
                let up = l > self.level[i];
                self.level[i] += if up { 1 } else { -1 };
                let s = &mut self.sample[i];
                s.prev_edge_clock = s.last_edge_clock;
                s.prev_edge_dir = s.last_edge_dir;
                s.last_edge_clock = Some(clock);
                s.last_edge_dir = if up { 1 } else { -1 };
                s.count = self.level[i];
            }
        }
    }
}

fn compare(a: &[f64], b: &[f64], scale: f64, what: &str, tick: usize, rel: f64) {
    for (x, y) in a.iter().zip(b) {
        assert!(
            (x - y).abs() <= rel * y.abs().max(scale),
            "{what} at tick {tick}: {a:?} against {b:?}"
        );
    }
}

/// The torques, the clamp and the tip force agree to `rel` (relative, floored at 1 N·m / 1 N).
fn check_to(ours: &ChainTick<2, 2>, paper: &controllers::TickOutput, tick: usize, rel: f64) {
    let (t, f) = ("motor torques", "tip force");
    compare(&ours.tau_cmd_nm, &paper.tau_cmd_nm, 1.0, t, tick, rel);
    assert_eq!(ours.clamped, paper.clamped, "clamp at tick {tick}");
    compare(&ours.force_est_n, &paper.force_est_n, 1.0, f, tick, rel);
}

fn check(ours: &ChainTick<2, 2>, paper: &controllers::TickOutput, tick: usize) {
    check_to(ours, paper, tick, 1e-12);
}

/// The plan on the task's axes, as the chain controller asks it.
fn plan(t_s: f64) -> TaskReference<2> {
    let r = path().at(t_s);
    TaskReference {
        x0: r.x0,
        xd0: r.xd0,
        xdd0: r.xdd0,
    }
}

#[test]
fn fed_the_same_encoders_it_commands_the_paper_chains_torques() {
    for feedback in [Feedback::Acceleration, Feedback::Force] {
        let mut model = ArmModel::paper();
        // A clamp that acts at the start, where the plan and the swing disagree most.
        model.link2.torque_limit_nm = 6.0;
        // An output delay past the period: the residual's torque is two ticks old.
        let (pc, cc) = configs(&model, feedback, 0.003);
        let mut paper = Controller::new(pc).expect("paper chain");
        let mut chain: ChainController<2, 2> = ChainController::new(cc).expect("chain");
        let mut enc = Encoders::new(motion(0.0));
        let per_tick = (PERIOD_S * CLOCK_HZ as f64) as u64;
        let mut clamped = 0;
        for k in 0..1500usize {
            let now = k as u64 * per_tick;
            if k > 0 {
                for c in (now - per_tick + 1)..=now {
                    enc.advance(c, motion(c as f64 * 1e-6));
                }
            }
            let p = paper.tick(now, Measurements::Encoders(&enc.sample));
            let o = chain.tick(now, ChainMeasurements::Encoders(&enc.sample), &plan);
            check(&o, &p, k);
            clamped += usize::from(o.clamped[0]);
        }
        assert!(
            clamped > 0,
            "{feedback:?}: the clamp never acted, so it was not compared"
        );
    }
}

/// The paper's arm with the worlds' Coulomb band (0.02 rad/s), so that the planned sign acts.
fn banded_model() -> ArmModel {
    let mut model = ArmModel::paper();
    model.coulomb_band_rad_s = 0.02;
    model
}

/// The improved chain's edge Kalman filter: a tick with no edge projected into the cell, the
/// disturbance free to follow (PSD 1e5).
fn improved_kalman() -> KalmanConfig {
    KalmanConfig {
        disturbance_psd: 1e5,
        no_edge: NoEdge::Project,
        ..KalmanConfig::default()
    }
}

/// Both controllers, fed the same emulated encoders for `ticks` ticks, compared at every one
/// to `rel`; returns the ticks the clamp acted at and those the fallback blended at (0 < w < 1)
/// or held (w = 0).
fn run_both(
    pc: ControllerConfig,
    cc: ChainControllerConfig<2>,
    ticks: usize,
    rel: f64,
) -> (usize, usize, usize) {
    let mut paper = Controller::new(pc).expect("paper chain");
    let mut chain: ChainController<2, 2> = ChainController::new(cc).expect("chain");
    let mut enc = Encoders::new(motion(0.0));
    let per_tick = (PERIOD_S * CLOCK_HZ as f64) as u64;
    let (mut clamped, mut blended, mut held) = (0, 0, 0);
    for k in 0..ticks {
        let now = k as u64 * per_tick;
        if k > 0 {
            for c in (now - per_tick + 1)..=now {
                enc.advance(c, motion(c as f64 * 1e-6));
            }
        }
        let p = paper.tick(now, Measurements::Encoders(&enc.sample));
        let o = chain.tick(now, ChainMeasurements::Encoders(&enc.sample), &plan);
        check_to(&o, &p, k, rel);
        clamped += usize::from(o.clamped[0]);
        let w = chain.weight();
        blended += usize::from(w > 0.0 && w < 1.0);
        held += usize::from(w == 0.0);
    }
    (clamped, blended, held)
}

#[test]
fn with_the_edge_kalman_filter_it_commands_controllers_torques() {
    let model = ArmModel::paper();
    for feedback in [Feedback::Acceleration, Feedback::Force] {
        let (mut pc, mut cc) = configs(&model, feedback, 0.0015);
        let k = KalmanConfig {
            disturbance_psd: 1e5,
            no_edge: NoEdge::Project,
            ..KalmanConfig::default()
        };
        pc.kalman = Some(k);
        cc.kalman = Some(k);
        // Rounding carried through the filter's recursion (Cholesky against LU, relative
        // against absolute angles; a disturbance PSD of 1e5 makes the filter quick to follow
        // it) wanders up to 1.3e-8 of the torque over the run (measured): judged at 1e-6,
        // 1.5e-5 N·m at the 15.2 N·m clamp, 500 times under the 12-bit D/A's 7.4e-3 N·m step.
        // A flipped decision of the filter (an edge judged held) would show at the N·m level,
        // and dropping its disturbance from θ̈ fails at once.
        run_both(pc, cc, 1500, 1e-6);
    }
}

#[test]
fn with_the_improved_chain_it_commands_controllers_torques() {
    // The improved chain (input::file::IMPROVED_CHAIN) but its contact fallback: the edge
    // Kalman filter (project, PSD 1e5), the mid-hold prediction, inertia shaping by the
    // residual low-passed at 15 % of the edge rate (2–80 Hz), the planned Coulomb sign.
    let model = banded_model();
    let (mut pc, mut cc) = configs(&model, Feedback::Force, 0.0013183);
    let k = improved_kalman();
    let band = EdgeRateBandwidth {
        share: 0.15,
        min_hz: 2.0,
        max_hz: 80.0,
    };
    (pc.kalman, cc.kalman) = (Some(k), Some(k));
    (pc.mid_hold, cc.mid_hold) = (true, true);
    (pc.force_bandwidth, cc.force_bandwidth) = (Some(band), Some(band));
    (pc.coulomb_sign, cc.coulomb_sign) = (CoulombSign::Planned, CoulombSign::Planned);
    // Judged as the filter alone (above): rounding through its recursion, far under the D/A.
    run_both(pc.clone(), cc.clone(), 1500, 1e-6);
    // And with the fallback and its held-contact force window: the whole improved chain. The
    // prescribed swing is no motion the torques drive: the residual sees large "forces" and
    // the detector holds a contact throughout (the paper's law on the stencil's θ̈, and the
    // window's force).
    (pc.fallback, cc.fallback) = (
        Some(ContactFallback::DEFAULT),
        Some(ContactFallback::DEFAULT),
    );
    (pc.force_window_s, cc.force_window_s) = (Some(0.02), Some(0.02));
    let (_, _, held) = run_both(pc.clone(), cc.clone(), 1500, 1e-6);
    assert!(held > 0, "the fallback never held");
    // In closed loop on the model the arm moves free: the detector releases and the blend
    // ramps over to inertia shaping.
    let (blended, free, _) = run_closed(pc, cc, 1500, 1e-6);
    assert!(
        blended > 0 && free > 0,
        "no hand-over: {blended} blended, {free} free"
    );
}

/// The 2-DOF model as the plant, driven by `Controller`'s commands (held over each period,
/// integrated at 10 µs), its encoders fed to both controllers; compared at every tick to `rel`.
/// Returns the ticks the chain controller blended at (0 < w < 1) and ran free at (w = 1), and
/// its model's Coulomb friction per joint at the end.
fn run_closed(
    pc: ControllerConfig,
    cc: ChainControllerConfig<2>,
    ticks: usize,
    rel: f64,
) -> (usize, usize, [f64; 2]) {
    let arm = pc.model;
    let mut paper = Controller::new(pc).expect("paper chain");
    let mut chain: ChainController<2, 2> = ChainController::new(cc).expect("chain");
    let mut th = arm
        .inverse_kinematics(path().start, 1.0)
        .expect("the plan starts in reach");
    let mut thd = Vector2::zeros();
    let rel_of = |th: Vector2<f64>| [th[0], th[1] - th[0]];
    let mut enc = Encoders::new(rel_of(th));
    let per_tick = (PERIOD_S * CLOCK_HZ as f64) as u64;
    let (sub, h) = (10u64, 10e-6);
    let (mut blended, mut free) = (0, 0);
    for k in 0..ticks {
        let now = k as u64 * per_tick;
        let p = paper.tick(now, Measurements::Encoders(&enc.sample));
        let o = chain.tick(now, ChainMeasurements::Encoders(&enc.sample), &plan);
        check_to(&o, &p, k, rel);
        let w = chain.weight();
        blended += usize::from(w > 0.0 && w < 1.0);
        free += usize::from(w == 1.0);
        let q_gen = ArmModel::generalized_force(Vector2::from(p.tau_cmd_nm));
        for c in (1..=per_tick / sub).map(|i| now + i * sub) {
            let rhs = q_gen - arm.viscous() * thd - arm.c_terms(th, thd);
            let thdd = arm.inertia(th).lu().solve(&rhs).expect("I is regular");
            thd += thdd * h;
            th += thd * h;
            enc.advance(c, rel_of(th));
        }
    }
    let cf = [0, 1].map(|i| chain.chain().joints[i].coulomb_nm);
    (blended, free, cf)
}

#[test]
fn with_the_momentum_observer_it_commands_controllers_torques() {
    // Inertia shaping by the momentum observer's F̂ (30 Hz) on the edge Kalman filter, in
    // closed loop on the model, the planned Coulomb sign on.
    let model = banded_model();
    let (mut pc, mut cc) = configs(&model, Feedback::Force, 0.0013183);
    let k = improved_kalman();
    (pc.kalman, cc.kalman) = (Some(k), Some(k));
    (pc.momentum_hz, cc.momentum_hz) = (Some(30.0), Some(30.0));
    (pc.coulomb_sign, cc.coulomb_sign) = (CoulombSign::Planned, CoulombSign::Planned);
    // The observer closes a loop of its own (each command enters the next estimate through
    // the momentum balance), and with inertia shaping on it the two codes' rounding grows in
    // phases and decays again: 1e-13 N·m at first, up to 7e-5 N·m over the run (measured) —
    // a hundredth of the 12-bit D/A's 7.4e-3 N·m step. Judged at a tenth of that step: the
    // arm cannot tell the two apart, and a wrong term (a momentum of the wrong coordinates, a
    // missing Ṁq̇) shows at the N·m level.
    run_closed(pc, cc, 1500, 7.4e-4);
}

#[test]
fn with_the_observer_the_lead_or_coulomb_adaptation_it_commands_controllers_torques() {
    let model = banded_model();
    // The paper's law on the model-based θ̈ observer (20 Hz), then led by 1 ms.
    let (mut pc, mut cc) = configs(&model, Feedback::Acceleration, 0.0015);
    (pc.observer_hz, cc.observer_hz) = (Some(20.0), Some(20.0));
    run_closed(pc.clone(), cc.clone(), 1500, 1e-9);
    (pc.lead_s, cc.lead_s) = (0.001, 0.001);
    run_closed(pc, cc, 1500, 1e-9);
    // The improved chain learning its Coulomb friction online (τ 2 s, above 0.1 rad/s).
    let (mut pc, mut cc) = configs(&model, Feedback::Force, 0.0013183);
    let k = improved_kalman();
    let adapt = controllers::controller::CoulombAdaptation {
        time_constant_s: 2.0,
        min_speed_rad_s: 0.1,
    };
    (pc.kalman, cc.kalman) = (Some(k), Some(k));
    (pc.mid_hold, cc.mid_hold) = (true, true);
    (pc.fallback, cc.fallback) = (
        Some(ContactFallback::DEFAULT),
        Some(ContactFallback::DEFAULT),
    );
    (pc.adapt_coulomb, cc.adapt_coulomb) = (Some(adapt), Some(adapt));
    // The learnt friction is an integrator on the loop: it sums the two codes' rounding, and
    // the closed loop grows it — 1e-14 N·m of torque at tick 160 (when learning starts),
    // 1e-9 at 290, 8e-8 at 357, 1e-6 at 381, 8e-4 by tick 1500 (measured, smoothly: no
    // decision differs). So it is compared over the first 0.68 s, at 1e-6, and must have
    // learnt in them.
    let start = [
        model.link2.coulomb_nm,
        model.link3.map_or(0.0, |l| l.coulomb_nm),
    ];
    let (_, _, cf) = run_closed(pc, cc, 340, 1e-6);
    assert!(
        cf[0] != start[0],
        "the friction was not learnt in the compared span"
    );
}

#[test]
fn fed_the_same_true_state_it_commands_the_paper_chains_torques() {
    let model = ArmModel::paper();
    let (pc, cc) = configs(&model, Feedback::Acceleration, 0.0015);
    let mut paper = Controller::new(pc).expect("paper chain");
    let mut chain: ChainController<2, 2> = ChainController::new(cc).expect("chain");
    let per_tick = (PERIOD_S * CLOCK_HZ as f64) as u64;
    for k in 0..500usize {
        let now = k as u64 * per_tick;
        let t = now as f64 * 1e-6;
        let h = 1e-4;
        let (q, qp, qm) = (motion(t), motion(t + h), motion(t - h));
        let rel: [JointEstimate; 2] = [0, 1].map(|i| JointEstimate {
            q_rad: q[i],
            qd_rad_s: (qp[i] - qm[i]) / (2.0 * h),
            qdd_rad_s2: (qp[i] - 2.0 * q[i] + qm[i]) / (h * h),
        });
        // The 2-DOF controller takes the paper's absolute angles.
        let abs = [rel[0], rel[0] + rel[1]];
        let p = paper.tick(now, Measurements::TrueState(&abs));
        let o = chain.tick(now, ChainMeasurements::TrueState(&rel), &plan);
        check(&o, &p, k);
    }
}

#[test]
fn a_chain_of_another_joint_count_is_refused() {
    let (_, cc) = configs(&ArmModel::paper(), Feedback::Acceleration, 0.0015);
    assert!(ChainController::<3, 2>::new(cc).is_err());
}

/// Both controllers fed the same encoders along `motion` (joint 3's register unused on link 2
/// alone), the chain controller built by `from_planar` from the 2-DOF settings, compared at
/// every tick to `rel`.
fn run_planar<const N: usize>(pc: ControllerConfig, ticks: usize, rel: f64) {
    let cc = ChainControllerConfig::from_planar(&pc).expect("chain settings");
    let mut paper = Controller::new(pc).expect("2-DOF controller");
    let mut chain: ChainController<N, 2> = ChainController::new(cc).expect("chain");
    let mut enc = Encoders::new(motion(0.0));
    let per_tick = (PERIOD_S * CLOCK_HZ as f64) as u64;
    let mut moved = 0.0f64;
    for k in 0..ticks {
        let now = k as u64 * per_tick;
        if k > 0 {
            for c in (now - per_tick + 1)..=now {
                enc.advance(c, motion(c as f64 * 1e-6));
            }
        }
        let p = paper.tick(now, Measurements::Encoders(&enc.sample));
        let o = chain.tick(now, ChainMeasurements::Encoders(&enc.sample), &plan);
        compare(&o.tau_cmd_nm, &p.tau_cmd_nm[..N], 1.0, "motor torques", k, rel);
        assert_eq!(o.clamped[..], p.clamped[..N], "clamp at tick {k}");
        compare(&o.force_est_n, &p.force_est_n, 1.0, "tip force", k, rel);
        moved = moved.max(o.tau_cmd_nm.iter().fold(0.0, |m, t| m.max(t.abs())));
    }
    assert!(moved > 0.1, "the law commanded nothing to compare ({moved} N·m)");
}

/// The 2-DOF settings of `configs` with `law` on `model`.
fn with_law(model: &ArmModel, law: Law, feedback: Feedback) -> ControllerConfig {
    let (mut pc, _) = configs(model, feedback, 0.0015);
    pc.law = law;
    pc
}

/// Link 2 alone, as `link2-step` runs it.
fn link2_model() -> ArmModel {
    let mut m = ArmModel::paper();
    m.link3 = None;
    m
}

fn joint_target() -> controllers::JointTarget {
    controllers::JointTarget {
        inertia_kgm2: 0.2,
        damping_nms_rad: 0.3,
        stiffness_nm_rad: 30.0,
    }
}

#[test]
fn on_link_2_alone_the_chain_runs_the_paper_1dof_law() {
    //! The 1-DOF law (28) on a one-joint chain gives the 2-DOF wing's torque, tip force and
    //! clamp, with acceleration feedback and with inertia shaping.
    for feedback in [Feedback::Acceleration, Feedback::Force] {
        let pc = with_law(&link2_model(), Law::Joint(joint_target()), feedback);
        run_planar::<1>(pc, 1500, 1e-12);
    }
}

#[test]
fn on_link_2_alone_the_improved_chain_runs_as_the_2dof_wing() {
    // link2-step's improved chain: the Kalman filter, mid-hold, force feedback at the edge
    // rate, the fallback and its held-contact window; rounding through the filter's recursion,
    // judged as above.
    let mut pc = with_law(&link2_model(), Law::Joint(joint_target()), Feedback::Force);
    pc.model.coulomb_band_rad_s = 0.02;
    pc.kalman = Some(improved_kalman());
    pc.mid_hold = true;
    pc.output_delay_s = 0.0013183;
    pc.force_bandwidth = Some(EdgeRateBandwidth {
        share: 0.15,
        min_hz: 2.0,
        max_hz: 80.0,
    });
    // The 2-DOF wing signed link 2's Coulomb term by its estimate whatever `coulomb_sign`
    // said; the one controller signs it by the planned q̇0 where asked (a step's q̇0 is 0, so
    // link2-step is unchanged), so the two are compared on the estimate's sign.
    pc.coulomb_sign = CoulombSign::Estimate;
    pc.fallback = Some(ContactFallback::DEFAULT);
    pc.force_window_s = Some(0.02);
    run_planar::<1>(pc.clone(), 1500, 1e-6);
    pc.momentum_hz = Some(30.0);
    run_planar::<1>(pc, 1500, 1e-6);
}

#[test]
fn the_identification_laws_and_no_control_run_as_the_2dof_wing() {
    use controllers::excite::{Excitation, JointExcitation};
    use controllers::identify::{IdJoint, IdentifyTarget};
    let id = |joint| {
        Law::Identify(IdentifyTarget {
            joint,
            spring_nm_rad: 2.0,
            hold_kp_nm_rad: 200.0,
            hold_kd_nms_rad: 4.0,
        })
    };
    run_planar::<1>(with_law(&link2_model(), id(IdJoint::Two), Feedback::Acceleration), 800, 1e-12);
    run_planar::<2>(with_law(&ArmModel::paper(), id(IdJoint::Three), Feedback::Acceleration), 800, 1e-12);
    let stroke = |c: f64, v: f64| JointExcitation {
        center_rad: c,
        half_stroke_rad: 0.3,
        speeds_rad_s: [0.2, 1.0, 0.0, 0.0],
        accel_rad_s2: 4.0,
        kp_nm_rad: 40.0,
        kd_nms_rad: 1.0 + v,
    };
    let ex = Law::Excite(Excitation {
        joints: [stroke(0.3, 0.0), stroke(1.0, 0.5)],
        start_s: 0.2,
    });
    run_planar::<2>(with_law(&ArmModel::paper(), ex, Feedback::Acceleration), 800, 1e-12);
    // No control: both command nothing (compared as equal; nothing to move).
    let pc = with_law(&ArmModel::paper(), Law::None, Feedback::Acceleration);
    let cc = ChainControllerConfig::from_planar(&pc).expect("chain settings");
    let mut chain: ChainController<2, 2> = ChainController::new(cc).expect("chain");
    let o = chain.tick(0, ChainMeasurements::Encoders(&Encoders::new(motion(0.0)).sample), &plan);
    assert_eq!(o.tau_cmd_nm, [0.0; 2]);
}
