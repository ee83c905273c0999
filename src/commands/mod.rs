//! The commands a user runs: a world ([`run`]), the benchmark ([`bench`]), a sweep
//! ([`sweep`], here or as a Slurm job array: [`slurm`]), the identification ([`identify`])
//! the impedance-controllable space ([`space`]), the least-energy path ([`energy`]), the arm as URDF for other tools ([`export`]), the
//! integration accuracy against cost ([`accuracy`]) and the paper's figures ([`figures`], drawn
//! by [`plot`]). Each goes through [`ddarm::experiment`]; `main.rs` only parses the command line.

pub mod accuracy;
pub mod bench;
pub mod energy;
pub mod export;
pub mod figures;
pub mod grid;
pub mod identify;

pub mod run;
pub mod slurm;
pub mod space;
pub mod sweep;

use ddarm::params::Knobs;
use std::path::PathBuf;

/// What every command takes from the command line.
#[derive(Clone, Debug, Default)]
pub struct Common {
    /// World name from `worlds/` or a path to a world file.
    pub world: Option<String>,
    /// Recording path.
    pub out: Option<PathBuf>,
    /// CSV of the scalar channels.
    pub csv: Option<PathBuf>,
    /// `--set KEY=VALUE` overrides, in order.
    pub sets: Vec<String>,
    /// `--case NAME[,NAME…]`: only these cases of the world (empty: all).
    pub cases: Vec<String>,
    pub knobs: Knobs,
    /// No progress bar.
    pub quiet: bool,
}

/// `--list`: every world with its one-line description.
pub fn list() {
    for (name, desc) in ddarm::input::list_worlds() {
        println!("{name:<24} {desc}");
    }
}

/// Ctrl-C stops a run at its next physics step (what was simulated is recorded); a second
/// Ctrl-C quits at once.
pub fn stop_on_interrupt() {
    let _ = ctrlc::set_handler(|| {
        if ddarm::sim::INTERRUPT.swap(true, std::sync::atomic::Ordering::Relaxed) {
            std::process::exit(130);
        }
    });
}
