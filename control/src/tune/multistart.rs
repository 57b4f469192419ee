//! Multistart Nelder–Mead in parallel (rayon), reproducible whatever the number of threads.
//!
//! Start 0 is the given point; start `i ≥ 1` perturbs it: each parameter moves by
//! `spread × its initial simplex step × N(0, 1)` (so about ±10 % of a gain with the default
//! spread of 2), clamped into the bounds; a draw whose walk fails is redrawn with a spread
//! 0.8 times smaller (up to [`MAX_DRAWS`] draws, the last within 1.4 % of the first spread)
//! so that the start is a walking gait. The random numbers of start `i`
//! come from ChaCha8 seeded with the seed and set to stream `i`: they depend on `(seed, i)`
//! only. Every start runs on its own objective (walk buffer) with its own budget, and the
//! results are collected and reduced in start order (best value; ties keep the lower index).
//! Hence a given seed gives bit-identical results on 1 thread or 64.

use biped_dynamics::Model;
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use super::bounds::Bounds;
use super::monitor::Monitor;
use super::nelder_mead::{initial_steps, nelder_mead, NmSettings, RunResult};
use super::objective::{Objective, ObjectiveError, ObjectiveSpec, Phi, N_PHI};

/// Draws tried for a start whose walk completes before taking the last one anyway.
pub const MAX_DRAWS: usize = 20;

/// Settings of a multistart.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MultistartSettings {
    /// Number of starts (≥ 1), start 0 being the given point.
    pub starts: usize,
    /// Seed of the perturbations.
    pub seed: u64,
    /// Size of the perturbations, in initial simplex steps.
    pub spread: f64,
    /// Each start's Nelder–Mead run (its budget is per start).
    pub nm: NmSettings,
    /// Continuation of [`tune_target`](super::tune_target): when the start walks more than
    /// this relative distance from the target, tune first for intermediate targets spaced by
    /// at most this ratio (0: off).
    pub continuation: f64,
}

impl Default for MultistartSettings {
    fn default() -> Self {
        MultistartSettings {
            starts: 4,
            seed: 1,
            spread: 2.0,
            nm: NmSettings::default(),
            continuation: 0.15,
        }
    }
}

/// The result of a multistart.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MultistartResult {
    /// The best run.
    pub best: RunResult,
    /// Its start index.
    pub best_start: usize,
    /// Every run, in start order.
    pub runs: Vec<RunResult>,
    /// Walks over all starts (start draws included).
    pub evaluations: u64,
}

/// The random generator of start `index` under `seed`.
pub fn start_rng(seed: u64, index: usize) -> ChaCha8Rng {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index as u64);
    rng
}

/// A uniform number in (0, 1].
fn uniform(rng: &mut ChaCha8Rng) -> f64 {
    ((rng.next_u64() >> 11) as f64 + 1.0) * (1.0 / (1u64 << 53) as f64)
}

/// A standard normal number (Box–Muller).
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let (u1, u2) = (uniform(rng), uniform(rng));
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The start point of start `index` and the walks spent drawing it (0 for start 0).
pub fn start_point<M: Model>(
    objective: &Objective<M>,
    bounds: &Bounds,
    x0: &Phi,
    index: usize,
    settings: &MultistartSettings,
    monitor: &Monitor,
) -> (Phi, u64) {
    let x0 = bounds.clamp(x0);
    if index == 0 {
        return (x0, 0);
    }
    let mut rng = start_rng(settings.seed, index);
    let steps = initial_steps(&x0);
    let mut x = x0;
    let mut spread = settings.spread;
    for draw in 1..=MAX_DRAWS {
        let p: Phi = std::array::from_fn(|i| x0[i] + spread * steps[i] * normal(&mut rng));
        // Near the edge of a gait family most large perturbations fall: draw smaller ones.
        spread *= 0.8;
        x = bounds.clamp(&p);
        let e = objective.evaluate(&x);
        monitor.record(e.value);
        if e.completed() {
            return (x, draw as u64);
        }
    }
    (x, MAX_DRAWS as u64)
}

/// Run `settings.starts` Nelder–Mead runs of the objective `spec` on model `M` from `x0` and
/// its perturbations, in parallel on the current rayon pool.
pub fn multistart<M: Model>(
    spec: &ObjectiveSpec,
    bounds: &Bounds,
    x0: &Phi,
    settings: &MultistartSettings,
    monitor: &Monitor,
) -> Result<MultistartResult, ObjectiveError> {
    // Validate once, so that the parallel part cannot fail.
    Objective::<M>::new(*spec)?;
    let starts = settings.starts.max(1);
    let runs: Vec<(RunResult, u64)> = (0..starts)
        .into_par_iter()
        .map(|i| {
            let objective = Objective::<M>::new(*spec).expect("validated");
            let (x, draws) = start_point(&objective, bounds, x0, i, settings, monitor);
            (
                nelder_mead(&objective, bounds, &x, &settings.nm, monitor),
                draws,
            )
        })
        .collect();
    let evaluations = runs.iter().map(|(r, d)| r.evaluations + d).sum();
    let runs: Vec<RunResult> = runs.into_iter().map(|(r, _)| r).collect();
    let mut best_start = 0;
    for (i, r) in runs.iter().enumerate() {
        if r.eval.value < runs[best_start].eval.value {
            best_start = i;
        }
    }
    Ok(MultistartResult {
        best: runs[best_start],
        best_start,
        runs,
        evaluations,
    })
}

/// `true` when two parameter vectors are bit-identical.
pub fn same_phi(a: &Phi, b: &Phi) -> bool {
    (0..N_PHI).all(|i| a[i].to_bits() == b[i].to_bits())
}
