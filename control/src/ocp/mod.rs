//! The biped's optimal-control problem (report §3.3, with the
//! weights, targets and discretisation of its "Vel 0.877" row), stated in Crocoddyl's conventions so that [`BoxFddp`] solves the same discrete
//! problem as Crocoddyl's `SolverBoxFDDP`:
//!
//! * state `x = (q, q̇) ∈ R⁶`, control `u = (u1, u2) ∈ R²`, box `−u_max ≤ u ≤ u_max`;
//! * semi-implicit Euler (Crocoddyl's `IntegratedActionModelEuler`):
//!   `q̇ₖ₊₁ = q̇ₖ + dt·q̈(xₖ, uₖ)`, `qₖ₊₁ = qₖ + dt·q̇ₖ₊₁`, with the exact `Fx`, `Fu` of this map
//!   from the analytic Jacobians of `q̈`;
//! * running cost, multiplied by `dt` (Crocoddyl integrates the differential cost):
//!   `s·[w_z (z_swf − z*_t)² + λ (q3 − α)² + w_u |u|²]`;
//! * terminal cost (not multiplied by `dt`):
//!   `s·[w_xT (x_swf − x*)² + w_zT (z_swf − z_g)² + λ (q3 − α)²]`,
//!
//! with `s` the [`CostConvention`] factor and `z*_t` the [`ReferenceInterpolation`] from the
//! initial swing-foot height to the ground. The cost Hessians are Gauss–Newton (`Rᵀ W R`), as
//! in Crocoddyl's `CostModelResidual`; the dynamics' second derivatives are ignored.
//!
//! Conventions established against Crocoddyl 3.2.1's figure for the "Vel 0.877" row (26
//! iterations, cost 3.1299): converged costs are 3.12988 for `w r²` with `z*_t` over `t/N`,
//! 3.13114 for `w r²` over `t/(N−1)`, and half of these (1.56494, 1.56557) for `½ w r²`. The
//! defaults are therefore [`CostConvention::Spec`] (`w r²`, i.e. Crocoddyl weights `2w`) and
//! [`ReferenceInterpolation::OverIntervals`] (`z*_t = z₀ + (z_g − z₀)·t/N`).
//!
//! Solver settings ([`ocp_settings`]): Crocoddyl's Box-FDDP defaults except the box-QP
//! gradient tolerance. Crocoddyl's `BoxQP(nu, 100, 0.1, 1e-5, 0)` uses an *absolute*
//! `‖g‖∞ ≤ 1e-5` and is warm-started with the previous feedforward `k` (whose sign is that of
//! `−δu`). Here `Quu ≈ 2·dt·10⁻² = 2·10⁻⁵`, so near the optimum the test passes at the warm
//! start itself and the QP returns `δu = k_prev`, i.e. it reverses the previous step; the
//! solver then alternates between two trajectories (full steps, `|d₁ + ½d₂| ≈ 3·10⁻⁴`) and never
//! meets `th_stop`. Whether Crocoddyl's iterates run into this is a matter of rounding (with
//! the exact Crocoddyl QP, 2 of 6 runs with `reg_min` between 1e-11 and 1e-8 converge); with
//! the tolerance 1e-9 every run converges, in 21–31 iterations, to 3.12988.
//!
//! Everything is generic over the generated [`Model`]; per node, `calc` evaluates the
//! trigonometry, `M(q)`, the bias and the adjugate of `M` once and caches them in the node's
//! data so that `calc_diff` at the same point only adds the inverse-dynamics partials.

//! Files: `params` (the problem's parameters and cost conventions), `table2` (the
//! report's Table 2), `numerics` (the per-node dynamics cache), `models` (the running
//! and terminal action models and the shooting problem) and this façade, [`BipedOcp`].

mod models;
mod numerics;
mod params;
mod table2;

use std::time::{Duration, Instant};

use biped_dynamics::{DefaultModel, Model, Trig};
use box_fddp::fddp::{BoxFddp, FddpSettings, SolveSummary};
use nalgebra::{Vector2, Vector3};

use crate::Matrix;

pub use models::{
    build_problem, ocp_settings, running_models, BipedProblem, BipedRunning, BipedSolver,
    BipedTerminal, OCP_QP_TH_GRAD,
};
pub use numerics::DynamicsCache;
pub use params::{
    CostConvention, CostWeights, OcpError, OcpParams, ReferenceInterpolation, TerminalPull,
};
pub use table2::{
    find_report_row, find_table2_row, report_row, table2_row, REPORT_ROW, REPORT_ROW_NAMES,
    ROBUST_ROW, ROBUST_ROW_NAME, TABLE2, TABLE2_NAMES,
};

/// State dimension (q, q̇).
pub const NX: usize = 6;
/// Control dimension (two hip torques).
pub const NU: usize = 2;

pub use biped_dynamics::{Control, State};
/// Feedback gain (`NU × NX`).
pub type Gain = Matrix<NU, NX>;

/// Breakdown of a trajectory's cost (each term already ×dt where the problem integrates it).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CostBreakdown {
    /// Σ dt·s·w_z (z − z*)².
    pub foot_height: f64,
    /// Σ dt·s·λ (q3 − α)² over the running nodes.
    pub torso: f64,
    /// Σ dt·s·w_u |u|².
    pub control: f64,
    /// s·w_xT (x_swf − x*)² at T.
    pub terminal_step: f64,
    /// s·w_zT (z_swf − z_g)² at T.
    pub terminal_height: f64,
    /// s·λ (q3 − α)² at T.
    pub terminal_torso: f64,
}

impl CostBreakdown {
    /// Total cost.
    pub fn total(&self) -> f64 {
        self.foot_height
            + self.torso
            + self.control
            + self.terminal_step
            + self.terminal_height
            + self.terminal_torso
    }
}

/// Result of one [`BipedOcp::solve`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OcpReport {
    /// The solver's summary (iterations performed, cost, status).
    pub summary: SolveSummary,
    /// Wall time of the solve (excluding building the problem).
    pub solve_time: Duration,
    /// Swing-foot position `(x, z)` at `T` (m).
    pub foot_landing: Vector2<f64>,
    /// Largest `|u_i|` over the horizon (N·m).
    pub max_torque: f64,
}

/// The biped's OCP with its solver: build once, solve many times, change the parameters in
/// place (a limit-cycle search calls [`set_params`](Self::set_params) + [`solve`](Self::solve)
/// repeatedly; nothing is reallocated while `N` stays the same).
pub struct BipedOcp<M: Model = DefaultModel> {
    params: OcpParams,
    solver: BipedSolver<M>,
    init_xs: Vec<State>,
    init_us: Vec<Control>,
}

impl<M: Model> BipedOcp<M> {
    /// Problem `p` with [`ocp_settings`].
    pub fn new(p: OcpParams) -> Result<Self, OcpError> {
        Self::with_settings(p, ocp_settings())
    }

    /// Problem `p` with the given solver settings.
    pub fn with_settings(p: OcpParams, settings: FddpSettings) -> Result<Self, OcpError> {
        let problem = build_problem::<M>(&p)?;
        let n = p.nodes();
        Ok(Self {
            params: p,
            solver: BoxFddp::with_settings(problem, settings),
            init_xs: vec![p.x0(); n + 1],
            init_us: vec![Control::zeros(); n],
        })
    }

    /// A report row by name (Table 2's, or `robust-0.8`).
    pub fn from_row(name: &str) -> Result<Self, OcpError> {
        Self::new(find_report_row(name)?.ocp())
    }

    /// Replaces the problem's parameters; when `N` is unchanged the models are updated in
    /// place and no memory is allocated.
    pub fn set_params(&mut self, p: OcpParams) -> Result<(), OcpError> {
        p.validate()?;
        if p.nodes() != self.params.nodes() {
            let settings = self.solver.settings().clone();
            *self = Self::with_settings(p, settings)?;
            return Ok(());
        }
        let z0 = p.initial_foot_height::<M>();
        let problem = self.solver.problem_mut();
        problem.set_x0(p.x0());
        for (t, m) in problem.running_models_mut().iter_mut().enumerate() {
            *m = BipedRunning::from_params(&p, z0, t);
        }
        *problem.terminal_model_mut() = BipedTerminal::from_params(&p);
        self.init_xs.fill(p.x0());
        self.params = p;
        Ok(())
    }

    /// Parameters.
    #[inline]
    pub fn params(&self) -> &OcpParams {
        &self.params
    }

    /// Number of intervals `N`.
    #[inline]
    pub fn nodes(&self) -> usize {
        self.params.nodes()
    }

    /// Solves from the stated initial guess: all `x_t = x0`, all `u_t = 0`, infeasible.
    pub fn solve(&mut self) -> OcpReport {
        let t0 = Instant::now();
        let summary = self.solver.solve(&self.init_xs, &self.init_us, false);
        let solve_time = t0.elapsed();
        self.report(summary, solve_time)
    }

    /// Solves from a given guess (`N + 1` states, `N` controls; empty slices mean zeros).
    pub fn solve_from(&mut self, xs: &[State], us: &[Control], is_feasible: bool) -> OcpReport {
        let t0 = Instant::now();
        let summary = self.solver.solve(xs, us, is_feasible);
        let solve_time = t0.elapsed();
        self.report(summary, solve_time)
    }

    fn report(&self, summary: SolveSummary, solve_time: Duration) -> OcpReport {
        OcpReport {
            summary,
            solve_time,
            foot_landing: self.foot_landing(),
            max_torque: self.max_torque(),
        }
    }

    /// The solver (settings, records, value functions, …).
    #[inline]
    pub fn solver(&self) -> &BipedSolver<M> {
        &self.solver
    }

    /// Mutable solver.
    #[inline]
    pub fn solver_mut(&mut self) -> &mut BipedSolver<M> {
        &mut self.solver
    }

    /// State trajectory `x_0 … x_N` of the last solve.
    #[inline]
    pub fn xs(&self) -> &[State] {
        self.solver.xs()
    }

    /// Control trajectory `u_0 … u_{N−1}`.
    #[inline]
    pub fn us(&self) -> &[Control] {
        self.solver.us()
    }

    /// Crocoddyl's feedback gains: `u = u_t − K_t (x − x_t)`.
    #[inline]
    pub fn feedback_gains(&self) -> &[Gain] {
        self.solver.feedback_gains()
    }

    /// The report's eq 40 gain `K_t` of `u = u*_t + K_t (x − x*_t)`, i.e. `−K_croc`.
    #[inline]
    pub fn report_gain(&self, t: usize) -> Gain {
        -self.solver.feedback_gains()[t]
    }

    /// All report-convention gains (allocates).
    pub fn report_gains(&self) -> Vec<Gain> {
        self.solver.feedback_gains().iter().map(|k| -k).collect()
    }

    /// Eq 40 with saturation: `clamp(u*_t + K_t (x − x*_t), ±u_max)`; `t ≥ N` uses the last
    /// node.
    #[inline]
    pub fn policy(&self, t: usize, x: &State) -> Control {
        let t = t.min(self.nodes() - 1);
        self.solver.policy(t, x)
    }

    /// Running height reference `z*_t`, `t = 0 … N−1`.
    pub fn foot_reference(&self, t: usize) -> f64 {
        self.solver.problem().running_models()[t.min(self.nodes() - 1)].z_ref
    }

    /// Swing-foot position `(x, z)` at node `t` of the current trajectory.
    pub fn foot(&self, t: usize) -> Vector2<f64> {
        let x = &self.xs()[t];
        M::swing_foot(&Trig::new(&Vector3::new(x[0], x[1], x[2])))
    }

    /// Swing-foot position at `T`.
    pub fn foot_landing(&self) -> Vector2<f64> {
        self.foot(self.nodes())
    }

    /// Largest `|u_i|` of the current controls.
    pub fn max_torque(&self) -> f64 {
        self.us().iter().fold(0.0, |m, u| m.max(u.amax()))
    }

    /// Cost of the current trajectory, term by term.
    pub fn cost_breakdown(&self) -> CostBreakdown {
        let pb = self.solver.problem();
        let mut b = CostBreakdown::default();
        for (t, m) in pb.running_models().iter().enumerate() {
            let [f, q, u] = m.cost_terms(&self.xs()[t], &self.us()[t]);
            b.foot_height += m.dt * f;
            b.torso += m.dt * q;
            b.control += m.dt * u;
        }
        let [s, h, q] = pb.terminal_model().cost_terms(&self.xs()[self.nodes()]);
        b.terminal_step = s;
        b.terminal_height = h;
        b.terminal_torso = q;
        b
    }
}
