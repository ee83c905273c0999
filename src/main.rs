//! `ddarm`: the command line. It parses the arguments and hands them to [`commands`], each of
//! which calls the `ddarm` library and prints.

use anyhow::{bail, Result};
use clap::{Parser, Subcommand};
mod commands;

use commands::{run::LiveArgs, Common};
use ddarm::{Knobs, Sensing};
use std::path::PathBuf;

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
    /// encoders (the default; `paper` is read as it): encoder-derived estimates only; reference:
    /// the plant's true state (a labelled check); force-sensor: the true tip force as F̂ (a bound).
    #[arg(long, value_enum, global = true)]
    sensing: Option<Sensing>,
    /// Control period in seconds.
    #[arg(long, global = true)]
    control_period: Option<f64>,
    /// Coulomb friction off in plant and model.
    #[arg(long, global = true)]
    no_coulomb: bool,
    /// The controller's model is the plant's own numbers (labelled a perfect-model run).
    #[arg(long, global = true)]
    perfect_model: bool,
    /// Only these cases of the world, e.g. --case paper,improved (a run, `bench`); an unknown
    /// name is an error that lists the world's cases.
    #[arg(
        long = "case",
        value_name = "NAME[,NAME…]",
        value_delimiter = ',',
        global = true
    )]
    case: Vec<String>,
    /// Override any world key, e.g. --set rates.steps_per_control=4 (repeatable).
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
    /// Identify the plant of a world and write the model file a world can name as
    /// `model.file`: on a 3-DOF or URDF arm its base parameters, armature and friction on a
    /// designed Fourier excitation (`chain`, their default); on the 2-DOF arm by least squares on
    /// an exciting trajectory (its default), or the paper's way (virtual-spring releases,
    /// (A10)/(A11)).
    Identify {
        /// `chain` (models/identified-dd3.toml, models/identified-<urdf>.toml), `least-squares`
        /// (models/identified.toml) or `paper` (models/identified-paper.toml); default: the
        /// arm's (`chain` on a 3-DOF or URDF arm, `least-squares` on the 2-DOF arm).
        #[arg(long, value_enum)]
        method: Option<commands::identify::Method>,
        /// Model file to write (default: the method's own, above).
        #[arg(long)]
        model_out: Option<PathBuf>,
    },
    /// Real-time factor of every world (or the named ones): full pipeline with recording.
    Bench {
        /// Worlds to measure (default: all; a world with cases on its first case), or `WORLD:CASE`
        /// for one case (`collision:low_impedance-improved`).
        worlds: Vec<String>,
        /// Simulated seconds per world (default: each world's duration).
        #[arg(long)]
        duration: Option<f64>,
        /// Also: cost against duration (10 s → 100 s), physics steps and encoder resolution,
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
        /// Draw only these figures (fig6, fig7, fig8, fig9, fig10-11, fig13, limit-step,
        /// limit-contact, limit-rigid, limit-coulomb, trajectory, controllable-space,
        /// least-energy, identification, chain-identification, detection); all by default.
        #[arg(long, value_delimiter = ',')]
        only: Vec<String>,
        /// Run only these cases of the chosen figures' worlds (figures that draw cases only).
        #[arg(long, value_delimiter = ',')]
        case: Vec<String>,
    },
    /// Run a world over a grid of parameters in parallel: one recording per run and one
    /// summary table (CSV); or write the grid as a Slurm job array (--slurm DIR).
    Sweep(Box<commands::sweep::SweepCli>),
    /// Appendix 5's impedance-controllable space of a world: the torque ratio over the
    /// workspace (CSV, PNG heat map, recording) and where the world's path leaves it.
    ControllableSpace(commands::space::SpaceCli),
    /// Appendix 5 (2): the path between a world's two points, in its time, that needs the least
    /// actuator energy (Nelder–Mead on a sine series); --write puts it in the world file.
    LeastEnergy(commands::energy::EnergyCli),
    /// The world's plant integrated open loop (no contacts, no dry friction) over a grid of
    /// physics steps and solver substeps, passive and under the world's own torques, for
    /// tests/xcheck/accuracy.py (MuJoCo on the same arm; docs/performance.md). --duration sets
    /// the simulated seconds (default 10).
    Accuracy {
        /// Where arm.urdf, sequence.csv and rapier.csv go.
        #[arg(long, default_value = "recordings/accuracy")]
        out_dir: PathBuf,
        /// Steps from the control period down to control period / 2^K.
        #[arg(long, default_value_t = 6)]
        halvings: u32,
    },
    /// Write the world's plant arm as URDF (inertials, limits, damping and friction), and with
    /// --states N the model's M, RNEA, gravity, tip Jacobian and regressor at N random states
    /// (JSON).
    Export {
        /// The URDF file to write.
        #[arg(long)]
        urdf: PathBuf,
        /// Also write the model's dynamics at this many random states.
        #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
        states: Option<u32>,
        /// Where the states go (default: the URDF's path with `.states.json`).
        #[arg(long)]
        states_out: Option<PathBuf>,
    },
}

fn main() -> std::process::ExitCode {
    if let Err(e) = real_main() {
        eprintln!("error: {e:#}");
        if e.is::<commands::slurm::Incomplete>() {
            return std::process::ExitCode::from(1);
        }
        return std::process::ExitCode::from(2);
    }
    std::process::ExitCode::SUCCESS
}

fn real_main() -> Result<()> {
    let cli = Cli::parse();
    commands::stop_on_interrupt();
    if cli.command.is_some() && (cli.spawn || cli.connect.is_some() || cli.realtime) {
        bail!("--spawn, --connect and --realtime stream a world's run (`ddarm --world NAME --spawn`); the subcommands do not stream");
    }
    if cli.list {
        commands::list();
        return Ok(());
    }
    let common = Common {
        world: cli.world.clone(),
        out: cli.out.clone(),
        csv: cli.csv.clone(),
        sets: cli.set.clone(),
        cases: cli.case.clone(),
        knobs: Knobs {
            duration_s: cli.duration,
            sensing: cli.sensing,
            control_period_s: cli.control_period,
            no_coulomb: cli.no_coulomb,
            perfect_model: cli.perfect_model,
            allow_saturation: cli.allow_saturation,
        },
        quiet: cli.quiet,
    };
    match cli.command {
        Some(Command::Bench {
            worlds,
            duration,
            scaling,
            repeat,
        }) => commands::bench::run(&common, &worlds, duration, repeat, scaling),
        Some(Command::Figures {
            out_dir,
            only,
            case,
        }) => commands::figures::run(&out_dir, &only, &case),
        Some(Command::Sweep(sweep)) => commands::sweep::main(&common, &sweep),
        Some(Command::ControllableSpace(space)) => commands::space::run(&common, &space),
        Some(Command::LeastEnergy(e)) => commands::energy::run(&common, &e),
        Some(Command::Export {
            urdf,
            states,
            states_out,
        }) => {
            let out = states_out.unwrap_or_else(|| urdf.with_extension("states.json"));
            let states = states.map(|n| (n as usize, out.as_path()));
            commands::export::run(&common, &urdf, states)
        }
        Some(Command::Accuracy { out_dir, halvings }) => {
            commands::accuracy::run(&common, &out_dir, halvings)
        }
        Some(Command::Identify { method, model_out }) => {
            commands::identify::run(&common, method, model_out.as_deref())
        }
        None => {
            let live = LiveArgs {
                spawn: cli.spawn,
                spawn_port: cli.spawn_port,
                connect: cli.connect.clone(),
                realtime: cli.realtime,
            };
            commands::run::run(&common, &live)
        }
    }
}
