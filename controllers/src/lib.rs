//! What would run on the arm's own computer: the computer model of the arm, the state
//! estimators fed by encoder counts and pulse times, and the impedance laws of
//! Tachi et al., "Impedance control of a direct-drive manipulator without using force sensors".
//!
//! This crate knows nothing of the simulator (no rapier, parry, bevy or rerun). Its inputs are
//! what a real controller sees: [`sensor::EncoderSample`]s latched on a counter clock, and its
//! output is a torque command per motor. Angles are radians, SI units throughout.
//!
//! - [`model`]: the paper's arm's parameters, I(θ) and G(θ) of (A5)–(A7), the tip L(θ) and its
//!   inverse kinematics — docs/paper.md §2 (the rest of the closed forms are the tests' oracle).
//! - [`chain`]: a serial chain of revolute joints for any joint count — forward kinematics,
//!   the tip Jacobian and J̇q̇, CRBA and RNEA (issue 27; the paper's arm is one such chain).
//! - [`error`]: the error of a controller built with impossible parameters (every module's).
//! - [`seeded`]: a seeded uniform generator for reproducible states.
//! - [`sensor`]: the encoder interface (what the hardware latches).
//! - [`estimator`]: velocity from pulse intervals, acceleration by a four-point differential and a
//!   first-order low-pass, and the sensorless external-force estimate from the model residual.
//! - [`identify`]: the virtual-spring identification law (23) and the (A10)/(A11) fit.
//! - [`excite`]: the exciting trajectory and its law for [`identify_ls`], the least-squares
//!   identification on the rigid-body dynamics in integral form (beyond the paper).
//! - [`observer`]: a model-based acceleration observer (an option beyond the paper).
//! - [`kalman`]: a Kalman filter on the time-stamped edges with a disturbance state (beyond
//!   the paper).
//! - [`motion`]: seeded varied free motion for any chain (moves, multi-sines, rests), what
//!   collision detection is calibrated and judged on (issue 39).
//! - [`momentum`]: the generalized-momentum observer of the external force (beyond the paper).
//! - [`edge_rate`]: the force estimate low-passed at a share of each joint's edge rate.
//! - [`fallback`]: the improved chain's fallback to the paper's law while a contact holds the arm.
//! - [`impedance`]: the target impedances, their assignment (A13) and the plan's reference
//!   (the laws themselves run on the chain: [`task_law`]).
//! - [`path`]: the planned X0(t) with exact Ẋ0, Ẍ0 (the ramp; waypoints, circle, figure-eight
//!   under quintic or trapezoidal time laws).
//! - [`shape`]: the surface path recovered from the force estimate, (29)–(31).
//! - [`space`]: the impedance-controllable space Ω of Appendix 5 (torque and stability layers,
//!   the plan's energy) for any chain with as many joints as task axes.
//! - [`task_law`]: the same laws for any chain — (12)/(A17) in task space, inertia shaping by
//!   F̂, (28) per joint — in relative coordinates, sizes fixed at compile time (issue 27).
//! - [`command_log`]: the controller's log of its commands and the torque they make when.
//! - [`settings`]: the world's controller sections as read (the settings every arm shares; the
//!   paper's arm's model, law and plan).
//! - [`controller`]: the one controller, for any serial chain of N joints on T task axes — the
//!   tick: sample, estimate, compute, hold.

pub mod chain;
pub mod collision;
pub mod command_log;
pub mod controller;
pub mod edge_rate;
pub mod error;
pub mod estimator;
pub mod excite;
pub mod fallback;
pub mod fourier;
pub mod identify;
pub mod identify_chain;
pub mod identify_ls;
pub mod impedance;
pub mod kalman;
pub mod model;
pub mod momentum;
pub mod motion;
pub mod observer;
pub mod path;
pub mod regressor;
pub mod seeded;
pub mod sensor;
pub mod settings;
pub mod shape;
pub mod space;
pub mod task_law;

pub use controller::{ChainLaw, Controller, ControllerConfig, Measurements, TickOutput};
pub use error::ControllerError;
pub use estimator::{AccelStencil, EstimatorConfig, JointEstimate, VelocityMethod};
pub use impedance::{CartesianTarget, JointTarget, Reference};
pub use model::{ArmModel, LinkParams};
pub use path::{Geometry, Path, Plan, TimeLaw};
pub use sensor::{EncoderSample, EncoderSpec};
pub use settings::{ControlSettings, ControllerSettings, Law};
