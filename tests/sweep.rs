//! `sweep` runs every variant over the whole grid and writes one row per point, in order, each
//! row the same figures a single run of that point gives.

use std::process::Command;

#[test]
fn variants_times_grid_points_each_as_a_single_run() {
    let dir = std::env::temp_dir().join(format!("ddarm-sweep-{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_ddarm"))
        .args([
            "sweep",
            "--world",
            "link2-step",
            "--variant",
            "stencil: estimator.accel_stencil=least-squares",
            "--variant",
            "no-lowpass: estimator.accel_cutoff_hz=0.0",
            "--grid",
            "controller.target.xi_pct=[70.0],[50.0]",
            "--no-recordings",
            "--quiet",
            "--out-dir",
            dir.to_str().unwrap(),
        ])
        .output()
        .expect("binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = std::fs::read_to_string(dir.join("summary.csv")).expect("table");
    let rows: Vec<Vec<&str>> = text.lines().map(|l| l.split(',').collect()).collect();
    let col = |name: &str| rows[0].iter().position(|c| *c == name).expect(name);
    let (variant, xi, zeta) = (
        col("variant"),
        col("controller.target.xi_pct"),
        col("step_zeta"),
    );
    let order: Vec<(&str, &str)> = rows[1..].iter().map(|r| (r[variant], r[xi])).collect();
    assert_eq!(
        order,
        [
            ("stencil", "[70.0]"),
            ("stencil", "[50.0]"),
            ("no-lowpass", "[70.0]"),
            ("no-lowpass", "[50.0]")
        ]
    );
    // Each row is what a single run of that point gives (the simulation is deterministic).
    let single = ddarm::Experiment::first(
        "link2-step",
        &[
            "estimator.accel_cutoff_hz=0.0".into(),
            "controller.target.xi_pct=[50.0]".into(),
        ],
        &ddarm::Knobs::default(),
    )
    .expect("world");
    let run = single.simulate().expect("runs");
    let fields = ddarm::analysis::report::summary_fields(&single.cfg, &run);
    let z = fields
        .iter()
        .find(|(k, _)| *k == "step_zeta")
        .expect("field")
        .1;
    assert_eq!(rows[4][zeta], z.to_string());
    let _ = std::fs::remove_dir_all(&dir);
}
