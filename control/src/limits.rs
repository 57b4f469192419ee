//! The bounds of the controllers' and the tuners' inputs, in one place: the `biped` tool's
//! flags and the keys of the files (iLQR parameters files, a sweep's JSON lines) are checked
//! against these same constants, and a command's work is bounded before it starts. The
//! simulator's own bounds (steps of a walk, integrator steps, the evaluation budget of a swing
//! phase, trajectory memory) are in [`biped_sim::limits`].
//!
//! | what | bound | why |
//! |---|---|---|
//! | steps of an iLQR walk (`--steps`, `steps`) | 1 … [`MAX_STEPS`] | the walk's bound ([`biped_sim::limits::MAX_STEPS`]) |
//! | horizon `T` of an iLQR file | [`MIN_HORIZON`] … [`MAX_HORIZON`] (0.01 … 5 s) | 10 to 5000 nodes of 1 ms; a step lasts well under 2 s |
//! | nodes `T/dt` of the optimal-control problem (`ocp --horizon`, `--dt`) | [`MAX_OCP_NODES`] = 1,000,000 | the solver holds about 4 KiB per node: 4 GiB |
//! | steps of a tuning walk (`tune --steps`) | [`MAX_TUNE_STEPS`] = 100,000 | thousands of walks per start |
//! | Nelder–Mead starts (`tune --starts`) | [`MAX_STARTS`] = 10,000 | |
//! | steps of a stage of the limit-cycle search (`ilqr-tune --schedule`) | [`MAX_SCHEDULE_STEPS`] = 10,000 | |
//! | targets of a sweep (`tune --range`, a record's `sweep.targets`) | [`MAX_TARGETS`] = 100,000 | |
//! | shards of a sweep (`tune --shard K/N`, a record's `sweep.shards`) | [`MAX_SHARDS`] = 1,000,000 | far above any job array |
//! | worker threads (`tune --threads`) | [`max_threads`]: [`THREADS_PER_CPU`] = 16 per available CPU | results do not depend on the count, more threads than CPUs gain nothing, and 100,000 threads take minutes to start |

pub use biped_sim::limits::MAX_STEPS;

/// Shortest horizon `T` of an iLQR parameters file (s).
pub const MIN_HORIZON: f64 = biped_sim::limits::ILQR_HORIZON.min;

/// Longest horizon `T` of an iLQR parameters file (s).
pub const MAX_HORIZON: f64 = biped_sim::limits::ILQR_HORIZON.max;

/// Most nodes `T/dt` of the optimal-control problem.
pub const MAX_OCP_NODES: usize = 1_000_000;

/// Most steps of the walk of the tuning objective.
pub const MAX_TUNE_STEPS: usize = 100_000;

/// Most Nelder–Mead starts of a tune.
pub const MAX_STARTS: usize = 10_000;

/// Most steps of one stage of the limit-cycle search.
pub const MAX_SCHEDULE_STEPS: usize = 10_000;

/// Most targets a sweep's range may hold.
pub const MAX_TARGETS: usize = 100_000;

/// Most shards a sweep may be split into.
pub const MAX_SHARDS: usize = 1_000_000;

/// Worker threads allowed per available CPU.
pub const THREADS_PER_CPU: usize = 16;

/// Most worker threads: [`THREADS_PER_CPU`] times the available parallelism (1 CPU when it
/// cannot be known).
pub fn max_threads() -> usize {
    THREADS_PER_CPU * std::thread::available_parallelism().map_or(1, |n| n.get())
}
