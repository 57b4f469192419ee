//! `biped.tune`: Nelder–Mead tuning of the standard controller on eq 35, one target, as
//! `biped tune --criterion C --target X` runs it.

use crate::error::{from_error, value_error};
use crate::params::{nonneg, path, standard_params, to_py, whole};
use biped_control::limits;
use biped_control::tune::{
    best_row, criterion_from_name, tune_target, Bounds, Monitor, MultistartSettings, NmSettings,
    ObjectiveSpec, StopReason, Tuned, CRITERION_NAMES, PHI_NAMES,
};
use biped_dynamics::{with_model, Model};
use biped_sim::params::{row, row_names};
use biped_sim::WalkParams;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::time::Duration;

/// The result of `biped.tune`: the best parameter set and how the search went.
#[pyclass(name = "Tuned", module = "biped", frozen)]
pub struct PyTuned {
    tuned: Tuned,
    spec: ObjectiveSpec,
    from: String,
    settings: MultistartSettings,
    interrupted_by_user: bool,
}

impl PyTuned {
    /// The tuned parameter set.
    pub fn walk_params(&self) -> &WalkParams {
        &self.tuned.params
    }
}

/// The start point: a Table 1 row or a parameters file (`--from`).
fn start_of(from: &Bound<'_, PyAny>) -> PyResult<(WalkParams, String)> {
    if let Ok(t) = from.downcast::<PyTuned>() {
        return Ok((t.get().walk_params().clone(), "a previous tune".into()));
    }
    let p = path(from)?;
    let text = p.to_string_lossy().into_owned();
    if let Some(r) = row(&text) {
        return Ok((r.params(), format!("Table 1 row {}", r.name)));
    }
    if !p.exists() && !text.contains(['/', '.']) {
        return Err(value_error(format!(
            "--from: `{text}` is neither a Table 1 row ({}) nor an existing parameters file",
            row_names().join(", ")
        )));
    }
    let params = standard_params("--from", "biped tune --from", &p)?;
    Ok((params, format!("parameters file {}", p.display())))
}

/// Tunes the standard controller for one target (see the stub for the arguments).
#[pyfunction]
#[pyo3(signature = (criterion, target, *, start = None, starts = 4, steps = 10, seed = 1,
    max_evals = 2000, w1 = 3.0, w2 = 0.001, cycle_weight = 0.0, transient = false,
    rho_weight = 0.0, continuation = 0.15, threads = None, model = None))]
pub fn tune(
    py: Python<'_>,
    criterion: &str,
    target: f64,
    start: Option<&Bound<'_, PyAny>>,
    starts: i64,
    steps: i64,
    seed: i64,
    max_evals: i64,
    w1: f64,
    w2: f64,
    cycle_weight: f64,
    transient: bool,
    rho_weight: f64,
    continuation: f64,
    threads: Option<i64>,
    model: Option<&str>,
) -> PyResult<PyTuned> {
    let Some(crit) = criterion_from_name(criterion) else {
        return Err(value_error(format!(
            "invalid value '{criterion}' for '--criterion <NAME>' [possible values: {}]",
            CRITERION_NAMES.join(", ")
        )));
    };
    if !(target.is_finite() && target > 0.0) {
        return Err(value_error(format!(
            "--target: must be a finite number > 0, got {target}"
        )));
    }
    let from = start.map(start_of).transpose()?;
    let model_arg = model.or(from.as_ref().and_then(|(p, _)| p.model.as_deref()));
    let origin = match (model, &from) {
        (None, Some((_, label))) if start.is_some_and(|s| s.downcast::<PyTuned>().is_err()) => {
            format!(
                "key `model` of parameters file {}",
                label.trim_start_matches("parameters file ")
            )
        }
        _ => "--model".to_string(),
    };
    let model = crate::model::resolve(&origin, model_arg)?;
    let starts = whole("--starts", starts, 1)?;
    if starts > limits::MAX_STARTS as u64 {
        return Err(value_error(format!(
            "--starts: at most {}, got {starts}",
            limits::MAX_STARTS
        )));
    }
    let steps = whole("--steps", steps, 1)?;
    if steps > limits::MAX_TUNE_STEPS as u64 {
        return Err(value_error(format!(
            "--steps: at most {}, got {steps}",
            limits::MAX_TUNE_STEPS
        )));
    }
    if seed < 0 {
        return Err(value_error(format!(
            "--seed: `{seed}` is not a whole number >= 0"
        )));
    }
    let max_evals = whole("--max-evals", max_evals, 1)?;
    let threads = match threads {
        Some(t) => {
            let n = whole("--threads", t, 1)?;
            let max = limits::max_threads();
            if n > max as u64 {
                return Err(value_error(format!(
                    "--threads: at most {max} ({} per available CPU), got {n}",
                    limits::THREADS_PER_CPU
                )));
            }
            Some(n as usize)
        }
        None => None,
    };
    if transient && rho_weight != 0.0 {
        return Err(value_error(
            "the argument '--transient' cannot be used with '--rho-weight <W>'",
        ));
    }
    let spec = ObjectiveSpec {
        w1: nonneg("--w1", w1)?,
        w2: nonneg("--w2", w2)?,
        cycle_weight: nonneg("--cycle-weight", cycle_weight)?,
        fixed_point: !transient,
        rho_weight: nonneg("--rho-weight", rho_weight)?,
        ..ObjectiveSpec::new(crit, target).with_steps(steps as usize)
    };
    let settings = MultistartSettings {
        starts: starts as usize,
        seed: seed as u64,
        nm: NmSettings {
            max_evals,
            ..NmSettings::default()
        },
        continuation: nonneg("--continuation", continuation)?,
        ..MultistartSettings::default()
    };
    let monitor = Monitor::new();
    let pool = match threads {
        Some(n) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(n)
                .build()
                .map_err(|e| from_error(Some("--threads: cannot start the worker threads"), &e))?,
        ),
        None => None,
    };
    // The search runs on a worker thread; this one watches for Ctrl-C (KeyboardInterrupt),
    // which stops the search as SIGINT stops `biped tune`: the best so far is kept.
    let mut interrupted_by_user = false;
    let result = std::thread::scope(|s| {
        let job = || {
            let run = || {
                with_model!(model, M => search::<M>(&spec, from.clone(), &settings, &monitor))
                    .expect("resolved model")
            };
            match &pool {
                Some(p) => p.install(run),
                None => run(),
            }
        };
        let handle = s.spawn(job);
        while !handle.is_finished() {
            py.allow_threads(|| std::thread::sleep(Duration::from_millis(20)));
            if !interrupted_by_user && py.check_signals().is_err() {
                interrupted_by_user = true;
                monitor.request_stop();
            }
        }
        handle.join().expect("the search does not panic")
    });
    let (tuned, from_label) = result.map_err(|e| from_error(None, &e))?;
    Ok(PyTuned {
        tuned,
        spec,
        from: from_label,
        settings,
        interrupted_by_user,
    })
}

/// `single::resolve_start` and the tune of `biped tune`.
fn search<M: Model>(
    spec: &ObjectiveSpec,
    from: Option<(WalkParams, String)>,
    settings: &MultistartSettings,
    monitor: &Monitor,
) -> Result<(Tuned, String), biped_control::tune::ObjectiveError> {
    let (start, label) = match from {
        Some(f) => f,
        None => {
            let (r, e) = best_row::<M>(spec)?;
            (
                r.params(),
                format!(
                    "Table 1 row {} (the lowest F of the rows, {:.4})",
                    r.name, e.value
                ),
            )
        }
    };
    let t = tune_target::<M>(spec, &start, &Bounds::default(), settings, monitor)?;
    Ok((t, label))
}

fn stop_name(s: StopReason) -> &'static str {
    match s {
        StopReason::Converged => "converged",
        StopReason::MaxEvaluations => "budget spent",
        StopReason::Interrupted => "interrupted",
        StopReason::Reached => "reached",
    }
}

#[pymethods]
impl PyTuned {
    /// The criterion tuned: velocity, frequency or step-length.
    #[getter]
    fn criterion(&self) -> &'static str {
        self.spec.criterion.name()
    }

    /// The target (m/s, Hz or m).
    #[getter]
    fn target(&self) -> f64 {
        self.spec.target
    }

    /// The steady value of the criterion that the best walk achieved.
    #[getter]
    fn achieved(&self) -> f64 {
        self.tuned.eval().achieved
    }

    /// The best walk's cost of transport (J/m).
    #[getter]
    fn cot(&self) -> f64 {
        self.tuned.eval().cot
    }

    /// F of eq 35 at the best parameters.
    #[getter]
    fn objective(&self) -> f64 {
        self.tuned.eval().value
    }

    /// F at the start point.
    #[getter]
    fn start_objective(&self) -> f64 {
        self.tuned.result.runs[0].start_value
    }

    /// (achieved − target) / target.
    #[getter]
    fn relative_error(&self) -> f64 {
        self.tuned.eval().relative_error(self.spec.target)
    }

    /// Whether the best walk completed its steps.
    #[getter]
    fn completed(&self) -> bool {
        self.tuned.eval().completed()
    }

    /// The best walk's outcome, as `biped tune --json` gives it.
    #[getter]
    fn outcome(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.tuned.eval().outcome)
    }

    /// Judged at the fixed point (not `transient`): the residual ‖P(x*) − x*‖ of the Newton
    /// solve for the best gains (None when not solved or judged by the transient).
    #[getter]
    fn fixed_point_residual(&self) -> Option<f64> {
        self.tuned.fixed_point.as_ref().map(|f| f.residual)
    }

    /// Walks spent (stages and multistart).
    #[getter]
    fn evaluations(&self) -> u64 {
        self.tuned.evaluations
    }

    /// Whether a start was interrupted (Ctrl-C): the best so far is kept.
    #[getter]
    fn interrupted(&self) -> bool {
        self.tuned.interrupted() || self.interrupted_by_user
    }

    /// Where the search started ("Table 1 row …", "parameters file …").
    #[getter]
    fn start(&self) -> &str {
        &self.from
    }

    /// Wall-clock time (s).
    #[getter]
    fn seconds(&self) -> f64 {
        self.tuned.seconds
    }

    /// The best Φ by name: q0_1 … alpha, as `biped tune --json`'s `parameters`.
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in PHI_NAMES.iter().zip(self.tuned.result.best.phi.iter()) {
            d.set_item(*k, *v)?;
        }
        Ok(d)
    }

    /// The Nelder–Mead starts: `start`, `objective`, `start_objective`, `achieved`,
    /// `evaluations`, `iterations`, `restarts`, `reanchored`, `stop`.
    #[getter]
    fn runs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let l = PyList::empty(py);
        for (i, run) in self.tuned.result.runs.iter().enumerate() {
            let d = PyDict::new(py);
            d.set_item("start", i + 1)?;
            d.set_item("objective", run.eval.value)?;
            d.set_item("start_objective", run.start_value)?;
            d.set_item("achieved", run.eval.achieved)?;
            d.set_item("evaluations", run.evaluations)?;
            d.set_item("iterations", run.iterations)?;
            d.set_item("restarts", run.restarts)?;
            d.set_item("reanchored", run.reanchored)?;
            d.set_item("stop", stop_name(run.stop))?;
            l.append(d)?;
        }
        Ok(l)
    }

    /// The continuation's intermediate stages (`target`, `achieved`, `evaluations`).
    #[getter]
    fn stages(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.tuned.stages)
    }

    /// The settings of the search: `seed`, `starts`, `max_evals_per_start`, `steps`, `w1`,
    /// `w2`, `cycle_weight`, `fixed_point`, `rho_weight`.
    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("seed", self.settings.seed)?;
        d.set_item("starts", self.settings.starts)?;
        d.set_item("max_evals_per_start", self.settings.nm.max_evals)?;
        d.set_item("steps", self.spec.steps)?;
        d.set_item("w1", self.spec.w1)?;
        d.set_item("w2", self.spec.w2)?;
        d.set_item("cycle_weight", self.spec.cycle_weight)?;
        d.set_item("fixed_point", self.spec.fixed_point)?;
        d.set_item("rho_weight", self.spec.rho_weight)?;
        Ok(d)
    }

    /// The tuned parameter set as a dict in the layout of the parameters file.
    #[getter]
    fn params(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.tuned.params)
    }

    /// The parameters file's text (what `biped tune --out FILE` writes).
    fn params_toml(&self) -> String {
        self.tuned.params.to_toml()
    }

    /// Writes the parameters file (`biped walk --params FILE` replays it).
    fn save(&self, path: &Bound<'_, PyAny>) -> PyResult<()> {
        let p = crate::params::path(path)?;
        self.tuned
            .params
            .write(&p)
            .map_err(|e| from_error(Some("--out"), &e))
    }

    fn __repr__(&self) -> String {
        format!(
            "<biped.Tuned {} {} -> {:.5} (F = {:.6})>",
            self.spec.criterion.name(),
            self.spec.target,
            self.tuned.eval().achieved,
            self.tuned.eval().value
        )
    }
}
