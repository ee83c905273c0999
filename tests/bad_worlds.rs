//! Malformed worlds: every file in `tests/fixtures/bad-worlds/` (its first line says
//! `# expect: TEXT`) exits with code 2 and a message naming the file and TEXT (the key, or the
//! parser's words), panics nowhere and leaves no recording behind.

use std::process::Command;

#[test]
fn every_bad_world_is_refused_with_a_clear_message() {
    let dir =
        std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/bad-worlds");
    let out_dir = std::env::temp_dir().join(format!("ddarm-bad-worlds-{}", std::process::id()));
    std::fs::create_dir_all(&out_dir).expect("temp dir");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .expect("fixtures")
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 25, "{} bad worlds", files.len());
    let mut failures = Vec::new();
    for f in &files {
        let text = std::fs::read_to_string(f).expect("read");
        let expect = text
            .lines()
            .next()
            .and_then(|l| l.strip_prefix("# expect: "))
            .unwrap_or_else(|| panic!("{}: first line must be `# expect: …`", f.display()));
        let rrd = out_dir.join("never.rrd");
        let out = Command::new(env!("CARGO_BIN_EXE_ddarm"))
            .args([
                "--world",
                f.to_str().unwrap(),
                "--quiet",
                "--out",
                rrd.to_str().unwrap(),
            ])
            .output()
            .expect("binary runs");
        let err = String::from_utf8_lossy(&out.stderr);
        let name = f.file_name().unwrap().to_string_lossy();
        let ok = out.status.code() == Some(2)
            && err.contains(name.as_ref())
            && err.contains(expect)
            && !err.contains("panicked")
            && !rrd.exists()
            && !out_dir.join("never.rrd.tmp").exists();
        if !ok {
            failures.push(format!(
                "{name}: exit {:?}, expected `{expect}` in:\n{err}",
                out.status.code()
            ));
        }
        println!("{name}: {}", err.lines().next().unwrap_or(""));
    }
    let _ = std::fs::remove_dir_all(&out_dir);
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
