//! `ddarm --world NAME`: every case of a world, side by side in one recording streamed to its
//! file (and to a live viewer with `--spawn` / `--connect`) while it simulates, an optional CSV
//! per case, and the one-screen summary.

use super::Common;
use anyhow::{bail, Context, Result};
use ddarm::analysis::compare::{comparison, CaseRun};
use ddarm::analysis::report::{case_summary, provenance_lines, summary_provenance};
use ddarm::experiment::{layout, layout_traces, simulate_streamed, Experiment};
use ddarm::input::list_worlds;
use ddarm::outcome::RunOutput;
use ddarm::output::live::{self, Target};
use ddarm::output::stream::Stream;
use ddarm::output::RunRecording;
use ddarm::output::{check_writable, csv::write_csv};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Where a live stream goes, from `--spawn` / `--connect` / `--realtime`.
#[derive(Clone, Debug, Default)]
pub struct LiveArgs {
    pub spawn: bool,
    pub spawn_port: u16,
    pub connect: Option<String>,
    pub realtime: bool,
}

/// The CSV path of one case: `out.csv` → `out.CASE.csv`.
fn case_csv(csv: &Path, case: Option<&str>) -> PathBuf {
    match case {
        None => csv.to_path_buf(),
        Some(c) => {
            let stem = csv
                .file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let ext = csv
                .extension()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_else(|| "csv".into());
            csv.with_file_name(format!("{stem}.{c}.{ext}"))
        }
    }
}

/// Runs the world `common.world` as the user asked.
pub fn run(common: &Common, live: &LiveArgs) -> Result<()> {
    let Some(name) = &common.world else {
        let names: Vec<_> = list_worlds().into_iter().map(|(n, _)| n).collect();
        bail!(
            "no world given: use --world NAME (one of: {}) or --list",
            names.join(", ")
        );
    };
    let exp = Experiment::open_cases(name, &common.sets, &common.knobs, &common.cases)?;
    let out_path = common
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("recordings").join(format!("{}.rrd", exp.name)));
    check_writable(&out_path)?;
    if let Some(csv) = &common.csv {
        for c in &exp.cases {
            check_writable(&case_csv(csv, c.name.as_deref()))?;
        }
    }
    let cfgs = exp.configs();
    let prefixes = exp.prefixes();
    let traces = layout_traces(&cfgs);
    let layout = layout(&cfgs, &traces, &prefixes);
    let mut live = open_live(live, &exp.name, &exp.description, &layout)?;
    let mut file = Stream::to_file(&out_path, &exp.name, &exp.description, &layout)?;
    let t_run = Instant::now();
    let outs = simulate_cases(common, &exp, &mut file, live.as_mut())?;
    if let Some(l) = live {
        l.finish()?;
    }
    let t0 = Instant::now();
    file.finish()?;
    let wall_s = t_run.elapsed().as_secs_f64();
    if let Some(csv) = &common.csv {
        for (out, case) in outs.iter().zip(&exp.cases) {
            write_csv(&case_csv(csv, case.name.as_deref()), &out.trace)?;
        }
    }
    report(&exp, &outs);
    println!(
        "recording  {} (streamed while simulating; {:.3} s to finish after the last step, {:.3} s wall for everything); view with: rerun {}",
        out_path.display(),
        t0.elapsed().as_secs_f64(),
        wall_s,
        out_path.display()
    );
    if let Some(csv) = &common.csv {
        for c in exp.cases.iter().take(outs.len()) {
            println!("csv        {}", case_csv(csv, c.name.as_deref()).display());
        }
    }
    for (o, c) in outs.iter().zip(&exp.cases) {
        if let (Some(f), Some(e), Ok(())) = (&o.fault, c.expected_fault(), c.check_fault(o)) {
            println!(
                "fault      {}/{}: {f} — expected ({e}): the case is a failure shown on purpose (expect_fault)",
                exp.name,
                c.name.as_deref().unwrap_or("")
            );
        }
    }
    if let Some((why, case)) = outs
        .iter()
        .zip(&exp.cases)
        .find_map(|(o, c)| c.check_fault(o).err().map(|why| (why, c)))
    {
        bail!(
            "{}{}: {why}; the recording up to there is {}",
            exp.name,
            case.name
                .as_ref()
                .map(|c| format!("/{c}"))
                .unwrap_or_default(),
            out_path.display()
        );
    }
    Ok(())
}

/// Simulates the cases in turn into the file (and live) stream; stops after a case that
/// faulted.
fn simulate_cases(
    common: &Common,
    exp: &Experiment,
    file: &mut Stream,
    mut live: Option<&mut Stream>,
) -> Result<Vec<RunOutput>> {
    let mut outs = Vec::new();
    for case in &exp.cases {
        let bar = progress_bar(common.quiet, case.cfg.duration_ns, case.label())?;
        let mut streams: Vec<&mut Stream> = vec![&mut *file];
        if let Some(l) = live.as_deref_mut() {
            streams.push(l);
        }
        let out = simulate_streamed(&case.cfg, &case.prefix(), &mut streams, |t| {
            bar.set_position(t)
        })?;
        bar.finish_and_clear();
        let stop = case.check_fault(&out).is_err();
        outs.push(out);
        if stop {
            break;
        }
    }
    Ok(outs)
}

fn progress_bar(quiet: bool, duration_ns: u64, label: String) -> Result<ProgressBar> {
    if quiet {
        return Ok(ProgressBar::hidden());
    }
    let b = ProgressBar::new(duration_ns);
    b.set_style(
        ProgressStyle::with_template("{msg} [{bar:40}] {percent:>3}% sim time, {elapsed} wall")
            .context("progress template")?
            .progress_chars("=> "),
    );
    b.set_message(label);
    Ok(b)
}

/// What the cases share, once; each case's summary with what it does not share; then the
/// cases side by side with their torque.
fn report(exp: &Experiment, outs: &[RunOutput]) {
    let Some(first) = exp.cases.first() else {
        return;
    };
    let fields: Vec<Vec<(&str, String)>> = exp
        .cases
        .iter()
        .map(|c| summary_provenance(&c.cfg))
        .collect();
    let shared: Vec<&str> = fields[0]
        .iter()
        .filter(|(k, v)| {
            fields
                .iter()
                .all(|f| f.iter().any(|(k2, v2)| k2 == k && v2 == v))
        })
        .map(|(k, _)| *k)
        .collect();
    println!("world      {} — {}", first.cfg.name, first.cfg.description);
    if exp.cases.len() > 1 {
        let not_shared: Vec<&str> = fields[0]
            .iter()
            .map(|(k, _)| *k)
            .filter(|k| !shared.contains(k))
            .collect();
        print!("{}", provenance_lines(&first.cfg, &not_shared));
    }
    for (case, out) in exp.cases.iter().zip(outs) {
        if let Some(c) = &case.name {
            println!("case       {} — {}", c, case.description);
        }
        let skip: &[&str] = if exp.cases.len() > 1 { &shared } else { &[] };
        print!("{}", provenance_lines(&case.cfg, skip));
        print!("{}", case_summary(&case.cfg, out));
    }
    if exp.cases.len() > 1 {
        let rows: Vec<CaseRun<'_>> = exp
            .cases
            .iter()
            .zip(outs)
            .map(|(case, out)| CaseRun {
                name: case.name.as_deref().unwrap_or("?"),
                cfg: &case.cfg,
                out,
            })
            .collect();
        print!("{}", comparison(&rows));
    }
}

/// The live stream `--spawn` / `--connect` ask for, opened with the recording's layout.
fn open_live(
    args: &LiveArgs,
    app: &str,
    description: &str,
    layout: &[RunRecording<'_>],
) -> Result<Option<Stream>> {
    let target = match (&args.connect, args.spawn) {
        (Some(url), _) => Target::Connect(url.clone()),
        (None, true) => Target::Spawn {
            port: args.spawn_port,
        },
        (None, false) => {
            if args.realtime {
                bail!("--realtime paces a live stream: use it with --spawn or --connect URL");
            }
            return Ok(None);
        }
    };
    Ok(Some(live::open(
        &target,
        app,
        description,
        layout,
        args.realtime,
    )?))
}
