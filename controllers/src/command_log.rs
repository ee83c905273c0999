//! The controller's own log of its commands, and the torque they make at any instant: the
//! command issued at clock value t_j acts from t_j + δ (the output delay the controller
//! believes in) until the next one's start. The residual force estimate, the observers and the
//! mid-hold prediction all ask it what acted when.

use std::collections::VecDeque;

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

    /// [from, to) cut where the acting torque changes: (end of the piece, torque over it).
    pub fn acting_pieces(&self, from: u64, to: u64) -> Vec<(u64, [f64; N])> {
        let d = self.delay_clock;
        let mut cuts: Vec<u64> = self
            .history
            .iter()
            .map(|(ti, _)| ti + d)
            .filter(|&c| c > from && c < to)
            .collect();
        cuts.sort_unstable();
        cuts.dedup();
        cuts.push(to);
        let mut start = from;
        cuts.into_iter()
            .map(|c| {
                let piece = (c, self.acting_at(start));
                start = c;
                piece
            })
            .collect()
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
        self.history.push_back((now_clock, tau));
        let keep = (self.delay_clock / self.period_clock.max(1)) as usize + 3;
        while self.history.len() > keep {
            self.history.pop_front();
        }
    }
}
