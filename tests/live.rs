//! Live viewing fails loudly, before anything runs, when it cannot stream: `--realtime` without a
//! stream, a malformed `--connect` URL, nothing listening at the URL, no `rerun` to `--spawn`.
//! (The stream itself is checked end to end in `.ci/run`, against a `rerun` receiver.)

use std::process::Command;

/// Runs ddarm with `args` (and `--out OUT` when given), PATH replaced by `path_env` if given.
fn ddarm_out(
    args: &[&str],
    out: Option<&std::path::Path>,
    path_env: Option<&str>,
) -> (i32, String) {
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_ddarm"));
    cmd.args(args).current_dir(env!("CARGO_MANIFEST_DIR"));
    if let Some(o) = out {
        cmd.arg("--out").arg(o);
    }
    if let Some(p) = path_env {
        cmd.env("PATH", p);
    }
    let out = cmd.output().expect("ddarm runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn out_path(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("ddarm-live-{}-{name}.rrd", std::process::id()))
}

#[test]
fn realtime_needs_a_stream() {
    let out = out_path("rt");
    let (code, err) = ddarm_out(
        &[
            "--world",
            "free-swing",
            "--duration",
            "0.1",
            "--quiet",
            "--realtime",
        ],
        Some(&out),
        None,
    );
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--realtime") && err.contains("--spawn"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn a_malformed_url_is_refused_with_the_expected_form() {
    for (url, what) in [
        ("http://127.0.0.1:9876/proxy", "scheme"),
        ("rerun+http://127.0.0.1:9876", "/proxy"),
        ("rerun+http://127.0.0.1/proxy", "port"),
        ("rerun+http://127.0.0.1:99999/proxy", "port number"),
    ] {
        let out = out_path("url");
        let (code, err) = ddarm_out(
            &[
                "--world",
                "free-swing",
                "--duration",
                "0.1",
                "--quiet",
                "--connect",
                url,
            ],
            Some(&out),
            None,
        );
        assert_eq!(code, 2, "{url}: {err}");
        assert!(err.contains(url) && err.contains(what), "{url}: {err}");
        assert!(err.contains("rerun+http://127.0.0.1:9876/proxy"), "{err}");
        assert!(!out.exists(), "{url}: a recording was written");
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
    let out = out_path("none");
    let t0 = std::time::Instant::now();
    let (code, err) = ddarm_out(
        &[
            "--world",
            "free-swing",
            "--duration",
            "0.1",
            "--quiet",
            "--connect",
            &url,
        ],
        Some(&out),
        None,
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("nothing accepts connections"), "{err}");
    assert!(t0.elapsed().as_secs() < 30);
    assert!(!out.exists());
}

#[test]
fn spawn_without_a_viewer_on_path_says_how_to_get_one() {
    let empty = std::env::temp_dir().join(format!("ddarm-empty-path-{}", std::process::id()));
    std::fs::create_dir_all(&empty).unwrap();
    let out = out_path("spawn");
    let (code, err) = ddarm_out(
        &[
            "--world",
            "free-swing",
            "--duration",
            "0.1",
            "--quiet",
            "--spawn",
        ],
        Some(&out),
        Some(empty.to_str().unwrap()),
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--spawn") && err.contains("rerun"), "{err}");
    assert!(!out.exists());
}

#[test]
fn live_flags_belong_to_a_world_run() {
    let (code, err) = ddarm_out(
        &["--connect", "rerun+http://127.0.0.1:9876/proxy", "bench"],
        None,
        None,
    );
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("subcommands do not stream"), "{err}");
}
