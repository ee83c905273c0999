//! Every number and every name of a URDF checked before it becomes a chain (issue 36): what
//! reaches `urdf-rs`, the chain, parry and Rapier is finite, physical and of a robot's size, and
//! the description is a tree whose links and joints each have one name. A refusal names the
//! file, the element (the link or joint) and the attribute, and says what to give instead.
//!
//! Two passes:
//!
//! - [`scan`], on the text: each numeric attribute the URDF format defines (origins, axes,
//!   inertials, limits, dynamics, mimic, geometry) holds the right count of finite numbers, so a
//!   typo, a NaN or a missing coordinate is named where it is instead of in the parser's words.
//! - [`check`], on the parsed robot: the physical ranges and the structure.
//!
//! The bounds a value must meet, beyond finite (docs/arms.md, "What a URDF must hold"):
//!
//! | what | bound |
//! | --- | --- |
//! | a length (`origin xyz`, geometry) | \|x\| ≤ [`MAX_LENGTH_M`] |
//! | an angle (`origin rpy`) | \|a\| ≤ [`MAX_ANGLE_RAD`] |
//! | a link's mass | 0 ≤ m ≤ [`MAX_MASS_KG`] (0: a massless frame, refused where it moves) |
//! | a link's inertia (mass > 0) | positive definite, principal moments meeting the triangle inequality, each ≤ m·[`MAX_LENGTH_M`]² |
//! | a joint's `limit` | lower ≤ upper; effort ≥ 0 (0 or no `<limit>`: no rating, the chain's limit is unbounded); velocity ≥ 0 |
//! | a joint's `dynamics` | 0 ≤ damping ≤ [`MAX_FRICTION`], 0 ≤ friction ≤ [`MAX_FRICTION`] |
//!
//! Structure: a link or joint name given twice, a joint whose parent or child is not a link of
//! the file, and a cycle of joints are refused here; a mimic joint, and a joint type other than
//! revolute, continuous or fixed, between the base and the tip are refused by the chain
//! ([`super::urdf`]), naming the joint.

use super::urdf::UrdfError;
use quick_xml::events::{BytesStart, Event};
use std::collections::{HashMap, HashSet};

/// The largest length a URDF may give, m: a world's (`input::check::MAX_SIZE_M`).
pub use super::check::MAX_SIZE_M as MAX_LENGTH_M;
/// The largest mass of one link, kg, and the largest joint friction: a world's.
pub use super::check::{MAX_FRICTION, MAX_MASS_KG};
/// The largest angle an `rpy` may give, rad (sixteen turns: any orientation, written plainly).
pub const MAX_ANGLE_RAD: f64 = 100.0;

/// The numeric attributes of the URDF format: element, attribute, how many numbers.
const NUMBERS: &[(&str, &str, usize)] = &[
    ("origin", "xyz", 3),
    ("origin", "rpy", 3),
    ("axis", "xyz", 3),
    ("mass", "value", 1),
    ("inertia", "ixx", 1),
    ("inertia", "ixy", 1),
    ("inertia", "ixz", 1),
    ("inertia", "iyy", 1),
    ("inertia", "iyz", 1),
    ("inertia", "izz", 1),
    ("limit", "lower", 1),
    ("limit", "upper", 1),
    ("limit", "effort", 1),
    ("limit", "velocity", 1),
    ("dynamics", "damping", 1),
    ("dynamics", "friction", 1),
    ("mimic", "multiplier", 1),
    ("mimic", "offset", 1),
    ("box", "size", 3),
    ("cylinder", "radius", 1),
    ("cylinder", "length", 1),
    ("sphere", "radius", 1),
    ("mesh", "scale", 3),
    ("safety_controller", "soft_lower_limit", 1),
    ("safety_controller", "soft_upper_limit", 1),
    ("safety_controller", "k_position", 1),
    ("safety_controller", "k_velocity", 1),
    ("calibration", "rising", 1),
    ("calibration", "falling", 1),
];

/// The element a value belongs to, for the message: `link `NAME`` or `joint `NAME``, with the
/// path of elements inside it (`<inertial><origin>`).
#[derive(Clone, Debug, Default)]
struct Place {
    owner: Option<(String, String)>,
    inside: Vec<String>,
}

impl Place {
    /// `link `NAME` <inertial><origin>`: the owner in words, then the elements inside it (the
    /// robot's and the owner's own tags left out).
    fn element(&self) -> String {
        let skip = usize::from(self.owner.is_some()) + 1;
        let path: String = self
            .inside
            .iter()
            .skip(skip)
            .map(|e| format!("<{e}>"))
            .collect();
        match &self.owner {
            Some((kind, name)) => format!("{kind} `{name}` {path}"),
            None => path,
        }
    }
}

fn invalid(file: &str, element: String, attribute: &str, value: &str, fix: String) -> UrdfError {
    UrdfError::Value {
        file: file.into(),
        element,
        attribute: attribute.into(),
        value: value.into(),
        fix,
    }
}

/// The text of a URDF: well-formed XML whose every numeric attribute has the count of finite
/// numbers the format gives it.
pub fn scan(file: &str, text: &str) -> Result<(), UrdfError> {
    let mut reader = quick_xml::Reader::from_str(text);
    let mut place = Place::default();
    // The depth at which the current link or joint opened.
    let mut owner_depth: Option<usize> = None;
    loop {
        let event = reader.read_event().map_err(|e| UrdfError::Read {
            file: file.into(),
            message: format!(
                "not well-formed XML at byte {}: {e}",
                reader.error_position()
            ),
        })?;
        match event {
            Event::Start(e) => {
                open(file, &e, &mut place, &mut owner_depth)?;
            }
            Event::Empty(e) => {
                open(file, &e, &mut place, &mut owner_depth)?;
                close(&mut place, &mut owner_depth);
            }
            Event::End(_) => close(&mut place, &mut owner_depth),
            Event::Eof => return Ok(()),
            _ => {}
        }
    }
}

fn open(
    file: &str,
    e: &BytesStart<'_>,
    place: &mut Place,
    owner_depth: &mut Option<usize>,
) -> Result<(), UrdfError> {
    let tag = String::from_utf8_lossy(e.name().as_ref()).into_owned();
    let mut attrs: Vec<(String, String)> = Vec::new();
    for a in e.attributes() {
        let a = a.map_err(|err| UrdfError::Read {
            file: file.into(),
            message: format!("{}: a malformed attribute: {err}", place.element()),
        })?;
        let value = a
            .unescape_value()
            .map(|v| v.into_owned())
            .unwrap_or_else(|_| String::from_utf8_lossy(&a.value).into_owned());
        attrs.push((String::from_utf8_lossy(a.key.as_ref()).into_owned(), value));
    }
    // A link or joint directly under the robot owns what is inside it (a joint's <parent link>
    // and <mimic joint> name other elements; they are not owners).
    if owner_depth.is_none() && place.inside.len() == 1 && (tag == "link" || tag == "joint") {
        let name = attrs
            .iter()
            .find(|(k, _)| k == "name")
            .map_or_else(String::new, |(_, v)| v.clone());
        place.owner = Some((tag.clone(), name));
        *owner_depth = Some(place.inside.len());
        place.inside.push(tag);
        return Ok(());
    }
    place.inside.push(tag.clone());
    for (key, value) in &attrs {
        let Some(&(_, _, count)) = NUMBERS.iter().find(|(el, at, _)| *el == tag && at == key)
        else {
            continue;
        };
        let numbers: Vec<Option<f64>> = value
            .split_whitespace()
            .map(|w| w.parse::<f64>().ok().filter(|v| v.is_finite()))
            .collect();
        if numbers.len() != count || numbers.iter().any(Option::is_none) {
            let what = if count == 1 {
                "one finite number".to_string()
            } else {
                format!("{count} finite numbers separated by spaces")
            };
            return Err(invalid(
                file,
                place.element(),
                key,
                value,
                format!("give {what}"),
            ));
        }
    }
    Ok(())
}

fn close(place: &mut Place, owner_depth: &mut Option<usize>) {
    place.inside.pop();
    if *owner_depth == Some(place.inside.len()) {
        *owner_depth = None;
        place.owner = None;
    }
}

/// The parsed robot: names unique, joints between links of the file, no cycle, and every
/// number in its physical range (module doc).
pub fn check(file: &str, robot: &urdf_rs::Robot) -> Result<(), UrdfError> {
    let duplicate = |kind: &'static str, name: &str| UrdfError::Duplicate {
        file: file.into(),
        kind,
        name: name.into(),
    };
    let mut links = HashSet::new();
    for l in &robot.links {
        if !links.insert(l.name.as_str()) {
            return Err(duplicate("link", &l.name));
        }
        check_link(file, l)?;
    }
    let mut joints = HashSet::new();
    for j in &robot.joints {
        if !joints.insert(j.name.as_str()) {
            return Err(duplicate("joint", &j.name));
        }
        for (role, link) in [("parent", &j.parent.link), ("child", &j.child.link)] {
            if !links.contains(link.as_str()) {
                return Err(UrdfError::UnknownLink {
                    file: file.into(),
                    joint: j.name.clone(),
                    role,
                    link: link.clone(),
                });
            }
        }
        check_joint(file, j)?;
    }
    // A cycle: following parents from some link comes back to it (a link with two parents is
    // the chain's own `Loop`).
    let parent: HashMap<&str, &str> = robot
        .joints
        .iter()
        .map(|j| (j.child.link.as_str(), j.parent.link.as_str()))
        .collect();
    for start in parent.keys() {
        let mut seen = vec![*start];
        let mut at = *start;
        while let Some(&p) = parent.get(at) {
            if p == *start {
                return Err(UrdfError::Cycle {
                    file: file.into(),
                    links: seen
                        .iter()
                        .rev()
                        .map(|s| format!("`{s}`"))
                        .collect::<Vec<_>>()
                        .join(" → "),
                });
            }
            if seen.len() > parent.len() {
                break; // a cycle that does not pass through `start`: found from one of its own
            }
            seen.push(p);
            at = p;
        }
    }
    Ok(())
}

fn check_origin(file: &str, element: &str, pose: &urdf_rs::Pose) -> Result<(), UrdfError> {
    for (attr, v, bound, fix) in [
        (
            "xyz",
            pose.xyz.0,
            MAX_LENGTH_M,
            format!("a robot's offsets are within {MAX_LENGTH_M} m: give the offset in metres"),
        ),
        (
            "rpy",
            pose.rpy.0,
            MAX_ANGLE_RAD,
            format!("give the angles in radians, each within ±{MAX_ANGLE_RAD}"),
        ),
    ] {
        if v.iter().any(|x| x.abs() > bound) {
            return Err(invalid(
                file,
                format!("{element} <origin>"),
                attr,
                &format!("{} {} {}", v[0], v[1], v[2]),
                fix,
            ));
        }
    }
    Ok(())
}

fn check_link(file: &str, l: &urdf_rs::Link) -> Result<(), UrdfError> {
    let element = format!("link `{}`", l.name);
    let inertial = &l.inertial;
    check_origin(file, &format!("{element} <inertial>"), &inertial.origin)?;
    let m = inertial.mass.value;
    if !(0.0..=MAX_MASS_KG).contains(&m) {
        return Err(invalid(
            file,
            format!("{element} <inertial><mass>"),
            "value",
            &m.to_string(),
            format!("give the link's mass in kg, ≥ 0 and at most {MAX_MASS_KG}"),
        ));
    }
    if m == 0.0 {
        return Ok(()); // a massless frame: refused by the chain where it moves
    }
    let i = &inertial.inertia;
    let tensor = nalgebra::Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    let mut e: Vec<f64> = tensor.symmetric_eigenvalues().iter().copied().collect();
    e.sort_by(f64::total_cmp);
    let text = format!(
        "ixx {} ixy {} ixz {} iyy {} iyz {} izz {}",
        i.ixx, i.ixy, i.ixz, i.iyy, i.iyz, i.izz
    );
    let refuse = |fix: String| {
        Err(invalid(
            file,
            format!("{element} <inertial><inertia>"),
            "ixx…izz",
            &text,
            fix,
        ))
    };
    if e[0] <= 0.0 {
        return refuse(format!(
                "not positive definite (principal moments {:.3e}, {:.3e}, {:.3e} kg·m²): give a real body's tensor",
            e[0], e[1], e[2]
        ));
    }
    // Rounding of the eigen-solve: a few ulps of the trace.
    if e[2] > (e[0] + e[1]) + 1e-12 * (e[0] + e[1] + e[2]) {
        return refuse(format!(
                "its principal moments {:.4e}, {:.4e}, {:.4e} kg·m² break the triangle inequality (the largest exceeds the sum of the other two, which no body's can): give a real body's tensor",
            e[0], e[1], e[2]
        ));
    }
    let most = m * MAX_LENGTH_M * MAX_LENGTH_M;
    if e[2] > most {
        return refuse(format!(
                "a principal moment {:.3e} kg·m² is more than mass × ({MAX_LENGTH_M} m)² = {most:.3e}: give the tensor in kg·m² about the centre of mass",
            e[2]
        ));
    }
    Ok(())
}

fn check_joint(file: &str, j: &urdf_rs::Joint) -> Result<(), UrdfError> {
    let element = format!("joint `{}`", j.name);
    check_origin(file, &element, &j.origin)?;
    let l = &j.limit;
    if l.lower > l.upper {
        return Err(invalid(
            file,
            format!("{element} <limit>"),
            "lower, upper",
            &format!("{} > {}", l.lower, l.upper),
            "give lower ≤ upper, in radians".into(),
        ));
    }
    for (attr, v, fix) in [
        (
            "effort",
            l.effort,
            "give the actuator's torque limit in N·m, ≥ 0 (0 or no <limit>: no rating)",
        ),
        ("velocity", l.velocity, "give the joint's top speed, ≥ 0"),
    ] {
        if v < 0.0 {
            return Err(invalid(
                file,
                format!("{element} <limit>"),
                attr,
                &v.to_string(),
                fix.into(),
            ));
        }
    }
    if let Some(d) = &j.dynamics {
        for (attr, v) in [("damping", d.damping), ("friction", d.friction)] {
            if !(0.0..=MAX_FRICTION).contains(&v) {
                return Err(invalid(
                    file,
                    format!("{element} <dynamics>"),
                    attr,
                    &v.to_string(),
                    format!("give a friction ≥ 0 and at most {MAX_FRICTION} (N·m·s/rad for damping, N·m for friction)"),
                ));
            }
        }
    }
    Ok(())
}
