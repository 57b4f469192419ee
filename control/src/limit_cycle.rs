//! The report's parameter search for the iLQR controller (§3.4): Nelder–Mead over
//! `Φ = (q0, q̇0, α, x*_swf,T, T)` so that the plan of `Φ`, played by the
//! [`IlqrController`] on the hybrid simulator, is a limit cycle.
//!
//! Objective of a stage with `n` steps (eq 45 for `n = 1`):
//! `f(Φ) = (1/n) Σₖ ‖x0 − x⁺ₖ‖₂ + penalty · (n − completed)` over the completed steps `k`,
//! with `x⁺ₖ` the post-impact state after step `k`; optionally
//! `+ w_v · ((v − v*)/v*)²` to hold a walking speed `v*` (steady velocity),
//! `+ w_ρ · ρ(∂P/∂x0)` to prefer stable cycles (`ρ` the spectral radius of the step map `P`
//! of the fixed plan, by finite differences — the report's suggestion of minimising the
//! largest eigenvalue of the Poincaré map, §3.5.1), and `+ w_c · CoT`. A walk that fails
//! at step `j` keeps the residuals of its `j − 1` steps and pays the penalty for each missing
//! one, so the search sees progress in the number of steps. The stages lengthen the walk,
//! each starting from the previous optimum ("one step first, then longer", §3.4).
//!
//! Each evaluation solves the one-step problem cold, from the report's initial guess, so the
//! objective is a deterministic function of `Φ`.

use std::cell::{Cell, RefCell};

use argmin::core::{CostFunction, Error as ArgminError};
use biped_dynamics::Model;
use biped_sim::{Metrics, Walk, WalkConfig, WalkError, Walker};
use nalgebra::{Matrix6, Vector6};
use serde::Serialize;

use crate::nelder_mead as nm;
use crate::poincare::{self, Differences};
use crate::walking::{IlqrController, IlqrParams, IlqrPhi, ImpactPolicy, N_PHI};

/// Penalty per step missing from the walk.
pub const MISSING_STEP_PENALTY: f64 = 10.0;

/// Floors of the initial simplex steps: 0.01 rad, 0.05 rad/s, 0.01 rad, 0.01 m, 0.005 s.
pub const MIN_STEP: IlqrPhi = [0.01, 0.01, 0.01, 0.05, 0.05, 0.05, 0.01, 0.01, 0.005];

pub use crate::nelder_mead::REL_STEP;

/// What one stage minimises.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CycleSpec {
    /// Steps walked per evaluation.
    pub steps: usize,
    /// Target steady velocity `v*` (m/s) and its weight `w_v`; `None`: eq 45 alone.
    pub velocity: Option<(f64, f64)>,
    /// Weight `w_ρ` of the step map's spectral radius (0: not computed).
    pub stability: f64,
    /// Weight `w_c` of the cost of transport (J/m).
    pub cot: f64,
    /// The walk (integrator, ground, …); `steps` is overridden.
    #[serde(skip)]
    pub walk: WalkConfig,
}

impl CycleSpec {
    /// Eq 45 over `steps` steps with the default walk configuration.
    pub fn new(steps: usize) -> Self {
        CycleSpec {
            steps,
            velocity: None,
            stability: 0.0,
            cot: 0.0,
            walk: WalkConfig::default(),
        }
    }
}

/// One evaluation of the objective.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CycleEval {
    /// `f(Φ)`.
    pub value: f64,
    /// Steps completed.
    pub completed: usize,
    /// Mean `‖x0 − x⁺ₖ‖₂` over the completed steps (NaN if none).
    pub mean_residual: f64,
    /// `‖x0 − x⁺‖₂` after the first step (eq 45; NaN if it failed).
    pub first_residual: f64,
    /// `‖x0 − x⁺‖₂` after the last completed step.
    pub last_residual: f64,
    /// Steady velocity of the walk (m/s; NaN without steps).
    pub velocity: f64,
    /// Cost of transport (J/m).
    pub cot: f64,
    /// Cost of the plan.
    pub plan_cost: f64,
    /// Whether the plan's solve converged.
    pub plan_converged: bool,
    /// The post-impact state after the first step (NaN if it failed).
    pub first_x_plus: [f64; 6],
    /// Spectral radius of the step map at `x0` (NaN unless `w_ρ > 0` and the first step
    /// completed).
    pub spectral_radius: f64,
}

/// The objective of one stage; evaluations reuse the solver and the walk buffers.
pub struct CycleObjective<M: Model> {
    spec: CycleSpec,
    walker: Walker<M>,
    one_step: Walker<M>,
    controller: RefCell<Option<IlqrController<M>>>,
    walk: RefCell<Walk>,
}

impl<M: Model> CycleObjective<M> {
    /// The objective of `spec`.
    pub fn new(spec: CycleSpec) -> Result<Self, WalkError> {
        let cfg = WalkConfig {
            steps: spec.steps,
            output_period: None,
            ..spec.walk
        };
        Ok(CycleObjective {
            spec,
            walker: Walker::new(cfg)?,
            one_step: Walker::new(WalkConfig { steps: 1, ..cfg })?,
            controller: RefCell::new(None),
            walk: RefCell::new(Walk::with_capacity(&cfg)),
        })
    }

    /// The spec.
    pub fn spec(&self) -> &CycleSpec {
        &self.spec
    }

    /// Plans with `p`, walks and scores. Invalid parameters (e.g. a horizon out of range)
    /// score as a walk that failed at once.
    pub fn evaluate(&self, p: &IlqrParams) -> CycleEval {
        let n = self.spec.steps;
        let failed = CycleEval {
            value: MISSING_STEP_PENALTY * n as f64 + 1.0,
            completed: 0,
            mean_residual: f64::NAN,
            first_residual: f64::NAN,
            last_residual: f64::NAN,
            velocity: f64::NAN,
            cot: f64::NAN,
            plan_cost: f64::NAN,
            plan_converged: false,
            first_x_plus: [f64::NAN; 6],
            spectral_radius: f64::NAN,
        };
        if p.check().is_err() {
            return failed;
        }
        let mut slot = self.controller.borrow_mut();
        let ctrl = match slot.as_mut() {
            Some(c) => {
                if c.set_params(p).is_err() {
                    return failed;
                }
                c
            }
            None => match IlqrController::<M>::new(p, ImpactPolicy::Hold) {
                Ok(c) => slot.insert(c),
                Err(_) => return failed,
            },
        };
        let plan = *ctrl.plan_report();
        if !ctrl.plan_is_finite() {
            return failed;
        }
        let x0 = p.x0();
        let mut walk = self.walk.borrow_mut();
        self.walker.run_into(&x0, ctrl, &mut walk);
        let mut e = score(
            &self.spec,
            &x0,
            &walk,
            plan.summary.cost,
            plan.summary.converged,
        );
        if self.spec.stability > 0.0 && e.completed > 0 {
            let x1 = Vector6::from(e.first_x_plus);
            e.spectral_radius = self.spectral_radius(ctrl, &x0, &x1, &mut walk);
            e.value += self.spec.stability * e.spectral_radius;
            if !e.value.is_finite() {
                e.value = failed.value;
            }
        }
        e
    }

    /// `ρ(∂P/∂x)` at `x0` of the one-step map `P` of the controller's fixed plan (forward
    /// differences of 1e-4, relative to max(1, |x|): the walks' integration and event-location
    /// errors make smaller steps noisy; a perturbed step that fails gives `∞`).
    fn spectral_radius(
        &self,
        ctrl: &mut IlqrController<M>,
        x0: &Vector6<f64>,
        x1: &Vector6<f64>,
        walk: &mut Walk,
    ) -> f64 {
        let mut step = |y: &Vector6<f64>| -> Option<Vector6<f64>> {
            self.one_step.run_into(y, &mut *ctrl, walk);
            walk.steps.first().map(|s| Vector6::from(s.x_plus))
        };
        match poincare::fd_jacobian(&mut step, x0, x1, 1e-4, Differences::Forward) {
            Some(jac) => poincare::spectral_radius(&jac),
            None => f64::INFINITY,
        }
    }
}

fn score(
    spec: &CycleSpec,
    x0: &biped_sim::control::State,
    walk: &Walk,
    cost: f64,
    conv: bool,
) -> CycleEval {
    let n = spec.steps;
    let residual =
        |x: &[f64; 6]| -> f64 { (0..6).map(|i| (x0[i] - x[i]).powi(2)).sum::<f64>().sqrt() };
    let res: Vec<f64> = walk.steps.iter().map(|s| residual(&s.x_plus)).collect();
    let completed = res.len();
    let mean = res.iter().sum::<f64>() / completed as f64;
    let m = Metrics::of(walk);
    let velocity = if completed > 0 {
        m.steady.velocity
    } else {
        f64::NAN
    };
    let mut value = if completed > 0 { mean } else { 1.0 };
    value += MISSING_STEP_PENALTY * (n - completed.min(n)) as f64;
    if let (Some((target, weight)), true) = (spec.velocity, completed > 0) {
        value += weight * ((velocity - target) / target).powi(2);
    }
    if spec.cot > 0.0 && completed > 0 {
        value += spec.cot * m.cot;
    }
    if !value.is_finite() {
        value = MISSING_STEP_PENALTY * n as f64 + 1.0;
    }
    CycleEval {
        value,
        completed,
        mean_residual: mean,
        first_residual: res.first().copied().unwrap_or(f64::NAN),
        last_residual: res.last().copied().unwrap_or(f64::NAN),
        velocity,
        cot: m.cot,
        plan_cost: cost,
        plan_converged: conv,
        first_x_plus: walk.steps.first().map_or([f64::NAN; 6], |s| s.x_plus),
        spectral_radius: f64::NAN,
    }
}

/// Settings of a search.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SearchSettings {
    /// Steps per evaluation of each stage, e.g. `[1, 2, 4, 8, 16, 30]`.
    pub schedule: Vec<usize>,
    /// Nelder–Mead iterations per round.
    pub iterations: u64,
    /// Rounds per stage: a fixed-point polish, then a Nelder–Mead run from a fresh simplex; a
    /// stage ends after the first round that does not improve `f`.
    pub rounds: usize,
    /// Newton iterations of each polish.
    pub newton: usize,
    /// Convergence: standard deviation of the simplex values.
    pub sd_tolerance: f64,
    /// Target velocity and weight (see [`CycleSpec::velocity`]).
    pub velocity: Option<(f64, f64)>,
    /// Weight of the spectral radius (see [`CycleSpec::stability`]).
    pub stability: f64,
    /// Weight of the cost of transport.
    pub cot: f64,
}

impl Default for SearchSettings {
    fn default() -> Self {
        SearchSettings {
            schedule: vec![1, 2, 4, 8, 16, 30],
            iterations: 200,
            rounds: 4,
            newton: 8,
            sd_tolerance: 1e-8,
            velocity: None,
            stability: 0.0,
            cot: 0.0,
        }
    }
}

/// The outcome of one stage.
#[derive(Debug, Clone, Serialize)]
pub struct StageResult {
    /// Steps per evaluation.
    pub steps: usize,
    /// `f` at the stage's start point.
    pub start: CycleEval,
    /// The best point's evaluation.
    pub best: CycleEval,
    /// The best `Φ`.
    pub phi: IlqrPhi,
    /// Objective evaluations.
    pub evaluations: u64,
    /// Nelder–Mead iterations.
    pub iterations: u64,
    /// Rounds done.
    pub rounds: usize,
    /// Rounds whose fixed-point polish was kept.
    pub polished: usize,
}

/// Progress of a search, for a progress bar: `(stage index, steps, evaluations, best f)`.
pub trait SearchProgress {
    /// Called after every evaluation.
    fn update(&self, stage: usize, steps: usize, evaluations: u64, best: f64);
    /// Whether to stop (Ctrl-C); the best point so far is returned.
    fn stopped(&self) -> bool {
        false
    }
}

impl SearchProgress for () {
    fn update(&self, _: usize, _: usize, _: u64, _: f64) {}
}

struct Cost<'a, M: Model, P: SearchProgress> {
    objective: &'a CycleObjective<M>,
    base: &'a IlqrParams,
    progress: &'a P,
    stage: usize,
    evals: Cell<u64>,
    best: RefCell<(IlqrPhi, CycleEval)>,
}

impl<M: Model, P: SearchProgress> CostFunction for Cost<'_, M, P> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, z: &Vec<f64>) -> Result<f64, ArgminError> {
        if self.progress.stopped() {
            return Ok(f64::INFINITY);
        }
        Ok(self.eval(&std::array::from_fn(|i| z[i])).value)
    }
}

impl<M: Model, P: SearchProgress> Cost<'_, M, P> {
    /// Evaluates `phi`, keeping the best point (ties keep the earlier one).
    fn eval(&self, phi: &IlqrPhi) -> CycleEval {
        let e = self.objective.evaluate(&self.base.with_phi(phi));
        self.evals.set(self.evals.get() + 1);
        let mut best = self.best.borrow_mut();
        if e.value < best.1.value {
            *best = (*phi, e);
        }
        self.progress.update(
            self.stage,
            self.objective.spec().steps,
            self.evals.get(),
            best.1.value,
        );
        e
    }

    fn best(&self) -> (IlqrPhi, CycleEval) {
        *self.best.borrow()
    }
}

/// The initial simplex around `x`: vertex `i` moves parameter `i` by
/// `max(5 % of |xᵢ|, MIN_STEPᵢ)`.
fn simplex(x: &IlqrPhi) -> Vec<Vec<f64>> {
    let steps = nm::initial_steps(x, &MIN_STEP);
    let mut v = vec![x.to_vec()];
    for i in 0..N_PHI {
        let mut y = x.to_vec();
        y[i] += steps[i];
        v.push(y);
    }
    v
}

/// Newton's method on the fixed-point equation `g(x0) = x⁺(x0) − x0 = 0` of one step,
/// `α`, `x*_swf,T` and `T` held: finite-difference Jacobian (6 plans and steps per
/// iteration), step halving on `‖g‖`. Returns the polished `Φ` and its `‖g‖`, or `None` when
/// no iteration lowers `‖g‖` (e.g. the first step fails).
pub fn polish_fixed_point<M: Model>(
    one_step: &CycleObjective<M>,
    base: &IlqrParams,
    phi: &IlqrPhi,
    iterations: usize,
) -> Option<(IlqrPhi, f64)> {
    let g = |phi: &IlqrPhi| -> Option<Vector6<f64>> {
        let e = one_step.evaluate(&base.with_phi(phi));
        let x = Vector6::from(e.first_x_plus);
        let x0 = Vector6::from_column_slice(&phi[..6]);
        (e.completed >= 1 && x.iter().all(|v| v.is_finite())).then(|| x - x0)
    };
    let mut phi = *phi;
    let mut r = g(&phi)?;
    let start = r.norm();
    for _ in 0..iterations {
        if r.norm() < 1e-12 {
            break;
        }
        let mut jac = Matrix6::<f64>::zeros();
        for j in 0..6 {
            let h = 1e-6 * phi[j].abs().max(1.0);
            let mut y = phi;
            y[j] += h;
            jac.set_column(j, &((g(&y)? - r) / h));
        }
        let Some(step) = jac.lu().solve(&(-r)) else {
            break;
        };
        let mut t = 1.0;
        let mut moved = false;
        while t > 1e-3 {
            let mut y = phi;
            for j in 0..6 {
                y[j] += t * step[j];
            }
            if let Some(ry) = g(&y) {
                if ry.norm() < r.norm() {
                    phi = y;
                    r = ry;
                    moved = true;
                    break;
                }
            }
            t *= 0.5;
        }
        if !moved {
            break;
        }
    }
    (r.norm() < start).then_some((phi, r.norm()))
}

/// One stage from `start`: rounds of a fixed-point polish and Nelder–Mead.
///
/// Each round first solves `x⁺(x0) = x0` for `x0` by [`polish_fixed_point`] (keeping the
/// result when it lowers the stage's `f`), then runs Nelder–Mead over all of `Φ` from a fresh
/// simplex (it stalls in 9 dimensions otherwise). A round that does not improve `f` ends the
/// stage.
pub fn search_stage<M: Model, P: SearchProgress>(
    objective: &CycleObjective<M>,
    start: &IlqrParams,
    settings: &SearchSettings,
    stage: usize,
    progress: &P,
) -> StageResult {
    let phi0 = start.phi();
    let e0 = objective.evaluate(start);
    let cost = Cost {
        objective,
        base: start,
        progress,
        stage,
        evals: Cell::new(1),
        best: RefCell::new((phi0, e0)),
    };
    let one_step = CycleObjective::<M>::new(CycleSpec {
        walk: objective.spec().walk,
        ..CycleSpec::new(1)
    })
    .ok();
    let (mut iterations, mut rounds, mut polished) = (0, 0, 0);
    while rounds < settings.rounds.max(1) && !progress.stopped() {
        rounds += 1;
        let round_start = cost.best().1.value;
        if let Some(one) = &one_step {
            if let Some((y, _)) = polish_fixed_point(one, start, &cost.best().0, settings.newton) {
                let before = cost.best().1.value;
                if cost.eval(&y).value < before {
                    polished += 1;
                }
            }
        }
        iterations += nm::round(
            &cost,
            simplex(&cost.best().0),
            settings.sd_tolerance,
            Some(settings.iterations),
            || None,
        )
        .iterations;
        if cost.best().1.value >= round_start - 1e-12 * round_start.abs() {
            break;
        }
    }
    let (phi, best) = cost.best();
    StageResult {
        steps: objective.spec().steps,
        start: e0,
        best,
        phi,
        evaluations: cost.evals.get(),
        iterations,
        rounds,
        polished,
    }
}

impl<M: Model, P: SearchProgress> CostFunction for &Cost<'_, M, P> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, z: &Vec<f64>) -> Result<f64, ArgminError> {
        (*self).cost(z)
    }
}

/// The staged search of §3.4 from `start`; returns the stages' results (the last holds the
/// final `Φ`). Stops after the stage in which the progress asks to stop.
pub fn search<M: Model, P: SearchProgress>(
    start: &IlqrParams,
    settings: &SearchSettings,
    walk: WalkConfig,
    progress: &P,
) -> Result<Vec<StageResult>, WalkError> {
    let mut current = start.clone();
    let mut stages = Vec::new();
    for (i, &steps) in settings.schedule.iter().enumerate() {
        let spec = CycleSpec {
            steps,
            velocity: settings.velocity,
            stability: settings.stability,
            cot: settings.cot,
            walk,
        };
        let objective = CycleObjective::<M>::new(spec)?;
        let r = search_stage(&objective, &current, settings, i, progress);
        current = current.with_phi(&r.phi);
        stages.push(r);
        if progress.stopped() {
            break;
        }
    }
    Ok(stages)
}
