//! Fitting what a run produced: natural frequency and damping ratio of a decaying oscillation,
//! zero-crossing frequency, and successive peaks.
//!
//! Damped second-order fit, in two stages.
//!
//! 1. **Prony start** (two poles plus an offset): a sampled response
//!    x_k = A e^{−ζωn t_k} cos(ωd t_k + φ) + c obeys x_{k+2} = a1 x_{k+1} + a2 x_k + b exactly, with
//!    z² − a1 z − a2 = 0 having the roots z = e^{s h}, s = −σ ± iωd, σ = ζωn. A least-squares fit
//!    of (a1, a2, b) over every sample gives s.
//! 2. **Output-error refinement**, the answer: minimise Σ_k (x_k − x̂_k)² over
//!    x̂_k = e^{−σ t_k}(a cos ωd t_k + b sin ωd t_k) + c. For given (σ, ωd) the model is linear in
//!    (a, b, c), solved exactly (variable projection); Levenberg–Marquardt moves (σ, ωd) from
//!    Prony's start. Then ωn = √(σ² + ωd²), ζ = σ/ωn.
//!
//! Why not Prony alone: its least squares is an *equation-error* fit. It regresses x_{k+2} on the
//! measured x_{k+1}, x_k, so whatever in x is not the one mode (the encoder chain's torque noise
//! in the tip's path, a second mode, a stuck joint) sits in the regressors and biases (a1, a2):
//! errors in variables. On the simulated damped oscillations that bias was +14 % to +55 % in ζ
//! (docs/results.md) while the path matched its theory to 0.3–0.6 mm; on exact data both agree
//! to 1e-9. The output-error fit is the least-squares (under white noise, maximum-likelihood)
//! estimate of the mode itself.

/// Fitted undamped natural frequency and damping ratio.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SecondOrderFit {
    /// Undamped natural frequency, Hz.
    pub fn_hz: f64,
    /// Damping ratio ζ.
    pub zeta: f64,
}

fn solve3(a: [[f64; 3]; 3], b: [f64; 3]) -> Option<[f64; 3]> {
    let det = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det(a);
    if d.abs() < 1e-300 {
        return None;
    }
    let mut out = [0.0; 3];
    for (c, o) in out.iter_mut().enumerate() {
        let mut m = a;
        for r in 0..3 {
            m[r][c] = b[r];
        }
        *o = det(m) / d;
    }
    Some(out)
}

/// Fit of a decaying oscillation `x` sampled every `h_s` seconds (decimate first so a period spans
/// ≳ 20 samples): Prony's start refined by the output-error least squares (module doc).
pub fn fit_second_order(x: &[f64], h_s: f64) -> Option<SecondOrderFit> {
    let (sigma0, wd0) = prony(x, h_s)?;
    let (sigma, wd) = refine(x, h_s, sigma0, wd0);
    let wn = (sigma * sigma + wd * wd).sqrt();
    (wn > 0.0 && wn.is_finite()).then(|| SecondOrderFit {
        fn_hz: wn / std::f64::consts::TAU,
        zeta: sigma / wn,
    })
}

/// The least-squares c of Σ (y − row·c)² over `rows` (row, y), by its normal equations.
fn least_squares3(rows: impl Iterator<Item = ([f64; 3], f64)>) -> Option<[f64; 3]> {
    let mut ata = [[0.0; 3]; 3];
    let mut atb = [0.0; 3];
    for (row, y) in rows {
        for i in 0..3 {
            for j in 0..3 {
                ata[i][j] += row[i] * row[j];
            }
            atb[i] += row[i] * y;
        }
    }
    solve3(ata, atb)
}

/// Prony's two poles (σ, ωd) of x_{k+2} = a1 x_{k+1} + a2 x_k + b; None unless underdamped.
fn prony(x: &[f64], h_s: f64) -> Option<(f64, f64)> {
    if x.len() < 8 {
        return None;
    }
    // x_{k+2} = a1 x_{k+1} + a2 x_k + b.
    let [a1, a2, _] = least_squares3((0..x.len() - 2).map(|k| ([x[k + 1], x[k], 1.0], x[k + 2])))?;
    // z² − a1 z − a2 = 0: complex pair when a1² + 4 a2 < 0; |z|² = −a2, arg z = acos(a1 / (2|z|)).
    let disc = a1 * a1 + 4.0 * a2;
    if disc >= 0.0 || a2 >= 0.0 {
        return None;
    }
    let r = (-a2).sqrt();
    let theta = (a1 / (2.0 * r)).clamp(-1.0, 1.0).acos();
    Some((-r.ln() / h_s, theta / h_s))
}

/// Residuals x_k − x̂_k of the best (a, b, c) for given (σ, ωd), and their sum of squares.
fn projected_residual(x: &[f64], h_s: f64, sigma: f64, wd: f64) -> Option<(Vec<f64>, f64)> {
    let basis = |k: usize| {
        let t = k as f64 * h_s;
        let e = (-sigma * t).exp();
        [e * (wd * t).cos(), e * (wd * t).sin(), 1.0]
    };
    let c = least_squares3(x.iter().enumerate().map(|(k, &xk)| (basis(k), xk)))?;
    let r: Vec<f64> = x
        .iter()
        .enumerate()
        .map(|(k, &xk)| {
            let row = basis(k);
            xk - (c[0] * row[0] + c[1] * row[1] + c[2] * row[2])
        })
        .collect();
    let cost = r.iter().map(|v| v * v).sum::<f64>();
    cost.is_finite().then_some((r, cost))
}

/// Levenberg–Marquardt on (σ, ωd) of the projected residual, from Prony's start; the start is
/// returned unchanged if no step lowers the cost.
fn refine(x: &[f64], h_s: f64, sigma0: f64, wd0: f64) -> (f64, f64) {
    let Some((mut r, mut cost)) = projected_residual(x, h_s, sigma0, wd0) else {
        return (sigma0, wd0);
    };
    let mut p = [sigma0, wd0];
    let mut lambda = 1e-3;
    for _ in 0..100 {
        // Central-difference Jacobian of the residual, a step of 1e-6 of the mode's rate.
        let d = 1e-6 * (p[0].abs() + p[1].abs()).max(1e-9);
        let mut jac = [Vec::new(), Vec::new()];
        for (i, col) in jac.iter_mut().enumerate() {
            let (mut lo, mut hi) = (p, p);
            lo[i] -= d;
            hi[i] += d;
            let (Some((rl, _)), Some((rh, _))) = (
                projected_residual(x, h_s, lo[0], lo[1]),
                projected_residual(x, h_s, hi[0], hi[1]),
            ) else {
                return (p[0], p[1]);
            };
            *col = rl
                .iter()
                .zip(&rh)
                .map(|(l, h)| (h - l) / (2.0 * d))
                .collect();
        }
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(u, v)| u * v).sum::<f64>();
        let h = [
            [dot(&jac[0], &jac[0]), dot(&jac[0], &jac[1])],
            [dot(&jac[1], &jac[0]), dot(&jac[1], &jac[1])],
        ];
        let g = [dot(&jac[0], &r), dot(&jac[1], &r)];
        let mut improved = false;
        while lambda < 1e12 {
            let a = [
                [h[0][0] * (1.0 + lambda), h[0][1]],
                [h[1][0], h[1][1] * (1.0 + lambda)],
            ];
            let det = a[0][0] * a[1][1] - a[0][1] * a[1][0];
            if det.abs() < 1e-300 {
                lambda *= 4.0;
                continue;
            }
            // Solve a·step = −g.
            let step = [
                -(g[0] * a[1][1] - g[1] * a[0][1]) / det,
                -(a[0][0] * g[1] - a[1][0] * g[0]) / det,
            ];
            let q = [p[0] + step[0], p[1] + step[1]];
            match projected_residual(x, h_s, q[0], q[1]) {
                Some((rq, cq)) if cq < cost && q[1] > 0.0 => {
                    let small = (step[0].abs() + step[1].abs()) < 1e-12 * (q[0].abs() + q[1]);
                    (p, r, cost) = (q, rq, cq);
                    lambda = (lambda / 3.0).max(1e-12);
                    improved = !small;
                    break;
                }
                _ => lambda *= 4.0,
            }
        }
        if !improved {
            break;
        }
    }
    (p[0], p[1])
}

/// Frequency from the mean spacing of zero crossings of `x − offset` (linear interpolation).
pub fn zero_crossing_frequency(t: &[f64], x: &[f64], offset: f64) -> Option<f64> {
    let mut crossings = Vec::new();
    for k in 1..x.len().min(t.len()) {
        let (a, b) = (x[k - 1] - offset, x[k] - offset);
        if (a < 0.0 && b >= 0.0) || (a > 0.0 && b <= 0.0) {
            crossings.push(t[k - 1] + (t[k] - t[k - 1]) * a / (a - b));
        }
    }
    if crossings.len() < 3 {
        return None;
    }
    let span = crossings[crossings.len() - 1] - crossings[0];
    Some((crossings.len() - 1) as f64 / (2.0 * span))
}

/// Local extrema (index, value): maxima and minima in turn, strict on one side.
pub fn extrema(x: &[f64]) -> Vec<(usize, f64)> {
    let mut out = Vec::new();
    for k in 1..x.len().saturating_sub(1) {
        let (a, b, c) = (x[k - 1], x[k], x[k + 1]);
        if (b > a && b >= c) || (b < a && b <= c) {
            out.push((k, b));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_exact_oscillation_is_recovered() {
        let (f, z): (f64, f64) = (1.3, 0.08);
        let wn = std::f64::consts::TAU * f;
        let wd = wn * (1.0 - z * z).sqrt();
        let h = 0.01;
        let x: Vec<f64> = (0..600)
            .map(|k| {
                let t = k as f64 * h;
                0.03 * (-z * wn * t).exp() * (wd * t + 0.4).cos() + 0.125
            })
            .collect();
        let fit = fit_second_order(&x, h).unwrap();
        assert!((fit.fn_hz - f).abs() < 1e-6, "{fit:?}");
        assert!((fit.zeta - z).abs() < 1e-6, "{fit:?}");
    }

    /// A 1 Hz, ζ 0.1 release sampled at 10 ms (as the reports decimate), with a small
    /// disturbance that is not the mode: deterministic noise of 0.1 % of the amplitude plus a
    /// 3 Hz ripple of 0.5 %. The output-error fit stays within 2 % of ζ and 0.5 % of fn; Prony's
    /// equation-error start does not (its errors-in-variables bias, the module doc).
    #[test]
    fn a_disturbed_oscillation_is_recovered_where_prony_is_biased() {
        let (f, z): (f64, f64) = (1.0, 0.1);
        let wn = std::f64::consts::TAU * f;
        let wd = wn * (1.0 - z * z).sqrt();
        let h = 0.01;
        let mut seed: u64 = 0x2545_f491_4f6c_dd1d;
        let mut noise = move || {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            ((seed >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
        };
        let a = 0.03;
        let x: Vec<f64> = (0..600)
            .map(|k| {
                let t = k as f64 * h;
                a * (-z * wn * t).exp() * (wd * t + 0.4).cos()
                    + 0.005 * a * (std::f64::consts::TAU * 3.0 * t).sin()
                    + 0.001 * a * 3f64.sqrt() * noise()
            })
            .collect();
        let fit = fit_second_order(&x, h).unwrap();
        assert!((fit.zeta - z).abs() < 0.02 * z, "{fit:?}");
        assert!((fit.fn_hz - f).abs() < 0.005 * f, "{fit:?}");
        let (sigma, w) = prony(&x, h).unwrap();
        let zeta_prony = sigma / (sigma * sigma + w * w).sqrt();
        assert!(
            (zeta_prony - z).abs() > 0.1 * z,
            "Prony alone: ζ {zeta_prony}"
        );
    }

    #[test]
    fn zero_crossings_of_a_sine() {
        let t: Vec<f64> = (0..10_000).map(|k| k as f64 * 1e-3).collect();
        let x: Vec<f64> = t
            .iter()
            .map(|t| (std::f64::consts::TAU * 0.781 * t + 0.3).sin())
            .collect();
        let f = zero_crossing_frequency(&t, &x, 0.0).unwrap();
        assert!((f - 0.781).abs() < 1e-4, "{f}");
    }
}
