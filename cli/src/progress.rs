//! Progress bars and interruption, shared by the long-running commands.
//!
//! A bar draws on stderr only when stderr is a terminal and the command is not `--quiet` or
//! `--json`. Ctrl-C and SIGTERM (how batch schedulers end a job at its time limit) ask the
//! work of a command that can stop early to stop and keep its best result so far; a second
//! one, or the first for every other command, exits at once with 130, leaving no temporary
//! file behind. A command whose stdout is a pipe that its reader closed (`biped transition |
//! head -3`) stops as soon as the reader goes, not when it next prints ([`watch_stdout`]).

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

/// What a signal asks of the running command: set by [`on_interrupt`].
type StopHook = Box<dyn Fn() -> bool + Send>;

static STOP: std::sync::Mutex<Option<StopHook>> = std::sync::Mutex::new(None);

/// Installs the Ctrl-C / SIGTERM handler of every command, first thing in `main`. A signal
/// calls the command's hook ([`on_interrupt`]) if it set one, which asks the work to stop
/// and returns whether a stop had already been asked for; without a hook, or when it had,
/// the temporary files of the writes under way are removed (the final names keep what they
/// held) and the process exits with 130.
pub fn install() {
    let _ = ctrlc::set_handler(|| {
        let asked_before = match STOP.lock().unwrap_or_else(|e| e.into_inner()).as_ref() {
            Some(request_stop) => request_stop(),
            None => true,
        };
        if asked_before {
            biped_sim::output::remove_temporary_files();
            std::process::exit(130);
        }
    });
}

/// Lets a signal ask the work to stop: each signal calls `request_stop`, which asks the
/// work to stop and returns whether a stop had already been asked for; then the process
/// exits with 130 (see [`install`]).
pub fn on_interrupt<F: Fn() -> bool + Send + 'static>(request_stop: F) {
    *STOP.lock().unwrap_or_else(|e| e.into_inner()) = Some(Box::new(request_stop));
}

/// Watches stdout from a thread of its own: when it is a pipe whose reader went away (or a
/// socket that hung up), the command stops at once — whatever it was computing would only be
/// printed into the closed pipe — with what a write to the closed pipe ends with: quietly,
/// exit 0; the temporary files of the writes under way are removed, and the files not yet
/// written are not written. A stdout that is a file, a terminal or closed (no descriptor) is
/// left to the writes.
#[cfg(unix)]
pub fn watch_stdout() {
    let _ = std::thread::Builder::new()
        .name("stdout-watch".into())
        .spawn(|| loop {
            let mut fd = libc::pollfd {
                fd: libc::STDOUT_FILENO,
                // No events asked for: poll reports only POLLERR, POLLHUP and POLLNVAL.
                events: 0,
                revents: 0,
            };
            // SAFETY: one valid pollfd, for the call's duration.
            let n = unsafe { libc::poll(&mut fd, 1, -1) };
            if n < 0 {
                if std::io::Error::last_os_error().kind() == std::io::ErrorKind::Interrupted {
                    continue;
                }
                return;
            }
            if fd.revents & libc::POLLNVAL != 0 {
                return;
            }
            if fd.revents & (libc::POLLERR | libc::POLLHUP) != 0 {
                biped_sim::output::remove_temporary_files();
                std::process::exit(0);
            }
        });
}

/// Nothing to watch where poll(2) is not.
#[cfg(not(unix))]
pub fn watch_stdout() {}
