//! `export` writes the plant's arm as URDF with the plant's own numbers in round-trip form (each
//! mass, centre of mass and centroidal inertia J0i − Mi li² read back exactly), and a dynamics
//! table of the model at seeded states. With `DDARM_XCHECK_DIR` set (`.ci/run` sets it), it
//! also leaves there a spatial chain with turned frames and full tensors, which the planar arm
//! cannot exercise, for `tests/xcheck/pinocchio_check.py` to compare with Pinocchio.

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
    let chain = SerialChain::from_arm(&cfg.plant.arm_model());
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
