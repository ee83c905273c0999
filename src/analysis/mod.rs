//! Analysis of what a run produced: fits ([`fit`]), the theory beside the simulation
//! ([`theory`]), the reports a run is judged by and its summary ([`report`]), the cases of a run
//! side by side with their torque ([`compare`]), free-space
//! tracking ([`tracking`]), the actuators' energy measured and predicted ([`energy`]), the least-energy path
//! ([`least_energy`]), the quality
//! of the commanded torque ([`torque`]), the rigid-contact limit of inertia shaping
//! ([`contact`]), collision detection against the true contact ([`detection`]), Appendix 5's controllable space ([`space`]), and the golden force traces of the regression tests ([`golden`]).

pub mod compare;
pub mod contact;
pub mod detection;
pub mod energy;
pub mod fit;
pub mod golden;
pub mod least_energy;
pub mod report;
pub mod space;
pub mod theory;
pub mod torque;
pub mod tracking;
