//! The periodic free-time hybrid optimal-control problem of one step (`biped gait`): the
//! initial state `x0` and the step duration `T = N h` are decision variables, the end of the
//! step maps onto its start through the impact, `x0 = Δ(x_N)`, the target (a velocity, a
//! frequency or a step length) is an equality, the torques stay in their box, and the swing
//! foot stays above the ground until it touches down on the last node.
//!
//! **Posed for box-FDDP** ([`models`]): the state is augmented to `z = (x, h, r)`, with the
//! time step `h` and the step's initial state `r` held constant along the horizon (zero
//! dynamics); a first *selector* node chooses `(x0, h)` with its control
//! (`z₁ = (r + δx0, h + δh, r + δx0)`), so the free initial state and duration need no change
//! to the solver. The terminal equalities `c = (Δ(x_N) − r, z_swf(x_N) − ground, target)`
//! and the inequalities `z_swf(x_k) ≥ ground` (clearance) and `x_swf(x_N) ≥`
//! [`models::MIN_STEP`] (a step forwards) are augmented-Lagrangian terms; an
//! outer loop ([`solve`]) updates their multipliers (`λ ← λ + ρ c`, `λ ← max(0, λ + ρ c)`)
//! and raises the penalty ten-fold whenever the violation did not fall by four, each inner
//! solve warm-started from the last.
//!
//! **The objective** ([`GaitObjective`]): the report's running cost (foot-height reference,
//! torso, torques) with its terminal torso term, or the effort `∫|u|² dt`. In both, the
//! report's terminal step-length and height terms are replaced by the constraints.
//!
//! **A controller's limit cycle** ([`GaitOptimum::params`], [`close_loop`]): the optimum is
//! written as an iLQR parameters file whose plan is the one-step problem from `x0` over `T`
//! with the same time step and weights and a terminal *pull*
//! `gᵀ(x − x_N) + ½ w ‖x − x_N‖²` ([`TerminalPull`]), `g` the gradient of the terminal
//! augmented-Lagrangian terms at the optimum: with `x0`, `h` held, the gait's trajectory is a
//! stationary point of that problem, so the controller plans the gait itself. On the hybrid
//! simulator (continuous dynamics, the plan read by phase, the periodic gains of
//! [`crate::periodic`]) the closed loop's fixed point is then found by Newton's method on
//! `x0 ↦ P(x0) − x0`, the plan re-solved from every `x0` ([`close_loop`]).

pub mod models;

use std::time::Instant;

use biped_dynamics::{Model, Trig};
use biped_sim::{Integrator, WalkConfig, Walker};
use box_fddp::fddp::{BoxFddp, FddpSettings};
use box_fddp::problem::ShootingProblem;
use nalgebra::{Vector3, Vector6};

use crate::ocp::{
    BipedOcp, BipedRunning, Control, CostWeights, OcpError, OcpParams, State, TerminalPull,
};
use crate::poincare::{
    self, fixed_point, NewtonSettings, Step, StepFailure, StepMap, ANALYSIS_ATOL, ANALYSIS_RTOL,
};
use crate::walking::{IlqrController, IlqrParams, ImpactPolicy, KeptPlan, PlanSpec};

pub use models::{
    augmented, initial_state, walker_state, GaitControl, GaitRunning, GaitState, GaitTarget,
    GaitTerminal, Penalty, GU, GX, NC,
};

/// What the gait minimises.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum GaitObjective {
    /// The effort `∫ |u|² dt` (N²·m²·s).
    Effort,
    /// The report's running cost and terminal torso term (eq 44 without its terminal step and
    /// height terms, which the constraints replace).
    #[default]
    Report,
}

impl GaitObjective {
    /// Names as on the command line.
    pub const NAMES: [&'static str; 2] = ["effort", "report"];

    /// The name.
    pub fn name(self) -> &'static str {
        match self {
            GaitObjective::Effort => "effort",
            GaitObjective::Report => "report",
        }
    }

    /// The weights of the plan's problem (the report's convention `w r²`).
    pub fn weights(self) -> CostWeights {
        match self {
            GaitObjective::Effort => CostWeights {
                foot_height: 0.0,
                torso: 0.0,
                control: 1.0,
                terminal_step: 0.0,
                terminal_height: 0.0,
            },
            GaitObjective::Report => CostWeights {
                terminal_step: 0.0,
                terminal_height: 0.0,
                ..CostWeights::default()
            },
        }
    }
}

/// The problem: where to start, what to reach, what to minimise.
#[derive(Clone, Debug, PartialEq)]
pub struct GaitSpec {
    /// The warm start: the plan of these iLQR parameters (a catalogue gait); it fixes `N`
    /// (its `T/dt`), `α` and the hip force.
    pub start: IlqrParams,
    /// The target.
    pub target: GaitTarget,
    /// The objective.
    pub objective: GaitObjective,
}

/// Settings of [`solve`].
#[derive(Clone, Debug, PartialEq)]
pub struct GaitSettings {
    /// Outer (multiplier) iterations at most.
    pub outer_iterations: usize,
    /// Converged when the largest constraint violation is at most this (rad, rad/s, m, s).
    pub tolerance: f64,
    /// Initial penalty ρ.
    pub rho_init: f64,
    /// Penalty growth factor.
    pub rho_growth: f64,
    /// Largest penalty.
    pub rho_max: f64,
    /// Settings of each inner box-FDDP solve.
    pub inner: FddpSettings,
    /// Weight ε of `½ ε |u|²` on the selector's and the unused controls.
    pub regularisation: f64,
    /// Weight `w` of the written plan's terminal pull.
    pub pull_weight: f64,
}

impl Default for GaitSettings {
    fn default() -> Self {
        let mut inner = crate::ocp::ocp_settings();
        inner.max_iter = 200;
        inner.th_stop = 1e-11;
        inner.record_iterations = false;
        GaitSettings {
            outer_iterations: 40,
            tolerance: 1e-9,
            rho_init: 100.0,
            rho_growth: 10.0,
            rho_max: 1e9,
            inner,
            regularisation: 1e-8,
            pull_weight: 1e3,
        }
    }
}

/// Why the problem could not be posed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GaitError {
    /// The warm start's problem is invalid.
    #[error("the start's problem: {0}")]
    Start(#[from] OcpError),
    /// The target is not a finite positive number.
    #[error("the target must be a finite number > 0, got {0}")]
    Target(f64),
    /// The warm start's plan is not finite.
    #[error("the start's plan is not finite")]
    StartDiverged,
}

/// One outer iteration, as a progress report sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OuterUpdate {
    /// The outer iteration, from 1.
    pub iteration: usize,
    /// Its inner box-FDDP iterations.
    pub inner_iterations: usize,
    /// The largest constraint violation after it.
    pub violation: f64,
    /// The penalty it used.
    pub rho: f64,
    /// The objective of its trajectory.
    pub cost: f64,
}

/// The solution of the periodic problem.
#[derive(Debug, Clone, PartialEq)]
pub struct GaitOptimum {
    /// The spec solved.
    pub spec: GaitSpec,
    /// States `x_0 … x_N` of the step.
    pub xs: Vec<State>,
    /// Torques `u_0 … u_{N−1}`.
    pub us: Vec<Control>,
    /// The time step `h` (s).
    pub dt: f64,
    /// The step duration `T = N h` (s).
    pub duration: f64,
    /// The step length, `x_swf(x_N)` (m).
    pub step_length: f64,
    /// The target's criterion at the optimum.
    pub achieved: f64,
    /// The objective (running cost and terminal torso term).
    pub cost: f64,
    /// Largest constraint violation (periodicity, touchdown, target, clearance).
    pub violation: f64,
    /// Whether the violation reached the tolerance with the last inner solve converged.
    pub converged: bool,
    /// Outer iterations done.
    pub outer_iterations: usize,
    /// Inner box-FDDP iterations over all outer ones.
    pub inner_iterations: usize,
    /// Wall time (s).
    pub seconds: f64,
    /// Largest `|u_i|` (N·m).
    pub max_torque: f64,
    /// The smallest swing-foot height over nodes `1 … N−1`, above the ground (m).
    pub min_clearance: f64,
    /// The terminal pull that makes the one-step problem plan this trajectory.
    pub pull: TerminalPull,
}

/// The physical trajectory of the augmented one.
fn split(xs: &[GaitState], us: &[GaitControl]) -> (Vec<State>, Vec<Control>) {
    (
        xs[1..].iter().map(walker_state).collect(),
        us[1..].iter().map(|u| Control::new(u[0], u[1])).collect(),
    )
}

/// The objective of a step trajectory: `Σ h ℓ(x_k, u_k)` and the terminal torso term.
fn objective_cost<M: Model>(
    models: &[GaitRunning<M>],
    terminal: &GaitTerminal<M>,
    xs: &[State],
    us: &[Control],
    h: f64,
) -> f64 {
    let mut j = 0.0;
    for (k, m) in models[1..].iter().enumerate() {
        if let Some(s) = &m.step {
            j += h * s.cost_terms(&xs[k], &us[k]).iter().sum::<f64>();
        }
    }
    let rt = xs[xs.len() - 1][2] - terminal.alpha;
    j + terminal.w_torso * rt * rt
}

/// Solves the periodic problem of `spec` by the augmented-Lagrangian outer loop over
/// box-FDDP (module docs), calling `progress` after every outer iteration.
pub fn solve<M: Model>(
    spec: &GaitSpec,
    settings: &GaitSettings,
    progress: &mut dyn FnMut(OuterUpdate),
) -> Result<GaitOptimum, GaitError> {
    let t0 = Instant::now();
    let v = spec.target.value();
    if !(v.is_finite() && v > 0.0) {
        return Err(GaitError::Target(v));
    }
    let start = spec.start.ocp();
    start.validate()?;
    let mut warm = BipedOcp::<M>::new(start)?;
    warm.solve();
    let (wxs, wus) = (warm.xs().to_vec(), warm.us().to_vec());
    if !wxs.iter().all(|x| x.iter().all(|c| c.is_finite()))
        || !wus.iter().all(|u| u.iter().all(|c| c.is_finite()))
    {
        return Err(GaitError::StartDiverged);
    }
    let n = start.nodes();
    let h0 = start.dt;
    let plan = plan_params(&start, spec.objective, h0, None);
    let ground = start.ground;
    // The swing foot starts where the last step's stance foot was: −(its touchdown height).
    let z0 = -ground;
    let eps = settings.regularisation;
    let mut models = Vec::with_capacity(n + 1);
    models.push(GaitRunning::<M>::selector(eps));
    for k in 0..n {
        models.push(GaitRunning::step(
            BipedRunning::from_params(&plan, z0, k),
            ground,
            eps,
        ));
    }
    let s = plan.convention.factor();
    let terminal =
        GaitTerminal::<M>::new(n, ground, spec.target, plan.alpha, s * plan.weights.torso);
    let x0 = wxs[0];
    let zbar = augmented(&x0, h0, &x0);
    let mut xs: Vec<GaitState> = std::iter::once(zbar)
        .chain(wxs.iter().map(|x| augmented(x, h0, &x0)))
        .collect();
    let mut us: Vec<GaitControl> = std::iter::once(GaitControl::zeros())
        .chain(wus.iter().map(|u| {
            let mut g = GaitControl::zeros();
            g[0] = u[0];
            g[1] = u[1];
            g
        }))
        .collect();
    let problem = ShootingProblem::new(zbar, models, terminal);
    let mut solver = BoxFddp::with_settings(problem, settings.inner.clone());

    let mut rho = settings.rho_init;
    let mut lambda = [0.0; NC];
    let mut clear = vec![0.0; n + 1];
    let mut forward = 0.0;
    let mut prev = f64::INFINITY;
    let mut inner_iterations = 0;
    let mut outer = 0;
    let mut converged = false;
    let mut violation = f64::INFINITY;
    let mut pull_multiplier = [0.0; NC];
    let mut feasible = true;
    while outer < settings.outer_iterations {
        outer += 1;
        {
            let pb = solver.problem_mut();
            for (t, m) in pb.running_models_mut().iter_mut().enumerate() {
                // Nodes 2 … N: the states x_1 … x_{N−1} (x_0 starts on the ground's image).
                m.clearance = if (2..=n).contains(&t) {
                    Penalty {
                        lambda: clear[t],
                        rho,
                    }
                } else {
                    Penalty::default()
                };
            }
            let tm = pb.terminal_model_mut();
            tm.lambda = lambda;
            tm.rho = rho;
            tm.forward = Penalty {
                lambda: forward,
                rho,
            };
        }
        let summary = solver.solve(&xs, &us, feasible);
        inner_iterations += summary.iterations;
        let ok = solver.xs().iter().all(|z| z.iter().all(|v| v.is_finite()));
        if !ok {
            break;
        }
        xs.copy_from_slice(solver.xs());
        us.copy_from_slice(solver.us());
        feasible = summary.is_feasible;
        let pb = solver.problem();
        let Some((c, _)) = pb.terminal_model().constraints(&xs[n + 1]) else {
            break;
        };
        let cf = pb.terminal_model().forward_residual(&xs[n + 1]);
        let mut viol = c.amax().max(cf.max(0.0));
        let mut cr = vec![0.0; n + 1];
        for t in 2..=n {
            cr[t] = pb.running_models()[t].clearance_residual(&xs[t]);
            viol = viol.max(cr[t].max(0.0));
        }
        violation = viol;
        let (pxs, pus) = split(&xs, &us);
        let cost = objective_cost(
            pb.running_models(),
            pb.terminal_model(),
            &pxs,
            &pus,
            xs[1][models::H],
        );
        progress(OuterUpdate {
            iteration: outer,
            inner_iterations: summary.iterations,
            violation: viol,
            rho,
            cost,
        });
        pull_multiplier = lambda;
        if viol <= settings.tolerance && summary.converged {
            converged = true;
            let pull = pull_gradient::<M>(pb.terminal_model(), &xs[n + 1], &pull_multiplier, rho);
            return Ok(finish(
                spec,
                &xs,
                &us,
                pb.running_models(),
                pb.terminal_model(),
                viol,
                converged,
                outer,
                inner_iterations,
                t0,
                pull,
                settings.pull_weight,
            ));
        }
        for i in 0..NC {
            lambda[i] += rho * c[i];
        }
        for t in 2..=n {
            clear[t] = (clear[t] + rho * cr[t]).max(0.0);
        }
        forward = (forward + rho * cf).max(0.0);
        if viol > 0.25 * prev {
            rho = (rho * settings.rho_growth).min(settings.rho_max);
        }
        prev = viol;
    }
    let pb = solver.problem();
    let pull = pull_gradient::<M>(pb.terminal_model(), &xs[n + 1], &pull_multiplier, rho);
    Ok(finish(
        spec,
        &xs,
        &us,
        pb.running_models(),
        pb.terminal_model(),
        violation,
        converged,
        outer,
        inner_iterations,
        t0,
        pull,
        settings.pull_weight,
    ))
}

/// `g = ∂/∂x_N [λᵀc + ½ρ‖c‖²]` at `z` (with the forward-step term), the gradient the
/// written plan's pull carries.
fn pull_gradient<M: Model>(
    terminal: &GaitTerminal<M>,
    z: &GaitState,
    lambda: &[f64; NC],
    rho: f64,
) -> State {
    match terminal.constraints(z) {
        Some((c, j)) => {
            let m = nalgebra::SVector::<f64, NC>::from_fn(|i, _| lambda[i] + rho * c[i]);
            let g = j.transpose() * m;
            let (mf, jx) = terminal.forward_multiplier(z);
            State::from_fn(|i, _| g[i] - if i < 3 { mf * jx[i] } else { 0.0 })
        }
        None => State::from_element(f64::NAN),
    }
}

#[allow(clippy::too_many_arguments)]
fn finish<M: Model>(
    spec: &GaitSpec,
    xs: &[GaitState],
    us: &[GaitControl],
    models: &[GaitRunning<M>],
    terminal: &GaitTerminal<M>,
    violation: f64,
    converged: bool,
    outer_iterations: usize,
    inner_iterations: usize,
    t0: Instant,
    gradient: State,
    weight: f64,
) -> GaitOptimum {
    let n = us.len() - 1;
    let h = xs[1][models::H];
    let (pxs, pus) = split(xs, us);
    let xn = pxs[n];
    let foot = M::swing_foot(&Trig::new(&Vector3::new(xn[0], xn[1], xn[2])));
    let duration = n as f64 * h;
    let cost = objective_cost(models, terminal, &pxs, &pus, h);
    let min_clearance = pxs[1..n]
        .iter()
        .map(|x| M::swing_foot(&Trig::new(&Vector3::new(x[0], x[1], x[2])))[1] - terminal.ground)
        .fold(f64::INFINITY, f64::min);
    GaitOptimum {
        spec: spec.clone(),
        max_torque: pus.iter().fold(0.0, |m, u| m.max(u.amax())),
        xs: pxs,
        us: pus,
        dt: h,
        duration,
        step_length: foot[0],
        achieved: spec.target.achieved(foot[0], duration),
        cost,
        violation,
        converged,
        outer_iterations,
        inner_iterations,
        seconds: t0.elapsed().as_secs_f64(),
        min_clearance,
        pull: TerminalPull {
            state: xn.into(),
            gradient: gradient.into(),
            weight,
        },
    }
}

/// The plan's problem: `p` with the objective's weights, time step `dt` and pull.
fn plan_params(
    p: &OcpParams,
    objective: GaitObjective,
    dt: f64,
    pull: Option<TerminalPull>,
) -> OcpParams {
    OcpParams {
        dt,
        weights: objective.weights(),
        terminal: pull,
        ..*p
    }
}

impl GaitOptimum {
    /// The iLQR parameters of the gait: `x0`, `T`, the step length as the step target, the
    /// start's `α` and hip force, the periodic gains at impacts, and the plan's problem
    /// (time step, weights, terminal pull).
    pub fn params(&self) -> IlqrParams {
        let x0 = self.xs[0];
        IlqrParams {
            name: None,
            description: None,
            q0: [x0[0], x0[1], x0[2]],
            dq0: [x0[3], x0[4], x0[5]],
            alpha: self.spec.start.alpha,
            step: self.step_length,
            horizon: self.duration,
            steps: self.spec.start.steps,
            impact: Some(ImpactPolicy::Periodic),
            interpolation: Some(crate::walking::PlanInterpolation::Phase),
            hip_force: self.spec.start.hip_force,
            plan: Some(PlanSpec {
                dt: self.dt,
                weights: self.spec.objective.weights(),
                terminal: Some(self.pull),
            }),
        }
    }
}

/// The closed loop of a gait's parameters on the hybrid simulator.
#[derive(Debug, Clone, PartialEq)]
pub struct ClosedLoop {
    /// The parameters with `x0` at the closed loop's fixed point.
    pub params: IlqrParams,
    /// `‖P(x0) − x0‖₂` at the start (the optimum's `x0`).
    pub start_residual: f64,
    /// `‖P(x0) − x0‖₂` at the end.
    pub residual: f64,
    /// Newton iterations.
    pub iterations: usize,
    /// Spectral radius of the step map (the plan held) at the fixed point.
    pub spectral_radius: f64,
    /// The step from the fixed point.
    pub step: Step,
    /// Its cost of transport, positive motor work / step length (J/m).
    pub cot: f64,
    /// Why Newton's method stopped, in words.
    pub stop: String,
}

/// The walk configuration of the closed-loop analysis: dopri at the analysis tolerances.
pub fn analysis_config() -> WalkConfig {
    WalkConfig {
        integrator: Integrator::Dopri {
            rtol: ANALYSIS_RTOL,
            atol: ANALYSIS_ATOL,
        },
        steps: 1,
        ..WalkConfig::default()
    }
}

fn with_x0(p: &IlqrParams, x: &Vector6<f64>) -> IlqrParams {
    IlqrParams {
        q0: [x[0], x[1], x[2]],
        dq0: [x[3], x[4], x[5]],
        ..p.clone()
    }
}

/// One step of the controller planned from `x` (periodic gains), walked from `x`.
fn planned_step<M: Model>(
    p: &IlqrParams,
    cfg: &WalkConfig,
    x: &Vector6<f64>,
) -> Result<Step, StepFailure> {
    let params = with_x0(p, x);
    let c = IlqrController::<M>::new(&params, ImpactPolicy::Periodic)
        .map_err(StepFailure::Controller)?;
    let mut map = poincare::WalkerMap::<M, _>::new(
        *cfg,
        KeptPlan {
            inner: c,
            x0: params.x0(),
        },
    )
    .map_err(StepFailure::Config)?;
    map.step(x)
}

/// The fixed point of the gait's closed loop: Newton's method on `x0 ↦ P(x0) − x0`, the plan
/// re-solved from every `x0` (the Jacobian by central differences), then the spectral radius
/// of the step map with the plan held (analytic).
pub fn close_loop<M: Model>(
    params: &IlqrParams,
    cfg: &WalkConfig,
    newton: &NewtonSettings,
) -> Result<ClosedLoop, StepFailure> {
    let x0 = Vector6::from(params.x0());
    let mut map = |x: &Vector6<f64>| planned_step::<M>(params, cfg, x);
    let fp = fixed_point(&mut map, &x0, newton)?;
    let out = with_x0(params, &fp.x);
    let c =
        IlqrController::<M>::new(&out, ImpactPolicy::Periodic).map_err(StepFailure::Controller)?;
    let mut held = poincare::WalkerMap::<M, _>::new(
        *cfg,
        KeptPlan {
            inner: c,
            x0: out.x0(),
        },
    )
    .map_err(StepFailure::Config)?;
    let lin = held.jacobian(&fp.x, poincare::REL_STEP)?;
    let mut c =
        IlqrController::<M>::new(&out, ImpactPolicy::Periodic).map_err(StepFailure::Controller)?;
    let walk = Walker::<M>::new(WalkConfig { steps: 1, ..*cfg })
        .map_err(StepFailure::Config)?
        .run(&out.x0(), &mut c);
    let cot = walk.steps.first().map_or(f64::NAN, |s| s.work / s.length);
    Ok(ClosedLoop {
        cot,
        params: out,
        start_residual: fp.start_residual,
        residual: fp.residual,
        iterations: fp.iterations,
        spectral_radius: poincare::spectral_radius(&lin.a),
        step: lin.step,
        stop: fp.stop.to_string(),
    })
}

/// Cost of the step's plan as the controller solves it from `params` (its problem's cost).
pub fn plan_cost<M: Model>(params: &IlqrParams) -> Result<f64, OcpError> {
    let settings = match params.plan {
        Some(_) => crate::walking::plan_spec_settings(),
        None => crate::ocp::ocp_settings(),
    };
    let mut ocp = BipedOcp::<M>::with_settings(params.ocp(), settings)?;
    Ok(ocp.solve().summary.cost)
}
