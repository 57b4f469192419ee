//! The solved one-step plan seen as a cycle of `N + 1` *positions*: positions `0 … N−1` are
//! the report's running nodes (§3.3), position `N` is the impact at the planned touchdown
//! `T`, after which the next step's plan starts again at position 0 (the plan is the same
//! every step, as the report's controller replays it). A horizon of `H` nodes starting at
//! position `p` covers positions `p, p+1, …` (mod `N + 1`), and ends on the value function
//! of the position after its last node.

use biped_dynamics::Model;

use super::nodes::{ImpactNode, MpcNode, ValueTerminal};
use crate::ocp::{BipedOcp, BipedRunning, BipedTerminal, Control, Gain, State};
use crate::Matrix;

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
        }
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
        if p < n {
            MpcNode::Run(self.running[p])
        } else {
            let last = &self.running[n - 1];
            MpcNode::Impact(ImpactNode {
                step_cost: self.terminal,
                next_x: self.xs[0],
                next_vx: self.vx[0],
                w_control: last.dt * last.w_control,
                u_max: last.u_max,
            })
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
        self.gains.get(p).copied().unwrap_or_else(Gain::zeros)
    }

    /// The states `x*_0 … x*_N`.
    #[inline]
    pub fn states(&self) -> &[State] {
        &self.xs
    }

    /// The terminal cost of a horizon whose last state is at position `p`.
    #[inline]
    pub fn value(&self, p: usize) -> ValueTerminal {
        ValueTerminal {
            x_ref: self.xs[p],
            vx: self.vx[p],
            vxx: self.vxx[p],
        }
    }
}
