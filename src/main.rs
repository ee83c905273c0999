//! `ddarm`: run a world headless, write its recording, print a summary.

use anyhow::{bail, Context, Result};
use clap::{Parser, Subcommand, ValueEnum};
use ddarm::config::{Knobs, RunConfig};
use ddarm::world::{list_worlds, Sensing, World};
use ddarm::{live, record, run, stream};
use indicatif::{ProgressBar, ProgressStyle};
use std::path::{Path, PathBuf};
use std::time::Instant;

#[derive(Clone, Copy, Debug, ValueEnum)]
enum SensingArg {
    Paper,
    Reference,
}

#[derive(Parser, Debug)]
#[command(
    name = "ddarm",
    about = "Sensorless impedance control of a direct-drive arm, simulated (Tachi et al.)"
)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    /// World name from worlds/ or a path to a world file.
    #[arg(long, global = true)]
    world: Option<String>,
    /// List the worlds with their one-line descriptions.
    #[arg(long, global = true)]
    list: bool,
    /// Recording path (default recordings/<world>.rrd).
    #[arg(long, global = true)]
    out: Option<PathBuf>,
    /// Also write the scalar channels as CSV.
    #[arg(long, global = true)]
    csv: Option<PathBuf>,
    /// Simulated duration, overriding the world's.
    #[arg(long, global = true)]
    duration: Option<f64>,
    /// paper: encoder-derived estimates only; reference: the plant's true state (a labelled check).
    #[arg(long, value_enum, global = true)]
    sensing: Option<SensingArg>,
    /// Control period in seconds.
    #[arg(long, global = true)]
    control_period: Option<f64>,
    /// Coulomb friction off in plant and model.
    #[arg(long, global = true)]
    no_coulomb: bool,
    /// Override any world key, e.g. --set rates.substeps=4 (repeatable).
    #[arg(long = "set", value_name = "KEY=VALUE", global = true)]
    set: Vec<String>,
    /// Run even if the planned path needs more torque than an actuator has (the run records
    /// `plant/joint*/saturated` and counts it in the summary).
    #[arg(long, global = true)]
    allow_saturation: bool,
    /// No progress bar.
    #[arg(long, global = true)]
    quiet: bool,
    /// Start the rerun viewer (`rerun` on PATH, listening on 127.0.0.1 only) and stream the run
    /// to it while it simulates. The recording file is written as usual.
    #[arg(long, conflicts_with = "connect")]
    spawn: bool,
    /// Port of the viewer `--spawn` starts.
    #[arg(long, default_value_t = 9876, value_name = "PORT")]
    spawn_port: u16,
    /// Stream the run while it simulates to a running viewer or server, e.g.
    /// rerun+http://127.0.0.1:9876/proxy (start one with `rerun --bind 127.0.0.1`).
    #[arg(long, value_name = "URL")]
    connect: Option<String>,
    /// Pace the live stream to real time: one simulated second per wall second.
    #[arg(long)]
    realtime: bool,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Identify the plant of a world the paper's way (virtual-spring releases, (A10)/(A11))
    /// and write the model file a world can name as `model.file`.
    Identify {
        /// Model file to write.
        #[arg(long, default_value = "models/identified.toml")]
        model_out: PathBuf,
    },
    /// Real-time factor of every world (or the named ones): full pipeline with recording.
    Bench {
        /// Worlds to measure (default: all).
        worlds: Vec<String>,
        /// Simulated seconds per world (default: each world's duration).
        #[arg(long)]
        duration: Option<f64>,
        /// Also: cost against duration (10 s → 100 s), physics substeps and encoder resolution,
        /// and the peak memory of a 60 s run, on the first world named.
        #[arg(long)]
        scaling: bool,
        /// Measurements per world (each a full run and its bare-physics replay, back to back);
        /// the one with the median overhead is shown.
        #[arg(long, default_value_t = 5, value_parser = clap::value_parser!(u32).range(1..))]
        repeat: u32,
    },
    /// Run the paper's experiments and redraw Figs. 6–11 and 13 as PNG, each with its ideal or
    /// theoretical curve.
    Figures {
        /// Where the PNGs go.
        #[arg(long, default_value = "docs/figures")]
        out_dir: PathBuf,
    },
    /// Run a world over a grid of parameters in parallel: one recording per run and one
    /// summary table (CSV).
    Sweep {
        /// KEY=V1,V2,… (a world key and its values, as for --set); repeat for a grid.
        #[arg(long = "grid", value_name = "KEY=V1,V2,...", required = true)]
        grid: Vec<String>,
        /// Where the recordings and summary.csv go.
        #[arg(long, default_value = "recordings/sweep")]
        out_dir: PathBuf,
        /// Parallel runs (default: every core).
        #[arg(long)]
        jobs: Option<usize>,
        /// No recordings, only the table.
        #[arg(long)]
        no_recordings: bool,
    },
}

fn knobs(cli: &Cli) -> Knobs {
    Knobs {
        duration_s: cli.duration,
        sensing: cli.sensing.map(|s| match s {
            SensingArg::Paper => Sensing::Paper,
            SensingArg::Reference => Sensing::Reference,
        }),
        control_period_s: cli.control_period,
        no_coulomb: cli.no_coulomb,
        allow_saturation: cli.allow_saturation,
    }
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

fn run_one(cli: &Cli, name: &str) -> Result<()> {
    let path = World::resolve(name)?;
    let worlds = World::load_cases(&path, &cli.set)?;
    let cfgs = worlds
        .iter()
        .map(|w| RunConfig::from_world(w, &knobs(cli)))
        .collect::<Result<Vec<_>, _>>()?;
    let cases: Vec<Option<String>> = worlds
        .iter()
        .map(|w| w.case.as_ref().map(|c| c.name.clone()))
        .collect();
    let world_name = worlds.first().map(|w| w.name.clone()).unwrap_or_default();
    let out_path = cli
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("recordings").join(format!("{world_name}.rrd")));
    record::check_writable(&out_path)?;
    if let Some(csv) = &cli.csv {
        for c in &cases {
            record::check_writable(&case_csv(csv, c.as_deref()))?;
        }
    }
    let description = worlds
        .first()
        .map(|w| w.spec.description.clone())
        .unwrap_or_default();
    let prefixes: Vec<String> = cases
        .iter()
        .map(|c| c.as_ref().map(|c| format!("{c}/")).unwrap_or_default())
        .collect();
    let traces = stream::layout_traces(&cfgs);
    let layout = stream::layout(&cfgs, &traces, &prefixes);
    let mut live = open_live(cli, &world_name, &description, &layout)?;
    let mut file = stream::Stream::to_file(&out_path, &world_name, &description, &layout)?;
    let t_run = Instant::now();
    let mut outs = Vec::new();
    for ((cfg, case), prefix) in cfgs.iter().zip(&cases).zip(&prefixes) {
        let bar = if cli.quiet {
            ProgressBar::hidden()
        } else {
            let b = ProgressBar::new(cfg.duration_ns);
            b.set_style(
                ProgressStyle::with_template(
                    "{msg} [{bar:40}] {percent:>3}% sim time, {elapsed} wall",
                )
                .context("progress template")?
                .progress_chars("=> "),
            );
            b.set_message(match case {
                Some(c) => format!("{}/{c}", cfg.name),
                None => cfg.name.clone(),
            });
            b
        };
        let mut streams: Vec<&mut stream::Stream> = vec![&mut file];
        if let Some(l) = live.as_mut() {
            streams.push(l);
        }
        let out = stream::simulate_streamed(cfg, prefix, &mut streams, |t| bar.set_position(t))?;
        bar.finish_and_clear();
        let stop = out.fault.is_some();
        outs.push(out);
        if stop {
            break;
        }
    }
    if let Some(l) = live {
        l.finish()?;
    }
    let t0 = Instant::now();
    file.finish()?;
    let wall_s = t_run.elapsed().as_secs_f64();
    if let Some(csv) = &cli.csv {
        for (out, case) in outs.iter().zip(&cases) {
            record::write_csv(&case_csv(csv, case.as_deref()), &out.trace)?;
        }
    }
    for ((cfg, out), w) in cfgs.iter().zip(&outs).zip(&worlds) {
        if let Some(c) = &w.case {
            println!("case       {} — {}", c.name, c.description);
        }
        print!("{}", run::summary(cfg, out));
    }
    if cases.len() > 1 {
        let reports: Vec<_> = cfgs
            .iter()
            .zip(&outs)
            .map(|(cfg, out)| run::collision_report(cfg, out))
            .collect();
        if let [Some(a), Some(b)] = reports.as_slice() {
            println!(
                "compare    peak swing {} {:.4} rad vs {} {:.4} rad (ratio {:.2}); momentum {:.4} vs {:.4} N·s",
                cases[0].as_deref().unwrap_or("?"),
                a.peak_swing_rad,
                cases[1].as_deref().unwrap_or("?"),
                b.peak_swing_rad,
                a.peak_swing_rad / b.peak_swing_rad,
                a.momentum_n_s,
                b.momentum_n_s
            );
        }
    }
    println!(
        "recording  {} (streamed while simulating; {:.3} s to finish after the last step, {:.3} s wall for everything); view with: rerun {}",
        out_path.display(),
        t0.elapsed().as_secs_f64(),
        wall_s,
        out_path.display()
    );
    if let Some(csv) = &cli.csv {
        for c in cases.iter().take(outs.len()) {
            println!("csv        {}", case_csv(csv, c.as_deref()).display());
        }
    }
    if let Some((f, case)) = outs
        .iter()
        .zip(&cases)
        .find_map(|(o, c)| o.fault.as_ref().map(|f| (f, c)))
    {
        bail!(
            "{}{}: {f}; the recording up to there is {}",
            world_name,
            case.as_ref().map(|c| format!("/{c}")).unwrap_or_default(),
            out_path.display()
        );
    }
    Ok(())
}

/// The live stream `--spawn` / `--connect` ask for, opened with the recording's layout.
fn open_live(
    cli: &Cli,
    app: &str,
    description: &str,
    layout: &[record::RunRecording<'_>],
) -> Result<Option<stream::Stream>> {
    let target = match (&cli.connect, cli.spawn) {
        (Some(url), _) => live::Target::Connect(url.clone()),
        (None, true) => live::Target::Spawn {
            port: cli.spawn_port,
        },
        (None, false) => {
            if cli.realtime {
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
        cli.realtime,
    )?))
}

/// One measurement of a world: the full run's wall time, its stage split and the
/// recording's finishing time, and the bare-physics replay of the same run.
struct Measured {
    wall_s: f64,
    write_s: f64,
    timing: ddarm::sim::Timing,
    bare_s: f64,
}

fn bench(cli: &Cli, worlds: &[String], duration: Option<f64>, repeat: u32) -> Result<()> {
    let names: Vec<String> = if worlds.is_empty() {
        list_worlds().into_iter().map(|(n, _)| n).collect()
    } else {
        worlds.to_vec()
    };
    let dir = std::env::temp_dir().join(format!("ddarm-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir).with_context(|| format!("{}: cannot create", dir.display()))?;
    println!(
        "each world measured {repeat}× (a full run with its recording, then bare physics \
         replaying it); the row is the measurement with the median overhead"
    );
    println!(
        "{:<24} {:>8} {:>9} {:>10} {:>9} {:>9} {:>9} {:>9} {:>10} {:>9} {:>13}",
        "world",
        "sim s",
        "wall s",
        "RTF",
        "physics",
        "sensors",
        "control",
        "record",
        "bare RTF",
        "overhead",
        "(min–max)"
    );
    for name in &names {
        // A world with cases is measured on its first case.
        let world = first_case(&World::resolve(name)?, &cli.set)?;
        let mut k = knobs(cli);
        k.duration_s = duration.or(k.duration_s);
        let cfg = RunConfig::from_world(&world, &k)?;
        let mut all = Vec::new();
        for r in 0..repeat {
            // A fresh file each time, as a user's first run writes it (replacing the last
            // measurement's file would make this one pay for freeing that one).
            let rrd = dir.join(format!("{name}-{r}.rrd"));
            let t0 = Instant::now();
            let (out, write_s) = recorded_run(&cfg, &rrd, name)?;
            let wall_s = t0.elapsed().as_secs_f64();
            let bare_s = run::bare_physics(&cfg, &out.trace)?.as_secs_f64();
            let _ = std::fs::remove_file(&rrd);
            all.push(Measured {
                wall_s,
                write_s,
                timing: out.timing,
                bare_s,
            });
        }
        let overhead = |m: &Measured| m.wall_s / m.bare_s - 1.0;
        all.sort_by(|a, b| overhead(a).total_cmp(&overhead(b)));
        let m = &all[all.len() / 2];
        let (lo, hi) = (overhead(&all[0]), overhead(&all[all.len() - 1]));
        let sim_s = cfg.duration_ns as f64 * 1e-9;
        let t = m.timing;
        let wall = m.wall_s;
        println!(
            "{:<24} {:>8.2} {:>9.3} {:>9.1}× {:>8.1}% {:>8.1}% {:>8.1}% {:>8.1}% {:>9.1}× {:>8.0}% {:>13}",
            name,
            sim_s,
            wall,
            sim_s / wall,
            100.0 * t.physics.as_secs_f64() / wall,
            100.0 * t.sensors.as_secs_f64() / wall,
            100.0 * t.control.as_secs_f64() / wall,
            100.0 * (t.recording.as_secs_f64() + m.write_s) / wall,
            sim_s / m.bare_s,
            100.0 * overhead(m),
            format!("({:.0}–{:.0} %)", 100.0 * lo, 100.0 * hi),
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(())
}

/// One run as a user's: its recording streamed to `rrd` while it simulates. Returns the output
/// and the seconds spent finishing the file after the last step.
fn recorded_run(cfg: &RunConfig, rrd: &Path, app: &str) -> Result<(ddarm::sim::RunOutput, f64)> {
    let cfgs = std::slice::from_ref(cfg);
    let traces = stream::layout_traces(cfgs);
    let layout = stream::layout(cfgs, &traces, &[String::new()]);
    let mut file = stream::Stream::to_file(rrd, app, &cfg.description, &layout)?;
    let out = stream::simulate_streamed(cfg, "", &mut [&mut file], |_| {})?;
    let tw = Instant::now();
    file.finish()?;
    Ok((out, tw.elapsed().as_secs_f64()))
}

/// Peak resident memory of this process so far (VmHWM), KiB.
fn peak_rss_kib() -> u64 {
    run::proc_status_kib("VmHWM").unwrap_or(0)
}

/// The first run of a world file (its first case, for a world with cases).
fn first_case(path: &Path, sets: &[String]) -> Result<World> {
    World::load_cases(path, sets)?
        .into_iter()
        .next()
        .context("world with no runs")
}

/// Wall time of the full pipeline (with the recording written) for `world` with `sets`.
fn timed_run(cli: &Cli, world: &str, duration: f64, sets: &[String]) -> Result<f64> {
    let mut all = cli.set.clone();
    all.extend(sets.iter().cloned());
    let w = first_case(&World::resolve(world)?, &all)?;
    let mut k = knobs(cli);
    k.duration_s = Some(duration);
    let cfg = RunConfig::from_world(&w, &k)?;
    let rrd = std::env::temp_dir().join(format!("ddarm-scaling-{}.rrd", std::process::id()));
    let t0 = Instant::now();
    recorded_run(&cfg, &rrd, world)?;
    let wall = t0.elapsed().as_secs_f64();
    let _ = std::fs::remove_file(&rrd);
    Ok(wall)
}

fn bench_scaling(cli: &Cli, world: &str) -> Result<()> {
    println!("\nscaling of `{world}` (full pipeline, recording written):");
    let before = peak_rss_kib();
    let w = timed_run(cli, world, 60.0, &[])?;
    println!(
        "  a 60 s run: {w:.3} s wall; peak RSS of this process {} KiB (was {before} KiB before it)",
        peak_rss_kib()
    );
    let (a, b) = (
        timed_run(cli, world, 10.0, &[])?,
        timed_run(cli, world, 100.0, &[])?,
    );
    println!(
        "  duration   10 s: {a:.3} s wall; 100 s: {b:.3} s wall; ratio {:.2} for 10× the time",
        b / a
    );
    // Physics steps per 2 ms control period × Rapier's internal solver substeps per step.
    for (sub, iters) in [(8u32, 1u32), (4, 1), (2, 1), (1, 8), (1, 4), (1, 2)] {
        let w = timed_run(
            cli,
            world,
            10.0,
            &[
                format!("rates.substeps={sub}"),
                format!("rates.solver_iterations={iters}"),
                "rates.record_period_s=0.002".into(),
            ],
        )?;
        println!(
            "  {sub} step(s) of {} µs × {iters} solver substep(s) ({} µs integration step): {w:.3} s wall for 10 s, {:.1}×",
            2000 / sub,
            2000 / (sub * iters),
            10.0 / w
        );
    }
    for ppr in [8000u32, 80_000] {
        let w = timed_run(cli, world, 10.0, &[format!("sensors.pulses_per_rev={ppr}")])?;
        println!(
            "  encoders {ppr} p/r: {w:.3} s wall for 10 s, {:.1}×",
            10.0 / w
        );
    }
    Ok(())
}

/// The cartesian product of the grid's values, as --set lists.
fn grid_points(grid: &[String]) -> Result<Vec<Vec<String>>> {
    let mut points: Vec<Vec<String>> = vec![Vec::new()];
    for g in grid {
        let (key, values) = g
            .split_once('=')
            .with_context(|| format!("--grid `{g}`: expected KEY=V1,V2,..."))?;
        // Split on commas outside brackets so array values like [1.0,2.0] survive.
        let mut vals = Vec::new();
        let (mut depth, mut cur) = (0i32, String::new());
        for c in values.chars() {
            match c {
                '[' | '{' => depth += 1,
                ']' | '}' => depth -= 1,
                ',' if depth == 0 => {
                    vals.push(std::mem::take(&mut cur));
                    continue;
                }
                _ => {}
            }
            cur.push(c);
        }
        vals.push(cur);
        if vals.iter().any(String::is_empty) {
            bail!("--grid `{g}`: an empty value");
        }
        points = points
            .into_iter()
            .flat_map(|p| {
                vals.iter().map(move |v| {
                    let mut q = p.clone();
                    q.push(format!("{key}={v}"));
                    q
                })
            })
            .collect();
    }
    Ok(points)
}

fn sweep(
    cli: &Cli,
    grid: &[String],
    out_dir: &Path,
    jobs: Option<usize>,
    recordings: bool,
) -> Result<()> {
    use rayon::prelude::*;
    let name = cli.world.clone().context("sweep needs --world NAME")?;
    let path = World::resolve(&name)?;
    let points = grid_points(grid)?;
    // Check every point before running any.
    let mut cfgs = Vec::new();
    for p in &points {
        let mut sets = cli.set.clone();
        sets.extend(p.iter().cloned());
        let w = first_case(&path, &sets)?;
        cfgs.push((p.clone(), RunConfig::from_world(&w, &knobs(cli))?));
    }
    std::fs::create_dir_all(out_dir)
        .with_context(|| format!("{}: cannot create", out_dir.display()))?;
    let table = out_dir.join("summary.csv");
    record::check_writable(&table)?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.unwrap_or(0))
        .build()
        .context("thread pool")?;
    let t0 = Instant::now();
    type Row = (Vec<(&'static str, f64)>, f64, Option<stream::Stream>);
    let mut results: Vec<Result<Row>> = pool.install(|| {
        cfgs.par_iter()
            .enumerate()
            .map(|(i, (_, cfg))| -> Result<Row> {
                // Each recording is handed to its writer whole once the run is over (one
                // chunk per entity: in a sweep both cores simulate, so the writers' total work
                // counts), and written in the background while the next run simulates.
                let out = run::simulate(cfg, |_| {})?;
                let file = if recordings {
                    let run = record::RunRecording {
                        prefix: String::new(),
                        env: &cfg.env,
                        trace: &out.trace,
                        scene: &out.scene,
                        plots: Vec::new(),
                    };
                    Some(record::start_rrd(
                        &out_dir.join(format!("{name}-{i:03}.rrd")),
                        &format!("{name}-{i:03}"),
                        &cfg.description,
                        std::slice::from_ref(&run),
                    )?)
                } else {
                    None
                };
                Ok((run::summary_fields(cfg, &out), out.wall.as_secs_f64(), file))
            })
            .collect()
    });
    for r in &mut results {
        let file = r.as_mut().ok().and_then(|(_, _, f)| f.take());
        if let Some(Err(e)) = file.map(stream::Stream::finish) {
            *r = Err(e.into());
        }
    }
    let elapsed = t0.elapsed().as_secs_f64();
    let mut csv = String::new();
    let keys: Vec<String> = grid
        .iter()
        .filter_map(|g| g.split_once('=').map(|(k, _)| k.to_string()))
        .collect();
    let mut header_done = false;
    let mut busy = 0.0;
    for (i, ((p, _), r)) in cfgs.iter().zip(&results).enumerate() {
        let (fields, wall, _) = r
            .as_ref()
            .map_err(|e| anyhow::anyhow!("run {i} ({}): {e:#}", p.join(" ")))?;
        busy += wall;
        if !header_done {
            csv.push_str("run");
            for k in &keys {
                csv.push_str(&format!(",{k}"));
            }
            for (k, _) in fields {
                csv.push_str(&format!(",{k}"));
            }
            csv.push('\n');
            header_done = true;
        }
        csv.push_str(&format!("{i}"));
        for s in p {
            let v = s.split_once('=').map_or("", |(_, v)| v);
            csv.push_str(&format!(",\"{}\"", v.replace('"', "'")));
        }
        for (_, v) in fields {
            csv.push_str(&format!(",{v}"));
        }
        csv.push('\n');
    }
    let tmp = out_dir.join("summary.csv.tmp");
    std::fs::write(&tmp, csv).with_context(|| format!("{}: cannot write", tmp.display()))?;
    std::fs::rename(&tmp, &table).with_context(|| format!("{}: cannot write", table.display()))?;
    println!(
        "sweep      {} runs of {name} in {elapsed:.2} s wall on {} threads; the simulations alone took {busy:.2} s between them ({:.2}× the wall time)",
        cfgs.len(),
        pool.current_num_threads(),
        busy / elapsed
    );
    println!("table      {}", table.display());
    if recordings {
        println!("recordings {}/{name}-NNN.rrd", out_dir.display());
    }
    Ok(())
}

fn identify(cli: &Cli, model_out: &Path) -> Result<()> {
    let name = cli
        .world
        .clone()
        .unwrap_or_else(|| "free-swing-friction".into());
    let path = World::resolve(&name)?;
    let world_name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let out_path = cli
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("recordings").join(format!("identify-{world_name}.rrd")));
    record::check_writable(&out_path)?;
    record::check_writable(model_out)?;
    let t0 = Instant::now();
    let runs = ddarm::identify::identify(&path, &cli.set, &knobs(cli))?;
    let sim_s: f64 = runs.iter().map(|r| r.cfg.duration_ns as f64 * 1e-9).sum();
    println!(
        "identify   plant of {} — {:.0} s simulated in {:.2} s wall",
        path.display(),
        sim_s,
        t0.elapsed().as_secs_f64()
    );
    print!("{}", ddarm::identify::report(&runs));
    let recs: Vec<record::RunRecording<'_>> = runs
        .iter()
        .map(|r| {
            let f = &r.fit;
            let xmax = f.pairs.iter().fold(0.0_f64, |a, p| a.max(p.0));
            record::RunRecording {
                prefix: format!("joint{}/", r.joint),
                env: &r.cfg.env,
                trace: &r.out.trace,
                scene: &r.out.scene,
                plots: vec![record::Plot2D {
                    entity: "identify/double_amplitude".into(),
                    points: f.pairs.iter().map(|p| [p.0 as f32, p.1 as f32]).collect(),
                    line: [0.0, xmax]
                        .iter()
                        .map(|&x| [x as f32, (f.slope * x + f.intercept) as f32])
                        .collect(),
                }],
            }
        })
        .collect();
    record::write_rrd(
        &out_path,
        &format!("identify-{world_name}"),
        "Identification: virtual-spring releases of joint 2 (link 2 alone) and joint 3 (joint 2 held); identify/double_amplitude plots X_k against X_{k+1} with the (A10) line",
        &recs,
    )?;
    ddarm::identify::write_model(model_out, &world_name, &runs)?;
    println!("model      {}", model_out.display());
    println!(
        "recording  {}; view with: rerun {}",
        out_path.display(),
        out_path.display()
    );
    Ok(())
}

fn main() -> std::process::ExitCode {
    match real_main() {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::from(2)
        }
    }
}

fn real_main() -> Result<()> {
    let cli = Cli::parse();
    // Ctrl-C stops the run at the next physics step; what was simulated is recorded. A second
    // Ctrl-C quits at once.
    let _ = ctrlc::set_handler(|| {
        if ddarm::sim::INTERRUPT.swap(true, std::sync::atomic::Ordering::Relaxed) {
            std::process::exit(130);
        }
    });
    if cli.command.is_some() && (cli.spawn || cli.connect.is_some() || cli.realtime) {
        bail!("--spawn, --connect and --realtime stream a world's run (`ddarm --world NAME --spawn`); the subcommands do not stream");
    }
    if cli.list {
        for (name, desc) in list_worlds() {
            println!("{name:<24} {desc}");
        }
        return Ok(());
    }
    match &cli.command {
        Some(Command::Bench {
            worlds,
            duration,
            scaling,
            repeat,
        }) => {
            bench(&cli, worlds, *duration, *repeat)?;
            if *scaling {
                let w = worlds.first().map_or("collision", String::as_str);
                bench_scaling(&cli, w)?;
            }
            return Ok(());
        }
        Some(Command::Figures { out_dir }) => {
            let t0 = Instant::now();
            for f in ddarm::figures::write_all(out_dir)? {
                println!("{:<28} {}", f.title, f.file.display());
                for n in &f.notes {
                    println!("    {n}");
                }
            }
            println!("figures written in {:.1} s", t0.elapsed().as_secs_f64());
            return Ok(());
        }
        Some(Command::Sweep {
            grid,
            out_dir,
            jobs,
            no_recordings,
        }) => return sweep(&cli, grid, out_dir, *jobs, !*no_recordings),
        Some(Command::Identify { model_out }) => return identify(&cli, model_out),
        None => {}
    }
    let Some(name) = cli.world.clone() else {
        let names: Vec<_> = list_worlds().into_iter().map(|(n, _)| n).collect();
        bail!(
            "no world given: use --world NAME (one of: {}) or --list",
            names.join(", ")
        );
    };
    run_one(&cli, &name)
}
