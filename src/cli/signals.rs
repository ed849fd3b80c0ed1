//! Interrupts (Ctrl-C, SIGTERM, SIGHUP) and the progress bar of long work.

use super::report::EXIT_INTERRUPTED;
use std::sync::Mutex;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Long work shows a progress bar on a terminal once it has run this long.
const PROGRESS_AFTER: Duration = Duration::from_millis(500);

/// Ctrl-C, SIGTERM or SIGHUP end the program at once with [`EXIT_INTERRUPTED`].
pub(crate) fn exit_on_interrupt() {
    // Without a handler the signal's default action ends the program all the same, only
    // with another status.
    let _ = ctrlc::set_handler(|| std::process::exit(i32::from(EXIT_INTERRUPTED)));
}

/// A flag raised by Ctrl-C, SIGTERM or SIGHUP, so an export can stop cleanly and remove its
/// temporary files.
pub(crate) fn interrupt_flag() -> &'static AtomicBool {
    static FLAG: OnceLock<&'static AtomicBool> = OnceLock::new();
    FLAG.get_or_init(|| {
        let flag: &'static AtomicBool = Box::leak(Box::new(AtomicBool::new(false)));
        // Without a handler the default action (exit at once) applies, which is still safe:
        // temporary files never replace the output.
        // A second signal means "now": exit at once.
        let _ = ctrlc::set_handler(move || {
            if flag.swap(true, Ordering::Relaxed) {
                std::process::exit(i32::from(EXIT_INTERRUPTED));
            }
        });
        flag
    })
}

/// A progress bar on stderr for work that takes more than a moment, only on a terminal.
pub(crate) struct Progress {
    enabled: bool,
    start: Instant,
    bar: Mutex<Option<indicatif::ProgressBar>>,
}

impl Progress {
    pub(crate) fn new(enabled: bool) -> Progress {
        Progress {
            enabled: enabled && std::io::IsTerminal::is_terminal(&std::io::stderr()),
            start: Instant::now(),
            bar: Mutex::new(None),
        }
    }

    pub(crate) fn update(&self, done: u64, total: u64) {
        if !self.enabled || self.start.elapsed() < PROGRESS_AFTER {
            return;
        }
        let mut bar = self.bar.lock().unwrap_or_else(|e| e.into_inner());
        let bar = bar.get_or_insert_with(|| {
            let bar = indicatif::ProgressBar::new(total);
            let style =
                indicatif::ProgressStyle::with_template("{elapsed:>4} [{bar:40}] {percent:>3}%  eta {eta}")
                    .expect("progress template")
                    .progress_chars("=> ");
            bar.set_style(style);
            bar
        });
        bar.set_position(done);
    }

    pub(crate) fn finish(&self) {
        if let Some(bar) = self.bar.lock().unwrap_or_else(|e| e.into_inner()).take() {
            bar.finish_and_clear();
        }
    }
}
