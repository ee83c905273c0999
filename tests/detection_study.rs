//! Collision detection on the Panda judged on motion it was not tuned on (issue 39): a fast
//! strike on the tip is told by both residuals, the improved one no later and naming the tip;
//! an unknown payload is the plant's alone, and both residuals read its gravity as the external
//! torque it is. (The whole study — the calibration, 30 min of judged motion, 48
//! strikes — is the detection figure's, run by `.ci/run` through tests/figures.rs.)

use ddarm::detection_study as study;

/// The plant carries `plant.payload_kg` at the tip; the controller's model does not.
#[test]
fn an_unknown_payload_is_the_plants_alone() {
    let open = |sets: &[&str]| {
        let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
        ddarm::Experiment::open_where(study::WORLD, &sets, &ddarm::Knobs::default(), |c| {
            c == "paper"
        })
        .expect("world")
        .cases
        .remove(0)
    };
    let bare = open(&[]);
    let loaded = open(&["plant.payload_kg=0.5"]);
    let mass = |c: &ddarm::Case| c.cfg.plant.urdf.as_ref().expect("urdf").chain.mass_kg();
    assert!((mass(&loaded) - mass(&bare) - 0.5).abs() < 1e-12);
    let model = |c: &ddarm::Case| {
        c.cfg
            .spatial
            .as_ref()
            .expect("chain")
            .chain(&c.cfg.controller.model)
            .mass_kg()
    };
    assert_eq!(model(&loaded), model(&bare));
}

/// A tip strike at 0.35–0.5 m/s into the 2 kg bob is detected by both residuals while the
/// contact lasts, the improved one no later than the paper's, and isolated to the tip.
#[test]
fn a_fast_tip_strike_is_told_by_both_and_isolated() {
    let strikes = study::plan_strikes(1).expect("planned");
    let s = strikes
        .iter()
        .find(|s| s.target == study::Target::Tip && s.speed_m_s >= 0.35 && s.mass_kg == 2.0)
        .expect("a fast tip strike");
    let paper = study::run_strike("paper", s, false).expect("paper runs");
    let improved = study::run_strike("improved", s, false).expect("improved runs");
    for (name, o) in [("paper", &paper), ("improved", &improved)] {
        assert!(!o.early(1.0), "{name}: an alarm before the contact");
        assert!(o.delay_s(1.0).is_some(), "{name}: the strike is missed");
    }
    let (dp, dm) = (paper.delay_s(1.0).unwrap(), improved.delay_s(1.0).unwrap());
    println!(
        "delay: paper {:.1} ms, improved {:.1} ms",
        1e3 * dp,
        1e3 * dm
    );
    assert!(dm <= dp + 1e-9, "improved {dm} s after the paper's {dp} s");
    assert_eq!(improved.isolated(), Some(study::Target::Tip));
}

/// Both residuals read an unknown payload as the external torque it is: held at the start pose,
/// r ≈ Q = −m g ∂z_tip/∂q (the payload's gravity through the tip), within each joint's Coulomb
/// friction (what the joint's stiction may hold of it) — which is why an unknown 0.5 kg raises
/// both detectors' alarms on the judged motion (docs/results.md, issue 39).
#[test]
fn both_residuals_read_an_unknown_payload_as_an_external_torque() {
    let m = 0.5;
    for case in study::CASES {
        let sets: Vec<String> = [
            "motion.seed=115".to_string(),
            "duration_s=0.5".into(),
            format!("plant.payload_kg={m}"),
            "pendulum.pivot_x_m=5.0".into(),
        ]
        .to_vec();
        let exp =
            ddarm::Experiment::open_where(study::WORLD, &sets, &ddarm::Knobs::default(), |c| {
                c == case
            })
            .expect("world");
        let c = &exp.cases[0];
        let chain = c
            .cfg
            .spatial
            .as_ref()
            .expect("chain")
            .chain(&c.cfg.controller.model);
        let q0 = c.cfg.q0_joint_rad();
        let mut data = chain.data();
        let z = |q: &[f64], data: &mut controllers::chain::ChainData| {
            controllers::chain::forward_kinematics(&chain, data, q);
            data.tip_m.z
        };
        let out = c.simulate().expect("runs");
        let t = out.trace.time_s();
        let from = t.partition_point(|&x| x < 0.3);
        for (j, joint) in chain.joints.iter().enumerate() {
            let h = 1e-6;
            let mut qp = q0.clone();
            qp[j] += h;
            let mut qm = q0.clone();
            qm[j] -= h;
            let expected = -m * 9.81 * (z(&qp, &mut data) - z(&qm, &mut data)) / (2.0 * h);
            let r = out
                .trace
                .channel(ddarm::channels::RESIDUAL_NM.joint(j + 1))
                .expect("residual");
            let mean = r[from..].iter().sum::<f64>() / (r.len() - from) as f64;
            println!(
                "{case} joint {}: residual {mean:.3} N·m, payload's torque {expected:.3}",
                j + 1
            );
            assert!(
                (mean - expected).abs() <= joint.coulomb_nm * 1.05 + 0.02,
                "{case} joint {}: residual {mean} against the payload's {expected} (Coulomb {})",
                j + 1,
                joint.coulomb_nm
            );
        }
    }
}
