//! Stiction: a joint at rest breaks away at its static torque (`plant.link2.static_coulomb_nm`),
//! not at the sliding Coulomb torque it then slides at; without the key it breaks away at the
//! sliding one. The controller's model may not be given a static value.

mod common;
use common::ch;
use ddarm::channels as chn;
use ddarm::{Experiment, Knobs};

/// Link 2 alone, no gravity, no control: a horizontal force at its end ramps up at
/// `RAMP_N_S` from 0.5 s. Returns the path of the world file.
fn world(extra: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("ddarm-stiction-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    static NEXT: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let n = NEXT.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let name = format!("w{n}.toml");
    let text = format!(
        "description = \"stiction\"\nduration_s = 4.0\n[plant]\nwith_link3 = false\ngravity_m_s2 = 0.0\n\
         link2 = {{ coulomb_nm = {SLIDING_NM:?}{extra} }}\n[initial]\nq_rad = [0.0]\n\
         [[external_force]]\nbody = \"link2\"\nstart_s = 0.5\nramp_s = 3.0\nhold_s = 1.0\nforce_n = [{}, 0.0]\n",
        RAMP_N_S * 3.0
    );
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write world");
    path
}

const SLIDING_NM: f64 = 0.4998;
const STATIC_NM: f64 = 1.0;
/// The force's ramp, N/s: at the link's end (L2 = 0.32 m) 0.8 N·m/s of torque.
const RAMP_N_S: f64 = 2.5;
/// Moved: the angle that counts as broken away (an eighth of an encoder pulse).
const MOVED_RAD: f64 = 1e-4;

/// The torque the force applies when the joint first moves by `MOVED_RAD`, and the time.
fn breakaway(extra: &str) -> (f64, f64) {
    let path = world(extra);
    let case = Experiment::base(&path, &[], &Knobs::default()).expect("valid world");
    let out = case.simulate().expect("runs");
    let (q, fy) = (ch(&out, chn::Q_RAD.at(0)), ch(&out, chn::FORCE_TRUE_N.y));
    let t = out.trace.time_s();
    let k = q
        .iter()
        .position(|v| v.abs() > MOVED_RAD)
        .expect("the joint breaks away");
    let l2 = case.cfg.plant.link2.length_m;
    (fy[k] * l2 * q[k].cos(), t[k])
}

#[test]
fn a_joint_at_rest_breaks_away_at_its_static_torque() {
    let inertia = controllers::LinkParams::paper_link2().inertia_kgm2;
    let ramp_nm_s = RAMP_N_S * 0.32;
    let (tau_b, t_b) = breakaway(&format!(", static_coulomb_nm = {STATIC_NM:?}"));
    // Past the static torque the joint first accelerates under τ − τs, which grows at the ramp's
    // rate ρ, until its rate passes the plant's stick threshold v_s (7.85e-4 rad/s): after
    // √(2 I v_s / ρ). Then the friction drops to the sliding value and it moves MOVED_RAD in
    // √(2 I θ / (τs − τc)). The ramp adds its rate times both, plus two physics steps of 2 ms
    // for the sample and the switch.
    let t_release = (2.0 * inertia * 7.85e-4 / ramp_nm_s).sqrt();
    let t_move = (2.0 * inertia * MOVED_RAD / (STATIC_NM - SLIDING_NM)).sqrt();
    let tol = ramp_nm_s * (t_release + t_move + 0.004);
    println!("with stiction: moved at t = {t_b:.4} s under {tau_b:.4} N·m (static {STATIC_NM}, tolerance +{tol:.4})");
    assert!(
        tau_b >= STATIC_NM && tau_b <= STATIC_NM + tol,
        "broke away at {tau_b} N·m, static {STATIC_NM} N·m (+{tol})"
    );
    // Without it, the net torque grows from zero at the ramp's rate once the sliding value is
    // passed: θ = ρ t³ / (6 I), so it moves MOVED_RAD after (6 I θ / ρ)^(1/3).
    let (tau_c, t_c) = breakaway("");
    let t_cubic = (6.0 * inertia * MOVED_RAD / ramp_nm_s).cbrt();
    let tol_c = ramp_nm_s * (t_cubic + 0.004);
    println!("without: moved at t = {t_c:.4} s under {tau_c:.4} N·m (sliding {SLIDING_NM}, tolerance +{tol_c:.4})");
    assert!(
        tau_c >= SLIDING_NM && tau_c <= SLIDING_NM + tol_c,
        "broke away at {tau_c} N·m, sliding {SLIDING_NM} N·m (+{tol_c})"
    );
}

#[test]
fn the_model_knows_only_the_sliding_friction() {
    let path = world(", static_coulomb_nm = 1.0");
    let err = Experiment::base(
        &path,
        &["model.link2.static_coulomb_nm=1.0".into()],
        &Knobs::default(),
    )
    .expect_err("refused")
    .to_string();
    assert!(err.contains("model.link2.static_coulomb_nm"), "{err}");
    let err = Experiment::base(
        &path,
        &["plant.link2.static_coulomb_nm=0.3".into()],
        &Knobs::default(),
    )
    .expect_err("below the sliding value")
    .to_string();
    assert!(err.contains("plant.link2.static_coulomb_nm"), "{err}");
}
