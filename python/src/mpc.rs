//! `biped.mpc_walk`: walking with the model-predictive controller (the report's problem
//! re-solved at every tick over a receding horizon that crosses the impact, §3.3, §3.5.1),
//! optionally behind measurement noise and an EKF, as `biped mpc-walk` runs it, returning
//! the walk with the per-tick solve times and iterations.

use crate::error::{from_error, value_error};
use crate::ilqr::{kind, source, Summary};
use crate::params::{choice, to_py, whole_in};
use crate::walk::{PyWalk, Walked};
use biped_control::estimator::{Ekf, EkfSettings};
use biped_control::mpc::{
    MpcController, MpcError, MpcSettings, PlanIndex, TickSummary, DEFAULT_HORIZON_MARGIN,
    DEFAULT_ITERATIONS, DEFAULT_RATE, DEFAULT_SUBSTEPS, DEFAULT_TIME_BUDGET, MAX_ITERATIONS,
    MAX_SUBSTEPS,
};
use biped_dynamics::DefaultModel as M;
use biped_sim::control::{Controller, State, U_MAX};
use biped_sim::disturbance::{NoisyController, StateNoise};
use biped_sim::limits::MIN_DT;
use biped_sim::walk::DEFAULT_OUTPUT_PERIOD;
use biped_sim::{WalkConfig, Walker};
use numpy::PyArray1;
use pyo3::prelude::*;
use serde_json::{json, Value};
use std::time::Instant;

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

/// The σ of `--noise-q` or `--noise-dq` (zero without it).
pub(crate) fn sigma(flag: &str, v: Option<&Bound<'_, PyAny>>) -> PyResult<[f64; 3]> {
    let Some(v) = v else {
        return Ok([0.0; 3]);
    };
    let s = crate::arrays::fixed::<3>(v, flag)?;
    if s.iter().any(|x| *x < 0.0) {
        return Err(value_error(format!(
            "{flag}: standard deviations must be >= 0, got {}",
            s.map(|x| x.to_string()).join(",")
        )));
    }
    Ok(s)
}

// The signature's defaults, written out so that `inspect.signature` shows them, are the
// tool's.
const _: () = assert!(
    DEFAULT_RATE == 1000.0
        && DEFAULT_ITERATIONS == 1
        && DEFAULT_TIME_BUDGET == 5e-4
        && DEFAULT_SUBSTEPS == 10
);

/// Walks with the model-predictive controller as `biped mpc-walk` does: the report's problem
/// re-solved at every tick over a horizon that crosses the impact.
///
/// `row` or `params` as for `ilqr_walk`; `horizon` (s, default T + 0.03), `rate` (Hz),
/// `iterations` per tick (cut to `time_budget`, ms), `index` (`time`, `phase`), `substeps`
/// (plant steps per tick); `noise_q`, `noise_dq`, `noise_seed` (measurement noise) and
/// `estimator` (`none`, `ekf`). Returns an `MpcWalk` with the per-tick solve times.
#[pyfunction]
#[pyo3(signature = (row = None, *, params = None, steps = None, horizon = None,
    rate = 1000.0, iterations = 1, time_budget = 0.5, index = "time", substeps = 10,
    x_start = None, noise_q = None, noise_dq = None, estimator = "none", noise_seed = 0,
    hip_force = 0.0, hip_force_ramp = 0.0, sample_dt = Some(DEFAULT_OUTPUT_PERIOD)))]
pub fn mpc_walk(
    py: Python<'_>,
    row: Option<&str>,
    params: Option<&Bound<'_, PyAny>>,
    steps: Option<i64>,
    horizon: Option<f64>,
    rate: f64,
    iterations: i64,
    time_budget: f64,
    index: &str,
    substeps: i64,
    x_start: Option<&Bound<'_, PyAny>>,
    noise_q: Option<&Bound<'_, PyAny>>,
    noise_dq: Option<&Bound<'_, PyAny>>,
    estimator: &str,
    noise_seed: i64,
    hip_force: f64,
    hip_force_ramp: f64,
    sample_dt: Option<f64>,
) -> PyResult<Py<PyMpcWalk>> {
    // The values the tool's parser checks first.
    let iterations = whole_in("--iterations <K>", iterations, 1, MAX_ITERATIONS as u64)? as usize;
    let index: PlanIndex = choice("--index <INDEX>", index, &PlanIndex::NAMES)?
        .parse()
        .expect("checked name");
    let substeps = whole_in("--substeps <N>", substeps, 1, MAX_SUBSTEPS as u64)? as usize;
    let estimator = choice("--estimator <ESTIMATOR>", estimator, &["none", "ekf"])?;
    let noise_seed = whole_in("--noise-seed <N>", noise_seed, 0, u64::MAX)?;

    let x_start = x_start
        .map(|x| crate::arrays::fixed::<6>(x, "--x-start"))
        .transpose()?;
    let (p, label, is_row) = source(row, params, "mpc-walk")?;
    if !(time_budget.is_finite() && time_budget > 0.0) {
        return Err(value_error(format!(
            "--time-budget: must be a finite number of ms > 0, got {time_budget}"
        )));
    }
    let settings = MpcSettings {
        horizon: horizon.unwrap_or(p.horizon + DEFAULT_HORIZON_MARGIN),
        rate,
        iterations,
        time_budget: time_budget * 1e-3,
        index,
        ..MpcSettings::default()
    };
    if let Err((key, msg)) = settings.check(p.ocp().dt) {
        let flag = match key {
            "time_budget" => "time-budget",
            k => k,
        };
        return Err(value_error(format!("--{flag}: {msg}")));
    }
    let plant = settings.plant_integrator(substeps);
    if plant.dt().unwrap_or(0.0) < MIN_DT {
        return Err(value_error(format!(
            "--substeps: {substeps} steps per {} ms tick give a plant step below {MIN_DT:e} s",
            settings.tick() * 1e3
        )));
    }
    let noise = if noise_q.is_none() && noise_dq.is_none() {
        None
    } else {
        let n = StateNoise::new(
            sigma("--noise-q", noise_q)?,
            sigma("--noise-dq", noise_dq)?,
            noise_seed,
        );
        n.check()
            .map_err(|e| value_error(format!("--noise-q/--noise-dq: {e}")))?;
        Some(n)
    };
    let steps = crate::params::steps(steps, p.steps)?;
    let mut cfg = WalkConfig {
        steps,
        integrator: plant,
        ..WalkConfig::default()
    };
    crate::walk::output(&mut cfg, hip_force, hip_force_ramp, sample_dt)?;

    let mut ctrl = MpcController::<M>::new(&p, settings).map_err(|e| match e {
        MpcError::Ocp(e) => value_error(format!("iLQR parameters: {e}")),
        e => value_error(e.to_string()),
    })?;
    let plan = *ctrl.plan_report();
    let walker = Walker::<M>::new(cfg).map_err(|e| from_error(None, &e))?;
    let x0 = x_start
        .map(|x| State::from_column_slice(&x))
        .unwrap_or_else(|| p.x0());
    let (sq, sdq) = noise.map_or(([0.0; 3], [0.0; 3]), |n| (n.sigma_q, n.sigma_dq));
    let ekf = (estimator == "ekf").then(|| EkfSettings {
        period: settings.tick(),
        ..EkfSettings::for_sensors(sq, sdq, U_MAX)
    });
    let ocp = p.ocp();
    let (walk, wall) = py.allow_threads(|| {
        let start = Instant::now();
        let estimated: Box<dyn Controller + '_> = match ekf {
            Some(e) => Box::new(Ekf::<_, M>::new(&mut ctrl, &ocp, e)),
            None => Box::new(&mut ctrl),
        };
        let mut c: Box<dyn Controller + '_> = match noise {
            Some(n) => Box::new(NoisyController::new(estimated, n)),
            None => estimated,
        };
        let walk = walker.run(&x0, &mut c);
        (walk, start.elapsed().as_secs_f64())
    });
    let ticks = ctrl.stats().summary();
    let summary = Summary::of(label, is_row, &p, &plan, &walk);
    let mpc = json!({
        "settings": settings, "horizon_nodes": ctrl.horizon_nodes(),
        "substeps": substeps, "plant_dt": plant.dt(),
        "failed_ticks": ctrl.failures(),
    });
    let mut saved = p.clone();
    saved.steps = Some(steps);
    let base = PyWalk::new(walk, cfg, Walked::Ilqr(saved), wall);
    let result = PyMpcWalk {
        summary,
        mpc,
        ticks,
        noise,
        estimator: json!({"kind": estimator, "ekf": ekf}),
        x_start,
    };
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
