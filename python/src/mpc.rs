//! `biped.mpc_walk`: walking with the model-predictive controller (the report's problem
//! re-solved at every tick over a receding horizon that crosses the impact, §3.3, §3.5.1),
//! under the plant, perturbations, sensors and estimator of the application layer's
//! [`MpcWalkRequest`] (which `biped mpc-walk` runs too), returning the walk with the per-tick
//! solve times and iterations.

use crate::error::app_error;
use crate::ilqr::{kind, Summary};
use crate::params::{path, to_py};
use crate::request::{choice, plant, row_and_params, vector, whole, PerturbationKeywords};
use crate::walk::{PyWalk, Walked};
use biped_app::catalogue::IlqrSource;
use biped_app::mpc_walk::MpcWalkRequest;
use biped_app::{Estimator, Field, RequestError};
use biped_control::mpc::{TickSummary, DEFAULT_ITERATIONS, DEFAULT_RATE, DEFAULT_TIME_BUDGET};
use biped_control::walking::ParseNameError;
use biped_sim::disturbance::StateNoise;
use biped_sim::walk::DEFAULT_OUTPUT_PERIOD;
use numpy::PyArray1;
use pyo3::prelude::*;
use serde_json::{json, Value};

/// The result of `biped.mpc_walk`: the walk (a `Walk`), the plan, the MPC's settings and its
/// per-tick solve times and iterations.
#[pyclass(name = "MpcWalk", module = "biped", extends = PyWalk, frozen)]
pub struct PyMpcWalk {
    summary: Summary,
    mpc: Value,
    ticks: TickSummary,
    noise: Option<StateNoise>,
    estimator: Value,
    x_start: Option<[f64; 6]>,
}

/// Walks with the model-predictive controller as `biped mpc-walk` does (see the stub for the
/// arguments): the keywords are the fields of [`MpcWalkRequest`], which checks and runs them.
#[pyfunction]
#[pyo3(signature = (row = None, *, params = None, steps = None, horizon = None,
    rate = DEFAULT_RATE, iterations = None, time_budget = DEFAULT_TIME_BUDGET * 1e3,
    index = "time", cost = "task", plan_force = None, substeps = None, integrator = None,
    dt = None, rtol = None, atol = None, x_start = None, estimator = "none", hip_force = 0.0,
    hip_force_ramp = 0.0, noise_q = None, noise_dq = None, noise_seed = None, push = None,
    push_at = None, terrain = None, terrain_seed = None,
    sample_dt = Some(DEFAULT_OUTPUT_PERIOD)))]
pub fn mpc_walk(
    py: Python<'_>,
    row: Option<&str>,
    params: Option<&Bound<'_, PyAny>>,
    steps: Option<i64>,
    horizon: Option<f64>,
    rate: f64,
    iterations: Option<&Bound<'_, PyAny>>,
    time_budget: f64,
    index: &str,
    cost: &str,
    plan_force: Option<f64>,
    substeps: Option<&Bound<'_, PyAny>>,
    integrator: Option<&str>,
    dt: Option<f64>,
    rtol: Option<f64>,
    atol: Option<f64>,
    x_start: Option<&Bound<'_, PyAny>>,
    estimator: &str,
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
) -> PyResult<Py<PyMpcWalk>> {
    let source = match (row, params) {
        (Some(_), Some(_)) => return Err(row_and_params()),
        (_, Some(p)) => Some(IlqrSource::File(path(p)?)),
        (r, None) => r.map(|r| IlqrSource::Row(r.to_string())),
    };
    let request = MpcWalkRequest {
        source,
        steps,
        horizon,
        rate,
        iterations: iterations
            .map(|i| whole(i, Field::Iterations, 0))
            .transpose()?
            .unwrap_or(DEFAULT_ITERATIONS as u64),
        time_budget_ms: time_budget,
        index: choice(index, |n| {
            n.parse()
                .map_err(|e: ParseNameError| RequestError::new(Field::Index, e.to_string()))
        })?,
        cost: choice(cost, |n| {
            n.parse()
                .map_err(|e: ParseNameError| RequestError::new(Field::Cost, e.to_string()))
        })?,
        plan_force,
        substeps: substeps.map(|n| whole(n, Field::Substeps, 0)).transpose()?,
        plant: plant(integrator, dt, rtol, atol)?,
        x_start: vector::<6>(x_start, Field::XStart)?,
        estimator: choice(estimator, Estimator::parse)?,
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
    let r = &run.prepared;
    let summary = Summary {
        label: r.source.label.clone(),
        is_row: r.source.is_row,
        plan: run.plan_summary(),
        impact_timing: run.timing,
        residuals: run.residuals.clone(),
    };
    let result = PyMpcWalk {
        summary,
        mpc: json!(run.mpc),
        ticks: run.ticks,
        noise: r.noise,
        estimator: json!({"kind": request.estimator.name(), "ekf": r.ekf}),
        x_start: r.x_start.map(|x| std::array::from_fn(|i| x[i])),
    };
    let base = PyWalk::from_run(
        run.walk,
        run.metrics,
        r.cfg,
        Walked::Ilqr(run.saved),
        run.wall,
    );
    Py::new(py, PyClassInitializer::from(base).add_subclass(result))
}

#[pymethods]
impl PyMpcWalk {
    /// The row's (or preset's) name, None for a parameters file.
    #[getter]
    fn row(&self) -> Option<&str> {
        self.summary.is_row.then_some(self.summary.label.as_str())
    }

    /// The parameters file's stem, None for a row.
    #[getter]
    fn params_file(&self) -> Option<&str> {
        (!self.summary.is_row).then_some(self.summary.label.as_str())
    }

    /// The one-step plan's solve, as `biped mpc-walk --json`'s `plan`: `iterations`,
    /// `converged`, `cost`, `solve_ms`, `foot_landing`, `horizon`.
    #[getter]
    fn plan(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.summary.plan)
    }

    /// The MPC, as `biped mpc-walk --json`'s `mpc`: `settings` (`horizon` s, `rate` Hz,
    /// `iterations`, `time_budget` s, `index`), `horizon_nodes`, `substeps`, `plant_dt`,
    /// `failed_ticks`.
    #[getter]
    fn mpc(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.mpc)
    }

    /// The ticks' solves, as `biped mpc-walk --json`'s `ticks`: `ticks`, `tick_ms_p50`,
    /// `tick_ms_p99`, `tick_ms_max`, `tick_ms_mean` (wall time, ms), `iterations_mean`,
    /// `over_budget`.
    #[getter]
    fn ticks(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.ticks)
    }

    /// The measurement noise (`sigma_q`, `sigma_dq`, `clip`, `period`, `seed`), or None.
    #[getter]
    fn noise(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.noise)
    }

    /// The state estimator: `kind` (`none`, `ekf`) and the filter's settings `ekf`.
    #[getter]
    fn estimator(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.estimator)
    }

    /// Impact times against the plan's T (`mean_s`, `earliest_s`, `latest_s`,
    /// `early_steps`); None without a step.
    #[getter]
    fn impact_timing(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.summary.impact_timing)
    }

    /// ‖x0 − x⁺ₖ‖ after every step (eq 45 per step), `(steps,)`.
    #[getter]
    fn cycle_residuals<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.summary.residuals)
    }

    /// The start state given as `x_start`, or None (the parameters' x0).
    #[getter]
    fn x_start<'py>(&self, py: Python<'py>) -> Option<Bound<'py, PyArray1<f64>>> {
        self.x_start.map(|x| PyArray1::from_slice(py, &x))
    }

    fn __repr__(slf: &Bound<'_, Self>) -> String {
        let me = slf.get();
        format!(
            "<biped.MpcWalk {} {}: {}>",
            kind(&me.summary.label, me.summary.is_row),
            me.summary.label,
            slf.as_super().get().outcome_text()
        )
    }
}
