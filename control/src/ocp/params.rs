//! Parameters of the report's problem (§3.3, eq 44) and the conventions of its cost.

use biped_dynamics::dynamics::state;
use biped_dynamics::{Model, Trig};
use nalgebra::Vector3;

use super::State;
use crate::limits::MAX_OCP_NODES;

/// How a squared residual `r` with weight `w` enters the cost.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CostConvention {
    /// The report's eqs 41–42 read literally: `w r²`. Reproduces
    /// Crocoddyl's cost 3.1299 on the report's problem, i.e. the Crocoddyl problem had
    /// residual-cost weights `2w` (Crocoddyl's residual costs are `½ rᵀWr`).
    #[default]
    Spec,
    /// The report's numbers used as Crocoddyl weights: `½ w r²` (Crocoddyl's
    /// `ActivationModelWeightedQuad`). Exactly half the cost, same minimiser; gives 1.5649
    /// on the report's problem, not 3.1299.
    CrocoddylHalf,
}

impl CostConvention {
    /// Factor `s` multiplying `w r²`.
    #[inline]
    pub fn factor(self) -> f64 {
        match self {
            Self::Spec => 1.0,
            Self::CrocoddylHalf => 0.5,
        }
    }

    /// Name used in the CLI's output.
    pub fn name(self) -> &'static str {
        match self {
            Self::Spec => "w*r^2",
            Self::CrocoddylHalf => "0.5*w*r^2",
        }
    }
}

/// How the running swing-foot height reference `z*_t`, `t = 0 … N−1`, goes from the initial
/// swing-foot height `z₀` to the ground height `z_g`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum ReferenceInterpolation {
    /// `z*_t = z₀ + (z_g − z₀)·t/N`: the reference reaches the ground at the terminal node
    /// (time `T`). With [`CostConvention::Spec`] reproduces Crocoddyl's cost 3.1299.
    #[default]
    OverIntervals,
    /// `z*_t = z₀ + (z_g − z₀)·t/(N−1)`: the last running node already targets the ground
    /// (converged cost 3.1311 with [`CostConvention::Spec`]).
    OverRunningNodes,
}

impl ReferenceInterpolation {
    /// Name used in the CLI's output.
    pub fn name(self) -> &'static str {
        match self {
            Self::OverIntervals => "t/N",
            Self::OverRunningNodes => "t/(N-1)",
        }
    }
}

/// Weights of the report's eq 44 (as coefficients of the squared residuals).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CostWeights {
    /// Running swing-foot height tracking `W_t[1,1]` (10⁴).
    pub foot_height: f64,
    /// Torso angle `λ` (100), running and terminal.
    pub torso: f64,
    /// Control `R = r·I` (10⁻²).
    pub control: f64,
    /// Terminal step length `W_T[0,0]` (10⁴).
    pub terminal_step: f64,
    /// Terminal swing-foot height `W_T[1,1]` (10⁵).
    pub terminal_height: f64,
}

impl Default for CostWeights {
    fn default() -> Self {
        Self {
            foot_height: 1e4,
            torso: 100.0,
            control: 1e-2,
            terminal_step: 1e4,
            terminal_height: 1e5,
        }
    }
}

/// A terminal term `gᵀ(x − x̄) + ½ w ‖x − x̄‖²` added to the terminal cost: the pull towards
/// the end `x̄` of a periodic gait's step (`biped gait`), with `g` the gradient there of the
/// constraints' augmented-Lagrangian terms, so that the one-step problem from the gait's
/// `x0` is stationary on the gait's own trajectory.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TerminalPull {
    /// The end of the step `x̄` (rad, rad/s).
    pub state: [f64; 6],
    /// The gradient `g` at `x̄`.
    pub gradient: [f64; 6],
    /// The weight `w` of the quadratic pull.
    pub weight: f64,
}

impl TerminalPull {
    /// Whether every number is finite and the weight non-negative.
    pub fn is_valid(&self) -> bool {
        self.state
            .iter()
            .chain(self.gradient.iter())
            .all(|v| v.is_finite())
            && self.weight.is_finite()
            && self.weight >= 0.0
    }
}

/// Parameters of one optimal-control problem (one step, from just after an impact to the
/// predicted next impact). [`OcpParams::report`] is the report's "Vel 0.877" problem.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OcpParams {
    /// Initial joint angles `q0` (rad).
    pub q0: Vector3<f64>,
    /// Initial joint velocities `q̇0` (rad/s).
    pub dq0: Vector3<f64>,
    /// Desired torso angle `α` (rad).
    pub alpha: f64,
    /// Desired step length `x*_swf,T` (m).
    pub step: f64,
    /// Ground height `z*_swf,T`, the end of the height reference (m; −0.01).
    pub ground: f64,
    /// Horizon `T` (s).
    pub horizon: f64,
    /// Time step `dt` (s); `N = round(T/dt)`.
    pub dt: f64,
    /// Torque bound `u_max` (N·m; 30).
    pub u_max: f64,
    /// Cost weights.
    pub weights: CostWeights,
    /// Factor of the squared residuals.
    pub convention: CostConvention,
    /// Interpolation of the running height reference.
    pub interpolation: ReferenceInterpolation,
    /// A constant horizontal force on the hip (N, + forwards) in the dynamics, `τ_ext =
    /// J_hip,xᵀ F` (report §3.5.1's perturbation, known to the planner; 0: none).
    pub hip_force: f64,
    /// A terminal pull added to the terminal cost (`None`: the report's problem).
    pub terminal: Option<TerminalPull>,
}

impl Default for OcpParams {
    fn default() -> Self {
        Self::report()
    }
}

/// Invalid [`OcpParams`], or a report row that does not exist: the quantity at fault and
/// its value.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum OcpError {
    /// `q0`, `q̇0`, `α`, the step or the ground is not finite.
    #[error("q0, q̇0, α, step and ground must be finite")]
    NotFinite,
    /// The hip force (N) is not finite.
    #[error("hip_force = {0} must be finite")]
    HipForce(f64),
    /// The time step (s) is not finite and positive.
    #[error("dt = {0} must be positive")]
    Dt(f64),
    /// The horizon (s) is not positive or shorter than one time step.
    #[error("T = {horizon} must be positive and at least one time step dt = {dt}")]
    Horizon {
        /// `T` (s).
        horizon: f64,
        /// `dt` (s).
        dt: f64,
    },
    /// More nodes than [`MAX_OCP_NODES`].
    #[error("T/dt = {0} nodes is too many: at most {max} (about 4 KiB each)", max = MAX_OCP_NODES)]
    TooManyNodes(usize),
    /// The terminal pull has a non-finite number or a negative weight.
    #[error("the terminal pull must be finite with a non-negative weight")]
    TerminalPull,
    /// The torque limit (N·m) is not positive.
    #[error("u_max = {0} must be positive")]
    UMax(f64),
    /// A weight is negative or not finite, or the control weight is not positive.
    #[error("weights must be finite and non-negative, the control weight positive")]
    Weights,
    /// No Table 2 row of this name.
    #[error("unknown Table 2 row `{0}` (rows: {rows})", rows = super::table2::TABLE2_NAMES.join(", "))]
    UnknownTable2Row(String),
    /// No report row (Table 2's or `robust-0.8`) of this name.
    #[error(
        "unknown row `{0}` (the report's rows: Table 2's {rows}, and §3.5.1's {robust})",
        rows = super::table2::TABLE2_NAMES.join(", "),
        robust = super::table2::ROBUST_ROW_NAME
    )]
    UnknownRow(String),
}

impl OcpParams {
    /// The report's problem (Table 2 "Vel 0.877"): q0 = (−0.34, 0.39, 0.35),
    /// q̇0 = (0.78, −1.45, 5.44), α = 0.34, step 0.36 m, ground −0.01 m, T = 0.421 s,
    /// dt = 1 ms, ±30 N·m.
    pub fn report() -> Self {
        Self::new(
            Vector3::new(-0.34, 0.39, 0.35),
            Vector3::new(0.78, -1.45, 5.44),
            0.34,
            0.36,
            0.421,
        )
    }

    /// A problem with the report's weights, ground (−0.01 m), dt (1 ms) and box (±30 N·m).
    pub fn new(q0: Vector3<f64>, dq0: Vector3<f64>, alpha: f64, step: f64, horizon: f64) -> Self {
        Self {
            q0,
            dq0,
            alpha,
            step,
            ground: -0.01,
            horizon,
            dt: 1e-3,
            u_max: 30.0,
            weights: CostWeights::default(),
            convention: CostConvention::default(),
            interpolation: ReferenceInterpolation::default(),
            hip_force: 0.0,
            terminal: None,
        }
    }

    /// Number of intervals `N = round(T/dt)`.
    #[inline]
    pub fn nodes(&self) -> usize {
        (self.horizon / self.dt).round() as usize
    }

    /// Initial state `x0 = (q0, q̇0)`.
    #[inline]
    pub fn x0(&self) -> State {
        state(&self.q0, &self.dq0)
    }

    /// Checks that every parameter is finite and meaningful.
    pub fn validate(&self) -> Result<(), OcpError> {
        let finite = self.q0.iter().chain(self.dq0.iter()).all(|v| v.is_finite())
            && [self.alpha, self.step, self.ground]
                .iter()
                .all(|v| v.is_finite());
        if !finite {
            return Err(OcpError::NotFinite);
        }
        if !self.hip_force.is_finite() {
            return Err(OcpError::HipForce(self.hip_force));
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(OcpError::Dt(self.dt));
        }
        if !(self.horizon.is_finite() && self.horizon > 0.0) || self.nodes() == 0 {
            return Err(OcpError::Horizon {
                horizon: self.horizon,
                dt: self.dt,
            });
        }
        if self.nodes() > MAX_OCP_NODES {
            return Err(OcpError::TooManyNodes(self.nodes()));
        }
        if self.u_max.is_nan() || self.u_max <= 0.0 {
            return Err(OcpError::UMax(self.u_max));
        }
        let w = &self.weights;
        let ws = [
            w.foot_height,
            w.torso,
            w.control,
            w.terminal_step,
            w.terminal_height,
        ];
        if ws.iter().any(|v| !(v.is_finite() && *v >= 0.0))
            || w.control.is_nan()
            || w.control <= 0.0
        {
            return Err(OcpError::Weights);
        }
        if self.terminal.is_some_and(|t| !t.is_valid()) {
            return Err(OcpError::TerminalPull);
        }
        Ok(())
    }

    /// Initial swing-foot height `z₀` (m).
    pub fn initial_foot_height<M: Model>(&self) -> f64 {
        M::swing_foot(&Trig::new(&self.q0))[1]
    }

    /// Running height reference `z*_t` for `t = 0 … N−1` (and `z_g` at `t ≥ N`).
    pub fn foot_reference<M: Model>(&self, t: usize) -> f64 {
        reference(self, self.initial_foot_height::<M>(), t)
    }
}

pub(super) fn reference(p: &OcpParams, z0: f64, t: usize) -> f64 {
    let n = p.nodes();
    let den = match p.interpolation {
        ReferenceInterpolation::OverIntervals => n as f64,
        ReferenceInterpolation::OverRunningNodes => n.saturating_sub(1).max(1) as f64,
    };
    let s = (t as f64 / den).min(1.0);
    z0 + (p.ground - z0) * s
}
