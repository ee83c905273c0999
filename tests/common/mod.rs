//! Shared helpers for the regression tests: run a shipped world the way the CLI does, through
//! the one experiment path.
#![allow(dead_code)]

use controllers::chain::SerialChain;
use ddarm::{Experiment, Knobs, RunConfig, RunOutput, World};

/// The output chain switched off: the law's own check (true state, ideal D/A and amplifier,
/// no computation delay).
pub const IDEAL_OUTPUT: [&str; 3] = [
    "actuation.compute_delay_s=0.0",
    "actuation.dac_bits=0",
    "actuation.amplifier_bandwidth_hz=0.0",
];

fn owned(sets: &[&str]) -> Vec<String> {
    sets.iter().map(|s| s.to_string()).collect()
}

/// The world file `name` itself (its `[[case]]` tables not applied), with `sets`, checked.
pub fn config(name: &str, knobs: &Knobs, sets: &[&str]) -> RunConfig {
    let path = World::resolve(name).expect("world exists");
    Experiment::base(&path, &owned(sets), knobs)
        .expect("world is valid")
        .cfg
}

pub fn run(name: &str, knobs: &Knobs, sets: &[&str]) -> (RunConfig, RunOutput) {
    let cfg = config(name, knobs, sets);
    let out = ddarm::experiment::simulate(&cfg, |_| {}).expect("simulation builds");
    (cfg, out)
}

pub fn ch<'a>(out: &'a RunOutput, name: &str) -> &'a [f64] {
    out.trace
        .channel(name)
        .unwrap_or_else(|| panic!("channel {name} recorded"))
}

/// Runs every case of a world with `[[case]]`s: (case name, config, output).
/// The paper-chain cases of `name` (each `[[case]]`), with `sets`: the `*-improved` and
/// `*-force-sensor` cases (the chain beyond the paper, docs/paper.md §9) are left out — they
/// have their own claims in tests/improved.rs, and overrides meant for the paper's chain (a
/// finer period, the true state) do not all apply to them.
pub fn run_cases(name: &str, knobs: &Knobs, sets: &[&str]) -> Vec<(String, RunConfig, RunOutput)> {
    run_cases_where(name, knobs, sets, |c| {
        !(c.ends_with("-improved") || c.ends_with("-force-sensor"))
    })
}

/// Every case of `name` whose name `keep` accepts, with `sets`.
pub fn run_cases_where(
    name: &str,
    knobs: &Knobs,
    sets: &[&str],
    keep: impl Fn(&str) -> bool,
) -> Vec<(String, RunConfig, RunOutput)> {
    Experiment::open_where(name, &owned(sets), knobs, &keep)
        .expect("world is valid")
        .cases
        .into_iter()
        .map(|c| {
            let out = c.simulate().expect("simulation builds");
            (c.name.unwrap_or_default(), c.cfg, out)
        })
        .collect()
}

/// The Rapier multibody of `chain` released from `q0`, `qd0` (Coulomb friction off), 2 s at
/// 31.25 µs and at 15.625 µs steps, sampled every millisecond: `NAME-swing64.csv`,
/// `-swing128.csv`.
pub fn write_swings(
    dir: &std::path::Path,
    name: &str,
    chain: &SerialChain,
    q0: &[f64],
    qd0: &[f64],
) {
    write_swings_at(
        dir,
        name,
        chain,
        q0,
        qd0,
        &[(3.125e-5, 32, "swing64"), (1.5625e-5, 64, "swing128")],
    );
}

/// [`write_swings`] at the given steps: (step, steps per 1 ms sample, file tag).
pub fn write_swings_at(
    dir: &std::path::Path,
    name: &str,
    chain: &SerialChain,
    q0: &[f64],
    qd0: &[f64],
    steps: &[(f64, usize, &str)],
) {
    let mut chain = chain.clone();
    for j in &mut chain.joints {
        j.coulomb_nm = 0.0;
    }
    let n = chain.dof();
    let range = vec![std::f64::consts::PI; n];
    std::fs::write(
        dir.join(format!("{name}-free.urdf")),
        ddarm::output::urdf::to_urdf(&chain, name, &range, "test"),
    )
    .expect("write");
    for &(step_s, every, tag) in steps {
        let swing = ddarm::sim::multibody::passive_release(&chain, q0, qd0, step_s, 2.0, every)
            .expect("release");
        let head: Vec<String> = (1..=n)
            .map(|i| format!("q{i}_rad"))
            .chain((1..=n).map(|i| format!("qd{i}_rad_s")))
            .collect();
        let mut csv = format!("time_s,{}\n", head.join(","));
        for (t, q) in swing {
            let rates: Vec<f64> = if t == 0.0 {
                qd0.to_vec()
            } else {
                vec![f64::NAN; n]
            };
            let row: Vec<String> = q.iter().chain(&rates).map(|v| v.to_string()).collect();
            csv.push_str(&format!("{t},{}\n", row.join(",")));
        }
        std::fs::write(dir.join(format!("{name}-{tag}.csv")), csv).expect("write");
    }
}
