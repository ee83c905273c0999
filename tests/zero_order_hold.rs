//! The torque command is sampled at control ticks and held: it changes only at ticks, also when
//! the recording period (0.75 ms) is not a multiple of the control period (2 ms).

use ddarm::channels as chn;
mod common;
use common::*;
use ddarm::Knobs;

#[test]
fn held_torque_changes_only_at_control_ticks() {
    let (cfg, out) = run(
        "damped-oscillation",
        &Knobs {
            duration_s: Some(1.5),
            ..Default::default()
        },
        &["rates.record_period_s=0.00075"],
    );
    assert_eq!(cfg.record_ns, 750_000);
    assert_eq!(cfg.control_ns, 2_000_000);
    let t = &out.trace.time_ns;
    for name in [chn::TAU_CMD_NM.at(0), chn::TAU_CMD_NM.at(1)] {
        let tau = ch(&out, name);
        let mut changes = 0;
        for k in 1..t.len() {
            // A record at t shows the torque held from the latest tick ≤ t on.
            let tick_before = t[k - 1].div_euclid(2_000_000);
            let tick_now = t[k].div_euclid(2_000_000);
            if tau[k] != tau[k - 1] {
                changes += 1;
                assert!(
                    tick_now > tick_before,
                    "{name} changed between {} and {} ns with no tick between",
                    t[k - 1],
                    t[k]
                );
            }
        }
        // The oscillating arm needs a new torque at nearly every tick.
        assert!(changes > 600, "{name}: only {changes} changes");
    }
    // Off-grid: every record inside one control period shows one value.
    let tau = ch(&out, chn::TAU_CMD_NM.at(0));
    for k in 0..t.len() {
        let tick = t[k].div_euclid(2_000_000);
        if let Some(j) = (0..t.len()).find(|&j| t[j].div_euclid(2_000_000) == tick) {
            assert_eq!(tau[k], tau[j], "two values within period {tick}");
        }
    }
}
