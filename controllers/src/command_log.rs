//! The controller's own log of its commands, and the torque they make at any instant: the
//! command issued at clock value t_j acts from t_j + δ (the output delay the controller
//! believes in) until the next one's start. The residual force estimate, the observers and the
//! mid-hold prediction all ask it what acted when.

use std::collections::VecDeque;

/// The torque a bipolar D/A of `bits` over ±`range_nm` makes of a command: the nearest of its
/// 2^bits levels, lsb = 2 range / 2^bits, τ_out = round(τ / lsb) · lsb clamped to the range
/// (`bits` = 0: no converter, the command itself; a range of 0, no output). The controller writes this code, so the
/// torque it logs is the one the D/A puts out: a command change below one lsb changes nothing
/// the arm feels, and a log of the unquantized command would have the model predict motion
/// the arm never makes, read back as an external force (issue 39).
pub fn dac_output_nm(tau_nm: f64, range_nm: f64, bits: u32) -> f64 {
    if bits == 0 {
        return tau_nm;
    }
    if range_nm <= 0.0 {
        return 0.0;
    }
    let lsb = 2.0 * range_nm / f64::from(1u32 << bits.min(31));
    ((tau_nm / lsb).round() * lsb).clamp(-range_nm, range_nm)
}

/// The commands still acting or about to act, oldest first, for `N` motors.
#[derive(Clone, Debug, PartialEq)]
pub struct CommandLog<const N: usize> {
    /// (clock value issued, torque), oldest first.
    history: VecDeque<(u64, [f64; N])>,
    /// The output delay δ in counter-clock counts.
    delay_clock: u64,
    /// The control period in counter-clock counts.
    period_clock: u64,
}

impl<const N: usize> CommandLog<N> {
    /// An empty log for a delay of `delay_clock` and a period of `period_clock` clock counts.
    pub fn new(delay_clock: u64, period_clock: u64) -> Self {
        Self {
            history: VecDeque::new(),
            delay_clock,
            period_clock,
        }
    }

    /// The output delay in counter-clock counts.
    pub fn delay_clock(&self) -> u64 {
        self.delay_clock
    }

    /// The torque commanded last (acting from then + the delay); zero before the first.
    pub fn held(&self) -> [f64; N] {
        self.history.back().map_or([0.0; N], |(_, tau)| *tau)
    }

    /// The torque acting at clock value `t`: the newest command issued at or before t − δ
    /// (zero before the first).
    pub fn acting_at(&self, t: u64) -> [f64; N] {
        let d = self.delay_clock;
        self.history
            .iter()
            .rev()
            .find(|(ti, _)| ti + d <= t)
            .map_or([0.0; N], |(_, tau)| *tau)
    }

    /// [from, to) cut where the acting torque changes: (end of the piece, torque over it),
    /// in time order, without allocating (the log is in the order of issue, so its start
    /// times t_j + δ are already sorted; a repeated one cuts nothing).
    pub fn acting_pieces(&self, from: u64, to: u64) -> impl Iterator<Item = (u64, [f64; N])> + '_ {
        let d = self.delay_clock;
        let mut last_cut = from;
        let cuts = self
            .history
            .iter()
            .map(move |(ti, _)| ti + d)
            .filter(move |&c| {
                let new = c > from && c < to && c > last_cut;
                if new {
                    last_cut = c;
                }
                new
            })
            .chain(std::iter::once(to));
        let mut start = from;
        cuts.map(move |c| {
            let piece = (c, self.acting_at(start));
            start = c;
            piece
        })
    }

    /// The mean torque that acted over [from, to).
    pub fn mean_over(&self, from: u64, to: u64) -> [f64; N] {
        let span = to.saturating_sub(from).max(1) as f64;
        let mut start = from;
        let mut sum = [0.0; N];
        for (until, tau) in self.acting_pieces(from, to) {
            let w = (until - start) as f64 / span;
            for i in 0..N {
                sum[i] += tau[i] * w;
            }
            start = until;
        }
        sum
    }

    /// Logs the command issued at `now_clock`, keeping those that act over the coming period
    /// and the one before it.
    pub fn push(&mut self, now_clock: u64, tau: [f64; N]) {
        debug_assert!(self.history.back().is_none_or(|(t, _)| *t < now_clock));
        self.history.push_back((now_clock, tau));
        let keep = (self.delay_clock / self.period_clock.max(1)) as usize + 3;
        while self.history.len() > keep {
            self.history.pop_front();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::dac_output_nm;

    #[test]
    fn a_dac_code_is_the_nearest_level_and_writing_it_again_changes_nothing() {
        let (range, bits) = (15.2, 12);
        let lsb = 2.0 * range / 4096.0;
        for k in 0..2000 {
            let tau = -16.0 + 32.0 * k as f64 / 1999.0;
            let out = dac_output_nm(tau, range, bits);
            // The nearest level inside the range, and a fixed point of the converter (the
            // plant's D/A rewrites the same code).
            assert!((out - tau.clamp(-range, range)).abs() <= 0.5 * lsb * (1.0 + 1e-12));
            assert_eq!(dac_output_nm(out, range, bits), out);
            assert_eq!((out / lsb).round() * lsb, out);
        }
        assert_eq!(dac_output_nm(0.123, range, 0), 0.123);
        assert_eq!(dac_output_nm(0.123, 0.0, bits), 0.0);
    }
}
