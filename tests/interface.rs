//! The recording's entity paths are a stable interface, outputs are written whole, and bad input
//! gets an error naming the file and the key.

mod common;
use common::*;
use ddarm::Knobs;
use ddarm::World;
use std::process::Command;

const DOCUMENTED: &[&str] = &[
    "plant/joint2/q_rad",
    "plant/joint3/q_rad",
    "plant/joint2/qd_rad_s",
    "plant/joint3/qd_rad_s",
    "plant/joint2/qdd_rad_s2",
    "plant/joint3/qdd_rad_s2",
    "sensor/joint2/count",
    "sensor/joint3/count",
    "estimate/joint2/q_rad",
    "estimate/joint3/q_rad",
    "estimate/joint2/qd_rad_s",
    "estimate/joint3/qd_rad_s",
    "estimate/joint2/qdd_rad_s2",
    "estimate/joint3/qdd_rad_s2",
    "control/joint2/tau_cmd_nm",
    "control/joint3/tau_cmd_nm",
    "plant/joint2/tau_applied_nm",
    "plant/joint3/tau_applied_nm",
    "plant/joint2/saturated",
    "plant/joint3/saturated",
    "control/joint2/clamped",
    "control/joint3/clamped",
    "plant/tip/pos_m:y",
    "plant/tip/pos_m:z",
    "control/x0_m:y",
    "control/x0_m:z",
    "plant/external/force_n:y",
    "plant/external/force_n:z",
    "estimate/external/force_n:y",
    "estimate/external/force_n:z",
];

#[test]
fn documented_channels_are_recorded() {
    let (_, out) = run(
        "damped-oscillation",
        &Knobs {
            duration_s: Some(0.2),
            ..Default::default()
        },
        &[],
    );
    for name in DOCUMENTED {
        assert!(out.trace.channel(name).is_some(), "{name} missing");
    }
    assert_eq!(
        out.trace.len(),
        201,
        "1 ms records from 0 to 0.2 s inclusive"
    );
}

/// A URDF arm's channels: joints 1…N, vectors with an x column, and collision detection's.
#[test]
fn a_urdf_arms_channels_are_recorded() {
    let (_, out) = run(
        "panda-collision",
        &Knobs {
            duration_s: Some(0.2),
            ..Default::default()
        },
        &[],
    );
    let mut names: Vec<String> = (1..=7)
        .flat_map(|j| {
            [
                format!("plant/joint{j}/q_rad"),
                format!("estimate/joint{j}/qd_rad_s"),
                format!("control/joint{j}/tau_cmd_nm"),
                format!("estimate/joint{j}/residual_nm"),
            ]
        })
        .collect();
    names.extend(
        [
            "plant/tip/pos_m:x",
            "estimate/external/force_n:x",
            "control/collision/ratio",
            "control/collision/detected",
        ]
        .map(String::from),
    );
    for name in &names {
        assert!(out.trace.channel(name).is_some(), "{name} missing");
    }
    assert!(out.trace.channel("plant/joint8/q_rad").is_none());
}

#[test]
fn cli_writes_recording_and_csv() {
    let dir = std::env::temp_dir().join(format!("ddarm-cli-{}", std::process::id()));
    let rrd = dir.join("c.rrd");
    let csv = dir.join("c.csv");
    let status = Command::new(env!("CARGO_BIN_EXE_ddarm"))
        .args([
            "--world",
            "compliance",
            "--duration",
            "0.5",
            "--quiet",
            "--out",
        ])
        .arg(&rrd)
        .arg("--csv")
        .arg(&csv)
        .output()
        .expect("binary runs");
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let text = std::fs::read_to_string(&csv).expect("csv written");
    let header = text.lines().next().unwrap_or_default();
    assert!(header.starts_with("time_s,plant/joint2/q_rad,"), "{header}");
    assert_eq!(text.lines().count(), 1 + 501);
    let bytes = std::fs::read(&rrd).expect("rrd written");
    assert!(
        bytes.len() > 10_000 && &bytes[..4] == b"RRF2",
        "an rrd file"
    );
    assert!(!dir.join("c.rrd.tmp").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

fn cli_error(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_ddarm"))
        .args(args)
        .output()
        .expect("binary runs");
    assert_eq!(out.status.code(), Some(2), "exit code for {args:?}");
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!err.contains("panicked"), "{err}");
    err
}

#[test]
fn unknown_world_lists_the_available_ones() {
    let err = cli_error(&["--world", "no-such-world"]);
    assert!(
        err.contains("unknown world `no-such-world`") && err.contains("damped-oscillation"),
        "{err}"
    );
}

/// Appendix 5's Ω and the least-energy planner refuse, by file and reason, the arms they do not
/// apply to (a redundant URDF arm; the 3-DOF arm for the (y, z) planner) instead of computing
/// on the first joints.
#[test]
fn omega_refuses_the_arms_it_does_not_apply_to() {
    let out = std::env::temp_dir().join(format!("ddarm-omega-{}", std::process::id()));
    let out = out.to_str().expect("utf-8");
    let err = cli_error(&[
        "controllable-space",
        "--world",
        "panda-surface",
        "--out",
        out,
    ]);
    assert!(
        err.contains("panda-surface.toml") && err.contains("7 joints on 3 task axes"),
        "{err}"
    );
    let err = cli_error(&["least-energy", "--world", "dd3-trajectory"]);
    assert!(err.contains("dd3-trajectory.toml"), "{err}");
    assert!(!std::path::Path::new(out).exists(), "nothing written");
}

/// `identify` on a world whose control period its exciting run cannot split names its own
/// setting and the world's, not a key the world never set.
#[test]
fn identify_names_the_rate_it_cannot_use() {
    let out = std::env::temp_dir().join(format!("ddarm-id-rates-{}.rrd", std::process::id()));
    let err = cli_error(&[
        "identify",
        "--world",
        "link2-step",
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    assert!(
        err.contains("key `identify.excitation.steps_per_control`")
            && err.contains("rates.control_period_s = 0.003"),
        "{err}"
    );
    assert!(!out.exists(), "nothing written");
}

#[test]
fn an_unknown_case_lists_the_worlds_cases() {
    let err = cli_error(&["bench", "collision:no-such-case", "--repeat", "1"]);
    assert!(
        err.contains("collision.toml: key `case`: no case `no-such-case`")
            && err.contains("low_impedance-improved"),
        "{err}"
    );
}

/// `--case` runs the named cases only, in one recording; a name the world lacks is refused,
/// listing its cases, before anything is written.
#[test]
fn case_runs_only_the_named_cases() {
    let dir = std::env::temp_dir().join(format!("ddarm-case-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let rrd = dir.join("s.rrd");
    let out = Command::new(env!("CARGO_BIN_EXE_ddarm"))
        .args([
            "--world",
            "surface",
            "--case",
            "improved",
            "--quiet",
            "--duration",
            "1.0",
        ])
        .args(["--out", rrd.to_str().expect("utf-8")])
        .output()
        .expect("binary runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let cases: Vec<&str> = text.lines().filter(|l| l.starts_with("case ")).collect();
    assert_eq!(cases.len(), 1, "{text}");
    assert!(cases[0].contains("improved"), "{text}");
    let _ = std::fs::remove_file(&rrd);
    let err = cli_error(&[
        "--world",
        "surface",
        "--case",
        "paper,nope",
        "--out",
        rrd.to_str().expect("utf-8"),
    ]);
    assert!(
        err.contains("no case `nope`") && err.contains("paper, improved"),
        "{err}"
    );
    assert!(!rrd.exists(), "a refused run wrote its recording");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_keys_and_values_name_file_and_key() {
    let dir = std::env::temp_dir().join(format!("ddarm-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cases = [
        ("description = \"x\"\nduration_s = 1.0\n[plant]\nwith_link3 = true\nlink2 = { mass_kgg = 3.0 }\n", "mass_kgg"),
        ("description = \"x\"\nduration_s = 1.0\n[rates]\nsteps_per_control = 3\n", "rates.steps_per_control"),
        ("description = \"x\"\nduration_s = 1.0\n[plant.link2]\nmass_kg = -1.0\n", "plant.link2.mass_kg"),
        ("description = \"x\"\nduration_s = 1.0\n[rates]\ncontrol_period_s = 0.0000005\n", "rates.control_period_s"),
        ("description = \"x\"\nduration_s = 1.0\n[controller]\nlaw = \"cartesian\"\ntarget = { xi_pct = [20.0, 20.0], fn_hz = [1.0, 1.0], zeta = [0.1, 0.1] }\n[x0]\nstart = [0.5, -0.3]\n", "x0"),
        ("description = \"x\"\nduration_s = 1.0\n[sensors]\npulses_per_rev = 0\n", "sensors.pulses_per_rev"),
    ];
    for (i, (text, key)) in cases.iter().enumerate() {
        let p = dir.join(format!("bad{i}.toml"));
        std::fs::write(&p, text).unwrap();
        let err = cli_error(&[
            "--world",
            p.to_str().unwrap(),
            "--quiet",
            "--out",
            dir.join("never.rrd").to_str().unwrap(),
        ]);
        assert!(
            err.contains(&format!("bad{i}.toml")) && err.contains(key),
            "case {i}: {err}"
        );
        assert!(!dir.join("never.rrd").exists(), "no recording left behind");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The keys renamed when "substep" got one meaning are refused with the name to use now, in a
/// file and in `--set`.
#[test]
fn renamed_keys_name_the_new_key() {
    let path = World::resolve("damped-oscillation").unwrap();
    for (old, new) in [
        ("rates.substeps", "rates.steps_per_control"),
        ("rates.solver_iterations", "rates.solver_substeps"),
        ("rates.contact_substeps", "rates.contact_pieces"),
    ] {
        let err = World::load(&path, &[format!("{old}=2")])
            .unwrap_err()
            .to_string();
        assert!(err.contains(old) && err.contains(new), "{err}");
    }
}

#[test]
fn set_overrides_are_validated_like_the_file() {
    let path = World::resolve("damped-oscillation").unwrap();
    let w = World::load(&path, &["rates.steps_per_control=4".into()]).unwrap();
    let cfg = w.config(&Knobs::default()).unwrap();
    assert_eq!(cfg.physics_step_ns, 500_000);
    let w = World::load(&path, &["rates.steps_per_control=7".into()]).unwrap();
    let err = w.config(&Knobs::default()).unwrap_err().to_string();
    assert!(err.contains("rates.steps_per_control"), "{err}");
    let err = World::load(&path, &["rates.nope=1".into()])
        .unwrap_err()
        .to_string();
    assert!(err.contains("nope"), "{err}");
}

#[test]
fn controllers_crate_depends_on_nothing_of_the_simulator() {
    let out = Command::new(env!("CARGO"))
        .args([
            "tree",
            "-p",
            "controllers",
            "-e",
            "normal",
            "--prefix",
            "none",
            "--offline",
        ])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("cargo tree runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let tree = String::from_utf8_lossy(&out.stdout);
    assert!(tree.contains("nalgebra"), "{tree}");
    for banned in ["rapier", "parry", "bevy", "rerun", "re_"] {
        assert!(
            !tree.lines().any(|l| l.starts_with(banned)),
            "controllers pulls in {banned}:\n{tree}"
        );
    }
}

/// A run with cases ends with the cases side by side: one row per case, what it is judged by,
/// and per motor the same peak |τ|, tick RMS and clamped ticks its own `torque` lines give.
#[test]
fn the_summary_ends_with_the_cases_side_by_side_with_their_torque() {
    let dir = std::env::temp_dir().join(format!("ddarm-compare-{}", std::process::id()));
    let out = Command::new(env!("CARGO_BIN_EXE_ddarm"))
        .args(["--world", "collision", "--out"])
        .arg(dir.join("c.rrd"))
        .output()
        .expect("binary runs");
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    let lines: Vec<&str> = text.lines().collect();
    let cases: Vec<&str> = lines
        .iter()
        .filter_map(|l| l.strip_prefix("case       "))
        .map(|l| l.split(" — ").next().unwrap_or_default())
        .collect();
    assert_eq!(cases.len(), 4, "{text}");
    let head = lines
        .iter()
        .position(|l| l.starts_with("compare "))
        .expect("a compare table");
    for (i, case) in cases.iter().enumerate() {
        let row = lines.get(head + 1 + i).copied().unwrap_or_default();
        let cells: Vec<&str> = row.split('│').map(str::trim).collect();
        assert_eq!(cells.first().copied(), Some(*case), "{row}");
        assert!(cells[1].contains("implied mass"), "{row}");
        // The case's own torque lines, in its summary block.
        let start = lines
            .iter()
            .position(|l| l.starts_with(&format!("case       {case} — ")))
            .expect("the case's block");
        let torque: Vec<Vec<f64>> = lines[start..]
            .iter()
            .filter(|l| l.starts_with("torque     joint"))
            .take(2)
            .map(|l| {
                let num = |after: &str| -> f64 {
                    let rest = l.split(after).nth(1).unwrap_or_default();
                    rest.split_whitespace()
                        .next()
                        .and_then(|v| v.parse().ok())
                        .unwrap_or(f64::NAN)
                };
                vec![num("peak |τ| "), num("tick RMS "), num("at the clamp ")]
            })
            .collect();
        for (j, motor) in cells[2..].iter().enumerate() {
            let got: Vec<f64> = motor
                .split_whitespace()
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect();
            assert_eq!(got.len(), 3, "{row}");
            for (g, w) in got.iter().zip(&torque[j]) {
                // Both are printed to at least two decimals from the same numbers.
                assert!(
                    (g - w).abs() <= 0.005,
                    "{case} motor {j}: table {g} vs summary {w}: {row}"
                );
            }
        }
    }
}
