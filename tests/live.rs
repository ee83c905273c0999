//! Live viewing fails loudly, before anything runs, when it cannot stream: `--realtime` without a
//! stream, a malformed `--connect` URL, nothing listening at the URL, no `rerun` to `--spawn`.
//! (The stream itself is checked end to end in `.ci/run`, against a `rerun` receiver.)

use std::process::Command;

/// Runs a 0.1 s free swing with `live_args`, PATH replaced by `path_env` if given; asserts it
/// exits with code 2 and leaves no recording. Returns its stderr.
fn refused(name: &str, live_args: &[&str], path_env: Option<&str>) -> String {
    let out = std::env::temp_dir().join(format!("ddarm-live-{}-{name}.rrd", std::process::id()));
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_ddarm"));
    cmd.args(["--world", "free-swing", "--duration", "0.1", "--quiet"])
        .args(live_args)
        .arg("--out")
        .arg(&out)
        .current_dir(env!("CARGO_MANIFEST_DIR"));
    if let Some(p) = path_env {
        cmd.env("PATH", p);
    }
    let run = cmd.output().expect("ddarm runs");
    let err = String::from_utf8_lossy(&run.stderr).into_owned();
    assert_eq!(run.status.code(), Some(2), "{live_args:?}: {err}");
    assert!(!out.exists(), "{live_args:?}: a recording was written");
    err
}

#[test]
fn realtime_needs_a_stream() {
    let err = refused("rt", &["--realtime"], None);
    assert!(
        err.contains("--realtime") && err.contains("--spawn"),
        "{err}"
    );
}

#[test]
fn a_malformed_url_is_refused_with_the_expected_form() {
    for (url, what) in [
        ("http://127.0.0.1:9876/proxy", "scheme"),
        ("rerun+http://127.0.0.1:9876", "/proxy"),
        ("rerun+http://127.0.0.1/proxy", "port"),
        ("rerun+http://127.0.0.1:99999/proxy", "port number"),
    ] {
        let err = refused("url", &["--connect", url], None);
        assert!(err.contains(url) && err.contains(what), "{url}: {err}");
        assert!(err.contains("rerun+http://127.0.0.1:9876/proxy"), "{err}");
    }
}

#[test]
fn nothing_listening_is_an_error_not_a_hang() {
    // A port that was free a moment ago.
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free port")
        .port();
    let url = format!("rerun+http://127.0.0.1:{port}/proxy");
    let t0 = std::time::Instant::now();
    let err = refused("none", &["--connect", &url], None);
    assert!(err.contains("nothing accepts connections"), "{err}");
    assert!(t0.elapsed().as_secs() < 30);
}

#[test]
fn spawn_without_a_viewer_on_path_says_how_to_get_one() {
    let empty = std::env::temp_dir().join(format!("ddarm-empty-path-{}", std::process::id()));
    std::fs::create_dir_all(&empty).unwrap();
    let err = refused("spawn", &["--spawn"], Some(empty.to_str().unwrap()));
    assert!(err.contains("--spawn") && err.contains("rerun"), "{err}");
}

#[test]
fn live_flags_belong_to_a_world_run() {
    let run = Command::new(env!("CARGO_BIN_EXE_ddarm"))
        .args(["--connect", "rerun+http://127.0.0.1:9876/proxy", "bench"])
        .current_dir(env!("CARGO_MANIFEST_DIR"))
        .output()
        .expect("ddarm runs");
    let err = String::from_utf8_lossy(&run.stderr);
    assert_eq!(run.status.code(), Some(2), "{err}");
    assert!(err.contains("subcommands do not stream"), "{err}");
}
