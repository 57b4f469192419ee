//! What the bindings' functions share beside their requests: a result as the Python object
//! of its JSON, and a path argument.

use crate::error::value_error;
use pyo3::prelude::*;

/// A JSON-serialisable value as the Python object `json.loads` makes of it (floats round-trip).
pub fn to_py<T: serde::Serialize + ?Sized>(py: Python<'_>, v: &T) -> PyResult<PyObject> {
    let text = serde_json::to_string(v).map_err(|e| value_error(e.to_string()))?;
    Ok(py.import("json")?.call_method1("loads", (text,))?.unbind())
}

/// A path argument: `str` or `os.PathLike`.
pub fn path(obj: &Bound<'_, PyAny>) -> PyResult<std::path::PathBuf> {
    obj.extract::<std::path::PathBuf>()
}
