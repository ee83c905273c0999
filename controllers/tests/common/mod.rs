//! Shared helpers of the controller crate's tests.
#![allow(dead_code)]

/// ‖a − b‖ ≤ 1e-12 κ ‖b‖, the norm floored at `scale` (a quantity's size on the arm) so that a
/// value near zero is judged against its size, not against itself; κ = 1 where no system is
/// solved, the Jacobian's condition number where one is (rounding grows with it).
pub fn close_k(what: &str, a: &[f64], b: &[f64], scale: f64, kappa: f64) {
    let diff: f64 = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).powi(2))
        .sum::<f64>()
        .sqrt();
    let size: f64 = b.iter().map(|y| y * y).sum::<f64>().sqrt().max(scale);
    assert!(
        diff <= 1e-12 * kappa * size,
        "{what}: {a:?} against {b:?} (relative {:.2e}, κ {kappa:.1})",
        diff / size
    );
}

/// [`close_k`] with κ = 1.
pub fn close(what: &str, a: &[f64], b: &[f64], scale: f64) {
    close_k(what, a, b, scale, 1.0);
}
