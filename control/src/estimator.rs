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
//! As with the MPC, the filter is a sampled-data controller ([`Controller::period`] is its
//! tick): the walker calls it once per tick with the state there, on any plant integrator;
//! a later call in a tick already served returns the torque it gave.
//!
//! [`Filter`] is the estimator alone, [`Ekf`] puts it in front of a controller. With seven
//! states ([`ForceFilter`]) it also estimates a constant horizontal hip force `F` (report
//! §3.5.1's disturbance) as a random walk: `F⁺ = F + w`, the prediction runs the model with
//! `F̂` and `∂x⁺/∂F`, and the impact leaves `F` as it is (the hip is the same point after
//! the legs swap).

use biped_dynamics::dynamics::impact_jacobian;
use biped_dynamics::{DefaultModel, Model};
use biped_sim::control::{saturate, Controller, State as SimState};
use box_fddp::action::{RunningData, RunningModel};
use nalgebra::{SMatrix, SVector, Vector2, Vector3};

use crate::ocp::{BipedRunning, Control, DynamicsCache, OcpParams, State, NU, NX};

/// The plant step of a walk behind the filter (s): ten per 1 ms tick, as `mpc-walk`'s.
pub const FILTERED_PLANT_DT: f64 = 1e-4;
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

/// The filter's estimate and its tick memory, without a controller: the state `x` (`NA = 6`)
/// or the state and the hip force `(x, F)` (`NA = 7`, [`ForceFilter`]).
pub struct Filter<M: Model, const NA: usize> {
    settings: EkfSettings,
    model: BipedRunning<M>,
    steps_per_tick: usize,
    data: RunningData<NX, NU, DynamicsCache>,
    q: SMatrix<f64, NA, NA>,
    r: Matrix<NX, NX>,
    p0: SMatrix<f64, NA, NA>,
    x: SVector<f64, NA>,
    p: SMatrix<f64, NA, NA>,
    u: Control,
    started: bool,
    // The torque of every tick of the step so far.
    ticks: Vec<Vector2<f64>>,
    // The tick whose torque `record` stores.
    pending: usize,
    step: usize,
    initial: Option<SVector<f64, NA>>,
}

/// What [`Filter::observe`] asks of its caller.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Observation {
    /// A new tick: the estimate is updated; compute the torque from it and
    /// [`record`](Filter::record) it.
    Tick,
    /// Within a tick already served: hold its torque.
    Hold(Vector2<f64>),
}

/// The filter that also estimates the constant hip force.
pub type ForceFilter<M = DefaultModel> = Filter<M, 7>;

impl<M: Model, const NA: usize> Filter<M, NA> {
    /// The filter of `settings` on the problem `p`'s model step (its `dt`, torque bound and,
    /// with six states, its hip force). With seven states, `force` is `(σ_F0, σ_w)`: the
    /// standard deviation of the initial force estimate 0 and of the force's change per tick.
    fn with_force(p: &OcpParams, settings: EkfSettings, force: (f64, f64)) -> Self {
        assert!(NA == NX || NA == NX + 1, "a filter has 6 or 7 states");
        let model = BipedRunning::<M>::from_params(p, 0.0, 0);
        let steps_per_tick = ((settings.period / p.dt).round() as usize).max(1);
        let diag = |s: &[f64; 6], extra: f64| {
            SMatrix::<f64, NA, NA>::from_diagonal(&SVector::<f64, NA>::from_fn(|i, _| {
                let v = if i < NX { s[i] } else { extra };
                v * v
            }))
        };
        let r = diag(&settings.sigma_measurement, 0.0)
            .fixed_view::<NX, NX>(0, 0)
            .into_owned();
        let p0 = diag(&settings.sigma_measurement, force.0);
        let ticks = (MAX_STEP_SECONDS / settings.period).ceil() as usize + 2;
        Self {
            model,
            steps_per_tick,
            data: RunningData::new(DynamicsCache::empty()),
            q: diag(&settings.sigma_process, force.1),
            p0,
            r,
            x: SVector::zeros(),
            p: p0,
            u: Control::zeros(),
            started: false,
            ticks: Vec::with_capacity(ticks),
            pending: 0,
            step: 0,
            initial: None,
            settings,
        }
    }

    /// The settings.
    pub fn settings(&self) -> &EkfSettings {
        &self.settings
    }

    /// The current estimate.
    pub fn estimate(&self) -> &SVector<f64, NA> {
        &self.x
    }

    /// The estimated joint state.
    pub fn state(&self) -> State {
        self.x.fixed_rows::<NX>(0).into_owned()
    }

    /// The current covariance.
    pub fn covariance(&self) -> &SMatrix<f64, NA, NA> {
        &self.p
    }

    /// Forgets the run: the next observation starts the filter again.
    pub fn reset(&mut self, step: usize) {
        self.started = false;
        self.p = self.p0;
        self.u = Control::zeros();
        self.start_step(step);
    }

    fn predict(&mut self) {
        let mut f = SMatrix::<f64, NA, NA>::identity();
        for _ in 0..self.steps_per_tick {
            let x = self.state();
            if NA > NX {
                self.model.hip_force = self.x[NX];
            }
            self.model.calc(&mut self.data, &x, &self.u);
            self.model.calc_diff(&mut self.data, &x, &self.u);
            self.x.fixed_rows_mut::<NX>(0).copy_from(&self.data.xnext);
            let mut step = SMatrix::<f64, NA, NA>::identity();
            step.fixed_view_mut::<NX, NX>(0, 0).copy_from(&self.data.fx);
            if NA > NX {
                let dfdf = self.model.force_derivative(&self.data);
                step.fixed_view_mut::<NX, 1>(0, NX).copy_from(&dfdf);
            }
            f = step * f;
        }
        self.p = f * self.p * f.transpose() + self.q;
    }

    fn update(&mut self, z: &State) {
        let s = self.p.fixed_view::<NX, NX>(0, 0) + self.r;
        let Some(si) = s.try_inverse() else {
            return;
        };
        // H = [I 0]: the sensors measure the joint state.
        let g = self.p.fixed_view::<NA, NX>(0, 0) * si;
        self.x += g * (z - self.state());
        let mut ih = SMatrix::<f64, NA, NA>::identity();
        let mut v = ih.fixed_view_mut::<NA, NX>(0, 0);
        v -= g;
        let p = ih * self.p;
        self.p = (p + p.transpose()) * 0.5;
    }

    fn start_step(&mut self, step: usize) {
        self.step = step;
        self.ticks.clear();
    }

    /// The measurement `z` at time `t` of step `step`. At the first call of a tick the
    /// estimate is predicted to it and updated with `z` ([`Observation::Tick`]; the caller
    /// then [`record`](Self::record)s its torque); later calls in the tick get its torque.
    pub fn observe(&mut self, t: f64, z: &State, step: usize) -> Observation {
        if step != self.step {
            self.start_step(step);
        }
        let k = (t / self.settings.period + 1e-6).floor().max(0.0) as usize;
        if let Some(u) = self.ticks.get(k) {
            return Observation::Hold(*u);
        }
        if self.ticks.len() == self.ticks.capacity() {
            return Observation::Hold(self.u);
        }
        if !self.started {
            match self.initial {
                Some(x0) => self.x = x0,
                None => {
                    self.x = SVector::zeros();
                    self.x.fixed_rows_mut::<NX>(0).copy_from(z);
                }
            }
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
        self.pending = k;
        Observation::Tick
    }

    /// The torque `u` of the tick just observed (saturated here): the input of the next
    /// prediction.
    pub fn record(&mut self, u: Vector2<f64>) -> Vector2<f64> {
        let u = saturate(u, self.settings.u_max);
        self.u = u;
        while self.ticks.len() <= self.pending && self.ticks.len() < self.ticks.capacity() {
            self.ticks.push(u);
        }
        u
    }

    /// The estimate and covariance through the impact that starts step `step` (the last
    /// tick's prediction up to the touchdown is left out: it lies within one tick).
    pub fn impact(&mut self, step: usize) {
        if self.started {
            let x = self.state();
            let q = Vector3::new(x[0], x[1], x[2]);
            let dq = Vector3::new(x[3], x[4], x[5]);
            if let Some(j) = impact_jacobian::<M>(&q, &dq) {
                let xp = biped_dynamics::dynamics::state(&j.impact.q_plus, &j.impact.dq_plus);
                self.x.fixed_rows_mut::<NX>(0).copy_from(&xp);
                let mut ja = SMatrix::<f64, NA, NA>::identity();
                ja.fixed_view_mut::<NX, NX>(0, 0).copy_from(&j.jacobian);
                self.p = ja * self.p * ja.transpose() + self.q;
            } else {
                self.started = false;
            }
        }
        self.start_step(step);
    }
}

impl<M: Model> Filter<M, NX> {
    /// The filter of `settings` on the problem `p`'s model step.
    pub fn new(p: &OcpParams, settings: EkfSettings) -> Self {
        Self::with_force(p, settings, (0.0, 0.0))
    }

    /// Starts the filter from `x̂0` (with covariance `R`) instead of the first measurement.
    pub fn with_initial_estimate(mut self, x0: State) -> Self {
        self.initial = Some(x0);
        self
    }
}

impl<M: Model> Filter<M, { NX + 1 }> {
    /// The filter of `settings` that also estimates the hip force, from 0 with standard
    /// deviation `sigma_f0` (N), the force changing by `sigma_walk` (N) per tick.
    pub fn new_with_force(
        p: &OcpParams,
        settings: EkfSettings,
        sigma_f0: f64,
        sigma_walk: f64,
    ) -> Self {
        Self::with_force(p, settings, (sigma_f0, sigma_walk))
    }

    /// The estimated hip force (N, + forwards).
    pub fn force(&self) -> f64 {
        self.x[NX]
    }

    /// The standard deviation of the force estimate (N).
    pub fn force_sigma(&self) -> f64 {
        self.p[(NX, NX)].max(0.0).sqrt()
    }
}

/// An extended Kalman filter in front of the controller `C`.
pub struct Ekf<C, M: Model = DefaultModel> {
    inner: C,
    filter: Filter<M, NX>,
}

impl<C: Controller, M: Model> Ekf<C, M> {
    /// The filter of `settings` on the problem `p`'s model step (its `dt` and torque
    /// bound), in front of `inner`.
    pub fn new(inner: C, p: &OcpParams, settings: EkfSettings) -> Self {
        Self {
            inner,
            filter: Filter::new(p, settings),
        }
    }

    /// Starts the filter from `x̂0` (with covariance `R`) instead of the first measurement.
    pub fn with_initial_estimate(mut self, x0: State) -> Self {
        self.filter = self.filter.with_initial_estimate(x0);
        self
    }

    /// The wrapped controller.
    pub fn inner(&self) -> &C {
        &self.inner
    }

    /// The current estimate.
    pub fn estimate(&self) -> &State {
        self.filter.estimate()
    }

    /// The current covariance.
    pub fn covariance(&self) -> &Matrix<NX, NX> {
        self.filter.covariance()
    }
}

impl<C: Controller, M: Model> Controller for Ekf<C, M> {
    fn reset(&mut self, step: usize, x0: &SimState) {
        self.filter.reset(step);
        self.inner.reset(step, x0);
    }

    fn control(&mut self, t: f64, z: &SimState, step: usize) -> Vector2<f64> {
        match self.filter.observe(t, z, step) {
            Observation::Hold(u) => u,
            Observation::Tick => {
                let x = self.filter.state();
                let u = self.inner.control(t, &x, step);
                self.filter.record(u)
            }
        }
    }

    /// The estimate and covariance through the impact map, then the controller's.
    fn on_impact(&mut self, step: usize, x_plus: &SimState) {
        self.filter.impact(step);
        self.inner.on_impact(step, x_plus);
    }

    /// The filter's tick: it measures once per tick and holds the controller's torque.
    fn period(&self, _step: usize) -> Option<f64> {
        Some(self.filter.settings().period)
    }
}
