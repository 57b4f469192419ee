//! Standard output that reports a failed write instead of panicking.
//!
//! `println!` panics when stdout is a closed pipe (`biped ocp | head -1`) or a full disk
//! (`> /dev/full`). The `outln!` and `out!` macros write the same bytes to the locked
//! stdout and return a [`StdoutError`], which the commands pass up with `?`: `main` then ends
//! quietly (exit 0) on a closed pipe and reports every other failure as
//! `error: writing to stdout: …` with exit 1. They work from any thread (a sweep prints from
//! the worker pool).

use std::fmt;
use std::io::{self, Write};

/// A write to stdout that failed.
#[derive(Debug)]
pub struct StdoutError(pub io::Error);

impl StdoutError {
    /// `true` when the reader went away (a closed pipe): not worth an error message.
    pub fn is_closed_pipe(&self) -> bool {
        self.0.kind() == io::ErrorKind::BrokenPipe
    }
}

impl fmt::Display for StdoutError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "writing to stdout: {}", self.0)
    }
}

// No `source`: the message already holds the cause, and `{:#}` would repeat it.
impl std::error::Error for StdoutError {}

/// Writes `args` and a newline to stdout (what `println!` writes).
pub fn line(args: fmt::Arguments<'_>) -> Result<(), StdoutError> {
    let mut out = io::stdout().lock();
    out.write_fmt(args)
        .and_then(|()| out.write_all(b"\n"))
        .map_err(StdoutError)
}

/// Writes `args` to stdout (what `print!` writes).
pub fn text(args: fmt::Arguments<'_>) -> Result<(), StdoutError> {
    io::stdout().lock().write_fmt(args).map_err(StdoutError)
}

/// Flushes stdout, so that a failure to write its last bytes is reported too.
pub fn flush() -> Result<(), StdoutError> {
    io::stdout().lock().flush().map_err(StdoutError)
}

/// `println!` that returns `Result<(), StdoutError>`.
macro_rules! outln {
    () => {
        $crate::out::text(format_args!("\n"))
    };
    ($($arg:tt)*) => {
        $crate::out::line(format_args!($($arg)*))
    };
}

/// `print!` that returns `Result<(), StdoutError>`.
macro_rules! out {
    ($($arg:tt)*) => {
        $crate::out::text(format_args!($($arg)*))
    };
}
