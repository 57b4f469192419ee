//! Errors as Python exceptions: the `biped` tool's messages, and the application layer's with
//! the keywords for its fields.

use pyo3::exceptions::PyValueError;
use pyo3::PyErr;
use std::error::Error;

/// A `ValueError` with `message`.
pub fn value_error(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

/// The error and its causes, `a: b: c`, each cause once (a message that already ends with
/// its cause's text does not repeat it): the text the `biped` tool prints after `error: `.
pub fn message(context: Option<&str>, e: &(dyn Error + 'static)) -> String {
    let mut text = context.map(str::to_string).unwrap_or_default();
    let mut last = text.clone();
    let mut cause: Option<&(dyn Error + 'static)> = Some(e);
    while let Some(c) = cause {
        let s = c.to_string();
        if !last.ends_with(&s) {
            if !text.is_empty() {
                text.push_str(": ");
            }
            text.push_str(&s);
            last = s;
        }
        cause = c.source();
    }
    text
}

/// A `ValueError` of `e` and its causes after `context` (a flag's or keyword's name).
pub fn from_error(context: Option<&str>, e: &(dyn Error + 'static)) -> PyErr {
    value_error(message(context, e))
}

/// A `ValueError` of the application layer's error, naming the fields by their keywords
/// (`noise_q: …`).
pub fn app_error(e: impl Into<biped_app::AppError>) -> PyErr {
    value_error(e.into().render(biped_app::Field::keyword))
}
