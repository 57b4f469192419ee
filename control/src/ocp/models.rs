//! The running and terminal action models of the report's problem and its shooting problem.

use core::marker::PhantomData;

use biped_dynamics::dynamics::{split_state, state};
use biped_dynamics::model::point;
use biped_dynamics::{DefaultModel, Model, Trig};
use box_fddp::action::{RunningData, RunningModel, TerminalData, TerminalModel};
use box_fddp::fddp::{BoxFddp, FddpSettings};
use box_fddp::problem::ShootingProblem;
use nalgebra::Vector3;

use super::numerics::DynamicsCache;
use super::params::{reference, OcpError, OcpParams, TerminalPull};
use super::{Control, State, NU, NX};
use crate::Matrix;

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
    /// Constant horizontal hip force in the dynamics (N, + forwards).
    pub hip_force: f64,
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
            hip_force: p.hip_force,
            _model: PhantomData,
        }
    }

    /// A node with the dynamics of step `dt`, torque bound `u_max` and hip force `hip_force`
    /// and no cost.
    pub fn dynamics(dt: f64, u_max: f64, hip_force: f64) -> Self {
        Self {
            dt,
            z_ref: 0.0,
            alpha: 0.0,
            w_foot: 0.0,
            w_torso: 0.0,
            w_control: 0.0,
            u_max,
            hip_force,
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

impl<M: Model> BipedRunning<M> {
    /// `∂x⁺/∂F`, the step's derivative in the hip force `F` at the point of the last `calc`
    /// or `calc_diff` of `d`: `q̈` gains `M⁻¹ J_hip,xᵀ` per newton, so
    /// `∂q⁺/∂F = dt² M⁻¹ J_hip,xᵀ` and `∂q̇⁺/∂F = dt M⁻¹ J_hip,xᵀ`.
    pub fn force_derivative(&self, d: &RunningData<NX, NU, DynamicsCache>) -> State {
        let c = &d.extra;
        let a = c.minv.matrix() * M::point_jacobians(&c.tr)[point::HIP].row(0).transpose();
        let dt = self.dt;
        state(&(a * (dt * dt)), &(a * dt))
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
        let (c, n) = DynamicsCache::with_numerator::<M>(x, u, self.hip_force);
        // The semi-implicit Euler step arranged for a short dependency chain from `x` to `x⁺`
        // (one multiplication and one addition after the division):
        // `q̇⁺ = q̇ + (dt n) / det M`, `q⁺ = (q + dt q̇) + (dt² n) / det M`.
        let (q, dq) = split_state(x);
        let r = c.minv.inv_det;
        d.xnext = state(&((q + dq * dt) + (n * (dt * dt)) * r), &(dq + (n * dt) * r));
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
            d.extra = DynamicsCache::compute::<M>(x, u, self.hip_force);
        }
        let c = &d.extra;
        let dt = self.dt;
        let dt2 = dt * dt;
        let dq = Vector3::new(x[3], x[4], x[5]);
        // ∂q̈/∂q = −M⁻¹ ∂ID/∂q, ∂q̈/∂q̇ = −M⁻¹ ∂ID/∂q̇, ∂q̈/∂u = M⁻¹ B; with q⁺ = q + dt q̇ + dt² q̈
        // and q̇⁺ = q̇ + dt q̈, Fx = [[I + dt² ∂q̈/∂q, dt I + dt² ∂q̈/∂q̇], [dt ∂q̈/∂q, I + dt ∂q̈/∂q̇]].
        let (mut id_q, id_dq) = M::inverse_dynamics_partials(&c.tr, &dq, &c.ddq);
        if self.hip_force != 0.0 {
            // ∂q̈/∂q = M⁻¹ (∂τ_ext/∂q − ∂ID/∂q): the hip's x = l1 sin q1 (eq 3), so
            // τ_ext = (l1 cos q1 F, 0, 0) and ∂τ_ext,1/∂q1 = −x_hip F.
            id_q[(0, 0)] += M::points(&c.tr)[point::HIP][0] * self.hip_force;
        }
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
    /// A terminal pull ([`TerminalPull`]; `None`: the report's terminal cost).
    pub pull: Option<TerminalPull>,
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
            pull: p.terminal,
            _model: PhantomData,
        }
    }

    /// The pull's cost at `x` (0 without one).
    pub fn pull_cost(&self, x: &State) -> f64 {
        self.pull.map_or(0.0, |p| {
            let e = x - State::from(p.state);
            State::from(p.gradient).dot(&e) + 0.5 * p.weight * e.norm_squared()
        })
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
        d.cost = self.cost_terms(x).iter().sum::<f64>() + self.pull_cost(x);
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
        if let Some(p) = &self.pull {
            lx += State::from(p.gradient) + (x - State::from(p.state)) * p.weight;
            for i in 0..NX {
                lxx[(i, i)] += p.weight;
            }
        }
        d.lx = lx;
        d.lxx = lxx;
    }

    /// Weighted squares with non-negative weights (a pull's linear term can be negative).
    #[inline]
    fn cost_is_nonnegative(&self) -> bool {
        self.pull.is_none()
            && [self.w_step, self.w_height, self.w_torso]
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
