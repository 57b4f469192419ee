//! The arguments of the commands not yet served by the application layer (`ocp`, the
//! schedule walk, `cycle`, `transition`) checked as the `biped` tool checks its flags, with the same
//! messages: the keyword `steps` is `--steps`, `params` is `--params`, …

use crate::error::{from_error, value_error};
use biped_control::files::KindError;
use biped_control::schedule::library::LibraryError;
use biped_sim::limits::MAX_STEPS;
use biped_sim::WalkParams;
use pyo3::prelude::*;
use std::path::Path;

/// A JSON-serialisable value as the Python object `json.loads` makes of it (floats round-trip).
pub fn to_py<T: serde::Serialize + ?Sized>(py: Python<'_>, v: &T) -> PyResult<PyObject> {
    let text = serde_json::to_string(v).map_err(|e| value_error(e.to_string()))?;
    Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
}

/// `v` if it is finite.
pub fn finite(flag: &str, v: f64) -> PyResult<f64> {
    if !v.is_finite() {
        return Err(value_error(format!(
            "{flag}: must be a finite number, got {v}"
        )));
    }
    Ok(v)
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

/// A gait library's error as given to `flag` (the tool's words).
pub fn library_error(flag: &str, e: &LibraryError) -> PyErr {
    value_error(biped_app::error::library_message(flag, e))
}

/// `--steps` over the parameters file's `steps`, else 30.
pub fn steps(flag: Option<i64>, from_file: Option<usize>) -> PyResult<usize> {
    match flag {
        Some(n) if n < 1 => Err(value_error(format!("--steps: must be at least 1, got {n}"))),
        Some(n) if n > MAX_STEPS as i64 => Err(value_error(format!(
            "--steps: at most {MAX_STEPS}, got {n}"
        ))),
        Some(n) => Ok(n as usize),
        None => Ok(from_file.unwrap_or(30)),
    }
}

/// A path argument: `str` or `os.PathLike`.
pub fn path(obj: &Bound<'_, PyAny>) -> PyResult<std::path::PathBuf> {
    obj.extract::<std::path::PathBuf>()
}

/// A whole number in `min..=max` given to `arg` (`--iterations <K>`), with the message of the
/// tool's value parser (`crate::args::whole_in` of the `biped` tool).
pub fn whole_in(arg: &str, v: i64, min: u64, max: u64) -> PyResult<u64> {
    if v < 0 || (v as u64) < min || (v as u64) > max {
        let rule = if max == u64::MAX {
            format!("a whole number >= {min}")
        } else {
            format!("a whole number from {min} to {max}")
        };
        return Err(value_error(format!(
            "invalid value '{v}' for '{arg}': must be {rule}, got {v}"
        )));
    }
    Ok(v as u64)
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
