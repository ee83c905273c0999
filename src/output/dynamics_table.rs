//! The model's dynamics at random states, as JSON (`ddarm export --states N`): what another
//! tool's model of the exported URDF must reproduce. For each state q, q̇, q̈ (seeded, uniform
//! within the joints' ranges, ±3 rad/s, ±10 rad/s²): M(q) by CRBA, the rigid-body RNEA(q, q̇, q̈)
//! (no friction, as Pinocchio's `rnea`), the gravity torques g(q) and the tip's geometric
//! Jacobian (rows v_x, v_y, v_z, ω_x, ω_y, ω_z in world axes), each in relative joint
//! coordinates, and the joint-torque regressor Y(q, q̇, q̈) (n × 10 n, Pinocchio's parameter order:
//! `controllers::regressor`). `tests/xcheck/pinocchio_check.py` compares them with Pinocchio.

use controllers::chain::{crba, gravity, rnea, tip_jacobian, SerialChain};
use controllers::regressor::joint_torque_regressor;
use controllers::seeded::Uniform;
use serde::Serialize;

/// One state and the model's answers there.
#[derive(Serialize)]
struct Row {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    mass_matrix: Vec<Vec<f64>>,
    rnea: Vec<f64>,
    gravity: Vec<f64>,
    tip_jacobian: Vec<Vec<f64>>,
    regressor: Vec<Vec<f64>>,
}

/// The file: the gravity the model used, each joint's armature (URDF has no element for it,
/// so the reader sets it from here), then the rows.
#[derive(Serialize)]
struct Table {
    gravity_m_s2: [f64; 3],
    armature_kgm2: Vec<f64>,
    rows: Vec<Row>,
}

/// `n` states of `chain` drawn with `seed` within ±`range_rad` per joint, and the model's
/// answers, as pretty JSON.
pub fn dynamics_table(chain: &SerialChain, range_rad: &[f64], n: usize, seed: u64) -> String {
    let dof = chain.dof();
    let mut data = chain.data();
    let mut rng = Uniform(seed);
    let rows = (0..n)
        .map(|_| {
            let q: Vec<f64> = (0..dof)
                .map(|i| {
                    let r = range_rad.get(i).copied().unwrap_or(std::f64::consts::PI);
                    rng.next(-r, r)
                })
                .collect();
            let qd: Vec<f64> = (0..dof).map(|_| rng.next(-3.0, 3.0)).collect();
            let qdd: Vec<f64> = (0..dof).map(|_| rng.next(-10.0, 10.0)).collect();
            let m = crba(chain, &mut data, &q);
            let mass_matrix = m.row_iter().map(|r| r.iter().copied().collect()).collect();
            let tau = rnea(chain, &mut data, &q, &qd, &qdd)
                .iter()
                .copied()
                .collect();
            let g = gravity(chain, &mut data, &q).iter().copied().collect();
            let j = tip_jacobian(chain, &mut data, &q);
            let tip_jacobian = j.row_iter().map(|r| r.iter().copied().collect()).collect();
            let y = joint_torque_regressor(chain, &mut data, &q, &qd, &qdd);
            let regressor = y.row_iter().map(|r| r.iter().copied().collect()).collect();
            Row {
                q,
                qd,
                qdd,
                mass_matrix,
                rnea: tau,
                gravity: g,
                tip_jacobian,
                regressor,
            }
        })
        .collect();
    let g = chain.gravity_m_s2;
    let table = Table {
        gravity_m_s2: [g.x, g.y, g.z],
        armature_kgm2: chain.joints.iter().map(|j| j.armature_kgm2).collect(),
        rows,
    };
    serde_json::to_string_pretty(&table).unwrap_or_default()
}
