//! Progress and interruption shared between the tuning threads and a front end.
//!
//! A [`Monitor`] holds atomics only: the evaluations done so far, the best objective value
//! seen and a stop flag. The optimisers add to it and read the flag; a front end (a progress
//! bar, a Ctrl-C handler) polls or sets it from another thread. Nothing in it feeds back into
//! the optimisation except the stop flag, so the results of a run that is not stopped do not
//! depend on the monitor, nor on the number of threads.

use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// Shared progress counters and the stop flag.
#[derive(Debug)]
pub struct Monitor {
    evaluations: AtomicU64,
    /// Bits of the best (smallest) objective value; objective values are ≥ 0, whose bit
    /// patterns order as the values do, so `fetch_min` on the bits is a float minimum.
    best_bits: AtomicU64,
    stop: AtomicBool,
}

impl Default for Monitor {
    fn default() -> Self {
        Monitor {
            evaluations: AtomicU64::new(0),
            best_bits: AtomicU64::new(f64::INFINITY.to_bits()),
            stop: AtomicBool::new(false),
        }
    }
}

impl Monitor {
    /// A fresh monitor: no evaluations, best = ∞, not stopped.
    pub fn new() -> Self {
        Self::default()
    }

    /// Record one evaluation of value `f`.
    #[inline]
    pub fn record(&self, f: f64) {
        self.evaluations.fetch_add(1, Ordering::Relaxed);
        if f >= 0.0 {
            self.best_bits.fetch_min(f.to_bits(), Ordering::Relaxed);
        }
    }

    /// Evaluations so far.
    pub fn evaluations(&self) -> u64 {
        self.evaluations.load(Ordering::Relaxed)
    }

    /// Best objective value so far (∞ before the first evaluation).
    pub fn best(&self) -> f64 {
        f64::from_bits(self.best_bits.load(Ordering::Relaxed))
    }

    /// Forget the best value (e.g. when a sweep moves on to the next target); the
    /// evaluation count is kept.
    pub fn reset_best(&self) {
        self.best_bits
            .store(f64::INFINITY.to_bits(), Ordering::Relaxed);
    }

    /// Ask every optimiser using this monitor to stop and return its best point so far.
    pub fn request_stop(&self) {
        self.stop.store(true, Ordering::SeqCst);
    }

    /// `true` once a stop was requested.
    #[inline]
    pub fn stopped(&self) -> bool {
        self.stop.load(Ordering::Relaxed)
    }
}
