//! Hybrid walking (report §2.4–2.6): swing phases integrated until the
//! swing foot reaches the ground, impact map and relabelling, stance-foot advance, repeated for
//! N steps.
//!
//! * **Swing phase**: `ẋ = (q̇, q̈(q, q̇, u))` with `u = sat(controller(t, x, step))`, from the
//!   step's start until the event `z_swf − ground = 0` crossed downwards (scipy direction −1;
//!   `ground = −0.01` m, where the course exercise places it, so the event is `z_swf + 0.01 = 0`).
//! * **Impact**: `q⁺ = relabel(q⁻)`, `q̇⁺ = A₊⁻¹ A₋ q̇⁻` (eqs 19–28); the next step starts from
//!   `x⁺` at the same time. The stance foot position `r0` advances by `x_swf` (report §2.4.1);
//!   its height is not changed (as the report's animate.m does: every step is drawn on the same
//!   ground, so the 1 cm step-down of the event is not accumulated).
//! * **Work**: the cost-of-transport numerator `∫ max(0, u1(q̇1 − q̇3)) + max(0, u2(q̇2 − q̇3)) dt`
//!   is integrated as a 7th state, a quadrature excluded from the adaptive error control (see
//!   [`Dopri5::with_quadratures`]): it is integrated by the same stages as the motion and
//!   located at the same event, and the steps taken are exactly those of the plain 6-state
//!   problem (so adding it costs nothing and changes no trajectory). Its integrand has kinks
//!   (the `max(0, ·)` and the saturation) that the steps do not resolve, so at rtol 1e-8 a
//!   step's work is accurate to ≈ 5e-4 J of ≈ 15 J (3e-5 relative), against 4e-8 for the
//!   states. The fixed-step methods integrate it with the method itself (semi-implicit Euler:
//!   explicit Euler, see [`semi_implicit_with_quadratures`](crate::integrate::semi_implicit_with_quadratures)).
//!
//! **Failures are outcomes** ([`Outcome`]) with the 1-based step number where they happened,
//! never panics:
//!
//! * *fall* ([`FallReason`]), checked at the end of every integrator step: the hip lower than
//!   [`FallCriteria::min_hip_height`] (default half the stance-leg length, i.e. the stance leg
//!   more than 60° from the vertical), or the torso tip lower than the hip
//!   ([`FallCriteria::torso_below_hip`], i.e. `|q3| > 90°`);
//! * *backward walk*: a step whose length `x_swf` at impact is ≤ 0 (the swing foot lands
//!   behind — or at — the stance foot), or over which the hip moved backwards (its x at the
//!   impact not ahead of its x at the start of the step);
//! * *timeout*: no impact within [`WalkConfig::step_timeout`] (2 s) of the step's start;
//! * *too stiff*: the swing phase needed more right-hand-side evaluations than its budget
//!   [`WalkConfig::phase_evaluations`] (default [`PHASE_EVALUATIONS`], see
//!   [`crate::limits`]): the explicit integrators' steps shrink as the controller's gains
//!   grow, so huge gains end the walk here, after bounded work, instead of running for hours;
//! * *non-finite state*, a singular impact map, or the adaptive step size collapsing.
//!
//! The [`Walker`] is the immutable part (model type, configuration, integrator); the
//! per-run data ([`Walk`]: records, samples, counters) can be reused across runs with
//! [`Walker::run_into`] so that repeated runs do not allocate. Nothing is allocated inside
//! the integration loop; per-step records and trajectory samples are pushed into `Vec`s whose
//! capacity is reserved up front.

use std::fmt;
use std::marker::PhantomData;

use biped_dynamics::dynamics::{impact, solve_symmetric_adjugate, torque};
use biped_dynamics::model::point;
use biped_dynamics::{Model, Trig};
use nalgebra::{SVector, Vector2, Vector3};
use serde::{Deserialize, Serialize};

use crate::control::{saturate, Controller, State, U_MAX};
use crate::disturbance::{Push, StateNoise, Terrain};
use crate::integrate::{
    event, AbortCheck, Direction, Dopri5, EventSet, FixedMethod, FixedStep, Hooks, IntegrateError,
    Observer, Outcome as IntOutcome, Rhs, Solution, Stats,
};
pub use crate::limits::PHASE_EVALUATIONS;
use crate::limits::{MAX_DT, MAX_SAMPLE_BYTES, MAX_STEPS, MIN_DT};

/// The integrated state: `x = (q, q̇)` and the work `w` of the current step.
type Aug = SVector<f64, 7>;

/// Default relative tolerance of the adaptive method (the report's solve_ivp comparison).
pub const DEFAULT_RTOL: f64 = 1e-8;
/// Default absolute tolerance of the adaptive method. Tighter than scipy's default (1e-6,
/// which at rtol 1e-8 dominates the error scale of every state below 100 in magnitude):
/// with 1e-10 the relative tolerance governs all states of size ≳ 0.01, and over 30 steps
/// of `velocity-0.9` and `frequency-3.7` the impact times and post-impact states agree with
/// an rtol 1e-10 / atol 1e-12 run to 4e-8 (scipy's 1e-6: 8e-6), for twice the work.
pub const DEFAULT_ATOL: f64 = 1e-10;
/// Default step of the fixed-step methods (s).
pub const DEFAULT_DT: f64 = 1e-3;
/// Default trajectory output period (s): 500 samples per simulated second.
pub const DEFAULT_OUTPUT_PERIOD: f64 = 0.002;

/// The integration method of the swing phases.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "kebab-case", deny_unknown_fields)]
pub enum Integrator {
    /// Adaptive Dormand–Prince 5(4), scipy RK45 semantics, events on the dense output.
    Dopri {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
    },
    /// Classic RK4 with step `dt`; events located by re-stepping.
    Rk4 {
        /// Step (s).
        dt: f64,
    },
    /// Semi-implicit (symplectic) Euler with step `dt`.
    SemiImplicit {
        /// Step (s).
        dt: f64,
    },
    /// Explicit Euler with step `dt`.
    Euler {
        /// Step (s).
        dt: f64,
    },
}

impl Default for Integrator {
    fn default() -> Self {
        Integrator::Dopri {
            rtol: DEFAULT_RTOL,
            atol: DEFAULT_ATOL,
        }
    }
}

impl Integrator {
    /// The names accepted by [`Integrator::from_name`].
    pub const NAMES: [&'static str; 4] = ["dopri", "rk4", "semi-implicit", "euler"];

    /// `dopri` (with `rtol`, `atol`), or a fixed-step method (`rk4`, `semi-implicit`, `euler`)
    /// with step `dt`. `None` for an unknown name.
    pub fn from_name(name: &str, dt: f64, rtol: f64, atol: f64) -> Option<Self> {
        Some(match name {
            "dopri" => Integrator::Dopri { rtol, atol },
            "rk4" => Integrator::Rk4 { dt },
            "semi-implicit" => Integrator::SemiImplicit { dt },
            "euler" => Integrator::Euler { dt },
            _ => return None,
        })
    }

    /// The method's name as accepted by [`Integrator::from_name`].
    pub fn name(&self) -> &'static str {
        match self {
            Integrator::Dopri { .. } => "dopri",
            Integrator::Rk4 { .. } => "rk4",
            Integrator::SemiImplicit { .. } => "semi-implicit",
            Integrator::Euler { .. } => "euler",
        }
    }

    /// The fixed step, `None` for the adaptive method.
    pub fn dt(&self) -> Option<f64> {
        match *self {
            Integrator::Dopri { .. } => None,
            Integrator::Rk4 { dt } | Integrator::SemiImplicit { dt } | Integrator::Euler { dt } => {
                Some(dt)
            }
        }
    }

    /// A description such as `dopri (rtol 1e-8, atol 1e-10)` or `rk4 (dt 0.001 s)`.
    pub fn describe(&self) -> String {
        match *self {
            Integrator::Dopri { rtol, atol } => format!("dopri (rtol {rtol:e}, atol {atol:e})"),
            _ => format!("{} (dt {} s)", self.name(), self.dt().unwrap_or(f64::NAN)),
        }
    }

    /// Check the parameters: `dt` within [`MIN_DT`]…[`MAX_DT`] (1e-5 s … 0.1 s, see
    /// [`crate::limits`]); `rtol` finite and > 0; `atol` finite, ≥ 0.
    pub fn validate(&self) -> Result<(), WalkError> {
        match *self {
            Integrator::Dopri { rtol, atol } => {
                if !(rtol.is_finite() && rtol > 0.0) {
                    return Err(WalkError::invalid("rtol", rtol, "must be finite and > 0"));
                }
                if !(atol.is_finite() && atol >= 0.0) {
                    return Err(WalkError::invalid("atol", atol, "must be finite and >= 0"));
                }
            }
            _ => {
                let dt = self.dt().unwrap_or(f64::NAN);
                if !(dt.is_finite() && dt > 0.0) {
                    return Err(WalkError::invalid("dt", dt, "must be finite and > 0"));
                }
                if dt < MIN_DT {
                    return Err(WalkError::invalid("dt", dt, DT_TOO_SMALL));
                }
                if dt > MAX_DT {
                    return Err(WalkError::invalid("dt", dt, DT_TOO_LARGE));
                }
            }
        }
        Ok(())
    }
}

/// The rule of [`MIN_DT`] in messages.
pub(crate) const DT_TOO_SMALL: &str = "must be at least 1e-5 s";
/// The rule of [`MAX_DT`] in messages.
pub(crate) const DT_TOO_LARGE: &str = "must be at most 0.1 s";

/// When a run counts as a fall (checked at the end of every integrator step).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FallCriteria {
    /// The hip below this height above the stance foot (m) is a fall. `None`: half the
    /// model's stance-leg length (the stance leg more than 60° from the vertical).
    pub min_hip_height: Option<f64>,
    /// The torso tip below the hip (`|q3| > 90°`) is a fall.
    pub torso_below_hip: bool,
}

impl Default for FallCriteria {
    fn default() -> Self {
        FallCriteria {
            min_hip_height: None,
            torso_below_hip: true,
        }
    }
}

/// Configuration of a walk.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WalkConfig {
    /// Number of steps (impacts) to walk, ≥ 1.
    pub steps: usize,
    /// Integration method.
    pub integrator: Integrator,
    /// A step without impact after this long (s) is a failure (2 s, as the course defines a failure).
    pub step_timeout: f64,
    /// Ground height in the stance-foot frame (−0.01 m, report §3.3); the event is
    /// `z_swf − ground = 0`, crossed downwards.
    pub ground: f64,
    /// Actuator saturation |uᵢ| ≤ u_max (N·m), applied to every controller's output.
    pub u_max: f64,
    /// Fall detection.
    pub fall: FallCriteria,
    /// Record the trajectory at this output period (s), phase-relative (`t_step = k·period`
    /// within every step) plus the pre-impact state of each step. `None`: no samples (the
    /// fastest run). For the fixed-step methods it must be a whole multiple of `dt`.
    pub output_period: Option<f64>,
    /// A constant horizontal force on the hip (N, + forwards), the external perturbation of
    /// report §3.5.1; it enters the swing dynamics as `τ_ext = J_hip,xᵀ F`.
    pub hip_force: f64,
    /// Seconds over which the hip force rises linearly from 0 to `hip_force`, from the walk's
    /// start (0: at full strength from t = 0, a step onset).
    pub hip_force_ramp: f64,
    /// Noise added to the true post-impact state of every step (an impact that lands
    /// differently each time; `None`: none). The step records hold the perturbed state.
    pub impact_noise: Option<StateNoise>,
    /// An impulsive push at the hip in one step (`None`: none).
    pub push: Option<Push>,
    /// Ground whose height changes at every footfall (`None`: flat at `ground`).
    pub terrain: Option<Terrain>,
    /// Budget of right-hand-side evaluations of one swing phase, ≥ 1 (default
    /// [`PHASE_EVALUATIONS`]); a phase that would spend more ends the walk with
    /// [`Outcome::TooStiff`].
    pub phase_evaluations: usize,
}

impl Default for WalkConfig {
    fn default() -> Self {
        WalkConfig {
            steps: 30,
            integrator: Integrator::default(),
            step_timeout: 2.0,
            ground: -0.01,
            u_max: U_MAX,
            fall: FallCriteria::default(),
            output_period: None,
            hip_force: 0.0,
            hip_force_ramp: 0.0,
            impact_noise: None,
            push: None,
            terrain: None,
            phase_evaluations: PHASE_EVALUATIONS,
        }
    }
}

impl WalkConfig {
    /// Check every field (see [`WalkError`]), and that the walk's bounds hold (see
    /// [`crate::limits`]): at most [`MAX_STEPS`] steps, a fixed-step swing phase that fits
    /// the evaluation budget, and trajectory samples within [`MAX_SAMPLE_BYTES`].
    pub fn validate(&self) -> Result<(), WalkError> {
        if self.steps == 0 {
            return Err(WalkError::invalid("steps", 0.0, "must be at least 1"));
        }
        if self.steps > MAX_STEPS {
            return Err(WalkError::invalid(
                "steps",
                self.steps as f64,
                "must be at most 1000000",
            ));
        }
        self.integrator.validate()?;
        if self.phase_evaluations == 0 {
            return Err(WalkError::invalid(
                "phase_evaluations",
                0.0,
                "must be at least 1",
            ));
        }
        let pos = |name: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(WalkError::invalid(name, v, "must be finite and > 0"))
            }
        };
        pos("step_timeout", self.step_timeout)?;
        pos("u_max", self.u_max)?;
        if !self.ground.is_finite() {
            return Err(WalkError::invalid("ground", self.ground, "must be finite"));
        }
        if !self.hip_force.is_finite() {
            return Err(WalkError::invalid(
                "hip_force",
                self.hip_force,
                "must be finite",
            ));
        }
        if !(self.hip_force_ramp.is_finite() && self.hip_force_ramp >= 0.0) {
            return Err(WalkError::invalid(
                "hip_force_ramp",
                self.hip_force_ramp,
                "must be finite and >= 0",
            ));
        }
        if let Some(n) = &self.impact_noise {
            if n.check().is_err() {
                return Err(WalkError::invalid(
                    "impact_noise",
                    f64::NAN,
                    "needs finite σ >= 0 and a finite clip > 0",
                ));
            }
        }
        if let Some(p) = &self.push {
            if p.check().is_err() {
                return Err(WalkError::invalid(
                    "push",
                    p.impulse,
                    "needs a finite impulse, a step >= 1, a start >= 0 and a duration > 0",
                ));
            }
        }
        if let Some(g) = &self.terrain {
            if g.check().is_err() {
                return Err(WalkError::invalid(
                    "terrain",
                    g.amplitude,
                    "needs a finite amplitude >= 0",
                ));
            }
        }
        if let Some(h) = self.fall.min_hip_height {
            if !h.is_finite() {
                return Err(WalkError::invalid("min_hip_height", h, "must be finite"));
            }
        }
        if let Some(dt) = self.integrator.dt() {
            if self.fixed_phase_evaluations() > self.phase_evaluations as f64 {
                return Err(WalkError::invalid(
                    "dt",
                    dt,
                    "makes a swing phase as long as the step timeout need more evaluations \
                     than the phase budget (phase_evaluations)",
                ));
            }
        }
        if let Some(p) = self.output_period {
            pos("output_period", p)?;
            if let Some(dt) = self.integrator.dt() {
                let r = p / dt;
                if r.round() < 1.0 || (r - r.round()).abs() > 1e-9 * r {
                    return Err(WalkError::invalid(
                        "output_period",
                        p,
                        "must be a whole multiple of dt for a fixed-step integrator",
                    ));
                }
            }
            if self.sample_bytes_bound() > MAX_SAMPLE_BYTES as f64 {
                return Err(WalkError::invalid(
                    "output_period",
                    p,
                    "makes the trajectory samples of these steps need more than 4 GiB",
                ));
            }
        }
        Ok(())
    }

    /// Right-hand-side evaluations of a fixed-step swing phase that lasts to the step timeout
    /// (0 for the adaptive method, whose cost depends on the problem).
    fn fixed_phase_evaluations(&self) -> f64 {
        let per_step = match self.integrator {
            Integrator::Dopri { .. } => return 0.0,
            Integrator::Rk4 { .. } => FixedMethod::Rk4.rhs_per_step(),
            Integrator::SemiImplicit { .. } => FixedMethod::SemiImplicitEuler.rhs_per_step(),
            Integrator::Euler { .. } => FixedMethod::ExplicitEuler.rhs_per_step(),
        };
        let dt = self.integrator.dt().unwrap_or(f64::NAN);
        (self.step_timeout / dt).ceil() * per_step as f64
    }

    /// An upper bound on the memory that the walk's trajectory samples can take (bytes; 0
    /// without an output period), known before the walk: every swing phase, which lasts at
    /// most [`step_timeout`](Self::step_timeout), is sampled at most
    /// `⌊step_timeout / output_period⌋ + 1` times plus its pre-impact state, and the end of
    /// the run once, each sample taking `size_of::<Sample>()` bytes. [`validate`](Self::validate)
    /// refuses more than [`MAX_SAMPLE_BYTES`].
    pub fn sample_bytes_bound(&self) -> f64 {
        match self.output_period {
            None => 0.0,
            Some(p) => {
                let per_phase = (self.step_timeout / p).floor() + 2.0;
                (self.steps as f64 * per_phase + 1.0) * std::mem::size_of::<Sample>() as f64
            }
        }
    }

    /// The output period that [`WalkConfig::output_period`] should get for a requested
    /// `period`: for a fixed-step integrator, the nearest whole multiple of `dt` (at least `dt`).
    pub fn snap_output_period(&self, period: f64) -> f64 {
        match self.integrator.dt() {
            Some(dt) => (period / dt).round().max(1.0) * dt,
            None => period,
        }
    }
}

/// Invalid configuration (never a simulation failure: those are [`Outcome`]s).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum WalkError {
    /// A parameter out of its domain.
    #[error("invalid `{name}` = {value}: {reason}")]
    Invalid {
        /// Parameter name.
        name: &'static str,
        /// Offending value.
        value: f64,
        /// What was expected.
        reason: &'static str,
    },
    /// Rejected by the integrator.
    #[error(transparent)]
    Integrate(#[from] IntegrateError),
}

impl WalkError {
    fn invalid(name: &'static str, value: f64, reason: &'static str) -> Self {
        WalkError::Invalid {
            name,
            value,
            reason,
        }
    }
}

/// Why a run counts as a fall.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FallReason {
    /// The hip below [`FallCriteria::min_hip_height`].
    HipTooLow,
    /// The torso tip below the hip.
    TorsoBelowHip,
}

impl FallReason {
    /// A short description.
    pub fn describe(self) -> &'static str {
        match self {
            FallReason::HipTooLow => "the hip fell below the minimum height",
            FallReason::TorsoBelowHip => "the torso fell below the hip",
        }
    }
}

/// How a walk ended. `step` is the 1-based number of the step where it happened, `t` the
/// time since the start of the run.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Outcome {
    /// All requested steps walked.
    Completed {
        /// Steps walked.
        steps: usize,
    },
    /// The robot fell.
    Fell {
        /// Step number.
        step: usize,
        /// Time.
        t: f64,
        /// Criterion that fired.
        reason: FallReason,
    },
    /// Walking backwards: the swing foot landed behind (or at) the stance foot (step length
    /// ≤ 0), or the hip ended the step behind where it started it.
    Backward {
        /// Step number.
        step: usize,
        /// Impact time.
        t: f64,
        /// The step length.
        step_length: f64,
        /// How far the hip moved forward over the step (m).
        hip_advance: f64,
    },
    /// No impact within the step timeout.
    Timeout {
        /// Step number.
        step: usize,
        /// Time at the timeout.
        t: f64,
    },
    /// The state became non-finite (or the initial state was not finite).
    NonFinite {
        /// Step number.
        step: usize,
        /// Time of the last finite state.
        t: f64,
    },
    /// The impact map was singular at the pre-impact state.
    ImpactSingular {
        /// Step number.
        step: usize,
        /// Impact time.
        t: f64,
    },
    /// The adaptive step size fell below 10 ulp of t.
    StepTooSmall {
        /// Step number.
        step: usize,
        /// Time.
        t: f64,
    },
    /// The swing phase spent its budget of right-hand-side evaluations
    /// ([`WalkConfig::phase_evaluations`]) before the foot reached the ground: the problem is
    /// too stiff for the explicit integrators (e.g. huge controller gains).
    TooStiff {
        /// Step number.
        step: usize,
        /// Time reached.
        t: f64,
        /// Evaluations spent in the phase.
        evaluations: usize,
    },
}

impl Outcome {
    /// `true` for [`Outcome::Completed`].
    pub fn is_completed(&self) -> bool {
        matches!(self, Outcome::Completed { .. })
    }

    /// The step where the run failed, `None` if it completed.
    pub fn failed_step(&self) -> Option<usize> {
        match *self {
            Outcome::Completed { .. } => None,
            Outcome::Fell { step, .. }
            | Outcome::Backward { step, .. }
            | Outcome::Timeout { step, .. }
            | Outcome::NonFinite { step, .. }
            | Outcome::ImpactSingular { step, .. }
            | Outcome::StepTooSmall { step, .. }
            | Outcome::TooStiff { step, .. } => Some(step),
        }
    }

    /// Snake-case name of the variant (`completed`, `fell`, …).
    pub fn kind(&self) -> &'static str {
        match self {
            Outcome::Completed { .. } => "completed",
            Outcome::Fell { .. } => "fell",
            Outcome::Backward { .. } => "backward",
            Outcome::Timeout { .. } => "timeout",
            Outcome::NonFinite { .. } => "non_finite",
            Outcome::ImpactSingular { .. } => "impact_singular",
            Outcome::StepTooSmall { .. } => "step_too_small",
            Outcome::TooStiff { .. } => "too_stiff",
        }
    }
}

impl fmt::Display for Outcome {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Outcome::Completed { steps } => write!(f, "completed {steps} steps"),
            Outcome::Fell { step, t, reason } => {
                write!(
                    f,
                    "fell in step {step} at t = {t:.4} s: {}",
                    reason.describe()
                )
            }
            Outcome::Backward {
                step,
                t,
                step_length,
                hip_advance,
            } => write!(
                f,
                "walked backwards in step {step} at t = {t:.4} s (step length {step_length:.4} m, \
                 hip advanced {hip_advance:.4} m)"
            ),
            Outcome::Timeout { step, t } => {
                write!(
                    f,
                    "no impact in step {step} within the timeout (t = {t:.4} s)"
                )
            }
            Outcome::NonFinite { step, t } => {
                write!(f, "non-finite state in step {step} after t = {t:.4} s")
            }
            Outcome::ImpactSingular { step, t } => {
                write!(f, "singular impact map in step {step} at t = {t:.4} s")
            }
            Outcome::StepTooSmall { step, t } => {
                write!(
                    f,
                    "integrator step size collapsed in step {step} at t = {t:.4} s"
                )
            }
            Outcome::TooStiff {
                step,
                t,
                evaluations,
            } => write!(
                f,
                "too stiff in step {step} at t = {t:.4} s: the integrator spent its budget of \
                 {evaluations} right-hand-side evaluations for one swing phase"
            ),
        }
    }
}

/// One completed step: a swing phase ended by an impact.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StepRecord {
    /// 1-based step number.
    pub step: usize,
    /// Start time (s since the start of the run).
    pub t_start: f64,
    /// Step time: duration of the swing phase (s).
    pub duration: f64,
    /// Step length: `x_swf` at impact (m).
    pub length: f64,
    /// `length / duration` (m/s).
    pub velocity: f64,
    /// `1 / duration` (Hz).
    pub frequency: f64,
    /// Stance-foot position at the start of the step (m).
    pub r0: f64,
    /// State at the start of the step.
    pub x_start: [f64; 6],
    /// State just before the impact.
    pub x_minus: [f64; 6],
    /// State just after the impact (relabelled: the start of the next step).
    pub x_plus: [f64; 6],
    /// The step's contribution to the cost-of-transport numerator, the positive motor work
    /// `∫ max(0, u1(q̇1 − q̇3)) + max(0, u2(q̇2 − q̇3)) dt` (J).
    pub work: f64,
    /// Kinetic energy just before the impact (J).
    pub ke_minus: f64,
    /// Kinetic energy just after the impact (J).
    pub ke_plus: f64,
    /// Integrator steps taken in the swing phase (accepted).
    pub integrator_steps: usize,
}

impl StepRecord {
    /// Fraction of the kinetic energy lost at the impact.
    pub fn impact_loss(&self) -> f64 {
        1.0 - self.ke_plus / self.ke_minus
    }
}

/// One trajectory sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Time since the start of the run (s).
    pub t: f64,
    /// 1-based step number.
    pub step: usize,
    /// Time since the start of the step (s).
    pub t_step: f64,
    /// Stance-foot x position (m).
    pub r0: f64,
    /// State.
    pub x: State,
    /// Applied (saturated) torques.
    pub u: Vector2<f64>,
    /// Positive motor work since the start of the run (J).
    pub work: f64,
    /// `true` for the pre-impact state at the end of a step.
    pub pre_impact: bool,
}

/// The data of one run: outcome, per-step records, trajectory samples, counters.
#[derive(Debug, Clone, PartialEq)]
pub struct Walk {
    /// The model's name.
    pub model: &'static str,
    /// How the run ended.
    pub outcome: Outcome,
    /// Completed steps in order.
    pub steps: Vec<StepRecord>,
    /// Trajectory samples (empty unless [`WalkConfig::output_period`] is set).
    pub samples: Vec<Sample>,
    /// Integrator work counters, summed over the steps.
    pub stats: Stats,
    /// Time at the end of the run (s).
    pub t_end: f64,
    /// State at the end of the run (after the last impact, or where it failed).
    pub x_end: State,
    /// Stance-foot position at the end (m): the distance walked.
    pub r0_end: f64,
}

impl Walk {
    /// An empty record with capacity for `cfg`'s steps and samples.
    pub fn with_capacity(cfg: &WalkConfig) -> Self {
        let samples = match cfg.output_period {
            // ~0.5 s per step is typical; the buffer grows if needed (outside the loop).
            Some(p) => ((cfg.steps as f64 * 0.6 / p) as usize + 2 * cfg.steps + 1).min(1 << 24),
            None => 0,
        };
        Walk {
            model: "",
            outcome: Outcome::Completed { steps: 0 },
            steps: Vec::with_capacity(cfg.steps),
            samples: Vec::with_capacity(samples),
            stats: Stats::default(),
            t_end: 0.0,
            x_end: State::zeros(),
            r0_end: 0.0,
        }
    }

    /// Simulated time (s).
    pub fn duration(&self) -> f64 {
        self.t_end
    }

    /// Distance walked: the sum of the step lengths (m).
    pub fn distance(&self) -> f64 {
        self.steps.iter().map(|s| s.length).sum()
    }

    /// Total positive motor work (J), the cost-of-transport numerator over the completed steps.
    pub fn work(&self) -> f64 {
        self.steps.iter().map(|s| s.work).sum()
    }
}

/// The adaptive or fixed-step solver, built once.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Solver {
    Adaptive(Dopri5),
    Fixed(FixedStep),
}

/// A walking simulator for model `M` with a fixed configuration (immutable; see [`Walk`] for
/// the per-run data).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Walker<M: Model> {
    cfg: WalkConfig,
    solver: Solver,
    min_hip: f64,
    /// `|q1|` beyond which the hip is below `min_hip` (`acos(min_hip / l1)`).
    q1_limit: f64,
    _model: PhantomData<M>,
}

/// `x = (q, q̇)` of the augmented state.
#[inline(always)]
fn state_of(x: &Aug) -> State {
    State::new(x[0], x[1], x[2], x[3], x[4], x[5])
}

#[inline(always)]
fn aug_of(x: &State, w: f64) -> Aug {
    Aug::from([x[0], x[1], x[2], x[3], x[4], x[5], w])
}

#[inline(always)]
fn to_array(x: &State) -> [f64; 6] {
    [x[0], x[1], x[2], x[3], x[4], x[5]]
}

/// Instantaneous positive motor power `max(0, u1(q̇1 − q̇3)) + max(0, u2(q̇2 − q̇3))` (W).
#[inline(always)]
pub fn positive_power(x: &State, u: &Vector2<f64>) -> f64 {
    (u[0] * (x[3] - x[5])).max(0.0) + (u[1] * (x[4] - x[5])).max(0.0)
}

impl<M: Model> Walker<M> {
    /// A walker with configuration `cfg` (validated).
    pub fn new(cfg: WalkConfig) -> Result<Self, WalkError> {
        cfg.validate()?;
        let budget = cfg.phase_evaluations;
        let fixed = |method, dt| -> Result<Solver, WalkError> {
            Ok(Solver::Fixed(
                FixedStep::new(method, dt)?
                    .with_quadratures(1)
                    .with_max_evaluations(budget),
            ))
        };
        let solver = match cfg.integrator {
            Integrator::Dopri { rtol, atol } => Solver::Adaptive(
                Dopri5::new(rtol, atol)?
                    .with_quadratures(1)
                    .with_max_evaluations(budget),
            ),
            Integrator::Rk4 { dt } => fixed(FixedMethod::Rk4, dt)?,
            Integrator::SemiImplicit { dt } => fixed(FixedMethod::SemiImplicitEuler, dt)?,
            Integrator::Euler { dt } => fixed(FixedMethod::ExplicitEuler, dt)?,
        };
        let min_hip = cfg
            .fall
            .min_hip_height
            .unwrap_or(0.5 * M::PARAMS.lengths[0]);
        let ratio = min_hip / M::PARAMS.lengths[0];
        let q1_limit = if ratio >= 1.0 {
            0.0
        } else if ratio <= -1.0 {
            std::f64::consts::PI
        } else {
            ratio.acos()
        };
        Ok(Walker {
            cfg,
            solver,
            min_hip,
            q1_limit,
            _model: PhantomData,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &WalkConfig {
        &self.cfg
    }

    /// The fall criterion that `x` meets, if any.
    pub fn fall_reason(&self, x: &State) -> Option<FallReason> {
        let q = Vector3::new(x[0], x[1], x[2]);
        let p = M::points(&Trig::new(&q));
        let hip = p[point::HIP][1];
        if hip < self.min_hip {
            return Some(FallReason::HipTooLow);
        }
        if self.cfg.fall.torso_below_hip && p[point::TORSO][1] < hip {
            return Some(FallReason::TorsoBelowHip);
        }
        None
    }

    /// Cheap pre-check of [`Walker::fall_reason`] without trigonometry, run after every
    /// integrator step: `|q1|` beyond `acos(min_hip / l1)` or `|q3|` beyond 90° (exact for
    /// angles within ±π, which a run leaves only after one of them has fired).
    #[inline(always)]
    fn may_have_fallen(&self, x: &Aug) -> bool {
        x[0].abs() > self.q1_limit
            || (self.cfg.fall.torso_below_hip && x[2].abs() > std::f64::consts::FRAC_PI_2)
            || x[0].abs() > std::f64::consts::PI
    }

    /// Walk from `x0` with `controller`; returns the run's data.
    pub fn run<C: Controller>(&self, x0: &State, controller: &mut C) -> Walk {
        let mut walk = Walk::with_capacity(&self.cfg);
        self.run_into(x0, controller, &mut walk);
        walk
    }

    /// Walk from `x0` with `controller` into `walk` (cleared first; its buffers are reused).
    pub fn run_into<C: Controller>(&self, x0: &State, controller: &mut C, walk: &mut Walk) {
        walk.model = M::NAME;
        walk.steps.clear();
        walk.samples.clear();
        walk.stats = Stats::default();
        walk.t_end = 0.0;
        walk.x_end = *x0;
        walk.r0_end = 0.0;
        walk.outcome = self.walk(x0, controller, walk);
    }

    fn walk<C: Controller>(&self, x0: &State, ctrl: &mut C, walk: &mut Walk) -> Outcome {
        if !x0.iter().all(|v| v.is_finite()) {
            return Outcome::NonFinite { step: 1, t: 0.0 };
        }
        if let Some(reason) = self.fall_reason(x0) {
            return Outcome::Fell {
                step: 1,
                t: 0.0,
                reason,
            };
        }
        let cfg = &self.cfg;
        ctrl.reset(0, x0);
        let mut x = *x0;
        let mut t = 0.0;
        let mut r0 = 0.0;
        let mut work_total = 0.0;
        for k in 0..cfg.steps {
            let step = k + 1;
            let first_sample = walk.samples.len();
            let (sol, held) = match ctrl.period(k) {
                None => {
                    let sol = self.phase(k, &x, ctrl, t, r0, work_total, &mut walk.samples);
                    // Torques at the samples of this phase (see the Controller contract).
                    for s in &mut walk.samples[first_sample..] {
                        s.u = saturate(ctrl.control(s.t_step, &s.x, k), cfg.u_max);
                    }
                    (sol, None)
                }
                Some(h) => {
                    let (sol, u) =
                        self.sampled_phase(k, &x, ctrl, h, t, r0, work_total, &mut walk.samples);
                    (sol, Some(u))
                }
            };
            add_stats(&mut walk.stats, &sol.stats);
            let x_end = state_of(&sol.x);
            let t_end = t + sol.t;
            walk.t_end = t_end;
            walk.x_end = x_end;
            match sol.outcome {
                IntOutcome::Event { .. } => {}
                IntOutcome::Completed => return Outcome::Timeout { step, t: t_end },
                IntOutcome::Aborted => {
                    let reason = self.fall_reason(&x_end).unwrap_or(FallReason::HipTooLow);
                    return Outcome::Fell {
                        step,
                        t: t_end,
                        reason,
                    };
                }
                IntOutcome::NonFinite { .. } => return Outcome::NonFinite { step, t: t_end },
                IntOutcome::StepTooSmall => return Outcome::StepTooSmall { step, t: t_end },
                IntOutcome::BudgetExhausted => {
                    return Outcome::TooStiff {
                        step,
                        t: t_end,
                        evaluations: sol.stats.n_rhs,
                    }
                }
            }
            // Impact.
            let q_minus = Vector3::new(x_end[0], x_end[1], x_end[2]);
            let dq_minus = Vector3::new(x_end[3], x_end[4], x_end[5]);
            let u_minus = match held {
                Some(u) => u,
                None => saturate(ctrl.control(sol.t, &x_end, k), cfg.u_max),
            };
            if self.cfg.output_period.is_some() {
                walk.samples.push(Sample {
                    t: t_end,
                    step,
                    t_step: sol.t,
                    r0,
                    x: x_end,
                    u: u_minus,
                    work: work_total + sol.x[6],
                    pre_impact: true,
                });
            }
            let tr = Trig::new(&q_minus);
            let length = M::swing_foot(&tr)[0];
            let hip_x = |q: &Vector3<f64>| M::points(&Trig::new(q))[point::HIP][0];
            let hip_advance = hip_x(&q_minus) - hip_x(&Vector3::new(x[0], x[1], x[2]));
            if length <= 0.0 || hip_advance <= 0.0 {
                return Outcome::Backward {
                    step,
                    t: t_end,
                    step_length: length,
                    hip_advance,
                };
            }
            let Some(imp) = impact::<M>(&q_minus, &dq_minus) else {
                return Outcome::ImpactSingular { step, t: t_end };
            };
            let mut x_plus = State::new(
                imp.q_plus[0],
                imp.q_plus[1],
                imp.q_plus[2],
                imp.dq_plus[0],
                imp.dq_plus[1],
                imp.dq_plus[2],
            );
            if let Some(n) = &cfg.impact_noise {
                x_plus += n.impact_sample(step);
            }
            let work = sol.x[6];
            walk.steps.push(StepRecord {
                step,
                t_start: t,
                duration: sol.t,
                length,
                velocity: length / sol.t,
                frequency: 1.0 / sol.t,
                r0,
                x_start: to_array(&x),
                x_minus: to_array(&x_end),
                x_plus: to_array(&x_plus),
                work,
                ke_minus: M::kinetic_energy(&tr, &dq_minus),
                ke_plus: M::kinetic_energy(&tr.relabelled(), &imp.dq_plus),
                integrator_steps: sol.stats.n_accepted,
            });
            work_total += work;
            r0 += length;
            t = t_end;
            x = x_plus;
            walk.x_end = x;
            walk.r0_end = r0;
            ctrl.on_impact(step, &x);
        }
        // The final post-impact state closes the trajectory.
        if self.cfg.output_period.is_some() {
            walk.samples.push(Sample {
                t,
                step: cfg.steps + 1,
                t_step: 0.0,
                r0,
                x,
                u: saturate(ctrl.control(0.0, &x, cfg.steps), cfg.u_max),
                work: work_total,
                pre_impact: false,
            });
        }
        Outcome::Completed { steps: cfg.steps }
    }

    /// Integrate the swing phase of step `k` (0-based) from `x`.
    #[allow(clippy::too_many_arguments)]
    #[inline]
    fn phase<C: Controller>(
        &self,
        k: usize,
        x: &State,
        ctrl: &mut C,
        t_start: f64,
        r0: f64,
        work_before: f64,
        samples: &mut Vec<Sample>,
    ) -> Solution<7> {
        let cfg = &self.cfg;
        let u_max = cfg.u_max;
        let push = cfg.push.filter(|p| p.step == k + 1);
        let ground = cfg.ground + cfg.terrain.map_or(0.0, |g| g.rise(k + 1));
        let events = event(
            move |_t, x: &Aug| {
                let q = Vector3::new(x[0], x[1], x[2]);
                M::swing_foot(&Trig::new(&q))[1] - ground
            },
            Direction::Falling,
            true,
        );
        let abort =
            |_t: f64, x: &Aug| self.may_have_fallen(x) && self.fall_reason(&state_of(x)).is_some();
        let hooks = Hooks::new().events(events).abort(abort);
        let x0 = aug_of(x, 0.0);
        // A step with a push or a rising hip force has a right-hand side of its own, so that
        // every other step runs the plain one.
        let ramp = (cfg.hip_force != 0.0 && t_start < cfg.hip_force_ramp).then_some(Ramp {
            t_start,
            duration: cfg.hip_force_ramp,
            force: cfg.hip_force,
        });
        macro_rules! solve_with {
            ($hooks:expr) => {
                if push.is_none() && ramp.is_none() {
                    self.solve(
                        SwingRhs::<M, C, NoPush> {
                            ctrl,
                            step: k,
                            u_max,
                            hip_force: cfg.hip_force,
                            push: NoPush,
                            _model: PhantomData,
                        },
                        x0,
                        $hooks,
                    )
                } else {
                    self.solve(
                        SwingRhs::<M, C, Extra> {
                            ctrl,
                            step: k,
                            u_max,
                            hip_force: cfg.hip_force,
                            push: Extra { push, ramp },
                            _model: PhantomData,
                        },
                        x0,
                        $hooks,
                    )
                }
            };
        }
        let result = match cfg.output_period {
            None => solve_with!(hooks),
            Some(period) => {
                let step = k + 1;
                let observer = |t: f64, x: &Aug| {
                    samples.push(Sample {
                        t: t_start + t,
                        step,
                        t_step: t,
                        r0,
                        x: state_of(x),
                        u: Vector2::zeros(),
                        work: work_before + x[6],
                        pre_impact: false,
                    })
                };
                solve_with!(hooks.observe(period, observer))
            }
        };
        // The configuration was validated in `new`, so the integrators accept it.
        result.unwrap_or_else(|_| Solution {
            t: 0.0,
            x: x0,
            outcome: IntOutcome::StepTooSmall,
            last_event: None,
            n_events: 0,
            stats: Stats::default(),
        })
    }

    /// Integrate the swing phase of step `k` (0-based) from `x` under a sampled-data
    /// controller of period `h`: the phase is integrated in segments that end at the ticks
    /// `j·h` and at the output times, the controller is called once at each tick with the
    /// state there, and its torque is held until the next tick (zero-order hold). Returns the
    /// phase's solution and the torque held at its end.
    #[allow(clippy::too_many_arguments)]
    fn sampled_phase<C: Controller>(
        &self,
        k: usize,
        x: &State,
        ctrl: &mut C,
        h: f64,
        t_start: f64,
        r0: f64,
        work_before: f64,
        samples: &mut Vec<Sample>,
    ) -> (Solution<7>, Vector2<f64>) {
        let cfg = &self.cfg;
        let u_max = cfg.u_max;
        let step = k + 1;
        let push = cfg.push.filter(|p| p.step == step);
        let ground = cfg.ground + cfg.terrain.map_or(0.0, |g| g.rise(step));
        let ramp = (cfg.hip_force != 0.0 && t_start < cfg.hip_force_ramp).then_some(Ramp {
            t_start,
            duration: cfg.hip_force_ramp,
            force: cfg.hip_force,
        });
        let t_end = cfg.step_timeout;
        // A tick or an output time within this of a segment's end falls on it.
        let slack = |period: f64| 1e-9 * period;
        let mut t = 0.0;
        let mut xa = aug_of(x, 0.0);
        let mut stats = Stats::default();
        let mut u = Vector2::zeros();
        let (mut tick, mut out) = (0usize, 0usize);
        let end = |t: f64, x: Aug, outcome: IntOutcome, stats: Stats| Solution {
            t,
            x,
            outcome,
            last_event: None,
            n_events: 0,
            stats,
        };
        loop {
            if t >= tick as f64 * h - slack(h) {
                u = saturate(ctrl.control(t, &state_of(&xa), k), u_max);
                tick += 1;
            }
            if let Some(p) = cfg.output_period {
                if t >= out as f64 * p - slack(p) {
                    samples.push(Sample {
                        t: t_start + t,
                        step,
                        t_step: t,
                        r0,
                        x: state_of(&xa),
                        u,
                        work: work_before + xa[6],
                        pre_impact: false,
                    });
                    out += 1;
                }
            }
            if t >= t_end {
                return (end(t, xa, IntOutcome::Completed, stats), u);
            }
            let next_out = cfg.output_period.map_or(f64::INFINITY, |p| out as f64 * p);
            let stop = (tick as f64 * h).min(next_out).min(t_end);
            let Some(budget) = cfg
                .phase_evaluations
                .checked_sub(stats.n_rhs)
                .filter(|&b| b > 0)
            else {
                return (end(t, xa, IntOutcome::BudgetExhausted, stats), u);
            };
            let events = event(
                move |_t, x: &Aug| {
                    let q = Vector3::new(x[0], x[1], x[2]);
                    M::swing_foot(&Trig::new(&q))[1] - ground
                },
                Direction::Falling,
                true,
            );
            let abort = |_t: f64, x: &Aug| {
                self.may_have_fallen(x) && self.fall_reason(&state_of(x)).is_some()
            };
            let hooks = Hooks::new().events(events).abort(abort);
            let mut held = Held(u);
            macro_rules! segment {
                ($push:expr, $P:ty) => {
                    self.solve_segment(
                        SwingRhs::<M, Held, $P> {
                            ctrl: &mut held,
                            step: k,
                            u_max,
                            hip_force: cfg.hip_force,
                            push: $push,
                            _model: PhantomData,
                        },
                        t,
                        xa,
                        stop,
                        hooks,
                        budget,
                    )
                };
            }
            let result = if push.is_none() && ramp.is_none() {
                segment!(NoPush, NoPush)
            } else {
                segment!(Extra { push, ramp }, Extra)
            };
            // The configuration was validated in `new`, so the integrators accept it.
            let Ok(sol) = result else {
                return (end(t, xa, IntOutcome::StepTooSmall, stats), u);
            };
            add_stats(&mut stats, &sol.stats);
            match sol.outcome {
                IntOutcome::Completed => {
                    t = stop;
                    xa = sol.x;
                }
                outcome => return (end(sol.t, sol.x, outcome, stats), u),
            }
        }
    }

    /// One segment `[t0, t_end]` of a sampled phase, with at most `budget` evaluations.
    #[inline]
    fn solve_segment<F, E, A>(
        &self,
        rhs: F,
        t0: f64,
        x0: Aug,
        t_end: f64,
        hooks: Hooks<E, A>,
        budget: usize,
    ) -> Result<Solution<7>, IntegrateError>
    where
        F: Rhs<7>,
        E: EventSet<7, 1>,
        A: AbortCheck<7>,
    {
        match &self.solver {
            Solver::Adaptive(s) => s
                .with_max_evaluations(budget)
                .solve(rhs, t0, x0, t_end, hooks),
            Solver::Fixed(s) => s
                .with_max_evaluations(budget)
                .solve(rhs, t0, x0, t_end, hooks),
        }
    }

    #[inline]
    fn solve<F, E, A, O>(
        &self,
        rhs: F,
        x0: Aug,
        hooks: Hooks<E, A, O>,
    ) -> Result<Solution<7>, IntegrateError>
    where
        F: Rhs<7>,
        E: EventSet<7, 1>,
        A: AbortCheck<7>,
        O: Observer<7>,
    {
        let t_end = self.cfg.step_timeout;
        match &self.solver {
            Solver::Adaptive(s) => s.solve(rhs, 0.0, x0, t_end, hooks),
            Solver::Fixed(s) => s.solve(rhs, 0.0, x0, t_end, hooks),
        }
    }
}

/// The swing-phase right-hand side `(q̇, q̈(q, q̇, u), p)` with `u = sat(controller)` and `p`
/// the positive motor power. A struct rather than a closure so that it is always inlined into
/// the integrator's stages.
struct SwingRhs<'a, M, C, P> {
    ctrl: &'a mut C,
    step: usize,
    u_max: f64,
    hip_force: f64,
    /// The push or rising force of this step ([`NoPush`] in every other).
    push: P,
    _model: PhantomData<M>,
}

/// The torque a sampled-data controller holds between its ticks.
struct Held(Vector2<f64>);

impl Controller for Held {
    #[inline(always)]
    fn control(&mut self, _t: f64, _x: &State, _step: usize) -> Vector2<f64> {
        self.0
    }
}

/// A horizontal force at the hip that depends on the time within a step.
trait PushForce {
    /// The force (N) at `t` of step `step` (1-based).
    fn at(&self, step: usize, t: f64) -> f64;
}

/// No push: the force is 0 and folds away.
struct NoPush;

impl PushForce for NoPush {
    #[inline(always)]
    fn at(&self, _step: usize, _t: f64) -> f64 {
        0.0
    }
}

/// The hip force's shortfall while it rises: `F·(min(1, (t₀ + t)/duration) − 1)` at `t` into a
/// step that started at `t₀`.
#[derive(Clone, Copy)]
struct Ramp {
    t_start: f64,
    duration: f64,
    force: f64,
}

/// The extra force of a step with a push, a rising hip force, or both.
struct Extra {
    push: Option<Push>,
    ramp: Option<Ramp>,
}

impl PushForce for Extra {
    #[inline(always)]
    fn at(&self, step: usize, t: f64) -> f64 {
        let push = self.push.map_or(0.0, |p| p.force(step, t));
        let ramp = self.ramp.map_or(0.0, |r| {
            r.force * (((r.t_start + t) / r.duration).min(1.0) - 1.0)
        });
        push + ramp
    }
}

impl<M: Model, C: Controller, P: PushForce> Rhs<7> for SwingRhs<'_, M, C, P> {
    #[inline(always)]
    fn eval(&mut self, t: f64, x: &Aug) -> Aug {
        let s = state_of(x);
        let u = saturate(self.ctrl.control(t, &s, self.step), self.u_max);
        let q = Vector3::new(x[0], x[1], x[2]);
        let dq = Vector3::new(x[3], x[4], x[5]);
        let force = self.hip_force + self.push.at(self.step + 1, t);
        let ddq = if force == 0.0 {
            swing_dynamics::<M>(&q, &dq, &u)
        } else {
            let tr = Trig::new(&q);
            let (m, h) = M::mass_and_bias(&tr, &dq);
            let j = M::point_jacobians(&tr)[point::HIP];
            let tau = torque(&u) + j.row(0).transpose() * force;
            solve_symmetric_adjugate(&m, &(tau - h))
        };
        Aug::from([
            x[3],
            x[4],
            x[5],
            ddq[0],
            ddq[1],
            ddq[2],
            positive_power(&s, &u),
        ])
    }
}

/// Forward dynamics for the integrator: the library's latency-optimised form.
pub use biped_dynamics::dynamics::forward_dynamics_low_latency as swing_dynamics;

fn add_stats(acc: &mut Stats, s: &Stats) {
    acc.n_rhs += s.n_rhs;
    acc.n_accepted += s.n_accepted;
    acc.n_rejected += s.n_rejected;
    acc.n_event_evals += s.n_event_evals;
}

/// Walk `x0` with `controller` on model `M` under `cfg`: [`Walker::new`] then [`Walker::run`].
pub fn walk<M: Model, C: Controller>(
    cfg: WalkConfig,
    x0: &State,
    controller: &mut C,
) -> Result<Walk, WalkError> {
    Ok(Walker::<M>::new(cfg)?.run(x0, controller))
}
