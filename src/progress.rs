//! Progress reporting on standard error: a spinner with the current stage, hidden with `-q`
//! or when standard error is not a terminal.

use std::sync::atomic::{AtomicU32, Ordering};
use std::time::Duration;

use indicatif::{ProgressBar, ProgressStyle};

/// A spinner that names the stage of a long job.
pub struct Stages {
    bar: ProgressBar,
    /// The last whole percentage shown (`u32::MAX`: none yet).
    percent: AtomicU32,
}

impl Stages {
    /// A spinner, or a hidden one when `quiet`.
    pub fn new(quiet: bool) -> Self {
        let bar = if quiet {
            ProgressBar::hidden()
        } else {
            ProgressBar::new_spinner()
        };
        if let Ok(style) = ProgressStyle::with_template("{spinner} {msg} [{elapsed}]") {
            bar.set_style(style);
        }
        bar.enable_steady_tick(Duration::from_millis(120));
        Self {
            bar,
            percent: AtomicU32::new(u32::MAX),
        }
    }

    /// Shows the stage now running.
    pub fn stage(&self, msg: impl Into<String>) {
        self.bar.set_message(msg.into());
    }

    /// Shows `stage` with the fraction `f` of it done, as a whole percentage (callable
    /// from any thread; the message changes only when the percentage does).
    pub fn percent(&self, stage: &str, f: f64) {
        let p = (f.clamp(0.0, 1.0) * 100.0).floor() as u32;
        if self.percent.swap(p, Ordering::Relaxed) != p {
            self.bar.set_message(format!("{stage}: {p}%"));
        }
    }

    /// Removes the spinner.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

impl Drop for Stages {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}
