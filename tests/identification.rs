//! Identification (section 3.3, Appendix 2): released on a virtual spring and seen only through
//! its encoder, each joint of the Table 3 plant gives back its inertia within 2 %, its Coulomb
//! friction within 10 % and its viscous coefficient within 20 %.

use ddarm::Knobs;
use ddarm::World;

#[test]
fn recovers_table3_from_virtual_spring_releases() {
    let path = World::resolve("free-swing-friction").expect("world");
    let runs =
        ddarm::commands::identify::identify(&path, &[], &Knobs::default()).expect("identify");
    print!("{}", ddarm::commands::identify::report(&runs));
    assert_eq!(runs.len(), 2);
    for r in &runs {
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

/// The model file it writes is what a world reads back as its controller's model.
#[test]
fn the_model_file_round_trips() {
    let path = World::resolve("free-swing-friction").expect("world");
    let runs =
        ddarm::commands::identify::identify(&path, &[], &Knobs::default()).expect("identify");
    let dir = std::env::temp_dir().join(format!("ddarm-id-{}", std::process::id()));
    let file = dir.join("model.toml");
    ddarm::commands::identify::write_model(&file, "free-swing-friction", &runs).expect("write");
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

/// Every world with a controller runs on the committed identified model (`models/
/// identified.toml`), the plant it names is the plant that model was identified from, and
/// identifying that plant again gives the committed numbers within the identification's own
/// accuracy (I 2 %, Cf 10 %, D 20 %, as above).
#[test]
fn every_controlled_world_runs_on_the_model_identified_from_its_plant() {
    let source = World::resolve("free-swing-friction").expect("world");
    let runs =
        ddarm::commands::identify::identify(&source, &[], &Knobs::default()).expect("identify");
    let committed = ddarm::Experiment::first("damped-oscillation", &[], &Knobs::default())
        .expect("world")
        .cfg
        .controller
        .model;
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
            assert!(
                file.ends_with("models/identified.toml") && !cfg.provenance.perfect_model,
                "{}: controls with `{file}`",
                case.label()
            );
            // Its plant is the identified one: the Table 3 links identify ran on.
            let (p, m) = (cfg.plant, cfg.controller.model);
            assert_eq!(p.link2, runs[0].truth, "{}: link 2", case.label());
            if let Some(l3) = p.link3 {
                assert_eq!(l3, runs[1].truth, "{}: link 3", case.label());
            }
            // …and its model is the committed file's, which a fresh identification reproduces.
            let links = [(m.link2, committed.link2, 0)];
            for (got, file_link, j) in links
                .into_iter()
                .chain(m.link3.zip(committed.link3).map(|(a, b)| (a, b, 1)))
            {
                assert_eq!(got, file_link, "{}: joint {}", case.label(), j + 2);
                let fresh = &runs[j].fit;
                let err = |a: f64, b: f64| (a / b - 1.0).abs();
                assert!(
                    err(got.inertia_kgm2, fresh.inertia_kgm2) < 0.02,
                    "{}",
                    case.label()
                );
                assert!(
                    err(got.coulomb_nm, fresh.coulomb_nm) < 0.10,
                    "{}",
                    case.label()
                );
                assert!(
                    err(got.viscous_nms_rad, fresh.viscous_nms_rad) < 0.20,
                    "{}",
                    case.label()
                );
            }
        }
    }
}
