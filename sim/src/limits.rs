//! The bounds of the simulator's inputs, in one place: the `biped` tool's flags and the keys
//! of parameters files are checked against these same constants, so a value that a flag
//! refuses is refused in a file too (with the file and the key named), and every walk's
//! memory and time are bounded before it starts.
//!
//! | what | bound | why |
//! |---|---|---|
//! | steps of a walk (`--steps`, `steps`) | 1 … [`MAX_STEPS`] = 1,000,000 | a record per step is reserved up front; a million steps of `velocity-0.9` take about a minute |
//! | step of the fixed-step methods (`--dt`, `integrator.dt`) | [`MIN_DT`] = 1e-5 s … [`MAX_DT`] = 0.1 s | at 1e-5 s a swing phase that lasts to the 2 s step timeout takes 200,000 steps (800,000 RK4 evaluations), within [`PHASE_EVALUATIONS`]; a step of more than 0.1 s is a fifth of a swing phase |
//! | right-hand-side evaluations per swing phase | [`PHASE_EVALUATIONS`] = 1,000,000 | see below |
//! | trajectory samples held in memory | [`MAX_SAMPLE_BYTES`] = 4 GiB | see [`WalkConfig::sample_bytes_bound`](crate::WalkConfig::sample_bytes_bound) |
//! | size of a parameters file | [`MAX_FILE_BYTES`] = 1 MiB | the files hold a dozen numbers (`/dev/zero` is not one) |
//!
//! **The evaluation budget.** Each swing phase may spend at most
//! [`WalkConfig::phase_evaluations`](crate::WalkConfig::phase_evaluations) evaluations of the
//! right-hand side (default [`PHASE_EVALUATIONS`]); a phase that needs more ends the walk with
//! the outcome [`Outcome::TooStiff`](crate::Outcome::TooStiff) and its step number, as a fall
//! does. An explicit method's stable step shrinks as the controller's gains grow, so its
//! evaluations grow linearly with them: about 66 evaluations per unit of the derivative gains
//! k1D = k2D on `velocity-0.9` (66,000 at 1000, 6.6 million at 1e5, and minutes of work at
//! 1e9). The busiest step of any Table 1 row, of the iLQR presets (in all three plan
//! interpolations) and of the tuning bounds (k1D ≤ 400) takes a few thousand accepted steps,
//! at most a few tens of thousands of evaluations (`velocity-0.2`'s second step: 1,688
//! accepted steps; `ilqr-walk --interpolation zoh`: 5,317), so the budget leaves a margin of
//! 30 or more; it ends a phase after about 50 ms of work (release build), at gains of about
//! 15,000.

/// Most steps (impacts) a walk may be asked for.
pub const MAX_STEPS: usize = 1_000_000;

/// Smallest step of the fixed-step integrators (s).
pub const MIN_DT: f64 = 1e-5;

/// Largest step of the fixed-step integrators (s).
pub const MAX_DT: f64 = 0.1;

/// Default budget of right-hand-side evaluations per swing phase (see the module docs).
pub const PHASE_EVALUATIONS: usize = 1_000_000;

/// Most memory the trajectory samples of one walk may need (bytes, 4 GiB).
pub const MAX_SAMPLE_BYTES: u64 = 4 << 30;

/// Largest parameters file read (bytes, 1 MiB).
pub const MAX_FILE_BYTES: u64 = 1 << 20;

/// `bytes` in GiB with one decimal (e.g. `12.3 GiB`), for messages.
pub fn gib(bytes: f64) -> String {
    format!("{:.1} GiB", bytes / (1u64 << 30) as f64)
}
