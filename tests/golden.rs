//! Regression on force traces: every world — every case of it — reproduces its golden trace
//! (`tests/golden/WORLD[.CASE].csv`) within the per-channel tolerances of `src/analysis/golden.rs`, and
//! a real change to the controller's model or the encoders is caught on the channels it moves.
//! Goldens are (re)written only for the worlds named, `BLESS=WORLD,WORLD cargo test --test golden`
//! (`.ci/bless WORLD,WORLD` runs every other test first and refuses to bless while one fails);
//! each re-bless prints the largest change per channel.

use ddarm::analysis::golden::{compare, describe, downsample, largest_changes, Golden};
use ddarm::channels as chn;
use ddarm::input::list_worlds;
use ddarm::Knobs;
use ddarm::World;
use std::path::PathBuf;

fn golden_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/golden")
}

/// (run name, downsampled trace) of every case of `world` with `sets` applied.
fn runs(world: &str, sets: &[String]) -> Vec<(String, Golden)> {
    full_runs(world, sets)
        .into_iter()
        .map(|(n, t)| (n, downsample(&t)))
        .collect()
}

/// (run name, whole trace) of every case of `world` with `sets` applied.
fn full_runs(world: &str, sets: &[String]) -> Vec<(String, ddarm::Trace)> {
    let path = World::resolve(world).expect("world exists");
    World::load_cases(&path, sets)
        .expect("world parses")
        .into_iter()
        .map(|w| {
            let name = match &w.case {
                Some(c) => format!("{world}.{}", c.name),
                None => world.to_string(),
            };
            let cfg = w.config(&Knobs::default()).expect("valid");
            let out = ddarm::experiment::simulate(&cfg, |_| {}).expect("runs");
            (name, out.trace)
        })
        .collect()
}

/// The worlds `BLESS` names (`BLESS=collision,surface`); `BLESS=1` or `BLESS=all` is refused:
/// a re-bless names its worlds, and `.ci/bless` runs the physics tests first.
fn blessed() -> Vec<String> {
    match std::env::var("BLESS") {
        Err(_) => Vec::new(),
        Ok(v) if v == "1" || v.eq_ignore_ascii_case("all") || v.trim().is_empty() => panic!(
            "BLESS={v}: name the worlds to re-bless, e.g. BLESS=collision,surface (run `.ci/bless WORLD,...`, which runs the physics tests first)"
        ),
        Ok(v) => {
            let names: Vec<String> = v.split(',').map(|s| s.trim().to_string()).collect();
            let known: Vec<String> = list_worlds().into_iter().map(|(n, _)| n).collect();
            for n in &names {
                assert!(known.contains(n), "BLESS names `{n}`, which is not a world");
            }
            names
        }
    }
}

#[test]
fn every_world_matches_its_golden() {
    let bless = blessed();
    let dir = golden_dir();
    let mut failures = String::new();
    let mut checked = 0;
    // Every world's runs, the worlds in parallel (the test's wall time is its slowest
    // world's share of the cores, not their sum); compared in the worlds' order.
    let all: Vec<(String, Vec<(String, Golden)>)> = {
        use rayon::prelude::*;
        list_worlds()
            .into_par_iter()
            .map(|(world, _)| {
                let r = runs(&world, &[]);
                (world, r)
            })
            .collect()
    };
    for (world, world_runs) in all {
        for (name, actual) in world_runs {
            let golden = dir.join(format!("{name}.csv"));
            let actual_path = dir.join(format!("{name}.actual.csv"));
            if bless.contains(&world) {
                match Golden::read(&golden) {
                    Ok(old) => {
                        for (ch, d, t) in largest_changes(&old, &actual) {
                            println!("bless {name}: `{ch}` largest change {d:.6} at t = {t:.3} s");
                        }
                    }
                    Err(e) => println!("bless {name}: new golden ({e})"),
                }
                std::fs::write(&golden, actual.to_csv()).expect("write golden");
                let _ = std::fs::remove_file(&actual_path);
                println!("blessed {}", golden.display());
                continue;
            }
            let expected = match Golden::read(&golden) {
                Ok(g) => g,
                Err(e) => {
                    failures.push_str(&format!(
                        "{name}: no golden ({e}); if this world is new, check its trace and run `.ci/bless {world}`\n"
                    ));
                    continue;
                }
            };
            let m = compare(&expected, &actual);
            checked += 1;
            if m.is_empty() {
                let _ = std::fs::remove_file(&actual_path);
            } else {
                std::fs::write(&actual_path, actual.to_csv()).expect("write actual");
                failures.push_str(&describe(&name, &m));
                failures.push_str(&format!(
                    "{name}: actual trace written to {} beside the golden\n",
                    actual_path.display()
                ));
            }
        }
    }
    println!("{checked} traces compared");
    assert!(failures.is_empty(), "golden traces differ:\n{failures}");
}

/// The comparison is not blind: the controller's model 10 % heavier, or 4000 p/r encoders, and
/// the collision world's traces leave their tolerances on the channels such a change moves.
#[test]
fn a_real_change_fails_on_the_channels_it_moves() {
    let reference = runs("collision", &[]);
    for (change, must_move) in [
        (
            "model.inertia_scale=1.1",
            &[chn::TAU_CMD_NM.at(0), chn::TAU_APPLIED_NM.at(0)][..],
        ),
        (
            "sensors.pulses_per_rev=4000",
            &[chn::TAU_CMD_NM.at(0), chn::FORCE_EST_N.y][..],
        ),
    ] {
        let changed = runs("collision", &[change.to_string()]);
        let (name, expected) = &reference[0];
        let (_, actual) = &changed[0];
        let m = compare(expected, actual);
        let text = describe(&format!("{name} with {change}"), &m);
        println!("{text}");
        for ch in must_move {
            assert!(
                m.iter().any(|x| x.channel == *ch),
                "{change}: expected `{ch}` to be outside tolerance; got:\n{text}"
            );
        }
        // X0 is the plan: no change of model or sensor may move it.
        assert!(
            !m.iter().any(|x| x.channel.starts_with(chn::X0_M.entity)),
            "{text}"
        );
    }
}

/// Determinism: every world, run twice in one process, gives bit-identical traces.
#[test]
#[ignore = "every world run twice (39 s wall): .ci/run runs it"]
fn every_world_twice_is_bit_identical() {
    for (world, _) in list_worlds() {
        let a = full_runs(&world, &[]);
        let b = full_runs(&world, &[]);
        for ((name, x), (_, y)) in a.iter().zip(&b) {
            assert_eq!(x.names, y.names, "{name}");
            assert_eq!(x.time_ns, y.time_ns, "{name}");
            for (c, (p, q)) in x.data.iter().zip(&y.data).enumerate() {
                assert!(
                    p.iter().zip(q).all(|(u, v)| u.to_bits() == v.to_bits()),
                    "{name}: channel {} differs between two runs",
                    x.names[c]
                );
            }
        }
    }
}
