//! The quality of the torque a run commanded, per motor, from every control tick's command
//! ([`crate::outcome::CommandTick`]): what a real arm's amplifier and gears would be asked to
//! do, judged beside whatever the run is judged by.
//!
//! - **peak |τ|**: the largest commanded torque, N·m;
//! - **tick RMS**: the RMS of the change from one tick to the next, √(mean (τ_k − τ_{k−1})²),
//!   N·m — a command that chatters has a large one even when its peak is modest;
//! - **clamped**: the ticks at which the controller's own clamp (its model's torque limits) cut
//!   the law's torque down, and their share of all ticks;
//! - **power above 50 Hz**: the share of the command's fluctuating power (mean removed) at
//!   frequencies above [`HF_CUTOFF_HZ`], from the periodogram of the tick series (zero-padded to
//!   a power of two; Nyquist is 250 Hz at 2 ms). A target impedance of 1–2 Hz and a contact of
//!   tens of ms put little there; chatter at the period puts most of it there.

use crate::outcome::CommandTick;

/// The frequency above which the command's power counts as high-frequency.
pub const HF_CUTOFF_HZ: f64 = 50.0;

/// One motor's torque-quality figures over a run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct JointTorque {
    /// The largest |command|, N·m.
    pub peak_nm: f64,
    /// RMS of the tick-to-tick change of the command, N·m.
    pub tick_rms_nm: f64,
    /// Ticks at which the controller's clamp cut the law's torque.
    pub clamped_ticks: u64,
    /// Control ticks in the run.
    pub ticks: u64,
    /// `clamped_ticks / ticks`.
    pub clamped_share: f64,
    /// Share of the mean-removed command's power above [`HF_CUTOFF_HZ`] (0 for a constant).
    pub hf_share: f64,
}

/// The figures of motor `joint` (0: joint 2, 1: joint 3) over `ticks`, `period_s` apart.
pub fn joint_torque(ticks: &[CommandTick], joint: usize, period_s: f64) -> JointTorque {
    let tau: Vec<f64> = ticks.iter().map(|t| t.tau_nm[joint]).collect();
    let n = tau.len();
    let peak_nm = tau.iter().fold(0.0_f64, |a, v| a.max(v.abs()));
    let tick_rms_nm = if n > 1 {
        (tau.windows(2).map(|w| (w[1] - w[0]).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
    } else {
        0.0
    };
    let clamped_ticks = ticks.iter().filter(|t| t.clamped[joint]).count() as u64;
    JointTorque {
        peak_nm,
        tick_rms_nm,
        clamped_ticks,
        ticks: n as u64,
        clamped_share: clamped_ticks as f64 / n.max(1) as f64,
        hf_share: power_share_above(&tau, period_s, HF_CUTOFF_HZ),
    }
}

/// The figures of each of the run's `joints` motors.
pub fn torque_quality(ticks: &[CommandTick], joints: usize, period_s: f64) -> Vec<JointTorque> {
    (0..joints)
        .map(|j| joint_torque(ticks, j, period_s))
        .collect()
}

/// The share of the power of `x` (sampled every `period_s`, mean removed) at frequencies above
/// `cutoff_hz`: Σ_{f_k > cutoff} P_k / Σ_{k ≥ 1} P_k over the periodogram of `x` zero-padded to
/// a power of two, P_k = 2|X_k|² below Nyquist (a bin and its mirror) and |X_{n/2}|² at it
/// (Parseval: Σ P_k is n Σ x²). 0 when `x` is constant.
pub fn power_share_above(x: &[f64], period_s: f64, cutoff_hz: f64) -> f64 {
    if x.len() < 2 {
        return 0.0;
    }
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let n = x.len().next_power_of_two();
    let mut re: Vec<f64> = x.iter().map(|v| v - mean).collect();
    re.resize(n, 0.0);
    let mut im = vec![0.0; n];
    fft(&mut re, &mut im);
    let df = 1.0 / (n as f64 * period_s);
    let (mut total, mut above) = (0.0, 0.0);
    for k in 1..=n / 2 {
        // Every bin but Nyquist stands for itself and its mirror at n − k.
        let mirror = if k == n / 2 { 1.0 } else { 2.0 };
        let p = mirror * (re[k] * re[k] + im[k] * im[k]);
        total += p;
        if k as f64 * df > cutoff_hz {
            above += p;
        }
    }
    if total > 0.0 {
        above / total
    } else {
        0.0
    }
}

/// In-place iterative radix-2 FFT (Cooley–Tukey), X_k = Σ x_j e^{−2πi jk/n}; `n` a power of two.
fn fft(re: &mut [f64], im: &mut [f64]) {
    let n = re.len();
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    let mut len = 2;
    while len <= n {
        let ang = -std::f64::consts::TAU / len as f64;
        let (wr, wi) = (ang.cos(), ang.sin());
        for start in (0..n).step_by(len) {
            let (mut cr, mut ci) = (1.0, 0.0);
            for k in 0..len / 2 {
                let (a, b) = (start + k, start + k + len / 2);
                let (tr, ti) = (re[b] * cr - im[b] * ci, re[b] * ci + im[b] * cr);
                re[b] = re[a] - tr;
                im[b] = im[a] - ti;
                re[a] += tr;
                im[a] += ti;
                (cr, ci) = (cr * wr - ci * wi, cr * wi + ci * wr);
            }
        }
        len <<= 1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ticks(tau: impl Iterator<Item = f64>) -> Vec<CommandTick> {
        tau.map(|t| CommandTick {
            tau_nm: [t, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            clamped: [t.abs() >= 2.0, false, false, false, false, false, false],
            ..CommandTick::default()
        })
        .collect()
    }

    /// A 2 Hz sine puts its power below 50 Hz, a period-2 alternation (250 Hz at 2 ms) above;
    /// their mix splits it by their squared amplitudes.
    #[test]
    fn the_power_share_separates_a_slow_sine_from_chatter() {
        let t = |k: usize| k as f64 * 0.002;
        let slow: Vec<f64> = (0..2500)
            .map(|k| (std::f64::consts::TAU * 2.0 * t(k)).sin())
            .collect();
        let chatter: Vec<f64> = (0..2500)
            .map(|k| if k % 2 == 0 { 0.5 } else { -0.5 })
            .collect();
        assert!(power_share_above(&slow, 0.002, 50.0) < 0.01);
        assert!(power_share_above(&chatter, 0.002, 50.0) > 0.99);
        let mix: Vec<f64> = slow.iter().zip(&chatter).map(|(a, b)| a + b).collect();
        // Powers 1/2 (sine) and 1/4 (±0.5 square at Nyquist): a third above.
        let s = power_share_above(&mix, 0.002, 50.0);
        assert!((s - 1.0 / 3.0).abs() < 0.02, "{s}");
    }

    /// Peak, tick RMS and clamped share by hand on a short series.
    #[test]
    fn peak_tick_rms_and_clamp_by_hand() {
        let q = joint_torque(&ticks([0.0, 1.0, -1.0, 2.0].into_iter()), 0, 0.002);
        assert_eq!(q.peak_nm, 2.0);
        // Changes 1, −2, 3: √(14/3).
        assert!((q.tick_rms_nm - (14.0_f64 / 3.0).sqrt()).abs() < 1e-12);
        assert_eq!((q.clamped_ticks, q.ticks), (1, 4));
        assert_eq!(q.clamped_share, 0.25);
    }

    /// The FFT against a direct DFT.
    #[test]
    fn fft_matches_the_direct_sum() {
        let x: Vec<f64> = (0..16)
            .map(|k| ((k * 7 % 5) as f64).sin() + 0.1 * k as f64)
            .collect();
        let (mut re, mut im) = (x.clone(), vec![0.0; 16]);
        fft(&mut re, &mut im);
        for k in 0..16 {
            let (mut a, mut b) = (0.0, 0.0);
            for (j, v) in x.iter().enumerate() {
                let ang = -std::f64::consts::TAU * (j * k) as f64 / 16.0;
                a += v * ang.cos();
                b += v * ang.sin();
            }
            assert!(
                (re[k] - a).abs() < 1e-9 && (im[k] - b).abs() < 1e-9,
                "bin {k}"
            );
        }
    }
}
