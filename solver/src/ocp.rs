//! The biped's optimal-control problem (report §3.3, SPEC.md "The seed's optimal-control
//! problem"), stated in Crocoddyl's conventions so that [`BoxFddp`] solves the same discrete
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

use core::marker::PhantomData;
use std::fmt;
use std::time::{Duration, Instant};

use biped_dynamics::dynamics::torque;
use biped_dynamics::{DefaultModel, Model, Trig};
use nalgebra::{Matrix3, Vector2, Vector3};

use crate::action::{RunningData, RunningModel, TerminalData, TerminalModel};
use crate::fddp::{BoxFddp, FddpSettings, SolveSummary};
use crate::problem::ShootingProblem;
use crate::{Matrix, Vector};

/// State dimension (q, q̇).
pub const NX: usize = 6;
/// Control dimension (two hip torques).
pub const NU: usize = 2;

/// State `x = (q1, q2, q3, q̇1, q̇2, q̇3)`.
pub type State = Vector<NX>;
/// Control `u = (u1, u2)`.
pub type Control = Vector<NU>;
/// Feedback gain (`NU × NX`).
pub type Gain = Matrix<NU, NX>;

/// How a squared residual `r` with weight `w` enters the cost.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum CostConvention {
    /// SPEC.md's (and the report's eqs 41–42) terms read literally: `w r²`. Reproduces
    /// Crocoddyl's cost 3.1299 on the report's problem, i.e. the Crocoddyl problem had
    /// residual-cost weights `2w` (Crocoddyl's residual costs are `½ rᵀWr`).
    #[default]
    Spec,
    /// The SPEC's numbers used as Crocoddyl weights: `½ w r²` (Crocoddyl's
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
#[derive(Clone, Copy, Debug, PartialEq)]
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
}

impl Default for OcpParams {
    fn default() -> Self {
        Self::report()
    }
}

/// Invalid [`OcpParams`].
#[derive(Clone, Debug, PartialEq)]
pub struct OcpError(pub String);

impl fmt::Display for OcpError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for OcpError {}

impl OcpParams {
    /// The report's problem (Table 2 "Vel 0.877", SPEC.md): q0 = (−0.34, 0.39, 0.35),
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
        join(&self.q0, &self.dq0)
    }

    /// Checks that every parameter is finite and meaningful.
    pub fn validate(&self) -> Result<(), OcpError> {
        let finite = self.q0.iter().chain(self.dq0.iter()).all(|v| v.is_finite())
            && [self.alpha, self.step, self.ground]
                .iter()
                .all(|v| v.is_finite());
        if !finite {
            return Err(OcpError("q0, q̇0, α, step and ground must be finite".into()));
        }
        if !(self.dt.is_finite() && self.dt > 0.0) {
            return Err(OcpError(format!("dt = {} must be positive", self.dt)));
        }
        if !(self.horizon.is_finite() && self.horizon > 0.0) || self.nodes() == 0 {
            return Err(OcpError(format!(
                "T = {} must be positive and at least one time step dt = {}",
                self.horizon, self.dt
            )));
        }
        if self.nodes() > 10_000_000 {
            return Err(OcpError(format!(
                "T/dt = {} nodes is too many",
                self.nodes()
            )));
        }
        if self.u_max.is_nan() || self.u_max <= 0.0 {
            return Err(OcpError(format!("u_max = {} must be positive", self.u_max)));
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
            return Err(OcpError(
                "weights must be finite and non-negative, the control weight positive".into(),
            ));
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

fn reference(p: &OcpParams, z0: f64, t: usize) -> f64 {
    let n = p.nodes();
    let den = match p.interpolation {
        ReferenceInterpolation::OverIntervals => n as f64,
        ReferenceInterpolation::OverRunningNodes => n.saturating_sub(1).max(1) as f64,
    };
    let s = (t as f64 / den).min(1.0);
    z0 + (p.ground - z0) * s
}

/// One row of the report's Table 2 ("Parameters for ILQR controller").
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Table2Row {
    /// CLI name, e.g. `vel-0.877`.
    pub name: &'static str,
    /// Criterion of the row (`velocity`, `frequency`, `step length`).
    pub criterion: &'static str,
    /// The criterion's value (m/s, Hz, m).
    pub value: f64,
    pub q0: [f64; 3],
    pub dq0: [f64; 3],
    pub alpha: f64,
    pub step: f64,
    pub horizon: f64,
}

impl Table2Row {
    /// The row's problem with the report's weights, ground, dt and box.
    pub fn params(&self) -> OcpParams {
        OcpParams::new(
            Vector3::from(self.q0),
            Vector3::from(self.dq0),
            self.alpha,
            self.step,
            self.horizon,
        )
    }
}

/// The report's Table 2, in its order.
pub const TABLE2: [Table2Row; 6] = [
    Table2Row {
        name: "vel-0.31",
        criterion: "velocity",
        value: 0.31,
        q0: [-0.17, 0.27, 0.05],
        dq0: [1.8, 0.99, 0.02],
        alpha: 0.05,
        step: 0.25,
        horizon: 0.268,
    },
    Table2Row {
        name: "vel-0.877",
        criterion: "velocity",
        value: 0.877,
        q0: [-0.34, 0.39, 0.35],
        dq0: [0.78, -1.45, 5.44],
        alpha: 0.34,
        step: 0.36,
        horizon: 0.421,
    },
    Table2Row {
        name: "freq-1.7",
        criterion: "frequency",
        value: 1.7,
        q0: [-0.28, 0.36, 0.05],
        dq0: [0.79, -0.52, 2.65],
        alpha: 0.05,
        step: 0.29,
        horizon: 0.613,
    },
    Table2Row {
        name: "freq-3.65",
        criterion: "frequency",
        value: 3.65,
        q0: [-0.17, 0.27, 0.05],
        dq0: [1.84, 0.99, 0.02],
        alpha: 0.05,
        step: 0.25,
        horizon: 0.268,
    },
    Table2Row {
        name: "step-0.117",
        criterion: "step length",
        value: 0.117,
        q0: [-0.17, 0.27, 0.05],
        dq0: [1.84, 0.99, 0.02],
        alpha: 0.05,
        step: 0.25,
        horizon: 0.268,
    },
    Table2Row {
        name: "step-0.372",
        criterion: "step length",
        value: 0.372,
        q0: [-0.34, 0.39, 0.35],
        dq0: [0.79, -1.45, 5.44],
        alpha: 0.34,
        step: 0.36,
        horizon: 0.421,
    },
];

/// Name of the report's own row ("Vel 0.877").
pub const REPORT_ROW: &str = "vel-0.877";

/// A Table 2 row by name (`vel-0.31`, `vel-0.877`, `freq-1.7`, `freq-3.65`, `step-0.117`,
/// `step-0.372`).
pub fn table2_row(name: &str) -> Option<&'static Table2Row> {
    TABLE2.iter().find(|r| r.name == name)
}

/// [`table2_row`], with an error listing the rows.
pub fn find_table2_row(name: &str) -> Result<&'static Table2Row, OcpError> {
    table2_row(name).ok_or_else(|| {
        OcpError(format!(
            "unknown Table 2 row `{name}` (rows: {})",
            TABLE2.map(|r| r.name).join(", ")
        ))
    })
}

/// `Trig::new(q)` (bit for bit) with a shorter critical path when every `|qᵢ| < 0.78`: for
/// such angles the range reduction of `wide`'s `sin_cos` is the identity (`round(|q|·2/π) =
/// 0`), so the same polynomials are evaluated directly on the signed angles (`sin` is odd, so
/// this equals `wide`'s sign flip of `sin |q|`). Otherwise `Trig::new`.
#[inline(always)]
#[allow(clippy::excessive_precision)] // `wide`'s literals, verbatim
pub fn trig(q: &Vector3<f64>) -> Trig {
    const LIMIT: f64 = 0.78; // < π/4
    if !(q[0].abs() < LIMIT && q[1].abs() < LIMIT && q[2].abs() < LIMIT) {
        return Trig::new(q);
    }
    use wide::f64x4;
    let x = f64x4::new([q[0], q[1], q[2], 0.0]);
    let x2 = x * x;
    // `wide::polynomial_5!` (Estrin) with the Cephes coefficients of `f64x4::sin_cos`.
    #[inline(always)]
    fn poly5(x: f64x4, c: [f64; 6]) -> f64x4 {
        let c = c.map(f64x4::splat);
        let x2 = x * x;
        let x4 = x2 * x2;
        c[3].mul_add(x, c[2])
            .mul_add(x2, c[5].mul_add(x, c[4]).mul_add(x4, c[1].mul_add(x, c[0])))
    }
    let ps = poly5(
        x2,
        [
            -1.66666666666666307295E-1,
            8.33333333332211858878E-3,
            -1.98412698295895385996E-4,
            2.75573136213857245213E-6,
            -2.50507477628578072866E-8,
            1.58962301576546568060E-10,
        ],
    );
    let pc = poly5(
        x2,
        [
            4.16666666666665929218E-2,
            -1.38888888888730564116E-3,
            2.48015872888517045348E-5,
            -2.75573141792967388112E-7,
            2.08757008419747316778E-9,
            -1.13585365213876817300E-11,
        ],
    );
    let s = (x * x2).mul_add(ps, x).to_array();
    let c = (x2 * x2)
        .mul_add(pc, x2.mul_neg_add(f64x4::splat(0.5), f64x4::splat(1.0)))
        .to_array();
    Trig {
        s: [s[0], s[1], s[2]],
        c: [c[0], c[1], c[2]],
    }
}

#[inline(always)]
fn join(q: &Vector3<f64>, dq: &Vector3<f64>) -> State {
    State::new(q[0], q[1], q[2], dq[0], dq[1], dq[2])
}

#[inline(always)]
fn split(x: &State) -> (Vector3<f64>, Vector3<f64>) {
    (
        Vector3::new(x[0], x[1], x[2]),
        Vector3::new(x[3], x[4], x[5]),
    )
}

/// Inverse of a symmetric 3×3 matrix `M` through its adjugate, `M⁻¹ = adj(M) / det M`
/// (lower triangle read). `M⁻¹ b` is then one division, in parallel with the products
/// `adj(M) b`, and one multiplication per entry: the shortest dependency chain for the
/// rollout, where every node waits for the previous one (a factorisation chains its pivots
/// into the substitutions).
#[derive(Clone, Copy, Debug)]
struct SymInverse3 {
    /// Cofactors `[c00, c10, c20, c11, c21, c22]` (the adjugate's lower triangle).
    cof: [f64; 6],
    inv_det: f64,
}

impl SymInverse3 {
    #[inline(always)]
    fn new(m: &Matrix3<f64>) -> Self {
        let (a, b, c) = (m[(0, 0)], m[(1, 0)], m[(2, 0)]);
        let (d, e, f) = (m[(1, 1)], m[(2, 1)], m[(2, 2)]);
        let cof = [
            d * f - e * e,
            c * e - b * f,
            b * e - c * d,
            a * f - c * c,
            b * c - a * e,
            a * d - b * b,
        ];
        let det = a * cof[0] + b * cof[1] + c * cof[2];
        Self {
            cof,
            inv_det: 1.0 / det,
        }
    }

    /// `M⁻¹`.
    #[inline(always)]
    fn matrix(&self) -> Matrix3<f64> {
        let [c00, c10, c20, c11, c21, c22] = self.cof.map(|c| c * self.inv_det);
        Matrix3::new(c00, c10, c20, c10, c11, c21, c20, c21, c22)
    }

    /// `adj(M) b`.
    #[inline(always)]
    fn adj_times(&self, b: &Vector3<f64>) -> Vector3<f64> {
        let [c00, c10, c20, c11, c21, c22] = self.cof;
        Vector3::new(
            c00 * b[0] + c10 * b[1] + c20 * b[2],
            c10 * b[0] + c11 * b[1] + c21 * b[2],
            c20 * b[0] + c21 * b[1] + c22 * b[2],
        )
    }
}

/// Quantities of `calc` reused by `calc_diff` at the same `(x, u)`.
#[derive(Clone, Copy, Debug)]
pub struct DynamicsCache {
    x: State,
    u: Control,
    valid: bool,
    tr: Trig,
    minv: SymInverse3,
    ddq: Vector3<f64>,
}

impl DynamicsCache {
    fn empty() -> Self {
        Self {
            x: State::zeros(),
            u: Control::zeros(),
            valid: false,
            tr: Trig::new(&Vector3::zeros()),
            minv: SymInverse3::new(&Matrix3::identity()),
            ddq: Vector3::zeros(),
        }
    }

    #[inline(always)]
    fn compute<M: Model>(x: &State, u: &Control) -> Self {
        Self::with_numerator::<M>(x, u).0
    }

    /// The cache at `(x, u)` and `n = adj(M) (B u − h)`, the numerator of `q̈ = n / det M`.
    #[inline(always)]
    fn with_numerator<M: Model>(x: &State, u: &Control) -> (Self, Vector3<f64>) {
        let (q, dq) = split(x);
        let tr = trig(&q);
        let (mm, h) = M::mass_and_bias(&tr, &dq);
        let minv = SymInverse3::new(&mm);
        let n = minv.adj_times(&(torque(u) - h));
        let cache = Self {
            x: *x,
            u: *u,
            valid: true,
            tr,
            minv,
            ddq: n * minv.inv_det,
        };
        (cache, n)
    }

    /// Joint accelerations `q̈` at the cached point.
    #[inline]
    pub fn ddq(&self) -> &Vector3<f64> {
        &self.ddq
    }
}

/// Running node: semi-implicit Euler step of the biped and the running cost ×dt.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BipedRunning<M: Model = DefaultModel> {
    /// Time step (s).
    pub dt: f64,
    /// Swing-foot height reference `z*_t` (m).
    pub z_ref: f64,
    /// Desired torso angle (rad).
    pub alpha: f64,
    /// Coefficient of `(z − z*)²` in the differential cost (convention applied).
    pub w_foot: f64,
    /// Coefficient of `(q3 − α)²`.
    pub w_torso: f64,
    /// Coefficient of `|u|²`.
    pub w_control: f64,
    /// Torque bound.
    pub u_max: f64,
    _model: PhantomData<M>,
}

impl<M: Model> BipedRunning<M> {
    /// Node `t` of the problem `p`, whose initial swing-foot height is `z0`.
    pub fn from_params(p: &OcpParams, z0: f64, t: usize) -> Self {
        let s = p.convention.factor();
        Self {
            dt: p.dt,
            z_ref: reference(p, z0, t),
            alpha: p.alpha,
            w_foot: s * p.weights.foot_height,
            w_torso: s * p.weights.torso,
            w_control: s * p.weights.control,
            u_max: p.u_max,
            _model: PhantomData,
        }
    }

    /// The differential (not ×dt) cost terms at `(x, u)`: foot height, torso, control.
    pub fn cost_terms(&self, x: &State, u: &Control) -> [f64; 3] {
        let z = M::swing_foot(&Trig::new(&Vector3::new(x[0], x[1], x[2])))[1];
        let (rz, rt) = (z - self.z_ref, x[2] - self.alpha);
        [
            self.w_foot * rz * rz,
            self.w_torso * rt * rt,
            self.w_control * u.norm_squared(),
        ]
    }
}

impl<M: Model> RunningModel<NX, NU> for BipedRunning<M> {
    type Extra = DynamicsCache;

    fn create_extra(&self) -> DynamicsCache {
        DynamicsCache::empty()
    }

    #[inline(always)]
    fn calc(&self, d: &mut RunningData<NX, NU, DynamicsCache>, x: &State, u: &Control) {
        let dt = self.dt;
        let (c, n) = DynamicsCache::with_numerator::<M>(x, u);
        // The semi-implicit Euler step arranged for a short dependency chain from `x` to `x⁺`
        // (one multiplication and one addition after the division):
        // `q̇⁺ = q̇ + (dt n) / det M`, `q⁺ = (q + dt q̇) + (dt² n) / det M`.
        let (q, dq) = split(x);
        let r = c.minv.inv_det;
        d.xnext = join(
            &((q + dq * dt) + (n * (dt * dt)) * r),
            &(dq + (n * dt) * r),
        );
        let z = M::swing_foot(&c.tr)[1];
        let (rz, rt) = (z - self.z_ref, x[2] - self.alpha);
        d.cost = dt
            * (self.w_foot * rz * rz
                + self.w_torso * rt * rt
                + self.w_control * (u[0] * u[0] + u[1] * u[1]));
        d.extra = c;
    }

    #[inline(always)]
    fn calc_diff(&self, d: &mut RunningData<NX, NU, DynamicsCache>, x: &State, u: &Control) {
        if !(d.extra.valid && d.extra.x == *x && d.extra.u == *u) {
            d.extra = DynamicsCache::compute::<M>(x, u);
        }
        let c = &d.extra;
        let dt = self.dt;
        let dt2 = dt * dt;
        let dq = Vector3::new(x[3], x[4], x[5]);
        // ∂q̈/∂q = −M⁻¹ ∂ID/∂q, ∂q̈/∂q̇ = −M⁻¹ ∂ID/∂q̇, ∂q̈/∂u = M⁻¹ B; with q⁺ = q + dt q̇ + dt² q̈
        // and q̇⁺ = q̇ + dt q̈, Fx = [[I + dt² ∂q̈/∂q, dt I + dt² ∂q̈/∂q̇], [dt ∂q̈/∂q, I + dt ∂q̈/∂q̇]].
        let (id_q, id_dq) = M::inverse_dynamics_partials(&c.tr, &dq, &c.ddq);
        let minv = c.minv.matrix();
        let aq = minv * id_q;
        let av = minv * id_dq;
        let mut fx = Matrix::<NX, NX>::zeros();
        for j in 0..3 {
            for i in 0..3 {
                fx[(i, j)] = -dt2 * aq[(i, j)];
                fx[(i, j + 3)] = -dt2 * av[(i, j)];
                fx[(i + 3, j)] = -dt * aq[(i, j)];
                fx[(i + 3, j + 3)] = -dt * av[(i, j)];
            }
        }
        for i in 0..3 {
            fx[(i, i)] += 1.0;
            fx[(i, i + 3)] += dt;
            fx[(i + 3, i + 3)] += 1.0;
        }
        d.fx = fx;
        for i in 0..3 {
            let b0 = minv[(i, 0)] - minv[(i, 2)];
            let b1 = minv[(i, 1)] - minv[(i, 2)];
            d.fu[(i, 0)] = dt2 * b0;
            d.fu[(i, 1)] = dt2 * b1;
            d.fu[(i + 3, 0)] = dt * b0;
            d.fu[(i + 3, 1)] = dt * b1;
        }

        // Gauss–Newton cost derivatives (×dt).
        let z = M::swing_foot(&c.tr)[1];
        let jz = M::swing_foot_jacobian(&c.tr).row(1).transpose();
        let gf = 2.0 * dt * self.w_foot;
        let gt = 2.0 * dt * self.w_torso;
        let gu = 2.0 * dt * self.w_control;
        let rz = z - self.z_ref;
        let rt = x[2] - self.alpha;
        d.lx = State::new(
            gf * rz * jz[0],
            gf * rz * jz[1],
            gf * rz * jz[2] + gt * rt,
            0.0,
            0.0,
            0.0,
        );
        d.lu = Control::new(gu * u[0], gu * u[1]);
        let mut lxx = Matrix::<NX, NX>::zeros();
        for j in 0..3 {
            for i in j..3 {
                let v = gf * jz[i] * jz[j];
                lxx[(i, j)] = v;
                lxx[(j, i)] = v;
            }
        }
        lxx[(2, 2)] += gt;
        d.lxx = lxx;
        d.luu = Matrix::<NU, NU>::new(gu, 0.0, 0.0, gu);
        d.lxu = Matrix::<NX, NU>::zeros();
    }

    #[inline(always)]
    fn u_lb(&self) -> Control {
        Control::repeat(-self.u_max)
    }

    #[inline(always)]
    fn u_ub(&self) -> Control {
        Control::repeat(self.u_max)
    }

    #[inline(always)]
    fn has_control_limits(&self) -> bool {
        self.u_max.is_finite()
    }

    /// `dt·(w_z r_z² + λ r_θ² + w_u |u|²)` with non-negative `dt` and weights.
    #[inline]
    fn cost_is_nonnegative(&self) -> bool {
        [self.dt, self.w_foot, self.w_torso, self.w_control]
            .iter()
            .all(|&w| w >= 0.0)
    }
}

/// Terminal node: swing foot at the step target on the ground, torso at `α`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BipedTerminal<M: Model = DefaultModel> {
    /// Step target `x*_swf,T` (m).
    pub step: f64,
    /// Ground height `z*_swf,T` (m).
    pub ground: f64,
    /// Desired torso angle (rad).
    pub alpha: f64,
    /// Coefficient of `(x_swf − x*)²` (convention applied).
    pub w_step: f64,
    /// Coefficient of `(z_swf − z_g)²`.
    pub w_height: f64,
    /// Coefficient of `(q3 − α)²`.
    pub w_torso: f64,
    _model: PhantomData<M>,
}

impl<M: Model> BipedTerminal<M> {
    /// The terminal node of the problem `p`.
    pub fn from_params(p: &OcpParams) -> Self {
        let s = p.convention.factor();
        Self {
            step: p.step,
            ground: p.ground,
            alpha: p.alpha,
            w_step: s * p.weights.terminal_step,
            w_height: s * p.weights.terminal_height,
            w_torso: s * p.weights.torso,
            _model: PhantomData,
        }
    }

    /// The terminal cost terms at `x`: step length, height, torso.
    pub fn cost_terms(&self, x: &State) -> [f64; 3] {
        let f = M::swing_foot(&Trig::new(&Vector3::new(x[0], x[1], x[2])));
        let (rx, rz, rt) = (f[0] - self.step, f[1] - self.ground, x[2] - self.alpha);
        [
            self.w_step * rx * rx,
            self.w_height * rz * rz,
            self.w_torso * rt * rt,
        ]
    }
}

impl<M: Model> TerminalModel<NX> for BipedTerminal<M> {
    type Extra = ();

    fn create_extra(&self) {}

    fn calc(&self, d: &mut TerminalData<NX, ()>, x: &State) {
        d.cost = self.cost_terms(x).iter().sum();
    }

    fn calc_diff(&self, d: &mut TerminalData<NX, ()>, x: &State) {
        let tr = Trig::new(&Vector3::new(x[0], x[1], x[2]));
        let f = M::swing_foot(&tr);
        let j = M::swing_foot_jacobian(&tr);
        let (rx, rz, rt) = (f[0] - self.step, f[1] - self.ground, x[2] - self.alpha);
        let (gx, gz, gt) = (2.0 * self.w_step, 2.0 * self.w_height, 2.0 * self.w_torso);
        let mut lx = State::zeros();
        let mut lxx = Matrix::<NX, NX>::zeros();
        for i in 0..3 {
            lx[i] = gx * rx * j[(0, i)] + gz * rz * j[(1, i)];
            for k in 0..=i {
                let v = gx * j[(0, i)] * j[(0, k)] + gz * j[(1, i)] * j[(1, k)];
                lxx[(i, k)] = v;
                lxx[(k, i)] = v;
            }
        }
        lx[2] += gt * rt;
        lxx[(2, 2)] += gt;
        d.lx = lx;
        d.lxx = lxx;
    }

    /// Weighted squares with non-negative weights.
    #[inline]
    fn cost_is_nonnegative(&self) -> bool {
        [self.w_step, self.w_height, self.w_torso]
            .iter()
            .all(|&w| w >= 0.0)
    }
}

/// The biped's shooting problem.
pub type BipedProblem<M = DefaultModel> =
    ShootingProblem<NX, NU, BipedRunning<M>, BipedTerminal<M>>;
/// Box-FDDP on the biped's problem.
pub type BipedSolver<M = DefaultModel> = BoxFddp<NX, NU, BipedRunning<M>, BipedTerminal<M>>;

/// Box-QP gradient tolerance of [`ocp_settings`] (Crocoddyl: 1e-5, too loose for
/// `Quu ≈ 2·10⁻⁵`; see the module documentation).
pub const OCP_QP_TH_GRAD: f64 = 1e-9;

/// Solver settings for the biped's OCP: Crocoddyl 3.2.1's Box-FDDP defaults with the box-QP
/// gradient tolerance [`OCP_QP_TH_GRAD`]. Use `FddpSettings::default()` for Crocoddyl's
/// exact algorithm.
pub fn ocp_settings() -> FddpSettings {
    let mut s = FddpSettings::default();
    s.qp.th_grad = OCP_QP_TH_GRAD;
    s
}

/// The `N` running models of `p`.
pub fn running_models<M: Model>(p: &OcpParams) -> Vec<BipedRunning<M>> {
    let z0 = p.initial_foot_height::<M>();
    (0..p.nodes())
        .map(|t| BipedRunning::from_params(p, z0, t))
        .collect()
}

/// The shooting problem of `p` (x0, `N` running models, terminal model).
pub fn build_problem<M: Model>(p: &OcpParams) -> Result<BipedProblem<M>, OcpError> {
    p.validate()?;
    Ok(ShootingProblem::new(
        p.x0(),
        running_models::<M>(p),
        BipedTerminal::from_params(p),
    ))
}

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

    /// A Table 2 row by name.
    pub fn from_row(name: &str) -> Result<Self, OcpError> {
        Self::new(find_table2_row(name)?.params())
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_trig_is_bit_identical_to_trig_new() {
        let mut worst = 0usize;
        for i in 0..20_001 {
            let a = -0.9 + 1.8 * (i as f64) / 20_000.0;
            let q = Vector3::new(a, -0.7 * a + 0.01, 0.93 * a - 0.02);
            let (f, r) = (trig(&q), Trig::new(&q));
            for k in 0..3 {
                if f.s[k].to_bits() != r.s[k].to_bits() || f.c[k].to_bits() != r.c[k].to_bits() {
                    worst += 1;
                }
            }
        }
        assert_eq!(worst, 0, "{worst} components differ");
    }
}
