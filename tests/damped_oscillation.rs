//! The Cartesian law realises the assigned impedance: with the reference state at 0.25 ms the
//! fitted fn and ζ per axis are within 2 % and 5 %; with the paper's sensing chain it stays
//! stable and fn is within 10 %.

use ddarm::channels as chn;
mod common;
use common::*;
use ddarm::analysis::report::fit_axes;
use ddarm::Knobs;
use ddarm::Sensing;

fn assigned(cfg: &ddarm::RunConfig) -> ([f64; 2], [f64; 2]) {
    match cfg.controller.law {
        controllers::Law::Cartesian(t) => {
            let f = t.natural_frequency_hz();
            let z = t.damping_ratio();
            ([f[0], f[1]], [z[0], z[1]])
        }
        _ => panic!("cartesian world"),
    }
}

#[test]
fn reference_run_realises_assigned_impedance() {
    let knobs = Knobs {
        sensing: Some(Sensing::Reference),
        control_period_s: Some(0.00025),
        no_coulomb: true,
        ..Default::default()
    };
    for world in ["damped-oscillation", "damped-oscillation-2hz"] {
        let (cfg, out) = run(world, &knobs, &IDEAL_OUTPUT);
        let (f, z) = assigned(&cfg);
        let fits = fit_axes(&out.trace);
        for axis in 0..2 {
            let fit = fits[axis].expect("an oscillation to fit");
            println!(
                "{world} axis {axis}: fn {:.4} Hz (assigned {:.3}), ζ {:.4} (assigned {:.3})",
                fit.fn_hz, f[axis], fit.zeta, z[axis]
            );
            assert!(
                (fit.fn_hz / f[axis] - 1.0).abs() < 0.02,
                "{world} axis {axis}: fn {}",
                fit.fn_hz
            );
            assert!(
                (fit.zeta / z[axis] - 1.0).abs() < 0.05,
                "{world} axis {axis}: ζ {}",
                fit.zeta
            );
        }
    }
}

#[test]
fn paper_run_is_stable_and_keeps_the_frequency() {
    let (cfg, out) = run("damped-oscillation", &Knobs::default(), &[]);
    assert_eq!(cfg.sensing, Sensing::Encoders);
    let (f, _) = assigned(&cfg);
    // Stable: every channel finite, and the swing about X0 in the last second is well below
    // the swing in the first (it may settle anywhere inside the Coulomb friction band).
    for (name, col) in out.trace.names.iter().zip(&out.trace.data) {
        if name.starts_with(chn::CONTACT_POINT_M.entity) {
            continue; // NaN by design while nothing touches the arm
        }
        assert!(col.iter().all(|v| v.is_finite()), "{name} went non-finite");
    }
    for axis in [0, 1] {
        let tip = ch(&out, chn::TIP_POS_M.axis(axis));
        let x0 = ch(&out, chn::X0_M.axis(axis));
        let n = tip.len();
        let swing = |r: std::ops::Range<usize>| {
            let e: Vec<f64> = r.map(|k| tip[k] - x0[k]).collect();
            e.iter().cloned().fold(f64::MIN, f64::max) - e.iter().cloned().fold(f64::MAX, f64::min)
        };
        let (first, last) = (swing(0..n / 6), swing(n * 5 / 6..n));
        println!("paper run axis {axis}: peak-to-peak {first:.4} m in the first second, {last:.4} m in the last");
        assert!(
            last < 0.5 * first,
            "axis {axis}: swing {last} m at the end vs {first} m at the start"
        );
    }
    let fits = fit_axes(&out.trace);
    for axis in 0..2 {
        let fit = fits[axis].expect("an oscillation to fit");
        println!(
            "paper run axis {axis}: fn {:.4} Hz (assigned {:.3}), ζ {:.4}",
            fit.fn_hz, f[axis], fit.zeta
        );
        assert!(
            (fit.fn_hz / f[axis] - 1.0).abs() < 0.10,
            "axis {axis}: fn {}",
            fit.fn_hz
        );
    }
}

/// The paper chain's fitted fn and ζ per axis on the damped oscillation (a), as measured (see
/// docs/results.md), pinned. The tolerance is three times how far the fit moves when the
/// release point is moved by 1 nm (it shifts every encoder edge and every stick and slip),
/// and no less than the last digit pinned.
#[test]
fn paper_chain_is_pinned_to_its_measured_response() {
    let (_, out) = run("damped-oscillation", &Knobs::default(), &[]);
    let (_, nudged) = run(
        "damped-oscillation",
        &Knobs::default(),
        &["initial.tip_offset_m=[-0.029999999,0.03]"],
    );
    let (fits, fits_d) = (fit_axes(&out.trace), fit_axes(&nudged.trace));
    for axis in 0..2 {
        let (f, fd) = (fits[axis].expect("a fit"), fits_d[axis].expect("a fit"));
        let (fn_pin, zeta_pin) = PINNED[axis];
        let tol_f = (3.0 * (f.fn_hz - fd.fn_hz).abs()).max(5e-4);
        let tol_z = (3.0 * (f.zeta - fd.zeta).abs()).max(5e-4);
        println!(
            "paper axis {axis}: fn {:.5} Hz (pinned {fn_pin}, ±{tol_f:.5}), ζ {:.5} (pinned {zeta_pin}, ±{tol_z:.5}); nudged fn {:.5}, ζ {:.5}",
            f.fn_hz, f.zeta, fd.fn_hz, fd.zeta
        );
        assert!(
            (f.fn_hz - fn_pin).abs() <= tol_f,
            "axis {axis}: fn {} vs {fn_pin}",
            f.fn_hz
        );
        assert!(
            (f.zeta - zeta_pin).abs() <= tol_z,
            "axis {axis}: ζ {} vs {zeta_pin}",
            f.zeta
        );
    }
}

/// (fn Hz, ζ) per axis (y, z) of the paper chain on the identified model and the output chain, measured.
const PINNED: [(f64, f64); 2] = [(1.0359, 0.0950), (1.0434, 0.1037)];
