//! Progress on long work, drawn only on a terminal (indicatif): nothing is
//! written when standard error is not a terminal, so pipes, files and
//! tests see only the results.

use std::io::Write;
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

/// Progress of a batch (the study's trials): a bar with ETA on a terminal
/// (indicatif), plain lines otherwise; fed one line per finished item (a
/// line with `FAILED` is printed above the bar).
pub struct LineProgress<'a> {
    bar: Option<indicatif::ProgressBar>,
    plain: &'a mut dyn Write,
    pending: Vec<u8>,
}

impl<'a> LineProgress<'a> {
    /// A bar over `total` trials on a terminal; else the lines go to `plain`.
    pub fn new(total: usize, plain: &'a mut dyn Write) -> Self {
        use std::io::IsTerminal as _;
        let bar = std::io::stderr().is_terminal().then(|| {
            let b = indicatif::ProgressBar::new(total as u64);
            if let Ok(st) = indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:30}] {pos}/{len} trials, ETA {eta} {msg}",
            ) {
                b.set_style(st);
            }
            b
        });
        LineProgress {
            bar,
            plain,
            pending: Vec::new(),
        }
    }
}

impl Write for LineProgress<'_> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        match &self.bar {
            None => self.plain.write(buf),
            Some(b) => {
                self.pending.extend_from_slice(buf);
                while let Some(i) = self.pending.iter().position(|c| *c == b'\n') {
                    let line: Vec<u8> = self.pending.drain(..=i).collect();
                    let text = String::from_utf8_lossy(&line).trim_end().to_string();
                    if text.contains("FAILED") {
                        b.println(&text);
                    }
                    b.set_message(
                        text.split_whitespace()
                            .take(3)
                            .collect::<Vec<_>>()
                            .join(" "),
                    );
                    b.inc(1);
                }
                Ok(buf.len())
            }
        }
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.plain.flush()
    }
}

impl Drop for LineProgress<'_> {
    fn drop(&mut self) {
        if let Some(b) = &self.bar {
            b.finish();
        }
    }
}
