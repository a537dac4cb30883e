//! The one progress bar of the program: [`Bar`] draws the library's [`Progress`] reports on
//! stderr with indicatif (hidden with `--quiet` or `--json`).

use std::sync::Mutex;
use std::time::Duration;

use hexcpg_policy::progress::Progress;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// An indicatif bar on stderr, one phase at a time.
pub struct Bar {
    show: bool,
    bar: Mutex<ProgressBar>,
}

impl Bar {
    /// A bar that draws when `show` (else it reports nothing).
    pub fn new(show: bool) -> Bar {
        Bar {
            show,
            bar: Mutex::new(ProgressBar::hidden()),
        }
    }

    fn with(&self, f: impl FnOnce(&ProgressBar)) {
        if let Ok(b) = self.bar.lock() {
            f(&b)
        }
    }
}

impl Progress for Bar {
    fn start(&self, label: &str, total: u64, unit: &str) {
        if !self.show {
            return;
        }
        let pb = ProgressBar::with_draw_target(Some(total), ProgressDrawTarget::stderr());
        pb.set_style(
            ProgressStyle::with_template(&format!(
                "{{prefix}} [{{bar:30}}] {{pos}}/{{len}} {unit} {{msg}} | {{elapsed_precise}} elapsed, ETA {{eta_precise}}"
            ))
            .expect("valid template")
            .progress_chars("=> "),
        );
        pb.set_prefix(label.to_string());
        pb.enable_steady_tick(Duration::from_millis(500));
        if let Ok(mut b) = self.bar.lock() {
            *b = pb;
        }
    }

    fn inc(&self) {
        // The bar itself is shared (indicatif's ProgressBar is an Arc); clone it out of the lock
        // so that worker threads do not wait on each other.
        let pb = self.bar.lock().map(|b| b.clone());
        if let Ok(pb) = pb {
            pb.inc(1);
        }
    }

    fn label(&self, label: &str) {
        self.with(|b| b.set_prefix(label.to_string()));
    }

    fn message(&self, text: &str) {
        self.with(|b| b.set_message(text.to_string()));
    }

    fn finish(&self) {
        self.with(|b| b.finish_and_clear());
    }
}
