//! The Nelder–Mead harness of both searches (the standard controller's tuning, eq 35, and the
//! iLQR limit-cycle search, eq 45): one round of argmin's [`NelderMead`] (MATLAB's
//! `fminsearch`, as the report used) from a given simplex, ended by the simplex's convergence,
//! an iteration limit or a caller's condition (an evaluation budget, a stop request, a target
//! reached), and `fminsearch`'s initial simplex.

use argmin::core::{
    CostFunction, Error as ArgminError, Executor, IterState, Problem, Solver, State as _,
    TerminationReason, TerminationStatus, KV,
};
use argmin::solver::neldermead::NelderMead;

/// `fminsearch`'s relative initial simplex step (5 %).
pub const REL_STEP: f64 = 0.05;

/// The initial simplex step of each parameter at `x`: `max(REL_STEP·|xᵢ|, floorᵢ)`.
pub fn initial_steps<const N: usize>(x: &[f64; N], floor: &[f64; N]) -> [f64; N] {
    std::array::from_fn(|i| (REL_STEP * x[i].abs()).max(floor[i]))
}

/// How a round ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum RoundEnd {
    /// The simplex converged (standard deviation of its values below the tolerance).
    Converged,
    /// The iteration limit was reached.
    MaxIterations,
    /// The caller's condition ended it, with the caller's reason.
    Exit(String),
}

/// One round's outcome.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Round {
    /// Nelder–Mead iterations done.
    pub iterations: u64,
    /// Why the round ended.
    pub end: RoundEnd,
}

type NmState = IterState<Vec<f64>, (), (), (), (), f64>;

/// argmin's Nelder–Mead with one more way to end: the caller's condition, checked before
/// every iteration.
struct WithExit<F> {
    inner: NelderMead<Vec<f64>, f64>,
    exit: F,
}

impl<O, F> Solver<O, NmState> for WithExit<F>
where
    O: CostFunction<Param = Vec<f64>, Output = f64>,
    F: Fn() -> Option<&'static str>,
{
    fn name(&self) -> &str {
        "Nelder-Mead"
    }

    fn init(
        &mut self,
        problem: &mut Problem<O>,
        state: NmState,
    ) -> Result<(NmState, Option<KV>), ArgminError> {
        self.inner.init(problem, state)
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<O>,
        state: NmState,
    ) -> Result<(NmState, Option<KV>), ArgminError> {
        self.inner.next_iter(problem, state)
    }

    fn terminate(&mut self, state: &NmState) -> TerminationStatus {
        if let Some(reason) = (self.exit)() {
            return TerminationStatus::Terminated(TerminationReason::SolverExit(reason.into()));
        }
        <NelderMead<Vec<f64>, f64> as Solver<O, NmState>>::terminate(&mut self.inner, state)
    }
}

/// Runs one Nelder–Mead round on `cost` from `simplex` (`n + 1` vertices of `n` numbers):
/// until the standard deviation of the vertex values is below `sd_tolerance`, `max_iterations`
/// are done (`None`: no limit) or `exit` returns a reason.
pub fn round<C, F>(
    cost: C,
    simplex: Vec<Vec<f64>>,
    sd_tolerance: f64,
    max_iterations: Option<u64>,
    exit: F,
) -> Round
where
    C: CostFunction<Param = Vec<f64>, Output = f64>,
    F: Fn() -> Option<&'static str>,
{
    let inner = NelderMead::new(simplex)
        .with_sd_tolerance(sd_tolerance.max(0.0))
        .expect("a tolerance >= 0");
    let mut executor = Executor::new(cost, WithExit { inner, exit });
    if let Some(n) = max_iterations {
        executor = executor.configure(|s| s.max_iters(n));
    }
    match executor.run() {
        Ok(res) => {
            let end = match &res.state().termination_status {
                TerminationStatus::Terminated(TerminationReason::SolverExit(r)) => {
                    RoundEnd::Exit(r.clone())
                }
                TerminationStatus::Terminated(TerminationReason::MaxItersReached) => {
                    RoundEnd::MaxIterations
                }
                _ => RoundEnd::Converged,
            };
            Round {
                iterations: res.state().get_iter(),
                end,
            }
        }
        // The cost functions of this crate never fail, so neither does the executor.
        Err(_) => Round {
            iterations: 0,
            end: RoundEnd::Converged,
        },
    }
}

/// Exit reason: the evaluation budget is spent.
pub const EXIT_BUDGET: &str = "evaluation budget spent";
/// Exit reason: the round reached its length and restarts.
pub const EXIT_RESTART: &str = "restart";
/// Exit reason: the target is reached.
pub const EXIT_REACHED: &str = "target reached";
/// Exit reason: a stop was requested (Ctrl-C, SIGTERM).
pub const EXIT_STOPPED: &str = "stopped";
