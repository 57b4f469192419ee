//! `biped.walk`: hybrid walking with the standard controller (report §2.4–2.6), as
//! `biped walk` runs it, returning the per-step table, the trajectory and the metrics.

use crate::arrays::to_array;
use crate::error::{from_error, value_error};
use crate::params::{path, positive, standard_params, table1_row, to_py};
use biped_control::schedule::library::GaitSpec;
use biped_control::walking::IlqrParams;
use biped_dynamics::{with_model, Model};
use biped_sim::control::State;
use biped_sim::limits::{gib, MAX_SAMPLE_BYTES};
use biped_sim::params::{ControllerParams, Row};
use biped_sim::walk::DEFAULT_OUTPUT_PERIOD;
use biped_sim::{Metrics, Walk, WalkConfig, WalkParams, Walker};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;
use std::time::Instant;

/// The result of `biped.walk`: how the run ended, its steps, trajectory and metrics (the
/// base of the iLQR and MPC walks' results).
#[pyclass(name = "Walk", module = "biped", frozen, subclass)]
pub struct PyWalk {
    walk: Walk,
    metrics: Metrics,
    cfg: WalkConfig,
    params: Walked,
    row: Option<&'static Row>,
    wall: f64,
}

/// The parameters that walked: the standard controller's or the iLQR controller's.
pub enum Walked {
    /// `biped walk`'s.
    Standard(WalkParams),
    /// `biped ilqr-walk`'s and `biped mpc-walk`'s.
    Ilqr(IlqrParams),
    /// `biped schedule-walk`'s: the library's gaits (its `schedule.json`).
    Schedule(Vec<GaitSpec>),
}

impl PyWalk {
    /// The result of a walk of `params` in `wall` seconds, with the metrics of `walk`.
    pub fn new(walk: Walk, cfg: WalkConfig, params: Walked, wall: f64) -> Self {
        let metrics = Metrics::of(&walk);
        PyWalk {
            walk,
            metrics,
            cfg,
            params,
            row: None,
            wall,
        }
    }

    /// How the run ended (`completed 30 steps`, …).
    pub fn outcome_text(&self) -> String {
        self.walk.outcome.to_string()
    }
}

/// Sets the hip force (`--hip-force`, rising over `--hip-force-ramp`) and the trajectory's
/// period (`--sample-dt`, none with None) of `cfg` as the tool's output flags do.
pub fn output(
    cfg: &mut WalkConfig,
    hip_force: f64,
    hip_force_ramp: f64,
    sample_dt: Option<f64>,
) -> PyResult<()> {
    if !hip_force.is_finite() {
        return Err(value_error(format!(
            "--hip-force: must be a finite number, got {hip_force}"
        )));
    }
    if !(hip_force_ramp.is_finite() && hip_force_ramp >= 0.0) {
        return Err(value_error(format!(
            "--hip-force-ramp: must be a finite number of seconds >= 0, got {hip_force_ramp}"
        )));
    }
    cfg.hip_force = hip_force;
    cfg.hip_force_ramp = hip_force_ramp;
    if let Some(s) = sample_dt {
        positive("--sample-dt", s)?;
        cfg.output_period = Some(cfg.snap_output_period(s));
        let bytes = cfg.sample_bytes_bound();
        if bytes > MAX_SAMPLE_BYTES as f64 {
            return Err(value_error(format!(
                "--sample-dt: {s} s over {} steps (each up to the {} s step timeout) may need {} \
                 of trajectory samples, more than the {} limit; raise --sample-dt, walk fewer \
                 --steps or use --no-files",
                cfg.steps,
                cfg.step_timeout,
                gib(bytes),
                gib(MAX_SAMPLE_BYTES as f64)
            )));
        }
    }
    Ok(())
}

/// Where the parameters of a walk came from: a row, a file, or a `Tuned` result.
fn source(
    row: Option<&str>,
    params: Option<&Bound<'_, PyAny>>,
) -> PyResult<(WalkParams, Option<&'static Row>, Option<String>)> {
    match (row, params) {
        (Some(_), Some(_)) => Err(value_error(
            "the argument '--row <NAME>' cannot be used with '--params <FILE>'",
        )),
        (_, Some(p)) => {
            if let Ok(t) = p.downcast::<crate::tune::PyTuned>() {
                return Ok((
                    t.get().walk_params().clone(),
                    None,
                    Some("of the tune".into()),
                ));
            }
            let path = path(p)?;
            Ok((
                standard_params("--params", "biped walk --params", &path)?,
                None,
                Some(path.display().to_string()),
            ))
        }
        (r, None) => {
            let r = table1_row(r)?;
            Ok((r.params(), Some(r), None))
        }
    }
}

/// Runs a walk as `biped walk` does (see the stub for the arguments).
#[pyfunction]
#[pyo3(signature = (row = None, *, params = None, steps = None, integrator = None, dt = None,
    rtol = None, atol = None, q0 = None, dq0 = None, gains = None, x_start = None, model = None,
    hip_force = 0.0, hip_force_ramp = 0.0, sample_dt = Some(DEFAULT_OUTPUT_PERIOD)))]
pub fn walk(
    py: Python<'_>,
    row: Option<&str>,
    params: Option<&Bound<'_, PyAny>>,
    steps: Option<i64>,
    integrator: Option<&str>,
    dt: Option<f64>,
    rtol: Option<f64>,
    atol: Option<f64>,
    q0: Option<&Bound<'_, PyAny>>,
    dq0: Option<&Bound<'_, PyAny>>,
    gains: Option<&Bound<'_, PyAny>>,
    x_start: Option<&Bound<'_, PyAny>>,
    model: Option<&str>,
    hip_force: f64,
    hip_force_ramp: f64,
    sample_dt: Option<f64>,
) -> PyResult<PyWalk> {
    let x_start = x_start
        .map(|x| crate::arrays::fixed::<6>(x, "--x-start"))
        .transpose()?;
    if x_start.is_some() && (q0.is_some() || dq0.is_some()) {
        return Err(value_error(
            "the argument '--x-start <Q1,Q2,Q3,D1,D2,D3>' cannot be used with '--q0 <Q1,Q2,Q3>' \
             or '--dq0 <D1,D2,D3>'",
        ));
    }
    let (mut p, row, from_file) = source(row, params)?;
    if let Some(q) = q0 {
        p.q0 = crate::arrays::fixed::<3>(q, "--q0")?;
    }
    if let Some(d) = dq0 {
        p.dq0 = crate::arrays::fixed::<3>(d, "--dq0")?;
    }
    if let Some(g) = gains {
        p.controller = ControllerParams::standard(crate::arrays::fixed::<5>(g, "gains")?);
    }
    let model = match (model, &p.model, from_file) {
        (None, Some(name), Some(file)) => {
            match biped_dynamics::MODELS.iter().find(|m| *m == name) {
                Some(m) => *m,
                None => {
                    return Err(value_error(format!(
                        "parameters file {}: key `model`: `{name}` is not a generated model ({})",
                        file,
                        biped_dynamics::MODELS.join(", ")
                    )))
                }
            }
        }
        _ => crate::model::resolve("--model", model)?,
    };
    let steps = crate::params::steps(steps, p.steps)?;
    let integrator = crate::params::integrator(integrator, dt, rtol, atol, p.integrator)?;
    let mut cfg = WalkConfig {
        steps,
        integrator,
        ..WalkConfig::default()
    };
    output(&mut cfg, hip_force, hip_force_ramp, sample_dt)?;
    p.steps = Some(steps);
    p.integrator = Some(integrator);
    p.model = Some(model.to_string());
    let x0 = x_start
        .map(|x| State::from_column_slice(&x))
        .unwrap_or_else(|| p.x0());
    let controller = p.controller;
    let (walk, wall) =
        with_model!(model, M => run::<M>(py, cfg, &x0, &controller)).expect("resolved model")?;
    Ok(PyWalk {
        row,
        ..PyWalk::new(walk, cfg, Walked::Standard(p), wall)
    })
}

fn run<M: Model>(
    py: Python<'_>,
    cfg: WalkConfig,
    x0: &State,
    controller: &ControllerParams,
) -> PyResult<(Walk, f64)> {
    let walker = Walker::<M>::new(cfg).map_err(|e| from_error(None, &e))?;
    let mut c = controller.build();
    Ok(py.allow_threads(|| {
        let start = Instant::now();
        let w = walker.run(x0, &mut c);
        (w, start.elapsed().as_secs_f64())
    }))
}

fn column<'py>(py: Python<'py>, v: Vec<f64>, width: Option<usize>) -> PyResult<Bound<'py, PyAny>> {
    let n = match width {
        Some(w) => v.len() / w,
        None => v.len(),
    };
    let shape: Vec<usize> = width.into_iter().collect();
    to_array(py, v, Some(n), &shape)
}

#[pymethods]
impl PyWalk {
    /// The generated model that walked.
    #[getter]
    fn model(&self) -> &'static str {
        self.walk.model
    }

    /// The integrator, as `biped walk` describes it.
    #[getter]
    fn integrator(&self) -> String {
        self.cfg.integrator.describe()
    }

    /// How the run ended, as `biped walk` prints it ("completed 30 steps", "fell in step 3 …").
    #[getter]
    fn outcome(&self) -> String {
        self.walk.outcome.to_string()
    }

    /// The outcome as a dict, as in `biped walk --json` (`kind`, `steps` or `step`, `t`, …).
    #[getter]
    fn outcome_details(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.walk.outcome)
    }

    /// `True` if every requested step was walked.
    #[getter]
    fn completed(&self) -> bool {
        self.walk.outcome.is_completed()
    }

    /// The step where the run failed, or None.
    #[getter]
    fn failed_step(&self) -> Option<usize> {
        self.walk.outcome.failed_step()
    }

    /// The per-step table as NumPy columns: `step`, `t_start`, `duration`, `length`,
    /// `velocity`, `frequency`, `r0`, `work`, `ke_minus`, `ke_plus`, `impact_loss`,
    /// `integrator_steps` of shape `(steps,)`, and `x_start`, `x_minus`, `x_plus` of shape
    /// `(steps, 6)`.
    #[getter]
    fn steps<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.walk.steps;
        let d = PyDict::new(py);
        let col = |f: &dyn Fn(&biped_sim::StepRecord) -> f64| s.iter().map(f).collect::<Vec<_>>();
        d.set_item(
            "step",
            PyArray1::from_vec(py, s.iter().map(|r| r.step as i64).collect()),
        )?;
        d.set_item("t_start", column(py, col(&|r| r.t_start), None)?)?;
        d.set_item("duration", column(py, col(&|r| r.duration), None)?)?;
        d.set_item("length", column(py, col(&|r| r.length), None)?)?;
        d.set_item("velocity", column(py, col(&|r| r.velocity), None)?)?;
        d.set_item("frequency", column(py, col(&|r| r.frequency), None)?)?;
        d.set_item("r0", column(py, col(&|r| r.r0), None)?)?;
        d.set_item("work", column(py, col(&|r| r.work), None)?)?;
        d.set_item("ke_minus", column(py, col(&|r| r.ke_minus), None)?)?;
        d.set_item("ke_plus", column(py, col(&|r| r.ke_plus), None)?)?;
        d.set_item("impact_loss", column(py, col(&|r| r.impact_loss()), None)?)?;
        d.set_item(
            "integrator_steps",
            PyArray1::from_vec(py, s.iter().map(|r| r.integrator_steps as i64).collect()),
        )?;
        let states = |f: &dyn Fn(&biped_sim::StepRecord) -> [f64; 6]| {
            s.iter().flat_map(f).collect::<Vec<_>>()
        };
        d.set_item("x_start", column(py, states(&|r| r.x_start), Some(6))?)?;
        d.set_item("x_minus", column(py, states(&|r| r.x_minus), Some(6))?)?;
        d.set_item("x_plus", column(py, states(&|r| r.x_plus), Some(6))?)?;
        Ok(d)
    }

    /// The steps as a list of dicts, as in `biped walk --json`'s `steps`.
    #[getter]
    fn step_records(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.walk.steps)
    }

    /// The trajectory samples (every `sample_dt` of each step, plus each pre-impact state):
    /// `t`, `t_step` (time within the step), `step` (1-based), `work` (positive work of the
    /// step so far), `pre_impact` (bool) of shape `(samples,)`, `x` `(samples, 6)` and the
    /// applied torques `u` `(samples, 2)`. Empty without `sample_dt`.
    #[getter]
    fn trajectory<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.walk.samples;
        let d = PyDict::new(py);
        d.set_item("t", column(py, s.iter().map(|x| x.t).collect(), None)?)?;
        d.set_item(
            "t_step",
            column(py, s.iter().map(|x| x.t_step).collect(), None)?,
        )?;
        d.set_item(
            "step",
            PyArray1::from_vec(py, s.iter().map(|x| x.step as i64).collect()),
        )?;
        d.set_item(
            "work",
            column(py, s.iter().map(|x| x.work).collect(), None)?,
        )?;
        d.set_item(
            "pre_impact",
            PyArray1::from_vec(py, s.iter().map(|x| x.pre_impact).collect()),
        )?;
        let x: Vec<f64> = s.iter().flat_map(|x| x.x.iter().copied()).collect();
        d.set_item("x", column(py, x, Some(6))?)?;
        let u: Vec<f64> = s.iter().flat_map(|x| x.u.iter().copied()).collect();
        d.set_item("u", column(py, u, Some(2))?)?;
        Ok(d)
    }

    /// The metrics, as in `biped walk --json`: `steps_walked`, `distance`, `time`, `work`,
    /// `cot` and `steady` (mean of the last steps: `steps`, `velocity`, `frequency`,
    /// `step_length`, `step_time`, `cot`).
    #[getter]
    fn metrics(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.metrics)
    }

    /// Table 1's label of a row's walk (`criterion`, `target`, `steady`, `error`,
    /// `relative_error`), None for a parameters file.
    #[getter]
    fn table_1_label(&self, py: Python<'_>) -> PyResult<PyObject> {
        let Some(r) = self.row else {
            return Ok(py.None());
        };
        let got = r.criterion.measure(&self.metrics);
        let d = PyDict::new(py);
        d.set_item("criterion", r.criterion.name())?;
        d.set_item("target", r.target)?;
        d.set_item("steady", got)?;
        d.set_item("error", got - r.target)?;
        d.set_item("relative_error", (got - r.target) / r.target)?;
        Ok(d.into_any().unbind())
    }

    /// Simulated time at the end of the run (s).
    #[getter]
    fn time(&self) -> f64 {
        self.walk.t_end
    }

    /// The state at the end of the run `(6,)`.
    #[getter]
    fn x_end<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.walk.x_end.as_slice())
    }

    /// Integrator work: `rhs_evaluations`, `integrator_steps`, `rejected_steps`,
    /// `event_evaluations`, `samples`, `wall_time_s`.
    #[getter]
    fn stats<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let s = &self.walk.stats;
        let d = PyDict::new(py);
        d.set_item("rhs_evaluations", s.n_rhs)?;
        d.set_item("integrator_steps", s.n_accepted)?;
        d.set_item("rejected_steps", s.n_rejected)?;
        d.set_item("event_evaluations", s.n_event_evals)?;
        d.set_item("samples", self.walk.samples.len())?;
        d.set_item("wall_time_s", self.wall)?;
        Ok(d)
    }

    /// The parameters that walked (with the steps, integrator and model), as a dict in the
    /// layout of the parameters file.
    #[getter]
    fn params(&self, py: Python<'_>) -> PyResult<PyObject> {
        match &self.params {
            Walked::Standard(p) => to_py(py, p),
            Walked::Ilqr(p) => to_py(py, p),
            Walked::Schedule(g) => to_py(py, g),
        }
    }

    /// The parameters file's text (`params.toml` of `biped walk`; `ilqr_params.toml` of
    /// `biped ilqr-walk` and `biped mpc-walk`); a schedule walk has none (its gaits are
    /// `params`).
    fn params_toml(&self) -> PyResult<String> {
        match &self.params {
            Walked::Standard(p) => Ok(p.to_toml()),
            Walked::Ilqr(p) => Ok(p.to_toml()),
            Walked::Schedule(_) => Err(value_error(
                "a schedule walk has no parameters file: its gaits are `params`",
            )),
        }
    }

    fn __repr__(&self) -> String {
        format!(
            "<biped.Walk {} on {}: {}>",
            self.row.map(|r| r.name).unwrap_or("parameters"),
            self.walk.model,
            self.walk.outcome
        )
    }
}
