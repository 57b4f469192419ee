//! A gait as a periodic orbit: Poincaré analysis on the section just after impact, for any
//! controller.
//!
//! The **step map** `P: x⁺ₖ ↦ x⁺ₖ₊₁` takes a post-impact state (relabelled, in the new
//! stance frame) through one swing phase and the impact to the next post-impact state, with
//! the controller fixed ([`StepMap`]; [`WalkerMap`] is the map of a [`Controller`] on the
//! hybrid simulator, a closure is a map too). On it:
//!
//! * [`fixed_point`]: `x* = P(x*)` by Newton's method on `g(x) = P(x) − x` with a
//!   backtracking line search on `‖g‖`, the Jacobian of `P` from [`StepMap::jacobian`]:
//!   analytic for a [`WalkerMap`] ([`analytic_linearisation`]: the variational equations
//!   along the swing flow and the impact's Jacobian with its event-time term, the saltation
//!   matrix on the section), central finite differences ([`linearise`]) for other maps;
//! * [`multipliers`] and [`spectral_radius`]: the eigenvalues of `A = ∂P/∂x` at `x*` (the
//!   Floquet multipliers; Schur decomposition of the 6×6 matrix) and their largest modulus,
//!   from the analytic `A` and, as a cross-check, from finite differences of the simulated
//!   map. Post-impact states lie on the 5-dimensional image of the guard under the impact
//!   map, so one multiplier is zero;
//! * [`gait_sensitivity_norm`]: Hobbelen & Wisse's (2007) gait sensitivity norm, see there;
//! * [`basin`]: the largest perturbation of `x*` along given directions from which the walk
//!   returns to the cycle;
//! * [`analyse`]: all of it but the basin at once.
//!
//! Failures (a fall, a backward step, …) are values ([`StepFailure`], [`NewtonStop`]), never
//! panics.
//!
//! # As `biped cycle` uses it
//!
//! - **Fixed point** x* = P(x*): Newton's method on g(x) = P(x) − x from the parameters' x0
//!   (`--warmup N`: from the post-impact state after N steps), the Jacobian of P analytic (next
//!   item), backtracking (step halved down to 1/1024 until
//!   ‖g‖ drops). It stops at ‖g‖ ≤ 1e-11 or when no step lowers ‖g‖, and counts as converged
//!   at ‖g‖ ≤ 1e-8 (the iLQR controller reads its plan piecewise linearly on 1 ms nodes, so
//!   its step map is only piecewise smooth: where Newton stalls, between 1e-10 and 1e-9,
//!   depends on the last bits of the machine's arithmetic); a fall, a failed step or no convergence is an outcome (`converged: false`,
//!   `failure`), exit 0. The map is integrated with dopri at rtol 1e-11, atol 1e-13 (`--rtol`,
//!   `--atol`): differences of 1e-6 see the integration error divided by the step.
//! - **The Jacobian of P, analytic**: the variational equations Φ̇ = (∂f/∂x + ∂f/∂u ∂u/∂x)Φ
//!   integrated with the swing phase (42 states, the adaptive integrator's error control on Φ
//!   too), then the impact: ∂P/∂x = DΔ (I − f⁻∂g/(∂g·f⁻)) Φ, DΔ the generated impact-map
//!   Jacobian and ∂g the guard's gradient — the saltation matrix Ξ = DΔ + (f⁺ − DΔf⁻)∂g/(∂g·f⁻)
//!   without its f⁺ term, since the section is the post-impact state, not a time (ΞΦ has the
//!   trivial multiplier 1 along the flow, this map 0 instead). ∂u/∂x is each controller's: closed
//!   forms for the standard controller and the iLQR controller (its phase reading's ∂s/∂q1
//!   included), zero rows where a torque saturates; others default to central differences.
//! - **Floquet multipliers**: the eigenvalues (Schur) of A = ∂P/∂x at x*; `spectral_radius` is
//!   the largest modulus of the analytic Jacobian's (`multipliers_analytic`),
//!   `spectral_radius_fd` of a central-difference Jacobian (step 1e-6·max(1, |xⱼ|)) kept as the
//!   cross-check; `multipliers`, the gait sensitivity norm and the plot use the latter. The text
//!   output prints both radii and the largest relative difference of the two Jacobians
//!   (1e-5–1e-3).
//! - **Gait sensitivity norm** (Hobbelen & Wisse 2007), as implemented: a disturbance d of the
//!   post-impact joint state, x⁺₀ = x* + B d with B = diag(σ_q, σ_q̇) the report's levels
//!   (σ_q = (0.1, 0.15, 0.1) rad, σ_q̇ = (3, 2, 1.2) rad/s); gait indicators e = (step length
//!   in m, step time in s) of each following step, C = ∂e/∂x⁺ by the same central differences;
//!   `GSN = sqrt(Σ_{k≥0} ‖C Aᵏ B‖_F²)`, the H2 norm from d to e of the linearised step-to-step
//!   system, summed until a term is below 1e-14 of the sum (at least 7 terms); none (null,
//!   "infinite") when ρ ≥ 1.
//! - **Basin estimate**: along both signs of a unit eigenvector of every real multiplier and 8
//!   random unit directions (ChaCha8, `--seed`; Euclidean in (q, q̇), rad and rad/s), the
//!   largest size s in 1e-6 … 1 for which the walk from x* + s·v is within 1e-3 of x* after 30
//!   steps without a failure (`--basin-steps`), by 12 bisections on log s (`--basin-iterations`,
//!   0: none). It assumes returning is monotone in s, so it is an estimate, not a bound; for an
//!   unstable cycle it measures how far off a start stays near the cycle for 30 steps.
//! - The gait at x*: velocity, step length, step time and frequency of the step from x*.

use biped_dynamics::dynamics::impact_jacobian;
use biped_dynamics::{Model, Trig};
use biped_sim::control::{saturate, Controller};
use biped_sim::impact::guard_gradient;
use biped_sim::variational::{standard_swing_flow, swing_field, swing_flow};
use biped_sim::{Integrator, StandardController, Walk, WalkConfig, WalkError, Walker};
use nalgebra::{Matrix2x6, Matrix6, RowVector6, SMatrix, SVector, Vector2, Vector3, Vector6};
use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;

use crate::robustness::{REPORT_SIGMA_DQ, REPORT_SIGMA_Q};

/// Relative finite-difference step of the Jacobians: `h_j = REL_STEP · max(1, |x_j|)`.
pub const REL_STEP: f64 = 1e-6;

/// Relative tolerance of the adaptive integrator for the analysis: the finite differences of
/// step [`REL_STEP`] see the integration error divided by the step, so the map must be
/// integrated far tighter than a walk (rtol 1e-8) for a Jacobian accurate to ~1e-5.
pub const ANALYSIS_RTOL: f64 = 1e-11;
/// Absolute tolerance of the adaptive integrator for the analysis (see [`ANALYSIS_RTOL`]).
pub const ANALYSIS_ATOL: f64 = 1e-13;

/// One step of a gait from a post-impact state.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Step {
    /// The next post-impact state `P(x)` (relabelled, in the new stance frame).
    pub x_plus: Vector6<f64>,
    /// Step length: `x_swf` at the impact (m).
    pub length: f64,
    /// Step time: the duration of the swing phase (s).
    pub duration: f64,
}

impl Step {
    /// The gait indicators of the step: (step length in m, step time in s).
    pub fn indicators(&self) -> Vector2<f64> {
        Vector2::new(self.length, self.duration)
    }

    /// `(P(x), length, duration)` as one vector.
    fn stacked(&self) -> SVector<f64, 8> {
        let x = &self.x_plus;
        SVector::<f64, 8>::from([
            x[0],
            x[1],
            x[2],
            x[3],
            x[4],
            x[5],
            self.length,
            self.duration,
        ])
    }
}

/// A step of a step map that failed: it did not end in an impact ahead, or its
/// linearisation could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StepFailure {
    /// The one-step walk's outcome (a fall, a backward step, a timeout, …), in words without
    /// its step number (always 1).
    #[error("{}", .0.to_string().replacen("in step 1 ", "", 1))]
    Walk(biped_sim::Outcome),
    /// The variational flow that did not reach the guard.
    #[error("{0}")]
    Flow(biped_sim::variational::FlowError),
    /// The impact map at the pre-impact state is singular.
    #[error("singular impact map")]
    SingularImpact,
    /// The linearisation has entries that are not finite.
    #[error("the linearisation is not finite")]
    NotFinite,
    /// A perturbed step of the finite differences failed without a failure of its own.
    #[error("a perturbed step failed")]
    Perturbed,
    /// The walk's configuration of a step map built per step.
    #[error("{0}")]
    Config(WalkError),
    /// A controller of a step map built per step that cannot be built.
    #[error("{0}")]
    Controller(crate::ocp::OcpError),
    /// The failure of a step map of the caller's own, in its words.
    #[error("{0}")]
    Other(String),
}

/// A step-to-step map `P`. Any closure `FnMut(&x) -> Result<Step, StepFailure>` is one.
pub trait StepMap {
    /// One step from the post-impact state `x`.
    fn step(&mut self, x: &Vector6<f64>) -> Result<Step, StepFailure>;

    /// `P(x)` with `∂P/∂x` and the indicators' Jacobian at `x`, as exactly as the map can
    /// give them: by default central differences of relative step `rel_step` ([`linearise`]);
    /// [`WalkerMap`] integrates the variational equations instead (and ignores `rel_step`).
    fn jacobian(&mut self, x: &Vector6<f64>, rel_step: f64) -> Result<Linearisation, StepFailure> {
        linearise(self, x, rel_step)
    }

    /// Whether [`jacobian`](Self::jacobian) is analytic rather than finite differences.
    fn analytic(&self) -> bool {
        false
    }
}

impl<F: FnMut(&Vector6<f64>) -> Result<Step, StepFailure>> StepMap for F {
    fn step(&mut self, x: &Vector6<f64>) -> Result<Step, StepFailure> {
        self(x)
    }
}

/// The step map of a controller on the hybrid simulator: a one-step walk of a [`Walker`] from
/// `x` (the controller's [`Controller::reset`] runs before every step, its
/// [`Controller::on_impact`] after it).
///
/// For a controller whose law does not change between steps (the standard controller, the
/// iLQR controller holding its plan — wrapped in [`KeptPlan`](crate::walking::KeptPlan) so
/// that a start away from the plan's `x0` does not re-plan), iterating the map is the same as
/// walking on.
#[derive(Debug)]
pub struct WalkerMap<M: Model, C: Controller> {
    walker: Walker<M>,
    controller: C,
    walk: Walk,
    steps: usize,
}

impl<M: Model, C: Controller> WalkerMap<M, C> {
    /// The map of `controller` under `cfg` (its `steps` and output period are overridden: one
    /// step, no samples).
    pub fn new(cfg: WalkConfig, controller: C) -> Result<Self, WalkError> {
        let cfg = WalkConfig {
            steps: 1,
            output_period: None,
            ..cfg
        };
        Ok(WalkerMap {
            walker: Walker::new(cfg)?,
            controller,
            walk: Walk::with_capacity(&cfg),
            steps: 0,
        })
    }

    /// The controller.
    pub fn controller(&self) -> &C {
        &self.controller
    }

    /// The controller, to change its parameters between evaluations of the map.
    pub fn controller_mut(&mut self) -> &mut C {
        &mut self.controller
    }

    /// Steps simulated so far (evaluations of the map).
    pub fn evaluations(&self) -> usize {
        self.steps
    }
}

impl<M: Model, C: Controller> StepMap for WalkerMap<M, C> {
    fn step(&mut self, x: &Vector6<f64>) -> Result<Step, StepFailure> {
        self.steps += 1;
        self.walker
            .run_into(x, &mut self.controller, &mut self.walk);
        match self.walk.steps.first() {
            Some(s) if self.walk.outcome.is_completed() => Ok(Step {
                x_plus: Vector6::from(s.x_plus),
                length: s.length,
                duration: s.duration,
            }),
            // The outcome of the one-step walk, without its step number (always 1).
            _ => Err(StepFailure::Walk(self.walk.outcome)),
        }
    }

    /// The analytic linearisation ([`analytic_linearisation`]), with `P(x)` from the walker.
    fn jacobian(&mut self, x: &Vector6<f64>, _rel_step: f64) -> Result<Linearisation, StepFailure> {
        let step = self.step(x)?;
        let cfg = *self.walker.config();
        let (a, c) = analytic_linearisation::<M, C>(&cfg, &mut self.controller, x)?;
        Ok(Linearisation { step, a, c })
    }

    fn analytic(&self) -> bool {
        true
    }
}

/// `∂P/∂x` and `C = ∂(step length, step time)/∂x` of a controller's step map at `x` from the
/// variational equations along the swing flow and the impact's Jacobian:
///
/// * `Φ = ∂x⁻/∂x` at the fixed event time τ, from `Φ̇ = J(t) Φ` with the closed-loop
///   Jacobian `J = ∂f/∂x + ∂f/∂u ∂u/∂x` ([`swing_flow`]; the controller's
///   [`Controller::control_jacobian`]), integrated with the adaptive method at the walker's
///   tolerances (at [`ANALYSIS_RTOL`], [`ANALYSIS_ATOL`] for a fixed-step walker), the
///   error control covering `Φ` too (a controller read piecewise in phase makes `J` jump at
///   its nodes, which the state alone does not see: with `Φ` as quadratures the iLQR gaits'
///   ρ is off by up to 1e-3 at rtol 1e-11, with it by 1e-7);
/// * the event time moves with the start: `∂τ/∂x = −∂g Φ / (∂g · f⁻)` (guard
///   `g = z_swf − ground`, `f⁻` the closed-loop field at `x⁻`);
/// * `∂P/∂x = DΔ (Φ + f⁻ ∂τ/∂x) = (Ξ − f⁺ ∂g/(∂g · f⁻)) Φ`: the saltation matrix Ξ without its
///   term along the post-impact flow, since the section is the post-impact state itself
///   (the step duration is free). So `∂P/∂x` has the multiplier 0 where the monodromy
///   matrix `Ξ Φ` of the orbit has its trivial 1, and the same others;
/// * the step length `x_swf(q⁻)` and the step time τ: `C = (∂x_swf (Φ + f⁻ ∂τ/∂x), ∂τ/∂x)`.
///
/// The controller is [`reset`](Controller::reset) at `x` and driven as the step's first
/// (`step` 0). Impact noise of `cfg` is not part of the linearisation.
pub fn analytic_linearisation<M: Model, C: Controller>(
    cfg: &WalkConfig,
    controller: &mut C,
    x: &Vector6<f64>,
) -> Result<(Matrix6<f64>, Matrix2x6<f64>), StepFailure> {
    let (rtol, atol) = match cfg.integrator {
        Integrator::Dopri { rtol, atol } => (rtol, atol),
        _ => (ANALYSIS_RTOL, ANALYSIS_ATOL),
    };
    controller.reset(0, x);
    let flow =
        swing_flow::<M, C>(cfg, x, controller, 0, rtol, atol, true).map_err(StepFailure::Flow)?;
    let x_minus = flow.x;
    let u_minus = saturate(controller.control(flow.t, &x_minus, 0), cfg.u_max);
    let f_minus = swing_field::<M>(&x_minus, &u_minus, cfg.hip_force);
    let grad = guard_gradient::<M>(&x_minus);
    let q_minus = Vector3::new(x_minus[0], x_minus[1], x_minus[2]);
    let dq_minus = Vector3::new(x_minus[3], x_minus[4], x_minus[5]);
    let imp = impact_jacobian::<M>(&q_minus, &dq_minus).ok_or(StepFailure::SingularImpact)?;
    let rate = (grad * f_minus)[0];
    let dtau: RowVector6<f64> = -(grad * flow.phi) / rate;
    let dx_minus = flow.phi + f_minus * dtau;
    let a = imp.jacobian * dx_minus;
    let j_swf = M::swing_foot_jacobian(&Trig::new(&q_minus));
    let d_length = RowVector6::new(j_swf[(0, 0)], j_swf[(0, 1)], j_swf[(0, 2)], 0.0, 0.0, 0.0);
    let mut c = Matrix2x6::zeros();
    c.set_row(0, &(d_length * dx_minus));
    c.set_row(1, &dtau);
    let finite = a.iter().chain(c.iter()).all(|v| v.is_finite());
    if !finite {
        return Err(StepFailure::NotFinite);
    }
    Ok((a, c))
}

/// [`analytic_linearisation`] of the standard controller `ctrl` in the state and its gains:
/// `(∂P/∂(x, θ), ∂(L, τ)/∂(x, θ))` with `θ = (k1P, k2P, k1D, k2D, α)`, from the variational
/// equations of the state augmented with θ ([`standard_swing_flow`]) and the same event-time
/// and impact terms: the columns of `x` are those of [`analytic_linearisation`], those of θ
/// its sensitivity at a fixed start.
pub fn standard_linearisation<M: Model>(
    cfg: &WalkConfig,
    ctrl: &StandardController,
    x: &Vector6<f64>,
) -> Result<(SMatrix<f64, 6, 11>, SMatrix<f64, 2, 11>), StepFailure> {
    let (rtol, atol) = match cfg.integrator {
        Integrator::Dopri { rtol, atol } => (rtol, atol),
        _ => (ANALYSIS_RTOL, ANALYSIS_ATOL),
    };
    let flow = standard_swing_flow::<M>(cfg, x, ctrl, rtol, atol).map_err(StepFailure::Flow)?;
    let x_minus = Vector6::from_fn(|i, _| flow.x[i]);
    let mut c = *ctrl;
    let u_minus = saturate(c.control(flow.t, &x_minus, 0), cfg.u_max);
    let f_minus = swing_field::<M>(&x_minus, &u_minus, cfg.hip_force);
    let grad = guard_gradient::<M>(&x_minus);
    let q_minus = Vector3::new(x_minus[0], x_minus[1], x_minus[2]);
    let dq_minus = Vector3::new(x_minus[3], x_minus[4], x_minus[5]);
    let imp = impact_jacobian::<M>(&q_minus, &dq_minus).ok_or(StepFailure::SingularImpact)?;
    let phi: SMatrix<f64, 6, 11> = flow.phi.fixed_rows::<6>(0).into_owned();
    let rate = (grad * f_minus)[0];
    let dtau: SMatrix<f64, 1, 11> = -(grad * phi) / rate;
    let dx_minus = phi + f_minus * dtau;
    let a = imp.jacobian * dx_minus;
    let j_swf = M::swing_foot_jacobian(&Trig::new(&q_minus));
    let d_length = RowVector6::new(j_swf[(0, 0)], j_swf[(0, 1)], j_swf[(0, 2)], 0.0, 0.0, 0.0);
    let mut cm = SMatrix::<f64, 2, 11>::zeros();
    cm.set_row(0, &(d_length * dx_minus));
    cm.set_row(1, &dtau);
    if !a.iter().chain(cm.iter()).all(|v| v.is_finite()) {
        return Err(StepFailure::NotFinite);
    }
    Ok((a, cm))
}

/// A finite-difference scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Differences {
    /// `(f(x + h eⱼ) − f(x)) / h`.
    Forward,
    /// `(f(x + h eⱼ) − f(x − h eⱼ)) / 2h`.
    Central,
}

/// The Jacobian `∂f/∂x` at `x` by finite differences of step `hⱼ = rel_step · max(1, |xⱼ|)`;
/// `fx = f(x)` (used by the forward scheme). `None` when an evaluation gives `None`.
pub fn fd_jacobian<const N: usize>(
    f: &mut impl FnMut(&Vector6<f64>) -> Option<SVector<f64, N>>,
    x: &Vector6<f64>,
    fx: &SVector<f64, N>,
    rel_step: f64,
    scheme: Differences,
) -> Option<SMatrix<f64, N, 6>> {
    let mut jac = SMatrix::<f64, N, 6>::zeros();
    for j in 0..6 {
        let h = rel_step * x[j].abs().max(1.0);
        let mut y = *x;
        y[j] += h;
        match scheme {
            Differences::Forward => jac.set_column(j, &((f(&y)? - fx) / h)),
            Differences::Central => {
                let mut z = *x;
                z[j] -= h;
                let (fy, fz) = (f(&y)?, f(&z)?);
                jac.set_column(j, &((fy - fz) / (y[j] - z[j])));
            }
        }
    }
    Some(jac)
}

/// The step map linearised at a state by central differences.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Linearisation {
    /// The step from the state itself.
    pub step: Step,
    /// `A = ∂P/∂x`.
    pub a: Matrix6<f64>,
    /// `C = ∂(step length, step time)/∂x`.
    pub c: Matrix2x6<f64>,
}

/// `P(x)`, `∂P/∂x` and the gait indicators' Jacobian at `x` by central differences of
/// relative step `rel_step` (12 steps besides the one from `x`). A failed step (also a
/// perturbed one) is the error.
pub fn linearise<S: StepMap + ?Sized>(
    map: &mut S,
    x: &Vector6<f64>,
    rel_step: f64,
) -> Result<Linearisation, StepFailure> {
    let step = map.step(x)?;
    let mut failure = None;
    let mut f = |y: &Vector6<f64>| match map.step(y) {
        Ok(s) => Some(s.stacked()),
        Err(e) => {
            failure = Some(e);
            None
        }
    };
    let jac = fd_jacobian(&mut f, x, &step.stacked(), rel_step, Differences::Central);
    match jac {
        Some(j) => Ok(Linearisation {
            step,
            a: j.fixed_view::<6, 6>(0, 0).into_owned(),
            c: j.fixed_view::<2, 6>(6, 0).into_owned(),
        }),
        None => Err(failure.unwrap_or(StepFailure::Perturbed)),
    }
}

/// A complex number `re + i·im`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Multiplier {
    /// Real part.
    pub re: f64,
    /// Imaginary part.
    pub im: f64,
}

impl Multiplier {
    /// The modulus `|λ|`.
    pub fn norm(&self) -> f64 {
        self.re.hypot(self.im)
    }

    /// Whether it is real (`im = 0` to rounding of `|λ|`).
    pub fn is_real(&self) -> bool {
        self.im.abs() <= 1e-12 * self.norm().max(1.0)
    }
}

/// The eigenvalues of `a` (the Floquet multipliers when `a = ∂P/∂x` at a fixed point),
/// largest modulus first (ties: larger real part, then larger imaginary part). Empty when `a`
/// is not finite.
pub fn multipliers(a: &Matrix6<f64>) -> Vec<Multiplier> {
    if !a.iter().all(|v| v.is_finite()) {
        return Vec::new();
    }
    let mut v: Vec<Multiplier> = a
        .complex_eigenvalues()
        .iter()
        .map(|l| Multiplier { re: l.re, im: l.im })
        .collect();
    v.sort_by(|p, q| {
        q.norm()
            .total_cmp(&p.norm())
            .then(q.re.total_cmp(&p.re))
            .then(q.im.total_cmp(&p.im))
    });
    v
}

/// The spectral radius `ρ(a)`, the largest modulus of the eigenvalues.
pub fn spectral_radius(a: &Matrix6<f64>) -> f64 {
    a.complex_eigenvalues()
        .iter()
        .map(|l| l.norm())
        .fold(0.0, f64::max)
}

/// A unit eigenvector of `a` for the real eigenvalue `lambda`: the right singular vector of
/// `a − λI` of the smallest singular value, signed so that its largest component is positive.
pub fn real_eigenvector(a: &Matrix6<f64>, lambda: f64) -> Vector6<f64> {
    let m = a - Matrix6::identity() * lambda;
    let svd = m.svd(false, true);
    let v_t = svd.v_t.expect("asked for V");
    let mut k = 0;
    for i in 1..6 {
        if svd.singular_values[i] < svd.singular_values[k] {
            k = i;
        }
    }
    let mut v: Vector6<f64> = v_t.row(k).transpose();
    v /= v.norm();
    if v[v.iamax()] < 0.0 {
        v = -v;
    }
    v
}

/// Settings of [`fixed_point`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NewtonSettings {
    /// Iterations at most.
    pub max_iterations: usize,
    /// Stop when `‖P(x) − x‖₂` is at most this.
    pub tolerance: f64,
    /// The result counts as converged when its residual is at most this (the iteration may
    /// stop above [`tolerance`](Self::tolerance) at the noise floor of the integration).
    pub accept: f64,
    /// Relative finite-difference step of the Jacobian.
    pub rel_step: f64,
    /// Smallest fraction of the Newton step the line search tries (halving from 1).
    pub min_fraction: f64,
}

impl Default for NewtonSettings {
    fn default() -> Self {
        NewtonSettings {
            max_iterations: 30,
            tolerance: 1e-11,
            accept: 1e-8,
            rel_step: REL_STEP,
            min_fraction: 1.0 / 1024.0,
        }
    }
}

/// Why Newton's method stopped.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum NewtonStop {
    /// The residual reached the tolerance.
    Tolerance,
    /// No step fraction down to the smallest lowered the residual (at the noise floor of the
    /// integration, or stuck).
    NoDecrease,
    /// `∂P/∂x − I` was singular (a multiplier at 1).
    Singular,
    /// The iteration limit.
    MaxIterations,
    /// A step of the finite differences failed.
    StepFailed {
        /// The walk's outcome.
        reason: String,
    },
}

impl std::fmt::Display for NewtonStop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            NewtonStop::Tolerance => f.write_str("the residual reached the tolerance"),
            NewtonStop::NoDecrease => f.write_str("the line search found no decrease"),
            NewtonStop::Singular => f.write_str("dP/dx - I is singular"),
            NewtonStop::MaxIterations => f.write_str("the iteration limit"),
            NewtonStop::StepFailed { reason } => write!(f, "a perturbed step failed: {reason}"),
        }
    }
}

/// The result of [`fixed_point`].
#[derive(Debug, Clone, PartialEq)]
pub struct FixedPoint {
    /// The last (best) iterate.
    pub x: Vector6<f64>,
    /// `‖P(x) − x‖₂` there.
    pub residual: f64,
    /// `‖P(x) − x‖₂` at the start.
    pub start_residual: f64,
    /// Newton steps taken.
    pub iterations: usize,
    /// Whether the residual is at most [`NewtonSettings::accept`].
    pub converged: bool,
    /// Why the iteration stopped.
    pub stop: NewtonStop,
}

/// Solves `P(x) = x` by Newton's method from `start`: at each iterate the Jacobian `A` of `P`
/// ([`StepMap::jacobian`]: analytic for a [`WalkerMap`], else central differences), the step `δ = −(A − I)⁻¹ (P(x) − x)`, then the
/// largest fraction `t ∈ {1, ½, ¼, …}` (down to [`NewtonSettings::min_fraction`]) with
/// `‖g(x + tδ)‖ < (1 − 10⁻⁴ t) ‖g(x)‖` (a trial step that fails counts as no decrease).
/// The error is the failure of the step from `start` itself.
pub fn fixed_point<S: StepMap + ?Sized>(
    map: &mut S,
    start: &Vector6<f64>,
    s: &NewtonSettings,
) -> Result<FixedPoint, StepFailure> {
    let mut x = *start;
    let mut g = map.step(&x)?.x_plus - x;
    let mut r = g.norm();
    let start_residual = r;
    let mut iterations = 0;
    let stop = loop {
        if r <= s.tolerance {
            break NewtonStop::Tolerance;
        }
        if iterations >= s.max_iterations {
            break NewtonStop::MaxIterations;
        }
        let lin = match map.jacobian(&x, s.rel_step) {
            Ok(l) => l,
            Err(e) => {
                break NewtonStop::StepFailed {
                    reason: e.to_string(),
                }
            }
        };
        let jg = lin.a - Matrix6::identity();
        let Some(delta) = jg.lu().solve(&(-g)) else {
            break NewtonStop::Singular;
        };
        if !delta.iter().all(|v| v.is_finite()) {
            break NewtonStop::Singular;
        }
        let mut t = 1.0;
        let mut moved = false;
        while t >= s.min_fraction {
            let y = x + delta * t;
            if let Ok(step) = map.step(&y) {
                let gy = step.x_plus - y;
                let ry = gy.norm();
                if ry < (1.0 - 1e-4 * t) * r {
                    (x, g, r) = (y, gy, ry);
                    moved = true;
                    break;
                }
            }
            t *= 0.5;
        }
        if !moved {
            break NewtonStop::NoDecrease;
        }
        iterations += 1;
    };
    Ok(FixedPoint {
        x,
        residual: r,
        start_residual,
        iterations,
        converged: r <= s.accept,
        stop,
    })
}

/// The disturbance scale of the gait sensitivity norm: the report's perturbation levels
/// (§3.5.1), `σ_q = (0.1, 0.15, 0.1)` rad and `σ_q̇ = (3, 2, 1.2)` rad/s.
pub fn report_sigma() -> Vector6<f64> {
    let (q, d) = (REPORT_SIGMA_Q, REPORT_SIGMA_DQ);
    Vector6::new(q[0], q[1], q[2], d[0], d[1], d[2])
}

/// The gait sensitivity norm and how many terms its sum took.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct GaitSensitivity {
    /// `sqrt(Σₖ ‖C Aᵏ B‖_F²)`.
    pub norm: f64,
    /// Terms summed (`k = 0 … terms − 1`).
    pub terms: usize,
}

/// The gait sensitivity norm of Hobbelen & Wisse (2007), "A disturbance rejection measure for
/// limit cycle walkers": the H2 norm of the linearised step-to-step system from a disturbance
/// `d` to the gait indicators `e`,
///
/// `x⁺₀ = x* + B d`, `x⁺ₖ₊₁ − x* ≈ A (x⁺ₖ − x*)`, `eₖ − e* ≈ C (x⁺ₖ − x*)`,
///
/// `GSN = sqrt(Σ_{k ≥ 0} ‖C Aᵏ B‖_F²)`,
///
/// i.e. the root of the summed squared indicator deviations of all the steps that follow a
/// single disturbance, summed over the disturbance's components. Here `A = ∂P/∂x` at `x*`,
/// `B = ∂x⁺/∂d` and `C = ∂e/∂x⁺` (e.g. the step length and step time of the step from
/// `x⁺`). The sum stops at the first `k ≥ 6` whose term is at most 1e-14 of the sum so far;
/// `None` when `ρ(A) ≥ 1` (it diverges) or after `max_terms` terms without that.
pub fn gait_sensitivity_norm(
    a: &Matrix6<f64>,
    b: &Matrix6<f64>,
    c: &Matrix2x6<f64>,
    max_terms: usize,
) -> Option<GaitSensitivity> {
    let all_finite = a
        .iter()
        .chain(b.iter())
        .chain(c.iter())
        .all(|v| v.is_finite());
    if !all_finite || spectral_radius(a) >= 1.0 {
        return None;
    }
    // C Aᵏ B, propagated as Aᵏ B.
    let mut akb = *b;
    let mut sum = 0.0;
    for k in 0..max_terms {
        let term = (c * akb).norm_squared();
        sum += term;
        if k >= 6 && term <= 1e-14 * sum {
            return Some(GaitSensitivity {
                norm: sum.sqrt(),
                terms: k + 1,
            });
        }
        akb = a * akb;
    }
    None
}

/// The gait at a state: its step's indicators.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Gait {
    /// Step length / step time (m/s).
    pub velocity: f64,
    /// Step length (m).
    pub step_length: f64,
    /// Step time (s).
    pub step_time: f64,
    /// 1 / step time (Hz).
    pub frequency: f64,
}

impl Gait {
    /// The gait of `step`.
    pub fn of(step: &Step) -> Self {
        Gait {
            velocity: step.length / step.duration,
            step_length: step.length,
            step_time: step.duration,
            frequency: 1.0 / step.duration,
        }
    }
}

/// Settings of [`analyse`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CycleSettings {
    /// Newton's method.
    pub newton: NewtonSettings,
    /// Standard deviations of the disturbance of the gait sensitivity norm (`B = diag(σ)`).
    pub sigma: Vector6<f64>,
    /// Terms of the gait sensitivity norm's sum at most.
    pub max_terms: usize,
}

impl Default for CycleSettings {
    fn default() -> Self {
        CycleSettings {
            newton: NewtonSettings::default(),
            sigma: report_sigma(),
            max_terms: 100_000,
        }
    }
}

/// The analysis of a cycle ([`analyse`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Cycle {
    /// Newton's method.
    pub newton: FixedPoint,
    /// Why the analysis stopped short (Newton did not converge, or a step at `x*` failed);
    /// `None` when everything below is there.
    pub failure: Option<String>,
    /// The gait at `x*`.
    pub gait: Option<Gait>,
    /// `∂P/∂x` and the indicators' Jacobian at `x*` (central differences).
    pub linearisation: Option<Linearisation>,
    /// The Floquet multipliers (eigenvalues of `∂P/∂x` at `x*`), largest modulus first.
    pub multipliers: Vec<Multiplier>,
    /// Their largest modulus, from the finite-difference Jacobian.
    pub spectral_radius_fd: Option<f64>,
    /// `∂P/∂x` and the indicators' Jacobian at `x*` from [`StepMap::jacobian`] when the map
    /// has an analytic one (variational equations and the impact's Jacobian).
    pub linearisation_analytic: Option<Linearisation>,
    /// The eigenvalues of the analytic `∂P/∂x`, largest modulus first (empty without it).
    pub multipliers_analytic: Vec<Multiplier>,
    /// Their largest modulus, the spectral radius ρ from the analytic Jacobian.
    pub spectral_radius: Option<f64>,
    /// The gait sensitivity norm for the disturbance `B = diag(σ)` and the indicators (step
    /// length in m, step time in s); `None` also when the cycle is unstable.
    pub gait_sensitivity: Option<GaitSensitivity>,
}

/// [`analyse`] after a warm-up, as `biped cycle` runs it.
#[derive(Debug, Clone)]
pub struct WarmAnalysis {
    /// Where the analysis started: the state after the warm-up steps.
    pub start: Vector6<f64>,
    /// The analysis (`None` when a warm-up step or the step from the start failed).
    pub cycle: Option<Cycle>,
    /// The first failure: of a warm-up step, of the step from the start, or the analysis's
    /// own ([`Cycle::failure`]).
    pub failure: Option<String>,
}

/// Walks `warmup` steps of the map from `x0`, then [`analyse`]s from where they end.
/// Failures are messages in the result, never errors.
pub fn analyse_after_warmup<S: StepMap + ?Sized>(
    map: &mut S,
    x0: &Vector6<f64>,
    warmup: usize,
    settings: &CycleSettings,
) -> WarmAnalysis {
    let mut start = *x0;
    for k in 0..warmup {
        match map.step(&start) {
            Ok(s) => start = s.x_plus,
            Err(e) => {
                return WarmAnalysis {
                    start,
                    cycle: None,
                    failure: Some(format!("the warm-up walk failed in step {}: {e}", k + 1)),
                }
            }
        }
    }
    match analyse(map, &start, settings) {
        Ok(c) => WarmAnalysis {
            start,
            failure: c.failure.clone(),
            cycle: Some(c),
        },
        Err(e) => WarmAnalysis {
            start,
            cycle: None,
            failure: Some(format!("the step from the start failed: {e}")),
        },
    }
}

/// Finds the fixed point from `start` and, when Newton converges, linearises the map there
/// by central differences (multipliers, `spectral_radius_fd`, gait and gait sensitivity
/// norm) and, when the map has one, analytically ([`StepMap::jacobian`]: the analytic
/// multipliers and `spectral_radius`). The error is the failure of the step from `start`.
pub fn analyse<S: StepMap + ?Sized>(
    map: &mut S,
    start: &Vector6<f64>,
    s: &CycleSettings,
) -> Result<Cycle, StepFailure> {
    let newton = fixed_point(&mut *map, start, &s.newton)?;
    let mut cycle = Cycle {
        newton,
        failure: None,
        gait: None,
        linearisation: None,
        multipliers: Vec::new(),
        spectral_radius_fd: None,
        linearisation_analytic: None,
        multipliers_analytic: Vec::new(),
        spectral_radius: None,
        gait_sensitivity: None,
    };
    if !cycle.newton.converged {
        cycle.failure = Some(format!(
            "Newton's method did not converge ({}): residual {:.3e} after {} iterations",
            cycle.newton.stop, cycle.newton.residual, cycle.newton.iterations
        ));
        return Ok(cycle);
    }
    let lin = match linearise(&mut *map, &cycle.newton.x, s.newton.rel_step) {
        Ok(l) => l,
        Err(e) => {
            cycle.failure = Some(format!("a perturbed step at the fixed point failed: {e}"));
            return Ok(cycle);
        }
    };
    cycle.gait = Some(Gait::of(&lin.step));
    cycle.multipliers = multipliers(&lin.a);
    cycle.spectral_radius_fd = cycle.multipliers.first().map(Multiplier::norm);
    cycle.gait_sensitivity = gait_sensitivity_norm(
        &lin.a,
        &Matrix6::from_diagonal(&s.sigma),
        &lin.c,
        s.max_terms,
    );
    cycle.linearisation = Some(lin);
    if map.analytic() {
        match map.jacobian(&cycle.newton.x, s.newton.rel_step) {
            Ok(l) => {
                cycle.multipliers_analytic = multipliers(&l.a);
                cycle.spectral_radius = cycle.multipliers_analytic.first().map(Multiplier::norm);
                cycle.linearisation_analytic = Some(l);
            }
            Err(e) => {
                cycle.failure = Some(format!("the analytic linearisation failed: {e}"));
            }
        }
    }
    Ok(cycle)
}

/// Settings of [`basin`].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BasinSettings {
    /// Steps within which a perturbed walk has to return.
    pub steps: usize,
    /// Returned: `‖x⁺ − x*‖₂` below this after [`steps`](Self::steps) steps.
    pub tolerance: f64,
    /// Smallest perturbation tried.
    pub min_size: f64,
    /// Largest perturbation tried.
    pub max_size: f64,
    /// Bisection iterations (on the logarithm of the size) per direction.
    pub iterations: usize,
    /// Random directions besides the eigenvectors.
    pub random_directions: usize,
    /// Seed of the random directions.
    pub seed: u64,
}

impl Default for BasinSettings {
    fn default() -> Self {
        BasinSettings {
            steps: 30,
            tolerance: 1e-3,
            min_size: 1e-6,
            max_size: 1.0,
            iterations: 12,
            random_directions: 8,
            seed: 1,
        }
    }
}

/// A direction of the basin estimate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Direction {
    /// `eigenvector λ=… +`, `eigenvector λ=… −` or `random K`.
    pub label: String,
    /// The real multiplier whose eigenvector it is (`None` for a random direction).
    pub multiplier: Option<f64>,
    /// The unit vector (Euclidean norm in `(q, q̇)`, rad and rad/s).
    pub direction: [f64; 6],
}

/// The directions of the basin estimate: both signs of a unit eigenvector of every distinct
/// real multiplier of `a`, then `settings.random_directions` unit vectors uniform on the
/// sphere (ChaCha8 seeded with `settings.seed`).
pub fn basin_directions(a: &Matrix6<f64>, settings: &BasinSettings) -> Vec<Direction> {
    let mut out = Vec::new();
    let mut seen: Vec<f64> = Vec::new();
    for m in multipliers(a).iter().filter(|m| m.is_real()) {
        if seen
            .iter()
            .any(|l| (l - m.re).abs() <= 1e-9 * m.re.abs().max(1.0))
        {
            continue;
        }
        seen.push(m.re);
        let v = real_eigenvector(a, m.re);
        for (sign, name) in [(1.0, "+"), (-1.0, "-")] {
            out.push(Direction {
                label: format!("eigenvector λ={:.4} {name}", m.re),
                multiplier: Some(m.re),
                direction: (v * sign).into(),
            });
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(settings.seed);
    for k in 0..settings.random_directions {
        let v = loop {
            let v = Vector6::from_fn(|_, _| normal(&mut rng));
            if v.norm() > 1e-9 {
                break v / v.norm();
            }
        };
        out.push(Direction {
            label: format!("random {}", k + 1),
            multiplier: None,
            direction: v.into(),
        });
    }
    out
}

/// A uniform number in (0, 1].
fn uniform(rng: &mut ChaCha8Rng) -> f64 {
    ((rng.next_u64() >> 11) as f64 + 1.0) * (1.0 / (1u64 << 53) as f64)
}

/// A standard normal number (Box–Muller).
fn normal(rng: &mut ChaCha8Rng) -> f64 {
    let (u1, u2) = (uniform(rng), uniform(rng));
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The size found along one direction.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BasinSize {
    /// The direction.
    #[serde(flatten)]
    pub direction: Direction,
    /// The largest size found to return: [`BasinSettings::max_size`] when that returns (the
    /// basin reaches at least that far), 0 when not even [`BasinSettings::min_size`] does.
    pub size: f64,
    /// The smallest size found not to return (`None` when the largest returned).
    pub fails_at: Option<f64>,
}

/// The basin estimate.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Basin {
    /// Per direction.
    pub directions: Vec<BasinSize>,
    /// The smallest size over the directions.
    pub smallest: f64,
    /// Walks of [`BasinSettings::steps`] steps (at most) run.
    pub walks: usize,
}

/// Whether the walk from `start` returns to the cycle: `steps` steps without a failure and
/// `‖x⁺ − x*‖₂ < tolerance` after the last.
pub fn returns<S: StepMap + ?Sized>(
    map: &mut S,
    x_star: &Vector6<f64>,
    start: &Vector6<f64>,
    steps: usize,
    tolerance: f64,
) -> bool {
    let mut x = *start;
    for _ in 0..steps {
        match map.step(&x) {
            Ok(s) if s.x_plus.iter().all(|v| v.is_finite()) => x = s.x_plus,
            _ => return false,
        }
    }
    (x - x_star).norm() < tolerance
}

/// The most walks [`basin`] runs for `directions` directions.
pub fn basin_walks_bound(directions: usize, settings: &BasinSettings) -> usize {
    directions * (2 + settings.iterations)
}

/// Along each direction `v`, the largest `s ∈ [min_size, max_size]` for which the walk from
/// `x* + s·v` [`returns`]: `max_size` if it returns, 0 if `min_size` does not, else bisection
/// on `log s` between a size that returns and one that does not (`iterations` times). It
/// assumes that returning is monotone in `s` along a direction, so it is an estimate of the
/// basin's extent, not a bound. `progress(walks)` after every walk.
pub fn basin<S: StepMap + ?Sized>(
    map: &mut S,
    x_star: &Vector6<f64>,
    directions: Vec<Direction>,
    settings: &BasinSettings,
    mut progress: impl FnMut(usize),
) -> Basin {
    let mut walks = 0;
    let mut sizes = Vec::with_capacity(directions.len());
    for d in directions {
        let v = Vector6::from(d.direction);
        let mut test = |s: f64| {
            walks += 1;
            let ok = returns(
                &mut *map,
                x_star,
                &(x_star + v * s),
                settings.steps,
                settings.tolerance,
            );
            progress(walks);
            ok
        };
        let (size, fails_at) = if test(settings.max_size) {
            (settings.max_size, None)
        } else if !test(settings.min_size) {
            (0.0, Some(settings.min_size))
        } else {
            let (mut lo, mut hi) = (settings.min_size.ln(), settings.max_size.ln());
            for _ in 0..settings.iterations {
                let mid = 0.5 * (lo + hi);
                if test(mid.exp()) {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            (lo.exp(), Some(hi.exp()))
        };
        sizes.push(BasinSize {
            direction: d,
            size,
            fails_at,
        });
    }
    let smallest = sizes.iter().map(|s| s.size).fold(f64::INFINITY, f64::min);
    Basin {
        directions: sizes,
        smallest: if smallest.is_finite() { smallest } else { 0.0 },
        walks,
    }
}
