//! The simulation: the true plant (a Rapier multibody built from the arm's chain description,
//! [`multibody`], driven by [`plant`]), what it touches
//! ([`contact`]), the encoders ([`encoder`]), the watchdog ([`watchdog`]), the in-memory
//! recording ([`recorder`]), and the bevy_ecs schedule that runs them with the controller at
//! their rates ([`schedule`]); [`open_loop`] integrates the plant alone under a torque
//! sequence. Time is integer nanoseconds, single-threaded.
//!
//! [`Simulation`] is the driver, in MuJoCo's split: the checked configuration is immutable
//! (`schedule::Config`), the changing state lives in the ECS world's resources, and the
//! controller steps in at its marked seam — the control phase of a pass, between the sample
//! of the sensors and the physics step.

mod actuation;
mod contact;
mod control;
pub mod encoder;
pub mod multibody;
mod open_loop;
mod plant;
mod recorder;
mod schedule;
mod timing;
mod watchdog;

pub use open_loop::{open_loop, OpenLoop, OpenLoopError, Stepping};
pub use plant::PlantError;
pub use schedule::Phase;
pub use timing::proc_status_kib;
pub use watchdog::{energy_grew, INTERRUPT};

use crate::channels::{SceneFrame, Trace};
use crate::outcome::RunOutput;
use crate::params::RunConfig;
use actuation::OutputChain;
use bevy_ecs::prelude::*;
pub use control::ArmControl;
use control::ControlOut;
use controllers::ControllerError;
use encoder::Encoder;
use plant::Plant;
use recorder::{ContactMean, Recorder};
use schedule::{
    Chain, Clock, Config, Ctrl, Encoders, Held, Loads, PlantRes, PrevJoints, Replay, Saturation,
};
use std::time::{Duration, Instant};
use timing::Timing;
use watchdog::Watch;

/// Why a simulation could not be built or run.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// The plant could not be built.
    #[error(transparent)]
    Plant(#[from] PlantError),
    /// The controller refused its settings (the message names the key).
    #[error(transparent)]
    Controller(#[from] ControllerError),
}

/// A simulation ready to run: the ECS world and its schedule.
pub struct Simulation {
    world: World,
    schedule: Schedule,
    /// One physics step, what the driver advances the clock by.
    step_ns: u64,
}

impl Simulation {
    /// A full run of `cfg`: plant, encoders, controller, watchdog and recording.
    pub fn new(cfg: &RunConfig) -> Result<Self, SimError> {
        let mut sim = Self::with_plant(cfg, false)?;
        let w = &mut sim.world;
        let plant = &w.resource::<PlantRes>().0;
        let joints = plant.joints();
        let enc = plant.state().q_rel_rad[..joints]
            .iter()
            .map(|&q| Encoder::new(cfg.encoder, q))
            .collect();
        w.insert_resource(Encoders(enc));
        w.insert_resource(Ctrl {
            controller: ArmControl::new(cfg)?,
            last: ControlOut::default(),
            ticks: 0,
            commands: Vec::with_capacity((cfg.duration_ns / cfg.control_ns + 1) as usize),
        });
        w.insert_resource(Recorder::new(
            crate::channels::Layout::of(cfg),
            cfg.duration_ns,
            cfg.record_ns,
            cfg.scene_ns,
        ));
        w.insert_resource(Watch::default());
        Ok(sim)
    }

    /// The bare-physics replay of a full run of `cfg`: the same plant and schedule with no
    /// sensors, no control and no recording, holding the torques the full run applied
    /// (`plant/joint*/tau_applied_nm`, one per record row) open loop with the world's loads,
    /// so that it does the same physical work (the same contacts).
    pub fn replay(cfg: &RunConfig, full_run: &Trace) -> Result<Self, SimError> {
        let mut sim = Self::with_plant(cfg, true)?;
        let zeros = vec![0.0; full_run.len()];
        let first = cfg.plant.first_joint();
        let col = |i: usize| {
            full_run
                .channel(crate::channels::TAU_APPLIED_NM.joint(first + i))
                .unwrap_or(&zeros)
                .to_vec()
        };
        sim.world.insert_resource(Replay {
            tau_nm: (0..cfg.plant.joints().max(2)).map(col).collect(),
        });
        Ok(sim)
    }

    /// The resources every schedule needs, and the schedule.
    fn with_plant(cfg: &RunConfig, replay: bool) -> Result<Self, SimError> {
        let plant = Plant::new(
            &cfg.plant,
            &cfg.env,
            &cfg.q0_joint_rad(),
            cfg.physics_step_ns as f64 * 1e-9,
            cfg.solver_substeps,
            cfg.contact_pieces,
        )?;
        let mut world = World::new();
        world.insert_resource(Clock {
            t_ns: 0,
            end_ns: cfg.duration_ns,
            stepping: false,
            finished: false,
        });
        world.insert_resource(Config(cfg.clone()));
        world.insert_resource(PlantRes(plant));
        world.insert_resource(Held::default());
        let range = cfg.plant.chain_torque_limits_nm();
        let joints = cfg.plant.joints();
        world.insert_resource(Chain(
            (!replay).then(|| OutputChain::new(cfg.actuation, &range, joints)),
        ));
        world.insert_resource(Saturation::default());
        world.insert_resource(Loads(Vec::with_capacity(cfg.external.len())));
        world.insert_resource(Timing::default());
        world.insert_resource(PrevJoints::default());
        world.insert_resource(ContactMean::default());
        Ok(Self {
            world,
            schedule: schedule::build(replay),
            step_ns: cfg.physics_step_ns,
        })
    }

    /// Simulated time now, ns.
    pub fn t_ns(&self) -> u64 {
        self.world.resource::<Clock>().t_ns
    }

    /// When the run ends, ns (earlier than planned once it has faulted).
    pub fn end_ns(&self) -> u64 {
        self.world.resource::<Clock>().end_ns
    }

    /// Runs one pass of the schedule and advances the clock by one physics step; false once
    /// the run is over (the pass at t_end only samples).
    pub fn step(&mut self) -> bool {
        let mut clock = self.world.resource_mut::<Clock>();
        if clock.finished {
            return false;
        }
        clock.stepping = clock.t_ns < clock.end_ns;
        self.world.resource_mut::<Timing>().next_pass();
        self.schedule.run(&mut self.world);
        let mut clock = self.world.resource_mut::<Clock>();
        if clock.stepping {
            clock.t_ns += self.step_ns;
        } else {
            clock.finished = true;
        }
        !clock.finished
    }

    /// What has been recorded so far: the scalar rows and the scene frames (for streaming).
    pub fn recorded(&self) -> Option<(&Trace, &[SceneFrame])> {
        self.world
            .get_resource::<Recorder>()
            .map(|r| (&r.trace, r.scene.as_slice()))
    }

    /// Runs to the end, calling `progress(&self)` every `every` physics steps.
    pub fn run(mut self, every: u64, mut progress: impl FnMut(&Self)) -> RunOutput {
        let start = Instant::now();
        let mut n = 0u64;
        while self.step() {
            n += 1;
            if every > 0 && n.is_multiple_of(every) {
                progress(&self);
            }
        }
        let wall = start.elapsed();
        self.finish(n, wall)
    }

    /// Runs a replay to the end; its wall time.
    pub fn run_bare(mut self) -> Duration {
        let start = Instant::now();
        while self.step() {}
        start.elapsed()
    }

    fn finish(mut self, physics_steps: u64, wall: Duration) -> RunOutput {
        let rec = self.world.remove_resource::<Recorder>();
        let timing = self.world.resource::<Timing>().times;
        let (control_ticks, commands, model_coulomb_end_nm) = self
            .world
            .remove_resource::<Ctrl>()
            .map_or((0, Vec::new(), [0.0; crate::params::MAX_JOINTS]), |c| {
                (c.ticks, c.commands, c.controller.coulomb_nm())
            });
        let encoder_edges = self
            .world
            .get_resource::<Encoders>()
            .map(|e| e.0.iter().map(Encoder::edges).collect())
            .unwrap_or_default();
        let saturated_steps = self.world.resource::<Saturation>().steps;
        let watch = self.world.remove_resource::<Watch>().unwrap_or_default();
        let first_joint = self.world.resource::<Config>().0.plant.first_joint();
        let (trace, scene, joints) = match rec {
            Some(r) => (r.trace, r.scene, r.layout.joints),
            None => (Trace::default(), Vec::new(), 0),
        };
        RunOutput {
            trace,
            scene,
            timing,
            wall,
            control_ticks,
            physics_steps,
            encoder_edges,
            saturated_steps,
            commands,
            joints,
            first_joint,
            model_coulomb_end_nm,
            fault: watch.fault,
            max_energy_excess_j: watch.max_excess_j,
            work_exchanged_j: watch.abs_input_j,
        }
    }
}
