//! A UR5 and a Panda from their URDFs under the paper's chain and the improved one: free of the
//! model's error (its own numbers, no Coulomb friction) the UR5 follows (13)–(21) on x, y, z to
//! within two pulses at the tip, and with the world's named model error within the static offset
//! that error explains; the Panda pressing on a compliant table keeps contact through the slide
//! with the normal force Kz × depth in series with the table, to within the force the model's
//! 10 % friction error and the tip's friction moment put through J̄ᵀ. No torque is clamped.

mod common;

use common::{ch, run_cases_where};
use controllers::chain::{crba, gravity, tip_jacobian, SerialChain};
use ddarm::analysis::report::{contact_share, force_vs_period_truth, judged_span_s, torques};
use ddarm::analysis::tracking::tracking_report;
use ddarm::channels::{FORCE_EST_N, FORCE_TRUE_N};
use ddarm::{Knobs, RunConfig, RunOutput};
use nalgebra::{DMatrix, DVector};

fn case<'a>(
    runs: &'a [(String, RunConfig, RunOutput)],
    name: &str,
) -> (&'a RunConfig, &'a RunOutput) {
    let (_, cfg, out) = runs
        .iter()
        .find(|(n, _, _)| n == name)
        .unwrap_or_else(|| panic!("case {name}"));
    assert!(out.fault.is_none(), "{name}: {:?}", out.fault);
    for (i, q) in torques(cfg, out).iter().enumerate() {
        println!(
            "{name} motor {}: peak {:.2} N·m, tick RMS {:.3} N·m, clamped {}",
            i + 1,
            q.peak_nm,
            q.tick_rms_nm,
            q.clamped_ticks
        );
    }
    assert_eq!(
        out.clipped(),
        0,
        "{name} clipped a torque (actuators {:?}, controller {:?})",
        out.saturated_steps,
        out.clamped_ticks()
    );
    (cfg, out)
}

/// J̄ᵀ = Λ J M⁻¹ (the tip's rows) of `chain` at `q`: a joint torque's force at the tip.
fn jbar_t(chain: &SerialChain, q: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut data = chain.data();
    let m = crba(chain, &mut data, q).clone();
    let j6 = tip_jacobian(chain, &mut data, q).clone();
    let j = j6.rows(0, 3).into_owned();
    let minv = m.try_inverse().expect("M regular");
    let lambda = (&j * &minv * j.transpose())
        .try_inverse()
        .expect("Λ regular");
    (lambda * j * minv, j6.rows(3, 3).into_owned())
}

/// The plant's chain, the model's, the start, and J̄ᵀ and the rotational Jacobian there.
fn at_start(
    cfg: &RunConfig,
) -> (
    SerialChain,
    SerialChain,
    Vec<f64>,
    DMatrix<f64>,
    DMatrix<f64>,
) {
    let plant = cfg.plant.chain();
    let model = cfg
        .spatial
        .as_ref()
        .expect("spatial")
        .chain(&cfg.controller.model);
    let q0 = cfg.q0_joint_rad();
    let (jbt, jw) = jbar_t(&plant, &q0);
    (plant, model, q0, jbt, jw)
}

#[test]
fn the_ur5_follows_13_to_21_within_its_model_error() {
    // Free of the model's error: the chains' own accuracy, two pulses at the tip.
    let knobs = Knobs {
        perfect_model: true,
        no_coulomb: true,
        ..Knobs::default()
    };
    let runs = run_cases_where("ur5-trajectory", &knobs, &[], |_| true);
    for name in ["paper", "improved"] {
        let (cfg, out) = case(&runs, name);
        assert_eq!(out.joints, 6);
        let r = tracking_report(cfg, &out.trace).expect("free space");
        println!("{name}, perfect model, no Coulomb: {r:?}");
        assert!(
            r.rms_from_theory_m < 2.0 * r.quantization_m,
            "{name}: tip − theory RMS {:.5} m against two pulses at the tip {:.5} m",
            r.rms_from_theory_m,
            2.0 * r.quantization_m
        );
    }
    // With the world's model (2 % heavy, friction 10 % low) and the plant's Coulomb friction:
    // the static offset they explain at the start, |J̄ᵀ Δg| + Σ|J̄ᵀ| Cf over Kd per axis.
    let runs = run_cases_where("ur5-trajectory", &Knobs::default(), &[], |c| {
        c == "paper" || c == "improved"
    });
    let (cfg, _) = case(&runs, "paper");
    let (plant, model, q0, jbt, _) = at_start(cfg);
    let g = |c: &SerialChain| DVector::from_column_slice(gravity(c, &mut c.data(), &q0).as_slice());
    let dg = g(&model) - g(&plant);
    let cf = DVector::from_iterator(6, plant.joints.iter().map(|j| j.coulomb_nm));
    let k = cfg
        .spatial
        .as_ref()
        .and_then(|s| s.target())
        .expect("target")
        .stiffness_n_m;
    let offset = (&jbt * &dg).abs() + jbt.abs() * cf;
    let bound = (0..3)
        .map(|a| (offset[a] / k[a]).powi(2))
        .sum::<f64>()
        .sqrt();
    for name in ["paper", "improved"] {
        let (cfg, out) = case(&runs, name);
        let r = tracking_report(cfg, &out.trace).expect("free space");
        println!("{name}: {r:?}; static bound {bound:.5} m");
        assert!(
            r.rms_from_theory_m < bound,
            "{name}: tip − theory RMS {:.5} m against the model error's static bound {bound:.5} m",
            r.rms_from_theory_m
        );
    }
}

#[test]
fn the_panda_presses_on_the_table_with_kz_times_depth() {
    let runs = run_cases_where("panda-surface", &Knobs::default(), &[], |c| {
        c == "paper" || c == "improved"
    });
    for name in ["paper", "improved"] {
        let (cfg, out) = case(&runs, name);
        assert_eq!(out.joints, 7);
        let (share, mean) = contact_share(&out.trace).expect("a surface run");
        let (truth, est_rms) = force_vs_period_truth(cfg, &out.trace).expect("force channels");
        let law = match cfg.controller.law {
            controllers::Law::Cartesian(t) => t,
            _ => panic!("cartesian"),
        };
        let (surface, contact) = (
            cfg.env.surface.expect("table"),
            cfg.env.contact.expect("tip"),
        );
        let depth = surface.height_m + contact.tip_radius_m - cfg.controller.path.start[1];
        let (kz, ks) = (
            law.stiffness_n_m[1],
            surface.stiffness_n_m.expect("compliant"),
        );
        let series = kz * ks / (kz + ks) * depth;
        // What the model's friction error (the plant's Cf less the model's) and the tip's
        // friction moment r μ Fn (about the sliding direction's normal, x) put on the tip along
        // z, through J̄ᵀ at the start.
        let (plant, model, _, jbt, jw) = at_start(cfg);
        let dcf = DVector::from_iterator(
            7,
            plant
                .joints
                .iter()
                .zip(&model.joints)
                .map(|(p, m)| (p.coulomb_nm - m.coulomb_nm).abs()),
        );
        let moment = contact.tip_radius_m * surface.friction * series;
        let tau_m = jw.transpose() * DVector::from_column_slice(&[moment, 0.0, 0.0]);
        let bound = (jbt.row(2).abs() * dcf)[0] + (jbt.row(2) * tau_m)[0].abs();
        println!(
            "{name}: contact {:.1} % of the span, mean normal {mean:.4} N against {series:.4} N (± {bound:.4} N); F̂ RMS error {est_rms:.3} N of {truth:.3} N",
            100.0 * share
        );
        assert!(
            share > 0.99,
            "{name}: contact lost, {:.1} % held",
            100.0 * share
        );
        assert!(
            (mean - series).abs() < bound,
            "{name}: mean normal {mean:.4} N against Kz × depth in series {series:.4} N ± {bound:.4} N"
        );
        // F̂'s bias along z over the judged span: the same model error, the same bound.
        let (from_s, to_s) = judged_span_s(&out.trace);
        let t = out.trace.time_s();
        let (est, tru) = (ch(out, FORCE_EST_N.z), ch(out, FORCE_TRUE_N.z));
        let span: Vec<usize> = (0..t.len())
            .filter(|&k| t[k] >= from_s && t[k] <= to_s)
            .collect();
        let bias = span.iter().map(|&k| est[k] - tru[k]).sum::<f64>() / span.len() as f64;
        println!("{name}: F̂ − F along z, mean over the span {bias:+.4} N");
        assert!(
            bias.abs() < bound,
            "{name}: F̂ bias {bias:.4} N against ± {bound:.4} N"
        );
    }
}
