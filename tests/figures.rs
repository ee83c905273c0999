//! `figures` runs the experiments and writes the seventeen PNGs (Figs. 6–11, 13, the four limit
//! figures, the free-space tracking and Appendix 5's controllable space and least-energy path, the identification's fit, each chain's identification against its plant,
//! the Panda's collision-detection threshold curve),
//! each a complete image of the drawn size, reports each against its theory, and every
//! comparison a figure claims holds (Figs. 9–11; the limit figure's improved chain within 10 %
//! of ζ = 0.1 at every ξ and T; the rigid surface held with a force sensor above ξ_crit; the tracking within 10 % of its offset; the straight line's
//! energy within 5 % of the model; every least-squares interval holding the plant's value; the
//! Panda's collision detection judged on seeds it was not calibrated on — its calibration
//! reproducing the world's thresholds, the improved residual's no higher than the paper's, no
//! false alarm at × 1, every strike the paper's residual detects detected no later, isolation on
//! ≥ 90 % of the strikes) is within its tolerance.

/// Minutes of simulated motion (190 s wall on 2 cores): a long validation, run by `.ci/run`
/// (`cargo test --test figures -- --ignored`), not by the two-minute `cargo test`.
#[test]
#[ignore = "every figure: minutes of simulated motion; .ci/run runs it"]
fn every_figure_is_written_as_a_png() {
    let dir = std::env::temp_dir().join(format!("ddarm-figures-{}", std::process::id()));
    let figs = ddarm::figures::write_all(&dir).expect("figures");
    let names: Vec<String> = figs
        .iter()
        .map(|f| f.file.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "fig06_step.png",
            "fig07_compliance.png",
            "fig08_damped_oscillation.png",
            "fig09_surface.png",
            "fig10_obstacle.png",
            "fig11_shape.png",
            "fig13_collision.png",
            "limit_step.png",
            "limit_contact.png",
            "limit_rigid.png",
            "limit_coulomb.png",
            "trajectory.png",
            "controllable_space.png",
            "least_energy.png",
            "identification.png",
            "chain-identification.png",
            "detection.png"
        ]
    );
    for f in &figs {
        let bytes = std::fs::read(&f.file).expect("written");
        assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "{}", f.file.display());
        // IHDR: width and height, big-endian, at bytes 16..24.
        let w = u32::from_be_bytes(bytes[16..20].try_into().unwrap());
        let h = u32::from_be_bytes(bytes[20..24].try_into().unwrap());
        assert!(w >= 700 && h >= 400, "{}: {w}×{h}", f.file.display());
        assert!(
            !f.notes.is_empty(),
            "{}: no comparison with theory",
            f.title
        );
        for c in &f.checks {
            assert!(
                c.holds(),
                "{}: {} is {} against theory {} ± {} ({})",
                f.title,
                c.what,
                c.simulated,
                c.theory,
                c.tolerance,
                c.why
            );
        }
    }
    // Figs. 9, 10 and 11 claim agreement with their theory, the limit figure the improved
    // chain's ζ: each is checked.
    let checked: Vec<&str> = figs
        .iter()
        .filter(|f| !f.checks.is_empty())
        .map(|f| f.file.file_name().unwrap().to_str().unwrap())
        .collect();
    assert_eq!(
        checked,
        [
            "fig09_surface.png",
            "fig10_obstacle.png",
            "fig11_shape.png",
            "limit_step.png",
            "limit_rigid.png",
            "trajectory.png",
            "least_energy.png",
            "identification.png",
            "chain-identification.png",
            "detection.png"
        ]
    );
    // No partial files left behind.
    let leftovers: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
    let _ = std::fs::remove_dir_all(&dir);
}
