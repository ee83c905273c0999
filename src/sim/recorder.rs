//! The in-memory recording of a run: one scalar row every `record_ns` (in
//! [`channels::recorded`] order) and one 3D scene frame every `scene_ns`. What goes to the
//! `.rrd` file or a viewer is written from these by `output`.

use super::control::ControlOut;
use super::encoder::Encoder;
use super::plant::{Joints, Plant, PlantState};
use crate::channels::{self, Layout, SceneFrame, Trace};
use bevy_ecs::prelude::*;

#[derive(Resource)]
pub struct Recorder {
    pub trace: Trace,
    pub scene: Vec<SceneFrame>,
    pub layout: Layout,
    row: Vec<f64>,
}

impl Recorder {
    /// Room for every row and frame of a run of `duration_ns` up front (the columns never
    /// reallocate).
    pub fn new(layout: Layout, duration_ns: u64, record_ns: u64, scene_ns: u64) -> Self {
        let names = channels::recorded_as(&layout);
        let rows = (duration_ns / record_ns + 1) as usize;
        let frames = (duration_ns / scene_ns + 1) as usize;
        Self {
            row: Vec::with_capacity(names.len()),
            trace: Trace::with_capacity(names, rows),
            scene: Vec::with_capacity(frames),
            layout,
        }
    }
}

/// Contact force averaged over the physics steps since the last record: the impulse over the
/// record period divided by its length. A rigid contact's per-step impulse alternates from step
/// to step; its mean over the interval is the force the interval saw.
#[derive(Resource, Default)]
pub struct ContactMean {
    steps: u32,
    force: [f64; 3],
    normal: f64,
    weighted_point: [f64; 3],
}

impl ContactMean {
    pub fn add(&mut self, s: &PlantState) {
        self.steps += 1;
        for i in 0..3 {
            self.force[i] += s.contact_force_n[i];
        }
        self.normal += s.contact_normal_n;
        if s.contact_normal_n > 0.0 {
            for i in 0..3 {
                self.weighted_point[i] += s.contact_normal_n * s.contact_point_m[i];
            }
        }
    }

    /// (force, normal force, point) averaged since the last call; resets.
    fn take(&mut self) -> ([f64; 3], f64, [f64; 3]) {
        let n = f64::from(self.steps.max(1));
        let point = if self.normal > 0.0 {
            self.weighted_point.map(|p| p / self.normal)
        } else {
            [f64::NAN; 3]
        };
        let out = (self.force.map(|f| f / n), self.normal / n, point);
        *self = Self::default();
        out
    }
}

/// What one row records of the controller and of the actuators at `t_ns`.
pub struct RowInputs<'a> {
    pub plant: &'a Plant,
    pub encoders: &'a [Encoder],
    pub tick: &'a ControlOut,
    /// The torque held from `t_ns` on, as commanded and as the actuators deliver it.
    pub tau_cmd_nm: Joints<f64>,
    pub tau_applied_nm: Joints<f64>,
    /// Whether the actuators clipped it.
    pub clipped: Joints<bool>,
    /// Sum of the world's known loads at `t_ns`.
    pub external_n: [f64; 2],
}

impl Recorder {
    /// One scalar row at `t_ns`, in [`channels::recorded`] order.
    pub fn record_row(&mut self, t_ns: u64, r: &RowInputs<'_>, contact: &mut ContactMean) {
        let s = r.plant.state();
        let (o, enc, ext) = (r.tick, r.encoders, r.external_n);
        let (cmd, applied, clipped) = (r.tau_cmd_nm, r.tau_applied_nm, r.clipped);
        let n = self.layout.joints;
        // The vectors' (y, z), or (x, y, z) on the 3-DOF arm.
        let from = usize::from(!self.layout.spatial);
        let mut row = std::mem::take(&mut self.row);
        row.clear();
        let per_joint: [&dyn Fn(usize) -> f64; 11] = [
            &|i| s.q_abs_rad[i],
            &|i| s.qd_abs_rad_s[i],
            &|i| s.qdd_abs_rad_s2[i],
            &|i| enc[i].sample().count as f64,
            &|i| o.estimate[i].q_rad,
            &|i| o.estimate[i].qd_rad_s,
            &|i| o.estimate[i].qdd_rad_s2,
            &|i| cmd[i],
            &|i| applied[i],
            &|i| f64::from(u8::from(clipped[i])),
            &|i| f64::from(u8::from(o.clamped[i])),
        ];
        for f in per_joint {
            for i in 0..n {
                row.push(f(i));
            }
        }
        row.extend_from_slice(&s.tip_m[from..]);
        row.extend_from_slice(&o.x0_m[from..]);
        let (contact_f, contact_n, contact_p) = contact.take();
        let total = [contact_f[0], ext[0] + contact_f[1], ext[1] + contact_f[2]];
        row.extend_from_slice(&total[from..]);
        row.extend_from_slice(&o.force_est_n[from..]);
        row.push(contact_n);
        row.extend_from_slice(&contact_p[from..]);
        row.extend_from_slice(&o.surface_point_m[from..]);
        if self.layout.pendulum {
            row.push(s.pendulum_angle_rad);
            row.push(s.pendulum_rate_rad_s);
        }
        if self.layout.collision {
            row.extend_from_slice(&o.residual_nm[..n]);
            row.push(o.collision_ratio);
            row.push(f64::from(u8::from(o.collision)));
        }
        self.trace.push(t_ns, &row);
        self.row = row;
    }

    /// One scene frame at `t_ns`.
    pub fn record_scene(&mut self, t_ns: u64, plant: &Plant, o: &ControlOut, ext: [f64; 2]) {
        let s = plant.state();
        let c = s.contact_force_n;
        self.scene.push(SceneFrame {
            t_ns,
            links: plant.link_segments(),
            x0_m: o.x0_m,
            tip_m: s.tip_m,
            force_true_n: [c[0], ext[0] + c[1], ext[1] + c[2]],
            force_est_n: o.force_est_n,
            bob_m: plant.bob_m(),
            surface_point_m: o.surface_point_m,
        });
    }
}
