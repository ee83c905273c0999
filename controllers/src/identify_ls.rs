//! Identification by least squares on the rigid-body dynamics over an exciting trajectory
//! ([`crate::excite`]), in its integral (momentum) form — beyond the paper's virtual-spring
//! method ([`crate::identify`]). It uses only what the controller has: the encoder registers it
//! read at each tick, the torque it commanded, and what it knows of its own drive (computation
//! delay, D/A, amplifier) and of the arm's geometry and masses (the model's link lengths,
//! masses and centres of mass, taken as known as everywhere in the testbed).
//!
//! **The equations.** Lagrange's equations of the arm in absolute angles q = (θ2, θ3),
//! d/dt(I(q) q̇) − ½ q̇ᵀ ∂I/∂q q̇ + g(q) + Dv q̇ + f_c = Q, with Q = (τa2 − τa3, τa3) and
//! p = I(q) q̇ the generalized momentum, integrated over a window [t_a, t_b]:
//!
//!   Δp − ∫ ½ q̇ᵀ ∂I/∂q q̇ dt + ∫ g dt + Dv Δq + ∫ f_c dt = ∫ Q dt.
//!
//! The unknowns x = (J02, D2, Cf2, J03, D3, Cf3) enter linearly: J02 adds J02·θ̇2 to p2 and J03
//! adds J03·θ̇3 to p3 (neither depends on q, so neither enters ∂I/∂q); Dv Δq =
//! (D2 Δθ2 − D3 Δφ, D3 Δφ) with φ = θ3 − θ2; and in a window where neither joint reverses,
//! ∫ f_c = (Cf2 s2 − Cf3 s3, Cf3 s3)·(t_b − t_a) exactly, s the joints' constant directions.
//! Everything else is known. So each window gives two rows of A x = b (the "integral" or
//! "power/energy" formulation of Gautier 1997 and of the momentum observers of De Luca, in
//! place of the twice-differentiated encoder signal of the classical inverse-dynamics model of
//! Khalil & Dombre, so no θ̈ is ever formed).
//!
//! **What the rows are made of.**
//! - Angles and rates at any instant from the encoder edges: each latched edge is an exact
//!   angle (its level) at a time known to one clock count; a cubic is fitted by least
//!   squares to the nearest edges on either side (a window accepts only stretches where every
//!   joint moves one way, edges no further apart than `max_gap_s`).
//! - ∫ Q dt from the commands as the controller's own drive turns them into torque: each
//!   command reaches the D/A `compute_delay_s` after its tick, is quantized and clamped over
//!   ±τ_max, and a first-order amplifier of the stated bandwidth follows it — integrated
//!   exactly, piece by piece.
//! - The known integrals by Simpson's rule on a 1 ms grid of the fitted motion.
//!
//! **The estimate.** Weighted least squares (each row type scaled by its residual's RMS from a
//! first, unweighted pass) and, from the residuals, a heteroscedasticity- and
//! autocorrelation-consistent covariance (Newey & West 1987: consecutive windows share their
//! boundary's rate estimate, so their errors are correlated), reported as 95 % intervals.

use crate::chain::{crba, gravity, relative_angles, ChainData, SerialChain};
use crate::command_log::dac_output_nm;
use crate::model::ArmModel;
use crate::sensor::{EncoderSample, EncoderSpec};
use nalgebra::{DMatrix, DVector, Matrix2, Vector2};

/// What the controller logged at one control tick.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoggedTick {
    /// Counter-clock time of the tick (clock counts).
    pub clock: u64,
    /// The encoder registers it read.
    pub samples: [EncoderSample; 2],
    /// The torque it commanded (after its own clamp).
    pub tau_cmd_nm: [f64; 2],
}

/// What the controller knows of its own drive (its data sheets), for reconstructing the torque
/// its commands became.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DriveBelief {
    /// The time from a tick to its torque's start (computation and D/A), s.
    pub compute_delay_s: f64,
    /// 0 = ideal.
    pub amplifier_bandwidth_hz: f64,
    /// 0 = no quantization.
    pub dac_bits: u32,
    /// The D/A's full scale per motor, ±τ_max.
    pub range_nm: [f64; 2],
}

/// One motor's applied torque as the controller reconstructs it: the D/A's level held from each
/// write, through a first-order amplifier, in closed form — with its first and second time
/// integrals C(t) = ∫τ and S(t) = ∫C, which the regression's rows are made of.
pub struct MotorTorque {
    /// Per piece: start time, the D/A level held over it, the amplifier's output at its start,
    /// and C and S at its start (from the first piece's start).
    pieces: Vec<Piece>,
    tc_s: f64,
}

#[derive(Clone, Copy)]
struct Piece {
    t0: f64,
    u: f64,
    y0: f64,
    c0: f64,
    s0: f64,
}

impl MotorTorque {
    /// The torque that acted, from the commands `(clock, command)` in time order, through a
    /// D/A of full scale ±`range_nm` and the drive the controller believes in.
    pub fn new(
        commands: impl Iterator<Item = (u64, f64)>,
        range_nm: f64,
        drive: &DriveBelief,
        enc: &EncoderSpec,
    ) -> Self {
        let tc_s = if drive.amplifier_bandwidth_hz > 0.0 {
            1.0 / (std::f64::consts::TAU * drive.amplifier_bandwidth_hz)
        } else {
            0.0
        };
        let mut p = Piece {
            t0: 0.0,
            u: 0.0,
            y0: 0.0,
            c0: 0.0,
            s0: 0.0,
        };
        let mut pieces = vec![p];
        for (clock, cmd) in commands {
            let w = clock as f64 * enc.clock_s() + drive.compute_delay_s;
            let h = w - p.t0;
            if h < 0.0 {
                continue;
            }
            let (y, c, s) = Self::advance(tc_s, &p, h);
            p = Piece {
                t0: w,
                u: dac_output_nm(cmd, range_nm, drive.dac_bits),
                y0: y,
                c0: c,
                s0: s,
            };
            pieces.push(p);
        }
        Self { pieces, tc_s }
    }

    /// The amplifier `h` into piece `p`: its output, C and S there. With x the time into the
    /// piece, y = u + (y0 − u) e^{−x/T}, so ∫₀ˣ y = u x + (y0 − u) T (1 − e^{−x/T}) and
    /// ∫₀ʰ∫₀ˣ y = u h²/2 + (y0 − u) T (h − T (1 − e^{−h/T})).
    fn advance(tc: f64, p: &Piece, h: f64) -> (f64, f64, f64) {
        let (u, d) = (p.u, p.y0 - p.u);
        let (y, int, dint) = if tc > 0.0 {
            let g = 1.0 - (-h / tc).exp();
            (
                u + d * (1.0 - g),
                u * h + d * tc * g,
                0.5 * u * h * h + d * tc * (h - tc * g),
            )
        } else {
            (u, u * h, 0.5 * u * h * h)
        };
        (y, p.c0 + int, p.s0 + p.c0 * h + dint)
    }

    fn at(&self, t: f64) -> (f64, f64) {
        let k = self.pieces.partition_point(|p| p.t0 <= t).saturating_sub(1);
        let p = &self.pieces[k];
        let (_, c, s) = Self::advance(self.tc_s, p, (t - p.t0).max(0.0));
        (c, s)
    }

    /// ∫_{t_a}^{t_b} τ dt.
    pub fn integral(&self, t_a: f64, t_b: f64) -> f64 {
        self.at(t_b).0 - self.at(t_a).0
    }

    /// ∫_{t_a}^{t_b} C dt, C(t) = ∫τ.
    pub fn double_integral(&self, t_a: f64, t_b: f64) -> f64 {
        self.at(t_b).1 - self.at(t_a).1
    }
}

/// Both motors' applied torque ([`MotorTorque`]).
pub struct AppliedTorque {
    motors: [MotorTorque; 2],
}

impl AppliedTorque {
    /// The torque that acted, reconstructed from the logged commands and what the drive is believed to do.
    pub fn new(log: &[LoggedTick], drive: &DriveBelief, enc: &EncoderSpec) -> Self {
        Self {
            motors: [0, 1].map(|i| {
                MotorTorque::new(
                    log.iter().map(|t| (t.clock, t.tau_cmd_nm[i])),
                    drive.range_nm[i],
                    drive,
                    enc,
                )
            }),
        }
    }

    /// ∫_{t_a}^{t_b} τ dt per motor.
    pub fn integral(&self, t_a: f64, t_b: f64) -> [f64; 2] {
        [0, 1].map(|i| self.motors[i].integral(t_a, t_b))
    }

    /// ∫_{t_a}^{t_b} C dt per motor, C(t) = ∫τ.
    pub fn double_integral(&self, t_a: f64, t_b: f64) -> [f64; 2] {
        [0, 1].map(|i| self.motors[i].double_integral(t_a, t_b))
    }
}

/// One joint's latched edges in its encoder coordinate: (time, exact angle, direction).
pub struct EdgeTrack {
    t: Vec<f64>,
    x: Vec<f64>,
    dir: Vec<i8>,
}

impl EdgeTrack {
    /// The distinct edges among the latest two that each tick's registers hold.
    pub fn from_log(log: &[LoggedTick], joint: usize, enc: &EncoderSpec) -> Self {
        Self::from_samples(log.iter().map(|l| l.samples[joint]), enc)
    }

    /// The same from one joint's registers, tick by tick.
    pub fn from_samples(samples: impl Iterator<Item = EncoderSample>, enc: &EncoderSpec) -> Self {
        let (pulse, clock_s) = (enc.pulse_rad(), enc.clock_s());
        let mut edges: Vec<(u64, i64, i8)> = Vec::new();
        for s in samples {
            let (Some(last), true) = (s.last_edge_clock, s.last_edge_dir != 0) else {
                continue;
            };
            let level = s.count + i64::from(s.last_edge_dir < 0);
            if let (Some(prev), true) = (s.prev_edge_clock, s.prev_edge_dir != 0) {
                let before = s.count - i64::from(s.last_edge_dir);
                edges.push((
                    prev,
                    before + i64::from(s.prev_edge_dir < 0),
                    s.prev_edge_dir,
                ));
            }
            edges.push((last, level, s.last_edge_dir));
        }
        edges.sort_by_key(|e| e.0);
        edges.dedup_by_key(|e| e.0);
        // An edge is latched on the floor of its clock count: its time is the count's middle.
        Self {
            t: edges.iter().map(|e| (e.0 as f64 + 0.5) * clock_s).collect(),
            x: edges.iter().map(|e| e.1 as f64 * pulse).collect(),
            dir: edges.iter().map(|e| e.2).collect(),
        }
    }

    /// The edges' count.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// No edge at all.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// The direction the joint moves in over [t_a, t_b], if it moves one way throughout with
    /// edges no more than `max_gap_s` apart (and one within `max_gap_s` beyond either end).
    pub fn moving(&self, t_a: f64, t_b: f64, max_gap_s: f64) -> Option<i8> {
        let i0 = self.t.partition_point(|&t| t < t_a - max_gap_s);
        let i1 = self.t.partition_point(|&t| t <= t_b + max_gap_s);
        if i1 < i0 + 2 || self.t[i0] > t_a || self.t[i1 - 1] < t_b {
            return None;
        }
        let d = self.dir[i0];
        for k in i0..i1 {
            if self.dir[k] != d || (k > i0 && self.t[k] - self.t[k - 1] > max_gap_s) {
                return None;
            }
        }
        Some(d)
    }

    /// (θ, θ̇) at `t`: a cubic least-squares fit to the `half` nearest edges on each side.
    pub fn state(&self, t: f64, half: usize) -> Option<(f64, f64)> {
        let k = self.t.partition_point(|&x| x < t);
        if k < half || k + half > self.t.len() {
            return None;
        }
        // One way only: a fit across a reversal is no fit of the motion.
        let d = self.dir[k - 1];
        if self.dir[k - half..k + half].iter().any(|&x| x != d) {
            return None;
        }
        // A cubic in the time from t, scaled by the neighbourhood's span (conditioning).
        let x0 = self.x[k - 1];
        let span = (self.t[k + half - 1] - self.t[k - half]).max(1e-9);
        let (mut m, mut r) = (
            nalgebra::Matrix4::<f64>::zeros(),
            nalgebra::Vector4::<f64>::zeros(),
        );
        for i in k - half..k + half {
            let u = (self.t[i] - t) / span;
            let row = nalgebra::Vector4::new(1.0, u, u * u, u * u * u);
            m += row * row.transpose();
            r += row * (self.x[i] - x0);
        }
        let c = m.lu().solve(&r)?;
        Some((x0 + c[0], c[1] / span))
    }
}

/// Settings of the regression.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LsOptions {
    /// Window length (whole control ticks are used).
    pub window_s: f64,
    /// Largest gap between a joint's edges inside a window (sets the slowest speed used:
    /// one pulse per gap).
    pub max_gap_s: f64,
    /// Edges on each side of an instant in its cubic fit.
    pub fit_half_edges: usize,
    /// Windows of lag in the Newey–West covariance.
    pub hac_lags: usize,
    /// Slowest rate of either joint at a window's ends: near a reversal the edges are sparse
    /// and the rate fit poor.
    pub min_speed_rad_s: f64,
    /// Data before this time are not used (the start of the motion).
    pub from_s: f64,
}

impl Default for LsOptions {
    fn default() -> Self {
        Self {
            window_s: 0.05,
            max_gap_s: 0.01,
            fit_half_edges: 4,
            hac_lags: 4,
            min_speed_rad_s: 0.2,
            from_s: 1.0,
        }
    }
}

/// A parameter with its 95 % interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    /// The estimate.
    pub value: f64,
    /// Half-width of the 95 % interval (1.96 σ).
    pub half_width: f64,
}

impl Estimate {
    /// Whether `truth` lies within the 95 % interval.
    pub fn contains(&self, truth: f64) -> bool {
        (truth - self.value).abs() <= self.half_width
    }
}

/// One window as the figure draws it: the mean rate of each joint's coordinate (θ2, φ) and the
/// friction torque its row measures once the fitted inertia and the known terms are taken out.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrictionPoint {
    /// The window's middle, s.
    pub t_s: f64,
    /// The mean rate of θ2 and φ over the window, rad/s.
    pub rate_rad_s: [f64; 2],
    /// The friction torque each row measures, N·m.
    pub friction_nm: [f64; 2],
}

/// What the regression found.
#[derive(Clone, Debug, PartialEq)]
pub struct LsFit {
    /// J02, D2, Cf2, J03, D3, Cf3, ε ([`PARAM_NAMES`]).
    pub params: [Estimate; NP],
    /// Windows the regression used (both joints moving one way throughout).
    pub windows_used: usize,
    /// Windows cut from the run.
    pub windows_total: usize,
    /// RMS of each row's residual over its window's length (N·m): joint 2's, joint 3's.
    pub residual_rms_nm: [f64; 2],
    /// Each used window's friction point, for the figure.
    pub points: Vec<FrictionPoint>,
}

/// The parameters: the six of the arm, and ε, the time by which the torque acted later than
/// the drive's stated delay says (a nuisance parameter: a wrong delay belief would otherwise
/// bias the friction; the model file does not carry it).
pub const NP: usize = 7;

/// Names of [`LsFit::params`], in order.
pub const PARAM_NAMES: [&str; NP] = ["J02", "D2", "Cf2", "J03", "D3", "Cf3", "ε"];

/// Why the regression cannot answer.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum LsError {
    /// Too few windows had both joints moving one way.
    #[error("only {used} of {total} windows have both joints moving one way: too little excitation (a longer run, faster plateaus, or a longer max_gap_s)")]
    TooFewWindows {
        /// Windows usable.
        used: usize,
        /// Windows cut from the run.
        total: usize,
    },
    /// The regressor does not have full rank.
    #[error("the regressor is singular: the excitation does not separate the parameters")]
    Singular,
}

/// The model with the six unknowns set to zero: what is known.
fn known(model: &ArmModel) -> ArmModel {
    let mut m = *model;
    for l in [&mut m.link2].into_iter().chain(m.link3.as_mut()) {
        l.inertia_kgm2 = 0.0;
        l.viscous_nms_rad = 0.0;
        l.coulomb_nm = 0.0;
    }
    m
}

/// The known part's momentum p0 = I0(q) q̇ and force terms g(q) − ½ q̇ᵀ ∂I0/∂q q̇ in the
/// absolute angles q of the rows, computed on the serial chain of the known model
/// ([`SerialChain::dd2`], CRBA and RNEA) in its relative angles r = (θ2, θ3 − θ2). With
/// q = T r, T = [[1, 0], [1, 1]], the momentum and every generalized force map as
/// v_abs = T⁻ᵀ v_rel = (v_rel,1 − v_rel,2, v_rel,2), [`ArmModel::generalized_force`] (relative
/// coordinates' forces are the motor torques); ½ ṙᵀ ∂M/∂r_k ṙ by central differences of the
/// chain's M(r).
fn known_terms(
    chain: &SerialChain,
    data: &mut ChainData,
    q: Vector2<f64>,
    qd: Vector2<f64>,
) -> (Vector2<f64>, Vector2<f64>) {
    let (r, rd) = (relative_angles(q), relative_angles(qd));
    let m: Matrix2<f64> = crba(chain, data, r.as_slice())
        .fixed_view::<2, 2>(0, 0)
        .into();
    let p_rel = m * rd;
    let g_rel = Vector2::from_column_slice(gravity(chain, data, r.as_slice()).as_slice());
    let eps = 1e-6;
    let mut kappa = Vector2::zeros();
    for k in 0..2 {
        let mut e = Vector2::zeros();
        e[k] = eps;
        let hi: Matrix2<f64> = crba(chain, data, (r + e).as_slice())
            .fixed_view::<2, 2>(0, 0)
            .into();
        let lo: Matrix2<f64> = crba(chain, data, (r - e).as_slice())
            .fixed_view::<2, 2>(0, 0)
            .into();
        kappa[k] = 0.5 * (rd.transpose() * ((hi - lo) / (2.0 * eps)) * rd)[0];
    }
    // In relative angles the generalized forces are the motor torques.
    (
        ArmModel::generalized_force(p_rel),
        ArmModel::generalized_force(g_rel - kappa),
    )
}

/// The identification: windows of `opts.window_s` from `opts.from_s`, each kept where both
/// joints move one way, two rows each, weighted least squares, Newey–West intervals.
pub fn identify_ls(
    model: &ArmModel,
    log: &[LoggedTick],
    enc: &EncoderSpec,
    drive: &DriveBelief,
    opts: &LsOptions,
) -> Result<LsFit, LsError> {
    let chain = SerialChain::dd2(&known(&ArmModel {
        link3: Some(model.l3()),
        ..*model
    }));
    let tracks = [
        EdgeTrack::from_log(log, 0, enc),
        EdgeTrack::from_log(log, 1, enc),
    ];
    let torque = AppliedTorque::new(log, drive, enc);
    let clock_s = enc.clock_s();
    let (Some(first), Some(last)) = (log.first(), log.last()) else {
        return Err(LsError::TooFewWindows { used: 0, total: 0 });
    };
    let period = if log.len() > 1 {
        (log[1].clock - first.clock) as f64 * clock_s
    } else {
        1.0
    };
    let n_ticks = ((opts.window_s / period).round() as usize).max(1);
    let (t_start, t_end) = (first.clock as f64 * clock_s, last.clock as f64 * clock_s);
    let state = |t: f64| -> Option<(Vector2<f64>, Vector2<f64>)> {
        let (x2, v2) = tracks[0].state(t, opts.fit_half_edges)?;
        let (x3, v3) = tracks[1].state(t, opts.fit_half_edges)?;
        Some((Vector2::new(x2, x2 + x3), Vector2::new(v2, v2 + v3)))
    };
    // Rows: (regressor, right-hand side, row type), two per window pair; in time order.
    let mut rows: Vec<Row> = Vec::new();
    let mut meta: Vec<WindowMeta> = Vec::new();
    let mut total = 0usize;
    let len = n_ticks as f64 * period;
    // Simpson over one half-window [t0, t0 + len] with 2 n_ticks intervals, of
    // f(s, q, q̇), s the time into the half.
    let n = 2 * n_ticks;
    let h = len / n as f64;
    // Over one half [t0, t0 + len], by Simpson with 2 n_ticks intervals on the fitted motion:
    // ∫ p0 (both rows), ∫ θ2, ∫ φ, and ∫ K (g − κ) (both rows) with K rising from 0 to 1
    // (the first half) or falling from 1 to 0 (the second).
    let half = |t0: f64, rising: bool| -> Option<[f64; 6]> {
        let mut data = chain.data();
        let mut acc = [0.0; 6];
        for k in 0..=n {
            let wgt = if k == 0 || k == n {
                1.0
            } else if k % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let x = k as f64 * h;
            let (q, qd) = state(t0 + x)?;
            let (p0, force) = known_terms(&chain, &mut data, q, qd);
            let kern = if rising { x / len } else { 1.0 - x / len };
            let gk = kern * force;
            let v = [p0[0], p0[1], q[0], q[1] - q[0], gk[0], gk[1]];
            for i in 0..6 {
                acc[i] += wgt * v[i];
            }
        }
        Some(acc.map(|a| a * h / 3.0))
    };
    let mut t_a = t_start.max(opts.from_s);
    while t_a + 2.0 * len <= t_end - opts.max_gap_s {
        let (t_b, t_c) = (t_a + len, t_a + 2.0 * len);
        total += 1;
        let w = (|| {
            let s2 = tracks[0].moving(t_a, t_c, opts.max_gap_s)?;
            let s3 = tracks[1].moving(t_a, t_c, opts.max_gap_s)?;
            let (qa, qda) = state(t_a)?;
            let (qb, qdb) = state(t_b)?;
            let (qc, qdc) = state(t_c)?;
            let slowest = [qda, qdb, qdc]
                .iter()
                .flat_map(|v| [v[0], v[1] - v[0]])
                .fold(f64::INFINITY, |a, v| a.min(v.abs()));
            if slowest < opts.min_speed_rad_s {
                return None;
            }
            let ab = half(t_a, true)?;
            let bc = half(t_b, false)?;
            let known = Vector2::new(ab[4] + bc[4], ab[5] + bc[5]);
            let dp0 = Vector2::new(bc[0] - ab[0], bc[1] - ab[1]) / len;
            // ∫ K τ = mean of C over [b, c] − mean over [a, b].
            let (cab, cbc) = (
                torque.double_integral(t_a, t_b),
                torque.double_integral(t_b, t_c),
            );
            let ktau = Vector2::new(cbc[0] - cab[0], cbc[1] - cab[1]) / len;
            let b = ArmModel::generalized_force(ktau) - dp0 - known;
            let (s2, s3) = (f64::from(s2), f64::from(s3));
            let dd2 = (qc[0] - 2.0 * qb[0] + qa[0]) / len;
            let dd3 = (qc[1] - 2.0 * qb[1] + qa[1]) / len;
            let kv2 = (bc[2] - ab[2]) / len;
            let kphi = (bc[3] - ab[3]) / len;
            // ε: the torque acted at t − ε of the reconstruction, ∫K Q(t − ε) ≈ ∫K Q − ε ∫K Q̇,
            // and ∫K Q̇ = mean Q over [b, c] − mean Q over [a, b].
            let (ia, ib) = (torque.integral(t_a, t_b), torque.integral(t_b, t_c));
            let qdot =
                ArmModel::generalized_force(Vector2::new(ib[0] - ia[0], ib[1] - ia[1])) / len;
            let r2 = [dd2, kv2, s2 * len, 0.0, -kphi, -s3 * len, qdot[0]];
            let r3 = [0.0, 0.0, 0.0, dd3, kphi, s3 * len, qdot[1]];
            let rate = [
                (qc[0] - qa[0]) / (2.0 * len),
                ((qc[1] - qc[0]) - (qa[1] - qa[0])) / (2.0 * len),
            ];
            Some((r2, r3, b, rate, [s2, s3]))
        })();
        if let Some((r2, r3, b, rate, s)) = w {
            rows.push((r2, b[0], 0));
            rows.push((r3, b[1], 1));
            meta.push((t_a, len, rate, s, [b[0], b[1]], [r2[0], r3[3]]));
        }
        t_a = t_b;
    }
    let used = meta.len();
    if used < 20 {
        return Err(LsError::TooFewWindows { used, total });
    }
    let params = weighted_fit(&rows, used, opts.hac_lags)?;
    let v: Vec<f64> = params.iter().map(|p| p.value).collect();
    let residual_rms_nm = residual_rms(&rows, &v, len);
    let points = friction_points(&meta, &v);
    Ok(LsFit {
        params,
        windows_used: used,
        windows_total: total,
        residual_rms_nm,
        points,
    })
}

/// One row of the regression: (regressor, right-hand side, row type 0 = joint 2's / 1 = joint 3's).
type Row = ([f64; NP], f64, usize);

/// A used window, for the figure: (start, half-length, mean rates, directions, right-hand
/// sides, the inertia columns).
type WindowMeta = (f64, f64, [f64; 2], [f64; 2], [f64; 2], [f64; 2]);

/// The weighted least-squares estimate of the rows and its Newey–West 95 % intervals
/// ([`weighted_window_fit`], two rows per window: joint 2's, joint 3's).
fn weighted_fit(rows: &[Row], used: usize, hac_lags: usize) -> Result<[Estimate; NP], LsError> {
    let a = DMatrix::from_fn(rows.len(), NP, |i, j| rows[i].0[j]);
    let b = DVector::from_fn(rows.len(), |i, _| rows[i].1);
    let v = weighted_window_fit(&a, &b, 2, used, hac_lags).ok_or(LsError::Singular)?;
    Ok(std::array::from_fn(|j| v[j]))
}

/// Weighted least squares on rows `a` x = `b` cut into `windows` windows of `per_window`
/// rows each — row i of a window is row type i — with Newey–West 95 % intervals (Newey & West
/// 1987): the columns scaled by their largest entry (the normal equations' conditioning), a
/// first, unweighted pass gives each row type's residual RMS, the second weighs each type by its
/// inverse; the covariance sums each window's scores with Bartlett weights over `hac_lags`
/// windows. None where a column is zero or not finite, or the normal equations are singular.
/// The paper's arm's regression and the chain's both use it.
pub fn weighted_window_fit(
    a: &DMatrix<f64>,
    b: &DVector<f64>,
    per_window: usize,
    windows: usize,
    hac_lags: usize,
) -> Option<Vec<Estimate>> {
    let n = per_window;
    let (m, r) = a.shape();
    let scale: Vec<f64> = (0..r).map(|j| a.column(j).amax()).collect();
    if scale.iter().any(|s| *s <= 0.0 || !s.is_finite()) {
        return None;
    }
    let solve = |wts: &[f64]| -> Option<(DVector<f64>, DMatrix<f64>, DMatrix<f64>, DVector<f64>)> {
        let aw = DMatrix::from_fn(m, r, |i, j| a[(i, j)] / scale[j] * wts[i % n]);
        let yw = DVector::from_fn(m, |i, _| b[i] * wts[i % n]);
        let ata = aw.transpose() * &aw;
        let inv = ata.try_inverse()?;
        let x = &inv * (aw.transpose() * &yw);
        Some((x, inv, aw, yw))
    };
    let (x0, ..) = solve(&vec![1.0; n])?;
    let pred = DVector::from_fn(m, |i, _| {
        (0..r).map(|j| a[(i, j)] / scale[j] * x0[j]).sum::<f64>()
    });
    let e = b - pred;
    let wts: Vec<f64> = (0..n)
        .map(|k| {
            let v: Vec<f64> = (k..m).step_by(n).map(|i| e[i] * e[i]).collect();
            let sig = (v.iter().sum::<f64>() / v.len().max(1) as f64).sqrt();
            1.0 / sig.max(1e-300)
        })
        .collect();
    let (xw, inv, aw, yw) = solve(&wts)?;
    let e = &yw - &aw * &xw;
    let scores: Vec<DVector<f64>> = (0..windows)
        .map(|w| {
            let mut s = DVector::zeros(r);
            for i in w * n..(w + 1) * n {
                s += aw.row(i).transpose() * e[i];
            }
            s
        })
        .collect();
    let mut meat = DMatrix::zeros(r, r);
    for w in 0..windows {
        meat += &scores[w] * scores[w].transpose();
        for l in 1..=hac_lags.min(w) {
            let k = 1.0 - l as f64 / (hac_lags as f64 + 1.0);
            let c = &scores[w] * scores[w - l].transpose();
            meat += k * (&c + c.transpose());
        }
    }
    let cov = &inv * meat * &inv;
    Some(
        (0..r)
            .map(|j| Estimate {
                value: xw[j] / scale[j],
                half_width: 1.96 * cov[(j, j)].max(0.0).sqrt() / scale[j],
            })
            .collect(),
    )
}

/// Each used window's friction torque per joint once the fitted inertia and the known terms are
/// taken out (`v` the fitted parameters), against its mean rate.
fn friction_points(meta: &[WindowMeta], v: &[f64]) -> Vec<FrictionPoint> {
    meta.iter()
        .map(|&(t, l, rate, s, b, dqd)| {
            // Joint 2's row carries joint 3's friction as a reaction: add it back.
            let react = v[4] * rate[1] * l + v[5] * s[1] * l;
            FrictionPoint {
                t_s: t + 0.5 * l,
                rate_rad_s: rate,
                friction_nm: [
                    (b[0] - v[0] * dqd[0] + react) / l,
                    (b[1] - v[3] * dqd[1]) / l,
                ],
            }
        })
        .collect()
}

/// The RMS of each row type's residual on the parameters `v`, over the window's length `len`
/// (N·m: a window's integral divided by its length).
fn residual_rms(rows: &[Row], v: &[f64], len: f64) -> [f64; 2] {
    [0, 1].map(|kind| {
        let (mut s, mut n) = (0.0, 0usize);
        for (r, b, k) in rows {
            if *k == kind {
                let pred: f64 = (0..NP).map(|j| r[j] * v[j]).sum();
                s += ((b - pred) / len).powi(2);
                n += 1;
            }
        }
        (s / n.max(1) as f64).sqrt()
    })
}
