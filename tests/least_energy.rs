//! Appendix 5 (2): the least-energy path the `least-energy` planner finds (and the world file
//! carries) needs less actuator energy, measured in the plant, than the straight line between
//! the same points in the same time; the model predicts both energies within 5 % once the
//! controller's state is exact, and the straight line's within 5 % on the paper's chain.

mod common;

use common::run_cases_where;
use ddarm::analysis::energy::{measured_j, predicted_j};
use ddarm::commands::energy::{optimise, Task};
use ddarm::{Experiment, Knobs, Sensing};
use std::collections::HashMap;

/// (measured, model) energy of each case.
fn energies(knobs: &Knobs) -> HashMap<String, (f64, f64)> {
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
        println!(
            "{name} ({:?}): measured {measured:.4} J, model {model:.4} J ({:+.2} %)",
            cfg.sensing,
            100.0 * (model / measured - 1.0)
        );
        e.insert(name, (measured, model));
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
    // The straight line's energy on the paper's chain, as the model predicts it.
    assert!(
        (straight.1 / straight.0 - 1.0).abs() < 0.05,
        "straight: {straight:?}"
    );
    // With the controller's state exact (a labelled reference), the model predicts both: what
    // is left is the identified model's error and the output chain. (On the paper's chain the
    // least-energy path measures ~5 % above the model: the encoder estimates' noise in the
    // torque, rectified by |P| where the plan's torques are small — docs/results.md.)
    let reference = energies(&Knobs {
        sensing: Some(Sensing::Reference),
        ..Knobs::default()
    });
    for (name, (measured, model)) in &reference {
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
    let ddarm_target = match case.cfg.controller.law {
        controllers::Law::Cartesian(t) => t,
        _ => panic!("cartesian"),
    };
    let task = Task::new(case, &ddarm_target).expect("task");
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
