//! Appendix 5's impedance-controllable space predicts the plant's saturation: grid points the
//! map gives a torque ratio under 0.8 hold their worst steady contact force with no clipped
//! torque, and points over 1.2 clip — each checked by running the arm there.

use ddarm::analysis::space::{map, Cell, SpaceCli};
use ddarm::{Experiment, Knobs, Sensing};
use std::path::{Path, PathBuf};

/// A hold at `x0_m` against a load `force_n` ramped in over 1 s on the tip, with actuators of
/// 6 and 2.5 N·m. The controller's model takes its torque limits from the plant's (the model
/// file gives none), so an excess is cut by the controller's own clamp before it reaches the
/// actuators: a clip is a clamped tick (`control/joint*/clamped`) or a saturated physics step
/// (`plant/joint*/saturated`), and the test counts both. A stiff spring
/// (3 Hz, 1680 N/m: the 8 N load moves the tip 5 mm) without the acceleration term, so that the
/// hold is quiet: with a 4.7 kg target mass fed back through (I − JᵀMJ)θ̈ the encoder chain's
/// θ̈ noise makes motor 3 chatter by ±2.5 N·m, which no steady-state map predicts.
fn hold_world(dir: &Path, name: &str, x0_m: [f64; 2], force_n: [f64; 2]) -> PathBuf {
    let model = Path::new(env!("CARGO_MANIFEST_DIR")).join("models/identified.toml");
    let text = format!(
        r#"description = "hold against a steady tip load"
duration_s = 2.5
[plant.link2]
torque_limit_nm = 6.0
[plant.link3]
torque_limit_nm = 2.5
[model]
file = "{}"
[controller]
law = "cartesian"
acceleration_term = false
target = {{ mode = "ratio", reference_mass_kg = 4.727, xi_pct = [100.0, 100.0], fn_hz = [3.0, 3.0], zeta = [1.0, 1.0] }}
[x0]
start = [{}, {}]
[initial]
tip_offset_m = [0.0, 0.0]
[[external_force]]
body = "link3"
start_s = 0.3
ramp_s = 1.0
hold_s = 2.0
force_n = [{}, {}]
"#,
        model.display(),
        x0_m[0],
        x0_m[1],
        force_n[0],
        force_n[1]
    );
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(&path, text).expect("write world");
    path
}

#[test]
fn the_map_predicts_which_points_clip() {
    let dir = std::env::temp_dir().join(format!("ddarm-space-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let knobs = Knobs {
        allow_saturation: true,
        ..Knobs::default()
    };
    let base = hold_world(&dir, "base", [0.125, -0.36], [0.0, 0.0]);
    let exp = Experiment::open(base.to_str().unwrap(), &[], &knobs).expect("world");
    let cli = SpaceCli {
        force_n: 8.0,
        grid_m: 0.02,
        ..SpaceCli::default()
    };
    let m = map(&exp.cases[0], &cli).expect("map");
    // Points well inside the workspace (J far from singular), three below 0.8 and three over
    // 1.2, spread over the ratio's range.
    let mut inner: Vec<_> = m
        .cells
        .iter()
        .filter(|c| (0.25..0.41).contains(&c.ab_m[0].hypot(c.ab_m[1])))
        .collect();
    inner.sort_by(|a, b| a.ratio.total_cmp(&b.ratio));
    let low: Vec<Cell> = inner
        .iter()
        .filter(|c| c.ratio < 0.8)
        .map(|c| (*c).clone())
        .collect();
    let high: Vec<Cell> = inner
        .iter()
        .filter(|c| c.ratio > 1.2)
        .map(|c| (*c).clone())
        .collect();
    assert!(
        low.len() >= 3 && high.len() >= 3,
        "{} low, {} high",
        low.len(),
        high.len()
    );
    let pick = |v: &[Cell]| vec![v[0].clone(), v[v.len() / 2].clone(), v[v.len() - 1].clone()];
    let mut failures = Vec::new();
    for (i, c) in pick(&low).into_iter().chain(pick(&high)).enumerate() {
        let f = c.force_n;
        let w = hold_world(&dir, &format!("p{i}"), [c.ab_m[0], c.ab_m[1]], [f[0], f[1]]);
        let case = Experiment::open(w.to_str().unwrap(), &[], &knobs).expect("world");
        let out = case.cases[0].simulate().expect("runs");
        let clipped = out.clipped();
        println!(
            "({:.2}, {:.2}) m, F = ({:.1}, {:.1}) N: ratio {:.3} (motor {}), clipped {clipped} (actuator steps {:?}, controller ticks {:?})",
            c.ab_m[0],
            c.ab_m[1],
            f[0],
            f[1],
            c.ratio,
            c.joint + 2,
            out.saturated_steps,
            out.clamped_ticks()
        );
        let wrong = if c.ratio < 0.8 {
            clipped > 0
        } else {
            clipped == 0
        };
        if wrong {
            failures.push(format!(
                "({:.2}, {:.2}) ratio {:.3}: {clipped} clipped steps",
                c.ab_m[0], c.ab_m[1], c.ratio
            ));
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_command_writes_the_csv_the_png_and_the_recording() {
    let dir = std::env::temp_dir().join(format!("ddarm-space-cmd-{}", std::process::id()));
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_ddarm"))
        .args([
            "controllable-space",
            "--world",
            "trajectory",
            "--grid-m",
            "0.02",
            "--out",
        ])
        .arg(&dir)
        .output()
        .expect("binary runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        out.status.success(),
        "{stdout}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    println!("{stdout}");
    let csv = std::fs::read_to_string(dir.join("space.csv")).expect("space.csv");
    assert!(
        csv.starts_with("y_m,z_m,ratio,joint,"),
        "{}",
        csv.lines().next().unwrap_or("")
    );
    assert!(csv.lines().count() > 100, "{} rows", csv.lines().count());
    for f in ["space.png", "space.rrd"] {
        let len = std::fs::metadata(dir.join(f)).map(|m| m.len()).unwrap_or(0);
        assert!(len > 1000, "{f}: {len} bytes");
    }
    // The trajectory world's circle is planned inside Ω.
    assert!(
        stdout.contains("path stays within the torque limits"),
        "{stdout}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Along a motion: the trajectory world's circle (the tip started on X0, so that only the plan
/// is asked of the actuators), with both actuators' ratings scaled so that the path check puts
/// the circle's peak ratio at 0.7, then at 1.3. Fed the true state (a labelled reference: the
/// law as Ω assumes it), the first runs without a clipped torque and the second clips. On the
/// paper's encoder chain the first clips too, briefly, once per turn: at joint 2's reversal the
/// pulse-interval velocity lags (−0.05 rad/s while the joint already turns at +0.08), the Coulomb
/// compensation has the wrong sign for ~30 ms (2 Cf ≈ 1 N·m) and θ̈ spikes — printed, and
/// pinned as more than the reference's clipping. A clip is either a tick the controller's own
/// clamp cut (the model takes its ratings from the plant's, so they scale together) or a
/// saturated physics step.
#[test]
fn the_path_check_predicts_clipping_along_the_circle() {
    let base = ["initial.tip_offset_m=[0.0,0.0]"];
    let open = |extra: &[String], sensing: Option<Sensing>| {
        let knobs = Knobs {
            allow_saturation: true,
            sensing,
            ..Knobs::default()
        };
        let sets: Vec<String> = base
            .iter()
            .map(|s| s.to_string())
            .chain(extra.iter().cloned())
            .collect();
        let exp = Experiment::open("trajectory", &sets, &knobs).expect("world");
        exp.cases
            .into_iter()
            .find(|c| c.name.as_deref() == Some("paper"))
            .expect("paper case")
    };
    let cli = SpaceCli {
        grid_m: 0.05,
        ..SpaceCli::default()
    };
    let case = open(&[], None);
    let peak = map(&case, &cli)
        .expect("map")
        .check
        .expect("a moving path")
        .peak
        .0;
    let limits = case.cfg.plant.torque_limits_nm();
    for want in [0.7, 1.3] {
        let f = peak / want;
        let sets = vec![
            format!("plant.link2.torque_limit_nm={}", limits[0] * f),
            format!("plant.link3.torque_limit_nm={}", limits[1] * f),
        ];
        let clipped = |sensing| {
            let case = open(&sets, sensing);
            let check = map(&case, &cli).expect("map").check.expect("a moving path");
            assert!((check.peak.0 - want).abs() < 1e-6, "{}", check.peak.0);
            let out = case.simulate().expect("runs");
            out.clipped()
        };
        let (reference, paper) = (clipped(Some(Sensing::Reference)), clipped(None));
        println!("peak ratio {want}: clipped steps {reference} with the true state, {paper} on the paper's chain");
        if want < 1.0 {
            assert_eq!(reference, 0, "ratio {want}: the reference run clipped");
            assert!(
                paper > reference,
                "the paper chain's reversal transient is gone: {paper}"
            );
        } else {
            assert!(
                reference > 0 && paper > 0,
                "ratio {want}: a run never clipped"
            );
        }
    }
}
