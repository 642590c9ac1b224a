//! The one progress display of the tool: an indicatif bar on stderr (only when it is a
//! terminal), driven by the library's [`Observer`] events.

use std::io::IsTerminal;

use codesign::progress::{Observer, Unit};
use indicatif::{ProgressBar, ProgressStyle};

/// A progress bar, or nothing (quiet, JSON output, or stderr not a terminal).
pub struct Progress(Option<ProgressBar>);

impl Progress {
    /// A bar when `wanted` and stderr is a terminal.
    pub fn new(wanted: bool) -> Self {
        Progress((wanted && std::io::stderr().is_terminal()).then(ProgressBar::hidden))
    }
}

impl Observer for Progress {
    fn start(&self, unit: Unit, total: usize, done: usize) {
        let Some(b) = &self.0 else { return };
        b.set_draw_target(indicatif::ProgressDrawTarget::stderr());
        b.set_style(
            ProgressStyle::with_template(&format!(
                "{{spinner}} {} {{pos}}/{{len}} [{{elapsed_precise}}] {{wide_bar}} eta {{eta}}",
                unit.name()
            ))
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
        );
        b.set_length(total as u64);
        b.set_position(done as u64);
        b.reset_eta();
        b.enable_steady_tick(std::time::Duration::from_millis(100));
    }

    fn advance(&self, done: usize) {
        if let Some(b) = &self.0 {
            b.set_position(done as u64);
        }
    }

    fn finish(&self) {
        if let Some(b) = &self.0 {
            b.finish_and_clear();
        }
    }
}

impl Drop for Progress {
    fn drop(&mut self) {
        self.finish();
    }
}
