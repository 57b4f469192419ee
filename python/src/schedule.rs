//! `biped.schedule_walk`: walking with a library of gaits planned under constant hip forces,
//! switched on the force a filter estimates from the joint sensors (report §3.5.1's
//! disturbance), under the plant and perturbations of the application layer's
//! [`ScheduleWalkRequest`] (which `biped schedule-walk` runs too), returning the walk with the
//! switches and the estimate.

use crate::error::app_error;
use crate::params::to_py;
use crate::request::{choice, plant, vector, whole, PerturbationKeywords};
use crate::walk::{PyWalk, Walked};
use biped_app::schedule_walk::ScheduleWalkRequest;
use biped_app::{Field, RequestError};
use biped_control::schedule::library::GaitPlayer;
use biped_control::schedule::SwitchAt;
use biped_sim::disturbance::StateNoise;
use biped_sim::walk::DEFAULT_OUTPUT_PERIOD;
use numpy::PyArray1;
use pyo3::prelude::*;
use serde_json::Value;

/// The result of `biped.schedule_walk`: the walk (a `Walk`) and the schedule's library,
/// switches and force estimate.
#[pyclass(name = "ScheduleWalk", module = "biped", extends = PyWalk, frozen)]
pub struct PyScheduleWalk {
    schedule: Value,
    noise: Option<StateNoise>,
    x_start: Option<[f64; 6]>,
}

/// The gait player `name` (`ilqr`, `mpc`).
fn player(name: &str) -> Result<GaitPlayer, RequestError> {
    match name {
        "ilqr" => Ok(GaitPlayer::Ilqr),
        "mpc" => Ok(GaitPlayer::Mpc),
        _ => Err(RequestError::new(
            Field::Controller,
            format!("unknown controller `{name}`; the controllers are ilqr, mpc"),
        )),
    }
}

/// When another gait may take over: `switch` `tick` or `touchdown`.
fn switch_at(name: &str) -> Result<SwitchAt, RequestError> {
    match name {
        "tick" => Ok(SwitchAt::Tick),
        "touchdown" => Ok(SwitchAt::Touchdown),
        _ => Err(RequestError::new(
            Field::Switch,
            format!("unknown switch `{name}`; the switches are tick, touchdown"),
        )),
    }
}

/// Walks with a force schedule as `biped schedule-walk` does (see the stub for the
/// arguments): the keywords are the fields of [`ScheduleWalkRequest`], which checks and runs
/// them.
#[pyfunction]
#[pyo3(signature = (schedule = "forced", *, controller = "ilqr", switch = "tick", dwell = None,
    band_sigmas = 1.0, steps = None, x_start = None, integrator = None, dt = None, rtol = None,
    atol = None, hip_force = 0.0, hip_force_ramp = 0.0, noise_q = None, noise_dq = None,
    noise_seed = None, push = None, push_at = None, terrain = None, terrain_seed = None,
    sample_dt = Some(DEFAULT_OUTPUT_PERIOD)))]
pub fn schedule_walk(
    py: Python<'_>,
    schedule: &str,
    controller: &str,
    switch: &str,
    dwell: Option<&Bound<'_, PyAny>>,
    band_sigmas: f64,
    steps: Option<i64>,
    x_start: Option<&Bound<'_, PyAny>>,
    integrator: Option<&str>,
    dt: Option<f64>,
    rtol: Option<f64>,
    atol: Option<f64>,
    hip_force: f64,
    hip_force_ramp: f64,
    noise_q: Option<&Bound<'_, PyAny>>,
    noise_dq: Option<&Bound<'_, PyAny>>,
    noise_seed: Option<&Bound<'_, PyAny>>,
    push: Option<f64>,
    push_at: Option<&Bound<'_, PyAny>>,
    terrain: Option<f64>,
    terrain_seed: Option<&Bound<'_, PyAny>>,
    sample_dt: Option<f64>,
) -> PyResult<Py<PyScheduleWalk>> {
    let request = ScheduleWalkRequest {
        schedule: schedule.to_string(),
        controller: choice(controller, player)?,
        switch: choice(switch, switch_at)?,
        dwell_ms: dwell.map(|d| whole(d, Field::Dwell, 0)).transpose()?,
        band_sigmas,
        steps,
        x_start: vector::<6>(x_start, Field::XStart)?,
        plant: plant(integrator, dt, rtol, atol)?,
        perturbations: PerturbationKeywords {
            hip_force,
            hip_force_ramp,
            noise_q,
            noise_dq,
            noise_seed,
            push,
            push_at,
            terrain,
            terrain_seed,
        }
        .request()?,
        sample_dt,
    };
    let prepared = request.prepare().map_err(app_error)?;
    let run = py
        .allow_threads(|| prepared.run(&mut |_| {}))
        .map_err(app_error)?;
    let schedule = run.schedule_report();
    let r = &run.prepared;
    let result = PyScheduleWalk {
        schedule,
        noise: r.noise,
        x_start: r.x_start.map(|x| std::array::from_fn(|i| x[i])),
    };
    let base = PyWalk::from_run(
        run.walk,
        run.metrics,
        r.cfg,
        Walked::Schedule(r.library.gaits.clone()),
        run.wall,
    );
    Py::new(py, PyClassInitializer::from(base).add_subclass(result))
}

#[pymethods]
impl PyScheduleWalk {
    /// The schedule, as `biped schedule-walk --json`'s `schedule`: `name`, `controller`,
    /// `gaits` (`name`, `planned_force`, `from`, `to`, `impact`), `settings`, `start_gait`,
    /// `switches` (`step`, `t`, `from`, `to`, `force`), `final_gait`, `force_estimate`,
    /// `force_sigma`, `force_estimate_last_step_mean`.
    #[getter]
    fn schedule(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.schedule)
    }

    /// The measurement noise (`sigma_q`, `sigma_dq`, `clip`, `period`, `seed`), or None.
    #[getter]
    fn noise(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.noise)
    }

    /// The start state given as `x_start`, or None (the start gait's x0).
    #[getter]
    fn x_start<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.x_start.map(|x| PyArray1::from_slice(py, &x))
    }

    fn __repr__(slf: &Bound<'_, Self>) -> String {
        let me = slf.get();
        format!(
            "<biped.ScheduleWalk {}: {}>",
            me.schedule["name"].as_str().unwrap_or("schedule"),
            slf.as_super().get().outcome_text()
        )
    }
}
