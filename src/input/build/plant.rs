//! `[plant]`: the true plant's links (Table 2/3 values where the file gives none), gravity and
//! joint ranges; or a URDF arm's chain (`[arm] kind = "urdf"`) and its friction.

use crate::input::check::{check_link, check_nonneg, check_pos, checked_links};
use crate::input::file::{ArmKind, JointsSpec};
use crate::input::urdf::read_arm;
use crate::input::{World, WorldError};
use crate::params::{Knobs, PlantParams, UrdfArm, MAX_JOINTS};
use controllers::chain::{ChainJoint, SerialChain};
use controllers::LinkParams;

pub fn plant(world: &World, knobs: &Knobs) -> Result<PlantParams, WorldError> {
    let s = &world.spec;
    let g = s.plant.gravity_m_s2;
    if !(g.is_finite() && g >= 0.0) {
        return Err(world.invalid(
            "plant.gravity_m_s2",
            format!("must be finite and ≥ 0 (got {g})"),
        ));
    }
    if s.plant.deviation.is_some() && s.arm.kind != ArmKind::Urdf {
        return Err(world.invalid(
            "plant.deviation",
            "deviates a URDF arm from its file (arm.kind = \"urdf\"); the paper's arms' plant is its [plant.linkN] values: give them there",
        ));
    }
    if (s.plant.payload_kg != 0.0 || s.plant.payload_at_m.is_some()) && s.arm.kind != ArmKind::Urdf
    {
        return Err(world.invalid(
            "plant.payload_kg",
            "a payload rides on a URDF arm's last link (arm.kind = \"urdf\"); the paper's arms take [plant.link3] mass_kg and com_m instead",
        ));
    }
    let link2 = s.plant.link2.over(&LinkParams::paper_link2());
    let link3 = s
        .plant
        .with_link3
        .then(|| s.plant.link3.over(&LinkParams::paper_link3()));
    if !s.plant.with_link3 && !s.plant.link3.is_empty() {
        return Err(world.invalid("plant.link3", "given, but plant.with_link3 = false"));
    }
    let (link2, link3) = checked_links(world, "plant", link2, link3, knobs.no_coulomb)?;
    for r in s.plant.joint_range_rad {
        check_pos(world, "plant.joint_range_rad", r)?;
    }
    let breakaway = |key: &str, spec: Option<f64>, sliding: Option<f64>| {
        match (spec, sliding) {
        (None, _) | (_, None) => Ok(None),
        (Some(b), Some(c)) if b.is_finite() && b >= c => Ok(Some(b)),
        (Some(b), Some(c)) => Err(world.invalid(
            key,
            format!("must be finite and ≥ the sliding coulomb_nm {c} N·m (got {b}): a joint breaks away at or above the torque it slides at"),
        )),
    }
    };
    let breakaway_nm = [
        breakaway(
            "plant.link2.static_coulomb_nm",
            s.plant.link2.static_coulomb_nm,
            Some(link2.coulomb_nm),
        )?,
        breakaway(
            "plant.link3.static_coulomb_nm",
            s.plant.link3.static_coulomb_nm,
            link3.map(|l| l.coulomb_nm),
        )?,
    ];
    let link1 = match s.arm.kind {
        ArmKind::Dd2 => {
            if !s.plant.link1.is_empty() {
                return Err(world.invalid(
                    "plant.link1",
                    "given, but axis 1 is fixed on the 2-DOF arm: set arm.kind = \"dd3\"",
                ));
            }
            None
        }
        ArmKind::Urdf => None,
        ArmKind::Dd3 => {
            if link3.is_none() {
                return Err(world.invalid(
                    "arm.kind",
                    "\"dd3\" needs link 3: set plant.with_link3 = true",
                ));
            }
            if s.plant.link1.static_coulomb_nm.is_some() {
                return Err(world.invalid(
                    "plant.link1.static_coulomb_nm",
                    "stiction is modelled on joints 2 and 3 only: remove it",
                ));
            }
            let mut l1 = s.plant.link1.over(&LinkParams::paper_link1());
            if knobs.no_coulomb {
                l1.coulomb_nm = 0.0;
            }
            check_link(world, "plant.link1", &l1)?;
            Some(l1)
        }
    };
    // A rod is longer than it is thick: its radius at most the shorter link's length (a
    // 1e12 m radius passed `> 0` and made the plant's state non-finite at 3 ms).
    let shortest = link3.map_or(link2.length_m, |l| l.length_m.min(link2.length_m));
    let r = s.arm.rod_radius_m;
    let rod_radius_m = crate::input::check::check(
        world,
        "arm.rod_radius_m",
        r,
        r.is_finite() && r > 0.0 && r <= shortest,
        format_args!("> 0 and at most the shorter link's length, {shortest} m (a rod)"),
    )?;
    let joint1_range_rad = check_pos(world, "arm.joint1_range_rad", s.arm.joint1_range_rad)?;
    Ok(PlantParams {
        link1,
        rod_radius_m,
        joint1_range_rad,
        link2,
        link3,
        gravity_m_s2: g,
        joint_range_rad: s.plant.joint_range_rad,
        breakaway_nm,
        urdf: match s.arm.kind {
            ArmKind::Urdf => Some(std::sync::Arc::new(urdf_arm(world, knobs, g)?)),
            _ => None,
        },
    })
}

/// `[arm] kind = "urdf"`: the chain from `arm.base_link` to `arm.tip_link` of `arm.urdf`, the
/// actuated joints checked against it, the friction `[plant.joints]` gives over the file's.
fn urdf_arm(world: &World, knobs: &Knobs, g: f64) -> Result<UrdfArm, WorldError> {
    let s = &world.spec;
    let a = &s.arm;
    let need = |key: &str, v: &Option<String>| {
        v.clone().ok_or_else(|| {
            world.invalid(
                key,
                "arm.kind = \"urdf\" needs it (e.g. urdf = \"../arms/panda/panda.urdf\", base_link = \"panda_link0\", tip_link = \"panda_hand_tcp\")",
            )
        })
    };
    let file = need("arm.urdf", &a.urdf)?;
    let base = need("arm.base_link", &a.base_link)?;
    let tip = need("arm.tip_link", &a.tip_link)?;
    for (key, given) in [
        ("plant.link1", s.plant.link1.is_empty()),
        ("plant.link2", s.plant.link2.is_empty()),
        ("plant.link3", s.plant.link3.is_empty()),
    ] {
        if !given {
            return Err(world.invalid(
                key,
                "a URDF arm's links are the file's: remove it (friction goes in [plant.joints])",
            ));
        }
    }
    let (mut chain, range_rad) = read_arm(&world.beside(&file), &base, &tip, g)
        .map_err(|e| world.invalid("arm.urdf", e.to_string()))?;
    let names: Vec<&str> = chain.joints.iter().map(|j| j.name.as_str()).collect();
    if a.actuated.as_ref().is_some_and(Vec::is_empty) {
        return Err(world.invalid(
            "arm.actuated",
            format!("an empty list actuates nothing: remove the key to actuate every moving joint from {base} to {tip}, or list them: {names:?}"),
        ));
    }
    if let Some(actuated) = a.actuated.as_ref().filter(|v| **v != names) {
        return Err(world.invalid(
            "arm.actuated",
            format!(
                "must be the moving joints from {base} to {tip}, base first: {names:?} (got {actuated:?}); joints off that path are locked at 0"
            ),
        ));
    }
    if chain.dof() > MAX_JOINTS {
        return Err(world.invalid(
            "arm.tip_link",
            format!(
                "the chain has {} joints; at most {MAX_JOINTS} are simulated",
                chain.dof()
            ),
        ));
    }
    apply_joints(world, "plant.joints", &s.plant.joints, &mut chain)?;
    if knobs.no_coulomb {
        for j in &mut chain.joints {
            j.coulomb_nm = 0.0;
        }
    }
    let nominal = chain.clone();
    if let Some(d) = &s.plant.deviation {
        deviate(world, d, &mut chain)?;
    }
    add_payload(world, &mut chain)?;
    Ok(UrdfArm {
        file,
        chain,
        nominal,
        range_rad,
    })
}

/// `plant.payload_kg` at `plant.payload_at_m` (the tip by default) on the plant's last link, in
/// place: a point mass m_p at p joins the link's (m, c, I_c) as
/// m' = m + m_p, c' = (m c + m_p p) / m', I'_c' = I_c + m (|d|² 1 − d dᵀ) + m_p (|e|² 1 − e eᵀ),
/// d = c − c', e = p − c' (the parallel-axis theorem). The controller's model is not told.
fn add_payload(world: &World, chain: &mut SerialChain) -> Result<(), WorldError> {
    let p = &world.spec.plant;
    let mp = p.payload_kg;
    crate::input::check::check(
        world,
        "plant.payload_kg",
        mp,
        mp.is_finite() && (0.0..=100.0).contains(&mp),
        format_args!("a mass from 0 to 100 kg"),
    )?;
    if mp == 0.0 {
        return Ok(());
    }
    let tip = chain.tip_m;
    let at = match p.payload_at_m {
        Some(a) => {
            for x in a {
                crate::input::check::check(
                    world,
                    "plant.payload_at_m",
                    x,
                    x.is_finite() && x.abs() <= 2.0,
                    format_args!("a point within 2 m of the last link's frame, m"),
                )?;
            }
            nalgebra::Vector3::from(a)
        }
        None => tip,
    };
    let Some(j) = chain.joints.last_mut() else {
        return Ok(());
    };
    let m = j.mass_kg + mp;
    let c = (j.com_m * j.mass_kg + at * mp) / m;
    let shift = |mass: f64, r: nalgebra::Vector3<f64>| {
        (nalgebra::Matrix3::identity() * r.norm_squared() - r * r.transpose()) * mass
    };
    j.inertia_com_kgm2 += shift(j.mass_kg, j.com_m - c) + shift(mp, at - c);
    j.mass_kg = m;
    j.com_m = c;
    Ok(())
}

/// `[plant.deviation]` on `chain`, in place: per link, in chain order, ten draws from the seed
/// — mass, the centre of mass's x, y, z, the three principal second moments, armature,
/// viscous and Coulomb friction — each uniform on ±1 times its spread. The second moments
/// Σ_k = (λ_i + λ_j − λ_k)/2 of the inertia's principal moments λ are scaled and mapped back
/// (λ_k = Σ_i + Σ_j) on the same principal axes: a physical body stays physical (Σ ≥ 0 is the
/// triangle inequality).
fn deviate(
    world: &World,
    d: &crate::input::file::DeviationSpec,
    chain: &mut SerialChain,
) -> Result<(), WorldError> {
    for (key, v, max) in [
        ("plant.deviation.mass_pct", d.mass_pct, 50.0),
        ("plant.deviation.com_mm", d.com_mm, 100.0),
        ("plant.deviation.inertia_pct", d.inertia_pct, 50.0),
        ("plant.deviation.armature_pct", d.armature_pct, 50.0),
        ("plant.deviation.friction_pct", d.friction_pct, 50.0),
    ] {
        crate::input::check::check(
            world,
            key,
            v,
            v.is_finite() && (0.0..=max).contains(&v),
            format_args!("a spread from 0 to {max} (a deviation, not a different robot)"),
        )?;
    }
    let mut rng = controllers::seeded::Uniform(d.seed);
    for j in &mut chain.joints {
        let mut u = || rng.next(-1.0, 1.0);
        j.mass_kg *= 1.0 + 0.01 * d.mass_pct * u();
        let dc = nalgebra::Vector3::new(u(), u(), u()) * (1e-3 * d.com_mm);
        j.com_m += dc;
        let eig = nalgebra::SymmetricEigen::new(j.inertia_com_kgm2);
        let l = eig.eigenvalues;
        let mut sigma =
            [0usize, 1, 2].map(|k| 0.5 * (l[(k + 1) % 3] + l[(k + 2) % 3] - l[k]).max(0.0));
        for s in &mut sigma {
            *s *= 1.0 + 0.01 * d.inertia_pct * u();
        }
        let lam = nalgebra::Vector3::from_fn(|k, _| sigma[(k + 1) % 3] + sigma[(k + 2) % 3]);
        j.inertia_com_kgm2 = eig.eigenvectors
            * nalgebra::Matrix3::from_diagonal(&lam)
            * eig.eigenvectors.transpose();
        j.armature_kgm2 *= 1.0 + 0.01 * d.armature_pct * u();
        j.viscous_nms_rad *= 1.0 + 0.01 * d.friction_pct * u();
        j.coulomb_nm *= 1.0 + 0.01 * d.friction_pct * u();
    }
    Ok(())
}

/// Per-joint friction from `spec` (at `key`) over `chain`'s: each list empty or one value per
/// joint, every value finite and ≥ 0.
pub fn apply_joints(
    world: &World,
    key: &str,
    spec: &JointsSpec,
    chain: &mut SerialChain,
) -> Result<(), WorldError> {
    let n = chain.dof();
    let fields: [(&str, &Option<Vec<f64>>, fn(&mut ChainJoint) -> &mut f64); 3] = [
        ("viscous_nms_rad", &spec.viscous_nms_rad, |j| {
            &mut j.viscous_nms_rad
        }),
        ("coulomb_nm", &spec.coulomb_nm, |j| &mut j.coulomb_nm),
        ("armature_kgm2", &spec.armature_kgm2, |j| {
            &mut j.armature_kgm2
        }),
    ];
    for (name, list, field) in fields {
        let Some(list) = list else {
            continue; // absent: the URDF's <dynamics> (armature: 0)
        };
        let k = format!("{key}.{name}");
        if list.is_empty() {
            return Err(world.invalid(
                &k,
                format!("an empty list sets no joint: remove the key to keep the URDF's <dynamics> values, or give one value per joint ({n})"),
            ));
        }
        if list.len() != n {
            return Err(world.invalid(
                &k,
                format!("give one value per joint, {n} (got {})", list.len()),
            ));
        }
        for (j, &v) in chain.joints.iter_mut().zip(list) {
            *field(j) = check_nonneg(world, &k, v)?;
        }
    }
    Ok(())
}
