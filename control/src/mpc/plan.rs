//! The solved one-step plan seen as a cycle of `N + 1` *positions*: positions `0 … N−1` are
//! the report's running nodes (§3.3), position `N` is the impact at the planned touchdown
//! `T`, after which the next step's plan starts again at position 0 (the plan is the same
//! every step, as the report's controller replays it). A horizon of `H` nodes starting at
//! position `p` covers positions `p, p+1, …` (mod `N + 1`), and ends on the value function
//! of the position after its last node.

use biped_dynamics::Model;

use super::nodes::{ImpactNode, MpcNode, TrackNode, ValueTerminal};
use crate::ocp::{BipedOcp, BipedRunning, BipedTerminal, Control, Gain, State};
use crate::periodic::{PeriodicGains, PeriodicWeights};
use crate::Matrix;

/// The tracking costs of a plan (see [`CyclePlan::with_tracking`]).
#[derive(Clone, Debug)]
struct Tracking {
    /// Diagonal of `Q` (×dt).
    q: State,
    /// `t_k = d_k / d_k,1` of the projections `Π_k = I − t_k e₁ᵀ`, per running node.
    tangents: Vec<State>,
    /// `r` (×dt).
    r: f64,
    /// `2 Π_kᵀ P_k Π_k`, `k = 0 … N`: the Hessians of the periodic value function.
    vxx: Vec<Matrix<6, 6>>,
    /// The periodic gains `K_k Π_k`.
    gains: Vec<Gain>,
}

/// The one-step plan with its value function, as the MPC reads it.
#[derive(Clone, Debug)]
pub struct CyclePlan<M: Model> {
    running: Vec<BipedRunning<M>>,
    terminal: BipedTerminal<M>,
    xs: Vec<State>,
    us: Vec<Control>,
    gains: Vec<Gain>,
    vx: Vec<State>,
    vxx: Vec<Matrix<6, 6>>,
    dt: f64,
    tracking: Option<Tracking>,
}

impl<M: Model> CyclePlan<M> {
    /// The plan of a solved problem (its models, trajectory and value function).
    pub fn from_ocp(ocp: &BipedOcp<M>) -> Self {
        let s = ocp.solver();
        let pb = s.problem();
        let vxx = s.vxx().iter().map(|v| (v + v.transpose()) * 0.5).collect();
        Self {
            running: pb.running_models().to_vec(),
            terminal: *pb.terminal_model(),
            xs: ocp.xs().to_vec(),
            us: ocp.us().to_vec(),
            gains: ocp.feedback_gains().to_vec(),
            vx: s.vx().to_vec(),
            vxx,
            dt: ocp.params().dt,
            tracking: None,
        }
    }

    /// The plan with tracking costs instead of the report's task costs: running nodes charge
    /// the transverse error `eᵀ Q e + r |u − u*|²` of the periodic Riccati recursion
    /// ([`crate::periodic`], with its weights and projections `Π_k`), the impact node only a
    /// small control cost, and the horizon ends on the periodic value function
    /// `(x − x*_k)ᵀ Π_kᵀ P_k Π_k (x − x*_k)`. Unconstrained, a long horizon then plays the
    /// orbit-stabilising gains; with the torque box, it plans around the saturation.
    pub fn with_tracking(mut self, g: &PeriodicGains, w: &PeriodicWeights) -> Self {
        let n = self.nodes();
        self.tracking = Some(Tracking {
            q: State::from(w.q) * self.dt,
            tangents: (0..n)
                .map(|k| {
                    State::from_fn(|r, _| f64::from(u8::from(r == 0)) - g.projections[k][(r, 0)])
                })
                .collect(),
            r: w.r * self.dt,
            vxx: g.values.iter().map(|v| v * 2.0).collect(),
            gains: g.gains.clone(),
        });
        self
    }

    /// Whether the plan carries tracking costs.
    pub fn is_tracking(&self) -> bool {
        self.tracking.is_some()
    }

    /// Number of running nodes `N` of one step.
    #[inline]
    pub fn nodes(&self) -> usize {
        self.running.len()
    }

    /// Positions per cycle, `N + 1`.
    #[inline]
    pub fn period(&self) -> usize {
        self.running.len() + 1
    }

    /// The nodes' time step (s).
    #[inline]
    pub fn dt(&self) -> f64 {
        self.dt
    }

    /// Position `p` advanced by `i` nodes.
    #[inline]
    pub fn advance(&self, p: usize, i: usize) -> usize {
        (p + i) % self.period()
    }

    /// The action model at position `p`.
    #[inline]
    pub fn node(&self, p: usize) -> MpcNode<M> {
        let n = self.nodes();
        let last = &self.running[n - 1];
        match (&self.tracking, p < n) {
            (None, true) => MpcNode::Run(self.running[p]),
            (Some(t), true) => {
                let m = &self.running[p];
                MpcNode::Track(TrackNode {
                    dt: m.dt,
                    u_max: m.u_max,
                    hip_force: m.hip_force,
                    x_ref: self.xs[p],
                    u_ref: self.us[p],
                    tangent: t.tangents[p],
                    q: t.q,
                    r: t.r,
                    _model: core::marker::PhantomData,
                })
            }
            (None, false) => MpcNode::Impact(ImpactNode {
                step_cost: self.terminal,
                next_x: self.xs[0],
                next_vx: self.vx[0],
                w_control: last.dt * last.w_control,
                u_max: last.u_max,
            }),
            (Some(t), false) => {
                let mut step_cost = self.terminal;
                step_cost.w_step = 0.0;
                step_cost.w_height = 0.0;
                step_cost.w_torso = 0.0;
                MpcNode::Impact(ImpactNode {
                    step_cost,
                    next_x: self.xs[0],
                    next_vx: State::zeros(),
                    w_control: t.r,
                    u_max: last.u_max,
                })
            }
        }
    }

    /// The plan's state at position `p` (position `N`: the pre-impact state).
    #[inline]
    pub fn state(&self, p: usize) -> State {
        self.xs[p]
    }

    /// The plan's control at position `p` (zero at the impact).
    #[inline]
    pub fn control(&self, p: usize) -> Control {
        self.us.get(p).copied().unwrap_or_else(Control::zeros)
    }

    /// The plan's feedback gain at position `p` in Crocoddyl's sign, `u = u* − K (x − x*)`
    /// (zero at the impact).
    #[inline]
    pub fn gain(&self, p: usize) -> Gain {
        let gains = self.tracking.as_ref().map_or(&self.gains, |t| &t.gains);
        gains.get(p).copied().unwrap_or_else(Gain::zeros)
    }

    /// The states `x*_0 … x*_N`.
    #[inline]
    pub fn states(&self) -> &[State] {
        &self.xs
    }

    /// The terminal cost of a horizon whose last state is at position `p`.
    #[inline]
    pub fn value(&self, p: usize) -> ValueTerminal {
        match &self.tracking {
            None => ValueTerminal {
                x_ref: self.xs[p],
                vx: self.vx[p],
                vxx: self.vxx[p],
            },
            Some(t) => ValueTerminal {
                x_ref: self.xs[p],
                vx: State::zeros(),
                vxx: t.vxx[p],
            },
        }
    }
}
