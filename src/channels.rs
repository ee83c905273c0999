//! The channel vocabulary: the one place that names every entity path a run records, plus the
//! in-memory columns ([`Trace`]) and 3D frames ([`SceneFrame`]) they are recorded into.
//!
//! Scalar channels are `SOURCE/THING/QUANTITY_UNIT` (`plant/joint2/q_rad`,
//! `estimate/external/force_n`). Joints carry the paper's numbers: 2 and 3 on the planar arm,
//! 1, 2 and 3 with axis 1 active. A vector channel is one entity with two components on the
//! planar arm, kept in a [`Trace`] as two columns `ENTITY:y` and `ENTITY:z` ([`Vec2`]), and three
//! on the 3-DOF arm (`ENTITY:x` first). The prefix says whose number it
//! is: `plant/` the simulator's ground truth, `sensor/` an encoder register, `estimate/` the
//! controller's estimate, `control/` what the controller commands or plans, `theory/` what a
//! closed-form model predicts, `analysis/` what is computed after the run from the plant's
//! channels. The recording, its blueprint, the CSV, the goldens and the tests
//! all take their names from here; `tests/interface.rs` spells the list out as the documented
//! contract, so a rename here fails there.

use crate::params::{RunConfig, MAX_JOINTS};

/// A per-joint scalar channel: its path for joints 1 to [`MAX_JOINTS`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PerJoint(pub [&'static str; MAX_JOINTS]);

impl PerJoint {
    /// The path for the planar arm's joint index `i` (0 = joint 2, 1 = joint 3).
    pub const fn at(&self, i: usize) -> &'static str {
        self.0[i + 1]
    }

    /// The path for the joint the paper numbers `number` (1 = axis 1).
    pub const fn joint(&self, number: usize) -> &'static str {
        self.0[number - 1]
    }
}

/// A vector channel: the entity and the trace's column names, (y, z) on the planar arm and
/// (x, y, z) on the 3-DOF arm.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Vec2 {
    /// The entity path.
    pub entity: &'static str,
    /// The x column's name (3-DOF arm only).
    pub x: &'static str,
    /// The y column's name.
    pub y: &'static str,
    /// The z column's name.
    pub z: &'static str,
}

impl Vec2 {
    /// The column of the planar axis `axis` (0 = y, 1 = z).
    pub const fn axis(&self, axis: usize) -> &'static str {
        if axis == 0 {
            self.y
        } else {
            self.z
        }
    }

    /// The column of the world axis `axis` (0 = x, 1 = y, 2 = z).
    pub const fn world_axis(&self, axis: usize) -> &'static str {
        match axis {
            0 => self.x,
            1 => self.y,
            _ => self.z,
        }
    }

    /// The columns a layout records: (y, z), or (x, y, z) on the 3-DOF arm.
    pub fn columns(&self, spatial: bool) -> Vec<&'static str> {
        let xyz = [self.x, self.y, self.z];
        xyz[usize::from(!spatial)..].to_vec()
    }
}

macro_rules! per_joint {
    ($name:ident, $source:literal, $leaf:literal) => {
        #[doc = concat!("`", $source, "/jointN/", $leaf, "`, N = 1…7.")]
        pub const $name: PerJoint = PerJoint([
            concat!($source, "/joint1/", $leaf),
            concat!($source, "/joint2/", $leaf),
            concat!($source, "/joint3/", $leaf),
            concat!($source, "/joint4/", $leaf),
            concat!($source, "/joint5/", $leaf),
            concat!($source, "/joint6/", $leaf),
            concat!($source, "/joint7/", $leaf),
        ]);
    };
}

macro_rules! vec2 {
    ($name:ident, $entity:literal) => {
        #[doc = concat!("`", $entity, "`, columns `:y` and `:z` (and `:x` on the 3-DOF arm).")]
        pub const $name: Vec2 = Vec2 {
            entity: $entity,
            x: concat!($entity, ":x"),
            y: concat!($entity, ":y"),
            z: concat!($entity, ":z"),
        };
    };
}

// Per joint: the plant's absolute angle, rate and last-step acceleration; the encoder count;
// the controller's estimates; the commanded and the applied torque; whether the actuators
// clipped it; whether the controller's own clamp (its model's torque limits) cut the law's
// torque down to the command.
per_joint!(Q_RAD, "plant", "q_rad");
per_joint!(QD_RAD_S, "plant", "qd_rad_s");
per_joint!(QDD_RAD_S2, "plant", "qdd_rad_s2");
per_joint!(COUNT, "sensor", "count");
per_joint!(EST_Q_RAD, "estimate", "q_rad");
per_joint!(EST_QD_RAD_S, "estimate", "qd_rad_s");
per_joint!(EST_QDD_RAD_S2, "estimate", "qdd_rad_s2");
per_joint!(TAU_CMD_NM, "control", "tau_cmd_nm");
per_joint!(TAU_APPLIED_NM, "plant", "tau_applied_nm");
per_joint!(SATURATED, "plant", "saturated");
per_joint!(CLAMPED, "control", "clamped");

/// The per-joint channels, in the order a run records them.
pub const PER_JOINT: [PerJoint; 11] = [
    Q_RAD,
    QD_RAD_S,
    QDD_RAD_S2,
    COUNT,
    EST_Q_RAD,
    EST_QD_RAD_S,
    EST_QDD_RAD_S2,
    TAU_CMD_NM,
    TAU_APPLIED_NM,
    SATURATED,
    CLAMPED,
];

// Collision detection (with `[controller.collision]`): the residual it compares per joint,
// the largest ratio |r_i| / r_th,i over its window, and whether a collision is declared (0/1).
per_joint!(RESIDUAL_NM, "estimate", "residual_nm");
/// `control/collision/ratio`: max_i |r_i| / r_th,i, its peak over the detector's window.
pub const COLLISION_RATIO: &str = "control/collision/ratio";
/// `control/collision/detected`: 1 once a collision is declared.
pub const COLLISION_DETECTED: &str = "control/collision/detected";

vec2!(TIP_POS_M, "plant/tip/pos_m");
vec2!(X0_M, "control/x0_m");
vec2!(FORCE_TRUE_N, "plant/external/force_n");
vec2!(FORCE_EST_N, "estimate/external/force_n");
vec2!(CONTACT_POINT_M, "plant/contact/point_m");
vec2!(SURFACE_PATH_M, "estimate/surface/path_m");

/// Total normal force of every contact on the arm (ground truth).
pub const CONTACT_NORMAL_N: &str = "plant/contact/normal_force_n";
/// The pendulum's angle from hanging, rad (ground truth).
pub const PENDULUM_ANGLE_RAD: &str = "plant/pendulum/angle_rad";
/// The pendulum's rate, rad/s (ground truth).
pub const PENDULUM_RATE_RAD_S: &str = "plant/pendulum/rate_rad_s";
/// The 1-DOF law's ideal response (28) beside `plant/joint2/q_rad`.
pub const THEORY_Q2_RAD: &str = "theory/joint2/q_rad";
vec2!(THEORY_TIP_POS_M, "theory/tip/pos_m");
/// The actuators' energy ∫Σ|τᵢθ̇ᵢ| dt so far: the model's prediction along the plan, and what
/// the plant's channels give (computed after the run).
pub const THEORY_ENERGY_J: &str = "theory/actuators/energy_j";
/// The actuators' energy the plant's channels give.
pub const MEASURED_ENERGY_J: &str = "analysis/actuators/energy_j";
/// Channels computed after the run, from the whole trace: a closed-form model's, and the
/// analysis of the plant's own channels.
pub const THEORY_PREFIX: &str = "theory/";
/// The prefix of the channels computed from the plant's own channels.
pub const ANALYSIS_PREFIX: &str = "analysis/";

/// The 3D scene's entities (under the run's prefix).
pub mod scene {
    /// The scene's root.
    pub const ROOT: &str = "world";
    /// The surface's box.
    pub const SURFACE: &str = "world/surface";
    /// The obstacle's half-cylinder.
    pub const OBSTACLE: &str = "world/obstacle";
    /// The links' axes.
    pub const LINKS: &str = "world/arm/links";
    /// The joints.
    pub const JOINTS: &str = "world/arm/joints";
    /// The tip.
    pub const TIP: &str = "world/arm/tip";
    /// The virtual equilibrium X0.
    pub const X0: &str = "world/x0";
    /// The pendulum's rod.
    pub const ROD: &str = "world/pendulum/rod";
    /// The pendulum's bob.
    pub const BOB: &str = "world/pendulum/bob";
    /// The true contact force, an arrow at the tip.
    pub const FORCE_TRUE: &str = "world/force/true";
    /// The estimated force, an arrow at the tip.
    pub const FORCE_ESTIMATED: &str = "world/force/estimated";
    /// The true tip's path.
    pub const PATH_TRUE_TIP: &str = "world/path/true_tip";
    /// The surface path recovered from the force estimate.
    pub const PATH_RECOVERED: &str = "world/path/recovered";
}

/// The recording's static description document.
pub const DESCRIPTION: &str = "description";

/// What a run records: its joints (numbered from `first_joint`), whether its vectors have an
/// x, whether it has a pendulum.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Layout {
    /// The paper's number of the first joint (2 on the planar arm, 1 with axis 1 active).
    pub first_joint: usize,
    /// The joints.
    pub joints: usize,
    /// Vectors in (x, y, z), not (y, z): the 3-DOF arm.
    pub spatial: bool,
    /// A pendulum's channels.
    pub pendulum: bool,
    /// Collision detection's channels (the residual per joint, the ratio, the flag).
    pub collision: bool,
}

impl Layout {
    /// The layout of a run of `cfg`.
    pub fn of(cfg: &RunConfig) -> Self {
        Self {
            first_joint: cfg.plant.first_joint(),
            joints: cfg.plant.joints(),
            spatial: cfg.spatial.is_some(),
            pendulum: cfg.env.pendulum.is_some(),
            collision: cfg.collision.is_some(),
        }
    }

    /// The path of per-joint channel `c` for the joint at chain index `i`.
    pub fn joint(&self, c: PerJoint, i: usize) -> &'static str {
        c.joint(self.first_joint + i)
    }
}

/// Every scalar column a run of a planar plant with `joints` joints (and a pendulum) records,
/// in the order of its rows.
pub fn recorded(joints: usize, pendulum: bool) -> Vec<String> {
    recorded_as(&Layout {
        first_joint: 2,
        joints,
        spatial: false,
        pendulum,
        collision: false,
    })
}

/// Every scalar column a run of layout `l` records, in the order of its rows.
pub fn recorded_as(l: &Layout) -> Vec<String> {
    let mut names = Vec::new();
    for c in PER_JOINT {
        for i in 0..l.joints {
            names.push(l.joint(c, i).to_string());
        }
    }
    let vector = |names: &mut Vec<String>, v: Vec2| {
        names.extend(v.columns(l.spatial).iter().map(|c| c.to_string()));
    };
    for v in [TIP_POS_M, X0_M, FORCE_TRUE_N, FORCE_EST_N] {
        vector(&mut names, v);
    }
    names.push(CONTACT_NORMAL_N.into());
    vector(&mut names, CONTACT_POINT_M);
    vector(&mut names, SURFACE_PATH_M);
    if l.pendulum {
        names.push(PENDULUM_ANGLE_RAD.into());
        names.push(PENDULUM_RATE_RAD_S.into());
    }
    if l.collision {
        for i in 0..l.joints {
            names.push(l.joint(RESIDUAL_NM, i).to_string());
        }
        names.push(COLLISION_RATIO.into());
        names.push(COLLISION_DETECTED.into());
    }
    names
}

/// Scalar channels at the record period, time in integer nanoseconds.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// The columns' names.
    pub names: Vec<String>,
    /// Each row's time, ns.
    pub time_ns: Vec<i64>,
    /// One column per name.
    pub data: Vec<Vec<f64>>,
}

impl Trace {
    /// Empty columns of these names.
    pub fn new(names: Vec<String>) -> Self {
        let data = vec![Vec::new(); names.len()];
        Self {
            names,
            time_ns: Vec::new(),
            data,
        }
    }

    /// Empty columns with room for `rows` rows each.
    pub fn with_capacity(names: Vec<String>, rows: usize) -> Self {
        let data = (0..names.len()).map(|_| Vec::with_capacity(rows)).collect();
        Self {
            names,
            time_ns: Vec::with_capacity(rows),
            data,
        }
    }

    /// Appends one row at `t_ns` (one value per column).
    pub fn push(&mut self, t_ns: u64, row: &[f64]) {
        self.time_ns.push(t_ns as i64);
        for (col, v) in self.data.iter_mut().zip(row) {
            col.push(*v);
        }
    }

    /// The column named `name`, if recorded.
    pub fn channel(&self, name: &str) -> Option<&[f64]> {
        self.names
            .iter()
            .position(|n| n == name)
            .map(|i| self.data[i].as_slice())
    }

    /// Both columns of a two-component channel, if recorded.
    pub fn vec2(&self, v: Vec2) -> Option<(&[f64], &[f64])> {
        Some((self.channel(v.y)?, self.channel(v.z)?))
    }

    /// Time of every row in seconds.
    pub fn time_s(&self) -> Vec<f64> {
        self.time_ns.iter().map(|&t| t as f64 * 1e-9).collect()
    }

    /// The rows' count.
    pub fn len(&self) -> usize {
        self.time_ns.len()
    }

    /// No rows.
    pub fn is_empty(&self) -> bool {
        self.time_ns.is_empty()
    }
}

/// One frame of the 3D scene, world (x, y, z).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct SceneFrame {
    /// The frame's time, ns.
    pub t_ns: u64,
    /// Each link's axis, joint to end.
    pub links: Vec<Segment>,
    /// X0, m.
    pub x0_m: [f64; 3],
    /// The tip, m.
    pub tip_m: [f64; 3],
    /// The true contact force, N.
    pub force_true_n: [f64; 3],
    /// The controller's force estimate, N.
    pub force_est_n: [f64; 3],
    /// Pendulum bob centre, when there is one.
    pub bob_m: Option<[f64; 3]>,
    /// The controller's reconstructed surface point (NaN out of contact).
    pub surface_point_m: [f64; 3],
}

/// A link's axis in the world, (x, y, z): from its joint to the next.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Segment {
    /// The joint, m.
    pub from_m: [f64; 3],
    /// The link's end, m.
    pub to_m: [f64; 3],
}
