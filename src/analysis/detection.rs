//! Collision detection judged against the truth (issue 28): the true contact's start from the
//! plant's contact force, the detector's declaration from its own flag, the delay between them,
//! the contact force the arm pressed with before its reaction could act, and the false alarms —
//! a declaration with no contact. At a scale s of the thresholds an alarm is a recorded detection
//! ratio ρ = max_i |r_i| / r_th,i above s (each row's ρ the peak over the detector's window, so no
//! tick's peak falls between rows), the detector re-armed [`REFRACTORY_S`] after each (a
//! protective stop and its restart): what the threshold curve of `figures --only detection`
//! counts (crate::detection_study).

use crate::channels;
use crate::outcome::RunOutput;
use crate::params::RunConfig;

/// Alarms less than this apart are one episode (a cobot's protective stop lasts longer).
pub const REFRACTORY_S: f64 = 0.5;

/// The first contact in a contact-force series: the first row with a force on the arm, and
/// the first row after it without one (None while the contact lasts to the end).
pub fn contact_span(normal: &[f64]) -> Option<(usize, Option<usize>)> {
    let first = normal.iter().position(|&f| f > 0.0)?;
    let end = normal[first..]
        .iter()
        .position(|&f| f <= 0.0)
        .map(|k| first + k);
    Some((first, end))
}

/// What a run's detection did, against the plant's contact.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DetectionReport {
    /// The first row with a contact force on the arm, s (None: no contact).
    pub contact_s: Option<f64>,
    /// The first row the detector declares a collision, s (None: never).
    pub detected_s: Option<f64>,
    /// Declared before any contact: a false alarm.
    pub false_alarm: bool,
    /// The largest contact normal force from the contact's start to the detection plus the
    /// controller's output delay (when its reaction can first act), N.
    pub peak_force_before_reaction_n: f64,
    /// The largest contact normal force of the run, N.
    pub peak_force_n: f64,
    /// The largest detection ratio before the contact (or over the run without one).
    pub ratio_before_contact: f64,
}

impl DetectionReport {
    /// Detection − contact, s (None without both).
    pub fn delay_s(&self) -> Option<f64> {
        Some(self.detected_s? - self.contact_s?)
    }
}

/// The report of a run with collision detection (None without it).
pub fn detection_report(cfg: &RunConfig, out: &RunOutput) -> Option<DetectionReport> {
    let tr = &out.trace;
    let flag = tr.channel(channels::COLLISION_DETECTED)?;
    let ratio = tr.channel(channels::COLLISION_RATIO)?;
    let normal = tr.channel(channels::CONTACT_NORMAL_N)?;
    let t = tr.time_s();
    let first_contact = contact_span(normal).map(|c| c.0);
    let first_flag = flag.iter().position(|&f| f > 0.5);
    let contact_s = first_contact.map(|k| t[k]);
    let detected_s = first_flag.map(|k| t[k]);
    let until = first_contact.unwrap_or(t.len());
    let ratio_before_contact = ratio[..until].iter().copied().fold(0.0, f64::max);
    let react_s = detected_s.map_or(f64::INFINITY, |d| d + cfg.controller.control.output_delay_s);
    let peak_force_before_reaction_n = (0..t.len())
        .filter(|&k| t[k] <= react_s)
        .map(|k| normal[k])
        .fold(0.0, f64::max);
    Some(DetectionReport {
        contact_s,
        detected_s,
        false_alarm: match (first_flag, first_contact) {
            (Some(f), Some(c)) => f < c,
            (Some(_), None) => true,
            _ => false,
        },
        peak_force_before_reaction_n,
        peak_force_n: normal.iter().copied().fold(0.0, f64::max),
        ratio_before_contact,
    })
}

/// The summary's detection lines.
pub fn detection_summary(cfg: &RunConfig, r: &DetectionReport) -> String {
    let residual = match cfg.collision.as_ref() {
        Some(c) => match c.residual {
            controllers::collision::Residual::Model => "model residual (27)".to_string(),
            controllers::collision::Residual::Momentum { hz, velocity } => match velocity {
                controllers::collision::ObserverVelocity::Estimate => {
                    format!("momentum observer at {hz} Hz")
                }
                controllers::collision::ObserverVelocity::PulseInterval => {
                    format!("momentum observer at {hz} Hz on the pulse-interval rates")
                }
                controllers::collision::ObserverVelocity::Blend { lo_rad_s, hi_rad_s } => {
                    format!("momentum observer at {hz} Hz on the pulse-interval rates with the arm below {lo_rad_s} rad/s, the estimate above {hi_rad_s}")
                }
            },
        },
        None => return String::new(),
    };
    let at = |x: Option<f64>| x.map_or("never".to_string(), |v| format!("{v:.4} s"));
    let delay = r
        .delay_s()
        .map_or("—".to_string(), |d| format!("{:.1} ms", 1e3 * d));
    format!(
        "detection  {residual}: contact {}, declared {} (delay {delay}{}); contact force before the reaction can act {:.2} N (peak of the run {:.2} N); largest |r|/r_th before contact {:.3}\n",
        at(r.contact_s),
        at(r.detected_s),
        if r.false_alarm { ", A FALSE ALARM" } else { "" },
        r.peak_force_before_reaction_n,
        r.peak_force_n,
        r.ratio_before_contact
    )
}

/// Alarms at threshold scale `scale` over rows of a detection ratio `ratio` at times `time_s`,
/// as a cobot would stop on them: a row with ρ > `scale` is an alarm (a protective stop), after
/// which the detector is re-armed [`REFRACTORY_S`] later — so a residual that stays above the
/// threshold raises an alarm every [`REFRACTORY_S`].
pub fn alarm_episodes(ratio: &[f64], time_s: &[f64], scale: f64) -> usize {
    let mut alarms = 0;
    let mut rearmed_s = f64::NEG_INFINITY;
    for (&r, &t) in ratio.iter().zip(time_s) {
        if r > scale && t >= rearmed_s {
            alarms += 1;
            rearmed_s = t + REFRACTORY_S;
        }
    }
    alarms
}
