//! The same world run twice in one process gives bit-identical traces.

mod common;
use common::*;
use ddarm::config::Knobs;

#[test]
fn same_world_twice_is_bit_identical() {
    let knobs = Knobs {
        duration_s: Some(3.0),
        ..Default::default()
    };
    let (_, a) = run("compliance", &knobs, &[]);
    let (_, b) = run("compliance", &knobs, &[]);
    assert_eq!(a.trace.names, b.trace.names);
    assert_eq!(a.trace.time_ns, b.trace.time_ns);
    for (i, (x, y)) in a.trace.data.iter().zip(&b.trace.data).enumerate() {
        let same = x.iter().zip(y).all(|(p, q)| p.to_bits() == q.to_bits());
        assert!(
            same,
            "channel {} differs between two runs",
            a.trace.names[i]
        );
    }
}
