//! Faults during a run stop it with an error naming the time and the state — a joint leaving its
//! range, a non-finite state, unexplained energy growth, Ctrl-C — and the recording up to there
//! is still written whole.

mod common;
use common::*;
use ddarm::sim::energy_grew;
use ddarm::FaultKind;
use ddarm::Knobs;
use std::process::Command;

/// A case that shows a failure on purpose names it: `obstacle`'s `paper-numbers` expects joint 3
/// out of its range between 7 and 8 s and gets it; the same run judged against another kind, a
/// window that misses it, or a case that expects a fault and runs clean, is refused.
#[test]
fn an_expected_fault_is_named_and_anything_else_fails() {
    use ddarm::input::file::{ExpectedFault, ExpectedFaultKind};
    let exp = ddarm::Experiment::open_where("obstacle", &[], &Knobs::default(), |c| {
        c == "paper-numbers" || c == "tuned"
    })
    .expect("world");
    let mut paper = exp
        .cases
        .iter()
        .find(|c| c.name.as_deref() == Some("paper-numbers"))
        .unwrap()
        .clone();
    let mut tuned = exp
        .cases
        .iter()
        .find(|c| c.name.as_deref() == Some("tuned"))
        .unwrap()
        .clone();
    let out = paper.simulate().expect("runs");
    assert_eq!(paper.check_fault(&out), Ok(()), "{:?}", out.fault);
    let expected = paper.expected_fault().cloned().expect("an expectation");
    for (what, e) in [
        (
            "another kind",
            ExpectedFault {
                kind: ExpectedFaultKind::EnergyGrowth,
                ..expected.clone()
            },
        ),
        (
            "the other joint",
            ExpectedFault {
                joint: Some(2),
                ..expected.clone()
            },
        ),
        (
            "an earlier window",
            ExpectedFault {
                from_s: 1.0,
                to_s: 2.0,
                ..expected.clone()
            },
        ),
    ] {
        paper.world.case.as_mut().unwrap().expect_fault = Some(e);
        let why = paper.check_fault(&out).expect_err(what);
        assert!(why.contains("the case expects"), "{what}: {why}");
    }
    let clean = tuned.simulate().expect("runs");
    assert_eq!(tuned.check_fault(&clean), Ok(()));
    tuned.world.case.as_mut().unwrap().expect_fault = Some(expected);
    let why = tuned.check_fault(&clean).expect_err("no fault came");
    assert!(why.contains("without the fault"), "{why}");
}

#[test]
fn a_joint_leaving_its_range_stops_the_run() {
    // The 0.2 rad step of θ0 at 0.5 s overshoots to ≈ 0.35 rad (ζ ≈ 0.07) a quarter period
    // (0.125 s) later: a 0.3 rad range is left then.
    let (_, out) = run(
        "link2-step",
        &Knobs::default(),
        &["plant.joint_range_rad=[0.3,3.0]"],
    );
    let f = out.fault.expect("a fault");
    assert!(
        matches!(f.kind, FaultKind::JointRange { joint: 2, .. }),
        "{f}"
    );
    assert!(f.t_s > 0.55 && f.t_s < 0.75, "{f}");
    assert!(f.to_string().contains("joint 2 left its range"), "{f}");
    let t_end = *out.trace.time_ns.last().unwrap() as f64 * 1e-9;
    assert!(
        t_end <= f.t_s + 1e-3,
        "trace ends at the fault: {t_end} vs {}",
        f.t_s
    );
}

/// A 10 kN load on a 0.5 kg link spins the arm at thousands of rad/s within milliseconds; the
/// integrator's energy books then stop balancing (or a joint wraps past its range) and the run
/// stops right after the load comes on.
#[test]
fn an_absurd_load_stops_the_run() {
    let (_, out) = run(
        "compliance",
        &Knobs::default(),
        &["external_force=[{body='link3',start_s=0.1,hold_s=1.0,force_n=[1e4,0.0]}]"],
    );
    let f = out.fault.expect("a fault");
    println!("{f}");
    assert!(
        matches!(
            f.kind,
            FaultKind::EnergyGrowth { .. } | FaultKind::JointRange { .. } | FaultKind::NonFinite
        ),
        "{f}"
    );
    assert!(f.t_s >= 0.1 && f.t_s < 0.2, "{f}");
}

/// The rule itself: growth beyond 0.05 J + 5 % of the work exchanged is a fault; the shipped
/// worlds' books stay inside it (their largest excess is printed by every summary).
#[test]
fn energy_rule_and_balanced_books() {
    assert!(!energy_grew(0.04, 0.0));
    assert!(energy_grew(0.06, 0.0));
    assert!(!energy_grew(0.5, 10.0));
    assert!(energy_grew(0.56, 10.0));
    for w in ["collision", "surface", "free-swing-friction"] {
        for (_, _, out) in run_cases_where(w, &Knobs::default(), &[], |_| true) {
            assert!(out.fault.is_none(), "{w}: {:?}", out.fault);
            println!(
                "{w}: largest excess {:.2e} J over {:.3} J exchanged",
                out.max_energy_excess_j, out.work_exchanged_j
            );
        }
    }
}

#[test]
fn cli_reports_the_fault_and_keeps_the_recording() {
    let dir = std::env::temp_dir().join(format!("ddarm-fault-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rrd = dir.join("fault.rrd");
    let out = Command::new(env!("CARGO_BIN_EXE_ddarm"))
        .args([
            "--world",
            "link2-step",
            "--quiet",
            "--set",
            "plant.joint_range_rad=[0.3,3.0]",
            "--out",
            rrd.to_str().unwrap(),
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("runs");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("stopped at t =") && err.contains("joint 2 left its range"),
        "{err}"
    );
    assert!(
        rrd.exists() && std::fs::metadata(&rrd).unwrap().len() > 0,
        "recording kept"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[cfg(unix)]
#[test]
fn ctrl_c_stops_the_run_and_keeps_the_recording() {
    let dir = std::env::temp_dir().join(format!("ddarm-sigint-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rrd = dir.join("interrupted.rrd");
    let child = Command::new(env!("CARGO_BIN_EXE_ddarm"))
        .args([
            "--world",
            "collision",
            "--quiet",
            "--duration",
            "600",
            "--out",
            rrd.to_str().unwrap(),
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .expect("spawns");
    std::thread::sleep(std::time::Duration::from_millis(700));
    let status = Command::new("kill")
        .args(["-INT", &child.id().to_string()])
        .status()
        .expect("kill");
    assert!(status.success());
    let out = child.wait_with_output().expect("exits");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("interrupted (Ctrl-C)"), "{err}");
    assert!(
        rrd.exists() && std::fs::metadata(&rrd).unwrap().len() > 0,
        "recording kept"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
