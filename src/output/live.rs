//! Live viewing: a run streamed to a rerun viewer while it simulates.
//!
//! `--spawn` starts the viewer (`rerun` on PATH) bound to 127.0.0.1 and streams to it over gRPC;
//! `--connect URL` streams to a viewer or server already running (`rerun+http://HOST:PORT/proxy`).
//! Nothing here listens on the network: the SDK only connects out, and a spawned viewer is told
//! `--bind 127.0.0.1`. The stream carries what the `.rrd` file carries, sent as the run goes
//! (a [`Stream`] pushing every 50 ms of simulated time); with `--realtime` each push waits until
//! wall time has caught up with simulated time, so the viewer shows the run at 1× speed. The
//! recording file is written as without a stream.

use super::rerun;
use super::rrd as record;
use super::stream::{self, Stream};
use super::RunRecording;
use std::time::Duration;

/// Where the live stream goes.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Target {
    /// Start a viewer on this port (127.0.0.1) and stream to it.
    /// Start a viewer on this port (127.0.0.1) and stream to it.
    Spawn {
        /// The viewer's port.
        port: u16,
    },
    /// Stream to `rerun+http://HOST:PORT/proxy`.
    Connect(String),
}

/// Why the live stream failed.
#[derive(Debug, thiserror::Error)]
pub enum LiveError {
    /// The `--connect` address is not a rerun URL.
    #[error("--connect {url}: {problem} (expected e.g. rerun+http://127.0.0.1:9876/proxy)")]
    Url {
        /// The address as given.
        url: String,
        /// What is wrong with it.
        problem: String,
    },
    /// The viewer could not be started.
    #[error("--spawn: {0}")]
    Spawn(String),
    /// The stream broke.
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

/// Opens the live stream with the recording's layout (`layout` gives each run's prefix, names
/// and environment; their data may be empty). It is a [`Stream`] pushing every 50 ms.
pub fn open(
    target: &Target,
    app: &str,
    description: &str,
    layout: &[RunRecording<'_>],
    realtime: bool,
) -> Result<Stream, LiveError> {
    let builder = record::builder(app);
    let blueprint = record::layout(app, layout).map_err(|e| LiveError::Stream(e.to_string()))?;
    let (rec, label) = match target {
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
            (rec, format!("viewer on 127.0.0.1:{port}"))
        }
        Target::Connect(url) => {
            check_url(url)?;
            check_listening(url)?;
            let rec = builder
                .connect_grpc_opts(url.clone())
                .map_err(|e| LiveError::Stream(format!("{url}: {e}")))?;
            (rec, url.clone())
        }
    };
    blueprint.send(&rec);
    Stream::new(
        stream::Sink::Open(rec),
        label,
        description,
        stream::LIVE_EVERY_NS,
        realtime,
    )
    .map_err(|e| LiveError::Stream(e.to_string()))
}
