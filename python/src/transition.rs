//! `biped.transition`: whether a gait of a force library can be walked into from a state
//! with the hip force known from t = 0 (`biped transition --json`,
//! `biped_control::transition`).

use crate::error::value_error;
use crate::params::{choice, to_py, whole_in};
use biped_control::schedule::library::Library;
use biped_control::transition::{
    check_force, search, target_gait, FollowUp, TransitionError, TransitionField, TransitionReport,
    TransitionSettings,
};
use biped_dynamics::DefaultModel as M;
use biped_sim::State;
use pyo3::prelude::*;

/// The option of a setting of the search, as the tool's flags name them (the messages are the
/// tool's).
fn flag(field: TransitionField) -> &'static str {
    match field {
        TransitionField::Alpha => "--alpha",
        TransitionField::StepLength => "--step-length",
        TransitionField::Horizon => "--horizon",
        TransitionField::Grid => "--alpha, --step-length, --horizon",
        TransitionField::Clearance => "--clearance",
        TransitionField::ClearanceWeight => "--clearance-weight",
        TransitionField::HipForce => "--hip-force",
        TransitionField::Gait => "--gait",
    }
}

/// The error naming its option (a force no band holds points to `--gait`).
fn flagged(e: TransitionError) -> PyErr {
    let f = flag(e.field());
    value_error(match e {
        TransitionError::NoBand { .. } => {
            format!("{f}: {e}; name one with {}", flag(TransitionField::Gait))
        }
        _ => format!("{f}: {e}"),
    })
}

/// `transition(hip_force=-51.0, *, schedule="forced", gait=None, x_start=None, alpha=None,
/// step_length=None, horizon=None, clearance=-0.008, clearance_weight=1e7, iterations=400,
/// steps=None, then="ilqr")`: the first steps of a grid (α₁ × step length × T₁; `None`: the
/// tool's defaults), each solved with the gait's step over a two-step hybrid horizon that
/// keeps the swing foot above `clearance`, then walked; a dict equal to `biped transition
/// --json` without its `seconds`.
#[pyfunction]
#[pyo3(signature = (hip_force = -51.0, *, schedule = "forced", gait = None, x_start = None,
    alpha = None, step_length = None, horizon = None, clearance = -0.008,
    clearance_weight = 1e7, iterations = 400, steps = None, then = "ilqr"))]
#[allow(clippy::too_many_arguments)]
pub fn transition(
    py: Python<'_>,
    hip_force: f64,
    schedule: &str,
    gait: Option<&str>,
    x_start: Option<&Bound<'_, PyAny>>,
    alpha: Option<Vec<f64>>,
    step_length: Option<Vec<f64>>,
    horizon: Option<Vec<f64>>,
    clearance: f64,
    clearance_weight: f64,
    iterations: i64,
    steps: Option<i64>,
    then: &str,
) -> PyResult<PyObject> {
    let then = choice("--then <THEN>", then, &["ilqr", "mpc"])?;
    let max_iter = whole_in("--iterations <K>", iterations, 1, 10_000)? as usize;
    let x_start = x_start
        .map(|x| crate::arrays::fixed::<6>(x, "--x-start"))
        .transpose()?;
    check_force(hip_force).map_err(flagged)?;
    let d = TransitionSettings::default();
    let settings = TransitionSettings {
        alphas: alpha.unwrap_or(d.alphas.clone()),
        step_lengths: step_length.unwrap_or(d.step_lengths.clone()),
        horizons: horizon.unwrap_or(d.horizons.clone()),
        z_min: clearance,
        weight: clearance_weight,
        max_iter,
        walk_steps: crate::params::steps(steps, None)?,
        ..d
    };
    settings.check().map_err(flagged)?;
    let library =
        Library::load(schedule).map_err(|e| crate::params::library_error("--schedule", &e))?;
    let gait = target_gait(&library, gait, hip_force).map_err(flagged)?;
    let start = x_start.map_or_else(
        || library.gaits[library.start].params.x0(),
        |x| State::from_column_slice(&x),
    );
    let then = if then == "mpc" {
        FollowUp::Mpc
    } else {
        FollowUp::Ilqr(gait.impact)
    };
    let results = py
        .allow_threads(|| search::<M>(&start, hip_force, &gait.params, then, &settings, &|| {}))
        .map_err(|e| value_error(format!("{}: {e}", gait.name)))?;
    let report = TransitionReport::new(gait, then, hip_force, &start, &settings, results);
    to_py(py, &report)
}
