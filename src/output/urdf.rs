//! A [`SerialChain`] as URDF (`ddarm export --urdf`), so that any tool of the field — Pinocchio,
//! MuJoCo, Drake, ROS — loads the same arm: a `base` link, then per joint a `revolute` joint
//! (origin, axis, `limit` with the range and the torque limit, `dynamics damping/friction`) and
//! its link's `inertial` (centre of mass and the tensor about it, in the link's frame), and a
//! fixed `tip` frame. Numbers are written in Rust's shortest round-trip form, so a reader gets
//! the same f64s back. No geometry: the arm is its inertials (a tool that wants shapes adds
//! them).

use controllers::chain::SerialChain;
use nalgebra::{Matrix3, Vector3};
use std::fmt::Write;

/// A joint rate the URDF must state (`limit velocity` is required) though the arm has no
/// stated limit: the paper gives none for its direct drives.
pub const VELOCITY_LIMIT_RAD_S: f64 = 100.0;

/// The chain as a URDF document named `robot`; `range_rad[i]` bounds joint i to ±range, and
/// `comment` heads the file (where it came from).
pub fn to_urdf(chain: &SerialChain, robot: &str, range_rad: &[f64], comment: &str) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "<?xml version=\"1.0\"?>");
    // XML forbids "--" inside a comment.
    let _ = writeln!(s, "<!-- {} -->", comment.replace("--", "—"));
    let _ = writeln!(s, "<robot name=\"{robot}\">");
    let _ = writeln!(s, "  <link name=\"base\"/>");
    let mut parent = "base".to_string();
    for (i, j) in chain.joints.iter().enumerate() {
        let link = format!("link_{}", j.name.trim_start_matches("joint"));
        let (r, p, y) = j.rotation.euler_angles();
        let (r, p, y) = (num(r), num(p), num(y));
        let range = range_rad.get(i).copied().unwrap_or(std::f64::consts::PI);
        let _ = writeln!(s, "  <joint name=\"{}\" type=\"revolute\">", j.name);
        let _ = writeln!(s, "    <parent link=\"{parent}\"/>");
        let _ = writeln!(s, "    <child link=\"{link}\"/>");
        let _ = writeln!(
            s,
            "    <origin xyz=\"{}\" rpy=\"{r} {p} {y}\"/>",
            xyz(&j.origin_m)
        );
        let _ = writeln!(s, "    <axis xyz=\"{}\"/>", xyz(&j.axis));
        let _ = writeln!(
            s,
            "    <limit lower=\"{}\" upper=\"{range}\" effort=\"{}\" velocity=\"{VELOCITY_LIMIT_RAD_S}\"/>",
            -range, j.torque_limit_nm
        );
        let _ = writeln!(
            s,
            "    <dynamics damping=\"{}\" friction=\"{}\"/>",
            j.viscous_nms_rad, j.coulomb_nm
        );
        let _ = writeln!(s, "  </joint>");
        let _ = writeln!(s, "  <link name=\"{link}\">");
        let _ = writeln!(s, "    <inertial>");
        let _ = writeln!(s, "      <origin xyz=\"{}\" rpy=\"0 0 0\"/>", xyz(&j.com_m));
        let _ = writeln!(s, "      <mass value=\"{}\"/>", j.mass_kg);
        let _ = writeln!(s, "      {}", inertia(&j.inertia_com_kgm2));
        let _ = writeln!(s, "    </inertial>");
        let _ = writeln!(s, "  </link>");
        parent = link;
    }
    let _ = writeln!(s, "  <joint name=\"tip_joint\" type=\"fixed\">");
    let _ = writeln!(s, "    <parent link=\"{parent}\"/>");
    let _ = writeln!(s, "    <child link=\"tip\"/>");
    let _ = writeln!(
        s,
        "    <origin xyz=\"{}\" rpy=\"0 0 0\"/>",
        xyz(&chain.tip_m)
    );
    let _ = writeln!(s, "  </joint>");
    let _ = writeln!(s, "  <link name=\"tip\"/>");
    let _ = writeln!(s, "</robot>");
    s
}

/// `x` in its shortest round-trip form, −0 written as 0.
fn num(x: f64) -> f64 {
    if x == 0.0 {
        0.0
    } else {
        x
    }
}

fn xyz(v: &Vector3<f64>) -> String {
    format!("{} {} {}", num(v.x), num(v.y), num(v.z))
}

fn inertia(m: &Matrix3<f64>) -> String {
    format!(
        "<inertia ixx=\"{}\" ixy=\"{}\" ixz=\"{}\" iyy=\"{}\" iyz=\"{}\" izz=\"{}\"/>",
        m[(0, 0)],
        m[(0, 1)],
        m[(0, 2)],
        m[(1, 1)],
        m[(1, 2)],
        m[(2, 2)]
    )
}
