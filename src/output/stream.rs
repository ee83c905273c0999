//! A recording written while the run simulates — to the `.rrd` file, and to a live viewer.
//!
//! All rerun work happens on one writer thread per stream: for a file it even opens the
//! recording itself (rerun's `save` spawns its threads and writes the blueprint, ~0.7 ms),
//! so the simulation thread never waits on rerun. The simulation thread only copies: every
//! [`Stream::push`] hands the scalar rows and scene frames recorded since the last one to the
//! writer, which logs them with one `send_columns` per entity (rerun's own threads then encode
//! and write them). Pushes come every `every_ns` of simulated time: 1 s for a file (large
//! chunks: `surface`'s file is 9 % larger than one written whole at the end), 50 ms for a
//! viewer (it updates at 20 Hz). With `realtime` a push then waits until the wall clock has
//! caught up with simulated time.
//!
//! A file stream writes `PATH.tmp` and renames it to `PATH` only in [`Stream::finish`], after
//! the writer has flushed and closed it; a stream dropped unfinished (an error on the way)
//! removes it, so no half-written recording is ever left under the final name.

use super::rerun;
use super::rrd as record;
use super::RunRecording;
use super::{tmp_path, RecordError};
use crate::channels::{self, SceneFrame, Trace};
use crate::params::Environment;
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// Push period of a file stream.
pub const FILE_EVERY_NS: u64 = 1_000_000_000;
/// Push period of a live stream.
pub const LIVE_EVERY_NS: u64 = 50_000_000;

/// What the writer thread is handed, in order.
enum Msg {
    /// A run's static set-up under its prefix; the batches after it belong to that run.
    Setup {
        prefix: String,
        env: Environment,
        names: Vec<String>,
        properties: Vec<(&'static str, String)>,
    },
    /// Rows and frames copied from the simulation.
    Batch {
        trace: Trace,
        frames: Vec<SceneFrame>,
    },
    /// What needs the whole run.
    Finish(record::Finish),
}

/// Where a writer's recording goes: a stream already open (to a viewer), or a file the
/// writer opens itself.
pub enum Sink {
    /// A stream to a viewer.
    Open(rerun::RecordingStream),
    /// A file, written to `tmp` and renamed when complete.
    File {
        /// The file's recording, not yet opened.
        builder: Box<rerun::RecordingStreamBuilder>,
        /// Where it is written until complete.
        tmp: PathBuf,
        /// The default blueprint, sent as soon as the file is open.
        layout: Box<record::Layout>,
    },
}

/// An open recording: where it goes, and the stream itself.
pub struct Stream {
    /// What the stream goes to, for messages: the file or the URL.
    label: String,
    tx: Option<mpsc::Sender<Msg>>,
    worker: Option<JoinHandle<Result<(), String>>>,
    every_ns: u64,
    next_push_ns: u64,
    realtime: bool,
    rows_sent: usize,
    frames_sent: usize,
    run_start: Instant,
    /// (temporary, final) paths of a file stream.
    file: Option<(PathBuf, PathBuf)>,
}

/// The part of `trace` in `rows` for the channels `keep` accepts.
fn slice(trace: &Trace, rows: std::ops::Range<usize>, keep: impl Fn(&str) -> bool) -> Trace {
    let (names, data) = trace
        .names
        .iter()
        .zip(&trace.data)
        .filter(|(n, _)| keep(n))
        .map(|(n, col)| (n.clone(), col[rows.clone()].to_vec()))
        .unzip();
    Trace {
        names,
        time_ns: trace.time_ns[rows].to_vec(),
        data,
    }
}

/// The writer thread: opens the sink, logs every message, then flushes and closes the
/// recording (a file's footer is written as it closes). The first error is kept and returned
/// at the end; later messages are drained unlogged.
fn write(sink: Sink, description: String, rx: mpsc::Receiver<Msg>) -> Result<(), String> {
    let rec = match sink {
        Sink::Open(rec) => rec,
        Sink::File {
            builder,
            tmp,
            layout,
        } => {
            let rec = builder.save(&tmp).map_err(|e| e.to_string())?;
            layout.send(&rec);
            rec
        }
    };
    let mut result = rec
        .log_static(
            channels::DESCRIPTION,
            &rerun::TextDocument::new(description),
        )
        .map_err(|e| e.to_string());
    // The run the batches belong to: set by each `Setup`.
    let (mut prefix, mut env) = (String::new(), Environment::default());
    for msg in rx {
        if result.is_err() {
            continue;
        }
        result = match msg {
            Msg::Setup {
                prefix: p,
                env: e,
                names,
                properties,
            } => {
                (prefix, env) = (p, e);
                record::log_setup(&rec, &prefix, &env, &names)
                    .and_then(|()| record::log_properties(&rec, &prefix, &properties))
            }
            Msg::Batch { trace, frames } => {
                record::log_scalars(&rec, &prefix, &trace, 0..trace.len(), |_| true)
                    .and_then(|()| record::log_scene(&rec, &prefix, &env, &frames))
            }
            Msg::Finish(f) => record::log_finish(&rec, &f),
        }
        .map_err(|e| e.to_string());
    }
    result?;
    rec.flush_with_timeout(Duration::from_secs(30))
        .map_err(|e| e.to_string())
}

impl Stream {
    /// A stream to `sink`, pushing every `every_ns`.
    pub fn new(
        sink: Sink,
        label: String,
        description: &str,
        every_ns: u64,
        realtime: bool,
    ) -> Result<Self, RecordError> {
        let (tx, rx) = mpsc::channel::<Msg>();
        let description = description.to_string();
        let worker = std::thread::Builder::new()
            .name("recording-writer".into())
            .spawn(move || write(sink, description, rx))
            .map_err(|e| RecordError::Rerun {
                path: label.clone(),
                message: e.to_string(),
            })?;
        Ok(Self {
            label,
            tx: Some(tx),
            worker: Some(worker),
            every_ns,
            next_push_ns: every_ns,
            realtime,
            rows_sent: 0,
            frames_sent: 0,
            run_start: Instant::now(),
            file: None,
        })
    }

    /// A recording file at `path` (written as `PATH.tmp` until [`Stream::finish`]), laid out
    /// for the runs of `layout`. Whether `PATH.tmp` can be created is checked here, before
    /// any run; the writer thread then opens it.
    pub fn to_file(
        path: &Path,
        app: &str,
        description: &str,
        layout: &[RunRecording<'_>],
    ) -> Result<Self, RecordError> {
        let tmp = tmp_path(path);
        std::fs::File::create(&tmp).map_err(|source| RecordError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let sink = Sink::File {
            builder: Box::new(record::builder(app)),
            tmp: tmp.clone(),
            layout: Box::new(record::layout(app, layout)?),
        };
        let mut s = match Self::new(
            sink,
            path.display().to_string(),
            description,
            FILE_EVERY_NS,
            false,
        ) {
            Ok(s) => s,
            Err(e) => {
                let _ = std::fs::remove_file(&tmp);
                return Err(e);
            }
        };
        s.file = Some((tmp, path.to_path_buf()));
        Ok(s)
    }

    fn err(&self, message: String) -> RecordError {
        RecordError::Rerun {
            path: self.label.clone(),
            message,
        }
    }

    /// Hands `msg` to the writer; if it has stopped, its error.
    fn send(&mut self, msg: Msg) -> Result<(), RecordError> {
        let sent = match &self.tx {
            Some(tx) => tx.send(msg).is_ok(),
            None => return Err(self.err("the stream is finished".into())),
        };
        if sent {
            return Ok(());
        }
        // The writer only stops early on an error: report that one.
        self.tx = None;
        let why = match self.worker.take().map(JoinHandle::join) {
            Some(Ok(Err(m))) => m,
            Some(Err(_)) => "the recording writer panicked".into(),
            _ => "the recording writer stopped".into(),
        };
        Err(self.err(why))
    }

    /// Starts one run's part (one case) under its prefix, with its static set-up and its
    /// properties (its data may still be empty).
    pub fn begin_run(&mut self, run: &RunRecording<'_>) -> Result<(), RecordError> {
        self.rows_sent = 0;
        self.frames_sent = 0;
        self.next_push_ns = self.every_ns;
        self.run_start = Instant::now();
        self.send(Msg::Setup {
            prefix: run.prefix.clone(),
            env: *run.env,
            names: run.trace.names.clone(),
            properties: run.properties.clone(),
        })
    }

    /// The push period of this stream, ns of simulated time.
    pub fn every_ns(&self) -> u64 {
        self.every_ns
    }

    /// Called as the run goes, at simulated time `t_ns` of a run ending at `end_ns`, with what
    /// it has recorded so far: once `every_ns` has passed since the last push, hands the rows
    /// and frames recorded since to the writer (then, with `realtime`, waits for the wall
    /// clock). The rows of the run's last period go with [`Stream::end_run`].
    pub fn push(
        &mut self,
        t_ns: u64,
        end_ns: u64,
        trace: &Trace,
        scene: &[SceneFrame],
    ) -> Result<(), RecordError> {
        if t_ns < self.next_push_ns || t_ns >= end_ns {
            return Ok(());
        }
        self.next_push_ns = t_ns + self.every_ns;
        let batch = Msg::Batch {
            trace: slice(trace, self.rows_sent..trace.len(), |_| true),
            frames: scene[self.frames_sent..].to_vec(),
        };
        let (rows, frames) = (trace.len(), scene.len());
        self.send(batch)?;
        self.rows_sent = rows;
        self.frames_sent = frames;
        self.pace(t_ns);
        Ok(())
    }

    /// With `realtime`, waits until the run's wall time has caught up with `t_ns` of
    /// simulated time.
    fn pace(&self, t_ns: u64) {
        if self.realtime {
            let sim_elapsed = Duration::from_nanos(t_ns);
            let wall = self.run_start.elapsed();
            if sim_elapsed > wall {
                std::thread::sleep(sim_elapsed - wall);
            }
        }
    }

    /// Ends a run's part: the rows after the last push, the channels computed after the run
    /// (`theory/…`, `analysis/…`) for the rows already sent, then the whole paths and plots.
    pub fn end_run(&mut self, run: &RunRecording<'_>) -> Result<(), RecordError> {
        let tr = run.trace;
        // The run's last period, paced like the pushes before it.
        self.pace(tr.time_ns.last().map_or(0, |&t| t.max(0) as u64));
        let sent = self.rows_sent.min(tr.len());
        let rest = Msg::Batch {
            trace: slice(tr, sent..tr.len(), |_| true),
            frames: run.scene[self.frames_sent.min(run.scene.len())..].to_vec(),
        };
        self.send(rest)?;
        let theory = |n: &str| {
            n.starts_with(channels::THEORY_PREFIX) || n.starts_with(channels::ANALYSIS_PREFIX)
        };
        if sent > 0 && tr.names.iter().any(|n| theory(n)) {
            let theory = Msg::Batch {
                trace: slice(tr, 0..sent, theory),
                frames: Vec::new(),
            };
            self.send(theory)?;
        }
        self.rows_sent = tr.len();
        self.frames_sent = run.scene.len();
        self.send(Msg::Finish(record::finish_of(run)))
    }

    /// No more runs: the writer logs what it has, then flushes and closes the recording in
    /// the background. [`Stream::finish`] waits for it.
    pub fn close(&mut self) {
        self.tx = None;
    }

    /// Waits for the writer to log, flush and close everything, then (for a file) renames
    /// `PATH.tmp` to `PATH`.
    pub fn finish(mut self) -> Result<(), RecordError> {
        self.close();
        let written = match self.worker.take().map(JoinHandle::join) {
            Some(Ok(r)) => r.map_err(|m| self.err(m)),
            Some(Err(_)) => Err(self.err("the recording writer panicked".into())),
            None => Err(self.err("the recording writer stopped".into())),
        };
        written?;
        if let Some((tmp, path)) = self.file.take() {
            std::fs::rename(&tmp, &path).map_err(|source| RecordError::Io {
                path: path.display().to_string(),
                source,
            })?;
        }
        Ok(())
    }
}

impl Drop for Stream {
    fn drop(&mut self) {
        // Unfinished: stop the writer and remove the partial file.
        self.tx = None;
        if let Some(w) = self.worker.take() {
            let _ = w.join();
        }
        if let Some((tmp, _)) = self.file.take() {
            let _ = std::fs::remove_file(tmp);
        }
    }
}

/// Writes the recording of one or more finished runs (cases side by side): the same writer as a
/// run streamed while it simulates ([`Stream`]), fed each run whole.
pub fn write_rrd(
    path: &Path,
    app: &str,
    description: &str,
    runs: &[RunRecording<'_>],
) -> Result<(), RecordError> {
    start_rrd(path, app, description, runs)?.finish()
}

/// [`write_rrd`] without the wait: the runs are handed to the writer thread, which writes and
/// closes the file in the background; [`Stream::finish`] waits for it and
/// renames the file into place.
pub fn start_rrd(
    path: &Path,
    app: &str,
    description: &str,
    runs: &[RunRecording<'_>],
) -> Result<Stream, RecordError> {
    let mut file = Stream::to_file(path, app, description, runs)?;
    for run in runs {
        file.begin_run(run)?;
        file.end_run(run)?;
    }
    file.close();
    Ok(file)
}
