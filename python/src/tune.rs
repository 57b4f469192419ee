//! `biped.tune`: Nelder–Mead tuning of the standard controller on eq 35: its keywords are the
//! fields of the application layer's [`TuneRequest`], which `biped tune` runs too; one target
//! gives a `Tuned`, a sweep over a range of targets a `TuneSweep`.

use crate::error::{app_error, from_error};
use crate::params::{path, to_py};
use biped_app::tune::{
    criterion as criterion_of, stop_words, DirectRun, PreparedTune, SweepReport, TuneMethod,
    TuneRequest, TuneRun, TuneStart,
};
use biped_app::{AppError, Field, RequestError};
use biped_control::tune::{Monitor, SweepRecord, PHI_NAMES};
use biped_sim::WalkParams;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};
use std::time::Duration;

/// The result of `biped.tune` for one target: the best parameter set and how the search went.
#[pyclass(name = "Tuned", module = "biped", frozen)]
pub struct PyTuned {
    run: TuneRun,
    interrupted_by_user: bool,
}

impl PyTuned {
    /// The tuned parameter set.
    pub fn walk_params(&self) -> &WalkParams {
        &self.run.tuned.params
    }
}

/// The result of `biped.tune` for one target by the direct method: the gait at a fixed point
/// of its step map, whether it is stable and on target.
#[pyclass(name = "FixedPointTune", module = "biped", frozen)]
pub struct PyFixedPointTune {
    run: DirectRun,
}

/// The result of `biped.tune` for a sweep: every target's record and the sweep's summary.
#[pyclass(name = "TuneSweep", module = "biped", frozen)]
pub struct PyTuneSweep {
    report: SweepReport,
    interrupted_by_user: bool,
}

/// The start point of `start`: a Table 1 row or a parameters file, or a previous `Tuned`.
fn start_of(start: &Bound<'_, PyAny>) -> PyResult<TuneStart> {
    if let Ok(t) = start.downcast::<PyFixedPointTune>() {
        return Ok(TuneStart::Given(
            Box::new(t.get().run.params.clone()),
            "a previous tune".into(),
        ));
    }
    if let Ok(t) = start.downcast::<PyTuned>() {
        return Ok(TuneStart::Given(
            Box::new(t.get().walk_params().clone()),
            "a previous tune".into(),
        ));
    }
    Ok(TuneStart::Named(
        path(start)?.to_string_lossy().into_owned(),
    ))
}

/// A count of `field`: a whole number (its range is the request's rule).
fn count(field: Field, v: i64, min: u64) -> PyResult<u64> {
    u64::try_from(v).map_err(|_| {
        app_error(RequestError::new(
            field,
            format!("must be a whole number >= {min}, got {v}"),
        ))
    })
}

/// Runs `job` on a worker thread while this one watches for Ctrl-C (KeyboardInterrupt), which
/// stops the search as SIGINT stops `biped tune`: the best so far is kept. Returns whether the
/// user interrupted.
fn watched<R: Send>(
    py: Python<'_>,
    monitor: &Monitor,
    job: impl FnOnce() -> Result<R, AppError> + Send,
) -> PyResult<(R, bool)> {
    let mut interrupted = false;
    let result = std::thread::scope(|s| {
        let handle = s.spawn(job);
        while !handle.is_finished() {
            py.allow_threads(|| std::thread::sleep(Duration::from_millis(20)));
            if !interrupted && py.check_signals().is_err() {
                interrupted = true;
                monitor.request_stop();
            }
        }
        handle.join().expect("the search does not panic")
    });
    Ok((result.map_err(app_error)?, interrupted))
}

/// Tunes the standard controller as `biped tune` does (see the stub for the arguments): the
/// keywords are the fields of [`TuneRequest`], which checks and runs them.
#[pyfunction]
#[pyo3(signature = (criterion = None, target = None, *, sweep = None, range = None,
    start = None, method = None, max_rho = 0.9, starts = 4, steps = 10, seed = 1, max_evals = 2000, w1 = 3.0, w2 = 0.001,
    cycle_weight = 0.0, transient = false, rho_weight = 0.0, hip_force = 0.0,
    continuation = 0.15, tolerance = 0.02, threads = None, model = None))]
pub fn tune(
    py: Python<'_>,
    criterion: Option<&str>,
    target: Option<f64>,
    sweep: Option<&str>,
    range: Option<&str>,
    start: Option<&Bound<'_, PyAny>>,
    method: Option<&str>,
    max_rho: f64,
    starts: i64,
    steps: i64,
    seed: i64,
    max_evals: i64,
    w1: f64,
    w2: f64,
    cycle_weight: f64,
    transient: bool,
    rho_weight: f64,
    hip_force: f64,
    continuation: f64,
    tolerance: f64,
    threads: Option<i64>,
    model: Option<&str>,
) -> PyResult<PyObject> {
    let name = |field, n: Option<&str>| {
        n.map(|n| criterion_of(field, n))
            .transpose()
            .map_err(app_error)
    };
    let request = TuneRequest {
        criterion: name(Field::Criterion, criterion)?,
        target,
        sweep: name(Field::Sweep, sweep)?,
        range: range.map(str::to_string),
        start: start.map(start_of).transpose()?,
        method: method
            .map(|m| TuneMethod::parse(Field::TuneMethod, m))
            .transpose()
            .map_err(app_error)?,
        max_rho,
        starts: count(Field::Starts, starts, 1)?,
        steps: count(Field::Steps, steps, 1)?,
        seed: count(Field::Seed, seed, 0)?,
        max_evals: count(Field::MaxEvals, max_evals, 1)?,
        w1,
        w2,
        cycle_weight,
        transient,
        rho_weight,
        hip_force,
        continuation,
        tolerance,
        threads: threads.map(|t| count(Field::Threads, t, 1)).transpose()?,
        model: model.map(str::to_string),
        ..TuneRequest::default()
    };
    let monitor = Monitor::new();
    match request.prepare().map_err(app_error)? {
        PreparedTune::Direct(p) => {
            let run = py.allow_threads(|| p.run()).map_err(app_error)?;
            Ok(Py::new(py, PyFixedPointTune { run })?.into_any())
        }
        PreparedTune::One(p) => {
            let (run, interrupted_by_user) = watched(py, &monitor, || p.run(&monitor))?;
            Ok(Py::new(
                py,
                PyTuned {
                    run,
                    interrupted_by_user,
                },
            )?
            .into_any())
        }
        PreparedTune::Sweep(p) => {
            let (crit, range, shard) = (p.settings.criterion(), p.range, p.shard);
            let (run, interrupted_by_user) = watched(py, &monitor, || {
                let start = p.start()?;
                p.run(start, &monitor, |_: &SweepRecord| {})
            })?;
            let report = SweepReport::new(
                &run.records,
                crit,
                Some(&range),
                Some(shard),
                &[],
                run.seconds,
                run.interrupted,
            );
            Ok(Py::new(
                py,
                PyTuneSweep {
                    report,
                    interrupted_by_user,
                },
            )?
            .into_any())
        }
    }
}

#[pymethods]
impl PyTuneSweep {
    /// The criterion swept.
    #[getter]
    fn criterion(&self) -> &'static str {
        self.report.criterion
    }

    /// The range, `A:B:STEP`.
    #[getter]
    fn range(&self) -> Option<&str> {
        self.report.range.as_deref()
    }

    /// Every target's record (`target`, `achieved`, `relative_error`, `reached`, `cot`,
    /// `objective`, `evaluations`, `seconds`, `completed`, `outcome`, `warm_start`, `params`,
    /// …), in target order, as the sweep's JSON lines hold them.
    #[getter]
    fn records(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.report.records)
    }

    /// The targets reached within the tolerance.
    #[getter]
    fn reached(&self) -> Vec<f64> {
        self.report
            .records
            .iter()
            .filter(|r| r.reached)
            .map(|r| r.target)
            .collect()
    }

    /// The targets not reached.
    #[getter]
    fn unreached(&self) -> Vec<f64> {
        self.report.unreached.clone()
    }

    /// The span of the targets reached (None when none was).
    #[getter]
    fn reached_span(&self) -> Option<(f64, f64)> {
        self.report.reached_span.map(|[a, b]| (a, b))
    }

    /// The span of the achieved values of the walks that completed.
    #[getter]
    fn achieved_span(&self) -> Option<(f64, f64)> {
        self.report.achieved_span.map(|[a, b]| (a, b))
    }

    /// Table 1's span of the criterion.
    #[getter]
    fn report_span(&self) -> (f64, f64) {
        (self.report.report_span[0], self.report.report_span[1])
    }

    /// Walks spent.
    #[getter]
    fn evaluations(&self) -> u64 {
        self.report.evaluations
    }

    /// Wall-clock time (s).
    #[getter]
    fn seconds(&self) -> f64 {
        self.report.seconds
    }

    /// Whether the sweep was stopped (Ctrl-C) before its last target.
    #[getter]
    fn interrupted(&self) -> bool {
        self.report.interrupted || self.interrupted_by_user
    }

    /// The tuned parameter set of `target` as a dict in the layout of the parameters file
    /// (None when the sweep has no record of it).
    fn params(&self, py: Python<'_>, target: f64) -> PyResult<Option<PyObject>> {
        self.report
            .records
            .iter()
            .find(|r| r.target == target)
            .map(|r| to_py(py, &r.params))
            .transpose()
    }

    fn __repr__(&self) -> String {
        format!(
            "<biped.TuneSweep {} {}: {} of {} targets reached>",
            self.report.criterion,
            self.report.range.as_deref().unwrap_or(""),
            self.report.reached_targets,
            self.report.targets
        )
    }
}

#[pymethods]
impl PyFixedPointTune {
    /// The criterion tuned: velocity, frequency or step-length.
    #[getter]
    fn criterion(&self) -> &'static str {
        self.run.prepared.criterion.name()
    }

    /// The target (m/s, Hz or m).
    #[getter]
    fn target(&self) -> f64 {
        self.run.prepared.target
    }

    /// The criterion of the step from the fixed point x*.
    #[getter]
    fn achieved(&self) -> f64 {
        self.run.designed.tune.achieved
    }

    /// (achieved − target) / target.
    #[getter]
    fn relative_error(&self) -> f64 {
        self.run.designed.tune.relative_error
    }

    /// Whether the target and the fixed point hold to their tolerances (1e-6 relative, 1e-9).
    #[getter]
    fn reached(&self) -> bool {
        self.run.designed.tune.reached
    }

    /// The spectral radius ρ of the step map's Jacobian at x*.
    #[getter]
    fn spectral_radius(&self) -> f64 {
        self.run.designed.tune.spectral_radius
    }

    /// Whether ρ ≤ `max_rho`.
    #[getter]
    fn stable(&self) -> bool {
        self.run.designed.tune.stable
    }

    /// The stability bound asked for.
    #[getter]
    fn max_rho(&self) -> f64 {
        self.run.prepared.settings.max_rho
    }

    /// How it ended: `reached`, `nearest-stable` (the target is out of reach of stable gaits
    /// from these seeds: the nearest stable one) or `no-stable-gait`.
    #[getter]
    fn outcome(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.run.outcome())
    }

    /// ‖P(x*) − x*‖.
    #[getter]
    fn fixed_point_residual(&self) -> f64 {
        self.run.designed.tune.fixed_point_residual
    }

    /// The step's cost of transport (J/m).
    #[getter]
    fn cot(&self) -> f64 {
        self.run.designed.tune.cot
    }

    /// Where it started ("catalogue gait …", "Table 1 row …", "parameters file …").
    #[getter]
    fn start(&self) -> &str {
        &self.run.from
    }

    /// Every seed tried, nearest first (`seed`, `start_value`, `reached_stable`, `stop`).
    #[getter]
    fn seeds(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.run.designed.tried)
    }

    /// Why the search stopped, in words.
    #[getter]
    fn stop(&self) -> &str {
        &self.run.designed.tune.stop
    }

    /// Wall-clock time (s).
    #[getter]
    fn seconds(&self) -> f64 {
        self.run.seconds
    }

    /// The gait's parameter set as a dict in the layout of the parameters file.
    #[getter]
    fn params(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.run.params)
    }

    /// The parameters file's text (what `biped tune --out FILE` writes for a stable gait).
    fn params_toml(&self) -> String {
        self.run.params.to_toml()
    }

    /// Writes the parameters file (`biped walk --params FILE` replays it), stable or not.
    fn save(&self, path: &Bound<'_, PyAny>) -> PyResult<()> {
        let p = crate::params::path(path)?;
        self.run
            .params
            .write(&p)
            .map_err(|e| from_error(Some("path"), &e))
    }

    /// The report as `biped tune --json` gives it (without `params_file`).
    fn to_dict(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.run.report(None))
    }

    fn __repr__(&self) -> String {
        let t = &self.run.designed.tune;
        format!(
            "<biped.FixedPointTune {} {} -> {:.6} (ρ = {:.4}, {})>",
            self.run.prepared.criterion.name(),
            self.run.prepared.target,
            t.achieved,
            t.spectral_radius,
            if t.stable { "stable" } else { "unstable" }
        )
    }
}

#[pymethods]
impl PyTuned {
    /// The spectral radius of the step map at the tuned fixed point (else at the walk's end
    /// when `rho_weight` weighed it; None: neither).
    #[getter]
    fn spectral_radius(&self) -> Option<f64> {
        self.run.spectral_radius
    }

    /// Whether `spectral_radius` ≤ `max_rho` (None without a spectral radius).
    #[getter]
    fn stable(&self) -> Option<bool> {
        self.run.spectral_radius.map(|r| r <= self.run.max_rho)
    }

    /// The criterion tuned: velocity, frequency or step-length.
    #[getter]
    fn criterion(&self) -> &'static str {
        self.run.spec.criterion.name()
    }

    /// The target (m/s, Hz or m).
    #[getter]
    fn target(&self) -> f64 {
        self.run.spec.target
    }

    /// The steady value of the criterion that the best walk achieved.
    #[getter]
    fn achieved(&self) -> f64 {
        self.run.tuned.eval().achieved
    }

    /// The best walk's cost of transport (J/m).
    #[getter]
    fn cot(&self) -> f64 {
        self.run.tuned.eval().cot
    }

    /// F of eq 35 at the best parameters.
    #[getter]
    fn objective(&self) -> f64 {
        self.run.tuned.eval().value
    }

    /// F at the start point.
    #[getter]
    fn start_objective(&self) -> f64 {
        self.run.tuned.result.runs[0].start_value
    }

    /// (achieved − target) / target.
    #[getter]
    fn relative_error(&self) -> f64 {
        self.run.tuned.eval().relative_error(self.run.spec.target)
    }

    /// Whether the best walk completed its steps.
    #[getter]
    fn completed(&self) -> bool {
        self.run.tuned.eval().completed()
    }

    /// The best walk's outcome, as `biped tune --json` gives it.
    #[getter]
    fn outcome(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.run.tuned.eval().outcome)
    }

    /// Judged at the fixed point (not `transient`): the residual ‖P(x*) − x*‖ of the Newton
    /// solve for the best gains (None when not solved or judged by the transient).
    #[getter]
    fn fixed_point_residual(&self) -> Option<f64> {
        self.run.tuned.fixed_point.as_ref().map(|f| f.residual)
    }

    /// Walks spent (stages and multistart).
    #[getter]
    fn evaluations(&self) -> u64 {
        self.run.tuned.evaluations
    }

    /// Whether a start was interrupted (Ctrl-C): the best so far is kept.
    #[getter]
    fn interrupted(&self) -> bool {
        self.run.tuned.interrupted() || self.interrupted_by_user
    }

    /// Where the search started ("Table 1 row …", "parameters file …").
    #[getter]
    fn start(&self) -> &str {
        &self.run.from
    }

    /// Wall-clock time (s).
    #[getter]
    fn seconds(&self) -> f64 {
        self.run.tuned.seconds
    }

    /// The best Φ by name: q0_1 … alpha, as `biped tune --json`'s `parameters`.
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (k, v) in PHI_NAMES.iter().zip(self.run.tuned.result.best.phi.iter()) {
            d.set_item(*k, *v)?;
        }
        Ok(d)
    }

    /// The Nelder–Mead starts: `start`, `objective`, `start_objective`, `achieved`,
    /// `evaluations`, `iterations`, `restarts`, `reanchored`, `stop`.
    #[getter]
    fn runs<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let l = PyList::empty(py);
        for (i, run) in self.run.tuned.result.runs.iter().enumerate() {
            let d = PyDict::new(py);
            d.set_item("start", i + 1)?;
            d.set_item("objective", run.eval.value)?;
            d.set_item("start_objective", run.start_value)?;
            d.set_item("achieved", run.eval.achieved)?;
            d.set_item("evaluations", run.evaluations)?;
            d.set_item("iterations", run.iterations)?;
            d.set_item("restarts", run.restarts)?;
            d.set_item("reanchored", run.reanchored)?;
            d.set_item("stop", stop_words(run.stop))?;
            l.append(d)?;
        }
        Ok(l)
    }

    /// The continuation's intermediate stages (`target`, `achieved`, `evaluations`).
    #[getter]
    fn stages(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.run.tuned.stages)
    }

    /// The settings of the search: `seed`, `starts`, `max_evals_per_start`, `steps`, `w1`,
    /// `w2`, `cycle_weight`, `fixed_point`, `rho_weight`.
    #[getter]
    fn settings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("seed", self.run.multistart.seed)?;
        d.set_item("starts", self.run.multistart.starts)?;
        d.set_item("max_evals_per_start", self.run.multistart.nm.max_evals)?;
        d.set_item("steps", self.run.spec.steps)?;
        d.set_item("w1", self.run.spec.w1)?;
        d.set_item("w2", self.run.spec.w2)?;
        d.set_item("cycle_weight", self.run.spec.cycle_weight)?;
        d.set_item("fixed_point", self.run.spec.fixed_point)?;
        d.set_item("rho_weight", self.run.spec.rho_weight)?;
        Ok(d)
    }

    /// The tuned parameter set as a dict in the layout of the parameters file.
    #[getter]
    fn params(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.run.tuned.params)
    }

    /// The parameters file's text (what `biped tune --out FILE` writes).
    fn params_toml(&self) -> String {
        self.run.tuned.params.to_toml()
    }

    /// Writes the parameters file (`biped walk --params FILE` replays it).
    fn save(&self, path: &Bound<'_, PyAny>) -> PyResult<()> {
        let p = crate::params::path(path)?;
        self.run
            .tuned
            .params
            .write(&p)
            .map_err(|e| from_error(Some("path"), &e))
    }

    fn __repr__(&self) -> String {
        format!(
            "<biped.Tuned {} {} -> {:.5} (F = {:.6})>",
            self.run.spec.criterion.name(),
            self.run.spec.target,
            self.run.tuned.eval().achieved,
            self.run.tuned.eval().value
        )
    }
}
