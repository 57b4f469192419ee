//! The action models of the periodic free-time problem: the state `z = (x, h, r)` carries the
//! walker's state `x`, the time step `h` and the step's initial state `r = x0`, both held
//! constant along the horizon; a first *selector* node chooses them with its control.

use core::marker::PhantomData;

use biped_dynamics::dynamics::{impact_jacobian, split_state};
use biped_dynamics::{DefaultModel, Model, Trig};
use box_fddp::action::{RunningData, RunningModel, TerminalData, TerminalModel};
use nalgebra::Vector3;

use crate::ocp::{BipedRunning, Control, DynamicsCache, State, NU, NX};
use crate::{Matrix, Vector};

/// Dimension of the augmented state `z = (x, h, r)`: 6 + 1 + 6.
pub const GX: usize = 13;
/// Dimension of the augmented control: the selector's 7 choices (`δx0`, `δh`); a step node
/// uses the first two (the hip torques) and regularises the others to zero.
pub const GU: usize = 7;
/// Number of terminal equality constraints: periodicity (6), touchdown (1), target (1).
pub const NC: usize = 8;

/// The shortest step of a gait (m): it walks forwards.
pub const MIN_STEP: f64 = 0.05;

/// Index of the time step `h` in `z`.
pub const H: usize = NX;
/// Index of the first component of `r = x0` in `z`.
pub const R0: usize = NX + 1;

/// Augmented state.
pub type GaitState = Vector<GX>;
/// Augmented control.
pub type GaitControl = Vector<GU>;

/// The walker's state `x` of `z`.
#[inline]
pub fn walker_state(z: &GaitState) -> State {
    State::from_fn(|i, _| z[i])
}

/// The step's initial state `r` of `z`.
#[inline]
pub fn initial_state(z: &GaitState) -> State {
    State::from_fn(|i, _| z[R0 + i])
}

/// `z = (x, h, r)`.
pub fn augmented(x: &State, h: f64, r: &State) -> GaitState {
    GaitState::from_fn(|i, _| match i {
        i if i < NX => x[i],
        H => h,
        i => r[i - R0],
    })
}

/// What the step must reach, as an equality at the last node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GaitTarget {
    /// Mean velocity over the step, step length / duration (m/s).
    Velocity(f64),
    /// Step frequency, 1 / duration (Hz).
    Frequency(f64),
    /// Step length, the swing foot's `x` at touchdown (m).
    StepLength(f64),
}

impl GaitTarget {
    /// The target's value.
    pub fn value(&self) -> f64 {
        match *self {
            GaitTarget::Velocity(v) | GaitTarget::Frequency(v) | GaitTarget::StepLength(v) => v,
        }
    }

    /// The criterion's name (`velocity`, `frequency`, `step_length`).
    pub fn name(&self) -> &'static str {
        match self {
            GaitTarget::Velocity(_) => "velocity",
            GaitTarget::Frequency(_) => "frequency",
            GaitTarget::StepLength(_) => "step_length",
        }
    }

    /// The criterion's value for a step of length `length` (m) and duration `duration` (s).
    pub fn achieved(&self, length: f64, duration: f64) -> f64 {
        match self {
            GaitTarget::Velocity(_) => length / duration,
            GaitTarget::Frequency(_) => 1.0 / duration,
            GaitTarget::StepLength(_) => length,
        }
    }
}

/// A multiplier and penalty of an augmented-Lagrangian term.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Penalty {
    /// The multiplier estimate λ.
    pub lambda: f64,
    /// The penalty ρ (0: no term).
    pub rho: f64,
}

/// A running node: the selector (first node) or a step node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaitRunning<M: Model = DefaultModel> {
    /// The step node's dynamics and running cost (its `dt` is replaced by the state's `h`);
    /// `None`: the selector, `z₁ = (r + u₀…₅, h + u₆, r + u₀…₅)`.
    pub step: Option<BipedRunning<M>>,
    /// The swing foot's clearance `z_swf ≥ ground` at this node, by the
    /// Powell–Hestenes–Rockafellar term `max(0, λ + ρ (ground − z_swf))² / (2ρ)`
    /// (`rho = 0`: none).
    pub clearance: Penalty,
    /// The ground height (m).
    pub ground: f64,
    /// Weight of `½ ε |u|²` on the selector's and the unused controls.
    pub regularisation: f64,
    _model: PhantomData<M>,
}

impl<M: Model> GaitRunning<M> {
    /// The selector node.
    pub fn selector(regularisation: f64) -> Self {
        GaitRunning {
            step: None,
            clearance: Penalty::default(),
            ground: 0.0,
            regularisation,
            _model: PhantomData,
        }
    }

    /// A step node with `step`'s dynamics and cost.
    pub fn step(step: BipedRunning<M>, ground: f64, regularisation: f64) -> Self {
        GaitRunning {
            step: Some(step),
            clearance: Penalty::default(),
            ground,
            regularisation,
            _model: PhantomData,
        }
    }

    /// The clearance residual `ground − z_swf(x)` (≤ 0 when clear) at `z`.
    pub fn clearance_residual(&self, z: &GaitState) -> f64 {
        let tr = Trig::new(&Vector3::new(z[0], z[1], z[2]));
        self.ground - M::swing_foot(&tr)[1]
    }
}

fn torques(u: &GaitControl) -> Control {
    Control::new(u[0], u[1])
}

impl<M: Model> RunningModel<GX, GU> for GaitRunning<M> {
    type Extra = RunningData<NX, NU, DynamicsCache>;

    fn create_extra(&self) -> Self::Extra {
        RunningData::new(DynamicsCache::empty())
    }

    fn calc(&self, d: &mut RunningData<GX, GU, Self::Extra>, z: &GaitState, u: &GaitControl) {
        let eps = self.regularisation;
        let Some(step) = &self.step else {
            let mut next = *z;
            for i in 0..NX {
                next[i] = z[R0 + i] + u[i];
                next[R0 + i] = z[R0 + i] + u[i];
            }
            next[H] = z[H] + u[NX];
            d.xnext = next;
            d.cost = 0.5 * eps * u.norm_squared();
            return;
        };
        let h = z[H];
        let mut inner = *step;
        inner.dt = h;
        let x = walker_state(z);
        inner.calc(&mut d.extra, &x, &torques(u));
        let mut next = *z;
        for i in 0..NX {
            next[i] = d.extra.xnext[i];
        }
        d.xnext = next;
        let unused: f64 = (NU..GU).map(|j| u[j] * u[j]).sum();
        let mut cost = d.extra.cost + 0.5 * eps * unused;
        if self.clearance.rho > 0.0 {
            let m = self.clearance.lambda + self.clearance.rho * self.clearance_residual(z);
            if m > 0.0 {
                cost += m * m / (2.0 * self.clearance.rho);
            }
        }
        d.cost = cost;
    }

    fn calc_diff(&self, d: &mut RunningData<GX, GU, Self::Extra>, z: &GaitState, u: &GaitControl) {
        let eps = self.regularisation;
        let Some(step) = &self.step else {
            let mut fx = Matrix::<GX, GX>::zeros();
            let mut fu = Matrix::<GX, GU>::zeros();
            for i in 0..NX {
                fx[(i, R0 + i)] = 1.0;
                fx[(R0 + i, R0 + i)] = 1.0;
                fu[(i, i)] = 1.0;
                fu[(R0 + i, i)] = 1.0;
            }
            fx[(H, H)] = 1.0;
            fu[(H, NX)] = 1.0;
            d.fx = fx;
            d.fu = fu;
            d.lx = GaitState::zeros();
            d.lu = u * eps;
            d.lxx = Matrix::zeros();
            d.luu = Matrix::<GU, GU>::identity() * eps;
            d.lxu = Matrix::zeros();
            return;
        };
        let h = z[H];
        let mut inner = *step;
        inner.dt = h;
        let x = walker_state(z);
        inner.calc_diff(&mut d.extra, &x, &torques(u));
        let e = &d.extra;
        let (_, dq) = split_state(&x);
        let mut fx = Matrix::<GX, GX>::identity();
        for i in 0..NX {
            for j in 0..NX {
                fx[(i, j)] = e.fx[(i, j)];
            }
        }
        // q̇⁺ = q̇ + h q̈, q⁺ = q + h q̇ + h² q̈: ∂q̇⁺/∂h = q̈, ∂q⁺/∂h = q̇ + 2h q̈.
        for i in 0..3 {
            let a = (e.xnext[i + 3] - dq[i]) / h;
            fx[(i, H)] = dq[i] + 2.0 * h * a;
            fx[(i + 3, H)] = a;
        }
        let mut fu = Matrix::<GX, GU>::zeros();
        for i in 0..NX {
            for j in 0..NU {
                fu[(i, j)] = e.fu[(i, j)];
            }
        }
        let mut lx = GaitState::zeros();
        let mut lxx = Matrix::<GX, GX>::zeros();
        for i in 0..NX {
            lx[i] = e.lx[i];
            for j in 0..NX {
                lxx[(i, j)] = e.lxx[(i, j)];
            }
        }
        // The cost is h·ℓ(x, u): its h-derivative is ℓ (the cross terms are left out, as
        // Gauss–Newton leaves out the dynamics' curvature).
        lx[H] = e.cost / h;
        let mut lu = GaitControl::zeros();
        let mut luu = Matrix::<GU, GU>::zeros();
        for j in 0..NU {
            lu[j] = e.lu[j];
            for k in 0..NU {
                luu[(j, k)] = e.luu[(j, k)];
            }
        }
        for j in NU..GU {
            lu[j] = eps * u[j];
            luu[(j, j)] = eps;
        }
        if self.clearance.rho > 0.0 {
            let tr = Trig::new(&Vector3::new(z[0], z[1], z[2]));
            let c = self.ground - M::swing_foot(&tr)[1];
            let m = self.clearance.lambda + self.clearance.rho * c;
            if m > 0.0 {
                let jz = M::swing_foot_jacobian(&tr);
                for i in 0..3 {
                    lx[i] -= m * jz[(1, i)];
                    for k in 0..3 {
                        lxx[(i, k)] += self.clearance.rho * jz[(1, i)] * jz[(1, k)];
                    }
                }
            }
        }
        d.fx = fx;
        d.fu = fu;
        d.lx = lx;
        d.lu = lu;
        d.lxx = lxx;
        d.luu = luu;
        d.lxu = Matrix::zeros();
    }

    fn u_lb(&self) -> GaitControl {
        let m = self.step.map_or(f64::INFINITY, |s| s.u_max);
        GaitControl::from_fn(|j, _| if j < NU { -m } else { f64::NEG_INFINITY })
    }

    fn u_ub(&self) -> GaitControl {
        let m = self.step.map_or(f64::INFINITY, |s| s.u_max);
        GaitControl::from_fn(|j, _| if j < NU { m } else { f64::INFINITY })
    }

    fn has_control_limits(&self) -> bool {
        self.step.is_some_and(|s| s.u_max.is_finite())
    }
}

/// The last node: the terminal equalities `c(z_N) = 0` by augmented-Lagrangian terms
/// `λᵀc + ½ρ‖c‖²` (Gauss–Newton Hessian `ρ JᵀJ`), and the torso term of the running cost.
///
/// `c = (Δ(x_N) − r, z_swf(x_N) − ground, target)`: periodicity through the impact map with
/// the relabelling, touchdown on the last node, and the target (velocity
/// `x_swf − v N h`, frequency `N h − 1/f`, step length `x_swf − L`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GaitTerminal<M: Model = DefaultModel> {
    /// Step nodes `N` (the duration is `N h`).
    pub nodes: usize,
    /// The ground height (m).
    pub ground: f64,
    /// The target.
    pub target: GaitTarget,
    /// Desired torso angle (rad) of the torso term.
    pub alpha: f64,
    /// Coefficient of `(q3 − α)²` at the last node (0: none).
    pub w_torso: f64,
    /// Multipliers λ of `c`.
    pub lambda: [f64; NC],
    /// Penalty ρ.
    pub rho: f64,
    /// The shortest step `L_min` (m): the inequality `x_swf(x_N) ≥ L_min` (the walker steps
    /// forwards), by the Powell–Hestenes–Rockafellar term with `forward`.
    pub min_step: f64,
    /// Multiplier and penalty of the forward-step inequality.
    pub forward: Penalty,
    _model: PhantomData<M>,
}

impl<M: Model> GaitTerminal<M> {
    /// The terminal node of `nodes` step nodes for `target`, multipliers zero.
    pub fn new(nodes: usize, ground: f64, target: GaitTarget, alpha: f64, w_torso: f64) -> Self {
        GaitTerminal {
            nodes,
            ground,
            target,
            alpha,
            w_torso,
            lambda: [0.0; NC],
            rho: 0.0,
            min_step: MIN_STEP,
            forward: Penalty::default(),
            _model: PhantomData,
        }
    }

    /// The forward-step residual `L_min − x_swf(x_N)` (≤ 0 when the step is long enough).
    pub fn forward_residual(&self, z: &GaitState) -> f64 {
        let tr = Trig::new(&Vector3::new(z[0], z[1], z[2]));
        self.min_step - M::swing_foot(&tr)[0]
    }

    /// The forward-step term's multiplier `max(0, λ + ρ (L_min − x_swf))` at `z` (0 without
    /// the term) and `∂x_swf/∂q`.
    pub fn forward_multiplier(&self, z: &GaitState) -> (f64, [f64; 3]) {
        let tr = Trig::new(&Vector3::new(z[0], z[1], z[2]));
        let j = M::swing_foot_jacobian(&tr);
        let m = if self.forward.rho > 0.0 {
            (self.forward.lambda + self.forward.rho * self.forward_residual(z)).max(0.0)
        } else {
            0.0
        };
        (m, [j[(0, 0)], j[(0, 1)], j[(0, 2)]])
    }

    /// `c(z)` and `∂c/∂z`; `None` when the impact map is singular.
    pub fn constraints(
        &self,
        z: &GaitState,
    ) -> Option<(Vector<NC>, nalgebra::SMatrix<f64, NC, GX>)> {
        let x = walker_state(z);
        let (q, dq) = split_state(&x);
        let imp = impact_jacobian::<M>(&q, &dq)?;
        let tr = Trig::new(&q);
        let foot = M::swing_foot(&tr);
        let jf = M::swing_foot_jacobian(&tr);
        let mut c = Vector::<NC>::zeros();
        let mut j = nalgebra::SMatrix::<f64, NC, GX>::zeros();
        for i in 0..3 {
            c[i] = imp.impact.q_plus[i] - z[R0 + i];
            c[i + 3] = imp.impact.dq_plus[i] - z[R0 + 3 + i];
        }
        for i in 0..NX {
            for k in 0..NX {
                j[(i, k)] = imp.jacobian[(i, k)];
            }
            j[(i, R0 + i)] = -1.0;
        }
        c[6] = foot[1] - self.ground;
        for k in 0..3 {
            j[(6, k)] = jf[(1, k)];
        }
        let n = self.nodes as f64;
        let h = z[H];
        match self.target {
            GaitTarget::Velocity(v) => {
                c[7] = foot[0] - v * n * h;
                for k in 0..3 {
                    j[(7, k)] = jf[(0, k)];
                }
                j[(7, H)] = -v * n;
            }
            GaitTarget::Frequency(f) => {
                c[7] = n * h - 1.0 / f;
                j[(7, H)] = n;
            }
            GaitTarget::StepLength(l) => {
                c[7] = foot[0] - l;
                for k in 0..3 {
                    j[(7, k)] = jf[(0, k)];
                }
            }
        }
        Some((c, j))
    }
}

impl<M: Model> TerminalModel<GX> for GaitTerminal<M> {
    type Extra = ();

    fn create_extra(&self) {}

    fn calc(&self, d: &mut TerminalData<GX, ()>, z: &GaitState) {
        let rt = z[2] - self.alpha;
        d.cost = self.w_torso * rt * rt
            + match self.constraints(z) {
                Some((c, _)) => (0..NC)
                    .map(|i| self.lambda[i] * c[i] + 0.5 * self.rho * c[i] * c[i])
                    .sum(),
                None => f64::NAN,
            };
        let (m, _) = self.forward_multiplier(z);
        if m > 0.0 {
            d.cost += m * m / (2.0 * self.forward.rho);
        }
    }

    fn calc_diff(&self, d: &mut TerminalData<GX, ()>, z: &GaitState) {
        let mut lx = GaitState::zeros();
        let mut lxx = Matrix::<GX, GX>::zeros();
        if let Some((c, j)) = self.constraints(z) {
            let m = Vector::<NC>::from_fn(|i, _| self.lambda[i] + self.rho * c[i]);
            lx = j.transpose() * m;
            lxx = j.transpose() * j * self.rho;
        }
        lx[2] += 2.0 * self.w_torso * (z[2] - self.alpha);
        lxx[(2, 2)] += 2.0 * self.w_torso;
        let (m, jx) = self.forward_multiplier(z);
        if m > 0.0 {
            for i in 0..3 {
                lx[i] -= m * jx[i];
                for k in 0..3 {
                    lxx[(i, k)] += self.forward.rho * jx[i] * jx[k];
                }
            }
        }
        d.lx = lx;
        d.lxx = lxx;
    }
}
