//! The action models of the hybrid horizon: a node is either one of the report's running
//! nodes (semi-implicit Euler step and running cost, §3.3) or an impact node, which applies
//! the impact map `Δ` of eqs 19–28 with its exact Jacobian `DΔ` and charges the step's
//! terminal cost (step length, foot on the ground, torso) at the pre-impact state. The
//! horizon ends on a quadratic model of the one-step problem's value function at the node
//! where it stops (a reference-tracking terminal cost).

use biped_dynamics::dynamics::impact_jacobian;
use biped_dynamics::{DefaultModel, Model};
use box_fddp::action::{RunningData, RunningModel, TerminalData, TerminalModel};
use box_fddp::fddp::BoxFddp;
use box_fddp::problem::ShootingProblem;
use nalgebra::Vector3;

use crate::ocp::{BipedRunning, BipedTerminal, Control, DynamicsCache, State, NU, NX};
use crate::Matrix;

/// An impact node: `x⁺ = Δ(x⁻)` at a fixed (planned) time, the step's terminal cost at `x⁻`,
/// a small control cost `w_u |u|²` that keeps the (unused) control at zero, and the
/// periodicity term `−v⁺ᵀ (Δ(x⁻) − x⁺*)`: the nodes after the impact continue with the next
/// step's costs up to its value function, whose first-order part at the planned post-impact
/// state `x⁺*` this term removes, so that what the horizon sees of the next step is its
/// curvature about the planned start (the one-step plan, which ignores the next step, stays
/// optimal for a horizon that crosses the impact when the plan is a limit cycle,
/// `Δ(x*_N) = x⁺*`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImpactNode<M: Model = DefaultModel> {
    /// The terminal cost of the step that ends here.
    pub step_cost: BipedTerminal<M>,
    /// The planned post-impact state `x⁺*` (the plan's `x0`).
    pub next_x: State,
    /// The gradient `v⁺` of the next step's value function at `x⁺*`.
    pub next_vx: State,
    /// Coefficient of `|u|²` (the running nodes' `dt·w_u`).
    pub w_control: f64,
    /// Torque bound.
    pub u_max: f64,
}

/// A running node that tracks the plan: the report's semi-implicit Euler step with the cost
/// `(Π e)ᵀ Q (Π e) + r |u − u*|²`, `e = x − x*`, `Π = I − t e₁ᵀ` the projection along the
/// orbit tangent `d = t·d₁` and `Q` diagonal (`Q`, `r` already ×dt). Kept small: the horizon's
/// nodes are rewritten every tick.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackNode<M: Model = DefaultModel> {
    /// Time step (s).
    pub dt: f64,
    /// Torque bound (N·m).
    pub u_max: f64,
    /// Hip force in the dynamics (N).
    pub hip_force: f64,
    /// The plan's state here.
    pub x_ref: State,
    /// The plan's control here.
    pub u_ref: Control,
    /// `t = d / d₁` of the projection.
    pub tangent: State,
    /// Diagonal of the state weight (×dt).
    pub q: State,
    /// Control weight (×dt).
    pub r: f64,
    pub(crate) _model: core::marker::PhantomData<M>,
}

impl<M: Model> TrackNode<M> {
    /// The dynamics: a running node without cost.
    #[inline(always)]
    fn model(&self) -> BipedRunning<M> {
        BipedRunning::dynamics(self.dt, self.u_max, self.hip_force)
    }

    /// `Π e`.
    #[inline(always)]
    fn project(&self, e: &State) -> State {
        e - self.tangent * e[0]
    }

    /// `Π`.
    fn projection(&self) -> Matrix<NX, NX> {
        let mut p = Matrix::<NX, NX>::identity();
        for r in 0..NX {
            p[(r, 0)] -= self.tangent[r];
        }
        p
    }
}

/// A node of the hybrid horizon.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum MpcNode<M: Model = DefaultModel> {
    /// A running node of the report's problem.
    Run(BipedRunning<M>),
    /// A running node tracking the plan.
    Track(TrackNode<M>),
    /// An impact node.
    Impact(ImpactNode<M>),
}

impl<M: Model> ImpactNode<M> {
    /// The post-impact state `Δ(x)`, NaN where the impact map is singular.
    #[inline]
    pub fn apply(x: &State) -> State {
        let q = Vector3::new(x[0], x[1], x[2]);
        let dq = Vector3::new(x[3], x[4], x[5]);
        match biped_dynamics::dynamics::impact::<M>(&q, &dq) {
            Some(i) => biped_dynamics::dynamics::state(&i.q_plus, &i.dq_plus),
            None => State::repeat(f64::NAN),
        }
    }
}

impl<M: Model> RunningModel<NX, NU> for MpcNode<M> {
    type Extra = DynamicsCache;

    fn create_extra(&self) -> DynamicsCache {
        DynamicsCache::empty()
    }

    #[inline(always)]
    fn calc(&self, d: &mut RunningData<NX, NU, DynamicsCache>, x: &State, u: &Control) {
        match self {
            MpcNode::Run(m) => m.calc(d, x, u),
            MpcNode::Track(m) => {
                m.model().calc(d, x, u);
                let (p, v) = (m.project(&(x - m.x_ref)), u - m.u_ref);
                d.cost = p.dot(&p.component_mul(&m.q)) + m.r * v.norm_squared();
            }
            MpcNode::Impact(m) => {
                d.xnext = ImpactNode::<M>::apply(x);
                d.cost = m.step_cost.cost_terms(x).iter().sum::<f64>()
                    + m.w_control * u.norm_squared()
                    - m.next_vx.dot(&(d.xnext - m.next_x));
            }
        }
    }

    #[inline(always)]
    fn calc_diff(&self, d: &mut RunningData<NX, NU, DynamicsCache>, x: &State, u: &Control) {
        match self {
            MpcNode::Run(m) => m.calc_diff(d, x, u),
            MpcNode::Track(m) => {
                m.model().calc_diff(d, x, u);
                let (p, v) = (m.project(&(x - m.x_ref)), u - m.u_ref);
                // Πᵀ g = g − e₁ (tᵀ g) with g = 2 Q Π e; the Hessian is 2 Πᵀ Q Π.
                let g = p.component_mul(&m.q) * 2.0;
                let mut lx = g;
                lx[0] -= m.tangent.dot(&g);
                d.lx = lx;
                let pi = m.projection();
                d.lxx = pi.transpose() * Matrix::<NX, NX>::from_diagonal(&m.q) * pi * 2.0;
                d.lu = v * (2.0 * m.r);
                d.luu = Matrix::<NU, NU>::identity() * (2.0 * m.r);
                d.lxu = Matrix::<NX, NU>::zeros();
            }
            MpcNode::Impact(m) => {
                let q = Vector3::new(x[0], x[1], x[2]);
                let dq = Vector3::new(x[3], x[4], x[5]);
                d.fx = match impact_jacobian::<M>(&q, &dq) {
                    Some(j) => j.jacobian,
                    None => Matrix::<NX, NX>::repeat(f64::NAN),
                };
                d.fu = Matrix::<NX, NU>::zeros();
                let mut t = TerminalData::<NX, ()>::new(());
                m.step_cost.calc_diff(&mut t, x);
                // The periodicity term's Hessian (second derivatives of Δ) is left out, as
                // the dynamics' are.
                d.lx = t.lx - d.fx.tr_mul(&m.next_vx);
                d.lxx = t.lxx;
                let g = 2.0 * m.w_control;
                d.lu = u * g;
                d.luu = Matrix::<NU, NU>::new(g, 0.0, 0.0, g);
                d.lxu = Matrix::<NX, NU>::zeros();
            }
        }
    }

    #[inline(always)]
    fn u_lb(&self) -> Control {
        Control::repeat(-self.u_max())
    }

    #[inline(always)]
    fn u_ub(&self) -> Control {
        Control::repeat(self.u_max())
    }

    #[inline(always)]
    fn has_control_limits(&self) -> bool {
        self.u_max().is_finite()
    }

    #[inline]
    fn cost_is_nonnegative(&self) -> bool {
        match self {
            MpcNode::Run(m) => m.cost_is_nonnegative(),
            MpcNode::Track(m) => m.r >= 0.0,
            // The periodicity term has either sign.
            MpcNode::Impact(_) => false,
        }
    }
}

impl<M: Model> MpcNode<M> {
    /// The node's torque bound.
    #[inline(always)]
    pub fn u_max(&self) -> f64 {
        match self {
            MpcNode::Run(m) => m.u_max,
            MpcNode::Track(m) => m.u_max,
            MpcNode::Impact(m) => m.u_max,
        }
    }
}

/// The quadratic model `V(x) ≈ V + vxᵀ(x − x*) + ½ (x − x*)ᵀ Vxx (x − x*)` of the one-step
/// problem's value function at one of its nodes (the constant `V` is dropped): the terminal
/// cost of a horizon that stops there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValueTerminal {
    /// The plan's state `x*` at the node.
    pub x_ref: State,
    /// Gradient of the value function at `x*`.
    pub vx: State,
    /// Hessian of the value function at `x*` (symmetric).
    pub vxx: Matrix<NX, NX>,
}

impl ValueTerminal {
    /// A zero cost (placeholder before a plan is known).
    pub fn zero() -> Self {
        Self {
            x_ref: State::zeros(),
            vx: State::zeros(),
            vxx: Matrix::zeros(),
        }
    }
}

impl TerminalModel<NX> for ValueTerminal {
    type Extra = ();

    fn create_extra(&self) {}

    #[inline]
    fn calc(&self, d: &mut TerminalData<NX, ()>, x: &State) {
        let e = x - self.x_ref;
        d.cost = self.vx.dot(&e) + 0.5 * e.dot(&(self.vxx * e));
    }

    #[inline]
    fn calc_diff(&self, d: &mut TerminalData<NX, ()>, x: &State) {
        let e = x - self.x_ref;
        d.lx = self.vx + self.vxx * e;
        d.lxx = self.vxx;
    }
}

/// The shooting problem of the hybrid horizon.
pub type MpcProblem<M = DefaultModel> = ShootingProblem<NX, NU, MpcNode<M>, ValueTerminal>;
/// Box-FDDP on the hybrid horizon.
pub type MpcSolver<M = DefaultModel> = BoxFddp<NX, NU, MpcNode<M>, ValueTerminal>;
