//! Numerical integration of `ẋ = f(t, x)` over fixed-size states (report §2.5).
//!
//! The report integrates each swing phase with scipy's `solve_ivp` (RK45) and stops on the
//! swing foot reaching the ground, located by an event function. This module provides the same
//! machinery, allocation-free and statically dispatched, over `SVector<f64, N>`:
//!
//! * fixed-step methods ([`FixedStep`] with [`FixedMethod`]): explicit Euler, semi-implicit
//!   (symplectic) Euler and classic RK4, plus their single-step kernels
//!   ([`explicit_euler_step`], [`semi_implicit_euler_step`], [`rk4_step`]);
//! * the adaptive Dormand–Prince 5(4) pair ([`Dopri5`]), a re-implementation of scipy's
//!   `RK45` (error norm, initial step, step controller, FSAL, 4th-order dense output);
//! * event location ([`Events`], [`event`]), a per-step abort check and a fixed-rate observer,
//!   attached through [`Hooks`].
//!
//! Every run returns a [`Solution`] whose [`Outcome`] tells how it ended; a non-finite state is
//! an outcome ([`Outcome::NonFinite`]), never a panic. Invalid arguments are an
//! [`IntegrateError`]. A run may be given a budget of right-hand-side evaluations
//! ([`Dopri5::with_max_evaluations`], [`FixedStep::with_max_evaluations`]): a step that would
//! exceed it is not taken, and the run ends with [`Outcome::BudgetExhausted`], so that a stiff
//! problem costs bounded time.
//!
//! ```
//! use biped_sim::integrate::{event, Direction, Dopri5, Hooks, Outcome};
//! use nalgebra::SVector;
//!
//! // Harmonic oscillator q̈ = −q from q = 1: q first reaches 0 at t = π/2.
//! let f = |_t: f64, x: &SVector<f64, 2>| SVector::<f64, 2>::new(x[1], -x[0]);
//! let hooks = Hooks::new().events(event(|_t, x: &SVector<f64, 2>| x[0], Direction::Falling, true));
//! let sol = Dopri5::new(1e-10, 1e-12).unwrap().solve(f, 0.0, SVector::<f64, 2>::new(1.0, 0.0), 10.0, hooks).unwrap();
//! assert_eq!(sol.outcome, Outcome::Event { index: 0 });
//! assert!((sol.t - std::f64::consts::FRAC_PI_2).abs() < 1e-9);
//! ```

use nalgebra::SVector;

mod dopri5;
mod euler;
mod events;
mod fixed;
mod rk4;
mod root;
mod semi_implicit;

pub use dopri5::{dopri5_step, select_initial_step, DenseStep, Dopri5, Dopri5Step};
pub use euler::explicit_euler_step;
pub use events::{event, Direction, EventSet, Events, NoEvents};
pub use fixed::{FixedMethod, FixedStep};
pub use rk4::rk4_step;
pub use root::brent;
pub use semi_implicit::{semi_implicit_euler_step, semi_implicit_with_quadratures};

/// Right-hand side `ẋ = f(t, x)`.
///
/// Implemented for every closure `FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>`, so the
/// integrators are monomorphised over the caller's closure (no dynamic dispatch).
pub trait Rhs<const N: usize> {
    /// Evaluate `f(t, x)`.
    fn eval(&mut self, t: f64, x: &SVector<f64, N>) -> SVector<f64, N>;
}

impl<F, const N: usize> Rhs<N> for F
where
    F: FnMut(f64, &SVector<f64, N>) -> SVector<f64, N>,
{
    #[inline(always)]
    fn eval(&mut self, t: f64, x: &SVector<f64, N>) -> SVector<f64, N> {
        self(t, x)
    }
}

/// Per-step abort check: returning `true` stops the run with [`Outcome::Aborted`] (e.g. a
/// fall). Implemented for closures `FnMut(f64, &SVector<f64, N>) -> bool` and for [`NoAbort`].
pub trait AbortCheck<const N: usize> {
    /// Called with the state at the end of every accepted step.
    fn should_abort(&mut self, t: f64, x: &SVector<f64, N>) -> bool;
}

impl<F, const N: usize> AbortCheck<N> for F
where
    F: FnMut(f64, &SVector<f64, N>) -> bool,
{
    #[inline(always)]
    fn should_abort(&mut self, t: f64, x: &SVector<f64, N>) -> bool {
        self(t, x)
    }
}

/// No abort check.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoAbort;

impl<const N: usize> AbortCheck<N> for NoAbort {
    #[inline(always)]
    fn should_abort(&mut self, _t: f64, _x: &SVector<f64, N>) -> bool {
        false
    }
}

/// Receives the state at the fixed output times `t0 + k·period` (see [`Hooks::observe`]).
/// Implemented for closures `FnMut(f64, &SVector<f64, N>)` and for [`NoObserver`].
pub trait Observer<const N: usize> {
    /// `false` only for [`NoObserver`]: lets the drivers skip the output bookkeeping.
    const ACTIVE: bool = true;
    /// Called once per output time, in increasing time order.
    fn observe(&mut self, t: f64, x: &SVector<f64, N>);
}

impl<F, const N: usize> Observer<N> for F
where
    F: FnMut(f64, &SVector<f64, N>),
{
    #[inline(always)]
    fn observe(&mut self, t: f64, x: &SVector<f64, N>) {
        self(t, x)
    }
}

/// No observer.
#[derive(Debug, Clone, Copy, Default)]
pub struct NoObserver;

impl<const N: usize> Observer<N> for NoObserver {
    const ACTIVE: bool = false;
    #[inline(always)]
    fn observe(&mut self, _t: f64, _x: &SVector<f64, N>) {}
}

/// Optional event functions, abort check and observer of one run, built fluently:
/// `Hooks::new().events(..).abort(..).observe(period, ..)`.
#[derive(Debug, Clone)]
pub struct Hooks<E = NoEvents, A = NoAbort, O = NoObserver> {
    pub(crate) events: E,
    pub(crate) abort: A,
    pub(crate) observer: O,
    pub(crate) output_period: f64,
}

impl Hooks {
    /// No events, no abort check, no observer.
    pub fn new() -> Self {
        Hooks {
            events: NoEvents,
            abort: NoAbort,
            observer: NoObserver,
            output_period: f64::NAN,
        }
    }
}

impl Default for Hooks {
    fn default() -> Self {
        Self::new()
    }
}

impl<E, A, O> Hooks<E, A, O> {
    /// Attach event functions (see [`Events`] and [`event`]).
    pub fn events<E2>(self, events: E2) -> Hooks<E2, A, O> {
        Hooks {
            events,
            abort: self.abort,
            observer: self.observer,
            output_period: self.output_period,
        }
    }

    /// Attach an abort check, called with the state at the end of every accepted step.
    pub fn abort<A2>(self, abort: A2) -> Hooks<E, A2, O> {
        Hooks {
            events: self.events,
            abort,
            observer: self.observer,
            output_period: self.output_period,
        }
    }

    /// Attach an observer called at `t0 + k·period`, `k = 0, 1, …`, up to the end of the run.
    ///
    /// The adaptive method evaluates its dense output there; the fixed-step methods need
    /// `period` to be a whole multiple of `dt` and report their own step points. The last output
    /// time is `t_end` when `t_end − t0` is a multiple of `period` (to 1e-9 relative).
    pub fn observe<O2>(self, period: f64, observer: O2) -> Hooks<E, A, O2> {
        Hooks {
            events: self.events,
            abort: self.abort,
            observer,
            output_period: period,
        }
    }
}

/// How a run ended.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Outcome {
    /// Reached `t_end`.
    Completed,
    /// A terminal event fired; `index` is its position in the event set.
    Event {
        /// Index of the event function.
        index: usize,
    },
    /// The abort check returned `true` at the end of a step.
    Aborted,
    /// The state or the right-hand side became non-finite at `t_fail`; the solution holds the
    /// last finite state.
    NonFinite {
        /// Time at which the non-finite value appeared (the attempted step's end).
        t_fail: f64,
    },
    /// The adaptive step fell below 10 ulp of `t` (scipy's "step size too small").
    StepTooSmall,
    /// The next step would have spent more right-hand-side evaluations than the run's budget
    /// (`with_max_evaluations`); the solution holds the last accepted state.
    BudgetExhausted,
}

/// An event located during the run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EventHit<const N: usize> {
    /// Index of the event function that crossed zero.
    pub index: usize,
    /// Located event time.
    pub t: f64,
    /// State at `t`.
    pub x: SVector<f64, N>,
}

/// Work counters of a run.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Stats {
    /// Right-hand-side evaluations (including those spent locating events).
    pub n_rhs: usize,
    /// Accepted steps (for fixed-step methods: steps taken).
    pub n_accepted: usize,
    /// Rejected steps (always 0 for fixed-step methods).
    pub n_rejected: usize,
    /// Evaluations of the event functions.
    pub n_event_evals: usize,
}

/// Result of a run.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solution<const N: usize> {
    /// Final time (`t_end`, the terminal event time, or the last good time).
    pub t: f64,
    /// State at `t`.
    pub x: SVector<f64, N>,
    /// How the run ended.
    pub outcome: Outcome,
    /// The latest event located (the terminal one if the run ended on an event).
    pub last_event: Option<EventHit<N>>,
    /// Number of events located (terminal and non-terminal).
    pub n_events: usize,
    /// Work counters.
    pub stats: Stats,
}

impl<const N: usize> Solution<N> {
    /// `true` if the run ended on a terminal event.
    pub fn hit_event(&self) -> bool {
        matches!(self.outcome, Outcome::Event { .. })
    }
}

/// Invalid arguments to an integrator.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IntegrateError {
    /// A scalar argument out of its domain.
    #[error("invalid argument `{name}` = {value}: {reason}")]
    InvalidArgument {
        /// Argument name.
        name: &'static str,
        /// Offending value.
        value: f64,
        /// What was expected.
        reason: &'static str,
    },
    /// Semi-implicit Euler splits the state into (q, v) halves.
    #[error("semi-implicit Euler needs an even state dimension x = (q, v), got N = {0}")]
    OddDimension(usize),
    /// More quadrature states than the state has entries (see `with_quadratures`).
    #[error("{n_quad} quadrature states requested but the state has only N = {n} entries")]
    TooManyQuadratures {
        /// Requested quadrature states.
        n_quad: usize,
        /// State dimension.
        n: usize,
    },
}

pub(crate) fn invalid(name: &'static str, value: f64, reason: &'static str) -> IntegrateError {
    IntegrateError::InvalidArgument {
        name,
        value,
        reason,
    }
}

/// Common checks of the time span: finite `t0`, `t_end` with `t_end ≥ t0` (forward only).
pub(crate) fn check_span(t0: f64, t_end: f64) -> Result<(), IntegrateError> {
    if !t0.is_finite() {
        return Err(invalid("t0", t0, "must be finite"));
    }
    if !t_end.is_finite() {
        return Err(invalid("t_end", t_end, "must be finite"));
    }
    if t_end < t0 {
        return Err(invalid(
            "t_end",
            t_end,
            "must be >= t0 (integration is forward in time)",
        ));
    }
    Ok(())
}

/// Check of an observer's period (only when an observer is attached).
pub(crate) fn check_period(period: f64) -> Result<(), IntegrateError> {
    if !(period.is_finite() && period > 0.0) {
        return Err(invalid("output_period", period, "must be finite and > 0"));
    }
    Ok(())
}

/// Number of output intervals `n` such that `t0 + n·period ≤ t_end` (with 1e-9 slack).
#[inline]
pub(crate) fn n_outputs(span: f64, period: f64) -> u64 {
    (span / period + 1e-9).floor() as u64
}

#[inline(always)]
pub(crate) fn all_finite<const N: usize>(x: &SVector<f64, N>) -> bool {
    x.iter().all(|v| v.is_finite())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn closures_implement_traits() {
        let mut f = |t: f64, x: &SVector<f64, 2>| SVector::<f64, 2>::new(x[1], -x[0] + t);
        assert_eq!(
            Rhs::eval(&mut f, 1.0, &SVector::<f64, 2>::new(1.0, 2.0)),
            SVector::<f64, 2>::new(2.0, 0.0)
        );
        let mut a = |t: f64, _x: &SVector<f64, 2>| t > 1.0;
        assert!(AbortCheck::should_abort(
            &mut a,
            2.0,
            &SVector::<f64, 2>::new(0.0, 0.0)
        ));
        assert!(!AbortCheck::<2>::should_abort(
            &mut NoAbort,
            2.0,
            &SVector::<f64, 2>::new(0.0, 0.0)
        ));
        const { assert!(!<NoObserver as Observer<2>>::ACTIVE) };
    }

    #[test]
    fn span_checks() {
        assert!(check_span(0.0, 1.0).is_ok());
        assert!(check_span(0.0, 0.0).is_ok());
        assert!(check_span(1.0, 0.0).is_err());
        assert!(check_span(f64::NAN, 1.0).is_err());
        assert!(check_span(0.0, f64::INFINITY).is_err());
        assert_eq!(n_outputs(10.0, 0.1), 100);
        assert_eq!(n_outputs(1.0, 0.3), 3);
    }
}
