//! `ddarm identify`: identifies a world's plant ([`ddarm::identification`]), prints each
//! parameter against the plant's, writes the model file and a recording of the runs and the fit.

use super::Common;
use ddarm::chain_identification::{identify_chain, report_chain, write_model_chain, ChainRun};
use ddarm::experiment::recording;
pub use ddarm::identification::Method;
use ddarm::identification::{
    identify, identify_least_squares, report, report_ls, write_model, write_model_ls, JointRun,
    LsRun,
};
use ddarm::input::World;
use ddarm::output::check_writable;
use ddarm::output::stream::write_rrd;
use ddarm::output::{Plot2D, RunRecording};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// `ddarm identify`: identifies the plant of `common.world` (default `free-swing-friction`)
/// by `method`, prints the fit against the truth, writes the model file (the method's own
/// default unless `model_out` names one) and a recording of the runs.
pub fn run(
    common: &Common,
    method: Option<Method>,
    model_out: Option<&Path>,
) -> anyhow::Result<()> {
    let name = common
        .world
        .clone()
        .unwrap_or_else(|| "free-swing-friction".into());
    let path = World::resolve(&name)?;
    let world_name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let arm = World::load(&path, &common.sets)?.spec.arm;
    let method = method.unwrap_or_else(|| Method::default_for(arm.kind));
    let model_out = model_out.map_or_else(
        || PathBuf::from(method.default_model_file(&arm)),
        Path::to_path_buf,
    );
    let out_path = common.out.clone().unwrap_or_else(|| {
        PathBuf::from("recordings").join(format!("identify-{world_name}-{}.rrd", method.name()))
    });
    check_writable(&out_path)?;
    check_writable(&model_out)?;
    let t0 = Instant::now();
    match method {
        Method::Paper => {
            let runs = identify(&path, &common.sets, &common.knobs)?;
            let sim_s: f64 = runs.iter().map(|r| r.cfg.duration_ns as f64 * 1e-9).sum();
            println!(
                "identify   plant of {} by the paper's method — {:.0} s simulated in {:.2} s wall",
                path.display(),
                sim_s,
                t0.elapsed().as_secs_f64()
            );
            print!("{}", report(&runs));
            write_paper_recording(&out_path, &world_name, &runs)?;
            write_model(&model_out, &world_name, &runs)?;
        }
        Method::LeastSquares => {
            let r = identify_least_squares(&path, &common.sets, &common.knobs)?;
            println!(
                "identify   plant of {} by least squares — {:.0} s simulated in {:.2} s wall",
                path.display(),
                r.cfg.duration_ns as f64 * 1e-9,
                t0.elapsed().as_secs_f64()
            );
            print!("{}", report_ls(&r));
            write_ls_recording(&out_path, &world_name, &r)?;
            write_model_ls(&model_out, &world_name, &r)?;
        }
        Method::Chain => {
            let r = identify_chain(&path, &common.sets, &common.knobs)?;
            println!(
                "identify   plant of {} on its chain — 2 × {:.0} s simulated (fit, validation) in {:.2} s wall",
                path.display(),
                r.fitted.cfg.duration_ns as f64 * 1e-9,
                t0.elapsed().as_secs_f64()
            );
            print!("{}", report_chain(&r));
            write_chain_recording(&out_path, &world_name, &r)?;
            write_model_chain(&model_out, &world_name, &r)?;
        }
    }
    println!("model      {}", model_out.display());
    println!(
        "recording  {}; view with: rerun {}",
        out_path.display(),
        out_path.display()
    );
    Ok(())
}

/// The paper method's recording: both releases, and the (A10) fit of each.
fn write_paper_recording(
    out_path: &Path,
    world_name: &str,
    runs: &[JointRun],
) -> anyhow::Result<()> {
    let recs: Vec<RunRecording<'_>> = runs
        .iter()
        .map(|r| {
            let f = &r.fit;
            let xmax = f.pairs.iter().fold(0.0_f64, |a, p| a.max(p.0));
            let prefix = format!("joint{}/", r.joint);
            let mut rec = recording(&r.cfg, &prefix, &r.out.trace, &r.out.scene);
            rec.plots = vec![Plot2D {
                entity: "identify/double_amplitude".into(),
                points: f.pairs.iter().map(|p| [p.0 as f32, p.1 as f32]).collect(),
                line: [0.0, xmax]
                    .iter()
                    .map(|&x| [x as f32, (f.slope * x + f.intercept) as f32])
                    .collect(),
            }];
            rec
        })
        .collect();
    write_rrd(
        out_path,
        &format!("identify-{world_name}"),
        "Identification: virtual-spring releases of joint 2 (link 2 alone) and joint 3 (joint 2 held); identify/double_amplitude plots X_k against X_{k+1} with the (A10) line",
        &recs,
    )?;
    Ok(())
}

/// The least-squares method's recording: the exciting run, and per joint the friction each
/// window measured against its mean rate, with the fitted D v + Cf sgn v.
fn write_ls_recording(out_path: &Path, world_name: &str, r: &LsRun) -> anyhow::Result<()> {
    // On the 3-DOF arm the exciting run and joint 1's release side by side.
    let prefix = if r.axis1.is_some() { "excitation/" } else { "" };
    let mut rec = recording(&r.cfg, prefix, &r.out.trace, &r.out.scene);
    let p = r.fit.params;
    rec.plots = [
        (0usize, p[1].value, p[2].value),
        (1, p[4].value, p[5].value),
    ]
    .into_iter()
    .map(|(j, d, cf)| {
        let vmax = r
            .fit
            .points
            .iter()
            .fold(0.0_f64, |a, w| a.max(w.rate_rad_s[j].abs()));
        Plot2D {
            entity: format!("identify/joint{}/friction", j + 2),
            points: r
                .fit
                .points
                .iter()
                .map(|w| [w.rate_rad_s[j] as f32, w.friction_nm[j] as f32])
                .collect(),
            line: [(-vmax, -1.0), (0.0, -1.0), (0.0, 1.0), (vmax, 1.0)]
                .iter()
                .map(|&(v, sg)| [v as f32, (d * v + cf * sg) as f32])
                .collect(),
        }
    })
    .collect();
    write_rrd(
        out_path,
        &format!("identify-{world_name}"),
        "Identification by least squares: both joints excited; identify/jointN/friction plots each window's friction torque against its mean rate, with the fitted D v + Cf sgn v (on the 3-DOF arm, joint 1's virtual-spring release beside it)",
        &std::iter::once(rec)
            .chain(r.axis1.as_ref().map(|a| recording(&a.cfg, "joint1/", &a.out.trace, &a.out.scene)))
            .collect::<Vec<_>>(),
    )?;
    Ok(())
}

/// The chain identification's recording: the exciting run and the validation run side by
/// side, and per joint the validation's window-mean torque against the identified model's
/// prediction (`identify/jointN/validation`: points are (applied, predicted), the line y = x).
fn write_chain_recording(out_path: &Path, world_name: &str, r: &ChainRun) -> anyhow::Result<()> {
    let mut fitted = recording(
        &r.fitted.cfg,
        "excitation/",
        &r.fitted.out.trace,
        &r.fitted.out.scene,
    );
    let val = recording(
        &r.validation.cfg,
        "validation/",
        &r.validation.out.trace,
        &r.validation.out.scene,
    );
    let rows = &r.validation.rows;
    let x = controllers::regressor::identification_parameters(&r.identified);
    let pred = &rows.a * &x;
    let n = rows.dof;
    fitted.plots = (0..n)
        .map(|j| {
            let pts: Vec<[f32; 2]> = (j..rows.b.len())
                .step_by(n)
                .map(|i| {
                    [
                        (rows.b[i] / rows.half_s) as f32,
                        (pred[i] / rows.half_s) as f32,
                    ]
                })
                .collect();
            let m = pts.iter().fold(0.0f32, |a, p| a.max(p[0].abs()));
            Plot2D {
                entity: format!("identify/joint{}/validation", j + 1),
                points: pts,
                line: vec![[-m, -m], [m, m]],
            }
        })
        .collect();
    write_rrd(
        out_path,
        &format!("identify-{world_name}"),
        "Chain identification: the exciting run (fitted) and the validation run (another trajectory, never fitted); identify/jointN/validation plots each validation window's applied mean torque against the identified model's prediction, with y = x",
        &[fitted, val],
    )?;
    Ok(())
}
