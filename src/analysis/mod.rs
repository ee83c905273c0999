//! Analysis of what a run produced: fits ([`fit`]), the theory beside the simulation
//! ([`theory`]), the reports a run is judged by and its summary ([`report`]), and the golden
//! force traces of the regression tests ([`golden`]).

pub mod fit;
pub mod golden;
pub mod report;
pub mod theory;
