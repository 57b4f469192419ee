//! One Nelder–Mead run (MATLAB's `fminsearch`, as the report used) on the shared harness
//! [`crate::nelder_mead`], on the unbounded variables of [`Bounds`], with an evaluation budget
//! and the stop flag of a [`Monitor`].
//!
//! * **Initial simplex** (as `fminsearch` builds it, with a floor): vertex 0 is the start
//!   `x0`; vertex `i` moves parameter `i` by `max(5 % of |x0ᵢ|, MIN_STEPᵢ)` (towards the
//!   inside of the box when the step would leave it). The vertices are mapped to `z` by the
//!   bounds' transform.
//! * **Budget**: at most `max_evals` walks. argmin's executor knows iterations, not
//!   evaluations, so the harness's exit condition ends the round once the budget is spent or a
//!   stop is requested; an iteration that would overrun it gets `+∞` for its
//!   remaining trial points without walking (so the count is exact and the simplex keeps its
//!   best vertex).
//! * **Restarts**: Nelder–Mead stalls in 11 dimensions (its simplex degenerates and crawls),
//!   so it is restarted from its best point with a fresh simplex every `restart_every` walks,
//!   and whenever it converges (standard deviation of the vertex values below
//!   `sd_tolerance`) with budget left — as is commonly done with `fminsearch` — until a
//!   converged round no longer improves the value or `restarts` are used.
//! * **Re-anchoring** (`reanchor`): at each restart the best point's initial state is replaced
//!   by the state its walk ended in (after the last impact) when that does not raise F. The
//!   tuned gains define a gait; the end state of a walk that has settled on it is a start
//!   without transient, so later gain changes are tried from a state on the gait instead of
//!   an initial state that fits the old gains only.
//! * **Early stop** (`stop_within`, off by default): the run ends once a completed walk is
//!   within that relative error of the target (the intermediate stages of a continuation).
//! * The best point is tracked by the objective wrapper over every evaluation (ties keep the
//!   earlier point), so an interrupted run still returns the best walk it has seen, with its
//!   criterion and cost of transport, without walking again.

use std::cell::{Cell, RefCell};

use argmin::core::{CostFunction, Error as ArgminError};
use biped_dynamics::Model;
use serde::{Deserialize, Serialize};

use super::bounds::Bounds;
use super::monitor::Monitor;
use super::objective::{Evaluation, Objective, Phi, N_PHI};
use crate::nelder_mead::{self as nm, RoundEnd};

/// Floor of the initial simplex step of each parameter: 0.02 rad, 0.1 rad/s, 5 N·m/rad,
/// 2 and 0.5 N·m·s/rad, 0.02 rad.
pub const MIN_STEP: Phi = [0.02, 0.02, 0.02, 0.1, 0.1, 0.1, 5.0, 5.0, 2.0, 0.5, 0.02];

pub use crate::nelder_mead::REL_STEP;

/// Settings of one Nelder–Mead run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct NmSettings {
    /// Walks allowed (the initial simplex included).
    pub max_evals: u64,
    /// Convergence: the standard deviation of the simplex's objective values below this.
    pub sd_tolerance: f64,
    /// Most restarts (fresh simplex at the best point).
    pub restarts: usize,
    /// Restart after this many walks of a round (0: only on convergence).
    pub restart_every: u64,
    /// At a restart, start the best point from the end state of its walk when that does not
    /// raise F.
    pub reanchor: bool,
    /// Stop as soon as a completed walk is within this relative error of the target
    /// (0: off; used by the intermediate stages of a continuation, which need only get there).
    pub stop_within: f64,
}

impl Default for NmSettings {
    fn default() -> Self {
        NmSettings {
            max_evals: 2000,
            sd_tolerance: 1e-7,
            restarts: 100,
            restart_every: 500,
            reanchor: true,
            stop_within: 0.0,
        }
    }
}

/// Why a run ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum StopReason {
    /// The simplex converged and a restart did not improve.
    Converged,
    /// The evaluation budget is spent.
    MaxEvaluations,
    /// A stop was requested (Ctrl-C).
    Interrupted,
    /// A walk got within `stop_within` of the target.
    Reached,
}

/// The result of a run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct RunResult {
    /// Best Φ found.
    pub phi: Phi,
    /// Its evaluation.
    pub eval: Evaluation,
    /// F at the start point.
    pub start_value: f64,
    /// Walks done.
    pub evaluations: u64,
    /// Nelder–Mead iterations over all rounds.
    pub iterations: u64,
    /// Restarts done.
    pub restarts: usize,
    /// Restarts whose re-anchored start was taken.
    pub reanchored: usize,
    /// Why it ended.
    pub stop: StopReason,
}

/// The initial simplex step of each parameter at `x`.
pub fn initial_steps(x: &Phi) -> Phi {
    nm::initial_steps(x, &MIN_STEP)
}

/// The walks of a run: budget, counts and the best point, shared by the cost function, the
/// solver wrapper and the restart loop.
struct Tracker<'a, M: Model> {
    objective: &'a Objective<M>,
    bounds: &'a Bounds,
    monitor: &'a Monitor,
    evals: Cell<u64>,
    budget: u64,
    /// Walks at the start of the current round, and the round's length (0: unlimited).
    round: Cell<(u64, u64)>,
    best: RefCell<Option<(Phi, Evaluation)>>,
}

impl<M: Model> Tracker<'_, M> {
    /// Walk `x` (in the box) unless the budget is spent or a stop was requested; keep the best.
    fn eval(&self, x: &Phi) -> Option<Evaluation> {
        if self.evals.get() >= self.budget || self.monitor.stopped() {
            return None;
        }
        let e = self.objective.evaluate(x);
        self.evals.set(self.evals.get() + 1);
        self.monitor.record(e.value);
        let mut best = self.best.borrow_mut();
        if best.as_ref().is_none_or(|(_, b)| e.value < b.value) {
            *best = Some((*x, e));
        }
        Some(e)
    }

    fn best(&self) -> (Phi, Evaluation) {
        self.best.borrow().expect("the start was evaluated")
    }

    /// The best walk is within `tol` (relative) of the target.
    fn reached(&self, tol: f64) -> bool {
        let target = self.objective.spec().target;
        tol > 0.0
            && self
                .best
                .borrow()
                .is_some_and(|(_, e)| e.completed() && (e.achieved - target).abs() <= tol * target)
    }

    fn round_over(&self) -> bool {
        let (from, len) = self.round.get();
        len > 0 && self.evals.get() >= from + len
    }
}

/// The cost function on the unbounded variables (`+∞` once the budget is spent).
struct Cost<'t, 'a, M: Model>(&'t Tracker<'a, M>);

impl<M: Model> CostFunction for Cost<'_, '_, M> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, z: &Self::Param) -> Result<f64, ArgminError> {
        let x = self.0.bounds.to_box(z);
        Ok(self.0.eval(&x).map_or(f64::INFINITY, |e| e.value))
    }
}

impl<M: Model> Tracker<'_, M> {
    /// Why the current round must end before its next iteration, if it must.
    fn exit(&self, stop_within: f64) -> Option<&'static str> {
        if self.monitor.stopped() {
            Some(nm::EXIT_STOPPED)
        } else if self.evals.get() >= self.budget {
            Some(nm::EXIT_BUDGET)
        } else if self.reached(stop_within) {
            Some(nm::EXIT_REACHED)
        } else if self.round_over() {
            Some(nm::EXIT_RESTART)
        } else {
            None
        }
    }
}

/// The initial simplex around `x0` in the unbounded variables.
fn simplex(bounds: &Bounds, x0: &Phi) -> Vec<Vec<f64>> {
    let steps = initial_steps(x0);
    let z0 = bounds.to_unbounded(x0);
    let mut vertices = vec![z0.clone()];
    for i in 0..N_PHI {
        let mut x = *x0;
        let up = x0[i] + steps[i];
        x[i] = if up <= bounds.upper[i] {
            up
        } else {
            x0[i] - steps[i]
        };
        let mut z = bounds.to_unbounded(&bounds.clamp(&x));
        if (z[i] - z0[i]).abs() < 1e-12 {
            // A fixed parameter (equal bounds): any move of z keeps x, but keeps the simplex
            // non-degenerate.
            z[i] = z0[i] + 0.1;
        }
        vertices.push(z);
    }
    vertices
}

/// Minimise `objective` from `x0` (clamped into `bounds`) with Nelder–Mead.
pub fn nelder_mead<M: Model>(
    objective: &Objective<M>,
    bounds: &Bounds,
    x0: &Phi,
    settings: &NmSettings,
    monitor: &Monitor,
) -> RunResult {
    let tracker = Tracker {
        objective,
        bounds,
        monitor,
        evals: Cell::new(0),
        budget: settings.max_evals.max(1),
        round: Cell::new((0, 0)),
        best: RefCell::new(None),
    };
    let mut x = bounds.clamp(x0);
    // The start is walked even when stopped, so that there is a result.
    let start_value = {
        let e = objective.evaluate(&x);
        tracker.evals.set(1);
        monitor.record(e.value);
        *tracker.best.borrow_mut() = Some((x, e));
        e.value
    };
    let (mut iterations, mut restarts, mut reanchored) = (0, 0, 0);
    let mut round_start = start_value;
    let stop = loop {
        if monitor.stopped() {
            break StopReason::Interrupted;
        }
        if tracker.reached(settings.stop_within) {
            break StopReason::Reached;
        }
        // A round needs at least its initial simplex.
        if tracker.evals.get() + N_PHI as u64 + 1 > tracker.budget {
            break StopReason::MaxEvaluations;
        }
        tracker
            .round
            .set((tracker.evals.get(), settings.restart_every));
        let round = nm::round(
            Cost(&tracker),
            simplex(bounds, &x),
            settings.sd_tolerance,
            None,
            || tracker.exit(settings.stop_within),
        );
        iterations += round.iterations;
        let converged = match round.end {
            RoundEnd::Exit(r) if r == nm::EXIT_STOPPED => break StopReason::Interrupted,
            RoundEnd::Exit(r) if r == nm::EXIT_BUDGET => break StopReason::MaxEvaluations,
            RoundEnd::Exit(r) if r == nm::EXIT_REACHED => break StopReason::Reached,
            RoundEnd::Exit(_) | RoundEnd::MaxIterations => false,
            RoundEnd::Converged => true,
        };
        let (best_x, best_e) = tracker.best();
        // A converged round that did not improve ends the run.
        let improved = best_e.value < round_start - 1e-12 * round_start.abs().max(1.0);
        if (converged && !improved) || restarts >= settings.restarts {
            break StopReason::Converged;
        }
        restarts += 1;
        x = best_x;
        if settings.reanchor && best_e.completed() {
            let mut y = best_x;
            y[..6].copy_from_slice(&best_e.x_end);
            let y = bounds.clamp(&y);
            match tracker.eval(&y) {
                Some(e) if e.value <= best_e.value => {
                    x = y;
                    reanchored += 1;
                }
                Some(_) => {}
                None => continue,
            }
        }
        round_start = tracker.best().1.value;
    };
    let (phi, eval) = tracker.best();
    RunResult {
        phi,
        eval,
        start_value,
        evaluations: tracker.evals.get(),
        iterations,
        restarts,
        reanchored,
        stop,
    }
}
