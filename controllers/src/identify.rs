//! Parameter identification (section 3.3, Appendix 2): each joint swung as a pendulum on a
//! virtual spring, and the fit of its decaying oscillation.
//!
//! **Law (23).** The motor cancels gravity with the model and adds a spring K about θ0:
//!
//!   τa = M g l sin θ − K (θ − θ0),
//!
//! so that the joint obeys (24), I θ̈ + D θ̇ + Cf sgn(θ̇) = −K (θ − θ0). Joint 2 is swung with
//! link 3 removed (its Table 3 inertia is link 2's own J02). Joint 3 is swung on the whole arm,
//! its relative angle φ = θ3 − θ2 on the spring, while joint 2 is held by a PD servo on its own
//! encoder, which also cancels joint 3's reaction and the arm's gravity: with θ2 still, link 3
//! obeys (24) with I = J03, D = D3, Cf = Cf3.
//!
//! **Fit (A10), repaired (docs/paper.md §6).** With X_k the successive double amplitudes (peak to peak)
//! and Δ = Cf/K the dead band,
//!
//!   X_k = X_{k+1} e^{πζ/√(1−ζ²)} + 2Δ (1 + e^{πζ/√(1−ζ²)}),
//!
//! so a least-squares line X_k = a X_{k+1} + b gives ζ = ln a / √(π² + ln² a) and
//! Δ = b / (2 (1 + a)); the mean half-period gives the damped frequency, fn = f_d / √(1 − ζ²).
//! Then (A11): I = K / (2π fn)², D = 2ζ √(K I), Cf = Δ K.
//!
//! The law runs on the serial chain (`ChainLaw::Release` in [`crate::controller`], for any
//! joint of any chain); its closed form on the 2-DOF model is the tests' oracle.

/// Which joint swings.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum IdJoint {
    /// Joint 2 swings on its virtual spring.
    Two,
    /// Joint 3 swings (φ = θ3 − θ2) while joint 2 is held.
    Three,
}

/// The identification law's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IdentifyTarget {
    /// The joint that swings.
    pub joint: IdJoint,
    /// The virtual spring K (N·m/rad).
    pub spring_nm_rad: f64,
    /// PD gains holding joint 2 while joint 3 swings.
    pub hold_kp_nm_rad: f64,
    /// The hold's derivative gain, N·m·s/rad.
    pub hold_kd_nms_rad: f64,
}

/// The identified parameters of one joint, and the data they came from.
#[derive(Clone, Debug, PartialEq)]
pub struct IdentifiedJoint {
    /// The virtual spring K the joint swung on, N·m/rad.
    pub spring_nm_rad: f64,
    /// (X_{k+1}, X_k) pairs of successive double amplitudes.
    pub pairs: Vec<(f64, f64)>,
    /// Line X_k = slope X_{k+1} + intercept.
    pub slope: f64,
    /// The line's intercept, rad: 2 (1 + slope) times the Coulomb dead band, (26).
    pub intercept: f64,
    /// ζ from the slope, (25).
    pub zeta: f64,
    /// The Coulomb dead band Cf / K, rad.
    pub dead_band_rad: f64,
    /// The damped swing's natural frequency, Hz.
    pub fn_hz: f64,
    /// The identified inertia (J02 or J03), kg·m².
    pub inertia_kgm2: f64,
    /// The identified viscous friction, N·m·s/rad.
    pub viscous_nms_rad: f64,
    /// The identified Coulomb friction, N·m.
    pub coulomb_nm: f64,
}

/// Turning points of a quantized angle record: (time, angle) of each extremum, the time taken
/// as the middle of the samples at the extreme value. A reversal counts only once the angle
/// has come back by more than `hysteresis` (a pulse or two), so quantization flicker is not a
/// turning point.
pub fn turning_points(t: &[f64], x: &[f64], hysteresis: f64) -> Vec<(f64, f64)> {
    let mut out = Vec::new();
    if x.len() < 3 {
        return out;
    }
    // Direction of travel: +1 rising, −1 falling, 0 unknown yet.
    let mut dir = 0i8;
    let (mut ext, mut ext_first, mut ext_last) = (x[0], t[0], t[0]);
    for k in 1..x.len() {
        let v = x[k];
        match dir {
            0 => {
                if (v - x[0]).abs() > hysteresis {
                    dir = if v > x[0] { 1 } else { -1 };
                    (ext, ext_first, ext_last) = (v, t[k], t[k]);
                }
            }
            _ => {
                let beyond = if dir > 0 { v > ext } else { v < ext };
                if beyond {
                    (ext, ext_first, ext_last) = (v, t[k], t[k]);
                } else if v == ext {
                    ext_last = t[k];
                } else if (v - ext).abs() > hysteresis {
                    out.push((0.5 * (ext_first + ext_last), ext));
                    dir = -dir;
                    (ext, ext_first, ext_last) = (v, t[k], t[k]);
                }
            }
        }
    }
    out
}

/// Fits (A10) to the turning points of one release and applies (A11). `min_double_amplitude`
/// drops the last swings, where the motion dies into the dead band. None with fewer than three
/// usable double amplitudes or a slope ≤ 1.
pub fn fit_decay(
    turns: &[(f64, f64)],
    spring_nm_rad: f64,
    min_double_amplitude: f64,
) -> Option<IdentifiedJoint> {
    let amps: Vec<f64> = turns
        .windows(2)
        .map(|w| (w[1].1 - w[0].1).abs())
        .take_while(|&a| a >= min_double_amplitude)
        .collect();
    if amps.len() < 4 {
        return None;
    }
    let pairs: Vec<(f64, f64)> = amps.windows(2).map(|w| (w[1], w[0])).collect();
    let n = pairs.len() as f64;
    let (sx, sy) = pairs
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    let (mx, my) = (sx / n, sy / n);
    let sxx: f64 = pairs.iter().map(|(x, _)| (x - mx).powi(2)).sum();
    let sxy: f64 = pairs.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    let intercept = my - slope * mx;
    if slope <= 1.0 {
        return None;
    }
    let l = slope.ln();
    let zeta = l / (std::f64::consts::PI.powi(2) + l * l).sqrt();
    let dead_band = intercept / (2.0 * (1.0 + slope));
    // Half periods from the turning points used.
    let used = amps.len() + 1;
    let half = (turns[used - 1].0 - turns[0].0) / (used - 1) as f64;
    let f_d = 1.0 / (2.0 * half);
    let fn_hz = f_d / (1.0 - zeta * zeta).sqrt();
    let inertia = spring_nm_rad / (std::f64::consts::TAU * fn_hz).powi(2);
    Some(IdentifiedJoint {
        spring_nm_rad,
        pairs,
        slope,
        intercept,
        zeta,
        dead_band_rad: dead_band,
        fn_hz,
        inertia_kgm2: inertia,
        viscous_nms_rad: 2.0 * zeta * (spring_nm_rad * inertia).sqrt(),
        coulomb_nm: dead_band * spring_nm_rad,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An exact solution of (24) — half-cycles of a damped oscillator whose centre jumps by ±Δ —
    /// sampled and quantized like an encoder, gives back I, D and Cf.
    #[test]
    fn recovers_a_synthetic_decay() {
        let (i, d, cf, k): (f64, f64, f64, f64) = (0.1871, 0.057, 0.4998, 60.0);
        let wn = (k / i).sqrt();
        let zeta = d / (2.0 * (k * i).sqrt());
        let wd = wn * (1.0 - zeta * zeta).sqrt();
        let delta = cf / k;
        let pulse = std::f64::consts::TAU / 8000.0;
        let (h, mut t0, mut x0): (f64, f64, f64) = (0.002, 0.0, 0.2);
        let (mut ts, mut xs) = (Vec::new(), Vec::new());
        let mut tt: f64 = 0.0;
        // Each half-cycle: released at rest from x0, moving towards the centre c = −sgn(x0)·(−Δ).
        while x0.abs() > 2.0 * delta {
            let c = if x0 > 0.0 { delta } else { -delta };
            let a = x0 - c;
            let half = std::f64::consts::PI / wd;
            while tt < t0 + half {
                let s = tt - t0;
                let x = c + a
                    * (-zeta * wn * s).exp()
                    * ((wd * s).cos() + zeta * wn / wd * (wd * s).sin());
                ts.push(tt);
                xs.push((x / pulse).floor() * pulse);
                tt += h;
            }
            x0 = c - a * (-zeta * wn * half).exp();
            t0 += half;
        }
        let turns = turning_points(&ts, &xs, 1.5 * pulse);
        let id = fit_decay(&turns, k, 8.0 * delta).expect("fit");
        assert!(
            (id.inertia_kgm2 / i - 1.0).abs() < 0.02,
            "I {}",
            id.inertia_kgm2
        );
        assert!(
            (id.coulomb_nm / cf - 1.0).abs() < 0.10,
            "Cf {}",
            id.coulomb_nm
        );
        assert!(
            (id.viscous_nms_rad / d - 1.0).abs() < 0.20,
            "D {}",
            id.viscous_nms_rad
        );
    }
}
