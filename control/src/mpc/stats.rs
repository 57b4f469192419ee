//! Per-tick counters of the MPC: solve times in a fixed histogram of 1 µs bins (percentiles
//! without storing every tick, so a tick never allocates) and solver iterations.

use serde::Serialize;

/// Histogram bins of 1 µs; longer solves count in the last bin (and in `max`).
const BINS: usize = 20_000;

/// Solve times and iterations of the ticks of a run.
#[derive(Clone, Debug)]
pub struct TickStats {
    hist: Box<[u32]>,
    ticks: usize,
    iterations: usize,
    max_s: f64,
    total_s: f64,
    over_budget: usize,
}

/// A summary of [`TickStats`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct TickSummary {
    /// Ticks (solves) counted.
    pub ticks: usize,
    /// Median solve time (ms, 1 µs resolution).
    pub tick_ms_p50: f64,
    /// 99th percentile of the solve time (ms).
    pub tick_ms_p99: f64,
    /// Longest solve (ms).
    pub tick_ms_max: f64,
    /// Mean solve time (ms).
    pub tick_ms_mean: f64,
    /// Mean solver iterations per tick.
    pub iterations_mean: f64,
    /// Ticks whose solve took longer than the time budget.
    pub over_budget: usize,
}

impl Default for TickStats {
    fn default() -> Self {
        Self::new()
    }
}

impl TickStats {
    /// Empty counters.
    pub fn new() -> Self {
        Self {
            hist: vec![0; BINS].into_boxed_slice(),
            ticks: 0,
            iterations: 0,
            max_s: 0.0,
            total_s: 0.0,
            over_budget: 0,
        }
    }

    /// Clears the counters (no allocation).
    pub fn clear(&mut self) {
        self.hist.fill(0);
        self.ticks = 0;
        self.iterations = 0;
        self.max_s = 0.0;
        self.total_s = 0.0;
        self.over_budget = 0;
    }

    /// Counts one tick: its solve time (s), iterations, and whether it overran the budget.
    #[inline]
    pub fn record(&mut self, seconds: f64, iterations: usize, over_budget: bool) {
        let bin = ((seconds * 1e6) as usize).min(BINS - 1);
        self.hist[bin] += 1;
        self.ticks += 1;
        self.iterations += iterations;
        self.max_s = self.max_s.max(seconds);
        self.total_s += seconds;
        self.over_budget += usize::from(over_budget);
    }

    /// Adds the counts of `other` (pooling runs).
    pub fn merge(&mut self, other: &TickStats) {
        for (a, b) in self.hist.iter_mut().zip(other.hist.iter()) {
            *a += b;
        }
        self.ticks += other.ticks;
        self.iterations += other.iterations;
        self.max_s = self.max_s.max(other.max_s);
        self.total_s += other.total_s;
        self.over_budget += other.over_budget;
    }

    /// Ticks counted.
    pub fn ticks(&self) -> usize {
        self.ticks
    }

    /// The `q`-quantile (0 … 1) of the solve time in ms: the upper edge of its 1 µs bin
    /// (the exact maximum for the last tick).
    pub fn quantile_ms(&self, q: f64) -> f64 {
        if self.ticks == 0 {
            return 0.0;
        }
        let rank = ((q * self.ticks as f64).ceil() as usize).clamp(1, self.ticks);
        let mut seen = 0usize;
        for (i, &c) in self.hist.iter().enumerate() {
            seen += c as usize;
            if seen >= rank {
                return ((i + 1) as f64 * 1e-3).min(self.max_s * 1e3);
            }
        }
        self.max_s * 1e3
    }

    /// The summary.
    pub fn summary(&self) -> TickSummary {
        let n = self.ticks.max(1) as f64;
        TickSummary {
            ticks: self.ticks,
            tick_ms_p50: self.quantile_ms(0.5),
            tick_ms_p99: self.quantile_ms(0.99),
            tick_ms_max: self.max_s * 1e3,
            tick_ms_mean: self.total_s * 1e3 / n,
            iterations_mean: self.iterations as f64 / n,
            over_budget: self.over_budget,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_of_known_samples() {
        let mut s = TickStats::new();
        // 1 … 100 µs (plus a half µs, inside each bin).
        for k in 1..=100 {
            s.record((k as f64 + 0.5) * 1e-6, 2, k > 90);
        }
        let m = s.summary();
        assert_eq!(m.ticks, 100);
        assert!((m.tick_ms_p50 - 0.051).abs() < 1e-12, "{}", m.tick_ms_p50);
        assert!((m.tick_ms_p99 - 0.100).abs() < 1e-12, "{}", m.tick_ms_p99);
        assert!((m.tick_ms_max - 0.1005).abs() < 1e-12);
        assert!((m.iterations_mean - 2.0).abs() < 1e-12);
        assert_eq!(m.over_budget, 10);
        let mut pooled = TickStats::new();
        pooled.merge(&s);
        pooled.merge(&s);
        let p = pooled.summary();
        assert_eq!((p.ticks, p.over_budget), (200, 20));
        assert_eq!(
            (p.tick_ms_p50, p.tick_ms_p99),
            (m.tick_ms_p50, m.tick_ms_p99)
        );
        s.clear();
        assert_eq!(s.summary().ticks, 0);
    }
}
