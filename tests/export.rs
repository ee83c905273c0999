//! `export` writes the plant's arm as URDF with the plant's own numbers in round-trip form (each
//! mass, centre of mass and centroidal inertia J0i − Mi li² read back exactly), and a dynamics
//! table of the model at seeded states. With `DDARM_XCHECK_DIR` set (`.ci/run` sets it), it
//! also leaves there, for `tests/xcheck/`: a spatial chain with turned frames and full tensors,
//! which the planar arm cannot exercise, and the 3-DOF arm (URDF and table for Pinocchio), with
//! the Rapier multibody's passive releases of both for MuJoCo.

mod common;

use controllers::chain::{ChainJoint, SerialChain};
use ddarm::output::dynamics_table::dynamics_table;
use ddarm::output::urdf::to_urdf;
use ddarm::Knobs;
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

/// Every value of attribute `attr` in elements `<tag …>` of `xml`, in order.
fn attrs(xml: &str, tag: &str, attr: &str) -> Vec<f64> {
    xml.split(&format!("<{tag} "))
        .skip(1)
        .filter_map(|el| {
            let key = format!("{attr}=\"");
            let start = el.find(&key)? + key.len();
            let end = start + el[start..].find('"')?;
            el[start..end].parse().ok()
        })
        .collect()
}

#[test]
fn the_urdf_carries_the_plants_numbers_exactly() {
    let cfg = common::config("collision", &Knobs::default(), &[]);
    let chain = SerialChain::dd2(&cfg.plant.arm_model());
    let xml = to_urdf(&chain, "dd2", &cfg.plant.joint_range_rad, "test");
    let links = [cfg.plant.link2, cfg.plant.link3.expect("link 3")];
    assert_eq!(
        attrs(&xml, "mass", "value"),
        [links[0].mass_kg, links[1].mass_kg]
    );
    let centroidal: Vec<f64> = links
        .iter()
        .map(|l| l.inertia_kgm2 - l.mass_kg * l.com_m * l.com_m)
        .collect();
    assert_eq!(attrs(&xml, "inertia", "ixx"), centroidal);
    assert_eq!(
        attrs(&xml, "limit", "effort"),
        [links[0].torque_limit_nm, links[1].torque_limit_nm]
    );
    assert_eq!(
        attrs(&xml, "dynamics", "friction"),
        [links[0].coulomb_nm, links[1].coulomb_nm]
    );
    assert_eq!(xml.matches("type=\"revolute\"").count(), 2);
    let table = dynamics_table(&chain, &cfg.plant.joint_range_rad, 5, 1);
    assert_eq!(table.matches("\"mass_matrix\"").count(), 5);
    if let Some(dir) = std::env::var_os("DDARM_XCHECK_DIR") {
        let dir = std::path::PathBuf::from(dir);
        std::fs::create_dir_all(&dir).expect("xcheck dir");
        let spatial = spatial_chain();
        let range = [2.5; 3];
        std::fs::write(
            dir.join("spatial.urdf"),
            to_urdf(&spatial, "spatial", &range, "test"),
        )
        .expect("write");
        std::fs::write(
            dir.join("spatial.states.json"),
            dynamics_table(&spatial, &range, 100, 3),
        )
        .expect("write");
        write_dd3(&dir);
        // Turned frames, skew axes, full tensors: a hard swing, 2 s at 31.25 and 15.6 µs.
        common::write_swings(&dir, "spatial", &spatial, &[0.3, -0.4, 0.5], &[0.0; 3]);
    }
}

/// The 3-DOF arm: its URDF and dynamics table, and the Rapier plant's multibody released from
/// θ = (0.6, 1.2) rad with axis 1 turning at 0.5 rad/s (about the rate at which the tip crosses the old plane at 0.2 m/s) (Coulomb friction off: Rapier's and
/// MuJoCo's dry-friction constraints are solved differently), 5 s at 125 µs steps and at
/// 62.5 µs, sampled every millisecond. (At the 2-DOF plant's 250 µs the two first-order
/// integrators, each 1.4e-3 rad from the exact swing in opposite directions, are 2.85e-3 rad
/// apart on joint 1: docs/results.md.)
fn write_dd3(dir: &std::path::Path) {
    use controllers::{ArmModel, LinkParams};
    let mut dd3 = SerialChain::dd3(&ArmModel::paper(), &LinkParams::paper_link1(), 0.02);
    let range = [std::f64::consts::PI; 3];
    std::fs::write(
        dir.join("dd3.states.json"),
        dynamics_table(&dd3, &range, 100, 5),
    )
    .expect("write");
    for j in &mut dd3.joints {
        j.coulomb_nm = 0.0;
    }
    std::fs::write(dir.join("dd3.urdf"), to_urdf(&dd3, "dd3", &range, "test")).expect("write");
    let (q0, qd0) = ([0.0, 0.6, 0.6], [0.5, 0.0, 0.0]);
    for (step_s, every, name) in [
        (1.25e-4, 8, "dd3-swing16.csv"),
        (6.25e-5, 16, "dd3-swing32.csv"),
    ] {
        let swing = ddarm::sim::multibody::passive_release(&dd3, &q0, &qd0, step_s, 5.0, every)
            .expect("release");
        let mut csv = String::from("time_s,q1_rad,q2_rad,q3_rad,qd1_rad_s,qd2_rad_s,qd3_rad_s\n");
        for (t, q) in swing {
            let rates = if t == 0.0 { qd0 } else { [f64::NAN; 3] };
            csv.push_str(&format!(
                "{t},{},{},{},{},{},{}\n",
                q[0], q[1], q[2], rates[0], rates[1], rates[2]
            ));
        }
        std::fs::write(dir.join(name), csv).expect("write");
    }
}

/// Three joints: a vertical first axis, then two on turned frames with offsets, links with
/// off-diagonal inertia tensors and off-axis centres of mass.
fn spatial_chain() -> SerialChain {
    let joint = |name: &str, origin: [f64; 3], rpy: [f64; 3], axis: [f64; 3], m: f64| {
        let r = Rotation3::from_euler_angles(0.3, -0.2, 0.5);
        let d = Matrix3::from_diagonal(&Vector3::new(0.02 * m, 0.03 * m, 0.04 * m));
        ChainJoint {
            name: name.into(),
            origin_m: Vector3::from(origin),
            rotation: Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2]),
            axis: Unit::new_normalize(Vector3::from(axis)),
            mass_kg: m,
            com_m: Vector3::new(0.01, -0.02, 0.1),
            inertia_com_kgm2: r.matrix() * d * r.matrix().transpose(),
            viscous_nms_rad: 0.01,
            coulomb_nm: 0.1,
            torque_limit_nm: 40.0,
            armature_kgm2: 0.0,
        }
    };
    SerialChain {
        joints: vec![
            joint(
                "joint1",
                [0.0, 0.0, 0.1],
                [0.0, 0.0, 0.0],
                [0.0, 0.0, 1.0],
                1.09,
            ),
            joint(
                "joint2",
                [0.05, 0.0, 0.2],
                [0.4, -0.3, 0.2],
                [1.0, 0.0, 0.0],
                4.321,
            ),
            joint(
                "joint3",
                [0.0, 0.03, -0.32],
                [-0.2, 0.1, 0.7],
                [0.6, 0.8, 0.0],
                0.473,
            ),
        ],
        tip_m: Vector3::new(0.02, 0.0, -0.125),
        gravity_m_s2: Vector3::new(0.0, 0.0, -9.81),
        coulomb_band_rad_s: 0.0,
    }
}
