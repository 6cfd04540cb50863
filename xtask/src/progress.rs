//! The sweep's progress bar (indicatif) on stderr, with ETA; hidden when stderr is not a terminal.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use sim_runner::sweep::SweepProgress;
use std::io::IsTerminal;

/// A progress bar implementing [`SweepProgress`].
pub struct Bar(ProgressBar);

impl Bar {
    /// A bar on stderr, or a hidden one when stderr is not a terminal (logs, CI, pipes).
    pub fn new() -> Bar {
        let target = if std::io::stderr().is_terminal() {
            ProgressDrawTarget::stderr()
        } else {
            ProgressDrawTarget::hidden()
        };
        let bar = ProgressBar::with_draw_target(Some(0), target);
        bar.set_style(
            ProgressStyle::with_template(
                "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} runs ({per_sec}, ETA {eta})",
            )
            .expect("a valid template"),
        );
        Bar(bar)
    }
}

impl SweepProgress for Bar {
    fn start(&self, total: u64, done: u64) {
        self.0.set_length(total);
        self.0.set_position(done);
        self.0.reset_eta();
    }
    fn advance(&self) {
        self.0.inc(1);
    }
    fn finish(&self) {
        self.0.finish_and_clear();
    }
}
