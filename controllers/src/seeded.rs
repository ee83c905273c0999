//! A seeded uniform generator for reproducible states (the cross-check tables and the
//! tests' random states): a 64-bit linear congruential generator (Knuth's MMIX constants),
//! the top 53 bits as the fraction. Not for statistics; the same states on every machine.

/// Uniform numbers from a seed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Uniform(pub u64);

impl Uniform {
    /// The next number, uniform on [lo, hi).
    pub fn next(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}
