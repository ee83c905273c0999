//! The chain identification finds a 3-DOF or URDF arm's plant from its encoders and commands:
//! every base parameter whose 95 % interval is below 1 % of its value lies within 1 % of the
//! plant's own (projected onto the same base), every separable friction within 2 % and armature
//! within 5 %, and the identified model predicts a validation run's torque (another trajectory,
//! never fitted) within 1 % RMS per joint; the committed model files are what `identify`
//! writes for their worlds, and every world that names one runs the plant it was identified on.

use ddarm::chain_identification::{identify_chain, plant_chain, report_chain, write_model_chain};
use ddarm::input::list_worlds;
use ddarm::{Knobs, World};

/// The identification worlds and the model file each writes.
const ARMS: [(&str, &str); 3] = [
    ("panda-identify", "models/identified-panda.toml"),
    ("ur5-identify", "models/identified-ur5.toml"),
    ("dd3-identify", "models/identified-dd3.toml"),
];

/// Every world that names an identified chain file runs the plant that file was identified on
/// (the file's `[source] world`): the same chain, link for link, joint for joint.
#[test]
fn every_world_on_an_identified_chain_runs_the_identified_plant() {
    let mut checked = 0;
    for (name, _) in list_worlds() {
        let world = World::load(&World::resolve(&name).expect("world"), &[]).expect("world");
        let Some(file) = world.model_file().expect("model file") else {
            continue;
        };
        let Some(source) = file
            .source
            .as_ref()
            .and_then(|s| s.get("world"))
            .and_then(|w| w.as_str().map(String::from))
        else {
            continue;
        };
        let cfg = world.config(&Knobs::default()).expect("valid");
        let id = World::load(&World::resolve(&source).expect("source world"), &[]).expect("world");
        let id_cfg = id.config(&Knobs::default()).expect("valid");
        assert_eq!(
            plant_chain(&cfg),
            plant_chain(&id_cfg),
            "{name}: its plant is not {source}'s, which its model file was identified on"
        );
        checked += 1;
    }
    // panda-surface, panda-collision, ur5-trajectory, dd3-collision, dd3-trajectory.
    assert!(checked >= 5, "{checked} worlds checked");
}

/// The identification of each arm against its plant, and its model file against the committed
/// one, byte for byte.
#[test]
#[ignore = "six 52 s exciting runs at a quarter of the worlds' physics step (about 3.5 min wall): .ci/run runs it"]
fn each_arm_is_identified_within_the_issues_tolerances() {
    let dir = std::env::temp_dir().join(format!("ddarm-chain-id-{}", std::process::id()));
    let root = env!("CARGO_MANIFEST_DIR");
    for (world, committed) in ARMS {
        let path = World::resolve(world).expect("world");
        let r = identify_chain(&path, &[], &Knobs::default()).expect("identify");
        print!("{world}\n{}", report_chain(&r));
        let (count, within, worst) = r.sharp_within(0.01);
        assert!(count >= 10, "{world}: only {count} sharp base parameters");
        assert_eq!(
            within,
            count,
            "{world}: a sharp base parameter is off by {:.3} %",
            100.0 * worst
        );
        for (i, k, e, t) in r.extras() {
            let tol = if k == 0 { 0.05 } else { 0.02 };
            if t > 0.0 {
                assert!(
                    (e.value - t).abs() <= tol * t,
                    "{world}: joint {} {} {} vs {t}",
                    i + 1,
                    ["armature", "viscous", "Coulomb"][k],
                    e.value
                );
            }
        }
        for (j, err) in r.validation_error[0].iter().enumerate() {
            assert!(
                *err <= 0.01,
                "{world}: joint {} validation error {:.3} %",
                j + 1,
                100.0 * err
            );
        }
        assert!(
            r.checks.iter().all(|c| c.failures.is_empty()),
            "{world}: {:?}",
            r.checks
        );
        assert_eq!(
            r.fitted.contact_peak_n, 0.0,
            "{world}: the exciting run touched something"
        );
        let written = dir.join(format!("{world}.toml"));
        write_model_chain(&written, world, &r).expect("write");
        let a = std::fs::read_to_string(&written).expect("written");
        let b = std::fs::read_to_string(format!("{root}/{committed}")).expect("committed");
        assert!(a == b, "{committed} is not what `identify --world {world}` writes now: re-identify it as a named step");
    }
}

/// `[plant.deviation]` moves every link and joint within its stated spread and keeps each link
/// a physical body: panda-identify's plant against its description (mass ± 3 %, centre of mass
/// ± 5 mm per axis, armature ± 10 %, friction ± 15 %; the inertia about the centre of mass
/// positive definite and meeting the triangle inequality), and it does move them.
#[test]
fn the_deviation_stays_within_its_spreads_and_physical() {
    let world = World::load(&World::resolve("panda-identify").expect("world"), &[]).expect("world");
    let cfg = world.config(&Knobs::default()).expect("valid");
    let arm = cfg.plant.urdf.as_ref().expect("a URDF arm");
    let mut moved = 0;
    for (p, n) in arm.chain.joints.iter().zip(&arm.nominal.joints) {
        let within = |a: f64, b: f64, share: f64| (a - b).abs() <= share * b.abs() + 1e-15;
        assert!(
            within(p.mass_kg, n.mass_kg, 0.03),
            "{}: mass {} vs {}",
            p.name,
            p.mass_kg,
            n.mass_kg
        );
        assert!(
            (p.com_m - n.com_m).amax() <= 0.005 + 1e-15,
            "{}: centre of mass",
            p.name
        );
        assert!(
            within(p.armature_kgm2, n.armature_kgm2, 0.10),
            "{}: armature",
            p.name
        );
        assert!(
            within(p.viscous_nms_rad, n.viscous_nms_rad, 0.15),
            "{}: viscous",
            p.name
        );
        assert!(
            within(p.coulomb_nm, n.coulomb_nm, 0.15),
            "{}: Coulomb",
            p.name
        );
        let l = nalgebra::SymmetricEigen::new(p.inertia_com_kgm2).eigenvalues;
        assert!(
            l.min() > 0.0,
            "{}: inertia not positive definite {l:?}",
            p.name
        );
        for k in 0..3 {
            assert!(
                l[k] <= l[(k + 1) % 3] + l[(k + 2) % 3] + 1e-12,
                "{}: triangle inequality {l:?}",
                p.name
            );
        }
        moved += usize::from(p != n);
    }
    assert_eq!(moved, arm.chain.dof(), "every joint deviates");
}
