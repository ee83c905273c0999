//! Field checks shared by the sections of [`super::build`]: each returns the value if it
//! passes, else the error `KEY: must be WHAT (got v)` naming the file and the key.

use super::World;
use super::WorldError;
use controllers::LinkParams;

/// Every length in the world is the size of a lab: 0 < v ≤ 10 m (parry's contact queries fail
/// on shapes of astronomical size).
pub const MAX_SIZE_M: f64 = 10.0;

/// `v` if it passes, else the error `KEY: must be WHAT (got v)`.
pub fn check(
    world: &World,
    key: &str,
    v: f64,
    passes: bool,
    what: std::fmt::Arguments<'_>,
) -> Result<f64, WorldError> {
    if passes {
        Ok(v)
    } else {
        Err(world.invalid(key, format!("must be {what} (got {v})")))
    }
}

pub fn check_size(world: &World, key: &str, v: f64) -> Result<f64, WorldError> {
    let passes = v.is_finite() && v > 0.0 && v <= MAX_SIZE_M;
    check(
        world,
        key,
        v,
        passes,
        format_args!("a length > 0 and ≤ {MAX_SIZE_M} m"),
    )
}

pub fn check_coord(world: &World, key: &str, v: f64) -> Result<f64, WorldError> {
    let passes = v.is_finite() && v.abs() <= MAX_SIZE_M;
    check(
        world,
        key,
        v,
        passes,
        format_args!("a position within ±{MAX_SIZE_M} m"),
    )
}

/// The heaviest body a world may hold, kg: a tonne (a 1e300 kg bob passed `> 0` and made the
/// plant's state non-finite at 2 ms).
pub const MAX_MASS_KG: f64 = 1e3;

/// The largest joint friction, viscous (N·m·s/rad) or Coulomb (N·m).
pub const MAX_FRICTION: f64 = 1e4;

/// A mass: 0 < m ≤ [`MAX_MASS_KG`].
pub fn check_mass(world: &World, key: &str, v: f64) -> Result<f64, WorldError> {
    let passes = v.is_finite() && v > 0.0 && v <= MAX_MASS_KG;
    check(
        world,
        key,
        v,
        passes,
        format_args!("a mass > 0 and ≤ {MAX_MASS_KG} kg"),
    )
}

pub fn check_pos(world: &World, key: &str, v: f64) -> Result<f64, WorldError> {
    let passes = v.is_finite() && v > 0.0;
    check(world, key, v, passes, format_args!("finite and > 0"))
}

pub fn check_nonneg(world: &World, key: &str, v: f64) -> Result<f64, WorldError> {
    let passes = v.is_finite() && v >= 0.0;
    check(world, key, v, passes, format_args!("finite and ≥ 0"))
}

pub fn check_finite(world: &World, key: &str, v: f64) -> Result<f64, WorldError> {
    check(world, key, v, v.is_finite(), format_args!("finite"))
}

/// The finest D/A resolution a world may give, bits.
pub const MAX_DAC_BITS: u32 = 24;

/// A D/A resolution: 0 (what 0 means, `zero`) to [`MAX_DAC_BITS`].
pub fn check_dac_bits(world: &World, key: &str, bits: u32, zero: &str) -> Result<u32, WorldError> {
    if bits > MAX_DAC_BITS {
        return Err(world.invalid(
            key,
            format!("must be 0 ({zero}) to {MAX_DAC_BITS} (got {bits})"),
        ));
    }
    Ok(bits)
}

/// A time in seconds as whole nanoseconds.
pub fn ns_of(world: &World, key: &str, s: f64) -> Result<u64, WorldError> {
    if !(s.is_finite() && s > 0.0) {
        return Err(world.invalid(key, format!("must be a finite time > 0 s (got {s})")));
    }
    let ns = (s * 1e9).round();
    if ns < 1.0 || ((ns - s * 1e9).abs() > 1e-6 * ns) || ns > 1e15 {
        return Err(world.invalid(
            key,
            format!("{s} s is not a whole number of nanoseconds in range"),
        ));
    }
    Ok(ns as u64)
}

/// A link's values, each in range, and its inertia about the joint at least M l².
pub fn check_link(world: &World, key: &str, l: &LinkParams) -> Result<(), WorldError> {
    let checks: [(&str, f64, bool); 7] = [
        (
            "mass_kg",
            l.mass_kg,
            l.mass_kg > 0.0 && l.mass_kg <= MAX_MASS_KG,
        ),
        (
            "length_m",
            l.length_m,
            l.length_m > 0.0 && l.length_m <= MAX_SIZE_M,
        ),
        ("com_m", l.com_m, l.com_m >= 0.0 && l.com_m <= l.length_m),
        ("inertia_kgm2", l.inertia_kgm2, l.inertia_kgm2 > 0.0),
        (
            "viscous_nms_rad",
            l.viscous_nms_rad,
            (0.0..=MAX_FRICTION).contains(&l.viscous_nms_rad),
        ),
        (
            "coulomb_nm",
            l.coulomb_nm,
            (0.0..=MAX_FRICTION).contains(&l.coulomb_nm),
        ),
        (
            "torque_limit_nm",
            l.torque_limit_nm,
            l.torque_limit_nm > 0.0,
        ),
    ];
    for (k, v, ok) in checks {
        if !v.is_finite() || !ok {
            let need = match k {
                "com_m" => "between 0 and length_m",
                "viscous_nms_rad" | "coulomb_nm" => "≥ 0 and ≤ 10000",
                "mass_kg" => "> 0 and ≤ 1000 kg",
                "length_m" => "> 0 and ≤ 10 m",
                _ => "finite and > 0",
            };
            return Err(world.invalid(&format!("{key}.{k}"), format!("must be {need} (got {v})")));
        }
    }
    // The inertia about the joint must hold the mass at its centre: J0 ≥ M l².
    if l.inertia_kgm2 < l.mass_kg * l.com_m * l.com_m {
        return Err(world.invalid(
            &format!("{key}.inertia_kgm2"),
            format!(
                "{} kg·m² is below M·l² = {:.6} kg·m² (a body's inertia about its joint cannot be less)",
                l.inertia_kgm2,
                l.mass_kg * l.com_m * l.com_m
            ),
        ));
    }
    Ok(())
}

/// An arm's links (`KEY.link2`, `KEY.link3`), Coulomb friction off with `no_coulomb`, each
/// checked.
pub fn checked_links(
    world: &World,
    key: &str,
    mut link2: LinkParams,
    mut link3: Option<LinkParams>,
    no_coulomb: bool,
) -> Result<(LinkParams, Option<LinkParams>), WorldError> {
    if no_coulomb {
        link2.coulomb_nm = 0.0;
        if let Some(l) = link3.as_mut() {
            l.coulomb_nm = 0.0;
        }
    }
    check_link(world, &format!("{key}.link2"), &link2)?;
    if let Some(l) = &link3 {
        check_link(world, &format!("{key}.link3"), l)?;
    }
    Ok((link2, link3))
}

/// `n` finite values, each > 0 (`positive`) or ≥ 0.
pub fn finite_vec(
    world: &World,
    key: &str,
    v: &[f64],
    n: usize,
    positive: bool,
) -> Result<Vec<f64>, WorldError> {
    if v.len() != n {
        return Err(world.invalid(key, format!("needs {n} value(s) (got {})", v.len())));
    }
    for x in v {
        if !x.is_finite() || (positive && *x <= 0.0) || *x < 0.0 {
            let need = if positive { "> 0" } else { "≥ 0" };
            return Err(world.invalid(
                key,
                format!("every value must be finite and {need} (got {x})"),
            ));
        }
    }
    Ok(v.to_vec())
}

/// `n` finite values.
pub fn finite_vec_any(
    world: &World,
    key: &str,
    v: &[f64],
    n: usize,
) -> Result<Vec<f64>, WorldError> {
    if v.len() != n {
        return Err(world.invalid(key, format!("needs {n} value(s) (got {})", v.len())));
    }
    if let Some(x) = v.iter().find(|x| !x.is_finite()) {
        return Err(world.invalid(key, format!("must be finite (got {x})")));
    }
    Ok(v.to_vec())
}
