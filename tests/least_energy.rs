//! Appendix 5 (2): the least-energy path the `least-energy` planner finds (and the world file
//! carries) needs less actuator energy, measured in the plant, than the straight line between
//! the same points in the same time; the model predicts both energies within 5 % once the
//! controller's state is exact, and on the paper's chain within 5 % plus what the encoder chain's
//! torque noise adds to Σ∫|τᵢθ̇ᵢ| dt — at most Σᵢ σᵢ √(2/π) ∫|θ̇ᵢ| dt, σᵢ the command's
//! tick-to-tick RMS over √2 (an upper bound: the increments carry the path's own change too).

mod common;

use common::{ch, run_cases_where};
use ddarm::analysis::energy::{measured_j, predicted_j};
use ddarm::analysis::least_energy::{optimise, Task};
use ddarm::{Experiment, Knobs, Sensing};
use std::collections::HashMap;

/// (measured, model, the torque noise's bound) energy of each case.
fn energies(knobs: &Knobs) -> HashMap<String, (f64, f64, f64)> {
    let mut e = HashMap::new();
    for (name, cfg, out) in run_cases_where("least-energy", knobs, &[], |_| true) {
        assert!(out.fault.is_none(), "{name}: {:?}", out.fault);
        assert_eq!(
            out.clipped(),
            0,
            "{name} clipped a torque (actuators {:?}, controller {:?})",
            out.saturated_steps,
            out.clamped_ticks()
        );
        let measured = *measured_j(&cfg, &out.trace).unwrap().last().unwrap();
        let model = *predicted_j(&cfg, &out.trace).unwrap().last().unwrap();
        // E|n θ̇| ≤ σ √(2/π) |θ̇| for zero-mean noise n of deviation σ, joint by joint (motor 3
        // turns θ3 − θ2).
        let dt = cfg.record_ns as f64 * 1e-9;
        let (q2, q3) = (
            ch(&out, "plant/joint2/qd_rad_s"),
            ch(&out, "plant/joint3/qd_rad_s"),
        );
        let q = ddarm::analysis::report::torques(&cfg, &out);
        let travel = [
            q2.iter().map(|v| v.abs() * dt).sum::<f64>(),
            q2.iter()
                .zip(q3)
                .map(|(a, b)| (b - a).abs() * dt)
                .sum::<f64>(),
        ];
        let noise: f64 = (0..2)
            .map(|i| {
                q[i].tick_rms_nm / 2f64.sqrt() * (2.0 / std::f64::consts::PI).sqrt() * travel[i]
            })
            .sum();
        println!(
            "{name} ({:?}): measured {measured:.4} J, model {model:.4} J ({:+.2} %), torque noise at most {noise:.4} J",
            cfg.sensing,
            100.0 * (model / measured - 1.0)
        );
        e.insert(name, (measured, model, noise));
    }
    e
}

#[test]
fn the_least_energy_path_saves_energy_and_the_model_predicts_it() {
    let paper = energies(&Knobs::default());
    let (straight, least) = (paper["straight"], paper["least-energy"]);
    assert!(
        least.0 < straight.0,
        "least-energy path {:.4} J measured against the straight line's {:.4} J",
        least.0,
        straight.0
    );
    // On the paper's chain, both paths as the model predicts them, within 5 % and the noise's
    // bound.
    for (name, (measured, model, noise)) in &paper {
        assert!(
            (model - measured).abs() < 0.05 * measured + noise,
            "{name}: the model predicts {model:.4} J for {measured:.4} J measured (noise bound {noise:.4} J)"
        );
    }
    // With the controller's state exact (a labelled reference), the model predicts both: what
    // is left is the identified model's error and the output chain. (On the paper's chain the
    // least-energy path measures ~5 % above the model: the encoder estimates' noise in the
    // torque, rectified by |P| where the plan's torques are small — docs/results.md.)
    let reference = energies(&Knobs {
        sensing: Some(Sensing::Reference),
        ..Knobs::default()
    });
    for (name, (measured, model, _)) in &reference {
        assert!(
            (model / measured - 1.0).abs() < 0.05,
            "{name}: the model predicts {model:.4} J for {measured:.4} J measured"
        );
    }
}

/// The coefficients in the world file are the planner's: rerunning it on the world's task finds
/// the same path (to 0.1 mm per coefficient) and a lower model energy than the straight line.
#[test]
fn the_world_carries_the_planners_path() {
    let exp = Experiment::open("least-energy", &[], &Knobs::default()).expect("world");
    let case = &exp.cases[0];
    let task = Task::new(case).expect("task");
    let found = optimise(&task, 3, 600).expect("optimises");
    assert!(found.found_j < found.straight_j);
    let shipped = match &exp.cases[1].cfg.controller.path.plan {
        Some(controllers::Plan {
            geometry: controllers::Geometry::SineSeries { coeffs, .. },
            ..
        }) => coeffs.clone(),
        other => panic!("least-energy case: {other:?}"),
    };
    assert_eq!(shipped.len() * 2, found.coeffs.len());
    for (i, c) in shipped.iter().enumerate() {
        for a in 0..2 {
            let d = (c[a] - found.coeffs[2 * i + a]).abs();
            assert!(
                d < 1e-4,
                "coefficient {i}/{a}: world {} vs planner {}",
                c[a],
                found.coeffs[2 * i + a]
            );
        }
    }
}
