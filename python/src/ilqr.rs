//! `biped.ilqr_walk`: the report's iLQR walking controller (§3.2–3.4, eq 40 on the plan of
//! §3.3) on the hybrid simulator, under the plant, perturbations, sensors and estimator of the
//! application layer's [`IlqrWalkRequest`] (which `biped ilqr-walk` runs too), returning the
//! walk, the plan and the controller's counters; and what `biped.mpc_walk` shares with it
//! (the label's kind, the plan's summary).

use crate::arrays::to_array;
use crate::error::app_error;
use crate::params::{path, to_py};
use crate::request::{choice, plant, row_and_params, vector, PerturbationKeywords};
use crate::walk::{PyWalk, Walked};
use biped_app::catalogue::{IlqrSource, CYCLE_PRESETS};
use biped_app::ilqr_tune::{IlqrTuneRequest, SearchUpdate};
use biped_app::ilqr_walk::{IlqrWalkRequest, IlqrWalkRun};
use biped_app::tracking::{ImpactTiming, PlanSummary};
use biped_app::{Estimator, Field, RequestError};
use biped_control::ocp::ROBUST_ROW_NAME;
use biped_control::walking::{
    IlqrController, IlqrParams, IlqrStats, ImpactPolicy, PlanInterpolation,
};
use biped_dynamics::DefaultModel as M;
use biped_sim::disturbance::StateNoise;
use biped_sim::walk::DEFAULT_OUTPUT_PERIOD;
use numpy::PyArray1;
use pyo3::prelude::*;
use serde_json::{json, Value};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::OnceLock;
use std::time::Duration;

/// What the label of an iLQR walk names: `preset`, `report §3.5.1 row`, `Table 2 row` or
/// `parameters file`.
pub fn kind(label: &str, is_row: bool) -> &'static str {
    if !is_row {
        "parameters file"
    } else if CYCLE_PRESETS.iter().any(|p| p.0 == label) {
        "preset"
    } else if label == ROBUST_ROW_NAME {
        "report §3.5.1 row"
    } else {
        "Table 2 row"
    }
}

/// The iLQR controller's summary of a walk, shared by `IlqrWalk` and `MpcWalk`: the label,
/// the plan's summary, the impact timing and the cycle residuals (the application layer's).
pub struct Summary {
    /// The row's name or the file's stem.
    pub label: String,
    /// Whether `label` is a row (or preset).
    pub is_row: bool,
    /// The plan's solve.
    pub plan: PlanSummary,
    /// The impacts against the plan's T.
    pub impact_timing: Option<ImpactTiming>,
    /// `‖x0 − x⁺‖` after every step.
    pub residuals: Vec<f64>,
}

/// Rows of `R × C` matrices as a `(count, shape…)` array.
pub fn rows<'py, const R: usize, const C: usize>(
    py: Python<'py>,
    ms: &[nalgebra::SMatrix<f64, R, C>],
    shape: &[usize],
) -> PyResult<Bound<'py, PyAny>> {
    let mut v = Vec::with_capacity(ms.len() * R * C);
    for m in ms {
        for i in 0..R {
            for j in 0..C {
                v.push(m[(i, j)]);
            }
        }
    }
    to_array(py, v, Some(ms.len()), shape)
}

/// The periodic gains' summary (`sweeps`, `predicted_spectral_radius`), or why there are none
/// (`error`); None unless the policy is periodic.
fn periodic_json(ctrl: &IlqrController<M>) -> Option<Value> {
    ctrl.periodic().map(|p| match p {
        Ok(g) => json!({
            "sweeps": g.sweeps,
            "predicted_spectral_radius": biped_control::poincare::spectral_radius(&g.monodromy),
        }),
        Err(e) => json!({"error": e.to_string()}),
    })
}

/// The plan solved from x0 with its gains: what the controller played.
struct Plan {
    xs: Vec<biped_control::ocp::State>,
    us: Vec<biped_control::ocp::Control>,
    gains: Vec<biped_control::ocp::Gain>,
    plan_gains: Vec<biped_control::ocp::Gain>,
    periodic: Option<Value>,
}

impl Plan {
    /// The plan of `params` under `policy`, as the run's controller solved it before its first
    /// step (the solve is deterministic: the same plan, gains and periodic gains).
    fn solve(params: &IlqrParams, policy: ImpactPolicy) -> PyResult<Self> {
        let ctrl = IlqrController::<M>::new(params, policy).map_err(|e| {
            app_error(RequestError::new(
                Field::Params,
                format!("iLQR parameters: {e}"),
            ))
        })?;
        let ocp = ctrl.ocp();
        let (xs, us, plan_gains) = (ocp.xs().to_vec(), ocp.us().to_vec(), ocp.report_gains());
        let gains = match ctrl.periodic() {
            Some(Ok(g)) => g.gains.iter().map(|k| -k).collect(),
            _ => plan_gains.clone(),
        };
        Ok(Plan {
            xs,
            us,
            gains,
            plan_gains,
            periodic: periodic_json(&ctrl),
        })
    }
}

/// The result of `biped.ilqr_walk`: the walk (a `Walk`), the plan and its gains, the impact
/// policy, the sensors and estimator, and the controller's counters.
#[pyclass(name = "IlqrWalk", module = "biped", extends = PyWalk, frozen)]
pub struct PyIlqrWalk {
    summary: Summary,
    policy: ImpactPolicy,
    interpolation: PlanInterpolation,
    /// The parameters the plan was solved from (the request's interpolation and plan force).
    params: IlqrParams,
    /// The plan's trajectory and gains, solved again when first asked for: the application
    /// layer's run keeps only the plan's summary.
    plan: OnceLock<Plan>,
    stats: IlqrStats,
    noise: Option<StateNoise>,
    estimator: Value,
    x_start: Option<[f64; 6]>,
}

impl PyIlqrWalk {
    fn plan_data(&self) -> PyResult<&Plan> {
        if let Some(p) = self.plan.get() {
            return Ok(p);
        }
        let p = Plan::solve(&self.params, self.policy)?;
        Ok(self.plan.get_or_init(|| p))
    }
}

/// Walks with the report's iLQR controller (§3.2–3.4, eq 40) as `biped ilqr-walk` does (see
/// the stub for the arguments): the keywords are the fields of [`IlqrWalkRequest`], which
/// checks and runs them.
#[pyfunction]
#[pyo3(signature = (row = None, *, params = None, steps = None, impact = None,
    interpolation = None, plan_force = None, integrator = None, dt = None, rtol = None,
    atol = None, x_start = None, estimator = "none", hip_force = 0.0, hip_force_ramp = 0.0,
    noise_q = None, noise_dq = None, noise_seed = None, push = None, push_at = None,
    terrain = None, terrain_seed = None, sample_dt = Some(DEFAULT_OUTPUT_PERIOD)))]
pub fn ilqr_walk(
    py: Python<'_>,
    row: Option<&str>,
    params: Option<&Bound<'_, PyAny>>,
    steps: Option<i64>,
    impact: Option<&str>,
    interpolation: Option<&str>,
    plan_force: Option<f64>,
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
) -> PyResult<Py<PyIlqrWalk>> {
    let source = match (row, params) {
        (Some(_), Some(_)) => return Err(row_and_params()),
        (_, Some(p)) => Some(IlqrSource::File(path(p)?)),
        (r, None) => r.map(|r| IlqrSource::Row(r.to_string())),
    };
    let request = IlqrWalkRequest {
        source,
        steps,
        interpolation: interpolation
            .map(|n| {
                choice(n, |n| {
                    n.parse()
                        .map_err(|e| RequestError::new(Field::Interpolation, format!("{e}")))
                })
            })
            .transpose()?,
        plan_force,
        impact: impact
            .map(|n| {
                choice(n, |n| {
                    n.parse()
                        .map_err(|e| RequestError::new(Field::Impact, format!("{e}")))
                })
            })
            .transpose()?,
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
    let run = py.allow_threads(|| prepared.run()).map_err(app_error)?;
    walk_result(py, run, request.estimator.name())
}

/// The `IlqrWalk` of a walk of the application layer (`estimator`: the estimator's name).
fn walk_result(py: Python<'_>, run: IlqrWalkRun, estimator: &str) -> PyResult<Py<PyIlqrWalk>> {
    let r = &run.prepared;
    let summary = Summary {
        label: r.source.label.clone(),
        is_row: r.source.is_row,
        plan: run.plan_summary(),
        impact_timing: run.timing,
        residuals: run.residuals.clone(),
    };
    let result = PyIlqrWalk {
        summary,
        policy: r.policy,
        interpolation: r.source.params.interpolation.unwrap_or_default(),
        params: r.source.params.clone(),
        plan: OnceLock::new(),
        stats: run.stats,
        noise: r.noise,
        estimator: json!({"kind": estimator, "ekf": r.ekf}),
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
impl PyIlqrWalk {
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

    /// What happened at the impacts: `periodic`, `hold` or `replan`.
    #[getter]
    fn impact_policy(&self) -> &'static str {
        self.policy.name()
    }

    /// How the plan was read: `phase`, `linear` or `zoh`.
    #[getter]
    fn interpolation(&self) -> &'static str {
        self.interpolation.name()
    }

    /// The plan's solve, as `biped ilqr-walk --json`'s `plan`: `iterations`, `converged`,
    /// `cost`, `solve_ms`, `foot_landing`, `horizon`.
    #[getter]
    fn plan(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.summary.plan)
    }

    /// The states x*₀ … x*_N of the plan solved from x0, `(N + 1, 6)`.
    #[getter]
    fn xs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        rows(py, &self.plan_data()?.xs, &[6])
    }

    /// The controls u*₀ … u*_{N−1} of the plan, `(N, 2)`.
    #[getter]
    fn us<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        rows(py, &self.plan_data()?.us, &[2])
    }

    /// The gains the controller played in eq 40, u = u*ₜ + Kₜ(x − x*ₜ), `(N, 2, 6)`: the
    /// periodic ones with `impact="periodic"` (when their Riccati recursion settled), else
    /// the plan's.
    #[getter]
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        rows(py, &self.plan_data()?.gains, &[2, 6])
    }

    /// The plan's own (finite-horizon) gains Kₜ of eq 40, `(N, 2, 6)`, as `biped.ocp`'s.
    #[getter]
    fn plan_gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        rows(py, &self.plan_data()?.plan_gains, &[2, 6])
    }

    /// With `impact="periodic"`: `sweeps` of the periodic Riccati recursion and the
    /// `predicted_spectral_radius` of the plan's discrete model, or the `error` that made the
    /// controller play the plan's gains; None for the other policies.
    #[getter]
    fn periodic_gains(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.plan_data()?.periodic)
    }

    /// The controller's counters, as `biped ilqr-walk --json`'s `ilqr`: `replans`,
    /// `replans_not_converged`, `replans_failed`, `replan_iterations`, `replan_seconds`.
    #[getter]
    fn ilqr(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.stats)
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
            "<biped.IlqrWalk {} {} ({} impacts): {}>",
            kind(&me.summary.label, me.summary.is_row),
            me.summary.label,
            me.policy,
            slf.as_super().get().outcome_text()
        )
    }
}

/// The result of `biped.ilqr_tune`: the limit-cycle search's stages, the tuned parameters and
/// their walk with the iLQR controller (impacts: hold).
#[pyclass(name = "IlqrTuned", module = "biped", frozen)]
pub struct PyIlqrTuned {
    tuned: IlqrParams,
    start: IlqrParams,
    stages: Vec<biped_control::limit_cycle::StageResult>,
    seconds: f64,
    interrupted: bool,
    walk: Py<PyIlqrWalk>,
}

/// Searches a limit cycle of the iLQR controller (report §3.4, eq 45) as `biped ilqr-tune`
/// does (see the stub for the arguments), then walks it: the keywords are the fields of
/// [`IlqrTuneRequest`], which checks and runs them. Ctrl-C stops the search with its best
/// so far.
#[pyfunction]
#[pyo3(signature = (row = None, *, params = None, steps = None, interpolation = None,
    plan_force = None, integrator = None, dt = None, rtol = None, atol = None, hip_force = 0.0,
    hip_force_ramp = 0.0, sample_dt = Some(DEFAULT_OUTPUT_PERIOD),
    schedule = vec![1, 2, 4, 8, 16, 30], iterations = 200, rounds = 4, velocity = None,
    velocity_weight = 1.0, stability_weight = 0.0, cot_weight = 0.0))]
pub fn ilqr_tune(
    py: Python<'_>,
    row: Option<&str>,
    params: Option<&Bound<'_, PyAny>>,
    steps: Option<i64>,
    interpolation: Option<&str>,
    plan_force: Option<f64>,
    integrator: Option<&str>,
    dt: Option<f64>,
    rtol: Option<f64>,
    atol: Option<f64>,
    hip_force: f64,
    hip_force_ramp: f64,
    sample_dt: Option<f64>,
    schedule: Vec<i64>,
    iterations: i64,
    rounds: i64,
    velocity: Option<f64>,
    velocity_weight: f64,
    stability_weight: f64,
    cot_weight: f64,
) -> PyResult<Py<PyIlqrTuned>> {
    let source = match (row, params) {
        (Some(_), Some(_)) => return Err(row_and_params()),
        (_, Some(p)) => Some(IlqrSource::File(path(p)?)),
        (r, None) => r.map(|r| IlqrSource::Row(r.to_string())),
    };
    let count = |field: Field, v: i64| {
        u64::try_from(v).map_err(|_| {
            app_error(RequestError::new(
                field,
                format!("must be a whole number >= 1, got {v}"),
            ))
        })
    };
    let request = IlqrTuneRequest {
        source,
        steps,
        interpolation: interpolation
            .map(|n| {
                choice(n, |n| {
                    n.parse()
                        .map_err(|e| RequestError::new(Field::Interpolation, format!("{e}")))
                })
            })
            .transpose()?,
        plan_force,
        plant: plant(integrator, dt, rtol, atol)?,
        hip_force,
        hip_force_ramp,
        sample_dt,
        schedule: schedule
            .into_iter()
            .map(|n| count(Field::Schedule, n))
            .collect::<PyResult<_>>()?,
        iterations: count(Field::Iterations, iterations)?,
        rounds: count(Field::Rounds, rounds)?,
        velocity,
        velocity_weight,
        stability_weight,
        cot_weight,
    };
    let prepared = request.prepare().map_err(app_error)?;
    let start = prepared.source.params.clone();
    // The search runs on a worker thread; this one watches for Ctrl-C (KeyboardInterrupt),
    // which stops the search as SIGINT stops `biped ilqr-tune`: the best so far is kept.
    let stop = AtomicBool::new(false);
    let result = std::thread::scope(|s| {
        let handle = s.spawn(|| {
            let search = prepared.search(&|_: SearchUpdate| {}, &stop)?;
            let walk = search.clone().walk()?;
            Ok::<_, biped_app::AppError>((search, walk))
        });
        while !handle.is_finished() {
            py.allow_threads(|| std::thread::sleep(Duration::from_millis(20)));
            if py.check_signals().is_err() {
                stop.store(true, Ordering::Relaxed);
            }
        }
        handle.join().expect("the search does not panic")
    });
    let (search, run) = result.map_err(app_error)?;
    let walk = walk_result(py, run, "none")?;
    Py::new(
        py,
        PyIlqrTuned {
            tuned: search.tuned,
            start,
            stages: search.stages,
            seconds: search.seconds,
            interrupted: search.interrupted,
            walk,
        },
    )
}

#[pymethods]
impl PyIlqrTuned {
    /// The walk of the tuned parameters (an `IlqrWalk`, impacts: hold).
    #[getter]
    fn walk(&self, py: Python<'_>) -> Py<PyIlqrWalk> {
        self.walk.clone_ref(py)
    }

    /// Every stage of the search, as `biped ilqr-tune --json`'s `search.stages`: `steps`,
    /// `start` and `best` (`value`, `completed`, `first_residual`, `velocity`, `cot`,
    /// `spectral_radius`, …), `phi`, `evaluations`, `iterations`, `rounds`, `polished`.
    #[getter]
    fn stages(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.stages)
    }

    /// The parameters the search started from, as a dict in the layout of the file.
    #[getter]
    fn start(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.start)
    }

    /// The tuned parameters, as a dict in the layout of the file.
    #[getter]
    fn params(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.tuned)
    }

    /// Wall-clock time of the search (s).
    #[getter]
    fn seconds(&self) -> f64 {
        self.seconds
    }

    /// Whether the search was stopped (Ctrl-C): the best so far is kept.
    #[getter]
    fn interrupted(&self) -> bool {
        self.interrupted
    }

    /// The parameters file's text (what `biped ilqr-tune --save FILE` writes).
    fn params_toml(&self) -> String {
        self.tuned.to_toml()
    }

    /// Writes the parameters file (`biped.ilqr_walk(params=FILE)` replays it).
    fn save(&self, path: &Bound<'_, PyAny>) -> PyResult<()> {
        let p = crate::params::path(path)?;
        self.tuned
            .write(&p)
            .map_err(|e| crate::error::from_error(Some("path"), &e))
    }

    fn __repr__(&self) -> String {
        let last = self.stages.last();
        format!(
            "<biped.IlqrTuned {} stages: f = {:.4e}>",
            self.stages.len(),
            last.map_or(f64::NAN, |s| s.best.value)
        )
    }
}
