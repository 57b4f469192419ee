//! The shooting problem: initial state, one running model per node (possibly with different
//! parameters, e.g. a time-varying reference), one terminal model, and their preallocated
//! data (Crocoddyl's `ShootingProblem`).

use crate::action::{RunningData, RunningModel, TerminalData, TerminalModel};
use crate::Vector;

/// Optimal-control problem in shooting form over `N = running_models.len()` intervals:
/// states `x_0 … x_N`, controls `u_0 … u_{N-1}`,
/// `min Σ_t l_t(x_t, u_t) + l_T(x_N)` s.t. `x_{t+1} = f_t(x_t, u_t)`, `x_0 = x0`.
pub struct ShootingProblem<const NX: usize, const NU: usize, R, T>
where
    R: RunningModel<NX, NU>,
    T: TerminalModel<NX>,
{
    pub(crate) x0: Vector<NX>,
    pub(crate) running_models: Vec<R>,
    pub(crate) terminal_model: T,
    pub(crate) running_datas: Vec<RunningData<NX, NU, R::Extra>>,
    pub(crate) terminal_data: TerminalData<NX, T::Extra>,
}

impl<const NX: usize, const NU: usize, R, T> ShootingProblem<NX, NU, R, T>
where
    R: RunningModel<NX, NU>,
    T: TerminalModel<NX>,
{
    /// Builds the problem and allocates one data per node.
    ///
    /// # Panics
    /// If `running_models` is empty.
    pub fn new(x0: Vector<NX>, running_models: Vec<R>, terminal_model: T) -> Self {
        assert!(
            !running_models.is_empty(),
            "a shooting problem needs at least one running model"
        );
        let running_datas = running_models.iter().map(|m| m.create_data()).collect();
        let terminal_data = terminal_model.create_data();
        Self {
            x0,
            running_models,
            terminal_model,
            running_datas,
            terminal_data,
        }
    }

    /// Number of intervals `N` (there are `N + 1` states and `N` controls).
    #[inline]
    pub fn horizon(&self) -> usize {
        self.running_models.len()
    }

    /// Initial state.
    #[inline]
    pub fn x0(&self) -> &Vector<NX> {
        &self.x0
    }

    /// Changes the initial state (e.g. between MPC solves).
    #[inline]
    pub fn set_x0(&mut self, x0: Vector<NX>) {
        self.x0 = x0;
    }

    /// Running models, one per interval.
    #[inline]
    pub fn running_models(&self) -> &[R] {
        &self.running_models
    }

    /// Mutable running models (e.g. to update a reference); the data stay valid as long as
    /// the models' `Extra` layout does not depend on the changed parameters.
    #[inline]
    pub fn running_models_mut(&mut self) -> &mut [R] {
        &mut self.running_models
    }

    /// Terminal model.
    #[inline]
    pub fn terminal_model(&self) -> &T {
        &self.terminal_model
    }

    /// Mutable terminal model.
    #[inline]
    pub fn terminal_model_mut(&mut self) -> &mut T {
        &mut self.terminal_model
    }

    /// Per-node running data (as left by the last `calc`/`calc_diff`).
    #[inline]
    pub fn running_datas(&self) -> &[RunningData<NX, NU, R::Extra>] {
        &self.running_datas
    }

    /// Terminal data.
    #[inline]
    pub fn terminal_data(&self) -> &TerminalData<NX, T::Extra> {
        &self.terminal_data
    }

    #[inline]
    fn check_lengths(&self, xs: &[Vector<NX>], us: &[Vector<NU>]) {
        let n = self.horizon();
        assert_eq!(xs.len(), n + 1, "xs must have N + 1 = {} states", n + 1);
        assert_eq!(us.len(), n, "us must have N = {n} controls");
    }

    /// Evaluates dynamics and costs at every node; returns the total cost.
    pub fn calc(&mut self, xs: &[Vector<NX>], us: &[Vector<NU>]) -> f64 {
        self.check_lengths(xs, us);
        let mut cost = 0.0;
        for (t, (m, d)) in self
            .running_models
            .iter()
            .zip(self.running_datas.iter_mut())
            .enumerate()
        {
            m.calc(d, &xs[t], &us[t]);
            cost += d.cost;
        }
        let n = self.horizon();
        self.terminal_model.calc(&mut self.terminal_data, &xs[n]);
        cost + self.terminal_data.cost
    }

    /// Evaluates derivatives at every node (after [`calc`](Self::calc) at the same
    /// trajectory); returns the total cost stored in the data, as Crocoddyl does.
    pub fn calc_diff(&mut self, xs: &[Vector<NX>], us: &[Vector<NU>]) -> f64 {
        self.check_lengths(xs, us);
        let mut cost = 0.0;
        for (t, (m, d)) in self
            .running_models
            .iter()
            .zip(self.running_datas.iter_mut())
            .enumerate()
        {
            m.calc_diff(d, &xs[t], &us[t]);
            cost += d.cost;
        }
        let n = self.horizon();
        self.terminal_model
            .calc_diff(&mut self.terminal_data, &xs[n]);
        cost + self.terminal_data.cost
    }

    /// Simulates the controls `us` from `x0` into `xs` (length `N + 1`); returns the cost.
    /// Overwrites the data.
    pub fn rollout_into(&mut self, us: &[Vector<NU>], xs: &mut [Vector<NX>]) -> f64 {
        self.check_lengths(xs, us);
        xs[0] = self.x0;
        let mut cost = 0.0;
        for (t, (m, d)) in self
            .running_models
            .iter()
            .zip(self.running_datas.iter_mut())
            .enumerate()
        {
            m.calc(d, &xs[t], &us[t]);
            cost += d.cost;
            xs[t + 1] = d.xnext;
        }
        let n = self.horizon();
        self.terminal_model.calc(&mut self.terminal_data, &xs[n]);
        cost + self.terminal_data.cost
    }

    /// Simulates `us` from `x0` and returns the state trajectory (allocates).
    pub fn rollout(&mut self, us: &[Vector<NU>]) -> Vec<Vector<NX>> {
        let mut xs = vec![self.x0; self.horizon() + 1];
        self.rollout_into(us, &mut xs);
        xs
    }

    /// Infinity norm of the dynamic gaps `f_t(x_t, u_t) − x_{t+1}` and `x0 − x_0` of a
    /// trajectory (evaluates `calc`, overwriting the data).
    pub fn gap_norm(&mut self, xs: &[Vector<NX>], us: &[Vector<NU>]) -> f64 {
        self.calc(xs, us);
        let mut g = (self.x0 - xs[0]).amax();
        for (t, d) in self.running_datas.iter().enumerate() {
            g = g.max((d.xnext - xs[t + 1]).amax());
        }
        g
    }
}
