//! `controller.generic` runs the chain controller (controllers::chain_controller, the code for
//! any serial arm) through the whole pipeline — plant, encoders, output chain — on the 2-DOF
//! arm: on the tracking world (paper chain, its no-feed-forward variant and the improved chain)
//! and the surface world (paper and improved, in contact) it commands the 2-DOF controller's
//! torques tick by tick to a hundredth of the 12-bit D/A's step — the arm cannot tell them
//! apart. (Measured: the paper chain to 6e-15 N·m; the improved chain 1e-13 N·m on the surface
//! and 3e-6 N·m tracking, where the edge Kalman filter carries the two codes' rounding along
//! the closed loop. The collision's improved case is left out: its outcome scatters by ±0.01 kg
//! of implied mass under 1e-9 changes of its inputs, tests/improved.rs.)

mod common;

use common::run_cases_where;
use ddarm::analysis::torque::torque_quality;
use ddarm::Knobs;

fn compare(world: &str) {
    let all = |_: &str| true;
    let planar = run_cases_where(world, &Knobs::default(), &[], all);
    let generic = run_cases_where(world, &Knobs::default(), &["controller.generic=true"], all);
    assert_eq!(planar.len(), generic.len());
    for ((name, cfg, a), (_, gcfg, b)) in planar.iter().zip(&generic) {
        assert!(gcfg.generic_controller && !cfg.generic_controller);
        assert_eq!(a.commands.len(), b.commands.len(), "{world}/{name}: ticks");
        let peak = torque_quality(&a.commands, a.joints, 0.002)
            .iter()
            .map(|q| q.peak_nm)
            .fold(0.0, f64::max);
        let worst = a
            .commands
            .iter()
            .zip(&b.commands)
            .flat_map(|(x, y)| (0..2).map(move |i| (x.tau_nm[i] - y.tau_nm[i]).abs()))
            .fold(0.0, f64::max);
        // A hundredth of the D/A's step over ±τ_max of the stronger motor.
        let limit = cfg.plant.link2.torque_limit_nm;
        let bound = 0.01 * 2.0 * limit / 4096.0;
        println!(
            "{world}/{name}: largest command difference {worst:.2e} N·m ({peak:.2} N·m peak; bound {bound:.1e})"
        );
        assert!(
            worst <= bound,
            "{world}/{name}: the chain controller's commands differ by {worst} N·m"
        );
    }
}

#[test]
fn the_chain_controller_tracks_as_the_2dof_one() {
    compare("trajectory");
}

#[test]
fn the_chain_controller_presses_on_the_surface_as_the_2dof_one() {
    compare("surface");
}
