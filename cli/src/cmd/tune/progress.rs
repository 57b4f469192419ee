//! The progress bar of a tune, fed by the search monitor, and its Ctrl-C handling.

use super::*;

/// A progress bar on stderr fed by the monitor, and the Ctrl-C handler.
pub(super) struct Progress {
    bar: ProgressBar,
    done: Arc<AtomicBool>,
    thread: Option<std::thread::JoinHandle<()>>,
}

impl Progress {
    pub(super) fn start(monitor: &Arc<Monitor>, hidden: bool, label: &str) -> Progress {
        let bar = crate::progress::bar(
            hidden,
            "{spinner} {prefix} [{elapsed_precise}] {pos} walks, {msg}",
        );
        bar.set_prefix(label.to_string());
        bar.set_message("starting");
        let done = Arc::new(AtomicBool::new(false));
        let (m, b, d) = (monitor.clone(), bar.clone(), done.clone());
        let thread = std::thread::spawn(move || {
            while !d.load(Ordering::Relaxed) {
                b.set_position(m.evaluations());
                let best = m.best();
                if best.is_finite() {
                    b.set_message(format!("best F {best:.6}"));
                }
                if m.stopped() {
                    b.set_message(format!("interrupted: finishing with the best F {best:.6}"));
                }
                std::thread::sleep(Duration::from_millis(100));
            }
        });
        // Ctrl-C / SIGTERM: stop the optimisers (they return their best so far).
        let m = monitor.clone();
        crate::progress::on_interrupt(move || {
            let already = m.stopped();
            m.request_stop();
            already
        });
        Progress {
            bar,
            done,
            thread: Some(thread),
        }
    }

    pub(super) fn set_label(&self, label: String) {
        self.bar.set_prefix(label);
    }

    pub(super) fn println(&self, line: String) -> Result<(), crate::out::StdoutError> {
        if self.bar.is_hidden() {
            outln!("{line}")
        } else {
            self.bar.suspend(|| outln!("{line}"))
        }
    }

    pub(super) fn finish(mut self) {
        self.done.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
        self.bar.finish_and_clear();
    }
}
