//! `[sensors]` and `[rates]`, and the duration: every period as whole nanoseconds, the control
//! period a whole number of counter-clock counts and of physics steps.

use crate::input::check::ns_of;
use crate::input::{World, WorldError};
use crate::params::Knobs;
use controllers::EncoderSpec;

/// The encoders and every period of a run.
pub struct Rates {
    pub encoder: EncoderSpec,
    pub control_ns: u64,
    pub physics_step_ns: u64,
    pub record_ns: u64,
    pub scene_ns: u64,
    pub duration_s: f64,
    pub duration_ns: u64,
}

pub fn rates(world: &World, knobs: &Knobs) -> Result<Rates, WorldError> {
    let s = &world.spec;
    if s.sensors.pulses_per_rev == 0 {
        return Err(world.invalid(
            "sensors.pulses_per_rev",
            "must be ≥ 1 (the paper's encoder: 8000)",
        ));
    }
    if s.sensors.clock_hz == 0 || s.sensors.clock_hz > 1_000_000_000 {
        return Err(world.invalid(
            "sensors.clock_hz",
            "must be between 1 Hz and 1 GHz (the paper's: 1000000)",
        ));
    }
    let encoder = EncoderSpec {
        pulses_per_rev: s.sensors.pulses_per_rev,
        clock_hz: s.sensors.clock_hz,
    };
    let ticks_ok = |ns: u64| (ns as u128 * encoder.clock_hz as u128).is_multiple_of(1_000_000_000);
    let world_control_ns = ns_of(world, "rates.control_period_s", s.rates.control_period_s)?;
    let period_s = knobs.control_period_s.unwrap_or(s.rates.control_period_s);
    let control_ns = ns_of(world, "rates.control_period_s", period_s)?;
    for (ns, p) in [
        (world_control_ns, s.rates.control_period_s),
        (control_ns, period_s),
    ] {
        if !ticks_ok(ns) {
            return Err(world.invalid(
                "rates.control_period_s",
                format!(
                    "{p} s is not a whole number of counter-clock counts at {} Hz",
                    encoder.clock_hz
                ),
            ));
        }
    }
    if s.rates.steps_per_control == 0
        || world_control_ns % u64::from(s.rates.steps_per_control) != 0
    {
        return Err(world.invalid(
            "rates.steps_per_control",
            format!("{} does not divide the control period ({world_control_ns} ns) into whole nanoseconds", s.rates.steps_per_control),
        ));
    }
    let world_step_ns = world_control_ns / u64::from(s.rates.steps_per_control);
    // With --control-period the physics step stays the world's when it divides the new
    // period; a period shorter than it becomes the physics step itself.
    let physics_step_ns = if control_ns % world_step_ns == 0 {
        world_step_ns
    } else if control_ns < world_step_ns {
        control_ns
    } else {
        return Err(world.invalid(
            "rates.control_period_s",
            format!("{period_s} s is not a whole number of the world's physics steps ({world_step_ns} ns)"),
        ));
    };
    if s.rates.solver_substeps == 0 || s.rates.solver_substeps > 64 {
        return Err(world.invalid("rates.solver_substeps", "must be between 1 and 64"));
    }
    if s.rates.contact_pieces == 0 || s.rates.contact_pieces > 64 {
        return Err(world.invalid("rates.contact_pieces", "must be between 1 and 64"));
    }
    let record_ns = ns_of(world, "rates.record_period_s", s.rates.record_period_s)?;
    let scene_ns = ns_of(world, "rates.scene_period_s", s.rates.scene_period_s)?;
    for (k, v) in [
        ("rates.record_period_s", record_ns),
        ("rates.scene_period_s", scene_ns),
    ] {
        if v % physics_step_ns != 0 {
            return Err(world.invalid(
                k,
                format!("must be a whole number of physics steps ({physics_step_ns} ns)"),
            ));
        }
    }
    let duration_s = knobs.duration_s.unwrap_or(s.duration_s);
    let duration_ns = ns_of(world, "duration_s", duration_s)?;
    Ok(Rates {
        encoder,
        control_ns,
        physics_step_ns,
        record_ns,
        scene_ns,
        duration_s,
        duration_ns,
    })
}
