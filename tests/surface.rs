//! Surface following (Fig. 9): sliding along a flat surface with X0 2 cm below its contact
//! height, the mean true normal force (Rapier's contact impulses) equals Kz × depth within 5 %.

mod common;
use common::*;
use ddarm::config::Knobs;

#[test]
fn mean_normal_force_is_kz_times_depth() {
    let (cfg, out) = run("surface", &Knobs::default(), &[]);
    let kz = match cfg.controller.law {
        controllers::Law::Cartesian(t) => t.stiffness_n_m[1],
        _ => panic!("cartesian"),
    };
    let (surface, contact) = (
        cfg.env.surface.expect("surface"),
        cfg.env.contact.expect("contact"),
    );
    let depth = surface.height_m + contact.tip_radius_m - cfg.controller.path.start[1];
    assert!((depth - 0.02).abs() < 1e-12);
    let t = out.trace.time_s();
    let fz = ch(&out, "plant/external/force_n:z");
    let fy = ch(&out, "plant/external/force_n:y");
    // After the start transient (X0 starts at 2 s), while X0 slides.
    let window: Vec<usize> = (0..t.len())
        .filter(|&k| t[k] >= 3.0 && t[k] <= 12.0)
        .collect();
    let mean_z = window.iter().map(|&k| fz[k]).sum::<f64>() / window.len() as f64;
    let mean_y = window.iter().map(|&k| fy[k]).sum::<f64>() / window.len() as f64;
    let expect = kz * depth;
    println!("mean normal force {mean_z:.4} N, Kz × depth {expect:.4} N; mean sliding friction {mean_y:.4} N (μ N = {:.4})", surface.friction * mean_z);
    assert!(
        (mean_z / expect - 1.0).abs() < 0.05,
        "normal force {mean_z} vs {expect}"
    );
    // Sliding in +y: friction on the arm points −y and is μ N (Coulomb, 10 % for its variation).
    assert!(
        mean_y < 0.0 && (mean_y.abs() / (surface.friction * mean_z) - 1.0).abs() < 0.10,
        "friction {mean_y}"
    );
}
