//! Gait metrics as the course defines them: step length (x_swf at impact), step time (duration of
//! the swing phase), frequency = 1 / step time, velocity = step length / step time, their
//! steady-state values and the cost of transport.
//!
//! **Steady state** is the mean over the last [`STEADY_WINDOW`] completed steps (all of them if
//! fewer were walked): each of step length, step time, frequency and velocity is the mean of
//! its per-step values. A period-2 gait (alternating long and short steps) therefore averages
//! both; 10 steps is even, so each leg counts equally.
//!
//! **Cost of transport** (not normalised by weight, as the course defines it): the positive motor work
//! `Σ ∫ [max(0, u1(q̇1 − q̇3)) + max(0, u2(q̇2 − q̇3))] dt` over the completed steps divided
//! by the distance walked (the sum of their lengths); the steady value uses the same window.

use serde::Serialize;

use crate::walk::{StepRecord, Walk};

/// Number of final steps averaged for the steady-state metrics.
pub const STEADY_WINDOW: usize = 10;

/// Means over the last steps of a walk.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Steady {
    /// Steps averaged.
    pub steps: usize,
    /// Mean velocity (m/s).
    pub velocity: f64,
    /// Mean frequency (Hz).
    pub frequency: f64,
    /// Mean step length (m).
    pub step_length: f64,
    /// Mean step time (s).
    pub step_time: f64,
    /// Work over the window divided by its distance (J/m).
    pub cot: f64,
}

impl Steady {
    /// Means over `steps` (NaN for no steps).
    pub fn of(steps: &[StepRecord]) -> Self {
        let n = steps.len() as f64;
        let mean = |f: fn(&StepRecord) -> f64| steps.iter().map(f).sum::<f64>() / n;
        let distance: f64 = steps.iter().map(|s| s.length).sum();
        let work: f64 = steps.iter().map(|s| s.work).sum();
        Steady {
            steps: steps.len(),
            velocity: mean(|s| s.velocity),
            frequency: mean(|s| s.frequency),
            step_length: mean(|s| s.length),
            step_time: mean(|s| s.duration),
            cot: work / distance,
        }
    }
}

/// Metrics of a whole walk.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Metrics {
    /// Completed steps.
    pub steps_walked: usize,
    /// Distance walked (m).
    pub distance: f64,
    /// Time of the completed steps (s).
    pub time: f64,
    /// Positive motor work over the completed steps (J).
    pub work: f64,
    /// Cost of transport, work / distance (J/m).
    pub cot: f64,
    /// Means over the last steps.
    pub steady: Steady,
}

impl Metrics {
    /// The metrics of `walk` with the steady state over its last `window` steps.
    pub fn with_window(walk: &Walk, window: usize) -> Self {
        let steps = &walk.steps;
        let distance: f64 = steps.iter().map(|s| s.length).sum();
        let work: f64 = steps.iter().map(|s| s.work).sum();
        let time: f64 = steps.iter().map(|s| s.duration).sum();
        let from = steps.len().saturating_sub(window.max(1));
        Metrics {
            steps_walked: steps.len(),
            distance,
            time,
            work,
            cot: work / distance,
            steady: Steady::of(&steps[from..]),
        }
    }

    /// The metrics of `walk` with the steady state over its last [`STEADY_WINDOW`] steps.
    pub fn of(walk: &Walk) -> Self {
        Self::with_window(walk, STEADY_WINDOW)
    }
}
