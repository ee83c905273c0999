//! Simulation testbed for impedance control without force sensors (Tachi et al.).
//!
//! The layers, each depending only on those below it (see `ARCHITECTURE.md`):
//!
//! - the commands a user runs (a world, the benchmark, a sweep, the identification, the figures)
//!   are the binary's (`src/main.rs`, `src/commands/`): each parses, calls this library, prints.
//! - [`figures`] (the paper's figures and the limit figures, drawn with their theory),
//!   [`identification`] (the identification runs and fits) and [`accuracy`] (the plant open
//!   loop over a grid of steps, for the accuracy-against-cost curve), above:
//! - [`experiment`]: the one path from a world name plus overrides to its checked cases and
//!   their simulated runs.
//! - [`input`] (world files → checked parameters), [`sim`] (the Rapier plant, the encoders,
//!   the bevy_ecs schedule that runs the controller), [`output`] (the rerun recording, the live
//!   stream, CSV), [`analysis`] (fits, theory, reports, golden traces).
//! - [`params`] (the checked configuration of a run), [`channels`] (the names of everything a
//!   run records, and the in-memory trace), [`outcome`] (what a run produced).
//!
//! The controller itself is the `controllers` crate: it knows nothing of Rapier, bevy or
//! rerun, and meets the plant only at encoder registers and torque commands.

pub mod accuracy;
pub mod analysis;
pub mod chain_identification;
pub mod channels;
pub mod detection_study;
pub mod experiment;
pub mod figures;
pub mod identification;
pub mod input;
pub mod outcome;
pub mod output;
pub mod params;
pub mod sim;

pub use channels::Trace;
pub use experiment::{Case, Experiment};
pub use input::{World, WorldError};
pub use outcome::{Fault, FaultKind, RunOutput};
pub use params::{Knobs, RunConfig, Sensing};
