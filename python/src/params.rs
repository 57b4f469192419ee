//! The arguments of the commands not yet served by the application layer (`tune`, `cycle`)
//! checked as the `biped` tool checks its flags, with the same messages: the keyword `steps`
//! is `--steps`, `params` is `--params`, …

use crate::error::{from_error, value_error};
use biped_control::files::KindError;
use biped_sim::WalkParams;
use pyo3::prelude::*;
use std::path::Path;

/// A JSON-serialisable value as the Python object `json.loads` makes of it (floats round-trip).
pub fn to_py<T: serde::Serialize + ?Sized>(py: Python<'_>, v: &T) -> PyResult<PyObject> {
    let text = serde_json::to_string(v).map_err(|e| value_error(e.to_string()))?;
    Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
}

/// `v` if it is finite and ≥ 0.
pub fn nonneg(flag: &str, v: f64) -> PyResult<f64> {
    if !(v.is_finite() && v >= 0.0) {
        return Err(value_error(format!(
            "{flag}: must be a finite number >= 0, got {v}"
        )));
    }
    Ok(v)
}

/// A whole number ≥ `min` (`biped tune`'s counts).
pub fn whole(flag: &str, v: i64, min: u64) -> PyResult<u64> {
    if v < 0 {
        return Err(value_error(format!(
            "{flag}: `{v}` is not a whole number >= {min}"
        )));
    }
    if (v as u64) < min {
        return Err(value_error(format!(
            "{flag}: must be at least {min}, got {v}"
        )));
    }
    Ok(v as u64)
}

/// A standard-controller parameters file of `flag` of `command` (`args::standard_params`).
pub fn standard_params(flag: &str, command: &str, path: &Path) -> PyResult<WalkParams> {
    biped_control::files::read_standard(path).map_err(|e| kind_error(flag, command, e))
}

/// An iLQR controller parameters file of `flag` of `command` (`args::ilqr_params`).
pub fn ilqr_params(
    flag: &str,
    command: &str,
    path: &Path,
) -> PyResult<biped_control::walking::IlqrParams> {
    biped_control::files::read_ilqr(path).map_err(|e| kind_error(flag, command, e))
}

fn kind_error(flag: &str, command: &str, e: KindError) -> PyErr {
    match e {
        KindError::Params(e) => from_error(Some(flag), &e),
        KindError::OtherKind { path, found } => {
            value_error(other_kind(flag, command, &path, found))
        }
    }
}

pub use biped_app::error::other_kind;

/// A path argument: `str` or `os.PathLike`.
pub fn path(obj: &Bound<'_, PyAny>) -> PyResult<std::path::PathBuf> {
    obj.extract::<std::path::PathBuf>()
}

/// `v` if it is one of `names`, else the tool's message for a value outside the choices of
/// `arg` (`--impact <IMPACT>`).
pub fn choice<'a>(arg: &str, v: &'a str, names: &[&str]) -> PyResult<&'a str> {
    if !names.contains(&v) {
        return Err(value_error(format!(
            "invalid value '{v}' for '{arg}' [possible values: {}]",
            names.join(", ")
        )));
    }
    Ok(v)
}
