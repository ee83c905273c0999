//! URDF in (issue 28): a robot description read by `urdf-rs` as the serial chain
//! (`controllers::chain::SerialChain`) that both the Rapier plant and the controller's model are
//! built from.
//!
//! The chain runs from `base_link` (its frame is the world's) to `tip_link` (its origin is the
//! chain's tip). On that path:
//!
//! - `revolute` and `continuous` joints are the chain's joints: the joint frame is the URDF's
//!   (origin and rpy in the parent link's frame, the axis in the joint frame), so q = 0 is the
//!   URDF's zero;
//! - `fixed` joints are merged: their transforms compose into the next joint's origin, and their
//!   links' inertials join the moving link they are fixed to;
//! - any other joint type on the path is refused, naming it.
//!
//! Off the path, a link hanging from a path link — through fixed joints, or through joints the
//! world does not actuate (the Panda's two prismatic fingers) — is **locked** at the joint's zero
//! and merged into the path link it hangs from, its inertial included: what Pinocchio's reduced
//! model with those joints locked at 0 holds.
//!
//! Per joint, `dynamics damping` is the viscous friction and `dynamics friction` the Coulomb
//! friction; `limit effort` is the torque limit. Every moving link must carry an inertial with a
//! positive mass and a positive-definite tensor (a link with none is refused: older Panda
//! descriptions had none); a link that adds nothing to a moving one (no inertial) is allowed only
//! off the dynamics (the base, massless frames).

use controllers::chain::{ChainJoint, SerialChain};
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, Unit, UnitQuaternion, Vector3};
use std::collections::HashMap;
use std::path::Path;

/// Why a URDF could not become a chain: each names the file and the element.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum UrdfError {
    /// The file could not be read or parsed.
    #[error("{file}: cannot read the URDF: {message}")]
    Read {
        /// The file.
        file: String,
        /// The parser's message.
        message: String,
    },
    /// A link the world names is not in the file.
    #[error("{file}: no link `{link}` (the file has: {known})")]
    NoLink {
        /// The file.
        file: String,
        /// The name asked for.
        link: String,
        /// The links it has.
        known: String,
    },
    /// A link is the child of two joints: not a tree.
    #[error("{file}: link `{link}` is the child of joints `{first}` and `{second}`: a URDF is a tree, this is a loop")]
    Loop {
        /// The file.
        file: String,
        /// The link.
        link: String,
        /// One joint.
        first: String,
        /// The other.
        second: String,
    },
    /// No chain of joints leads from the base to the tip.
    #[error("{file}: no chain of joints leads from `{base}` down to `{tip}`: give a base_link that is an ancestor of the tip_link")]
    NoPath {
        /// The file.
        file: String,
        /// The base asked for.
        base: String,
        /// The tip asked for.
        tip: String,
    },
    /// A joint type the chain does not take, on the path.
    #[error("{file}: joint `{joint}` between the base and the tip is `{kind}`: the chain takes revolute, continuous and fixed joints there")]
    JointType {
        /// The file.
        file: String,
        /// The joint.
        joint: String,
        /// Its type.
        kind: String,
    },
    /// A moving link with no mass.
    #[error("{file}: link `{link}` moves with joint `{joint}` but has no <inertial> (or a mass ≤ 0): the dynamics need every moving link's mass and inertia; give it one")]
    NoInertial {
        /// The file.
        file: String,
        /// The link.
        link: String,
        /// Its joint.
        joint: String,
    },
    /// An inertia tensor that is not positive definite.
    #[error("{file}: link `{link}`: its <inertia> is not positive definite (eigenvalues {eigenvalues}): give ixx…izz of a real body")]
    Inertia {
        /// The file.
        file: String,
        /// The link.
        link: String,
        /// The tensor's eigenvalues, as text.
        eigenvalues: String,
    },
    /// A number out of its range, or not a number at all.
    #[error("{file}: {element}: {attribute} = \"{value}\": {fix}")]
    Value {
        /// The file.
        file: String,
        /// The link or joint and the element inside it.
        element: String,
        /// The attribute.
        attribute: String,
        /// What it held.
        value: String,
        /// What to give instead.
        fix: String,
    },
    /// A link or joint name given twice.
    #[error("{file}: two {kind}s are named `{name}`: each {kind} needs its own name")]
    Duplicate {
        /// The file.
        file: String,
        /// `link` or `joint`.
        kind: &'static str,
        /// The name.
        name: String,
    },
    /// A joint whose parent or child is not a link of the file.
    #[error("{file}: joint `{joint}`: its {role} link `{link}` is not a link of the file: name one of its <link>s")]
    UnknownLink {
        /// The file.
        file: String,
        /// The joint.
        joint: String,
        /// `parent` or `child`.
        role: &'static str,
        /// The name it gives.
        link: String,
    },
    /// Joints that lead back to where they start.
    #[error("{file}: the joints make a cycle through links {links}: a URDF is a tree")]
    Cycle {
        /// The file.
        file: String,
        /// The links of the cycle, in order.
        links: String,
    },
    /// A mimic joint between the base and the tip.
    #[error("{file}: joint `{joint}` between the base and the tip mimics `{of}`: the chain's joints are independent (a coupled joint is not modelled); lock it off the path or remove the <mimic>")]
    Mimic {
        /// The file.
        file: String,
        /// The joint.
        joint: String,
        /// The joint it follows.
        of: String,
    },
    /// A joint's axis of zero length.
    #[error(
        "{file}: joint `{joint}` has an axis of zero length: give <axis xyz=\"…\"/> a direction"
    )]
    Axis {
        /// The file.
        file: String,
        /// The joint.
        joint: String,
    },
}

/// The chain from `base_link` to `tip_link` of the URDF at `path`, with gravity `gravity_m_s2`
/// along −z of the base.
pub fn read_chain(
    path: &Path,
    base_link: &str,
    tip_link: &str,
    gravity_m_s2: f64,
) -> Result<SerialChain, UrdfError> {
    let file = path.display().to_string();
    let robot = read_robot(path)?;
    chain_of(&file, &robot, base_link, tip_link, gravity_m_s2)
}

/// The robot of the URDF at `path`, every number and name checked ([`super::urdf_check`]).
pub fn read_robot(path: &Path) -> Result<urdf_rs::Robot, UrdfError> {
    let file = path.display().to_string();
    let text = std::fs::read_to_string(path).map_err(|e| UrdfError::Read {
        file: file.clone(),
        message: e.to_string(),
    })?;
    robot_of(&file, &text)
}

/// The robot of URDF text `text` (read from `file`), every number and name checked.
pub fn robot_of(file: &str, text: &str) -> Result<urdf_rs::Robot, UrdfError> {
    super::urdf_check::scan(file, text)?;
    let robot = urdf_rs::read_from_string(text).map_err(|e| UrdfError::Read {
        file: file.into(),
        message: e.to_string(),
    })?;
    super::urdf_check::check(file, &robot)?;
    Ok(robot)
}

/// [`read_chain`] and each chain joint's range (lower, upper) from its `<limit>`: unbounded
/// (±∞) for a continuous joint, or a revolute one whose limit gives no interval.
pub fn read_arm(
    path: &Path,
    base_link: &str,
    tip_link: &str,
    gravity_m_s2: f64,
) -> Result<(SerialChain, Vec<[f64; 2]>), UrdfError> {
    let file = path.display().to_string();
    let robot = read_robot(path)?;
    let chain = chain_of(&file, &robot, base_link, tip_link, gravity_m_s2)?;
    let ranges = chain
        .joints
        .iter()
        .map(|cj| {
            let unbounded = [f64::NEG_INFINITY, f64::INFINITY];
            robot
                .joints
                .iter()
                .find(|j| j.name == cj.name)
                .filter(|j| matches!(j.joint_type, urdf_rs::JointType::Revolute))
                .map(|j| [j.limit.lower, j.limit.upper])
                .filter(|[lo, hi]| lo < hi)
                .unwrap_or(unbounded)
        })
        .collect();
    Ok((chain, ranges))
}

/// A rigid body's mass, centre of mass and inertia about it, in one frame.
#[derive(Clone, Copy, Debug)]
struct Body {
    mass_kg: f64,
    com_m: Vector3<f64>,
    inertia_kgm2: Matrix3<f64>,
}

impl Body {
    const EMPTY: Body = Body {
        mass_kg: 0.0,
        com_m: Vector3::new(0.0, 0.0, 0.0),
        inertia_kgm2: Matrix3::new(0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    };

    /// This body and `other` as one (both in the same frame): the masses add, the centre of
    /// mass is the weighted mean, each inertia shifts to it by the parallel-axis theorem.
    fn plus(&self, other: &Body) -> Body {
        let m = self.mass_kg + other.mass_kg;
        if m <= 0.0 {
            return Body::EMPTY;
        }
        let c = (self.com_m * self.mass_kg + other.com_m * other.mass_kg) / m;
        let shift = |b: &Body| {
            let d = b.com_m - c;
            b.inertia_kgm2 + (Matrix3::identity() * d.dot(&d) - d * d.transpose()) * b.mass_kg
        };
        Body {
            mass_kg: m,
            com_m: c,
            inertia_kgm2: shift(self) + shift(other),
        }
    }

    /// This body seen from a frame in which its own frame is at `t`.
    fn moved(&self, t: &Isometry3<f64>) -> Body {
        let r = t.rotation.to_rotation_matrix();
        Body {
            mass_kg: self.mass_kg,
            com_m: (t * nalgebra::Point3::from(self.com_m)).coords,
            inertia_kgm2: r.matrix() * self.inertia_kgm2 * r.matrix().transpose(),
        }
    }
}

fn isometry(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let [x, y, z] = p.xyz.0;
    let [r, pi, ya] = p.rpy.0;
    Isometry3::from_parts(
        Translation3::new(x, y, z),
        UnitQuaternion::from_euler_angles(r, pi, ya),
    )
}

/// A link's own inertial in its frame (checked where it matters, by the caller).
fn inertial(l: &urdf_rs::Link) -> Body {
    let i = &l.inertial.inertia;
    let tensor = Matrix3::new(
        i.ixx, i.ixy, i.ixz, i.ixy, i.iyy, i.iyz, i.ixz, i.iyz, i.izz,
    );
    let body = Body {
        mass_kg: l.inertial.mass.value,
        com_m: Vector3::zeros(),
        inertia_kgm2: tensor,
    };
    body.moved(&isometry(&l.inertial.origin))
}

/// The chain of `robot` (read from `file`) from `base` to `tip`.
pub fn chain_of(
    file: &str,
    robot: &urdf_rs::Robot,
    base: &str,
    tip: &str,
    gravity_m_s2: f64,
) -> Result<SerialChain, UrdfError> {
    let links: HashMap<&str, &urdf_rs::Link> =
        robot.links.iter().map(|l| (l.name.as_str(), l)).collect();
    for name in [base, tip] {
        if !links.contains_key(name) {
            let mut known: Vec<&str> = links.keys().copied().collect();
            known.sort_unstable();
            return Err(UrdfError::NoLink {
                file: file.into(),
                link: name.into(),
                known: known.join(", "),
            });
        }
    }
    let path = path_between(file, robot, base, tip)?;
    let on_path: std::collections::HashSet<&str> = path
        .iter()
        .map(|j| j.child.link.as_str())
        .chain(std::iter::once(base))
        .collect();
    // Everything rigidly hanging off a path link (off the path), in that link's frame, locked at
    // its joints' zero.
    let hanging = |link: &str| -> Body {
        let mut total = Body::EMPTY;
        let mut stack = vec![(link.to_string(), Isometry3::identity())];
        while let Some((name, t)) = stack.pop() {
            for j in robot.joints.iter().filter(|j| j.parent.link == name) {
                let child = j.child.link.as_str();
                if on_path.contains(child) {
                    continue;
                }
                let tc = t * isometry(&j.origin);
                if let Some(l) = links.get(child) {
                    total = total.plus(&inertial(l).moved(&tc));
                }
                stack.push((child.to_string(), tc));
            }
        }
        total
    };
    let link_body = |name: &str| -> Body {
        let own = links.get(name).map_or(Body::EMPTY, |l| inertial(l));
        own.plus(&hanging(name))
    };
    let mut joints: Vec<ChainJoint> = Vec::new();
    // The transform from the last moving joint's frame (or the base) to the current link frame.
    let mut since = Isometry3::identity();
    // What the base and its fixed links weigh does not move: dropped.
    for j in &path {
        let child = j.child.link.as_str();
        match j.joint_type {
            urdf_rs::JointType::Fixed => {
                let t = since * isometry(&j.origin);
                if let Some(last) = joints.last_mut() {
                    let b = link_body(child).moved(&t);
                    let mine = Body {
                        mass_kg: last.mass_kg,
                        com_m: last.com_m,
                        inertia_kgm2: last.inertia_com_kgm2,
                    }
                    .plus(&b);
                    (last.mass_kg, last.com_m, last.inertia_com_kgm2) =
                        (mine.mass_kg, mine.com_m, mine.inertia_kgm2);
                }
                since = t;
            }
            urdf_rs::JointType::Revolute | urdf_rs::JointType::Continuous => {
                if let Some(m) = &j.mimic {
                    return Err(UrdfError::Mimic {
                        file: file.into(),
                        joint: j.name.clone(),
                        of: m.joint.clone(),
                    });
                }
                let t = since * isometry(&j.origin);
                joints.push(moving_joint(file, j, &t, link_body(child))?);
                since = Isometry3::identity();
            }
            ref other => {
                return Err(UrdfError::JointType {
                    file: file.into(),
                    joint: j.name.clone(),
                    kind: format!("{other:?}").to_lowercase(),
                })
            }
        }
    }
    Ok(SerialChain {
        joints,
        tip_m: since.translation.vector,
        gravity_m_s2: Vector3::new(0.0, 0.0, -gravity_m_s2),
        coulomb_band_rad_s: 0.0,
    })
}

/// The joints from `base` down to `tip`, base first; a link with two parent joints is a loop.
fn path_between<'r>(
    file: &str,
    robot: &'r urdf_rs::Robot,
    base: &str,
    tip: &str,
) -> Result<Vec<&'r urdf_rs::Joint>, UrdfError> {
    // Each link's parent joint; a second one is a loop.
    let mut parent_of: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
    for j in &robot.joints {
        if let Some(first) = parent_of.insert(j.child.link.as_str(), j) {
            return Err(UrdfError::Loop {
                file: file.into(),
                link: j.child.link.clone(),
                first: first.name.clone(),
                second: j.name.clone(),
            });
        }
    }
    // The path, tip up to base, then reversed.
    let mut path = Vec::new();
    let mut at = tip;
    while at != base {
        let Some(j) = parent_of.get(at) else {
            return Err(UrdfError::NoPath {
                file: file.into(),
                base: base.into(),
                tip: tip.into(),
            });
        };
        if path.len() > robot.joints.len() {
            return Err(UrdfError::NoPath {
                file: file.into(),
                base: base.into(),
                tip: tip.into(),
            });
        }
        path.push(*j);
        at = j.parent.link.as_str();
    }
    path.reverse();
    Ok(path)
}

/// Revolute joint `j`, its frame at `t` in the previous moving link's frame, turning `body`
/// (its link with what is fixed or locked to it, in the joint frame).
fn moving_joint(
    file: &str,
    j: &urdf_rs::Joint,
    t: &Isometry3<f64>,
    body: Body,
) -> Result<ChainJoint, UrdfError> {
    let child = j.child.link.as_str();
    let axis = Vector3::from(j.axis.xyz.0);
    let axis = Unit::try_new(axis, 1e-12).ok_or_else(|| UrdfError::Axis {
        file: file.into(),
        joint: j.name.clone(),
    })?;
    if body.mass_kg <= 0.0 {
        return Err(UrdfError::NoInertial {
            file: file.into(),
            link: child.into(),
            joint: j.name.clone(),
        });
    }
    check_tensor(file, child, &body.inertia_kgm2)?;
    let (damping, friction) = j
        .dynamics
        .as_ref()
        .map_or((0.0, 0.0), |d| (d.damping, d.friction));
    let effort = if j.limit.effort.is_finite() && j.limit.effort > 0.0 {
        j.limit.effort
    } else {
        f64::INFINITY
    };
    Ok(ChainJoint {
        name: j.name.clone(),
        origin_m: t.translation.vector,
        rotation: Rotation3::from(t.rotation),
        axis,
        mass_kg: body.mass_kg,
        com_m: body.com_m,
        inertia_com_kgm2: body.inertia_kgm2,
        viscous_nms_rad: damping,
        coulomb_nm: friction,
        torque_limit_nm: effort,
        armature_kgm2: 0.0,
    })
}

/// A tensor's eigenvalues all > 0 (a body's; the triangle inequality is left to physics).
fn check_tensor(file: &str, link: &str, i: &Matrix3<f64>) -> Result<(), UrdfError> {
    let e = i.symmetric_eigenvalues();
    if e.iter().all(|&v| v > 0.0 && v.is_finite()) {
        Ok(())
    } else {
        Err(UrdfError::Inertia {
            file: file.into(),
            link: link.into(),
            eigenvalues: format!("{:.3e}, {:.3e}, {:.3e}", e[0], e[1], e[2]),
        })
    }
}
