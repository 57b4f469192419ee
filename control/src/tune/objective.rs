//! The tuning objective of report eq 35: `F(Φ) = w1·|ε − ε_d| + w2·CoT`, over a walk of
//! `N` steps with the standard controller, and [`FAILURE`] (1000) for a failed walk.
//!
//! Φ is the 11-vector `(q0, q̇0, k1P, k2P, k1D, k2D, α)` ([`Phi`], names in [`PHI_NAMES`]).
//! ε is the steady value of the [`Criterion`] as `biped walk` reports it
//! ([`Metrics::of`]: the mean over the last [`STEADY_WINDOW`](biped_sim::STEADY_WINDOW) = 10
//! steps, all of them for shorter walks), and CoT the cost of transport of the whole run
//! (the course's metrics). So a parameters file written by the tuner and replayed by
//! `biped walk --params FILE` for the same number of steps reports exactly the tuned ε.
//!
//! Optionally a limit-cycle term `w_c·‖x0 − x⁺₁‖` (the Euclidean norm of the difference
//! between the initial state and the state after the first impact) pulls x0 onto the periodic
//! gait, so that the walk is steady from the first step.
//!
//! **At the fixed point** ([`ObjectiveSpec::fixed_point`], the default of `biped tune`): a
//! gait is judged by its limit cycle, not by its transient. The walk from x0 serves to reach
//! the cycle; ε and the CoT are those of its **last** step, and the periodicity residual
//! `‖x⁺_N − x⁺_{N−1}‖` (zero on a period-1 cycle) is added with weight
//! [`PERIODICITY_WEIGHT`], so the optimum is a gait that has settled on its cycle by step N.
//! [`fixed_point_of`] then solves `x* = P(x*)` for the tuned gains by Newton's method, and the
//! tuner writes x* as the file's q0, q̇0: the replay walks at the tuned ε from its first step.
//! With [`ObjectiveSpec::rho_weight`] `w_ρ > 0` the term `w_ρ·ρ` (ρ the spectral radius of
//! the step map's Jacobian at the walk's end, the report's suggestion) asks for a gait that
//! is stable with margin.

use std::cell::RefCell;

use biped_dynamics::Model;
use biped_sim::params::Criterion;
use biped_sim::walk::WalkError;
use biped_sim::{
    ControllerParams, Integrator, Metrics, Outcome, StandardController, Walk, WalkConfig,
    WalkParams, Walker,
};
use serde::{Deserialize, Serialize};

use crate::limits::MAX_TUNE_STEPS;
use crate::poincare::{
    fixed_point, spectral_radius, FixedPoint, NewtonSettings, StepMap, WalkerMap,
};

/// The objective value of a failed walk (fall, backward walk, timeout, non-finite state, …),
/// as in the report (§2.6.1).
pub const FAILURE: f64 = 1000.0;

/// Weight of the periodicity residual `‖x⁺_N − x⁺_{N−1}‖` at the fixed point (per unit of
/// the state's Euclidean norm; 1e-3 of residual weighs as 1e-3/3 of |ε − ε_d|).
pub const PERIODICITY_WEIGHT: f64 = 1.0;

/// Number of tuned parameters.
pub const N_PHI: usize = 11;

/// The tuned parameters `(q1, q2, q3, q̇1, q̇2, q̇3, k1P, k2P, k1D, k2D, α)`.
pub type Phi = [f64; N_PHI];

/// Names of the entries of [`Phi`], as in the parameters file (`q0[0]`, …, `controller.alpha`).
pub const PHI_NAMES: [&str; N_PHI] = [
    "q0[0]",
    "q0[1]",
    "q0[2]",
    "dq0[0]",
    "dq0[1]",
    "dq0[2]",
    "controller.kp1",
    "controller.kp2",
    "controller.kd1",
    "controller.kd2",
    "controller.alpha",
];

/// Φ of a parameter set.
pub fn phi_of(p: &WalkParams) -> Phi {
    let g = p.controller.standard_gains().to_table();
    [
        p.q0[0], p.q0[1], p.q0[2], p.dq0[0], p.dq0[1], p.dq0[2], g[0], g[1], g[2], g[3], g[4],
    ]
}

/// The parameter set of Φ (no name or optional settings).
pub fn params_of(phi: &Phi) -> WalkParams {
    WalkParams::new(
        [phi[0], phi[1], phi[2]],
        [phi[3], phi[4], phi[5]],
        ControllerParams::standard([phi[6], phi[7], phi[8], phi[9], phi[10]]),
    )
}

/// The criterion named `velocity`, `frequency` or `step-length` (also `step_length`).
pub fn criterion_from_name(name: &str) -> Option<Criterion> {
    match name {
        "velocity" => Some(Criterion::Velocity),
        "frequency" => Some(Criterion::Frequency),
        "step-length" | "step_length" => Some(Criterion::StepLength),
        _ => None,
    }
}

/// The names accepted by [`criterion_from_name`].
pub const CRITERION_NAMES: [&str; 3] = ["velocity", "step-length", "frequency"];

/// What the objective measures and how it weighs it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ObjectiveSpec {
    /// ε: the steady quantity tuned.
    pub criterion: Criterion,
    /// ε_d, the target (m/s, Hz or m).
    pub target: f64,
    /// w1, the weight of `|ε − ε_d|` (report: 3).
    pub w1: f64,
    /// w2, the weight of the cost of transport (report: 0.001).
    pub w2: f64,
    /// Weight of the first-step limit-cycle residual `‖x0 − x⁺₁‖` (0: not used).
    pub cycle_weight: f64,
    /// Judge the gait at its fixed point: ε and CoT of the last step plus the periodicity
    /// residual (module docs). Needs at least 2 steps.
    #[serde(default)]
    pub fixed_point: bool,
    /// Weight `w_ρ` of the step map's spectral radius at the walk's end (0: not used; needs
    /// `fixed_point`).
    #[serde(default)]
    pub rho_weight: f64,
    /// Steps of the walk.
    pub steps: usize,
    /// Integrator of the walk (default: `biped walk`'s, dopri rtol 1e-8, atol 1e-10).
    pub integrator: Integrator,
    /// A constant horizontal hip force (N, + forwards) the gait is tuned under (report §3.5.1;
    /// 0: none).
    #[serde(default, skip_serializing_if = "is_zero")]
    pub hip_force: f64,
}

fn is_zero(v: &f64) -> bool {
    *v == 0.0
}

impl ObjectiveSpec {
    /// Report eq 35 with its weights (w1 = 3, w2 = 0.001), no cycle term, 10 steps.
    pub fn new(criterion: Criterion, target: f64) -> Self {
        ObjectiveSpec {
            criterion,
            target,
            w1: 3.0,
            w2: 0.001,
            cycle_weight: 0.0,
            fixed_point: false,
            rho_weight: 0.0,
            steps: 10,
            integrator: Integrator::default(),
            hip_force: 0.0,
        }
    }

    /// The same with `steps` steps.
    pub fn with_steps(mut self, steps: usize) -> Self {
        self.steps = steps;
        self
    }

    /// Check the values; `Err((field, message))`.
    pub fn check(&self) -> Result<(), (&'static str, String)> {
        if !(self.target.is_finite() && self.target > 0.0) {
            return Err((
                "target",
                format!("must be a finite number > 0, got {}", self.target),
            ));
        }
        for (name, v) in [
            ("w1", self.w1),
            ("w2", self.w2),
            ("cycle_weight", self.cycle_weight),
            ("rho_weight", self.rho_weight),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err((name, format!("must be a finite number >= 0, got {v}")));
            }
        }
        if !self.hip_force.is_finite() {
            return Err((
                "hip_force",
                format!("must be a finite number, got {}", self.hip_force),
            ));
        }
        if self.steps == 0 {
            return Err(("steps", "must be at least 1".into()));
        }
        if self.steps > MAX_TUNE_STEPS {
            return Err(("steps", format!("must be at most {MAX_TUNE_STEPS}")));
        }
        if self.fixed_point && self.steps < 2 {
            return Err((
                "steps",
                "must be at least 2 at the fixed point (the periodicity residual compares the \
                 last two steps)"
                    .into(),
            ));
        }
        if self.rho_weight > 0.0 && !self.fixed_point {
            return Err((
                "rho_weight",
                "needs the evaluation at the fixed point".into(),
            ));
        }
        Ok(())
    }
}

/// One evaluation of the objective.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Evaluation {
    /// F(Φ).
    pub value: f64,
    /// ε, the steady criterion (NaN when no step was completed).
    pub achieved: f64,
    /// Cost of transport of the run (J/m, NaN when no step was completed).
    pub cot: f64,
    /// ‖x0 − x⁺₁‖ (NaN when the first step failed).
    pub cycle_residual: f64,
    /// `‖x⁺_N − x⁺_{N−1}‖`, the last step's distance from a period-1 cycle (NaN for fewer
    /// than 2 steps).
    pub periodicity_residual: f64,
    /// Spectral radius of the step map at the walk's end (NaN unless `rho_weight > 0`).
    pub spectral_radius: f64,
    /// How the walk ended.
    pub outcome: Outcome,
    /// The state at the end of the walk: after its last impact when it completed. A walk
    /// that has settled on its gait ends on the gait's post-impact state, a start point with
    /// no transient.
    pub x_end: [f64; 6],
}

impl Evaluation {
    /// `true` when the walk completed its steps.
    pub fn completed(&self) -> bool {
        self.outcome.is_completed()
    }

    /// `(ε − ε_d) / ε_d`.
    pub fn relative_error(&self, target: f64) -> f64 {
        (self.achieved - target) / target
    }
}

/// The objective `F` of a spec on model `M`; evaluation reuses a walk buffer.
#[derive(Debug)]
pub struct Objective<M: Model> {
    spec: ObjectiveSpec,
    walker: Walker<M>,
    buffer: RefCell<Walk>,
    // The step map whose Jacobian gives ρ (with `rho_weight > 0`), made at its first use; its
    // controller is replaced per evaluation.
    step_map: RefCell<Option<WalkerMap<M, StandardController>>>,
}

impl<M: Model> Clone for Objective<M> {
    fn clone(&self) -> Self {
        Objective::new(self.spec).expect("a checked spec")
    }
}

/// A spec or walk configuration that cannot be used.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ObjectiveError {
    /// A field of the spec out of its domain.
    #[error("objective: `{field}` {message}")]
    Invalid {
        /// Field of [`ObjectiveSpec`].
        field: &'static str,
        /// What is wrong.
        message: String,
    },
    /// The walk configuration was rejected.
    #[error("objective: {0}")]
    Walk(#[from] WalkError),
}

impl<M: Model> Objective<M> {
    /// The objective of `spec` (checked).
    pub fn new(spec: ObjectiveSpec) -> Result<Self, ObjectiveError> {
        spec.check()
            .map_err(|(field, message)| ObjectiveError::Invalid { field, message })?;
        let cfg = WalkConfig {
            steps: spec.steps,
            integrator: spec.integrator,
            hip_force: spec.hip_force,
            ..WalkConfig::default()
        };
        let walker = Walker::<M>::new(cfg)?;
        Ok(Objective {
            spec,
            walker,
            buffer: RefCell::new(Walk::with_capacity(&cfg)),
            step_map: RefCell::new(None),
        })
    }

    /// The spec.
    pub fn spec(&self) -> &ObjectiveSpec {
        &self.spec
    }

    /// The same objective with another target.
    pub fn with_target(&self, target: f64) -> Result<Self, ObjectiveError> {
        Objective::new(ObjectiveSpec {
            target,
            ..self.spec
        })
    }

    /// Walk with Φ and score the walk.
    pub fn evaluate(&self, phi: &Phi) -> Evaluation {
        let p = params_of(phi);
        let mut walk = self.buffer.borrow_mut();
        let mut ctrl = p.controller.build();
        self.walker.run_into(&p.x0(), &mut ctrl, &mut walk);
        let mut e = self.score(&p, &walk);
        if self.spec.rho_weight > 0.0 && e.value < FAILURE {
            let rho = self.spectral_radius_at(&p, &walk.x_end);
            e.spectral_radius = rho;
            e.value += self.spec.rho_weight * rho;
            if !e.value.is_finite() {
                e.value = FAILURE;
            }
        }
        e
    }

    /// ρ of the step map of `p`'s gains at `x` (NaN when a step of the Jacobian fails).
    fn spectral_radius_at(&self, p: &WalkParams, x: &nalgebra::Vector6<f64>) -> f64 {
        let mut slot = self.step_map.borrow_mut();
        let map = match slot.as_mut() {
            Some(map) => {
                *map.controller_mut() = p.controller.build();
                map
            }
            None => match WalkerMap::<M, _>::new(*self.walker.config(), p.controller.build()) {
                Ok(map) => slot.insert(map),
                Err(_) => return f64::NAN,
            },
        };
        map.jacobian(x, crate::poincare::REL_STEP)
            .map_or(f64::NAN, |l| spectral_radius(&l.a))
    }

    /// Walk with a parameter set (its q0, q̇0 and gains; its own steps and integrator are
    /// ignored) and score the walk.
    pub fn evaluate_params(&self, p: &WalkParams) -> Evaluation {
        self.evaluate(&phi_of(p))
    }

    /// The score of a finished walk.
    fn score(&self, p: &WalkParams, walk: &Walk) -> Evaluation {
        let s = &self.spec;
        let cycle_residual = walk.steps.first().map_or(f64::NAN, |first| {
            let x0 = p.x0();
            (0..6)
                .map(|i| (x0[i] - first.x_plus[i]).powi(2))
                .sum::<f64>()
                .sqrt()
        });
        let n = walk.steps.len();
        let periodicity_residual = if n >= 2 {
            let (a, b) = (&walk.steps[n - 1].x_plus, &walk.steps[n - 2].x_plus);
            (0..6).map(|i| (a[i] - b[i]).powi(2)).sum::<f64>().sqrt()
        } else {
            f64::NAN
        };
        let (achieved, cot) = if walk.steps.is_empty() {
            (f64::NAN, f64::NAN)
        } else if s.fixed_point {
            let m = Metrics::with_window(walk, 1);
            (s.criterion.measure(&m), m.steady.cot)
        } else {
            let m = Metrics::of(walk);
            (s.criterion.measure(&m), m.cot)
        };
        let mut value = s.w1 * (achieved - s.target).abs() + s.w2 * cot;
        if s.cycle_weight > 0.0 {
            value += s.cycle_weight * cycle_residual;
        }
        if s.fixed_point {
            value += PERIODICITY_WEIGHT * periodicity_residual;
        }
        if !walk.outcome.is_completed() || !value.is_finite() {
            value = FAILURE;
        }
        Evaluation {
            value,
            achieved,
            cot,
            cycle_residual,
            periodicity_residual,
            spectral_radius: f64::NAN,
            outcome: walk.outcome,
            x_end: std::array::from_fn(|i| walk.x_end[i]),
        }
    }
}

/// The fixed point `x* = P(x*)` of the step map of `phi`'s gains under `spec`'s integrator,
/// by Newton's method from `start` (e.g. a tuned walk's last post-impact state); `None` when
/// a step of the map fails. The result's [`FixedPoint::converged`] says whether
/// `‖P(x*) − x*‖ ≤ 1e-9`.
pub fn fixed_point_of<M: Model>(
    spec: &ObjectiveSpec,
    phi: &Phi,
    start: &[f64; 6],
) -> Option<FixedPoint> {
    let p = params_of(phi);
    let cfg = WalkConfig {
        integrator: spec.integrator,
        hip_force: spec.hip_force,
        ..WalkConfig::default()
    };
    let mut map = WalkerMap::<M, _>::new(cfg, p.controller.build()).ok()?;
    fixed_point(
        &mut map,
        &nalgebra::Vector6::from(*start),
        &NewtonSettings::default(),
    )
    .ok()
}
