//! Progress bars and interruption, shared by the long-running commands.
//!
//! A bar draws on stderr only when stderr is a terminal and the command is not `--quiet` or
//! `--json`. Ctrl-C and SIGTERM (how batch schedulers end a job at its time limit) ask the
//! work to stop and keep its best result so far; a second one exits at once with 130.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;

/// A spinner on stderr with `template` (indicatif's syntax), hidden when `hidden` or when
/// stderr is not a terminal.
pub fn bar(hidden: bool, template: &str) -> ProgressBar {
    let target = if hidden || !std::io::stderr().is_terminal() {
        ProgressDrawTarget::hidden()
    } else {
        ProgressDrawTarget::stderr()
    };
    let bar = ProgressBar::with_draw_target(None, target);
    if let Ok(style) = ProgressStyle::with_template(template) {
        bar.set_style(style);
    }
    bar
}

/// Installs the Ctrl-C / SIGTERM handler: each signal calls `request_stop`, which asks the
/// work to stop and returns whether a stop had already been asked for; then the process
/// exits with 130.
pub fn on_interrupt<F: Fn() -> bool + Send + 'static>(request_stop: F) {
    let _ = ctrlc::set_handler(move || {
        if request_stop() {
            std::process::exit(130);
        }
    });
}
