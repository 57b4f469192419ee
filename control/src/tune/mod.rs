//! Nelder–Mead tuning of the standard controller (report §2.6, MATLAB's `fminsearch`).
//!
//! The report tunes Φ = (q0, q̇0, k1P, k2P, k1D, k2D, α) — the initial state and the gains of
//! the standard controller, 11 numbers — by minimising eq 35,
//! `F(Φ) = w1·|ε − ε_d| + w2·CoT` (w1 = 3, w2 = 0.001), with 1000 for a failed walk. Here:
//!
//! * [`objective`]: F over a walk of N steps ([`Objective`], [`ObjectiveSpec`]), optionally
//!   with a first-step limit-cycle residual;
//! * [`bounds`]: box bounds by the `fminsearchbnd` sine transform ([`Bounds`]);
//! * [`nelder_mead`](mod@nelder_mead): one bounded, budgeted, interruptible Nelder–Mead run with restarts, on
//!   argmin's `NelderMead`;
//! * [`multistart`](mod@multistart): parallel multistart (rayon), reproducible for a seed on any number of
//!   threads;
//! * [`sweep`](mod@sweep): one target ([`tune_target`], with a continuation through intermediate
//!   targets when the start walks far from it), or a range of them warm-started along a chain
//!   ([`sweep()`]), split into shards for a cluster;
//! * [`output`]: a sweep's JSON lines, CSV and SVG, and the merge of shards;
//! * [`monitor`]: progress counters and the stop flag shared with a front end;
//! * [`newton`](mod@newton): the direct method — the gait as a fixed point of the step map at
//!   the target, solved by Gauss–Newton with the spectral radius as a constraint
//!   ([`tune_fixed_point`]).
//!
//! ```no_run
//! use biped_control::tune::{tune_target, Bounds, Monitor, MultistartSettings, ObjectiveSpec};
//! use biped_sim::params::{row, Criterion};
//!
//! let spec = ObjectiveSpec::new(Criterion::Velocity, 0.6).with_steps(30);
//! let start = row("velocity-0.9").unwrap().params();
//! let tuned = tune_target::<biped_dynamics::DefaultModel>(
//!     &spec, &start, &Bounds::default(), &MultistartSettings::default(), &Monitor::new(),
//! ).unwrap();
//! tuned.params.write("tuned.toml".as_ref()).unwrap();   // biped walk --params tuned.toml
//! println!("{} m/s, CoT {} J/m", tuned.eval().achieved, tuned.eval().cot);
//! ```

pub mod bounds;
pub mod monitor;
pub mod multistart;
pub mod nelder_mead;
pub mod newton;
pub mod objective;
pub mod output;
pub mod sweep;

pub use bounds::Bounds;
pub use monitor::Monitor;
pub use multistart::{multistart, start_rng, MultistartResult, MultistartSettings};
pub use nelder_mead::{nelder_mead, NmSettings, RunResult, StopReason};
pub use newton::{tune_fixed_point, FixedPointTune, NewtonTuneSettings};
pub use objective::{
    criterion_from_name, fixed_point_of, params_of, phi_of, Evaluation, Objective, ObjectiveError,
    ObjectiveSpec, Phi, CRITERION_NAMES, FAILURE, N_PHI, PERIODICITY_WEIGHT, PHI_NAMES,
};
pub use sweep::{
    best_row, chain_order, continuation_targets, report_span, sweep, tune_target, tuned_params,
    Shard, Stage, SweepInfo, SweepPlan, SweepRecord, TargetRange, Tuned, DEFAULT_TOLERANCE,
    STAGE_TOLERANCE,
};

/// Serde of an `f64` that may be NaN: NaN as `null` (JSON has no NaN), `null` back as NaN.
pub(crate) mod nan_as_null {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(v: &f64, s: S) -> Result<S::Ok, S::Error> {
        if v.is_finite() {
            s.serialize_f64(*v)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }
}
