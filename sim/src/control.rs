//! Controllers of the swing phase (report §2.6) behind one trait, [`Controller`].
//!
//! The walker asks the controller for the hip torques `u = (u1, u2)` (u1
//! between torso and stance leg, u2 between torso and swing leg) as a function of the time
//! since the start of the current step, the state `x = (q, q̇)` and the step index. The
//! walker then applies the actuator limit `|uᵢ| ≤ u_max` (30 N·m) itself, so a controller
//! need not saturate (the [`StandardController`] does anyway, as the report's does).
//!
//! The trait is shaped for the controllers that come later:
//!
//! * a time-varying iLQR feedback `u = u*(t) + K(t)(x − x*(t))` (report eq 40) is a function of
//!   the time since the step started and the state — exactly [`Controller::control`]'s
//!   arguments; it re-arms its trajectory in [`Controller::reset`] / [`Controller::on_impact`];
//! * a model-predictive controller re-plans from the post-impact state in
//!   [`Controller::on_impact`] (and may re-plan from the initial state in `reset`).
//!
//! **Two kinds of controller.**
//!
//! * A *continuous* feedback law ([`Controller::period`] is `None`, the default) is evaluated at
//!   every right-hand-side evaluation. Within a step, `control` must then be a deterministic
//!   function of its arguments: the adaptive integrator evaluates it at trial states of
//!   rejected steps and at stage times that are not in increasing order, and the torques
//!   written to the trajectory are re-evaluated from the controller at the sample states after
//!   each step. State that changes (a plan, a schedule) must change only in `reset` and
//!   `on_impact`.
//! * A *sampled-data* controller ([`Controller::period`] is `Some(h)`: an MPC, a filter) is
//!   updated at the ticks `t = k·h` of every step (the time since the step started). The
//!   walker stops there as it stops at events, calls `control` once with the state at the
//!   tick, and holds the torque until the next tick or the touchdown (zero-order hold), on
//!   every integrator. Such a controller may keep state between calls: it is called once per
//!   tick, in increasing time order (and, when the run records its trajectory, once more
//!   at the start of the step after the last impact, for the final sample).

use nalgebra::{Matrix2x6, Vector2};
use serde::{Deserialize, Serialize};

pub use biped_dynamics::State;

/// The actuator limit: |u1|, |u2| ≤ 30 N·m (eq 43 and the standard controller).
pub const U_MAX: f64 = 30.0;

/// A feedback law of the swing phase.
pub trait Controller {
    /// Called once at the start of a run, with the initial state of step 0.
    fn reset(&mut self, _step: usize, _x0: &State) {}

    /// Hip torques `(u1, u2)` at `t` seconds after the start of step `step` (0-based) in state
    /// `x` (see the module docs for the contract).
    fn control(&mut self, t: f64, x: &State, step: usize) -> Vector2<f64>;

    /// Called after the impact that ends step `step − 1`: step `step` (≥ 1) starts from the
    /// post-impact state `x_plus` (relabelled, so `q1` is the new stance leg). The place to
    /// re-plan. Called after every impact, the last one of a run included.
    fn on_impact(&mut self, _step: usize, _x_plus: &State) {}

    /// The sampling period `h` (s) of a sampled-data controller during step `step`
    /// (0-based, as in [`control`](Self::control)): the walker calls
    /// [`control`](Self::control) once at each tick `k·h` of a step and holds its torque in
    /// between (see the module docs). `None` (the default): a continuous feedback law.
    fn period(&self, _step: usize) -> Option<f64> {
        None
    }

    /// `∂u/∂x` of [`control`](Self::control) at the same arguments, 2×6: the feedback the
    /// variational equations of the closed loop need. By default central differences of
    /// `control` in `x` ([`fd_control_jacobian`]); controllers with a closed form override it.
    /// Components the controller saturates itself have zero derivative.
    fn control_jacobian(&mut self, t: f64, x: &State, step: usize) -> Matrix2x6<f64> {
        fd_control_jacobian(self, t, x, step)
    }
}

/// Relative step of [`fd_control_jacobian`]: `h_j = FD_CONTROL_STEP · max(1, |x_j|)`.
pub const FD_CONTROL_STEP: f64 = 1e-7;

/// `∂u/∂x` of `c.control(t, ·, step)` at `x` by central differences of step
/// [`FD_CONTROL_STEP`]` · max(1, |x_j|)` (12 evaluations).
pub fn fd_control_jacobian<C: Controller + ?Sized>(
    c: &mut C,
    t: f64,
    x: &State,
    step: usize,
) -> Matrix2x6<f64> {
    let mut jac = Matrix2x6::zeros();
    for j in 0..6 {
        let h = FD_CONTROL_STEP * x[j].abs().max(1.0);
        let (mut a, mut b) = (*x, *x);
        a[j] += h;
        b[j] -= h;
        let d = (c.control(t, &a, step) - c.control(t, &b, step)) / (a[j] - b[j]);
        jac.set_column(j, &d);
    }
    jac
}

impl<C: Controller + ?Sized> Controller for &mut C {
    fn reset(&mut self, step: usize, x0: &State) {
        (**self).reset(step, x0)
    }
    #[inline(always)]
    fn control(&mut self, t: f64, x: &State, step: usize) -> Vector2<f64> {
        (**self).control(t, x, step)
    }
    fn on_impact(&mut self, step: usize, x_plus: &State) {
        (**self).on_impact(step, x_plus)
    }
    fn period(&self, step: usize) -> Option<f64> {
        (**self).period(step)
    }
    fn control_jacobian(&mut self, t: f64, x: &State, step: usize) -> Matrix2x6<f64> {
        (**self).control_jacobian(t, x, step)
    }
}

impl<C: Controller + ?Sized> Controller for Box<C> {
    fn reset(&mut self, step: usize, x0: &State) {
        (**self).reset(step, x0)
    }
    #[inline(always)]
    fn control(&mut self, t: f64, x: &State, step: usize) -> Vector2<f64> {
        (**self).control(t, x, step)
    }
    fn on_impact(&mut self, step: usize, x_plus: &State) {
        (**self).on_impact(step, x_plus)
    }
    fn period(&self, step: usize) -> Option<f64> {
        (**self).period(step)
    }
    fn control_jacobian(&mut self, t: f64, x: &State, step: usize) -> Matrix2x6<f64> {
        (**self).control_jacobian(t, x, step)
    }
}

/// Clamp both torques to `[−u_max, u_max]`.
#[inline(always)]
pub fn saturate(u: Vector2<f64>, u_max: f64) -> Vector2<f64> {
    Vector2::new(u[0].clamp(-u_max, u_max), u[1].clamp(-u_max, u_max))
}

/// The gains of the standard controller in Table 1's order `(k1P, k2P, k1D, k2D, α)`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StandardGains {
    /// k1P, proportional gain of the torso constraint y1 (N·m/rad).
    pub kp1: f64,
    /// k2P, proportional gain of the leg constraint y2 (N·m/rad).
    pub kp2: f64,
    /// k1D, derivative gain of y1 (N·m·s/rad).
    pub kd1: f64,
    /// k2D, derivative gain of y2 (N·m·s/rad).
    pub kd2: f64,
    /// α, the desired torso angle (rad).
    pub alpha: f64,
}

impl StandardGains {
    /// From Table 1's tuple `(k1P, k2P, k1D, k2D, α)`.
    pub const fn from_table(p: [f64; 5]) -> Self {
        StandardGains {
            kp1: p[0],
            kp2: p[1],
            kd1: p[2],
            kd2: p[3],
            alpha: p[4],
        }
    }

    /// As Table 1's tuple `(k1P, k2P, k1D, k2D, α)`.
    pub const fn to_table(&self) -> [f64; 5] {
        [self.kp1, self.kp2, self.kd1, self.kd2, self.alpha]
    }
}

/// The standard controller of report §2.6 (eqs 29–34): virtual constraints
/// `y1 = q3 − α` (torso at α) and `y2 = −q2 − q1` (swing leg mirrors the stance leg), PD
/// control `u1 = k1P·y1 + k1D·ẏ1`, `u2 = k2P·y2 + k2D·ẏ2`, saturated at `±u_max`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StandardController {
    /// Gains and α.
    pub gains: StandardGains,
    /// Saturation (N·m), [`U_MAX`] by default.
    pub u_max: f64,
}

impl StandardController {
    /// With the default saturation of ±30 N·m.
    pub fn new(gains: StandardGains) -> Self {
        StandardController {
            gains,
            u_max: U_MAX,
        }
    }

    /// The unsaturated PD law.
    #[inline(always)]
    pub fn pd(&self, x: &State) -> Vector2<f64> {
        let g = &self.gains;
        let y1 = x[2] - g.alpha;
        let y2 = -x[1] - x[0];
        let dy1 = x[5];
        let dy2 = -x[4] - x[3];
        Vector2::new(g.kp1 * y1 + g.kd1 * dy1, g.kp2 * y2 + g.kd2 * dy2)
    }

    /// `∂u/∂x` of the saturated law: the PD gains of eqs 33–34 on the rows whose torque is
    /// within `±u_max`, zero on a saturated row.
    pub fn pd_jacobian(&self, x: &State) -> Matrix2x6<f64> {
        let g = &self.gains;
        let u = self.pd(x);
        let row = |i: usize, r: [f64; 6]| if u[i].abs() > self.u_max { [0.0; 6] } else { r };
        let r0 = row(0, [0.0, 0.0, g.kp1, 0.0, 0.0, g.kd1]);
        let r1 = row(1, [-g.kp2, -g.kp2, 0.0, -g.kd2, -g.kd2, 0.0]);
        Matrix2x6::from_fn(|i, j| if i == 0 { r0[j] } else { r1[j] })
    }
}

impl StandardController {
    /// `∂u/∂θ` of the saturated law, `θ = (k1P, k2P, k1D, k2D, α)`: `(y1, 0, ẏ1, 0, −k1P)`
    /// and `(0, y2, 0, ẏ2, 0)` on the rows whose torque is within `±u_max`, zero on a
    /// saturated row.
    pub fn gain_jacobian(&self, x: &State) -> nalgebra::Matrix2x5<f64> {
        let g = &self.gains;
        let u = self.pd(x);
        let (y1, y2) = (x[2] - g.alpha, -x[1] - x[0]);
        let (dy1, dy2) = (x[5], -x[4] - x[3]);
        let mut j = nalgebra::Matrix2x5::new(
            y1, 0.0, dy1, 0.0, -g.kp1, //
            0.0, y2, 0.0, dy2, 0.0,
        );
        for i in 0..2 {
            if u[i].abs() > self.u_max {
                j.row_mut(i).fill(0.0);
            }
        }
        j
    }
}

impl Controller for StandardController {
    #[inline(always)]
    fn control(&mut self, _t: f64, x: &State, _step: usize) -> Vector2<f64> {
        saturate(self.pd(x), self.u_max)
    }

    fn control_jacobian(&mut self, _t: f64, x: &State, _step: usize) -> Matrix2x6<f64> {
        self.pd_jacobian(x)
    }
}

/// No torque at all: the passive biped (it falls; useful for tests).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ZeroController;

impl Controller for ZeroController {
    #[inline(always)]
    fn control(&mut self, _t: f64, _x: &State, _step: usize) -> Vector2<f64> {
        Vector2::zeros()
    }
}

/// Any closure `FnMut(t, &x, step) -> u` is a (stateless between steps) controller.
#[derive(Debug, Clone, Copy)]
pub struct FnController<F>(pub F);

impl<F: FnMut(f64, &State, usize) -> Vector2<f64>> Controller for FnController<F> {
    #[inline(always)]
    fn control(&mut self, t: f64, x: &State, step: usize) -> Vector2<f64> {
        (self.0)(t, x, step)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn standard_law_and_saturation() {
        let mut c =
            StandardController::new(StandardGains::from_table([100.0, 50.0, 10.0, 5.0, 0.1]));
        let x = State::from([0.1, -0.05, 0.2, 0.3, 0.2, -0.1]);
        let u = c.pd(&x);
        // y1 = 0.1, ẏ1 = −0.1; y2 = −0.05, ẏ2 = −0.5.
        assert!((u[0] - (100.0 * 0.1 - 10.0 * 0.1)).abs() < 1e-12);
        assert!((u[1] - (50.0 * -0.05 + 5.0 * -0.5)).abs() < 1e-12);
        let big = State::from([0.0, 0.0, 3.0, 0.0, 0.0, 0.0]);
        assert_eq!(c.control(0.0, &big, 0), Vector2::new(30.0, 0.0));
        assert_eq!(
            StandardGains::from_table([1.0, 2.0, 3.0, 4.0, 5.0]).to_table(),
            [1.0, 2.0, 3.0, 4.0, 5.0]
        );
    }

    #[test]
    fn standard_jacobian_matches_finite_differences_and_vanishes_when_saturated() {
        let mut c =
            StandardController::new(StandardGains::from_table([100.0, 50.0, 10.0, 5.0, 0.1]));
        let x = State::from([0.1, -0.05, 0.2, 0.3, 0.2, -0.1]);
        let a = c.control_jacobian(0.0, &x, 0);
        let n = fd_control_jacobian(&mut c, 0.0, &x, 0);
        assert!((a - n).abs().max() < 1e-6, "{a} vs {n}");
        assert!(a.abs().max() > 1.0);
        // Torso far from α: u1 saturates, its row is zero; u2 is not saturated.
        let big = State::from([0.0, 0.0, 3.0, 0.0, 0.0, 0.0]);
        let a = c.control_jacobian(0.0, &big, 0);
        assert_eq!(a.row(0).abs().max(), 0.0);
        assert!((a.row(1) - n.row(1)).abs().max() < 1e-6);
        assert!(a.row(1).abs().max() > 1.0);
    }
}
