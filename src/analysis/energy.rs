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
//!   the least-energy planner minimises. On the 2-DOF arm and the 3-DOF arm (its path on its
//!   plane); a URDF arm has no prediction (`analysis::space`: more joints than task axes).

use crate::analysis::space::{task_of, AnyTask, PlaneTask};
use crate::channels::{self, Trace};
use crate::params::RunConfig;

/// The measured energy up to each row, J: every motor's |τ q̇| on its own joint's rate (axis
/// 1's q̇1 on the 3-DOF arm, θ̇2, and θ̇3 − θ̇2).
pub fn measured_j(cfg: &RunConfig, trace: &Trace) -> Option<Vec<f64>> {
    let layout = channels::Layout::of(cfg);
    let time = trace.time_s();
    let mut tau = Vec::new();
    let mut rate = Vec::new();
    for i in 0..layout.joints {
        tau.push(trace.channel(layout.joint(channels::TAU_APPLIED_NM, i))?);
        rate.push(trace.channel(layout.joint(channels::QD_RAD_S, i))?);
    }
    // Joint 3's channel is the absolute θ̇3: its motor turns θ3 − θ2.
    let j3 = (layout.first_joint + layout.joints > 3).then(|| 3 - layout.first_joint);
    let mut e = 0.0;
    let mut out = Vec::with_capacity(time.len());
    for k in 0..time.len() {
        if k > 0 {
            let mut p = 0.0;
            for i in 0..layout.joints {
                let w = match j3 {
                    Some(j) if j == i => rate[i][k] - rate[i - 1][k],
                    _ => rate[i][k],
                };
                p += (tau[i][k] * w).abs();
            }
            e += p * (time[k] - time[k - 1]);
        }
        out.push(e);
    }
    Some(out)
}

/// Whether a run gets the energy channels: the Cartesian law on the 2-DOF or the 3-DOF arm (a
/// task with as many axes as joints, `analysis::space`) with a planned path (`[x0.path]`).
pub fn applies(cfg: &RunConfig) -> bool {
    cfg.controller.path.plan.is_some() && task_of(cfg, "", "").is_ok()
}

/// The model's energy along the plan up to each row, J, where [`applies`].
pub fn predicted_j(cfg: &RunConfig, trace: &Trace) -> Option<Vec<f64>> {
    cfg.controller.path.plan.as_ref()?;
    match task_of(cfg, "", "").ok()? {
        AnyTask::Planar(t) => predicted_on(cfg, &t, trace),
        AnyTask::Spatial(t) => predicted_on(cfg, &t, trace),
    }
}

fn predicted_on<const N: usize>(
    cfg: &RunConfig,
    task: &PlaneTask<N>,
    trace: &Trace,
) -> Option<Vec<f64>> {
    let time = trace.time_s();
    let mut data = task.space.data();
    let mut e = 0.0;
    let mut out = Vec::with_capacity(time.len());
    for k in 0..time.len() {
        if k > 0 {
            let (de, _) = task.plan_energy_j(
                &mut data,
                &cfg.controller.path,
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
