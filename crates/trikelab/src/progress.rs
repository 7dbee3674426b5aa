//! Progress on long work, drawn only on a terminal (indicatif): nothing is
//! written when standard error is not a terminal, so pipes, files and
//! tests see only the results.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

/// A bar that appears once the work has run for [`DelayedBar::DELAY`], so
/// that short runs print nothing; absent when stderr is not a terminal.
pub struct DelayedBar {
    bar: Option<indicatif::ProgressBar>,
    shown: AtomicBool,
}

impl DelayedBar {
    /// How long the work runs before the bar is drawn.
    pub const DELAY: Duration = Duration::from_secs(2);

    /// A hidden bar with an indicatif template (`{pos}`, `{len}`, `{eta}`,
    /// `{msg}`, …).
    pub fn new(template: &str) -> Self {
        use std::io::IsTerminal as _;
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::hidden();
            if let Ok(st) = indicatif::ProgressStyle::with_template(template) {
                b.set_style(st);
            }
            b
        });
        DelayedBar {
            bar,
            shown: AtomicBool::new(false),
        }
    }

    /// `done` of `total`, with a message built only when there is a bar.
    pub fn update(&self, done: usize, total: usize, message: impl FnOnce() -> String) {
        let Some(b) = &self.bar else {
            return;
        };
        b.set_length(total as u64);
        b.set_position(done as u64);
        b.set_message(message());
        if b.elapsed() >= Self::DELAY && !self.shown.swap(true, Ordering::Relaxed) {
            b.set_draw_target(indicatif::ProgressDrawTarget::stderr());
        }
    }

    /// Clears the bar.
    pub fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}
