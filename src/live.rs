//! Live viewing: a run streamed to a rerun viewer while it simulates.
//!
//! `--spawn` starts the viewer (`rerun` on PATH) bound to 127.0.0.1 and streams to it over gRPC;
//! `--connect URL` streams to a viewer or server already running (`rerun+http://HOST:PORT/proxy`).
//! Nothing here listens on the network: the SDK only connects out, and a spawned viewer is told
//! `--bind 127.0.0.1`. The stream carries what the `.rrd` file carries, sent as the run goes:
//! every [`Live::push`] sends the scalar rows and scene frames recorded since the last one (one
//! `send_columns` per entity), and with `--realtime` then sleeps until wall time has caught up
//! with simulated time, so the viewer shows the run at 1× speed. The recording file is still
//! written whole at the end, as without a stream.

use crate::config::Environment;
use crate::record::{self, RunRecording};
use crate::sim::Simulation;
use std::time::{Duration, Instant};

/// Where the live stream goes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Target {
    /// Start a viewer on this port (127.0.0.1) and stream to it.
    Spawn { port: u16 },
    /// Stream to `rerun+http://HOST:PORT/proxy`.
    Connect(String),
}

#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    #[error("--connect {url}: {problem} (expected e.g. rerun+http://127.0.0.1:9876/proxy)")]
    Url { url: String, problem: String },
    #[error("--spawn: {0}")]
    Spawn(String),
    #[error("live stream: {0}")]
    Stream(String),
}

/// Checks a `--connect` address before anything runs.
pub fn check_url(url: &str) -> Result<(), LiveError> {
    let bad = |problem: &str| LiveError::Url {
        url: url.to_string(),
        problem: problem.to_string(),
    };
    let rest = url
        .strip_prefix("rerun+http://")
        .or_else(|| url.strip_prefix("rerun+https://"))
        .or_else(|| url.strip_prefix("rerun://"))
        .ok_or_else(|| bad("the scheme must be rerun+http://, rerun+https:// or rerun://"))?;
    let (host_port, path) = rest.split_once('/').unwrap_or((rest, ""));
    if path != "proxy" {
        return Err(bad(
            "the path must be /proxy (a viewer's or server's proxy endpoint)",
        ));
    }
    let Some((host, port)) = host_port.rsplit_once(':') else {
        return Err(bad("give the port, HOST:PORT"));
    };
    if host.is_empty() {
        return Err(bad("the host is empty"));
    }
    port.parse::<u16>()
        .map_err(|_| bad(&format!("`{port}` is not a port number")))?;
    Ok(())
}

/// Checks that something accepts connections at the URL's HOST:PORT (within 2 s): rerun's gRPC
/// client would otherwise wait for it for ever.
fn check_listening(url: &str) -> Result<(), LiveError> {
    use std::net::{TcpStream, ToSocketAddrs};
    let host_port = url
        .split_once("://")
        .map_or(url, |(_, rest)| rest)
        .split('/')
        .next()
        .unwrap_or_default();
    let not_there = |why: String| {
        LiveError::Url {
        url: url.to_string(),
        problem: format!(
            "nothing accepts connections at {host_port} ({why}); start a viewer there with `rerun --bind 127.0.0.1 --port PORT`, or use --spawn"
        ),
    }
    };
    let addrs: Vec<_> = host_port
        .to_socket_addrs()
        .map_err(|e| not_there(e.to_string()))?
        .collect();
    let mut last = String::from("no address");
    for addr in addrs {
        match TcpStream::connect_timeout(&addr, Duration::from_secs(2)) {
            Ok(_) => return Ok(()),
            Err(e) => last = e.to_string(),
        }
    }
    Err(not_there(last))
}

/// An open live stream.
pub struct Live {
    rec: rerun::RecordingStream,
    realtime: bool,
    prefix: String,
    env: Environment,
    rows_sent: usize,
    frames_sent: usize,
    run_start: Instant,
}

impl Live {
    /// Opens the stream with the recording's layout (`layout` gives each run's prefix, names and
    /// environment; their data may be empty).
    pub fn open(
        target: &Target,
        app: &str,
        description: &str,
        layout: &[RunRecording<'_>],
        realtime: bool,
    ) -> Result<Self, LiveError> {
        let builder = rerun::RecordingStreamBuilder::new(record::application_id(app))
            .recording_name(app.to_string())
            .with_default_blueprint(record::blueprint(layout));
        let rec = match target {
            Target::Spawn { port } => {
                let opts = rerun::SpawnOptions {
                    port: *port,
                    wait_for_bind: true,
                    extra_args: vec!["--bind".into(), "127.0.0.1".into()],
                    ..Default::default()
                };
                let rec = builder
                    .spawn_opts(&opts)
                    .map_err(|e| LiveError::Spawn(e.to_string()))?;
                // A viewer that could not start (no display, say) leaves nothing to stream to.
                check_listening(&format!("rerun+http://127.0.0.1:{port}/proxy")).map_err(|_| {
                    LiveError::Spawn(format!(
                        "the viewer it started is not listening on 127.0.0.1:{port} (see its output above; no display?)"
                    ))
                })?;
                rec
            }
            Target::Connect(url) => {
                check_url(url)?;
                check_listening(url)?;
                builder
                    .connect_grpc_opts(url.clone())
                    .map_err(|e| LiveError::Stream(format!("{url}: {e}")))?
            }
        };
        rec.log_static(
            "description",
            &rerun::TextDocument::new(description.to_string()),
        )
        .map_err(|e| LiveError::Stream(e.to_string()))?;
        Ok(Self {
            rec,
            realtime,
            prefix: String::new(),
            env: Environment::default(),
            rows_sent: 0,
            frames_sent: 0,
            run_start: Instant::now(),
        })
    }

    /// Starts one run's part (one case): its static set-up, under `prefix`.
    pub fn begin_run(
        &mut self,
        prefix: &str,
        env: &Environment,
        names: &[String],
    ) -> Result<(), LiveError> {
        self.prefix = prefix.to_string();
        self.env = env.clone();
        self.rows_sent = 0;
        self.frames_sent = 0;
        self.run_start = Instant::now();
        record::log_setup(&self.rec, prefix, env, names)
            .map_err(|e| LiveError::Stream(e.to_string()))
    }

    /// Sends what `sim` recorded since the last push; with `--realtime`, then waits until the
    /// wall clock has caught up with simulated time.
    pub fn push(&mut self, sim: &Simulation) -> Result<(), LiveError> {
        let Some((trace, scene)) = sim.recorded() else {
            return Ok(());
        };
        let err = |e: rerun::RecordingStreamError| LiveError::Stream(e.to_string());
        record::log_scalars(
            &self.rec,
            &self.prefix,
            trace,
            self.rows_sent..trace.len(),
            |_| true,
        )
        .map_err(err)?;
        record::log_scene(
            &self.rec,
            &self.prefix,
            &self.env,
            &scene[self.frames_sent..],
        )
        .map_err(err)?;
        self.rows_sent = trace.len();
        self.frames_sent = scene.len();
        if self.realtime {
            let sim_elapsed = Duration::from_nanos(sim.t_ns());
            let wall = self.run_start.elapsed();
            if sim_elapsed > wall {
                std::thread::sleep(sim_elapsed - wall);
            }
        }
        Ok(())
    }

    /// Ends a run's part: the rows after the last push, the channels computed after the run
    /// (`theory/…`), the whole paths and plots.
    pub fn end_run(&mut self, run: &RunRecording<'_>) -> Result<(), LiveError> {
        let err = |e: rerun::RecordingStreamError| LiveError::Stream(e.to_string());
        let sent = self.rows_sent;
        record::log_scalars(
            &self.rec,
            &self.prefix,
            run.trace,
            sent..run.trace.len(),
            |_| true,
        )
        .map_err(err)?;
        record::log_scalars(
            &self.rec,
            &self.prefix,
            run.trace,
            0..sent.min(run.trace.len()),
            |e| e.starts_with("theory/"),
        )
        .map_err(err)?;
        record::log_scene(
            &self.rec,
            &self.prefix,
            &self.env,
            &run.scene[self.frames_sent.min(run.scene.len())..],
        )
        .map_err(err)?;
        record::log_finish(&self.rec, run).map_err(err)
    }

    /// Flushes the stream (waits up to 10 s for the viewer to take it).
    pub fn close(self) -> Result<(), LiveError> {
        self.rec
            .flush_with_timeout(Duration::from_secs(10))
            .map_err(|e| LiveError::Stream(e.to_string()))
    }
}
