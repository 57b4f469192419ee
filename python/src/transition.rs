//! `biped.transition`: whether a gait of a force library can be walked into from a state
//! with the hip force known from t = 0: the keywords are the fields of the application
//! layer's [`TransitionRequest`], which `biped transition` runs too.

use crate::error::app_error;
use crate::params::to_py;
use crate::request::{vector, whole};
use biped_app::transition::{TransitionRequest, TransitionRun};
use biped_app::{Field, RequestError};
use biped_control::schedule::library::GaitPlayer;
use numpy::PyArray1;
use pyo3::prelude::*;

/// The search's result: the target gait, the settings, the counts, the best candidate and
/// every candidate.
#[pyclass(name = "Transition", module = "biped", frozen)]
pub struct PyTransition {
    run: TransitionRun,
}

/// What plays the gait from the first impact on, by name.
fn player(name: &str) -> Result<GaitPlayer, RequestError> {
    match name {
        "ilqr" => Ok(GaitPlayer::Ilqr),
        "mpc" => Ok(GaitPlayer::Mpc),
        _ => Err(RequestError::new(
            Field::Then,
            format!("unknown player `{name}`; the players are ilqr, mpc"),
        )),
    }
}

/// The search of a gait's entry (see the stub): the keywords are the fields of
/// [`TransitionRequest`] (`None`: its defaults), which checks and runs them.
#[pyfunction]
#[pyo3(signature = (hip_force = -51.0, *, schedule = "forced", gait = None, x_start = None,
    alpha = None, step_length = None, horizon = None, clearance = -0.008,
    clearance_weight = 1e7, iterations = None, steps = None, then = "ilqr"))]
#[allow(clippy::too_many_arguments)]
pub fn transition(
    py: Python<'_>,
    hip_force: f64,
    schedule: &str,
    gait: Option<String>,
    x_start: Option<&Bound<'_, PyAny>>,
    alpha: Option<Vec<f64>>,
    step_length: Option<Vec<f64>>,
    horizon: Option<Vec<f64>>,
    clearance: f64,
    clearance_weight: f64,
    iterations: Option<&Bound<'_, PyAny>>,
    steps: Option<i64>,
    then: &str,
) -> PyResult<PyTransition> {
    let d = TransitionRequest::default();
    let request = TransitionRequest {
        schedule: schedule.to_string(),
        gait,
        hip_force,
        x_start: vector::<6>(x_start, Field::XStart)?,
        alpha: alpha.unwrap_or(d.alpha),
        step_length: step_length.unwrap_or(d.step_length),
        horizon: horizon.unwrap_or(d.horizon),
        clearance,
        clearance_weight,
        then: player(then).map_err(app_error)?,
        iterations: iterations
            .map(|k| whole(k, Field::Iterations, 1))
            .transpose()?
            .unwrap_or(d.iterations),
        steps,
    };
    let prepared = request.prepare().map_err(app_error)?;
    let run = py
        .allow_threads(|| prepared.run(&|| {}))
        .map_err(app_error)?;
    Ok(PyTransition { run })
}

#[pymethods]
impl PyTransition {
    /// The constant hip force from t = 0 (N).
    #[getter]
    fn hip_force(&self) -> f64 {
        self.run.report.hip_force
    }

    /// The start state, `(6,)`.
    #[getter]
    fn start<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, &self.run.report.start)
    }

    /// The target gait's name.
    #[getter]
    fn gait(&self) -> &str {
        &self.run.report.gait
    }

    /// The force the target gait's plan is made under (N).
    #[getter]
    fn gait_plan_force(&self) -> f64 {
        self.run.report.gait_plan_force
    }

    /// The gait's impact policy in the library.
    #[getter]
    fn impact(&self) -> &str {
        self.run.report.impact
    }

    /// What plays the gait from the first impact on (`ilqr`, `mpc`).
    #[getter]
    fn then(&self) -> &str {
        self.run.report.then
    }

    /// The search's settings: `alphas`, `step_lengths`, `horizons`, `z_min`, `weight`,
    /// `landing_nodes`, `max_iter`, `walk_steps`.
    #[getter]
    fn settings(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.run.report.settings)
    }

    /// Candidates solved.
    #[getter]
    fn candidates(&self) -> usize {
        self.run.report.candidates
    }

    /// Candidates solved without gaps.
    #[getter]
    fn feasible(&self) -> usize {
        self.run.report.feasible
    }

    /// Candidates whose plan keeps the foot clear and touches down ahead of the stance foot.
    #[getter]
    fn plans_walk(&self) -> usize {
        self.run.report.plans_walk
    }

    /// Candidates whose walk completed every step.
    #[getter]
    fn walked(&self) -> usize {
        self.run.report.walked
    }

    /// The most steps a candidate's walk completed.
    #[getter]
    fn best_steps_walked(&self) -> usize {
        self.run.report.best_steps_walked
    }

    /// The best candidate (most steps walked, then a plan that steps, then the lowest cost),
    /// as a dict of `results`.
    #[getter]
    fn best(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.run.report.best)
    }

    /// Every candidate, in the grid's order: `alpha`, `step`, `horizon`, `iterations`,
    /// `cost`, `feasible`, `z_lowest`, `landing`, `touchdown`, `plan_walks`, `steps_walked`,
    /// `outcome`, `x_plus`.
    #[getter]
    fn results(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.run.report.results)
    }

    /// The candidates, best first (as `biped transition` lists them).
    #[getter]
    fn ranked(&self, py: Python<'_>) -> PyResult<PyObject> {
        to_py(py, &self.run.report.ranked())
    }

    /// Wall time of the search (s).
    #[getter]
    fn seconds(&self) -> f64 {
        self.run.wall
    }

    fn __repr__(&self) -> String {
        let r = &self.run.report;
        format!(
            "<biped.Transition into {} under {} N: {} of {} candidates walk {} steps>",
            r.gait, r.hip_force, r.walked, r.candidates, r.settings.walk_steps
        )
    }
}
