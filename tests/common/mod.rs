//! Shared helpers for the regression tests: run a shipped world the way the CLI does.
#![allow(dead_code)]

use ddarm::config::{Knobs, RunConfig};
use ddarm::sim::RunOutput;
use ddarm::world::World;

pub fn config(name: &str, knobs: &Knobs, sets: &[&str]) -> RunConfig {
    let path = World::resolve(name).expect("world exists");
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let world = World::load(&path, &sets).expect("world parses");
    RunConfig::from_world(&world, knobs).expect("world is valid")
}

pub fn run(name: &str, knobs: &Knobs, sets: &[&str]) -> (RunConfig, RunOutput) {
    let cfg = config(name, knobs, sets);
    let out = ddarm::run::simulate(&cfg, |_| {}).expect("simulation builds");
    (cfg, out)
}

pub fn ch<'a>(out: &'a RunOutput, name: &str) -> &'a [f64] {
    out.trace
        .channel(name)
        .unwrap_or_else(|| panic!("channel {name} recorded"))
}

/// Runs every case of a world with `[[case]]`s: (case name, config, output).
pub fn run_cases(name: &str, knobs: &Knobs, sets: &[&str]) -> Vec<(String, RunConfig, RunOutput)> {
    let path = World::resolve(name).expect("world exists");
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    World::load_cases(&path, &sets)
        .expect("world parses")
        .into_iter()
        .map(|w| {
            let cfg = RunConfig::from_world(&w, knobs).expect("world is valid");
            let out = ddarm::run::simulate(&cfg, |_| {}).expect("simulation builds");
            (w.case.map(|c| c.name).unwrap_or_default(), cfg, out)
        })
        .collect()
}
