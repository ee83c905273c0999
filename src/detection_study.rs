//! Collision detection judged on motion it was not tuned on (issue 39), on `panda-detection`:
//! each residual's thresholds calibrated on one set of seeds of the varied free motion
//! (controllers::motion), its false alarms counted on another, and strikes on the tip, the
//! forearm and the upper arm by the padded pendulum, placed from the judged motion's plan.
//!
//! - **Calibration** ([`calibrate`]): r_th,i = [`MARGIN`] × max |r_i| over the calibrating seeds,
//!   every tick after the detector's arming (rows every control period).
//! - **False alarms** ([`free_runs`]): the judged seeds at the world's thresholds scaled by s,
//!   an alarm a row with ρ > s, re-armed [`crate::analysis::detection::REFRACTORY_S`] later; per hour of judged motion.
//! - **Strikes** ([`plan_strikes`], [`run_strike`]): for a target point (the tip; the forearm,
//!   link 4's segment midway between joints 4 and 5; the upper arm, link 2's segment at 80 %
//!   of the way from the shoulder to the elbow) and a band of speeds, the first instant of a
//!   judged seed's plan at which the point moves at that speed, level within 17° and along x or
//!   y within 18° (the pendulum swings along one of them), with the bob clear of every link
//!   by [`CLEARANCE_M`] until then; the bob is hung there, just ahead of the point. The run
//!   ends [`AFTER_S`] after the planned contact. Each strike is run with the detector only and
//!   with its reaction (gravity compensation with 5 N·m·s/rad of damping).
//! - **Isolation** ([`controllers::collision::isolate`]): the outermost joint whose residual is
//!   above [`ISOLATION_SHARE`] of its threshold, [`ISOLATION_AFTER_S`] after the detection, read
//!   as a class: joints 5–7 the tip, joints 3–4 the forearm, joints 1–2 the upper arm.
//!
//! The struck point is predicted on the controller's model chain along its plan; the run
//! measures where and when the contact really began (the plant's contact force).

use crate::analysis::detection::{alarm_episodes, contact_span};
use crate::channels::{self, Trace};
use crate::experiment::Experiment;
use crate::input::WorldError;
use crate::params::{Knobs, SpatialLaw};
use crate::sim::SimError;
use controllers::chain::forward_kinematics;
use nalgebra::Vector3;

/// The world the study runs on.
pub const WORLD: &str = "panda-detection";
/// The residuals compared: the world's cases.
pub const CASES: [&str; 2] = ["paper", "improved"];
/// Thresholds are this times the calibrating motion's largest |r_i|.
pub const MARGIN: f64 = 1.5;
/// The calibrating seeds and each one's length, s.
pub const CALIBRATING: ([u64; 3], f64) = ([1, 2, 3], 200.0);
/// The judged seeds and each one's length, s (6 × 300 s = 30 min). (Seeds 101–106 and then
/// 111–116 were judged once each and showed the calibration's two flaws named in [`calibrate`];
/// they are judged no more.)
pub const JUDGED: ([u64; 6], f64) = ([121, 122, 123, 124, 125, 126], 300.0);
/// The judged seeds that carry a payload the model is not told of, and its mass, kg.
pub const PAYLOAD: ([u64; 2], f64) = ([125, 126], 0.5);
/// The speed bands the thresholds are scheduled on: each band's upper arm speed, rad/s
/// (controllers::collision::SpeedSchedule).
pub const BANDS_RAD_S: [f64; 5] = [0.1, 0.25, 0.5, 1.0, 1.5];
/// The arm's speed is the largest over this many ticks (the world's `speed_window_s`, 50 ms).
pub const SPEED_WINDOW_TICKS: usize = 25;

/// The bob must stay this far from every link's surface before the strike, m.
pub const CLEARANCE_M: f64 = 0.03;
/// A strike run lasts this long past the planned contact, s.
pub const AFTER_S: f64 = 0.4;
/// A joint stands out for isolation above this share of its threshold.
pub const ISOLATION_SHARE: f64 = 0.5;
/// Isolation reads the residual this long after the detection, s.
pub const ISOLATION_AFTER_S: f64 = 0.01;
/// The strikes' speed bands, m/s.
pub const SPEEDS: [[f64; 2]; 4] = [[0.05, 0.1], [0.1, 0.2], [0.2, 0.35], [0.35, 0.5]];
/// The bob masses struck, kg.
pub const MASSES: [f64; 2] = [0.5, 2.0];

/// What a strike hits.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Target {
    /// The tip (the tool's sphere on link 7).
    Tip,
    /// The forearm: link 4 midway between joints 4 and 5.
    Forearm,
    /// The upper arm near the elbow: link 2 at 80 % from joint 2 to joint 3.
    UpperArm,
}

impl Target {
    /// Every target.
    pub const ALL: [Target; 3] = [Target::Tip, Target::Forearm, Target::UpperArm];

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Target::Tip => "tip",
            Target::Forearm => "forearm",
            Target::UpperArm => "upper arm",
        }
    }

    /// The class isolation names from the outermost joint that stands out (index in the chain).
    pub fn from_joint(index: usize) -> Target {
        match index {
            0 | 1 => Target::UpperArm,
            2 | 3 => Target::Forearm,
            _ => Target::Tip,
        }
    }

    /// The point on the model's links, after forward kinematics, and the collider's radius
    /// there (the tip's sphere, else a link's capsule).
    fn point(
        self,
        data: &controllers::chain::ChainData,
        tip_r: f64,
        link_r: f64,
    ) -> (Vector3<f64>, f64) {
        let o = &data.origin_m;
        match self {
            Target::Tip => (data.tip_m, tip_r),
            Target::Forearm => (0.5 * (o[3] + o[4]), link_r),
            Target::UpperArm => (o[1] + 0.8 * (o[2] - o[1]), link_r),
        }
    }
}

/// Why the study could not run.
#[derive(Debug, thiserror::Error)]
pub enum StudyError {
    /// The world was refused.
    #[error(transparent)]
    World(#[from] WorldError),
    /// A run failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// Something the study needs is missing.
    #[error("detection study: {0}")]
    Missing(String),
}

fn open(case: &str, sets: &[String]) -> Result<crate::experiment::Case, StudyError> {
    let exp = Experiment::open_where(WORLD, sets, &Knobs::default(), |c| c == case)?;
    exp.cases
        .into_iter()
        .next()
        .ok_or_else(|| StudyError::Missing(format!("no case `{case}` in {WORLD}")))
}

fn free_sets(seed: u64, duration_s: f64, payload_kg: f64, record_s: f64) -> Vec<String> {
    vec![
        // The pendulum out of reach.
        "pendulum.pivot_x_m=5.0".into(),
        format!("motion.seed={seed}"),
        format!("duration_s={duration_s}"),
        format!("motion.duration_s={duration_s}"),
        format!("plant.payload_kg={payload_kg}"),
        format!("rates.record_period_s={record_s}"),
    ]
}

/// The calibration of one residual: each joint's largest |r_i| per calibrating seed after the
/// arming, overall and per speed band, and the thresholds [`MARGIN`] × their maximum.
#[derive(Clone, Debug, PartialEq)]
pub struct Calibration {
    /// Per seed, per joint, N·m.
    pub peak_nm: Vec<Vec<f64>>,
    /// r_th per joint at any speed, N·m, rounded to 3 significant digits (as the world file
    /// states them).
    pub thresholds_nm: Vec<f64>,
    /// Per speed band ([`BANDS_RAD_S`]), per joint: the largest |r_i| over every seed, N·m (0 in
    /// a band no row fell in).
    pub band_peak_nm: Vec<Vec<f64>>,
    /// Rows (ticks) per band.
    pub band_rows: Vec<usize>,
    /// r_th per band, per joint, N·m, rounded: [`MARGIN`] × the largest peak of the band and
    /// every slower one (none yet: the thresholds at any speed), and never below [`MARGIN`] ×
    /// 2 Cf_i of the model.
    pub band_thresholds_nm: Vec<Vec<f64>>,
}

/// Rounds to 3 significant digits.
pub fn round3(x: f64) -> f64 {
    if x == 0.0 || !x.is_finite() {
        return x;
    }
    let d = 10f64.powi(2 - x.abs().log10().floor() as i32);
    (x * d).round() / d
}

/// The arm's speed the detector schedules on, per row of a trace recorded every tick: the
/// largest max_j |q̂̇_j| over the last [`SPEED_WINDOW_TICKS`] rows.
pub fn arm_speed(trace: &Trace, joints: usize) -> Result<Vec<f64>, StudyError> {
    let qd = (1..=joints)
        .map(|j| {
            trace
                .channel(channels::EST_QD_RAD_S.joint(j))
                .ok_or_else(|| StudyError::Missing("the estimate's rates".into()))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let now: Vec<f64> = (0..trace.len())
        .map(|k| qd.iter().map(|c| c[k].abs()).fold(0.0, f64::max))
        .collect();
    Ok((0..now.len())
        .map(|k| {
            now[k.saturating_sub(SPEED_WINDOW_TICKS - 1)..=k]
                .iter()
                .copied()
                .fold(0.0, f64::max)
        })
        .collect())
}

/// The band of speed `s` in [`BANDS_RAD_S`].
pub fn band(s: f64) -> usize {
    BANDS_RAD_S.partition_point(|&u| u < s)
}

/// The world's thresholds for `case`, per speed band (one row without a schedule).
pub fn world_band_thresholds(case: &str) -> Result<Vec<Vec<f64>>, StudyError> {
    let c = open(case, &[])?;
    let d =
        c.cfg.collision.as_ref().ok_or_else(|| {
            StudyError::Missing(format!("case `{case}` has no collision detection"))
        })?;
    Ok(match &d.schedule {
        Some(sc) => sc.thresholds_nm.clone(),
        None => vec![d.thresholds_nm.clone()],
    })
}

/// Calibrates `case`'s residual on the calibrating seeds (in parallel).
pub fn calibrate(case: &str) -> Result<Calibration, StudyError> {
    use rayon::prelude::*;
    let (seeds, dur) = CALIBRATING;
    let nb = BANDS_RAD_S.len() + 1;
    let per_seed = seeds
        .par_iter()
        .map(
            |&seed| -> Result<(Vec<f64>, Vec<Vec<f64>>, Vec<usize>), StudyError> {
                let c = open(case, &free_sets(seed, dur, 0.0, 0.002))?;
                let arm_s = c.cfg.collision.as_ref().map_or(0.0, |d| {
                    d.arm_after_ticks as f64 * c.cfg.controller.control.period_s
                });
                let n = c.cfg.plant.joints();
                let out = c.simulate()?;
                if let Some(f) = &out.fault {
                    return Err(StudyError::Missing(format!(
                        "calibrating seed {seed}: {f:?}"
                    )));
                }
                let t = out.trace.time_s();
                let from = t.partition_point(|&x| x <= arm_s + 1e-9);
                let speed = arm_speed(&out.trace, n)?;
                let mut peak = vec![0.0f64; n];
                let mut bands = vec![vec![0.0f64; n]; nb];
                let mut rows = vec![0usize; nb];
                for k in from..t.len() {
                    rows[band(speed[k])] += 1;
                }
                for (j, p) in peak.iter_mut().enumerate() {
                    let r = out
                        .trace
                        .channel(channels::RESIDUAL_NM.joint(j + 1))
                        .ok_or_else(|| StudyError::Missing("the residual channels".into()))?;
                    for k in from..t.len() {
                        let x = r[k].abs();
                        *p = p.max(x);
                        let b = &mut bands[band(speed[k])][j];
                        *b = b.max(x);
                    }
                }
                Ok((peak, bands, rows))
            },
        )
        .collect::<Result<Vec<_>, _>>()?;
    let n = per_seed.first().map_or(0, |p| p.0.len());
    // The floor no threshold goes below: 2 Cf_i of the controller's own model, the jump its
    // residual can make where joint i reverses or starts (the friction's sign, and where in
    // ±Cf_i stiction holds, cannot be known there). Measured on seeds 111–114 without it: every
    // one of the improved residual's four alarms was joint 5 reversing, |r_5| 1.04–1.16 N·m
    // against thresholds of 1.0–1.04 (2 Cf_5 = 0.92 N·m).
    let floor_nm: Vec<f64> = {
        let c = open(case, &[])?;
        let sp = c
            .cfg
            .spatial
            .as_ref()
            .ok_or_else(|| StudyError::Missing("a chain arm".into()))?;
        sp.chain(&c.cfg.controller.model)
            .joints
            .iter()
            .map(|j| MARGIN * 2.0 * j.coulomb_nm)
            .collect()
    };
    let thresholds_nm: Vec<f64> = (0..n)
        .map(|j| {
            round3((MARGIN * per_seed.iter().map(|p| p.0[j]).fold(0.0, f64::max)).max(floor_nm[j]))
        })
        .collect();
    let band_rows: Vec<usize> = (0..nb)
        .map(|b| per_seed.iter().map(|p| p.2[b]).sum())
        .collect();
    let band_peak_nm: Vec<Vec<f64>> = (0..nb)
        .map(|b| {
            (0..n)
                .map(|j| per_seed.iter().map(|p| p.1[b][j]).fold(0.0, f64::max))
                .collect()
        })
        .collect();
    // A band's thresholds cover every slower band's floor too: what the arm does slowly it
    // can do while it is fast (one joint reverses while the others run), and the fast bands
    // hold the fewest rows. Measured on seeds 101–106, with each band's own peak (and its
    // neighbours'): the fastest band's 0.645 N·m on joint 4 of the improved residual, an alarm
    // at 1.62 N·m where joint 4 reversed with the arm at 1.8 rad/s (those seeds then judged
    // nothing more).
    let band_thresholds_nm = (0..nb)
        .map(|b| {
            (0..n)
                .map(|j| {
                    let peak = (0..=b).map(|k| band_peak_nm[k][j]).fold(0.0, f64::max);
                    if peak > 0.0 {
                        round3((MARGIN * peak).max(floor_nm[j]))
                    } else {
                        thresholds_nm[j]
                    }
                })
                .collect()
        })
        .collect();
    Ok(Calibration {
        peak_nm: per_seed.into_iter().map(|p| p.0).collect(),
        thresholds_nm,
        band_peak_nm,
        band_rows,
        band_thresholds_nm,
    })
}

/// One judged free run: its seed, payload and the ratio trace.
#[derive(Clone, Debug)]
pub struct FreeRun {
    /// The motion's seed.
    pub seed: u64,
    /// The payload the model is not told of, kg.
    pub payload_kg: f64,
    /// Its length, s.
    pub duration_s: f64,
    /// The detection ratio per row (each row the peak over the detector's window).
    pub ratio: Vec<f64>,
    /// The rows' times, s.
    pub time_s: Vec<f64>,
    /// The torque's quality per motor.
    pub torque: Vec<crate::analysis::torque::JointTorque>,
}

impl FreeRun {
    /// Alarms at threshold scale `scale` ([`crate::analysis::detection::alarm_episodes`]).
    pub fn alarms(&self, scale: f64) -> usize {
        alarm_episodes(&self.ratio, &self.time_s, scale)
    }
}

/// `case`'s judged free runs (in parallel), at the world's thresholds.
pub fn free_runs(case: &str) -> Result<Vec<FreeRun>, StudyError> {
    use rayon::prelude::*;
    let (seeds, dur) = JUDGED;
    seeds
        .par_iter()
        .map(|&seed| {
            let payload = if PAYLOAD.0.contains(&seed) {
                PAYLOAD.1
            } else {
                0.0
            };
            let c = open(case, &free_sets(seed, dur, payload, 0.01))?;
            let out = c.simulate()?;
            if let Some(f) = &out.fault {
                return Err(StudyError::Missing(format!("judged seed {seed}: {f:?}")));
            }
            let tr = &out.trace;
            let ratio = tr
                .channel(channels::COLLISION_RATIO)
                .ok_or_else(|| StudyError::Missing("the detection ratio".into()))?
                .to_vec();
            Ok(FreeRun {
                seed,
                payload_kg: payload,
                duration_s: dur,
                ratio,
                time_s: tr.time_s(),
                torque: crate::analysis::torque::torque_quality(
                    &out.commands,
                    out.joints,
                    c.cfg.control_ns as f64 * 1e-9,
                ),
            })
        })
        .collect()
}

/// A planned strike.
#[derive(Clone, Debug, PartialEq)]
pub struct Strike {
    /// What is struck.
    pub target: Target,
    /// The judged seed whose motion it interrupts.
    pub seed: u64,
    /// The planned contact, s.
    pub at_s: f64,
    /// The point's planned speed there, m/s.
    pub speed_m_s: f64,
    /// The bob's mass, kg.
    pub mass_kg: f64,
    /// The bob's centre, world (x, y, z), m.
    pub bob_m: [f64; 3],
    /// The pendulum's axis: `x` (it swings along y) or `y` (along x).
    pub axis: &'static str,
}

impl Strike {
    /// The overrides that make the run.
    pub fn sets(&self) -> Vec<String> {
        let rod = 0.3;
        let dur = self.at_s + AFTER_S;
        vec![
            format!("motion.seed={}", self.seed),
            format!("motion.duration_s={STRIKE_MOTION_S}"),
            format!("duration_s={dur}"),
            "rates.record_period_s=0.002".into(),
            format!("pendulum.pivot_x_m={}", self.bob_m[0]),
            format!(
                "pendulum.pivot_m=[{}, {}]",
                self.bob_m[1],
                self.bob_m[2] + rod
            ),
            format!("pendulum.rod_length_m={rod}"),
            format!("pendulum.axis='{}'", self.axis),
            format!("pendulum.bob_mass_kg={}", self.mass_kg),
        ]
    }
}

/// The strikes' seeds start here: one seed per strike, each a judged seed (never a calibrating
/// one), its motion drawn over [`STRIKE_MOTION_S`].
pub const STRIKE_SEEDS: u64 = 201;
/// A strike's seed's motion is drawn this long, s; its strike is looked for in 1.5 s to 9 s.
pub const STRIKE_MOTION_S: f64 = 10.0;

/// Plans the strikes: for each target, speed band and mass, `per_cell` strikes, each on the
/// next seed from [`STRIKE_SEEDS`] whose plan has an instant (searched every 10 ms from 1.5 s to
/// 9 s) at which the target moves as [`find_strike`] asks, with the bob clear until then.
pub fn plan_strikes(per_cell: usize) -> Result<Vec<Strike>, StudyError> {
    // The world once: its model chain, colliders and motion spec; each seed's motion is drawn
    // from that spec with the seed changed, as the world draws it.
    let c = open(
        "paper",
        &free_sets(STRIKE_SEEDS, STRIKE_MOTION_S, 0.0, 0.01),
    )?;
    let sp = c
        .cfg
        .spatial
        .as_ref()
        .ok_or_else(|| StudyError::Missing("a chain arm".into()))?;
    let SpatialLaw::Motion(m) = &sp.law else {
        return Err(StudyError::Missing(format!("{WORLD} runs law `motion`")));
    };
    let contact = c
        .cfg
        .env
        .contact
        .ok_or_else(|| StudyError::Missing("[contact]".into()))?;
    let geo = Geometry {
        chain: sp.chain(&c.cfg.controller.model),
        tip_r: contact.tip_radius_m,
        link_r: contact.link_radius_m,
        bob_r: c
            .cfg
            .env
            .pendulum
            .map(|p| p.bob_radius_m)
            .ok_or_else(|| StudyError::Missing("[pendulum]".into()))?,
    };
    let mut strikes = Vec::new();
    let mut seed = STRIKE_SEEDS;
    for target in Target::ALL {
        for band in SPEEDS {
            for &mass in &MASSES {
                for _ in 0..per_cell {
                    let mut tries = 0;
                    let found = loop {
                        tries += 1;
                        if tries > 200 {
                            return Err(StudyError::Missing(format!(
                                "no seed in 200 strikes the {} at {band:?} m/s",
                                target.name()
                            )));
                        }
                        let this = seed;
                        seed += 1;
                        let spec = controllers::motion::MotionSpec {
                            seed: this,
                            ..m.spec
                        };
                        let motion = controllers::motion::generate(&geo.chain, &spec)
                            .map_err(|e| StudyError::Missing(e.to_string()))?;
                        if let Some(s) =
                            find_strike(&motion, &geo, target, band, 1.5, STRIKE_MOTION_S - 1.0)
                        {
                            break Strike {
                                target,
                                seed: this,
                                at_s: s.0,
                                speed_m_s: s.1,
                                mass_kg: mass,
                                bob_m: s.2,
                                axis: s.3,
                            };
                        }
                    };
                    strikes.push(found);
                }
            }
        }
    }
    Ok(strikes)
}

/// What the strikes' geometry needs: the controller's model chain and the colliders' radii.
struct Geometry {
    chain: controllers::chain::SerialChain,
    tip_r: f64,
    link_r: f64,
    bob_r: f64,
}

/// The first instant from `from_s` at which `target` moves within `band` as a strike needs,
/// with the bob clear until then: (t, speed, bob centre, axis).
fn find_strike(
    m: &controllers::motion::VariedMotion,
    geo: &Geometry,
    target: Target,
    band: [f64; 2],
    from_s: f64,
    to_s: f64,
) -> Option<(f64, f64, [f64; 3], &'static str)> {
    let (chain, tip_r, link_r, bob_r) = (&geo.chain, geo.tip_r, geo.link_r, geo.bob_r);
    let n = chain.dof();
    let mut data = chain.data();
    let pose = |t: f64, data: &mut controllers::chain::ChainData| {
        let p = m.at(t);
        let q: Vec<f64> = (0..n).map(|i| p[i].0).collect();
        forward_kinematics(chain, data, &q);
    };
    let dt = 0.01;
    let mut t = from_s;
    while t < to_s {
        pose(t - 0.001, &mut data);
        let (a, _) = target.point(&data, tip_r, link_r);
        pose(t + 0.001, &mut data);
        let (b, _) = target.point(&data, tip_r, link_r);
        pose(t, &mut data);
        let (p, r) = target.point(&data, tip_r, link_r);
        let v = (b - a) / 0.002;
        // The bob is hung ahead of the point along x or y (the axis the pendulum swings
        // along), so the pad's normal is that axis: the strike's speed is the point's
        // approach along it, at least 60 % of its whole speed (else it grazes the bob).
        let (axis, dir) = if v.x.abs() >= v.y.abs() {
            ("y", Vector3::new(v.x.signum(), 0.0, 0.0))
        } else {
            ("x", Vector3::new(0.0, v.y.signum(), 0.0))
        };
        let approach = v.dot(&dir);
        if approach >= band[0] && approach <= band[1] && approach >= 0.6 * v.norm() {
            let c = p + dir * (bob_r + r);
            // Clear of every link until the point is CLEARANCE_M away at its speed.
            let until = t - (CLEARANCE_M / approach).max(0.05);
            if c.z > 0.1 && clear_until(m, geo, c, until) {
                return Some((t, approach, [c.x, c.y, c.z], axis));
            }
        }
        t += dt;
    }
    None
}

/// Whether a bob at `c` stays [`CLEARANCE_M`] clear of every link (and the tip) over the plan
/// until `until_s`, sampled every 5 ms.
fn clear_until(
    m: &controllers::motion::VariedMotion,
    geo: &Geometry,
    c: Vector3<f64>,
    until_s: f64,
) -> bool {
    let n = geo.chain.dof();
    let mut data = geo.chain.data();
    let mut t = 0.0;
    while t <= until_s {
        let p = m.at(t);
        let q: Vec<f64> = (0..n).map(|i| p[i].0).collect();
        forward_kinematics(&geo.chain, &mut data, &q);
        let links = controllers::fourier::segments(&geo.chain, &data);
        if links.iter().any(|&(a, b)| {
            controllers::fourier::segment_distance(a, b, c, c)
                < geo.bob_r + geo.link_r + CLEARANCE_M
        }) {
            return false;
        }
        if (data.tip_m - c).norm() < geo.bob_r + geo.tip_r + CLEARANCE_M {
            return false;
        }
        t += 0.005;
    }
    true
}

/// What one strike run gave.
#[derive(Clone, Debug, PartialEq)]
pub struct StrikeOutcome {
    /// Rows of the first contact: (first, end).
    pub span: Option<(usize, usize)>,
    /// The detection ratio per row.
    pub ratio: Vec<f64>,
    /// The rows' times, s.
    pub time_s: Vec<f64>,
    /// The residual per row, per joint, N·m.
    pub residual_nm: Vec<Vec<f64>>,
    /// The thresholds in effect per row, per joint, N·m (the speed band's, with a schedule).
    pub thresholds_nm: Vec<Vec<f64>>,
    /// The contact force's peak over the run, N.
    pub peak_force_n: f64,
    /// The largest contact force until the detection plus the output delay, N.
    pub force_before_reaction_n: f64,
    /// Where the first contact was, world (x, y, z), m.
    pub contact_point_m: Option<[f64; 3]>,
    /// The torque per motor.
    pub torque: Vec<crate::analysis::torque::JointTorque>,
}

impl StrikeOutcome {
    /// The true contact's start, s (None: the bob was never touched).
    pub fn contact_s(&self) -> Option<f64> {
        self.span.map(|(c, _)| self.time_s[c])
    }

    /// The delay at threshold scale `scale`: the first row with ρ > s from the contact's start
    /// while the first contact lasts (None: missed).
    pub fn delay_s(&self, scale: f64) -> Option<f64> {
        let (c, end) = self.span?;
        (c..end.min(self.ratio.len()))
            .find(|&k| self.ratio[k] > scale)
            .map(|k| self.time_s[k] - self.time_s[c])
    }

    /// Whether the detector fired before the contact at scale `scale` (a false alarm the free
    /// runs count; the strike is then judged from the contact on all the same).
    pub fn early(&self, scale: f64) -> bool {
        let c = self.span.map_or(self.ratio.len(), |s| s.0);
        self.ratio[..c].iter().any(|&r| r > scale)
    }

    /// The class isolation names at the world's thresholds, [`ISOLATION_AFTER_S`] after the
    /// detection (None: not detected, or no joint stands out).
    pub fn isolated(&self) -> Option<Target> {
        let (c, _) = self.span?;
        let d = self.delay_s(1.0)?;
        let at = self.time_s[c] + d + ISOLATION_AFTER_S;
        let k = self
            .time_s
            .partition_point(|&t| t < at)
            .min(self.time_s.len() - 1);
        let r: Vec<f64> = self.residual_nm.iter().map(|j| j[k]).collect();
        controllers::collision::isolate(&r, &self.thresholds_nm[k], ISOLATION_SHARE)
            .map(Target::from_joint)
    }
}

/// Runs `strike` on `case`, with the reaction or without it.
pub fn run_strike(
    case: &str,
    strike: &Strike,
    reaction: bool,
) -> Result<StrikeOutcome, StudyError> {
    let mut sets = strike.sets();
    if reaction {
        sets.push("controller.collision.reaction='gravity-damping'".into());
        sets.push("controller.collision.reaction_damping_nms_rad=[5.0]".into());
    }
    let c = open(case, &sets)?;
    let out = c.simulate()?;
    let tr: &Trace = &out.trace;
    let missing = |w: &str| StudyError::Missing(format!("strike run: no {w}"));
    let ratio = tr
        .channel(channels::COLLISION_RATIO)
        .ok_or_else(|| missing("ratio"))?
        .to_vec();
    let normal = tr
        .channel(channels::CONTACT_NORMAL_N)
        .ok_or_else(|| missing("contact force"))?;
    let t = tr.time_s();
    let span = contact_span(normal).map(|(a, b)| (a, b.unwrap_or(normal.len())));
    let det = c
        .cfg
        .collision
        .as_ref()
        .ok_or_else(|| missing("collision detection"))?;
    let n = det.thresholds_nm.len();
    let thresholds_nm: Vec<Vec<f64>> = match &det.schedule {
        Some(sc) => arm_speed(tr, n)?
            .iter()
            .map(|&v| sc.thresholds_nm[sc.band(v)].clone())
            .collect(),
        None => vec![det.thresholds_nm.clone(); t.len()],
    };
    let residual_nm = (1..=n)
        .map(|j| {
            tr.channel(channels::RESIDUAL_NM.joint(j))
                .map(<[f64]>::to_vec)
                .ok_or_else(|| missing("residual"))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let delay = c.cfg.controller.control.output_delay_s;
    let detected = span.and_then(|(a, e)| (a..e).find(|&k| ratio[k] > 1.0));
    let react_s = detected.map_or(f64::INFINITY, |k| t[k] + delay);
    let force_before_reaction_n = (0..t.len())
        .filter(|&k| t[k] <= react_s)
        .map(|k| normal[k])
        .fold(0.0, f64::max);
    let contact_point_m = span.and_then(|(a, _)| {
        let p = channels::CONTACT_POINT_M;
        Some([
            tr.channel(p.x)?[a],
            tr.channel(p.y)?[a],
            tr.channel(p.z)?[a],
        ])
    });
    Ok(StrikeOutcome {
        span,
        ratio,
        time_s: t,
        residual_nm,
        thresholds_nm,
        peak_force_n: normal.iter().copied().fold(0.0, f64::max),
        force_before_reaction_n,
        contact_point_m,
        torque: crate::analysis::torque::torque_quality(
            &out.commands,
            out.joints,
            c.cfg.control_ns as f64 * 1e-9,
        ),
    })
}

/// One strike run both ways.
#[derive(Clone, Debug)]
pub struct StrikeResult {
    /// The strike.
    pub strike: Strike,
    /// The detector alone (the law goes on).
    pub alone: StrikeOutcome,
    /// With its reaction.
    pub reacting: StrikeOutcome,
}

/// One residual over the whole study.
#[derive(Clone, Debug)]
pub struct ResidualStudy {
    /// The world's case.
    pub case: String,
    /// Its calibration on the calibrating seeds.
    pub calibration: Calibration,
    /// The world's thresholds (what it is judged at), N·m.
    pub thresholds_nm: Vec<f64>,
    /// The judged free runs.
    pub free: Vec<FreeRun>,
    /// The strikes.
    pub strikes: Vec<StrikeResult>,
}

/// The nearest-rank quantile `p` of `sorted` (NaN when empty).
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let k = ((p * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[k - 1]
}

impl ResidualStudy {
    /// Hours of judged free motion.
    pub fn judged_hours(&self) -> f64 {
        self.free.iter().map(|f| f.duration_s).sum::<f64>() / 3600.0
    }

    /// False alarms per hour of judged free motion at threshold scale `scale` (`payload`:
    /// Some(true) only the runs with the payload, Some(false) only those without).
    pub fn false_alarms_per_h(&self, scale: f64, payload: Option<bool>) -> f64 {
        let runs: Vec<&FreeRun> = self
            .free
            .iter()
            .filter(|f| payload.is_none_or(|p| p == (f.payload_kg > 0.0)))
            .collect();
        let hours = runs.iter().map(|f| f.duration_s).sum::<f64>() / 3600.0;
        runs.iter().map(|f| f.alarms(scale)).sum::<usize>() as f64 / hours.max(1e-12)
    }

    /// The delays of the strikes detected at `scale`, ms, sorted, and how many strikes there
    /// were.
    pub fn delays_ms(&self, scale: f64) -> (Vec<f64>, usize) {
        let mut d: Vec<f64> = self
            .strikes
            .iter()
            .filter_map(|s| s.alone.delay_s(scale).map(|x| 1e3 * x))
            .collect();
        d.sort_by(f64::total_cmp);
        (d, self.strikes.len())
    }

    /// The share of strikes detected at `scale`.
    pub fn detection_rate(&self, scale: f64) -> f64 {
        let (d, n) = self.delays_ms(scale);
        d.len() as f64 / n.max(1) as f64
    }

    /// Strikes isolated to their target, of those detected at the world's thresholds.
    pub fn isolation(&self) -> (usize, usize) {
        let detected: Vec<&StrikeResult> = self
            .strikes
            .iter()
            .filter(|s| s.alone.delay_s(1.0).is_some())
            .collect();
        let right = detected
            .iter()
            .filter(|s| s.alone.isolated() == Some(s.strike.target))
            .count();
        (right, detected.len())
    }

    /// The peak contact force over the strikes detected at the world's thresholds, alone and
    /// with the reaction, N: (median alone, median reacting, largest alone, largest reacting,
    /// median force when the reaction can first act).
    pub fn peak_forces_n(&self) -> (f64, f64, f64, f64, f64) {
        let detected: Vec<&StrikeResult> = self
            .strikes
            .iter()
            .filter(|s| s.alone.delay_s(1.0).is_some())
            .collect();
        let sorted = |f: &dyn Fn(&StrikeResult) -> f64| {
            let mut v: Vec<f64> = detected.iter().map(|s| f(s)).collect();
            v.sort_by(f64::total_cmp);
            v
        };
        let a = sorted(&|s| s.alone.peak_force_n);
        let r = sorted(&|s| s.reacting.peak_force_n);
        let b = sorted(&|s| s.reacting.force_before_reaction_n);
        (
            quantile(&a, 0.5),
            quantile(&r, 0.5),
            a.last().copied().unwrap_or(f64::NAN),
            r.last().copied().unwrap_or(f64::NAN),
            quantile(&b, 0.5),
        )
    }
}

/// The whole study for every residual in [`CASES`]: the calibration, the judged free runs and
/// `per_cell` strikes per target × speed band × mass, each run alone and with the reaction.
pub fn study(per_cell: usize) -> Result<Vec<ResidualStudy>, StudyError> {
    use rayon::prelude::*;
    let strikes = plan_strikes(per_cell)?;
    let jobs: Vec<(usize, usize, bool)> = (0..CASES.len())
        .flat_map(|c| (0..strikes.len()).flat_map(move |s| [(c, s, false), (c, s, true)]))
        .collect();
    let outcomes = jobs
        .par_iter()
        .map(|&(c, s, react)| run_strike(CASES[c], &strikes[s], react))
        .collect::<Result<Vec<_>, _>>()?;
    let mut out = Vec::new();
    for (ci, case) in CASES.iter().enumerate() {
        let thresholds_nm = open(case, &[])?
            .cfg
            .collision
            .as_ref()
            .map(|d| d.thresholds_nm.clone())
            .ok_or_else(|| {
                StudyError::Missing(format!("case `{case}` has no collision detection"))
            })?;
        let calibration = calibrate(case)?;
        let free = free_runs(case)?;
        let base = ci * strikes.len() * 2;
        let strikes = strikes
            .iter()
            .enumerate()
            .map(|(si, s)| StrikeResult {
                strike: s.clone(),
                alone: outcomes[base + 2 * si].clone(),
                reacting: outcomes[base + 2 * si + 1].clone(),
            })
            .collect();
        out.push(ResidualStudy {
            case: case.to_string(),
            calibration,
            thresholds_nm,
            free,
            strikes,
        });
    }
    Ok(out)
}
