//! Identification, seen only through the encoders and the controller's own commands: the
//! paper's virtual-spring releases (section 3.3, Appendix 2) give back each joint's inertia
//! within 2 %, Coulomb friction within 10 % and viscous coefficient within 20 %; least squares
//! on the dynamics over an exciting trajectory (controllers::identify_ls) gives them within
//! 0.5 %, 0.3 % and 2 %, each inside its own 95 % interval; and the committed model files are
//! exactly what `identify` writes, byte for byte.

use ddarm::identification::{self as identify, LsRun, Method};
use ddarm::Knobs;
use ddarm::World;
use std::sync::OnceLock;

/// The least-squares identification of the committed world, run once for the whole file
/// (about 25 s: the plant is stepped at 15.6 µs for it).
fn least_squares() -> &'static LsRun {
    static RUN: OnceLock<LsRun> = OnceLock::new();
    RUN.get_or_init(|| {
        let path = World::resolve("free-swing-friction").expect("world");
        identify::identify_least_squares(&path, &[], &Knobs::default()).expect("identify")
    })
}

#[test]
fn recovers_table3_from_virtual_spring_releases() {
    let path = World::resolve("free-swing-friction").expect("world");
    let runs = identify::identify(&path, &[], &Knobs::default()).expect("identify");
    print!("{}", identify::report(&runs));
    assert_eq!(runs.len(), 2);
    within_the_papers_tolerances(&runs);
}

/// The 3-DOF arm: joint 1 released on the whole arm (joints 2 and 3 held hanging) is
/// identified within the tolerances of joints 2 and 3, against Table 3's axis-1 row.
#[test]
fn the_3dof_arm_identifies_axis_1_like_joints_2_and_3() {
    let path = World::resolve("dd3-identify").expect("world");
    let runs = identify::identify(&path, &[], &Knobs::default()).expect("identify");
    print!("{}", identify::report(&runs));
    assert_eq!(runs.iter().map(|r| r.joint).collect::<Vec<_>>(), [1, 2, 3]);
    // The truth it is judged against is Table 3's axis-1 row: the whole arm hanging, 0.72
    // kg·m² (docs/paper.md §11's split of it gives it back), 0.0022 N·m·s/rad, 0.1057 N·m.
    let t = runs[0].truth;
    assert!((t.inertia_kgm2 - 0.72).abs() < 1e-12, "{}", t.inertia_kgm2);
    assert_eq!((t.viscous_nms_rad, t.coulomb_nm), (0.0022, 0.1057));
    within_the_papers_tolerances(&runs);
}

/// The paper's method within I 2 %, Cf 10 %, D 20 % of the plant's every joint.
fn within_the_papers_tolerances(runs: &[identify::JointRun]) {
    for r in runs {
        let (f, t) = (&r.fit, &r.truth);
        let err = |a: f64, b: f64| (a / b - 1.0).abs();
        assert!(
            err(f.inertia_kgm2, t.inertia_kgm2) < 0.02,
            "joint {} I {}",
            r.joint,
            f.inertia_kgm2
        );
        assert!(
            err(f.coulomb_nm, t.coulomb_nm) < 0.10,
            "joint {} Cf {}",
            r.joint,
            f.coulomb_nm
        );
        assert!(
            err(f.viscous_nms_rad, t.viscous_nms_rad) < 0.20,
            "joint {} D {}",
            r.joint,
            f.viscous_nms_rad
        );
    }
}

/// The precision (I 0.5 %, D 2 %, Cf 0.3 %, both joints), and every 95 % interval —
/// the drive's delay error ε included — holding the plant's value, on the committed world's
/// full 60 s excitation.
#[test]
#[ignore = "a 60 s identification run (25 s wall): .ci/run runs it"]
fn least_squares_recovers_table3_within_its_intervals() {
    recovers_table3(least_squares(), 200);
}

/// The same claim on a third of the excitation (20 s, 12 s wall), as `cargo test` checks it:
/// the intervals widen by about √3 and still hold the plant's values, the precision still
/// holds, and a third of the 60 s run's 200 windows still carry the fit.
#[test]
fn least_squares_on_a_third_of_the_excitation_recovers_table3() {
    let path = World::resolve("free-swing-friction").expect("world");
    let sets = ["identify.excitation.duration_s=20.0".to_string()];
    let r = identify::identify_least_squares(&path, &sets, &Knobs::default()).expect("identify");
    recovers_table3(&r, 200 / 3);
}

/// Every interval holds the plant's value, each arm parameter within the precision,
/// from more than `min_windows` windows.
fn recovers_table3(r: &LsRun, min_windows: usize) {
    print!("{}", identify::report_ls(r));
    let limits = [0.005, 0.02, 0.003, 0.005, 0.02, 0.003];
    for (i, (p, t)) in r.fit.params.iter().zip(r.truths()).enumerate() {
        assert!(
            p.contains(t),
            "{}: {} ± {} vs {t}",
            controllers::identify_ls::PARAM_NAMES[i],
            p.value,
            p.half_width
        );
        if let Some(limit) = limits.get(i) {
            assert!(
                (p.value / t - 1.0).abs() < *limit,
                "{}: {} vs {t}",
                controllers::identify_ls::PARAM_NAMES[i],
                p.value
            );
        }
    }
    // Enough windows that the intervals mean something.
    assert!(
        r.fit.windows_used > min_windows,
        "{} windows",
        r.fit.windows_used
    );
}

/// A wrong belief of the drive's delay is found, not absorbed: told 1.1 ms for the plant's
/// 1 ms, ε comes out −0.1 ms within its interval and the arm's parameters stay put.
#[test]
#[ignore = "a 60 s identification run (34 s wall): .ci/run runs it"]
fn a_wrong_delay_belief_is_measured_as_the_delay_error() {
    let path = World::resolve("free-swing-friction").expect("world");
    // A shorter run suffices for ε (its interval is ~1 µs).
    let sets = [
        "controller.drive.compute_delay_s=0.0011".to_string(),
        "identify.excitation.duration_s=20.0".to_string(),
    ];
    let r = identify::identify_least_squares(&path, &sets, &Knobs::default()).expect("identify");
    print!("{}", identify::report_ls(&r));
    let eps = r.fit.params[6];
    assert!(
        (r.delay_error_s + 1e-4).abs() < 1e-12,
        "{}",
        r.delay_error_s
    );
    assert!(eps.contains(-1e-4), "ε {} ± {}", eps.value, eps.half_width);
    let good = least_squares();
    for i in [0, 2, 3, 5] {
        let (a, b) = (r.fit.params[i].value, good.fit.params[i].value);
        assert!(
            (a / b - 1.0).abs() < 0.003,
            "{}: {a} vs {b}",
            controllers::identify_ls::PARAM_NAMES[i]
        );
    }
}

/// The model files the worlds name are what `identify` writes for the committed world: the
/// least-squares method's `models/identified.toml` and the paper's `models/identified-paper.toml`.
#[test]
#[ignore = "two 60 s identification runs (68 s wall): .ci/run runs it"]
fn the_committed_model_files_are_what_identify_writes() {
    let dir = std::env::temp_dir().join(format!("ddarm-id-files-{}", std::process::id()));
    let path = World::resolve("free-swing-friction").expect("world");
    let ls = dir.join("ls.toml");
    identify::write_model_ls(&ls, "free-swing-friction", least_squares()).expect("write");
    let runs = identify::identify(&path, &[], &Knobs::default()).expect("identify");
    let paper = dir.join("paper.toml");
    identify::write_model(&paper, "free-swing-friction", &runs).expect("write");
    // The 3-DOF arm's plant.
    let path3 = World::resolve("dd3-identify").expect("world");
    let ls3 = dir.join("ls3.toml");
    let r3 = identify::identify_least_squares(&path3, &[], &Knobs::default()).expect("identify");
    identify::write_model_ls(&ls3, "dd3-identify", &r3).expect("write");
    let runs3 = identify::identify(&path3, &[], &Knobs::default()).expect("identify");
    let paper3 = dir.join("paper3.toml");
    identify::write_model(&paper3, "dd3-identify", &runs3).expect("write");
    let root = env!("CARGO_MANIFEST_DIR");
    let arm = |p: &std::path::Path| ddarm::input::World::load(p, &[]).expect("world").spec.arm;
    for (written, committed, method, world) in [
        (&ls, "models/identified.toml", Method::LeastSquares, &path),
        (&paper, "models/identified-paper.toml", Method::Paper, &path),
        (
            &ls3,
            "models/identified-dd3-ls.toml",
            Method::LeastSquares,
            &path3,
        ),
        (
            &paper3,
            "models/identified-dd3-paper.toml",
            Method::Paper,
            &path3,
        ),
    ] {
        assert_eq!(method.default_model_file(&arm(world)), committed);
        let a = std::fs::read_to_string(written).expect("written");
        let b = std::fs::read_to_string(format!("{root}/{committed}")).expect("committed");
        assert!(
            a == b,
            "{committed} is not what `identify --method {}` writes now: re-identify it as a named step\n--- written\n{a}\n--- committed\n{b}",
            method.name()
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The model file it writes is what a world reads back as its controller's model.
#[test]
fn the_model_file_round_trips() {
    let path = World::resolve("free-swing-friction").expect("world");
    let runs = identify::identify(&path, &[], &Knobs::default()).expect("identify");
    let dir = std::env::temp_dir().join(format!("ddarm-id-{}", std::process::id()));
    let file = dir.join("model.toml");
    identify::write_model(&file, "free-swing-friction", &runs).expect("write");
    let set = format!("model.file='{}'", file.display());
    let world = World::load(&World::resolve("link2-step").expect("world"), &[set]).expect("load");
    let cfg = world.config(&Knobs::default()).expect("valid");
    let m = cfg.controller.model.link2;
    assert_eq!(m.inertia_kgm2, runs[0].fit.inertia_kgm2);
    assert_eq!(m.viscous_nms_rad, runs[0].fit.viscous_nms_rad);
    assert_eq!(m.coulomb_nm, runs[0].fit.coulomb_nm);
    // What the file does not give stays the plant's.
    assert_eq!(m.mass_kg, cfg.plant.link2.mass_kg);
    assert!(!cfg.provenance.perfect_model);
    // --perfect-model sets the file aside, and says so.
    let perfect = world
        .config(&Knobs {
            perfect_model: true,
            ..Knobs::default()
        })
        .expect("valid");
    assert_eq!(perfect.controller.model.link2, perfect.plant.link2);
    assert!(perfect.provenance.perfect_model);
    let model = perfect.provenance_fields();
    let (_, said) = model
        .iter()
        .find(|(k, _)| *k == "model")
        .expect("model field");
    assert!(
        said.contains("perfect model") && said.contains("--perfect-model"),
        "{said}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every world with a controller runs on the committed least-squares model
/// (`models/identified.toml`), the plant it names is the plant that model was identified
/// from, and its links are exactly the file's (a URDF arm, not identified yet, on its file's
/// chain under a named `[model]` perturbation). That the file is what a fresh identification
/// writes is `the_committed_model_files_are_what_identify_writes`'s.
#[test]
fn every_controlled_world_runs_on_the_model_identified_from_its_plant() {
    let root = env!("CARGO_MANIFEST_DIR");
    let text = std::fs::read_to_string(format!("{root}/models/identified.toml")).expect("file");
    let file: toml::Table = toml::from_str(&text).expect("toml");
    let link = |name: &str, key: &str| file[name][key].as_float().expect("a number");
    // The plant the identification ran on: free-swing-friction's, with link 3 (ls_overrides).
    let id_world = World::load(
        &World::resolve("free-swing-friction").expect("world"),
        &[
            "plant.with_link3=true".to_string(),
            "initial.q_rad=[0.0, 0.0]".to_string(),
        ],
    )
    .expect("load");
    let id_plant = id_world.config(&Knobs::default()).expect("valid").plant;
    for (world, _) in ddarm::input::list_worlds() {
        for case in ddarm::Experiment::open(&world, &[], &Knobs::default())
            .expect("world")
            .cases
        {
            let cfg = &case.cfg;
            if matches!(cfg.controller.law, controllers::Law::None) {
                continue;
            }
            let file = cfg.provenance.model_file.clone().unwrap_or_default();
            if cfg.spatial.is_some() {
                // A chain's (the 3-DOF arm, a URDF arm): what `identify` writes for its arm
                // (tests/chain_identification.rs holds the files to it, and the plants of the
                // worlds that name a file to the plant it was identified on). An
                // identification world excites the arm on its prior, and a case may name the
                // description alone (`model.file = ""`), labelled in its name.
                if cfg.name.ends_with("-identify") || case.label().contains("assumed") {
                    continue;
                }
                let arm = cfg.plant.urdf.as_ref().map_or("dd3".to_string(), |u| {
                    let stem = std::path::Path::new(&u.file)
                        .file_stem()
                        .unwrap()
                        .to_string_lossy()
                        .into_owned();
                    stem.split('_').next().unwrap().to_string()
                });
                assert!(
                    file.ends_with(&format!("models/identified-{arm}.toml"))
                        && !cfg.provenance.perfect_model,
                    "{}: controls with `{file}`",
                    case.label()
                );
                continue;
            }
            assert!(
                file.ends_with("models/identified.toml") && !cfg.provenance.perfect_model,
                "{}: controls with `{file}`",
                case.label()
            );
            // Its plant is the identified one: the Table 3 links identify ran on.
            let (p, m) = (&cfg.plant, cfg.controller.model);
            assert_eq!(p.link2, id_plant.link2, "{}: link 2", case.label());
            if let Some(p3) = p.link3 {
                assert_eq!(Some(p3), id_plant.link3, "{}: link 3", case.label());
            }
            for (got, name, j) in [(m.link2, "link2", 2)]
                .into_iter()
                .chain(m.link3.map(|g| (g, "link3", 3)))
            {
                for (a, key, what) in [
                    (got.inertia_kgm2, "inertia_kgm2", "I"),
                    (got.viscous_nms_rad, "viscous_nms_rad", "D"),
                    (got.coulomb_nm, "coulomb_nm", "Cf"),
                ] {
                    let b = link(name, key);
                    assert_eq!(a, b, "{}: joint {j} {what}", case.label());
                }
            }
        }
    }
}
