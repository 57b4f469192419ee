//! `biped.robustness`: the perturbation tests of report §3.5.1 (`biped robustness`), keywords
//! into the application layer's `RobustnessRequest`; the report as a dict (the tool's
//! `--json`).

use crate::error::app_error;
use crate::params::to_py;
use crate::request::{choice, whole};
use biped_app::robustness::{RobustnessRequest, Silent, SuiteEstimators};
use biped_app::{Field, RequestError};
use biped_control::walking::ImpactPolicy;
use pyo3::prelude::*;

/// Names given as one comma-separated string or a sequence of strings.
fn names(obj: Option<&Bound<'_, PyAny>>, field: Field) -> PyResult<Option<Vec<String>>> {
    let Some(o) = obj else { return Ok(None) };
    if let Ok(s) = o.extract::<String>() {
        return Ok(Some(s.split(',').map(str::to_string).collect()));
    }
    o.extract::<Vec<String>>().map(Some).map_err(|_| {
        app_error(RequestError::new(
            field,
            format!("must be a string of names separated by commas, or a list of names, got {o}"),
        ))
    })
}

/// The largest perturbations a controller survives (report §3.5.1), for the standard and
/// the iLQR controller at matched speed, or, with `controllers`, the suite of every
/// controller; a dict of the report (`biped robustness --json`).
#[pyfunction]
#[pyo3(signature = (*, ilqr = None, standard = None, steps = None, seeds = None,
    iterations = None, controllers = None, gaits = None, estimator = None, mismatch = None,
    impact = None))]
#[allow(clippy::too_many_arguments)]
pub fn robustness(
    py: Python<'_>,
    ilqr: Option<String>,
    standard: Option<String>,
    steps: Option<&Bound<'_, PyAny>>,
    seeds: Option<&Bound<'_, PyAny>>,
    iterations: Option<&Bound<'_, PyAny>>,
    controllers: Option<&Bound<'_, PyAny>>,
    gaits: Option<&Bound<'_, PyAny>>,
    estimator: Option<&str>,
    mismatch: Option<String>,
    impact: Option<&str>,
) -> PyResult<PyObject> {
    let number = |o: Option<&Bound<'_, PyAny>>, f: Field| -> PyResult<Option<i64>> {
        o.map(|o| whole(o, f, 1).map(|n| n.min(i64::MAX as u64) as i64))
            .transpose()
    };
    let request = RobustnessRequest {
        ilqr,
        standard,
        steps: number(steps, Field::Steps)?,
        seeds: number(seeds, Field::Seeds)?,
        iterations: number(iterations, Field::Iterations)?,
        controllers: names(controllers, Field::Controllers)?,
        gaits: names(gaits, Field::Gaits)?,
        estimator: estimator
            .map(|e| {
                choice(e, |s| {
                    s.parse::<SuiteEstimators>()
                        .map_err(|m| RequestError::new(Field::Estimator, m))
                })
            })
            .transpose()?,
        mismatch,
        impact: impact
            .map(|p| {
                choice(p, |s| {
                    s.parse::<ImpactPolicy>()
                        .map_err(|e| RequestError::new(Field::Impact, e.to_string()))
                })
            })
            .transpose()?,
    };
    let prepared = request.prepare().map_err(app_error)?;
    let report = py
        .allow_threads(|| prepared.run(&Silent))
        .map_err(app_error)?;
    to_py(py, &report.to_json())
}
