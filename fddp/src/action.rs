//! Action models, Crocoddyl style: an immutable *model* describes one shooting node, and a
//! mutable per-node *data* holds what the model computes there.
//!
//! A running model maps `(x, u)` to the next state `x⁺ = f(x, u)` and a stage cost `l(x, u)`;
//! its derivatives are `Fx = ∂f/∂x`, `Fu = ∂f/∂u`, `Lx`, `Lu`, `Lxx`, `Luu`, `Lxu`
//! (with `Lxu = ∂²l/∂x∂u`, shape `NX × NU`). A terminal model has a cost `l_T(x)` only.
//! The state space is a plain vector space: the difference of two states is their
//! subtraction, so no tangent-space machinery is needed.
//!
//! The solver guarantees that [`RunningModel::calc_diff`] is always called right after
//! [`RunningModel::calc`] at the same `(x, u)` on the same data, so a model may cache
//! intermediate results of `calc` in [`RunningData::extra`] and reuse them in `calc_diff`.
//! (The solver keeps a second data set for its line search, created with `create_data`, and
//! exchanges the two sets: a node's data are not always the same instance.)
//! As in Crocoddyl, `calc` fills `xnext` and `cost` only and must leave the derivative
//! fields untouched (after a rejected line search the solver reuses the derivatives of the
//! current trajectory while the data hold `calc` results of trial points), and `calc_diff`
//! fills the derivatives only. `Lxx` and `Luu` must be symmetric (the generic Riccati step
//! reads their lower triangles, the SIMD one the whole `Lxx`). For Crocoddyl-identical
//! iterates use Crocoddyl's approximations: dynamics second derivatives are ignored, and
//! residual costs `½‖r‖²_W` use the Gauss-Newton Hessian `RᵀWR`.

use crate::{Matrix, Vector};

/// Per-node data of a running model: outputs of `calc` / `calc_diff` plus model scratch.
#[derive(Clone, Debug)]
pub struct RunningData<const NX: usize, const NU: usize, E> {
    /// Next state `f(x, u)` (filled by `calc`).
    pub xnext: Vector<NX>,
    /// Stage cost `l(x, u)` (filled by `calc`).
    pub cost: f64,
    /// `∂f/∂x` (filled by `calc_diff`).
    pub fx: Matrix<NX, NX>,
    /// `∂f/∂u` (filled by `calc_diff`).
    pub fu: Matrix<NX, NU>,
    /// `∂l/∂x`.
    pub lx: Vector<NX>,
    /// `∂l/∂u`.
    pub lu: Vector<NU>,
    /// `∂²l/∂x²`.
    pub lxx: Matrix<NX, NX>,
    /// `∂²l/∂u²`.
    pub luu: Matrix<NU, NU>,
    /// `∂²l/∂x∂u` (`NX × NU`).
    pub lxu: Matrix<NX, NU>,
    /// Model-specific scratch (e.g. quantities computed in `calc` reused by `calc_diff`).
    pub extra: E,
}

impl<const NX: usize, const NU: usize, E> RunningData<NX, NU, E> {
    /// Zero-initialised data holding `extra`.
    pub fn new(extra: E) -> Self {
        Self {
            xnext: Vector::zeros(),
            cost: 0.0,
            fx: Matrix::zeros(),
            fu: Matrix::zeros(),
            lx: Vector::zeros(),
            lu: Vector::zeros(),
            lxx: Matrix::zeros(),
            luu: Matrix::zeros(),
            lxu: Matrix::zeros(),
            extra,
        }
    }
}

/// Data of a terminal model.
#[derive(Clone, Debug)]
pub struct TerminalData<const NX: usize, E> {
    /// Terminal cost `l_T(x)`.
    pub cost: f64,
    /// `∂l_T/∂x`.
    pub lx: Vector<NX>,
    /// `∂²l_T/∂x²`.
    pub lxx: Matrix<NX, NX>,
    /// Model-specific scratch.
    pub extra: E,
}

impl<const NX: usize, E> TerminalData<NX, E> {
    /// Zero-initialised data holding `extra`.
    pub fn new(extra: E) -> Self {
        Self {
            cost: 0.0,
            lx: Vector::zeros(),
            lxx: Matrix::zeros(),
            extra,
        }
    }
}

/// A running (intermediate) node of the shooting problem: discrete dynamics and stage cost.
pub trait RunningModel<const NX: usize, const NU: usize> {
    /// Model-specific scratch stored in the node's data.
    type Extra;

    /// Creates the scratch for one node.
    fn create_extra(&self) -> Self::Extra;

    /// Creates zeroed data for one node.
    fn create_data(&self) -> RunningData<NX, NU, Self::Extra> {
        RunningData::new(self.create_extra())
    }

    /// Fills `data.xnext` and `data.cost` at `(x, u)`.
    fn calc(&self, data: &mut RunningData<NX, NU, Self::Extra>, x: &Vector<NX>, u: &Vector<NU>);

    /// Fills `fx, fu, lx, lu, lxx, luu, lxu` at `(x, u)`; called right after
    /// [`calc`](Self::calc) at the same point.
    fn calc_diff(
        &self,
        data: &mut RunningData<NX, NU, Self::Extra>,
        x: &Vector<NX>,
        u: &Vector<NU>,
    );

    /// Lower control bounds (default: −∞).
    #[inline]
    fn u_lb(&self) -> Vector<NU> {
        Vector::repeat(f64::NEG_INFINITY)
    }

    /// Upper control bounds (default: +∞).
    #[inline]
    fn u_ub(&self) -> Vector<NU> {
        Vector::repeat(f64::INFINITY)
    }

    /// Whether the box `u_lb ≤ u ≤ u_ub` is enforced (default: some bound is finite).
    #[inline]
    fn has_control_limits(&self) -> bool {
        self.u_lb().iter().any(|v| v.is_finite()) || self.u_ub().iter().any(|v| v.is_finite())
    }

    /// Whether `calc` only ever returns costs `≥ 0` (or NaN) with the model's current
    /// parameters (default: false). When every node says so, the line search stops a trial
    /// rollout as soon as its partial cost rules out acceptance.
    #[inline]
    fn cost_is_nonnegative(&self) -> bool {
        false
    }
}

/// The terminal node of the shooting problem: a cost on the final state.
pub trait TerminalModel<const NX: usize> {
    /// Model-specific scratch stored in the terminal data.
    type Extra;

    /// Creates the scratch.
    fn create_extra(&self) -> Self::Extra;

    /// Creates zeroed terminal data.
    fn create_data(&self) -> TerminalData<NX, Self::Extra> {
        TerminalData::new(self.create_extra())
    }

    /// Fills `data.cost` at `x`.
    fn calc(&self, data: &mut TerminalData<NX, Self::Extra>, x: &Vector<NX>);

    /// Fills `data.lx`, `data.lxx` at `x`; called right after [`calc`](Self::calc).
    fn calc_diff(&self, data: &mut TerminalData<NX, Self::Extra>, x: &Vector<NX>);

    /// Whether `calc` only ever returns costs `≥ 0` (or NaN) with the model's current
    /// parameters (default: false); see [`RunningModel::cost_is_nonnegative`].
    #[inline]
    fn cost_is_nonnegative(&self) -> bool {
        false
    }
}
