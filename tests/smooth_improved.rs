//! The improved chain commands a torque a real arm could run, in every world that has an
//! improved case: no tick at the controller's clamp where the paper chain has none, a
//! tick-to-tick RMS at most 2× the paper chain's (and 2× the force-sensor bound's where the world
//! has one), a peak at most 1.5× the paper chain's — on the identified model and with its
//! Coulomb friction 1 % higher and 1 % lower (the size of the identification's error). In
//! `damped-oscillation` (Table 3 friction on) the paper's chain never breaks joint 2 away, so
//! its torque is that of an arm that does not do the task; realising the target does break it
//! away — the target's release needs more than 1.5× the paper chain's peak on motor 2
//! (I J⁻¹ẍ + g + Coulomb) — and there the force-sensor bound is the yardstick instead: the improved
//! chain within the same factors of the bound's torque. Each criterion has one D/A step (2 τ_max/4096) of
//! floor: a torque change below it never reaches the arm.

mod common;
use common::*;
use ddarm::analysis::report::torques;
use ddarm::analysis::theory::release_torque_nm;
use ddarm::analysis::torque::JointTorque;
use ddarm::{Knobs, RunConfig, RunOutput};

/// (world, paper case, improved case, bound case or none).
const PAIRS: &[(&str, &str, &str, Option<&str>)] = &[
    (
        "collision",
        "low_impedance",
        "low_impedance-improved",
        Some("low_impedance-force-sensor"),
    ),
    ("link2-step", "xi70", "xi70-improved", None),
    ("link2-step", "xi50", "xi50-improved", None),
    ("damped-oscillation-2hz", "paper", "improved", None),
    ("trajectory", "paper", "improved", None),
    ("surface", "paper", "improved", None),
    ("obstacle", "paper-numbers", "improved", None),
];

/// The model's Coulomb friction scaled by `f` on both joints, as overrides.
fn coulomb(world: &str, f: f64) -> Vec<String> {
    let m = config(world, &Knobs::default(), &[]).controller.model;
    let mut v = vec![format!(
        "model.link2.coulomb_nm={:?}",
        m.link2.coulomb_nm * f
    )];
    if let Some(l3) = m.link3 {
        v.push(format!("model.link3.coulomb_nm={:?}", l3.coulomb_nm * f));
    }
    v
}

fn runs(world: &str, sets: &[String], cases: &[&str]) -> Vec<(String, RunConfig, RunOutput)> {
    let sets: Vec<&str> = sets.iter().map(String::as_str).collect();
    run_cases_where(world, &Knobs::default(), &sets, |c| cases.contains(&c))
}

fn torque_of(runs: &[(String, RunConfig, RunOutput)], case: &str) -> Vec<JointTorque> {
    let (_, cfg, out) = runs.iter().find(|(n, _, _)| n == case).expect("case");
    torques(cfg, out)
}

/// One step of the D/A per motor, 2 τ_max / 2^bits: a torque change smaller than that is not
/// one the arm receives, so the criteria are judged with it as their floor.
fn dac_step(world: &str) -> [f64; 2] {
    let cfg = config(world, &Knobs::default(), &[]);
    let limits = cfg.plant.torque_limits_nm();
    let bits = cfg.actuation.dac_bits;
    [0, 1].map(|i| {
        if bits > 0 {
            2.0 * limits[i] / f64::from(1u32 << bits)
        } else {
            0.0
        }
    })
}

/// The three criteria of `imp` against `yard` (the paper chain's, or the bound's); the
/// clamp criterion only where `yard` never clamps; each with one D/A step of floor.
fn judge(
    label: &str,
    imp: &[JointTorque],
    yard: &[JointTorque],
    lsb: [f64; 2],
    failures: &mut Vec<String>,
) {
    for (j, (i, p)) in imp.iter().zip(yard).enumerate() {
        let motor = j + 2;
        println!(
            "{label}, motor {motor}: peak {:.2} vs {:.2} N·m, tick RMS {:.3} vs {:.3} N·m, clamped {} vs {}",
            i.peak_nm, p.peak_nm, i.tick_rms_nm, p.tick_rms_nm, i.clamped_ticks, p.clamped_ticks
        );
        if p.clamped_ticks == 0 && i.clamped_ticks > 0 {
            failures.push(format!(
                "{label}, motor {motor}: {} clamped ticks",
                i.clamped_ticks
            ));
        }
        if i.tick_rms_nm > 2.0 * p.tick_rms_nm + lsb[j] {
            failures.push(format!(
                "{label}, motor {motor}: tick RMS {:.3} > 2 × {:.3}",
                i.tick_rms_nm, p.tick_rms_nm
            ));
        }
        if i.peak_nm > 1.5 * p.peak_nm + lsb[j] {
            failures.push(format!(
                "{label}, motor {motor}: peak {:.2} > 1.5 × {:.2}",
                i.peak_nm, p.peak_nm
            ));
        }
    }
}

#[test]
fn the_improved_torque_is_as_smooth_as_the_paper_chains() {
    let mut failures = Vec::new();
    for &(world, paper, improved, bound) in PAIRS {
        for f in [1.0, 1.01, 0.99] {
            let sets = coulomb(world, f);
            let mut cases = vec![paper, improved];
            cases.extend(bound);
            let r = runs(world, &sets, &cases);
            let imp = torque_of(&r, improved);
            let label = format!("{world}/{improved} (model Cf × {f})");
            let lsb = dac_step(world);
            let p = torque_of(&r, paper);
            judge(&format!("{label} vs {paper}"), &imp, &p, lsb, &mut failures);
            if let Some(b) = bound {
                let b_t = torque_of(&r, b);
                judge(&format!("{label} vs {b}"), &imp, &b_t, lsb, &mut failures);
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn with_coulomb_friction_the_bound_is_the_yardstick_where_the_paper_chain_sticks() {
    let mut failures = Vec::new();
    for f in [1.0, 1.01, 0.99] {
        let sets = coulomb("damped-oscillation", f);
        let r = runs("damped-oscillation", &sets, &["paper", "improved"]);
        let mut with_sensor = sets.clone();
        with_sensor.push("controller.sensing='force-sensor'".into());
        let b = runs("damped-oscillation", &with_sensor, &["improved"]);
        let (paper, imp, bound) = (
            torque_of(&r, "paper"),
            torque_of(&r, "improved"),
            torque_of(&b, "improved"),
        );
        // The paper's chain leaves joint 2 stuck: its command never reaches Cf2.
        let cf2 = config("damped-oscillation", &Knobs::default(), &[])
            .controller
            .model
            .link2
            .coulomb_nm
            * f;
        assert!(
            paper[0].peak_nm < cf2,
            "paper chain's peak {} ≥ Cf2 {cf2}",
            paper[0].peak_nm
        );
        // Physics: the target's release needs more than 1.5× the paper chain's peak on motor 2
        // (I J⁻¹ẍ + g + Coulomb, analysis::theory::release_torque_nm), so the criterion
        // against the paper's chain excludes every chain that realises the target.
        let (_, cfg, out) = r.iter().find(|(n, _, _)| n == "paper").expect("paper run");
        let floor = release_torque_nm(cfg, &out.trace).expect("a release")[0].abs();
        let lsb = dac_step("damped-oscillation")[0];
        assert!(
            floor > 1.5 * paper[0].peak_nm + lsb,
            "release floor {floor} vs 1.5 × the paper's peak {}",
            paper[0].peak_nm
        );
        // And so does the bound (the target fed the true force), measured.
        assert!(
            bound[0].peak_nm > 1.5 * paper[0].peak_nm,
            "{bound:?} vs {paper:?}"
        );
        judge(
            &format!("damped-oscillation/improved (model Cf × {f}) vs the force-sensor bound"),
            &imp,
            &bound,
            dac_step("damped-oscillation"),
            &mut failures,
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
