//! Appendix 5's Ω on the 3-DOF arm (`analysis::space`): on the vertical plane through
//! axis 1 (q1 = 0) axis 1 decouples, so the map's y and z layers — ξ and ζ_eff per axis — are
//! the 2-DOF arm's map of the same target to 1e-9; along x, axis 1's inertia makes the stability
//! layer the thinnest of the three (ζ_eff,x below y's and z's at most points).

use ddarm::analysis::space::{map, SpaceCli};
use ddarm::{Experiment, Knobs};

#[test]
fn the_vertical_plane_is_the_2dof_map_and_x_is_thinner() {
    // The plant's own numbers in both (the two worlds' model files are identified at different
    // physics steps, 1e-6 apart).
    let knobs = Knobs {
        perfect_model: true,
        allow_saturation: true,
        ..Knobs::default()
    };
    let sets = |s: &[&str]| s.iter().map(|x| x.to_string()).collect::<Vec<_>>();
    let two = Experiment::first(
        "collision",
        &sets(&["controller.acceleration_term=true"]),
        &knobs,
    )
    .expect("world");
    let three = Experiment::first(
        "dd3-collision",
        &sets(&[
            "x0.plane={origin_m=[0.0,0.0,0.0],u=[0.0,1.0,0.0],v=[0.0,0.0,1.0]}",
            "controller.acceleration_term=true",
            // The 2-DOF world's target on (y, z), ξ 10 % along x too.
            "controller.target={mode='ratio',reference_mass_kg=4.727,xi_pct=[10.0,10.0,30.0],fn_hz=[1.0,1.0,1.0],zeta=[0.7,0.7,0.7]}",
        ]),
        &knobs,
    )
    .expect("world");
    let cli = SpaceCli {
        grid_m: 0.02,
        ..SpaceCli::default()
    };
    let m2 = map(&two, &cli).expect("2-DOF map");
    let m3 = map(&three, &cli).expect("3-DOF map");
    assert!(
        (m2.lag_s - m3.lag_s).abs() < 1e-15,
        "{} vs {}",
        m2.lag_s,
        m3.lag_s
    );
    let mut compared = 0;
    let mut worst = 0.0_f64;
    // At y < 0 the 3-DOF arm reaches the point with axis 1 turned by π (r = |y|), a mirrored
    // arm: the comparison is over y > 0, q1 = 0.
    for c3 in m3.cells.iter().filter(|c| c.ab_m[0] > 0.0) {
        // The 2-DOF map's point at the same (y, z) (it has no x).
        let Some(c2) = m2.cells.iter().find(|c| {
            (c.ab_m[0] - c3.ab_m[0]).abs() < 1e-9 && (c.ab_m[1] - c3.ab_m[1]).abs() < 1e-9
        }) else {
            continue;
        };
        for (a, b) in [
            (c3.xi[1], c2.xi[0]),
            (c3.xi[2], c2.xi[1]),
            (c3.zeta_eff[1], c2.zeta_eff[0]),
            (c3.zeta_eff[2], c2.zeta_eff[1]),
        ] {
            worst = worst.max((a - b).abs() / b.abs().max(1e-3));
        }
        compared += 1;
    }
    println!(
        "{compared} points compared, worst relative difference {worst:.2e}; 3-DOF points {}, 2-DOF {}",
        m3.cells.len(),
        m2.cells.len()
    );
    assert!(compared > 500, "{compared} points in common");
    assert!(worst < 1e-9, "y/z layers differ by {worst:e}");
    // Along x the target's 0.47 kg meets axis 1's inertia: ζ_eff,x is the smallest of the three
    // at most points.
    let thinner = m3
        .cells
        .iter()
        .filter(|c| c.zeta_eff[0] < c.zeta_eff[1].min(c.zeta_eff[2]))
        .count();
    println!(
        "ζ_eff,x the least of the three at {thinner} of {} points",
        m3.cells.len()
    );
    assert!(2 * thinner > m3.cells.len());
}
