//! The controller the schedule calls at its seam: the one [`Controller`] for every arm —
//! on the paper's 2-DOF arm (or link 2 alone) on the plane's two axes (y, z), on the 3-DOF arm
//! (`[arm] kind = "dd3"`) and a URDF arm of 6 or 7 joints (`[arm] kind = "urdf"`) on the three
//! world axes. Relative coordinates inside the controller; the recording keeps the paper's
//! angles (q1, then the absolute θ2, θ3). Each answers as a [`ControlOut`].

use super::plant::Joints;
use crate::params::{PathPlane, RunConfig, SpatialLaw, MAX_JOINTS};
use controllers::controller::{ChainLaw, Controller, ControllerConfig, Measurements, TickOutput};
use controllers::sensor::EncoderSample;
use controllers::task_law::{TaskAxes, TaskReference};
use controllers::{ControllerError, JointEstimate, Path};
use nalgebra::{Vector2, Vector3};

/// What one tick gave the schedule and the recording: per joint in chain order, vectors in
/// world (x, y, z) (x = 0 on the planar arm).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlOut {
    /// Motor torques to hold until the next tick, after the controller's clamp.
    pub tau_cmd_nm: Joints<f64>,
    /// Whether the clamp cut the law's torque, per motor.
    pub clamped: Joints<bool>,
    /// The estimates in the paper's angles: q1 (when active), then the absolute θ2, θ3.
    pub estimate: Joints<JointEstimate>,
    /// The sensorless force on the tip.
    pub force_est_n: [f64; 3],
    /// X0 at this tick.
    pub x0_m: [f64; 3],
    /// The surface point recovered by (29)–(31) (planar arm only; NaN otherwise).
    pub surface_point_m: [f64; 3],
    /// With collision detection: the residual compared, per joint, N·m.
    pub residual_nm: Joints<f64>,
    /// With collision detection: the window's peak ratio max |r_i| / r_th,i.
    pub collision_ratio: f64,
    /// With collision detection: declared (latched).
    pub collision: bool,
}

impl Default for ControlOut {
    fn default() -> Self {
        Self {
            tau_cmd_nm: [0.0; MAX_JOINTS],
            clamped: [false; MAX_JOINTS],
            estimate: [JointEstimate::default(); MAX_JOINTS],
            force_est_n: [0.0; 3],
            x0_m: [0.0; 3],
            surface_point_m: [0.0; 3],
            residual_nm: [0.0; MAX_JOINTS],
            collision_ratio: 0.0,
            collision: false,
        }
    }
}

impl ControlOut {
    /// The chain controller's tick (relative estimates; on the paper's arm joint 3 the last)
    /// with the force and X0 already in the world.
    fn chain<const N: usize, const T: usize>(
        o: &TickOutput<N, T>,
        force_n: [f64; 3],
        x0_m: [f64; 3],
        paper: bool,
    ) -> Self {
        let mut out = Self::default();
        for i in 0..N {
            out.tau_cmd_nm[i] = o.tau_cmd_nm[i];
            out.clamped[i] = o.clamped[i];
            out.estimate[i] = o.estimate[i];
        }
        // θ3 = (θ3 − θ2) + θ2 on the paper's arm; a URDF arm's estimates stay its joints'.
        if paper && N >= 2 {
            out.estimate[N - 1] = o.estimate[N - 1] + o.estimate[N - 2];
        }
        out.force_est_n = force_n;
        out.x0_m = x0_m;
        out.surface_point_m = [f64::NAN; 3];
        out.residual_nm[..N].copy_from_slice(&o.residual_nm);
        out.collision_ratio = o.collision_ratio;
        out.collision = o.collision;
        out
    }
}

/// One of the controllers.
pub enum ArmControl {
    /// The chain controller on link 2 alone, y and z.
    Link2(Box<PlanarArm<1>>),
    /// The chain controller on the 2-DOF arm, y and z.
    Planar(Box<PlanarArm<2>>),
    /// The chain controller on the 3-DOF arm.
    Spatial(Box<SpatialArm<3>>),
    /// The chain controller on a 6-joint URDF arm (the UR5), x, y, z.
    Six(Box<SpatialArm<6>>),
    /// The chain controller on a 7-joint URDF arm (the Panda), x, y, z.
    Seven(Box<SpatialArm<7>>),
    /// No control (the 3-DOF arm's `controller.law = "none"`): every command 0.
    Passive,
}

/// The chain controller on the paper's planar arm (N = 1: link 2 alone, 2: links 2 and 3)
/// and its plan on (y, z).
pub struct PlanarArm<const N: usize> {
    /// The controller.
    controller: Controller<N, 2>,
    /// X0(t) (θ0(t) for a joint-space law).
    path: Path,
    /// Whether Ẍ0 is fed forward.
    feed_forward: bool,
    /// Under the Cartesian law: the target and the method the surface path is recovered with,
    /// (29)–(31).
    shape: Option<(
        controllers::CartesianTarget,
        controllers::shape::ShapeMethod,
    )>,
}

/// The chain controller on N joints and the world's x, y, z (the 3-DOF arm, a URDF arm) and
/// its plan.
pub struct SpatialArm<const N: usize> {
    /// The controller.
    controller: Controller<N, 3>,
    /// X0(t).
    plan: SpatialPlan,
    /// The paper's 3-DOF arm (its recorded angles the paper's absolute θ2, θ3), not a URDF's.
    paper: bool,
}

impl<const N: usize> SpatialArm<N> {
    /// The chain controller from `settings`, following `plan`.
    fn new(
        settings: ControllerConfig<3>,
        plan: SpatialPlan,
        paper: bool,
    ) -> Result<Box<Self>, ControllerError> {
        Ok(Box::new(Self {
            controller: Controller::new(settings)?,
            plan,
            paper,
        }))
    }

    /// One tick, answered as the schedule takes it.
    fn tick(
        &mut self,
        now_clock: u64,
        samples: &[EncoderSample],
        true_state: Option<&[JointEstimate]>,
        force_sensor_n: Option<[f64; 3]>,
    ) -> ControlOut {
        let mut rel = [JointEstimate::default(); N];
        let measured = measurements(samples, true_state, self.paper, &mut rel);
        let plan = &self.plan;
        let reference = |t_s: f64| plan.reference(t_s);
        let o = self
            .controller
            .tick_sensed(now_clock, measured, &reference, force_sensor_n);
        let x0 = o.reference.x0;
        ControlOut::chain(&o, o.force_est_n, [x0[0], x0[1], x0[2]], self.paper)
    }
}

/// X0 on the 3-DOF arm: a 2-D path in its plane.
struct SpatialPlan {
    /// X0's path in the plane's coordinates (a, b).
    path: Path,
    /// The plane.
    plane: PathPlane,
    /// Whether Ẍ0 is fed forward.
    feed_forward: bool,
    /// The identification law's: the path's first coordinate is the spring's θ0, not a point.
    joint_space: bool,
}

impl SpatialPlan {
    /// X0 and its rates on the world axes at `t_s` (the path as it is for the joint-space
    /// identification law).
    fn reference(&self, t_s: f64) -> TaskReference<3> {
        let r = self.path.at(t_s);
        if self.joint_space {
            return TaskReference {
                x0: Vector3::new(r.x0[0], r.x0[1], 0.0),
                xd0: Vector3::new(r.xd0[0], r.xd0[1], 0.0),
                xdd0: Vector3::zeros(),
            };
        }
        let p = &self.plane;
        let xdd0 = if self.feed_forward {
            p.vector(r.xdd0[0], r.xdd0[1])
        } else {
            [0.0; 3]
        };
        TaskReference {
            x0: Vector3::from(p.point(r.x0[0], r.x0[1])),
            xd0: Vector3::from(p.vector(r.xd0[0], r.xd0[1])),
            xdd0: Vector3::from(xdd0),
        }
    }
}

/// The paper's angles of the joints (q1 when active, then absolute θ2, θ3) as the chain's
/// relative ones: joint 3's is θ3 − θ2.
fn relative<const N: usize>(paper: &[JointEstimate]) -> [JointEstimate; N] {
    let mut rel = [JointEstimate::default(); N];
    for (r, p) in rel.iter_mut().zip(paper) {
        *r = *p;
    }
    if N >= 2 {
        rel[N - 1] = paper[N - 1] - paper[N - 2];
    }
    rel
}

/// What the chain controller measures: the encoder registers, or the plant's true state (the
/// paper's angles turned into the chain's relative ones in `rel` on the paper's arms; a URDF
/// arm's are relative already).
fn measurements<'a, const N: usize>(
    samples: &'a [EncoderSample],
    true_state: Option<&'a [JointEstimate]>,
    paper: bool,
    rel: &'a mut [JointEstimate; N],
) -> Measurements<'a> {
    match true_state {
        Some(states) if paper => {
            *rel = relative(states);
            Measurements::TrueState(&rel[..])
        }
        Some(states) => Measurements::TrueState(states),
        None => Measurements::Encoders(samples),
    }
}

impl ArmControl {
    /// The controller `cfg` asks for.
    pub fn new(cfg: &RunConfig) -> Result<Self, ControllerError> {
        let c = &cfg.controller;
        if let Some(s) = &cfg.spatial {
            let (law, joint_space) = match &s.law {
                SpatialLaw::None => return Ok(Self::Passive),
                SpatialLaw::Cartesian(t) => (ChainLaw::Cartesian(*t), false),
                SpatialLaw::Release(r) => (ChainLaw::Release(*r), true),
                SpatialLaw::Excite(e, _) => (ChainLaw::Fourier(*e), true),
                SpatialLaw::Motion(m) => (ChainLaw::Motion(m.clone()), true),
            };
            let chain = s.chain(&c.model);
            let joints = chain.dof();
            let mut settings =
                ControllerConfig::with_settings(&c.control, chain, TaskAxes::SPATIAL, law);
            settings.posture = s.posture.clone();
            settings.collision = cfg.collision.clone();
            let plan = SpatialPlan {
                path: c.path.clone(),
                plane: s.plane,
                feed_forward: c.feed_forward,
                joint_space,
            };
            let paper = cfg.plant.paper_arm();
            return match joints {
                3 => Ok(Self::Spatial(SpatialArm::new(settings, plan, paper)?)),
                6 => Ok(Self::Six(SpatialArm::new(settings, plan, paper)?)),
                7 => Ok(Self::Seven(SpatialArm::new(settings, plan, paper)?)),
                n => Err(ControllerError::Invalid {
                    field: "arm",
                    requirement: "3, 6 or 7 joints for the chain controller on x, y, z",
                    value: n as f64,
                }),
            };
        }
        let mut settings = ControllerConfig::planar(c);
        settings.collision = cfg.collision.clone();
        let shape = match c.law {
            controllers::Law::Cartesian(t) => Some((t, c.shape)),
            _ => None,
        };
        let (path, feed_forward) = (c.path.clone(), c.feed_forward);
        Ok(match settings.chain.dof() {
            1 => Self::Link2(Box::new(PlanarArm {
                controller: Controller::new(settings)?,
                path,
                feed_forward,
                shape,
            })),
            _ => Self::Planar(Box::new(PlanarArm {
                controller: Controller::new(settings)?,
                path,
                feed_forward,
                shape,
            })),
        })
    }

    /// Each motor's Coulomb friction in the controller's model now (learnt, if adapting), chain
    /// order.
    pub fn coulomb_nm(&self) -> Joints<f64> {
        let mut out = [0.0; MAX_JOINTS];
        let chain = match self {
            Self::Passive => return out,
            Self::Link2(g) => g.controller.chain(),
            Self::Planar(g) => g.controller.chain(),
            Self::Spatial(s) => s.controller.chain(),
            Self::Six(s) => s.controller.chain(),
            Self::Seven(s) => s.controller.chain(),
        };
        for (o, j) in out.iter_mut().zip(&chain.joints) {
            *o = j.coulomb_nm;
        }
        out
    }

    /// One tick at counter-clock value `now_clock`: from the encoder registers `samples`, or
    /// from the plant's true state (the paper's angles, chain order) when given; a force
    /// sensor's reading (Fx, Fy, Fz) as the law's F̂ when given (a labelled bound).
    pub fn tick(
        &mut self,
        now_clock: u64,
        samples: &[EncoderSample],
        true_state: Option<&[JointEstimate]>,
        force_sensor_n: Option<[f64; 3]>,
    ) -> ControlOut {
        match self {
            Self::Link2(g) => g.tick(now_clock, samples, true_state, force_sensor_n),
            Self::Planar(g) => g.tick(now_clock, samples, true_state, force_sensor_n),
            Self::Spatial(s) => s.tick(now_clock, samples, true_state, force_sensor_n),
            Self::Six(s) => s.tick(now_clock, samples, true_state, force_sensor_n),
            Self::Seven(s) => s.tick(now_clock, samples, true_state, force_sensor_n),
            Self::Passive => ControlOut::default(),
        }
    }
}

impl<const N: usize> PlanarArm<N> {
    /// One tick of the chain controller on the planar arm: the plan on (y, z), the surface
    /// path recovered by (29)–(31) under the Cartesian law.
    fn tick(
        &mut self,
        now_clock: u64,
        samples: &[EncoderSample],
        true_state: Option<&[JointEstimate]>,
        force_sensor_n: Option<[f64; 3]>,
    ) -> ControlOut {
        let PlanarArm {
            controller,
            path,
            feed_forward,
            shape,
        } = self;
        let plan = |t_s: f64| {
            let r = path.at(t_s);
            TaskReference {
                x0: r.x0,
                xd0: r.xd0,
                xdd0: if *feed_forward {
                    r.xdd0
                } else {
                    Vector2::zeros()
                },
            }
        };
        let mut rel = [JointEstimate::default(); N];
        let measured = measurements(samples, true_state, true, &mut rel);
        let sensor = force_sensor_n.map(|f| [f[1], f[2]]);
        let o = controller.tick_sensed(now_clock, measured, &plan, sensor);
        let r = o.reference;
        let f = o.force_est_n;
        let mut out = ControlOut::chain(&o, [0.0, f[0], f[1]], [0.0, r.x0[0], r.x0[1]], true);
        out.surface_point_m = match shape {
            Some((target, method)) => {
                let reference = controllers::Reference {
                    x0: r.x0,
                    xd0: r.xd0,
                    xdd0: r.xdd0,
                };
                let p = controllers::shape::recover(
                    *method,
                    target,
                    &reference,
                    Vector2::from(f),
                    Vector2::from(o.tip_velocity_m_s),
                    Vector2::from(o.tip_acceleration_m_s2),
                );
                [0.0, p[0], p[1]]
            }
            None => [0.0, f64::NAN, f64::NAN],
        };
        out
    }
}
