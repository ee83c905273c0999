//! A sweep written as a job array (`sweep --slurm DIR`), run task by task (`sweep --manifest
//! … --task I`, as each Slurm array task runs it) and merged (`sweep collect DIR`), gives the
//! local sweep's table: every simulated column bit-identical. Collect reports missing and
//! failed points with the line that reruns them; a task skips its finished points; a changed
//! world file or another build's manifest is refused. (tests/slurm.sh does the same through a
//! real Slurm.)

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const GRID: [&str; 4] = [
    "--grid",
    "controller.target.xi_pct=[70.0],[50.0]",
    "--grid",
    "rates.control_period_s=0.003,0.006",
];

fn ddarm(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_ddarm"))
        .args(args)
        .output()
        .expect("binary runs")
}

fn ok(out: &Output) -> String {
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn scratch(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("ddarm-cluster-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

/// The table without its timing column.
fn simulated_columns(path: &Path) -> Vec<Vec<String>> {
    let mut r = csv::Reader::from_path(path).expect("table");
    let header: Vec<String> = r
        .headers()
        .expect("header")
        .iter()
        .map(String::from)
        .collect();
    let keep: Vec<usize> = (0..header.len())
        .filter(|&i| header[i] != "wall_s")
        .collect();
    assert!(
        keep.len() + 1 == header.len(),
        "wall_s is the one timing column"
    );
    let mut rows = vec![keep.iter().map(|&i| header[i].clone()).collect()];
    for rec in r.records() {
        let rec = rec.expect("row");
        rows.push(keep.iter().map(|&i| rec[i].to_string()).collect());
    }
    rows
}

fn task(dir: &Path, i: usize) -> Output {
    let m = dir.join("manifest.csv");
    ddarm(&[
        "sweep",
        "--manifest",
        m.to_str().unwrap(),
        "--task",
        &i.to_string(),
        "--quiet",
    ])
}

#[test]
fn the_array_run_task_by_task_gives_the_local_sweep() {
    let (local, dir) = (scratch("local"), scratch("array"));
    let common = [
        "sweep",
        "--world",
        "link2-step",
        "--duration",
        "1.5",
        "--quiet",
    ];
    let args = |extra: &[&str]| -> Vec<String> {
        common
            .iter()
            .chain(&GRID)
            .chain(extra)
            .map(|s| s.to_string())
            .collect()
    };
    let run = |a: Vec<String>| ddarm(&a.iter().map(String::as_str).collect::<Vec<_>>());
    ok(&run(args(&[
        "--jobs",
        "2",
        "--no-recordings",
        "--out-dir",
        local.to_str().unwrap(),
    ])));
    let planned = ok(&run(args(&[
        "--slurm",
        dir.to_str().unwrap(),
        "--points-per-task",
        "3",
    ])));
    assert!(
        planned.contains("4 points of link2-step in 2 array tasks"),
        "{planned}"
    );
    let script = std::fs::read_to_string(dir.join("job.sbatch")).expect("job script");
    assert!(script.contains("#SBATCH --array=0-1%64\n"), "{script}");
    assert!(
        script.contains("--task \"$SLURM_ARRAY_TASK_ID\""),
        "{script}"
    );

    // Task 1 only: point 3 is done, points 0–2 (task 0) are missing.
    ok(&task(&dir, 1));
    assert!(dir.join("rows/0003.csv").is_file());
    assert!(dir.join("recordings/link2-step-003.rrd").is_file());
    let partial = ddarm(&["sweep", "collect", dir.to_str().unwrap()]);
    assert_eq!(partial.status.code(), Some(1), "an incomplete sweep fails");
    let said = String::from_utf8_lossy(&partial.stdout);
    assert!(
        said.contains("1 of 4 points finished, 0 failed, 3 missing"),
        "{said}"
    );
    for p in 0..3 {
        assert!(
            said.contains(&format!("missing    point {p} (task 0;")),
            "{said}"
        );
    }
    assert!(said.contains("resubmit   sbatch --array=0%64 "), "{said}");

    ok(&task(&dir, 0));
    let done = ok(&ddarm(&["sweep", "collect", dir.to_str().unwrap()]));
    assert!(
        done.contains("4 of 4 points finished, 0 failed, 0 missing"),
        "{done}"
    );
    assert_eq!(
        simulated_columns(&dir.join("summary.csv")),
        simulated_columns(&local.join("summary.csv"))
    );

    // A rerun finds its points finished and leaves their rows alone.
    let before = std::fs::read(dir.join("rows/0000.csv")).expect("row");
    let again = ok(&task(&dir, 0));
    assert!(
        again.contains("task 0: 0 points run, 3 already finished, 0 failed"),
        "{again}"
    );
    assert_eq!(
        std::fs::read(dir.join("rows/0000.csv")).expect("row"),
        before
    );

    // Planning another grid into the same folder is refused.
    let other = ddarm(&[
        "sweep",
        "--world",
        "link2-step",
        "--grid",
        "rates.control_period_s=0.0024",
        "--slurm",
        dir.to_str().unwrap(),
    ]);
    assert!(!other.status.success());
    assert!(String::from_utf8_lossy(&other.stderr).contains("holds another sweep's manifest"));
    for d in [local, dir] {
        let _ = std::fs::remove_dir_all(d);
    }
}

/// Rewrites one column of the manifest's rows.
fn edit_manifest(dir: &Path, column: &str, f: impl Fn(usize, &str) -> String) {
    let path = dir.join("manifest.csv");
    let mut r = csv::Reader::from_path(&path).expect("manifest");
    let header = r.headers().expect("header").clone();
    let c = header.iter().position(|h| h == column).expect(column);
    let rows: Vec<csv::StringRecord> = r.records().map(|x| x.expect("row")).collect();
    let mut w = csv::Writer::from_path(&path).expect("manifest");
    w.write_record(&header).expect("write");
    for (i, row) in rows.iter().enumerate() {
        let v: Vec<String> = row
            .iter()
            .enumerate()
            .map(|(j, x)| if j == c { f(i, x) } else { x.to_string() })
            .collect();
        w.write_record(&v).expect("write");
    }
    w.flush().expect("write");
}

#[test]
fn a_failed_point_is_reported_and_a_changed_world_or_build_refused() {
    let dir = scratch("refuse");
    std::fs::create_dir_all(&dir).expect("scratch");
    let world = dir.join("w.toml");
    std::fs::copy("worlds/link2-step.toml", &world).expect("world copy");
    // The copy names the repository's model by its full path.
    let model = std::fs::canonicalize("models/identified.toml").expect("model");
    let text = std::fs::read_to_string(&world).expect("world");
    std::fs::write(
        &world,
        text.replace("../models/identified.toml", model.to_str().unwrap()),
    )
    .expect("world");
    let arr = dir.join("array");
    ok(&ddarm(&[
        "sweep",
        "--world",
        world.to_str().unwrap(),
        "--duration",
        "0.3",
        "--no-recordings",
        "--grid",
        "rates.control_period_s=0.003,0.006",
        "--slurm",
        arr.to_str().unwrap(),
    ]));

    // Point 1 is given a key no world has: it fails, the task says so, collect lists it.
    edit_manifest(&arr, "sets", |i, s| {
        if i == 1 {
            format!("{s} | plant.link2.no_such_key=1")
        } else {
            s.into()
        }
    });
    let failed = task(&arr, 1);
    assert!(!failed.status.success());
    assert!(arr.join("rows/0001.err").is_file());
    ok(&task(&arr, 0));
    let said = ddarm(&["sweep", "collect", arr.to_str().unwrap()]);
    assert_eq!(said.status.code(), Some(1));
    let said = String::from_utf8_lossy(&said.stdout);
    assert!(
        said.contains("1 of 2 points finished, 1 failed, 0 missing"),
        "{said}"
    );
    assert!(
        said.contains("failed     point 1 (task 1;") && said.contains("no_such_key"),
        "{said}"
    );
    assert!(said.contains("resubmit   sbatch --array=1%64 "), "{said}");

    // Another build's manifest is refused before anything runs.
    edit_manifest(&arr, "commit", |_, _| "000000000000".into());
    let refused = task(&arr, 0);
    assert!(!refused.status.success());
    let e = String::from_utf8_lossy(&refused.stderr);
    assert!(
        e.contains("planned by ddarm built from commit 000000000000"),
        "{e}"
    );

    // A world file changed since planning is refused, naming both hashes.
    std::fs::write(
        &world,
        format!("{}\n# edited\n", std::fs::read_to_string(&world).unwrap()),
    )
    .unwrap();
    let refused = task(&arr, 0);
    let e = String::from_utf8_lossy(&refused.stderr);
    assert!(
        !refused.status.success() && e.contains("has changed since this sweep was planned"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
