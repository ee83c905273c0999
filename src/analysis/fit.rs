//! Fitting what a run produced: natural frequency and damping ratio of a decaying oscillation,
//! zero-crossing frequency, and successive peaks.
//!
//! Damped second-order fit (Prony, two poles plus an offset): a sampled response
//! x_k = A e^{−ζωn t_k} cos(ωd t_k + φ) + c obeys x_{k+2} = a1 x_{k+1} + a2 x_k + b exactly, with
//! z² − a1 z − a2 = 0 having the roots z = e^{s h}, s = −ζωn ± iωd. A least-squares fit of
//! (a1, a2, b) over every sample gives s, hence ωn = |s| and ζ = −Re(s)/|s|.

/// Fitted undamped natural frequency and damping ratio.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SecondOrderFit {
    pub fn_hz: f64,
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

/// Prony fit of `x` sampled every `h_s` seconds (decimate first so a period spans ≳ 20 samples).
pub fn fit_second_order(x: &[f64], h_s: f64) -> Option<SecondOrderFit> {
    if x.len() < 8 {
        return None;
    }
    // Normal equations for x_{k+2} = a1 x_{k+1} + a2 x_k + b.
    let mut ata = [[0.0; 3]; 3];
    let mut atb = [0.0; 3];
    for k in 0..x.len() - 2 {
        let row = [x[k + 1], x[k], 1.0];
        for i in 0..3 {
            for j in 0..3 {
                ata[i][j] += row[i] * row[j];
            }
            atb[i] += row[i] * x[k + 2];
        }
    }
    let [a1, a2, _] = solve3(ata, atb)?;
    // z² − a1 z − a2 = 0: complex pair when a1² + 4 a2 < 0; |z|² = −a2, arg z = acos(a1 / (2|z|)).
    let disc = a1 * a1 + 4.0 * a2;
    if disc >= 0.0 || a2 >= 0.0 {
        return None;
    }
    let r = (-a2).sqrt();
    let theta = (a1 / (2.0 * r)).clamp(-1.0, 1.0).acos();
    let sigma = r.ln() / h_s; // = −ζωn
    let wd = theta / h_s;
    let wn = (sigma * sigma + wd * wd).sqrt();
    Some(SecondOrderFit {
        fn_hz: wn / std::f64::consts::TAU,
        zeta: -sigma / wn,
    })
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
    fn prony_recovers_a_known_oscillation() {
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
