//! `[contact]`, `[surface]`, `[obstacle]`, `[pendulum]`: what the arm can touch (the plant
//! side only), and the stability bound of the explicit soft contacts at the physics step.

use crate::input::check::{
    check_coord, check_finite, check_mass, check_nonneg, check_pos, check_size,
};
use crate::input::{World, WorldError};
use crate::params::{Contact, Environment, Obstacle, Pendulum, Surface};

/// The environment's sections, each field checked.
pub fn environment(world: &World) -> Result<Environment, WorldError> {
    let s = &world.spec;
    let contact = match &s.contact {
        None => None,
        Some(c) => Some(Contact {
            tip_radius_m: check_size(world, "contact.tip_radius_m", c.tip_radius_m)?,
            link_radius_m: check_size(world, "contact.link_radius_m", c.link_radius_m)?,
        }),
    };
    let needs_contact = |key: &str| {
        world.invalid(
            key,
            "the arm has no colliders: add [contact] with tip_radius_m and link_radius_m",
        )
    };
    let surface = match &s.surface {
        None => None,
        Some(p) => {
            if contact.is_none() {
                return Err(needs_contact("surface"));
            }
            let friction = check_nonneg(world, "surface.friction", p.friction)?;
            let (stiffness_n_m, damping_n_s_m) = match (p.stiffness_n_m, p.damping_n_s_m) {
                (None, None) => (None, None),
                (Some(k), Some(c)) => (
                    Some(check_pos(world, "surface.stiffness_n_m", k)?),
                    Some(check_nonneg(world, "surface.damping_n_s_m", c)?),
                ),
                _ => {
                    return Err(world.invalid(
                        "surface.stiffness_n_m",
                        "a compliant surface needs both stiffness_n_m and damping_n_s_m (neither = rigid)",
                    ))
                }
            };
            Some(Surface {
                height_m: check_coord(world, "surface.height_m", p.height_m)?,
                friction,
                length_m: check_size(world, "surface.length_m", p.length_m)?,
                y_m: check_coord(world, "surface.y_m", p.y_m)?,
                stiffness_n_m,
                damping_n_s_m,
                slip_speed_m_s: check_pos(world, "surface.slip_speed_m_s", p.slip_speed_m_s)?,
            })
        }
    };
    let obstacle = match &s.obstacle {
        None => None,
        Some(o) => {
            if surface.is_none() {
                return Err(world.invalid("obstacle", "sits on the surface: add [surface]"));
            }
            Some(Obstacle {
                radius_m: check_size(world, "obstacle.radius_m", o.radius_m)?,
                y_m: check_coord(world, "obstacle.y_m", o.y_m)?,
            })
        }
    };
    let pendulum = match &s.pendulum {
        None => None,
        Some(p) => {
            if contact.is_none() {
                return Err(needs_contact("pendulum"));
            }
            let damping = check_nonneg(world, "pendulum.pad_damping_n_s_m", p.pad_damping_n_s_m)?;
            Some(Pendulum {
                pivot_m: [
                    check_coord(world, "pendulum.pivot_m", p.pivot_m[0])?,
                    check_coord(world, "pendulum.pivot_m", p.pivot_m[1])?,
                ],
                rod_length_m: check_size(world, "pendulum.rod_length_m", p.rod_length_m)?,
                bob_mass_kg: check_mass(world, "pendulum.bob_mass_kg", p.bob_mass_kg)?,
                bob_radius_m: check_size(world, "pendulum.bob_radius_m", p.bob_radius_m)?,
                pad_stiffness_n_m: check_pos(
                    world,
                    "pendulum.pad_stiffness_n_m",
                    p.pad_stiffness_n_m,
                )?,
                pad_damping_n_s_m: damping,
                angle_rad: check_finite(world, "pendulum.angle_rad", p.angle_rad)?,
                pivot_x_m: check_coord(world, "pendulum.pivot_x_m", p.pivot_x_m)?,
                axis: p.axis,
            })
        }
    };
    Ok(Environment {
        contact,
        surface,
        obstacle,
        pendulum,
    })
}

/// An explicit Kelvin–Voigt contact is stable while ω·h < 2 (ω = √(k/m)); with m = 0.1 kg, well
/// under any effective mass at the arm's links, that is k < 0.1 kg / h² (1.6 MN/m at 0.25 ms)
/// and c < 0.1 kg / h. The soft contacts are stepped at the physics step split into
/// `rates.contact_pieces`: `h_s` is that piece.
pub fn check_soft_contact(world: &World, env: &Environment, h: f64) -> Result<(), WorldError> {
    let surface = env.surface.map(|s| (s.stiffness_n_m, s.damping_n_s_m));
    let pad = env
        .pendulum
        .map(|p| (Some(p.pad_stiffness_n_m), Some(p.pad_damping_n_s_m)));
    for (keys, law) in [
        (["surface.stiffness_n_m", "surface.damping_n_s_m"], surface),
        (
            ["pendulum.pad_stiffness_n_m", "pendulum.pad_damping_n_s_m"],
            pad,
        ),
    ] {
        let (k, c) = law.unwrap_or((None, None));
        for (key, value, limit) in [(keys[0], k, 0.1 / (h * h)), (keys[1], c, 0.1 / h)] {
            if let Some(v) = value.filter(|&v| v > limit) {
                return Err(world.invalid(
                    key,
                    format!("{v} is too stiff for the contact step of {} µs (the explicit contact diverges above {limit:.3e}); lower it or raise rates.steps_per_control or rates.contact_pieces", h * 1e6),
                ));
            }
        }
    }
    Ok(())
}
