//! A state estimator between the joint sensors and any controller: an extended Kalman
//! filter on the generated dynamics (the report's semi-implicit Euler step, §3.3, with its
//! exact Jacobian) and the impact map (eqs 19–28, with its Jacobian `DΔ`), running at the
//! sensor rate.
//!
//! Every tick `k` (period `dt`): predict `x̂⁻ = f(x̂, u_{k−1})`, `P⁻ = F P Fᵀ + Q`; measure
//! the whole state, `z = x + v`, `v ~ N(0, R)`; update `x̂ = x̂⁻ + G (z − x̂⁻)`,
//! `G = P⁻ (P⁻ + R)⁻¹`, `P = (I − G) P⁻`. The controller is handed `x̂` and its torque
//! (saturated) is the `u_k` of the next prediction. At a touchdown the estimate and its
//! covariance go through the impact map, `x̂⁺ = Δ(x̂)`, `P⁺ = DΔ P DΔᵀ + Q`.
//!
//! As with the MPC, the first call of a tick does the work and later calls in that tick
//! return what it gave, so the filter sees one measurement per tick when the plant is
//! integrated by a one-evaluation-per-step method whose steps divide the tick.

use biped_dynamics::dynamics::impact_jacobian;
use biped_dynamics::{DefaultModel, Model};
use biped_sim::control::{saturate, Controller, State as SimState};
use box_fddp::action::{RunningData, RunningModel};
use nalgebra::{Vector2, Vector3};

use crate::ocp::{BipedRunning, Control, DynamicsCache, OcpParams, State, NU, NX};
use crate::Matrix;

/// The longest step the tick memory is sized for (s): the walker's step timeout.
const MAX_STEP_SECONDS: f64 = 2.0;

/// Noise levels of the filter.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct EkfSettings {
    /// Sensor period (s), a whole number of the model's 1 ms steps.
    pub period: f64,
    /// Measurement standard deviations `(σ_q, σ_q̇)` (rad, rad/s) of `R`.
    pub sigma_measurement: [f64; 6],
    /// Process standard deviations per tick of `Q` (rad, rad/s).
    pub sigma_process: [f64; 6],
    /// Actuator bound (N·m) of the torque fed to the prediction.
    pub u_max: f64,
}

impl EkfSettings {
    /// A filter for sensors of standard deviations `σ_q`, `σ_q̇`, at 1 kHz, with process
    /// noise 1e-4 rad and 1e-2 rad/s per tick (the model error of one 1 ms step) and
    /// measurement σ floored at 1e-6 so that `R` stays invertible.
    pub fn for_sensors(sigma_q: [f64; 3], sigma_dq: [f64; 3], u_max: f64) -> Self {
        let f = |v: f64| v.max(1e-6);
        Self {
            period: 1e-3,
            sigma_measurement: [
                f(sigma_q[0]),
                f(sigma_q[1]),
                f(sigma_q[2]),
                f(sigma_dq[0]),
                f(sigma_dq[1]),
                f(sigma_dq[2]),
            ],
            sigma_process: [1e-4, 1e-4, 1e-4, 1e-2, 1e-2, 1e-2],
            u_max,
        }
    }
}

/// An extended Kalman filter in front of the controller `C`.
pub struct Ekf<C, M: Model = DefaultModel> {
    inner: C,
    settings: EkfSettings,
    model: BipedRunning<M>,
    steps_per_tick: usize,
    data: RunningData<NX, NU, DynamicsCache>,
    q: Matrix<NX, NX>,
    r: Matrix<NX, NX>,
    p0: Matrix<NX, NX>,
    x: State,
    p: Matrix<NX, NX>,
    u: Control,
    started: bool,
    ticks: Vec<(State, Vector2<f64>)>,
    step: usize,
    initial: Option<State>,
}

impl<C: Controller, M: Model> Ekf<C, M> {
    /// The filter of `settings` on the problem `p`'s model step (its `dt` and torque
    /// bound), in front of `inner`.
    pub fn new(inner: C, p: &OcpParams, settings: EkfSettings) -> Self {
        let model = BipedRunning::<M>::from_params(p, 0.0, 0);
        let steps_per_tick = ((settings.period / p.dt).round() as usize).max(1);
        let diag =
            |s: &[f64; 6]| Matrix::<NX, NX>::from_diagonal(&State::from_fn(|i, _| s[i] * s[i]));
        let r = diag(&settings.sigma_measurement);
        let ticks = (MAX_STEP_SECONDS / settings.period).ceil() as usize + 2;
        Self {
            inner,
            model,
            steps_per_tick,
            data: RunningData::new(DynamicsCache::empty()),
            q: diag(&settings.sigma_process),
            p0: r,
            r,
            x: State::zeros(),
            p: r,
            u: Control::zeros(),
            started: false,
            ticks: Vec::with_capacity(ticks),
            step: 0,
            initial: None,
            settings,
        }
    }

    /// Starts the filter from `x̂0` (with covariance `R`) instead of the first measurement.
    pub fn with_initial_estimate(mut self, x0: State) -> Self {
        self.initial = Some(x0);
        self
    }

    /// The wrapped controller.
    pub fn inner(&self) -> &C {
        &self.inner
    }

    /// The current estimate.
    pub fn estimate(&self) -> &State {
        &self.x
    }

    /// The current covariance.
    pub fn covariance(&self) -> &Matrix<NX, NX> {
        &self.p
    }

    fn predict(&mut self) {
        let mut f = Matrix::<NX, NX>::identity();
        for _ in 0..self.steps_per_tick {
            let x = self.x;
            self.model.calc(&mut self.data, &x, &self.u);
            self.model.calc_diff(&mut self.data, &x, &self.u);
            self.x = self.data.xnext;
            f = self.data.fx * f;
        }
        self.p = f * self.p * f.transpose() + self.q;
    }

    fn update(&mut self, z: &State) {
        let s = self.p + self.r;
        let Some(si) = s.try_inverse() else {
            return;
        };
        let g = self.p * si;
        self.x += g * (z - self.x);
        let p = (Matrix::<NX, NX>::identity() - g) * self.p;
        self.p = (p + p.transpose()) * 0.5;
    }

    fn start_step(&mut self, step: usize) {
        self.step = step;
        self.ticks.clear();
    }
}

impl<C: Controller, M: Model> Controller for Ekf<C, M> {
    fn reset(&mut self, step: usize, x0: &SimState) {
        self.started = false;
        self.p = self.p0;
        self.u = Control::zeros();
        self.start_step(step);
        self.inner.reset(step, x0);
    }

    fn control(&mut self, t: f64, z: &SimState, step: usize) -> Vector2<f64> {
        if step != self.step {
            self.start_step(step);
        }
        let k = (t / self.settings.period + 1e-6).floor().max(0.0) as usize;
        if let Some((_, u)) = self.ticks.get(k) {
            return *u;
        }
        if self.ticks.len() == self.ticks.capacity() {
            return self.u;
        }
        if !self.started {
            self.x = self.initial.unwrap_or(*z);
            self.p = self.p0;
            self.started = true;
            if self.initial.is_some() {
                self.update(z);
            }
        } else {
            // Ticks that were not called (none with the plant of the module docs) are
            // predicted with the held torque.
            let missing = k.saturating_sub(self.ticks.len());
            for _ in 0..missing {
                self.predict();
            }
            if !self.ticks.is_empty() || k > 0 {
                self.predict();
            }
            self.update(z);
        }
        let x = self.x;
        let u = saturate(self.inner.control(t, &x, step), self.settings.u_max);
        self.u = u;
        while self.ticks.len() <= k && self.ticks.len() < self.ticks.capacity() {
            self.ticks.push((x, u));
        }
        u
    }

    /// The estimate and covariance through the impact map (the last tick's prediction up to
    /// the touchdown is left out: it lies within one tick).
    fn on_impact(&mut self, step: usize, x_plus: &SimState) {
        if self.started {
            let q = Vector3::new(self.x[0], self.x[1], self.x[2]);
            let dq = Vector3::new(self.x[3], self.x[4], self.x[5]);
            if let Some(j) = impact_jacobian::<M>(&q, &dq) {
                self.x = biped_dynamics::dynamics::state(&j.impact.q_plus, &j.impact.dq_plus);
                self.p = j.jacobian * self.p * j.jacobian.transpose() + self.q;
            } else {
                self.started = false;
            }
        }
        self.start_step(step);
        self.inner.on_impact(step, x_plus);
    }
}
