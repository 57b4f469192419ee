//! Box-FDDP: feasibility-driven DDP with control limits.
//!
//! Algorithm of Crocoddyl 3.x's `SolverBoxFDDP` (which derives from `SolverFDDP` and
//! `SolverDDP`); references: Mastalli et al., ICRA 2020 (FDDP) and Autonomous Robots 2022
//! (Box-FDDP); box QP of Tassa, Mansard & Todorov, ICRA 2014.
//!
//! Per iteration:
//! 1. *Derivatives* at the current `(xs, us)` (only after an accepted step), and the gaps
//!    `f_0 = x0 − x_0`, `f_{t+1} = f_t(x_t, u_t) − x_{t+1}`.
//! 2. *Backward pass* with regularisation `μ` on `Vxx_T`, `Quu` and `Vxx_t`; while the guess
//!    is infeasible the value gradient is shifted by the gaps (`Vx += Vxx f`) and the gains
//!    are those of unconstrained DDP (Cholesky of `Quu`); once feasible, nodes with control
//!    limits solve the box QP `min ½δuᵀQuuδu + Quᵀδu, u_lb − u ≤ δu ≤ u_ub − u`, the
//!    feedforward is `k = −δu*` and the feedback `K = Quu_ff⁻¹ Qux` on the free subspace
//!    (zero rows for clamped controls), and `Qu` is zeroed on the clamped controls.
//!    A failed factorisation or a non-finite value raises `μ` (×10) and retries.
//! 3. *Line search* over `α = 1, ½, …, 2⁻⁹`: nonlinear rollout
//!    `x̂_t = x̂⁺_{t−1} + (α − 1) f_t` (plain rollout if feasible or `α = 1`),
//!    `û_t = clamp(u_t − α k_t − K_t (x̂_t − x_t))`; the expected improvement
//!    `ΔV_exp = α (d₁ + ½ α d₂)` with the FDDP gap terms; acceptance
//!    `|d₁| < th_grad` or `ΔV > th_acceptstep · ΔV_exp` when `ΔV_exp ≥ 0`, and
//!    `ΔV > th_acceptnegstep · ΔV_exp` otherwise. A full step (`α = 1`) makes the guess
//!    feasible.
//! 4. `μ ← μ / 10` if `α > th_stepdec`, `μ ← 10 μ` if `α ≤ th_stepinc` (give up at
//!    `μ = reg_max`); stop when the iteration started feasible, accepted a step, and
//!    `|d₁ + ½ d₂| < th_stop`.
//!
//! Sign conventions are Crocoddyl's: the policy is `u = u_t − α k_t − K_t (x − x_t)`.
//!
//! Provenance of the defaults and formulas (Crocoddyl repository `loco-3d/crocoddyl`,
//! 3.0–3.2 line): `src/core/solvers/ddp.cpp` (solve loop, regularisation 1e-9…1e9 with
//! factors 10/10, `th_grad` 1e-12, `th_stepdec` 0.5, `th_stepinc` 0.01, `α = 2⁻ⁿ`,
//! backward pass, stopping criterion `|d₁ + ½d₂|`), `src/core/solvers/fddp.cpp`
//! (`th_acceptnegstep` 2, gap-aware expected improvement, feasibility-driven rollout),
//! `src/core/solver-base.cpp` (`th_acceptstep` 0.1, gaps in L∞), `src/core/solvers/
//! box-fddp.cpp` (`th_stop` 5e-5, QP settings, clamped forward pass, free-subspace gains),
//! `src/core/solvers/box-qp.cpp`. Crocoddyl's development branch after 3.2.1 (merit
//! function, new expected improvement, `reg_decfactor` 5, `th_acceptnegstep` 8, a
//! reworked box QP) is *not* what this module implements.
//!
//! Iteration count: [`SolveSummary::iterations`] counts performed iterations; Crocoddyl's
//! `solver.iter` after a converged solve is one less (the 0-based index of the last one).
//!
//! Implementation differences that change results only by rounding: for `NX ≤ 8` and
//! `NU ≤ 8` the Riccati step runs on 8-lane SIMD columns (`riccati`, with padded copies of
//! the derivatives made when they are evaluated; [`FddpSettings::generic_riccati`] selects
//! the nalgebra step); `Quu⁻¹` of one or two controls is computed in closed form (Eigen's
//! LLT in Crocoddyl); the box QP has straight-line fast paths for its common exits (see
//! [`crate::boxqp`]). Every solve starts from zero feedforward/feedback terms (the box QP's
//! warm start), like a freshly constructed Crocoddyl solver, so that repeated solves of one
//! solver do not depend on their history.
//!
//! Implementation choices that do not change results:
//! * the line search rolls out two step lengths at once (two independent dependency chains
//!   from node to node, which the CPU overlaps) and takes the first accepted in order; the
//!   second lane's model data are a spare set, swapped with the problem's when its step is
//!   accepted;
//! * from a feasible guess the expected improvement does not depend on the trial, so when
//!   every model declares its cost non-negative ([`RunningModel::cost_is_nonnegative`]) a
//!   trial stops as soon as its partial cost rules out acceptance (but for the last step
//!   length, whose figures the record reports when every trial fails);
//! * the value function depends on the box QP only through its clamped set (the free
//!   inverse is recomputed from `Quu` for that set, see `boxqp::masked_inverse`), so that
//!   the Riccati recursion need not wait for the QP's iterations.
//!
//! A caveat inherited from Crocoddyl: the box QP's `th_grad` (1e-5) is absolute and the QP
//! is warm-started with the previous `k` (`= −δu`, the opposite sign of its variable). On
//! problems whose `Quu` is small (≈ 10⁻⁵ for controls weighted 10⁻² and integrated with
//! dt = 1 ms) the QP then returns the sign-flipped warm start near the optimum, and the
//! solver alternates between two trajectories without meeting `th_stop`; a tighter
//! `qp.th_grad` cures this (see `ocp::ocp_settings`).

use std::time::{Duration, Instant};

use crate::action::{RunningData, RunningModel, TerminalData, TerminalModel};
use crate::boxqp::{masked_inverse, spd_inverse, BoxQp, BoxQpSettings};
use crate::problem::ShootingProblem;
use crate::riccati::{self, LqNode, Value};
use crate::{Matrix, Vector};

/// Number of step lengths tried per rollout of the line search.
const LANES: usize = 2;

/// Solver settings; defaults are Crocoddyl 3.x's for `SolverBoxFDDP`.
#[derive(Clone, Debug, PartialEq)]
pub struct FddpSettings {
    /// Maximum number of iterations (Crocoddyl's `solve(maxiter = 100)`).
    pub max_iter: usize,
    /// Stopping tolerance on `|d₁ + ½ d₂|` (Box-FDDP: 5e-5).
    pub th_stop: f64,
    /// Armijo ratio for descent steps (0.1).
    pub th_acceptstep: f64,
    /// Ratio for steps with negative expected improvement (FDDP: 2).
    pub th_acceptnegstep: f64,
    /// Expected-gradient tolerance accepting any step (1e-12).
    pub th_grad: f64,
    /// Step length above which the regularisation decreases (0.5).
    pub th_stepdec: f64,
    /// Step length at or below which the regularisation increases (0.01).
    pub th_stepinc: f64,
    /// Initial regularisation (`init_reg = NaN` → `reg_min` = 1e-9 in Crocoddyl).
    pub reg_init: f64,
    /// Minimum regularisation (1e-9).
    pub reg_min: f64,
    /// Maximum regularisation (1e9); reaching it stops the solver.
    pub reg_max: f64,
    /// Regularisation increase factor (10).
    pub reg_incfactor: f64,
    /// Regularisation decrease factor (10).
    pub reg_decfactor: f64,
    /// Line-search step lengths, tried in order (`2⁻ⁿ`, `n = 0..10`).
    pub alphas: Vec<f64>,
    /// Box-QP settings (100 iterations, 0.1, 1e-5, 0).
    pub qp: BoxQpSettings,
    /// Record an [`IterationRecord`] per iteration (true).
    pub record_iterations: bool,
    /// Use the generic (nalgebra) Riccati step even where the SIMD one applies
    /// (`NX ≤ 8`, `NU ≤ 8`; false). Both compute the same formulas; the results differ by
    /// rounding.
    pub generic_riccati: bool,
}

impl Default for FddpSettings {
    fn default() -> Self {
        Self {
            max_iter: 100,
            th_stop: 5e-5,
            th_acceptstep: 0.1,
            th_acceptnegstep: 2.0,
            th_grad: 1e-12,
            th_stepdec: 0.5,
            th_stepinc: 0.01,
            reg_init: 1e-9,
            reg_min: 1e-9,
            reg_max: 1e9,
            reg_incfactor: 10.0,
            reg_decfactor: 10.0,
            alphas: (0..10).map(|n| 1.0 / 2f64.powi(n)).collect(),
            qp: BoxQpSettings::default(),
            record_iterations: true,
            generic_riccati: false,
        }
    }
}

/// What happened in one iteration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IterationRecord {
    /// Iteration index (0-based, Crocoddyl's `iter`).
    pub iter: usize,
    /// Cost after the iteration (the accepted candidate's, or unchanged).
    pub cost: f64,
    /// Whether the iteration started from a dynamically feasible guess.
    pub was_feasible: bool,
    /// Infinity norm of the gaps at the start of the iteration (Crocoddyl's `ffeas`).
    pub gap_norm: f64,
    /// Regularisation used by the (successful) backward pass.
    pub preg: f64,
    /// Number of failed backward passes before the successful one.
    pub backward_retries: usize,
    /// `d₁`: first-order expected improvement (Crocoddyl's `d[0]`, "grad").
    pub d1: f64,
    /// `d₂`: second-order expected improvement (Crocoddyl's `d[1]`).
    pub d2: f64,
    /// Expected improvement `α (d₁ + ½ α d₂)` of the last tried step.
    pub expected_improvement: f64,
    /// Actual improvement `cost − cost_try` of the last tried step. (When that step's
    /// rollout is not finite, this and the expected improvement are the previous step's, as
    /// in Crocoddyl; should that one have stopped early, see
    /// [`RunningModel::cost_is_nonnegative`], its partial cost stands for `cost_try`.)
    pub actual_improvement: f64,
    /// Last tried (accepted, if `accepted`) step length.
    pub steplength: f64,
    /// Whether a step was accepted.
    pub accepted: bool,
    /// Stopping criterion `|d₁ + ½ d₂|`.
    pub stop: f64,
    /// Wall time of the derivative evaluation (`calc_diff`, zero when skipped).
    pub t_calc_diff: Duration,
    /// Wall time of the backward pass(es).
    pub t_backward: Duration,
    /// Wall time of the line search (all forward passes).
    pub t_forward: Duration,
}

/// Why the solver returned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SolveStatus {
    /// The stopping criterion was met.
    Converged,
    /// `max_iter` iterations were performed.
    MaxIterations,
    /// The regularisation reached `reg_max`.
    RegularizationLimit,
}

/// Summary returned by [`BoxFddp::solve`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolveSummary {
    /// Why the solver returned.
    pub status: SolveStatus,
    /// `status == Converged`.
    pub converged: bool,
    /// Number of iterations performed (Crocoddyl's `iter + 1` on convergence).
    pub iterations: usize,
    /// Cost of the returned trajectory.
    pub cost: f64,
    /// Last stopping criterion.
    pub stop: f64,
    /// Whether the returned trajectory is dynamically feasible.
    pub is_feasible: bool,
    /// Final regularisation.
    pub preg: f64,
}

/// Owned copy of a solution.
#[derive(Clone, Debug)]
pub struct Solution<const NX: usize, const NU: usize> {
    /// States `x_0 … x_N` of the trajectory.
    pub xs: Vec<Vector<NX>>,
    /// Controls `u_0 … u_{N−1}`.
    pub us: Vec<Vector<NU>>,
    /// Feedback gains `K_t` (`u = u_t − K_t (x − x_t)`).
    pub feedback: Vec<Matrix<NU, NX>>,
    /// Feedforward terms `k_t` of the last backward pass.
    pub feedforward: Vec<Vector<NU>>,
    /// Summary of the solve that produced it.
    pub summary: SolveSummary,
    /// Per-iteration records of that solve (empty unless `record_iterations`).
    pub records: Vec<IterationRecord>,
}

/// Box-FDDP solver owning its shooting problem and all per-node workspaces.
pub struct BoxFddp<const NX: usize, const NU: usize, R, T>
where
    R: RunningModel<NX, NU>,
    T: TerminalModel<NX>,
{
    problem: ShootingProblem<NX, NU, R, T>,
    settings: FddpSettings,
    qp: BoxQp<NU>,
    xs: Vec<Vector<NX>>,
    us: Vec<Vector<NU>>,
    /// Trial trajectories of the line search's lanes.
    xs_try: [Vec<Vector<NX>>; LANES],
    us_try: [Vec<Vector<NU>>; LANES],
    /// Data of lane 1's trials (lane 0 uses the problem's; an accepted lane-1 trial swaps).
    spare_datas: Vec<RunningData<NX, NU, R::Extra>>,
    spare_terminal: TerminalData<NX, T::Extra>,
    fs: Vec<Vector<NX>>,
    vx: Vec<Vector<NX>>,
    vxx: Vec<Matrix<NX, NX>>,
    qu: Vec<Vector<NU>>,
    quuk: Vec<Vector<NU>>,
    k: Vec<Vector<NU>>,
    kk: Vec<Matrix<NU, NX>>,
    clamped: Vec<[bool; NU]>,
    /// Padded copies of the derivatives for the SIMD Riccati step (empty when it does not
    /// apply to `NX`, `NU`).
    lq: Vec<LqNode<NX, NU>>,
    records: Vec<IterationRecord>,
    cost: f64,
    cost_try: [f64; LANES],
    preg: f64,
    dg: f64,
    dq: f64,
    d: [f64; 2],
    dv: f64,
    dvexp: f64,
    steplength: f64,
    stop: f64,
    ffeas: f64,
    is_feasible: bool,
    was_feasible: bool,
    iter: usize,
}

#[inline(always)]
fn add_diag<const N: usize>(m: &mut Matrix<N, N>, v: f64) {
    for i in 0..N {
        m[(i, i)] += v;
    }
}

#[inline(always)]
fn all_finite<const R: usize, const C: usize>(m: &Matrix<R, C>) -> bool {
    m.iter().all(|v| v.is_finite())
}

/// `c + fᵀ a` for a product known to be symmetric (`a = V f` with `V` symmetric): only
/// the lower triangle is computed (column dot products), then mirrored.
#[inline(always)]
fn sym_add_tr_mul<const R: usize, const C: usize>(
    c: &Matrix<C, C>,
    f: &Matrix<R, C>,
    a: &Matrix<R, C>,
) -> Matrix<C, C> {
    let mut out = *c;
    for j in 0..C {
        let aj = a.column(j);
        for i in j..C {
            let v = out[(i, j)] + f.column(i).dot(&aj);
            out[(i, j)] = v;
            out[(j, i)] = v;
        }
    }
    out
}

/// The symmetric matrix whose lower triangle is that of `m`.
#[inline(always)]
fn lower_to_symmetric<const N: usize>(m: &Matrix<N, N>) -> Matrix<N, N> {
    let mut out = *m;
    for j in 0..N {
        for i in (j + 1)..N {
            out[(j, i)] = out[(i, j)];
        }
    }
    out
}

/// Whether `v` and `m` are finite, through a vectorisable sum (a NaN or an infinity makes
/// the sum non-finite; so would an overflowing sum of huge entries).
#[inline(always)]
fn all_finite_sum<const N: usize>(v: &Vector<N>, m: &Matrix<N, N>) -> bool {
    let mut acc = *v;
    for j in 0..N {
        acc += m.column(j);
    }
    acc.sum().is_finite()
}

/// One lane of [`BoxFddp::forward_pass`]: a trial rollout in progress.
struct Trial<const NX: usize> {
    alpha: f64,
    threshold: Option<f64>,
    /// Plain rollout (feasible guess or full step) rather than gap-closing.
    rollout: bool,
    /// Next state `f(x̂_t, û_t)` of the last node done.
    x: Vector<NX>,
    cost: f64,
    running: bool,
    finite: bool,
}

/// The current trajectory and policy a trial rollout departs from.
struct Current<'a, const NX: usize, const NU: usize> {
    xs: &'a [Vector<NX>],
    us: &'a [Vector<NU>],
    k: &'a [Vector<NU>],
    kk: &'a [Matrix<NU, NX>],
    fs: &'a [Vector<NX>],
    cost: f64,
}

impl<const NX: usize> Trial<NX> {
    /// The trial state at a node whose gap is `f`: `x̂ = f(x̂⁻, û⁻) + (α − 1) f`.
    #[inline(always)]
    fn state(&self, f: &Vector<NX>) -> Vector<NX> {
        if self.rollout {
            self.x
        } else {
            self.x + f * (self.alpha - 1.0)
        }
    }

    /// Node `t`: state, clamped control (written to `x_out`, `u_out`), the model's `calc`;
    /// stops the lane on a non-finite value or once its partial cost exceeds the threshold.
    #[inline(always)]
    fn node<const NU: usize, R: RunningModel<NX, NU>>(
        &mut self,
        t: usize,
        m: &R,
        d: &mut RunningData<NX, NU, R::Extra>,
        cur: &Current<'_, NX, NU>,
        x_out: &mut Vector<NX>,
        u_out: &mut Vector<NU>,
    ) {
        let x = self.state(&cur.fs[t]);
        let dx = x - cur.xs[t];
        let mut u = cur.us[t] - cur.k[t] * self.alpha - cur.kk[t] * dx;
        if m.has_control_limits() {
            u = u.sup(&m.u_lb()).inf(&m.u_ub());
        }
        *x_out = x;
        *u_out = u;
        m.calc(d, &x, &u);
        self.x = d.xnext;
        self.cost += d.cost;
        if !self.cost.is_finite() || !all_finite(&self.x) {
            (self.running, self.finite) = (false, false);
        } else if let Some(threshold) = self.threshold {
            self.running = cur.cost - self.cost > threshold;
        }
    }
}

impl<const NX: usize, const NU: usize, R, T> BoxFddp<NX, NU, R, T>
where
    R: RunningModel<NX, NU>,
    T: TerminalModel<NX>,
{
    /// Builds the solver with Crocoddyl's default settings.
    pub fn new(problem: ShootingProblem<NX, NU, R, T>) -> Self {
        Self::with_settings(problem, FddpSettings::default())
    }

    /// Builds the solver; allocates every per-node workspace.
    pub fn with_settings(problem: ShootingProblem<NX, NU, R, T>, settings: FddpSettings) -> Self {
        let n = problem.horizon();
        let x0 = problem.x0;
        Self {
            qp: BoxQp::new(settings.qp),
            xs: vec![x0; n + 1],
            us: vec![Vector::zeros(); n],
            xs_try: [vec![x0; n + 1], vec![x0; n + 1]],
            us_try: [vec![Vector::zeros(); n], vec![Vector::zeros(); n]],
            spare_datas: problem
                .running_models
                .iter()
                .map(|m| m.create_data())
                .collect(),
            spare_terminal: problem.terminal_model.create_data(),
            fs: vec![Vector::zeros(); n + 1],
            vx: vec![Vector::zeros(); n + 1],
            vxx: vec![Matrix::zeros(); n + 1],
            qu: vec![Vector::zeros(); n],
            quuk: vec![Vector::zeros(); n],
            k: vec![Vector::zeros(); n],
            kk: vec![Matrix::zeros(); n],
            clamped: vec![[false; NU]; n],
            lq: if riccati::applies(NX, NU) {
                vec![LqNode::default(); n]
            } else {
                Vec::new()
            },
            records: Vec::with_capacity(settings.max_iter),
            cost: 0.0,
            cost_try: [0.0; LANES],
            preg: settings.reg_init,
            dg: 0.0,
            dq: 0.0,
            d: [0.0; 2],
            dv: 0.0,
            dvexp: 0.0,
            steplength: 1.0,
            stop: 0.0,
            ffeas: 0.0,
            is_feasible: false,
            was_feasible: false,
            iter: 0,
            problem,
            settings,
        }
    }

    /// Solves from the guess `(init_xs, init_us)`: `init_xs` has `N + 1` states and
    /// `init_us` `N` controls; an empty slice means zeros (Crocoddyl's default). With
    /// `is_feasible = false` the guess may violate the dynamics (e.g. `x_t = x0` for all `t`).
    ///
    /// # Panics
    /// If a non-empty guess has the wrong length.
    pub fn solve(
        &mut self,
        init_xs: &[Vector<NX>],
        init_us: &[Vector<NU>],
        is_feasible: bool,
    ) -> SolveSummary {
        let n = self.problem.horizon();
        if init_xs.is_empty() {
            self.xs.fill(Vector::zeros());
        } else {
            assert_eq!(init_xs.len(), n + 1, "init_xs must have N + 1 states");
            self.xs.copy_from_slice(init_xs);
        }
        if init_us.is_empty() {
            self.us.fill(Vector::zeros());
        } else {
            assert_eq!(init_us.len(), n, "init_us must have N controls");
            self.us.copy_from_slice(init_us);
        }
        self.is_feasible = is_feasible;
        self.was_feasible = false;
        // A solve starts like a freshly built Crocoddyl solver: the box QP's warm start (the
        // previous feedforward) is zero, so that repeated solves do not depend on history.
        self.k.fill(Vector::zeros());
        self.kk.fill(Matrix::zeros());
        self.preg = if self.settings.reg_init.is_nan() {
            self.settings.reg_min
        } else {
            self.settings.reg_init
        };
        self.qp = BoxQp::new(self.settings.qp);
        self.records.clear();
        if self.settings.record_iterations {
            self.records.reserve(self.settings.max_iter);
        }
        self.d = [0.0; 2];
        self.dv = 0.0;
        self.dvexp = 0.0;
        self.stop = 0.0;
        self.steplength = 1.0;

        let nonnegative_cost = self.problem.terminal_model.cost_is_nonnegative()
            && self
                .problem
                .running_models
                .iter()
                .all(|m| m.cost_is_nonnegative());
        let mut recalc = true;
        for iter in 0..self.settings.max_iter {
            self.iter = iter;
            let started_feasible = self.is_feasible;
            // Direction (with regularisation retries).
            let mut t_calc_diff = Duration::ZERO;
            let mut t_backward = Duration::ZERO;
            let mut retries = 0;
            loop {
                if recalc {
                    let t0 = Instant::now();
                    self.calc_diff();
                    t_calc_diff += t0.elapsed();
                }
                let t0 = Instant::now();
                let ok = self.backward_pass();
                t_backward += t0.elapsed();
                if ok {
                    break;
                }
                recalc = false;
                retries += 1;
                self.increase_regularization();
                if self.preg == self.settings.reg_max {
                    return self.summary(SolveStatus::RegularizationLimit, iter);
                }
            }
            let preg_used = self.preg;
            let gap_norm = self.ffeas;
            self.update_expected_improvement();

            // Line search, two step lengths per rollout (see `forward_pass`). From a feasible
            // guess the expected improvement does not depend on the trial, so when every cost
            // is non-negative a trial can stop as soon as its partial cost rules out
            // acceptance; the last trial, whose figures the record reports when every trial
            // fails, always runs to the end.
            recalc = false;
            let mut accepted = false;
            let early_exit = nonnegative_cost && self.is_feasible;
            let n_alphas = self.settings.alphas.len();
            let t0 = Instant::now();
            let mut ia = 0;
            while ia < n_alphas && !accepted {
                let lanes = (n_alphas - ia).min(LANES);
                let mut alphas = [0.0; LANES];
                let mut thresholds = [None; LANES];
                for l in 0..lanes {
                    let alpha = self.settings.alphas[ia + l];
                    alphas[l] = alpha;
                    if early_exit && ia + l + 1 < n_alphas {
                        self.expected_improvement(l);
                        thresholds[l] = self
                            .acceptance_threshold(alpha * (self.d[0] + 0.5 * alpha * self.d[1]));
                    }
                }
                let finite = self.forward_pass(alphas, thresholds, lanes);
                for l in 0..lanes {
                    let alpha = alphas[l];
                    self.steplength = alpha;
                    if !finite[l] {
                        continue;
                    }
                    self.dv = self.cost - self.cost_try[l];
                    self.expected_improvement(l);
                    self.dvexp = alpha * (self.d[0] + 0.5 * alpha * self.d[1]);
                    let accept = match self.acceptance_threshold(self.dvexp) {
                        None => true,
                        Some(threshold) => self.dv > threshold,
                    };
                    if accept {
                        self.was_feasible = self.is_feasible;
                        let feasible = self.was_feasible || alpha == 1.0;
                        self.set_candidate_from_try(l, feasible);
                        self.cost = self.cost_try[l];
                        recalc = true;
                        accepted = true;
                        break;
                    }
                }
                ia += lanes;
            }
            let t_forward = t0.elapsed();

            if self.steplength > self.settings.th_stepdec {
                self.decrease_regularization();
            }
            let mut hit_reg_max = false;
            if self.steplength <= self.settings.th_stepinc {
                self.increase_regularization();
                hit_reg_max = self.preg == self.settings.reg_max;
            }
            self.stop = (self.d[0] + 0.5 * self.d[1]).abs();

            if self.settings.record_iterations {
                self.records.push(IterationRecord {
                    iter,
                    cost: self.cost,
                    was_feasible: started_feasible,
                    gap_norm,
                    preg: preg_used,
                    backward_retries: retries,
                    d1: self.d[0],
                    d2: self.d[1],
                    expected_improvement: self.dvexp,
                    actual_improvement: self.dv,
                    steplength: self.steplength,
                    accepted,
                    stop: self.stop,
                    t_calc_diff,
                    t_backward,
                    t_forward,
                });
            }
            if hit_reg_max {
                return self.summary(SolveStatus::RegularizationLimit, iter + 1);
            }
            if self.was_feasible && self.stop < self.settings.th_stop {
                return self.summary(SolveStatus::Converged, iter + 1);
            }
        }
        self.summary(SolveStatus::MaxIterations, self.settings.max_iter)
    }

    fn summary(&self, status: SolveStatus, iterations: usize) -> SolveSummary {
        SolveSummary {
            status,
            converged: status == SolveStatus::Converged,
            iterations,
            cost: self.cost,
            stop: self.stop,
            is_feasible: self.is_feasible,
            preg: self.preg,
        }
    }

    /// Derivatives at `(xs, us)` and the gaps (Crocoddyl's `calcDiff` +
    /// `computeDynamicFeasibility`, L∞ norm).
    #[inline(never)]
    fn calc_diff(&mut self) {
        if self.iter == 0 {
            self.problem.calc(&self.xs, &self.us);
        }
        // `ShootingProblem::calc_diff`, the SIMD copies and the gaps in one sweep.
        let pb = &mut self.problem;
        let simd = !self.lq.is_empty();
        self.fs[0] = pb.x0 - self.xs[0];
        let mut feas = self.fs[0].amax();
        let mut cost = 0.0;
        for (t, (m, d)) in pb
            .running_models
            .iter()
            .zip(&mut pb.running_datas)
            .enumerate()
        {
            m.calc_diff(d, &self.xs[t], &self.us[t]);
            cost += d.cost;
            if simd {
                self.lq[t].load(d);
            }
            let f = d.xnext - self.xs[t + 1];
            feas = feas.max(f.amax());
            self.fs[t + 1] = f;
        }
        let n = pb.horizon();
        pb.terminal_model
            .calc_diff(&mut pb.terminal_data, &self.xs[n]);
        self.cost = cost + pb.terminal_data.cost;
        self.ffeas = feas;
    }

    /// The terminal value function `Vx = lx (+ Vxx f_N while infeasible)`,
    /// `Vxx = lxx + μI`, stored at node `N` and returned.
    fn terminal_value(&mut self) -> (Vector<NX>, Matrix<NX, NX>) {
        let n = self.problem.horizon();
        let td = &self.problem.terminal_data;
        let mut vxx = lower_to_symmetric(&td.lxx);
        add_diag(&mut vxx, self.preg);
        let mut vx = td.lx;
        if !self.is_feasible {
            vx += vxx * self.fs[n];
        }
        self.vxx[n] = vxx;
        self.vx[n] = vx;
        (vx, vxx)
    }

    /// The policy of node `t` from its `Quu` and `Qu`, shared by both Riccati sweeps: the
    /// inverse `H` of `Quu` on the free controls (zero rows and columns on the clamped ones),
    /// the feedforward `k` and the clamped set. A feasible iterate with control limits takes
    /// `k = −δu` of the box QP (Box-FDDP); otherwise `H = Quu⁻¹`, `k = H Qu` (FDDP). The value
    /// function depends on the QP through its clamped set only: `H` is recomputed from that
    /// set, and the clamped entries of `qu` are zeroed (as in Crocoddyl) so that they meet the
    /// zero rows of `K` in `Vx = Qx − Kᵀ Qu`. `None` when a factorisation fails.
    #[inline(always)]
    fn node_policy(
        &mut self,
        t: usize,
        quu: &Matrix<NU, NU>,
        qu: &mut Vector<NU>,
    ) -> Option<(Matrix<NU, NU>, Vector<NU>, [bool; NU])> {
        let m = &self.problem.running_models[t];
        if self.is_feasible && m.has_control_limits() {
            let u = self.us[t];
            let lb = m.u_lb() - u;
            let ub = m.u_ub() - u;
            let sol = self.qp.solve(quu, qu, &lb, &ub, &self.k[t]).ok()?;
            let mask = sol.clamped_mask();
            let h = masked_inverse(quu, &mask, self.qp.settings().reg)?;
            for &i in sol.clamped_indices() {
                qu[i] = 0.0;
            }
            Some((h, -sol.x, mask))
        } else {
            let inv = spd_inverse(quu, NU)?;
            Some((inv, inv * *qu, [false; NU]))
        }
    }

    /// Riccati sweep; `false` on a failed factorisation or a non-finite value function.
    #[inline(never)]
    fn backward_pass(&mut self) -> bool {
        if riccati::applies(NX, NU) && !self.settings.generic_riccati {
            return self.backward_pass_simd();
        }
        let n = self.problem.horizon();
        let preg = self.preg;
        let feasible = self.is_feasible;
        self.terminal_value();
        for t in (0..n).rev() {
            let d = &self.problem.running_datas[t];
            let (vx_n, vxx_n) = (&self.vx[t + 1], &self.vxx[t + 1]);

            // Action-value function (Vxx is symmetric, so VxxᵀFx = Vxx Fx):
            // Qxx = Lxx + Fxᵀ(Vxx Fx), Quu = Luu + Fuᵀ(Vxx Fu) + μI, Qxu = Lxu + Fxᵀ(Vxx Fu).
            let a: Matrix<NX, NX> = vxx_n * d.fx;
            let b: Matrix<NX, NU> = vxx_n * d.fu;
            let qx = d.lx + d.fx.tr_mul(vx_n);
            let mut qu = d.lu + d.fu.tr_mul(vx_n);
            let qxx = sym_add_tr_mul(&d.lxx, &d.fx, &a);
            let mut quu = sym_add_tr_mul(&d.luu, &d.fu, &b);
            add_diag(&mut quu, preg);
            let qxu = d.lxu + d.fx.tr_mul(&b);

            // Policy.
            let Some((h, k, mask)) = self.node_policy(t, &quu, &mut qu) else {
                return false;
            };
            let kk = h * qxu.transpose();

            // Value function: Vx = Qx − Kᵀ Qu, Vxx = Qxx − Qxu K (symmetric) + μI,
            // shifted by the gap while infeasible: Vx += Vxx f.
            let mut vx = qx - kk.tr_mul(&qu);
            let mut vxx = lower_to_symmetric(&(qxx - qxu * kk));
            add_diag(&mut vxx, preg);
            if !feasible {
                vx += vxx * self.fs[t];
            }
            if !all_finite_sum(&vx, &vxx) {
                return false;
            }
            self.quuk[t] = quu * k;
            self.qu[t] = qu;
            self.k[t] = k;
            self.kk[t] = kk;
            self.clamped[t] = mask;
            self.vx[t] = vx;
            self.vxx[t] = vxx;
        }
        true
    }

    /// The Riccati sweep of [`backward_pass`](Self::backward_pass) with the SIMD step of
    /// [`riccati`] (`NX ≤ 8`, `NU ≤ 8`).
    #[inline(never)]
    fn backward_pass_simd(&mut self) -> bool {
        let n = self.problem.horizon();
        let preg = self.preg;
        let feasible = self.is_feasible;
        let (vx, vxx) = self.terminal_value();
        let mut v = Value::from_matrices(&vx, &vxx);
        for t in (0..n).rev() {
            let d = &self.problem.running_datas[t];
            let q = riccati::action_value(&self.lq[t], d, &v, preg);
            let mut qu = q.qu;
            let Some((h, k, mask)) = self.node_policy(t, &q.quu, &mut qu) else {
                return false;
            };
            let mut vn = riccati::value(&q, &h, &q.qu, preg, &mut self.kk[t]);
            if !feasible {
                vn.vx += vn.vxx_times(&self.fs[t]);
            }
            if !vn.is_finite() {
                return false;
            }
            self.quuk[t] = q.quu * k;
            self.qu[t] = qu;
            self.k[t] = k;
            self.clamped[t] = mask;
            vn.store(&mut self.vx[t], &mut self.vxx[t]);
            v = vn;
        }
        true
    }

    /// Crocoddyl's `updateExpectedImprovement` (terms independent of the step length).
    fn update_expected_improvement(&mut self) {
        let n = self.problem.horizon();
        let mut dg = 0.0;
        let mut dq = 0.0;
        let feasible = self.is_feasible;
        if !feasible {
            dg -= self.vx[n].dot(&self.fs[n]);
            dq += self.fs[n].dot(&(self.vxx[n] * self.fs[n]));
        }
        for t in 0..n {
            dg += self.qu[t].dot(&self.k[t]);
            dq -= self.k[t].dot(&self.quuk[t]);
            if !feasible {
                dg -= self.vx[t].dot(&self.fs[t]);
                dq += self.fs[t].dot(&(self.vxx[t] * self.fs[t]));
            }
        }
        self.dg = dg;
        self.dq = dq;
    }

    /// Crocoddyl's `expectedImprovement` (gap terms depending on the trial trajectory, that
    /// of lane `lane`).
    #[inline(never)]
    fn expected_improvement(&mut self, lane: usize) {
        let mut dv = 0.0;
        if !self.is_feasible {
            let n = self.problem.horizon();
            let xs_try = &self.xs_try[lane];
            let dx = self.xs[n] - xs_try[n];
            dv -= self.fs[n].dot(&(self.vxx[n] * dx));
            for (t, x_try) in xs_try[..n].iter().enumerate() {
                let dx = self.xs[t] - x_try;
                dv -= self.fs[t].dot(&(self.vxx[t] * dx));
            }
        }
        self.d = [self.dg + dv, self.dq - 2.0 * dv];
    }

    /// The improvement `ΔV` a trial with expected improvement `dvexp` must exceed to be
    /// accepted (`ΔV > th_acceptstep · ΔV_exp` if `ΔV_exp ≥ 0`, `ΔV > th_acceptnegstep ·
    /// ΔV_exp` otherwise), or `None` when any finite trial is (`|d₁| < th_grad`, `ΔV_exp ≥ 0`).
    #[inline]
    fn acceptance_threshold(&self, dvexp: f64) -> Option<f64> {
        let s = &self.settings;
        if dvexp >= 0.0 {
            if self.d[0].abs() < s.th_grad {
                None
            } else {
                Some(s.th_acceptstep * dvexp)
            }
        } else {
            Some(s.th_acceptnegstep * dvexp)
        }
    }

    /// Feasibility-driven nonlinear rollouts with clamped controls for the step lengths
    /// `alphas[..lanes]`, lane `l` into `xs_try[l]`, `us_try[l]`, its costs into `cost_try[l]`
    /// and its model data (the problem's for lane 0, the spare set for lane 1); per lane,
    /// `false` on a non-finite cost or state. The lanes are independent chains from node to
    /// node, which the CPU overlaps. With a `threshold` (non-negative costs only), a lane
    /// stops, leaving its partial cost, once `cost − partial cost ≤ threshold`: the partial
    /// costs only grow, so the trial would be rejected.
    #[inline(never)]
    fn forward_pass(
        &mut self,
        alphas: [f64; LANES],
        thresholds: [Option<f64>; LANES],
        lanes: usize,
    ) -> [bool; LANES] {
        let n = self.problem.horizon();
        let pb = &mut self.problem;
        let mut trials: [Trial<NX>; LANES] = core::array::from_fn(|l| Trial {
            alpha: alphas[l],
            threshold: thresholds[l],
            rollout: self.is_feasible || alphas[l] == 1.0,
            x: pb.x0,
            cost: 0.0,
            running: l < lanes,
            finite: l < lanes,
        });
        let cur = Current {
            xs: &self.xs,
            us: &self.us,
            k: &self.k,
            kk: &self.kk,
            fs: &self.fs,
            cost: self.cost,
        };
        let [xs0, xs1] = &mut self.xs_try;
        let [us0, us1] = &mut self.us_try;
        let [tr0, tr1] = &mut trials;
        let models = &pb.running_models;
        let (d0, d1) = (&mut pb.running_datas, &mut self.spare_datas);
        // Both lanes while both run, then the remaining one.
        let mut t = 0;
        while t < n && tr0.running && tr1.running {
            tr0.node(t, &models[t], &mut d0[t], &cur, &mut xs0[t], &mut us0[t]);
            tr1.node(t, &models[t], &mut d1[t], &cur, &mut xs1[t], &mut us1[t]);
            t += 1;
        }
        while t < n && tr0.running {
            tr0.node(t, &models[t], &mut d0[t], &cur, &mut xs0[t], &mut us0[t]);
            t += 1;
        }
        while t < n && tr1.running {
            tr1.node(t, &models[t], &mut d1[t], &cur, &mut xs1[t], &mut us1[t]);
            t += 1;
        }
        let terminals = [&mut pb.terminal_data, &mut self.spare_terminal];
        for (l, (tr, td)) in trials.iter_mut().zip(terminals).enumerate() {
            if tr.running {
                let x = tr.state(&self.fs[n]);
                self.xs_try[l][n] = x;
                pb.terminal_model.calc(td, &x);
                tr.cost += td.cost;
                tr.finite = tr.cost.is_finite();
            }
            self.cost_try[l] = tr.cost;
        }
        trials.map(|tr| tr.finite)
    }

    /// Makes lane `lane`'s trial the current trajectory (with its model data).
    #[inline]
    fn set_candidate_from_try(&mut self, lane: usize, feasible: bool) {
        std::mem::swap(&mut self.xs, &mut self.xs_try[lane]);
        std::mem::swap(&mut self.us, &mut self.us_try[lane]);
        if lane == 1 {
            std::mem::swap(&mut self.problem.running_datas, &mut self.spare_datas);
            std::mem::swap(&mut self.problem.terminal_data, &mut self.spare_terminal);
        }
        self.is_feasible = feasible;
    }

    #[inline]
    fn increase_regularization(&mut self) {
        let mut p = self.preg * self.settings.reg_incfactor;
        if p.is_nan() || p <= 0.0 {
            // Only reachable with reg_min = 0: restart from a tiny positive value so that
            // retries make progress.
            p = if self.settings.reg_min > 0.0 {
                self.settings.reg_min
            } else {
                1e-9
            };
        }
        self.preg = p.min(self.settings.reg_max);
    }

    #[inline]
    fn decrease_regularization(&mut self) {
        self.preg = (self.preg / self.settings.reg_decfactor).max(self.settings.reg_min);
    }

    /// Runs one backward pass at the current trajectory (after a solve), for benchmarks.
    #[doc(hidden)]
    pub fn bench_backward_pass(&mut self) -> bool {
        self.backward_pass()
    }

    /// Runs one forward pass with step `alpha` from the current trajectory, for benchmarks.
    #[doc(hidden)]
    pub fn bench_forward_pass(&mut self, alpha: f64) -> bool {
        self.forward_pass([alpha; LANES], [None; LANES], 1)[0]
    }

    // ----- accessors -----

    /// The shooting problem. After a solve whose last step was accepted (e.g. a converged
    /// one) its data hold the `calc` results of the returned trajectory, and derivatives of
    /// an earlier one.
    #[inline]
    pub fn problem(&self) -> &ShootingProblem<NX, NU, R, T> {
        &self.problem
    }

    /// Mutable problem (e.g. to change `x0` or model parameters between solves).
    #[inline]
    pub fn problem_mut(&mut self) -> &mut ShootingProblem<NX, NU, R, T> {
        &mut self.problem
    }

    /// Consumes the solver and returns its problem.
    pub fn into_problem(self) -> ShootingProblem<NX, NU, R, T> {
        self.problem
    }

    /// Settings.
    #[inline]
    pub fn settings(&self) -> &FddpSettings {
        &self.settings
    }

    /// Mutable settings (take effect at the next `solve`).
    #[inline]
    pub fn settings_mut(&mut self) -> &mut FddpSettings {
        &mut self.settings
    }

    /// State trajectory `x_0 … x_N`.
    #[inline]
    pub fn xs(&self) -> &[Vector<NX>] {
        &self.xs
    }

    /// Control trajectory `u_0 … u_{N−1}`.
    #[inline]
    pub fn us(&self) -> &[Vector<NU>] {
        &self.us
    }

    /// Gaps of the last derivative evaluation (`f_0 = x0 − x_0`, `f_{t+1} = f(x_t,u_t) − x_{t+1}`).
    #[inline]
    pub fn fs(&self) -> &[Vector<NX>] {
        &self.fs
    }

    /// Feedback gains `K_t` (`NU × NX`) of the last backward pass.
    #[inline]
    pub fn feedback_gains(&self) -> &[Matrix<NU, NX>] {
        &self.kk
    }

    /// Feedforward terms `k_t` of the last backward pass.
    #[inline]
    pub fn feedforward(&self) -> &[Vector<NU>] {
        &self.k
    }

    /// Per node, which controls the box QP clamped in the last backward pass.
    #[inline]
    pub fn clamped(&self) -> &[[bool; NU]] {
        &self.clamped
    }

    /// Value-function gradients `V_x` of the last backward pass.
    #[inline]
    pub fn vx(&self) -> &[Vector<NX>] {
        &self.vx
    }

    /// Value-function Hessians `V_xx` of the last backward pass.
    #[inline]
    pub fn vxx(&self) -> &[Matrix<NX, NX>] {
        &self.vxx
    }

    /// Cost of the current trajectory.
    #[inline]
    pub fn cost(&self) -> f64 {
        self.cost
    }

    /// Current regularisation.
    #[inline]
    pub fn preg(&self) -> f64 {
        self.preg
    }

    /// Whether the current trajectory is dynamically feasible.
    #[inline]
    pub fn is_feasible(&self) -> bool {
        self.is_feasible
    }

    /// Per-iteration records of the last solve.
    #[inline]
    pub fn records(&self) -> &[IterationRecord] {
        &self.records
    }

    /// Local feedback policy `clamp(u_t − K_t (x − x_t))` around the solution.
    #[inline]
    pub fn policy(&self, t: usize, x: &Vector<NX>) -> Vector<NU> {
        let m = &self.problem.running_models[t];
        let mut u = self.us[t] - self.kk[t] * (x - self.xs[t]);
        if m.has_control_limits() {
            u = u.sup(&m.u_lb()).inf(&m.u_ub());
        }
        u
    }

    /// Owned copy of the current solution (allocates).
    pub fn solution(&self, summary: SolveSummary) -> Solution<NX, NU> {
        Solution {
            xs: self.xs.clone(),
            us: self.us.clone(),
            feedback: self.kk.clone(),
            feedforward: self.k.clone(),
            summary,
            records: self.records.clone(),
        }
    }
}
