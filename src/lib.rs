//! Simulation testbed for impedance control without force sensors (Tachi et al.).
//!
//! The plant side — Rapier multibody ([`plant`]), encoder emulation ([`encoder`]) — and the
//! controller side (the `controllers` crate) meet only at encoder registers and torque commands.
//! [`sim`] schedules them with bevy_ecs; [`record`] writes the rerun recording and CSV;
//! [`live`] streams a run to a viewer while it simulates; [`figures`] redraws the paper's
//! figures with their theory ([`plot`] draws the PNGs);
//! [`world`] and [`config`] read and check world files; [`analysis`] fits what came out.

pub mod analysis;
pub mod config;
pub mod encoder;
pub mod figures;
pub mod golden;
pub mod identify;
pub mod live;
pub mod plant;
pub mod plot;
pub mod record;
pub mod run;
pub mod sim;
pub mod stream;
pub mod trace;
pub mod world;
