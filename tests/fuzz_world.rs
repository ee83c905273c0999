//! Fuzzing the world parser and checker (proptest): any mutation of a shipped world file —
//! numbers replaced by extreme or non-finite values, lines dropped or doubled, bytes garbled —
//! either gives a clean error or a world that builds and runs a few milliseconds; never a panic.
//!
//! `cargo test --test fuzz_world` runs a short campaign (FUZZ_CASES, default 64 per world);
//! the long one is `FUZZ_CASES=20000 cargo test --release --test fuzz_world -- --nocapture`.

use ddarm::input::{list_worlds, worlds_dir};
use ddarm::Knobs;
use ddarm::World;
use proptest::prelude::*;

#[derive(Clone, Debug)]
enum Op {
    /// Replace the n-th number in the file.
    Number(usize, String),
    DropLine(usize),
    DoubleLine(usize),
    /// Overwrite one byte (ASCII).
    Byte(usize, u8),
}

fn op() -> impl Strategy<Value = Op> {
    let extreme = prop_oneof![
        Just("nan".to_string()),
        Just("inf".to_string()),
        Just("-inf".to_string()),
        Just("0".to_string()),
        Just("0.0".to_string()),
        Just("-1.0".to_string()),
        Just("1e308".to_string()),
        Just("-1e-320".to_string()),
        Just("4294967296".to_string()),
        Just("\"x\"".to_string()),
        Just("[]".to_string()),
        any::<f64>().prop_map(|v| format!("{v:?}")),
        (-1e3f64..1e3).prop_map(|v| format!("{v:?}")),
    ];
    prop_oneof![
        (any::<usize>(), extreme).prop_map(|(i, v)| Op::Number(i, v)),
        any::<usize>().prop_map(Op::DropLine),
        any::<usize>().prop_map(Op::DoubleLine),
        (any::<usize>(), 32u8..127).prop_map(|(i, b)| Op::Byte(i, b)),
    ]
}

fn apply(text: &str, op: &Op) -> String {
    match op {
        Op::Number(n, v) => {
            // Spans of number literals outside comments.
            let mut spans = Vec::new();
            for (ln_start, line) in text.split_inclusive('\n').scan(0, |o, l| {
                let s = *o;
                *o += l.len();
                Some((s, l))
            }) {
                let code = line.split('#').next().unwrap_or("");
                let b = code.as_bytes();
                let mut i = 0;
                while i < b.len() {
                    if b[i].is_ascii_digit()
                        || (b[i] == b'-' && i + 1 < b.len() && b[i + 1].is_ascii_digit())
                    {
                        let s = i;
                        while i < b.len()
                            && (b[i].is_ascii_alphanumeric() || b"-+.".contains(&b[i]))
                        {
                            i += 1;
                        }
                        spans.push((ln_start + s, ln_start + i));
                    } else {
                        i += 1;
                    }
                }
            }
            if spans.is_empty() {
                return text.to_string();
            }
            let (a, b) = spans[n % spans.len()];
            format!("{}{}{}", &text[..a], v, &text[b..])
        }
        Op::DropLine(n) | Op::DoubleLine(n) => {
            let lines: Vec<&str> = text.lines().collect();
            if lines.is_empty() {
                return text.to_string();
            }
            let k = n % lines.len();
            let mut out = Vec::new();
            for (i, l) in lines.iter().enumerate() {
                if i == k && matches!(op, Op::DropLine(_)) {
                    continue;
                }
                out.push(*l);
                if i == k && matches!(op, Op::DoubleLine(_)) {
                    out.push(*l);
                }
            }
            out.join("\n")
        }
        Op::Byte(n, c) => {
            let mut b = text.as_bytes().to_vec();
            if b.is_empty() {
                return text.to_string();
            }
            let k = n % b.len();
            if b[k].is_ascii() {
                b[k] = *c;
            }
            String::from_utf8(b).unwrap_or_else(|_| text.to_string())
        }
    }
}

fn cases() -> u32 {
    std::env::var("FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(64)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_worlds_never_panic(world in 0usize..64, ops in prop::collection::vec(op(), 1..4)) {
        let names: Vec<String> = list_worlds().into_iter().map(|(n, _)| n).collect();
        let name = &names[world % names.len()];
        let text = std::fs::read_to_string(worlds_dir().join(format!("{name}.toml"))).unwrap();
        let mutated = ops.iter().fold(text, |t, o| apply(&t, o));
        let dir = std::env::temp_dir().join(format!("ddarm-fuzz-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(format!("{name}.toml"));
        std::fs::write(&path, &mutated).unwrap();
        if let Ok(worlds) = World::load_cases(&path, &[]) {
            for w in worlds.iter().take(1) {
                let knobs = Knobs { duration_s: Some(0.02), ..Knobs::default() };
                if let Ok(cfg) = w.config(&knobs) {
                    let _ = ddarm::experiment::simulate(&cfg, |_| {});
                }
            }
        }
    }
}
