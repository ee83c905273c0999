//! The actuators' energy, ∫ Σ_i |P_i| dt with P_i each motor's power, P2 = τ2 θ̇2 and
//! P3 = τ3 (θ̇3 − θ̇2) (motor 3 turns the relative angle; Appendix 5's P = (p1, …, pm), each
//! actuator's output on its own: |τᵀθ̇| would credit one motor with what the other gives back),
//! measured and predicted:
//!
//! - **measured**, `analysis/actuators/energy_j`: the torque the joints got
//!   (`plant/joint*/tau_applied_nm`) on their true rates, accumulated over the record rows
//!   (rectangle rule);
//! - **predicted**, `theory/actuators/energy_j`: the controller's model along the plan with the
//!   tip on it (`controllers::space::Space::plan_energy_j`), accumulated at the same rows — what
//!   the least-energy planner minimises.

use crate::channels::{self, Trace};
use crate::params::RunConfig;
use controllers::Law;

/// The measured energy up to each row, J.
pub fn measured_j(cfg: &RunConfig, trace: &Trace) -> Option<Vec<f64>> {
    let two = cfg.plant.joints() == 2;
    let time = trace.time_s();
    let tau2 = trace.channel(channels::TAU_APPLIED_NM.at(0))?;
    let w2 = trace.channel(channels::QD_RAD_S.at(0))?;
    let (tau3, w3) = if two {
        (
            trace.channel(channels::TAU_APPLIED_NM.at(1))?,
            trace.channel(channels::QD_RAD_S.at(1))?,
        )
    } else {
        (tau2, w2)
    };
    let mut e = 0.0;
    let mut out = Vec::with_capacity(time.len());
    for k in 0..time.len() {
        if k > 0 {
            let mut p = (tau2[k] * w2[k]).abs();
            if two {
                p += (tau3[k] * (w3[k] - w2[k])).abs();
            }
            e += p * (time[k] - time[k - 1]);
        }
        out.push(e);
    }
    Some(out)
}

/// Whether a run gets the energy channels: the Cartesian law on the 2-DOF arm with a planned path
/// (`[x0.path]`).
pub fn applies(cfg: &RunConfig) -> bool {
    matches!(cfg.controller.law, Law::Cartesian(_))
        && cfg.plant.link3.is_some()
        && cfg.controller.path.plan.is_some()
}

/// The model's energy along the plan up to each row, J, where [`applies`].
pub fn predicted_j(cfg: &RunConfig, trace: &Trace) -> Option<Vec<f64>> {
    let (Law::Cartesian(target), true) = (cfg.controller.law, applies(cfg)) else {
        return None;
    };
    let space = cfg.space(&target);
    let elbow = cfg.elbow_sign();
    let time = trace.time_s();
    let mut e = 0.0;
    let mut out = Vec::with_capacity(time.len());
    for k in 0..time.len() {
        if k > 0 {
            let (de, _) = space.plan_energy_j(
                &cfg.controller.path,
                elbow,
                time[k - 1],
                time[k],
                time[k] - time[k - 1],
            )?;
            e += de;
        }
        out.push(e);
    }
    Some(out)
}

/// Adds both channels where the run has a plan.
pub fn add_energy(cfg: &RunConfig, trace: &mut Trace) {
    let (Some(pred), Some(meas)) = (predicted_j(cfg, trace), measured_j(cfg, trace)) else {
        return;
    };
    trace.names.push(channels::THEORY_ENERGY_J.into());
    trace.data.push(pred);
    trace.names.push(channels::MEASURED_ENERGY_J.into());
    trace.data.push(meas);
}
