//! `[actuation]`: the output chain's three stages, each checked (0 = off).

use crate::input::check::{check_dac_bits, ns_of};
use crate::input::{World, WorldError};
use crate::params::Actuation;

pub fn actuation(world: &World) -> Result<Actuation, WorldError> {
    let a = &world.spec.actuation;
    let compute_delay_ns = if a.compute_delay_s == 0.0 {
        0
    } else {
        ns_of(world, "actuation.compute_delay_s", a.compute_delay_s)?
    };
    check_dac_bits(world, "actuation.dac_bits", a.dac_bits, "an ideal D/A")?;
    let f = a.amplifier_bandwidth_hz;
    if !(f.is_finite() && f >= 0.0) {
        return Err(world.invalid(
            "actuation.amplifier_bandwidth_hz",
            format!("must be finite and ≥ 0, 0 for an ideal amplifier (got {f})"),
        ));
    }
    Ok(Actuation {
        compute_delay_ns,
        dac_bits: a.dac_bits,
        amplifier_bandwidth_hz: f,
    })
}
