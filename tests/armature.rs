//! A joint's armature is inertia the plant carries and the model knows: a pendulum whose joint
//! has an armature J_a equal to its own inertia about the joint swings √2 times slower in the
//! Rapier plant, its period 2π √((I_O + J_a) / (m g l)) (1 + θ0²/16), and the chain's CRBA and
//! RNEA add J_a to M's diagonal and J_a q̈ to τ.

use controllers::chain::{crba, rnea, ChainJoint, SerialChain};
use ddarm::sim::multibody::passive_release;
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

const MASS_KG: f64 = 1.0;
const COM_M: f64 = 0.3;
const I_COM_KGM2: f64 = 0.01;
const G_M_S2: f64 = 9.81;

fn pendulum(armature_kgm2: f64) -> SerialChain {
    SerialChain {
        joints: vec![ChainJoint {
            name: "joint".into(),
            origin_m: Vector3::zeros(),
            rotation: Rotation3::identity(),
            axis: Unit::new_normalize(Vector3::x()),
            mass_kg: MASS_KG,
            com_m: Vector3::new(0.0, 0.0, -COM_M),
            inertia_com_kgm2: Matrix3::identity() * I_COM_KGM2,
            viscous_nms_rad: 0.0,
            coulomb_nm: 0.0,
            torque_limit_nm: 10.0,
            armature_kgm2,
        }],
        tip_m: Vector3::new(0.0, 0.0, -0.4),
        gravity_m_s2: Vector3::new(0.0, 0.0, -G_M_S2),
        coulomb_band_rad_s: 0.0,
    }
}

/// The swing's period from its upward zero crossings (linear interpolation between samples).
fn period_s(chain: &SerialChain, theta0_rad: f64) -> f64 {
    let step_s = 1.25e-4;
    let swing = passive_release(chain, &[theta0_rad], &[0.0], step_s, 6.0, 1).expect("plant");
    let crossings: Vec<f64> = swing
        .windows(2)
        .filter(|w| w[0].1[0] < 0.0 && w[1].1[0] >= 0.0)
        .map(|w| {
            let (t0, q0, q1) = (w[0].0, w[0].1[0], w[1].1[0]);
            t0 + step_s * (-q0) / (q1 - q0)
        })
        .collect();
    assert!(crossings.len() >= 3, "{} crossings", crossings.len());
    (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64
}

#[test]
fn an_armature_slows_the_plants_swing_as_its_inertia_predicts() {
    let i_o = I_COM_KGM2 + MASS_KG * COM_M * COM_M;
    let theta0 = 0.05;
    let theory = |j_a: f64| {
        2.0 * std::f64::consts::PI
            * ((i_o + j_a) / (MASS_KG * G_M_S2 * COM_M)).sqrt()
            * (1.0 + theta0 * theta0 / 16.0)
    };
    let (bare, geared) = (
        period_s(&pendulum(0.0), theta0),
        period_s(&pendulum(i_o), theta0),
    );
    println!(
        "period without armature {bare:.6} s (theory {:.6}), with J_a = I_O {geared:.6} s (theory {:.6}); ratio {:.6}",
        theory(0.0),
        theory(i_o),
        geared / bare
    );
    // The amplitude's next term (θ0⁴ ≈ 6e-6) and the step's first-order error in the phase
    // ((ω h)² ≈ 1e-7) are both far below 1e-4.
    for (got, want) in [(bare, theory(0.0)), (geared, theory(i_o))] {
        assert!(
            (got / want - 1.0).abs() <= 1e-4,
            "period {got} s against {want} s"
        );
    }
    assert!(((geared / bare) / 2f64.sqrt() - 1.0).abs() <= 1e-4);
}

#[test]
fn the_models_crba_and_rnea_carry_the_armature() {
    let (plain, geared) = (pendulum(0.0), pendulum(0.07));
    let (mut dp, mut dg) = (plain.data(), geared.data());
    let q = [0.4];
    let m_diff = crba(&geared, &mut dg, &q)[(0, 0)] - crba(&plain, &mut dp, &q)[(0, 0)];
    let tau_diff = rnea(&geared, &mut dg, &q, &[1.3], &[2.0])[0]
        - rnea(&plain, &mut dp, &q, &[1.3], &[2.0])[0];
    assert!((m_diff - 0.07).abs() <= 1e-15, "M gained {m_diff}");
    assert!((tau_diff - 0.14).abs() <= 1e-14, "τ gained {tau_diff}");
}
