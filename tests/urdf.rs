//! A URDF becomes the serial chain the plant and the controller's model are built from
//! (`input::urdf`): the Panda's seven joints from `panda_link0` to `panda_hand_tcp` and the UR5's
//! six from `base_link` to `tool0`, every moving link's mass kept (fixed links merged, the Panda's
//! fingers locked at 0 and merged into its hand), and a bad URDF refused with the element named.
//! With `DDARM_XCHECK_DIR` set (`.ci/run`), the model's dynamics at 100 seeded states are written
//! for `tests/xcheck/pinocchio_check.py` to compare with Pinocchio on the same files; and their
//! base parameters reproduce their torques.

mod common;

use ddarm::input::urdf::{chain_of, read_chain, UrdfError};
use ddarm::output::dynamics_table::dynamics_table;
use std::path::PathBuf;

fn arm(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(rel)
}

/// The masses of every link of the file but `fixed_base` (the ones that do not move).
fn moving_mass(rel: &str, fixed: &[&str]) -> f64 {
    let robot = urdf_rs::read_file(arm(rel)).expect("urdf");
    robot
        .links
        .iter()
        .filter(|l| !fixed.contains(&l.name.as_str()))
        .map(|l| l.inertial.mass.value)
        .sum()
}

#[test]
fn the_panda_and_the_ur5_become_chains_with_every_moving_mass() {
    for (rel, base, tip, dof, fixed) in [
        (
            "arms/panda/panda.urdf",
            "panda_link0",
            "panda_hand_tcp",
            7,
            &["panda_link0"][..],
        ),
        (
            "arms/ur5/ur5_robot.urdf",
            "base_link",
            "tool0",
            6,
            &["world", "base_link", "base"][..],
        ),
    ] {
        let chain = read_chain(&arm(rel), base, tip, 9.81).expect("chain");
        assert_eq!(chain.dof(), dof, "{rel}");
        let want = moving_mass(rel, fixed);
        println!(
            "{rel}: {} joints, {:.4} kg moving ({want:.4} kg in the file's moving links); joints {:?}",
            chain.dof(),
            chain.mass_kg(),
            chain.joints.iter().map(|j| j.name.as_str()).collect::<Vec<_>>()
        );
        assert!(
            (chain.mass_kg() - want).abs() < 1e-12 * want,
            "{rel}: {} vs {want}",
            chain.mass_kg()
        );
        for j in &chain.joints {
            assert!(
                j.torque_limit_nm.is_finite() && j.torque_limit_nm > 0.0,
                "{}",
                j.name
            );
        }
    }
}

#[test]
fn a_bad_urdf_is_refused_naming_the_element() {
    let link = |name: &str, inertial: &str| format!("<link name=\"{name}\">{inertial}</link>");
    let good = "<inertial><mass value=\"1\"/><inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"0.1\" iyz=\"0\" izz=\"0.1\"/></inertial>";
    let joint = |name: &str, kind: &str, parent: &str, child: &str| {
        format!("<joint name=\"{name}\" type=\"{kind}\"><parent link=\"{parent}\"/><child link=\"{child}\"/><axis xyz=\"0 0 1\"/><limit effort=\"10\" lower=\"-1\" upper=\"1\" velocity=\"1\"/></joint>")
    };
    let robot = |body: String| format!("<robot name=\"r\">{body}</robot>");
    let cases: Vec<(String, &str, fn(&UrdfError) -> bool)> = vec![
        (
            robot(link("a", "") + &link("b", "") + &joint("j", "revolute", "a", "b")),
            "no <inertial>",
            |e| matches!(e, UrdfError::NoInertial { link, joint, .. } if link == "b" && joint == "j"),
        ),
        (
            robot(
                link("a", "")
                    + &link("b", "<inertial><mass value=\"1\"/><inertia ixx=\"0.1\" ixy=\"0\" ixz=\"0\" iyy=\"-0.1\" iyz=\"0\" izz=\"0.1\"/></inertial>")
                    + &joint("j", "revolute", "a", "b"),
            ),
            "not positive definite",
            |e| matches!(e, UrdfError::Inertia { link, .. } if link == "b"),
        ),
        (
            robot(link("a", "") + &link("b", good) + &joint("j", "floating", "a", "b")),
            "`floating`",
            |e| matches!(e, UrdfError::JointType { joint, .. } if joint == "j"),
        ),
        (
            robot(
                link("a", "")
                    + &link("b", good)
                    + &link("c", good)
                    + &joint("j1", "revolute", "a", "b")
                    + &joint("j2", "revolute", "c", "b"),
            ),
            "a loop",
            |e| matches!(e, UrdfError::Loop { link, .. } if link == "b"),
        ),
        (
            robot(link("a", "") + &link("b", good) + &joint("j", "revolute", "a", "b")),
            "no link `hand`",
            |e| matches!(e, UrdfError::NoLink { link, .. } if link == "hand"),
        ),
    ];
    let missing = read_chain(&arm("arms/none.urdf"), "a", "b", 9.81).expect_err("refused");
    assert!(
        matches!(&missing, UrdfError::Read { file, .. } if file.ends_with("arms/none.urdf")),
        "{missing}"
    );
    for (i, (text, words, is)) in cases.iter().enumerate() {
        let robot = urdf_rs::read_from_string(text).expect("parses");
        let tip = if i == 4 { "hand" } else { "b" };
        let err = chain_of("bad.urdf", &robot, "a", tip, 9.81).expect_err("refused");
        let msg = err.to_string();
        println!("{msg}");
        assert!(is(&err), "case {i}: {err:?}");
        assert!(
            msg.starts_with("bad.urdf: ") && msg.contains(words),
            "case {i}: {msg}"
        );
    }
}

#[test]
fn writes_the_dynamics_tables_for_the_pinocchio_check() {
    let Some(dir) = std::env::var_os("DDARM_XCHECK_DIR") else {
        return;
    };
    let dir = PathBuf::from(dir);
    std::fs::create_dir_all(&dir).expect("xcheck dir");
    for (rel, base, tip, name, seed) in [
        (
            "arms/panda/panda.urdf",
            "panda_link0",
            "panda_hand_tcp",
            "panda",
            11,
        ),
        ("arms/ur5/ur5_robot.urdf", "base_link", "tool0", "ur5", 13),
    ] {
        let chain = read_chain(&arm(rel), base, tip, 9.81).expect("chain");
        let range = vec![2.5; chain.dof()];
        std::fs::write(
            dir.join(format!("{name}.states.json")),
            dynamics_table(&chain, &range, 100, seed),
        )
        .expect("write");
    }
}

/// The Rapier multibody of each arm released from a bent pose at rest, 2 s, for
/// `tests/xcheck/mujoco_check.py` on the file itself (`strip_urdf.py` takes its meshes off and
/// fixes the fingers): each at 31.25 and 15.6 µs, and the criterion's releases — the UR5 at 7.8
/// and 3.9 µs (its gap is first-order integration error, 7.5e-3 rad at 15.6 µs), the Panda with
/// 1 N·m·s/rad of viscous damping on every joint (the slope at rest of Gaz et al.'s identified
/// friction, docs/arms.md), which keeps its 2 s fall from the chaos of the undamped one.
#[test]
fn writes_the_passive_releases_for_the_mujoco_check() {
    let Some(dir) = std::env::var_os("DDARM_XCHECK_DIR") else {
        return;
    };
    let dir = PathBuf::from(dir);
    std::fs::create_dir_all(&dir).expect("xcheck dir");
    let coarse = [(3.125e-5, 32, "swing64"), (1.5625e-5, 64, "swing128")];
    let fine = [(7.8125e-6, 128, "swing256"), (3.90625e-6, 256, "swing512")];
    let panda = ("arms/panda/panda.urdf", "panda_link0", "panda_hand_tcp");
    let ur5 = ("arms/ur5/ur5_robot.urdf", "base_link", "tool0");
    let panda_q0 = &[0.0, 0.3, 0.0, -1.5, 0.0, 1.8, 0.8][..];
    let ur5_q0 = &[0.0, -1.0, 1.2, -0.8, 1.0, 0.0][..];
    // (arm, name, start, viscous damping over the file's, steps)
    for ((rel, base, tip), name, q0, viscous, steps) in [
        (panda, "panda", panda_q0, None, &coarse),
        (ur5, "ur5", ur5_q0, None, &coarse),
        (ur5, "ur5", ur5_q0, None, &fine),
        (panda, "panda-damped", panda_q0, Some(1.0), &coarse),
    ] {
        let mut chain = read_chain(&arm(rel), base, tip, 9.81).expect("chain");
        if let Some(d) = viscous {
            for j in &mut chain.joints {
                j.viscous_nms_rad = d;
            }
        }
        let rest = vec![0.0; chain.dof()];
        common::write_swings_at(&dir, name, &chain, q0, &rest, steps);
    }
}

/// The Panda's and the UR5's torques depend on fewer combinations of their 70 and 60 standard
/// parameters (Gautier's base parameters, `controllers::regressor::BaseParameters`): Y_b π_b =
/// Y π at states the base was not computed on.
#[test]
fn the_cobots_base_parameters_reproduce_their_torques() {
    use controllers::regressor::{joint_torque_regressor, standard_parameters, BaseParameters};
    use controllers::seeded::Uniform;
    for (rel, base, tip) in [
        ("arms/panda/panda.urdf", "panda_link0", "panda_hand_tcp"),
        ("arms/ur5/ur5_robot.urdf", "base_link", "tool0"),
    ] {
        let chain = read_chain(&arm(rel), base, tip, 9.81).expect("chain");
        let n = chain.dof();
        let b = BaseParameters::of_chain(&chain, 60, 3);
        let (pi, mut data, mut rng) = (standard_parameters(&chain), chain.data(), Uniform(4));
        let pi_b = b.project(&pi);
        let mut w = nalgebra::DMatrix::zeros(30 * n, 10 * n);
        let mut worst = 0.0_f64;
        for k in 0..30 {
            let mut draw = |r: f64| (0..n).map(|_| rng.next(-r, r)).collect::<Vec<f64>>();
            let (q, qd, qdd) = (draw(2.5), draw(3.0), draw(10.0));
            let y = joint_torque_regressor(&chain, &mut data, &q, &qd, &qdd).clone();
            let (full, reduced) = (&y * &pi, b.columns(&y) * &pi_b);
            worst = worst.max((full - reduced).amax() / (1.0 + (&y * &pi).amax()));
            w.view_mut((k * n, 0), (n, 10 * n)).copy_from(&y);
        }
        let sv = w.singular_values();
        let rank = sv.iter().filter(|&&s| s > 1e-10 * sv.max()).count();
        let mut s: Vec<f64> = sv.iter().map(|&x| x / sv.max()).collect();
        s.sort_by(|a, c| c.total_cmp(a));
        println!(
            "{rel}: {} base parameters of {}; Y_b π_b against Y π {worst:.1e}; singular values / σ₁ at the cut {:.1e} | {:.1e}",
            b.len(),
            10 * n,
            s[rank - 1],
            s.get(rank).copied().unwrap_or(0.0)
        );
        assert!(worst <= 1e-10, "{rel}: Y_b π_b off Y π by {worst:e}");
        assert_eq!(b.len(), rank, "{rel}: QR's base against the SVD's rank");
    }
}
