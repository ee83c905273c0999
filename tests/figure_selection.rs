//! `figures --only NAME --case NAME` draws only the named figures, from only the named cases of
//! their worlds, and refuses a name there is not with the names there are.

use ddarm::figures::{write, FigureError};

fn dir(tag: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!("ddarm-figsel-{tag}-{}", std::process::id()))
}

fn strings(v: &[&str]) -> Vec<String> {
    v.iter().map(|s| s.to_string()).collect()
}

fn refusal(only: &[&str], cases: &[&str]) -> String {
    let d = dir("refused");
    match write(&d, &strings(only), &strings(cases)) {
        Err(FigureError::Select(m)) => {
            assert!(!d.exists(), "a refused selection wrote {}", d.display());
            m
        }
        Err(e) => panic!("expected a selection error, got {e}"),
        Ok(_) => panic!("{only:?} / {cases:?} was accepted"),
    }
}

#[test]
fn only_the_named_cases_are_drawn() {
    let d = dir("fig13");
    let cases = ["low_impedance", "high_impedance"];
    let figs = write(&d, &strings(&["fig13"]), &strings(&cases)).expect("fig13");
    assert_eq!(figs.len(), 1);
    // One note per case drawn, each naming its case.
    let drawn: Vec<&str> = figs[0]
        .notes
        .iter()
        .filter_map(|n| n.split(':').next())
        .collect();
    assert_eq!(drawn, cases);
    std::fs::remove_dir_all(&d).ok();
}

#[test]
fn names_that_do_not_exist_are_refused_with_the_ones_that_do() {
    let m = refusal(&["fig99"], &[]);
    assert!(
        m.contains("`fig99`") && m.contains("fig13, limit-step"),
        "{m}"
    );
    let m = refusal(&["fig13"], &["nope"]);
    assert!(
        m.contains("`nope`") && m.contains("low_impedance-improved"),
        "{m}"
    );
    // A case of another world than the chosen figure's is not one of its cases.
    let m = refusal(&["fig6"], &["improved"]);
    assert!(m.contains("xi70-improved"), "{m}");
    let m = refusal(&["fig7"], &["paper"]);
    assert!(m.contains("no [[case]]"), "{m}");
    // A sweep draws no world's cases: --case does not apply to it.
    let m = refusal(&["fig13", "limit-step"], &["low_impedance"]);
    assert!(m.contains("`limit-step`") && m.contains("--only"), "{m}");
}
