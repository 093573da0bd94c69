//! The engine's progress reported on the terminal: an indicatif bar on
//! stderr when it is a terminal, nothing otherwise.

use std::io::IsTerminal;
use std::sync::Arc;

use crate::engine::{Control, Progress};

/// A progress bar over trials.
#[derive(Debug)]
pub struct Bar(indicatif::ProgressBar);

impl Progress for Bar {
    fn advance(&self, n: u64) {
        self.0.inc(n);
    }
    fn planned(&self, n: u64) {
        self.0.inc_length(n);
    }
}

/// The time left, once there is something to estimate it from: nothing in
/// the first second or the first 1 % (cells are built before the first
/// trial is counted, which would make a 10 s run start at minutes), then
/// the rate so far applied to what is left.
fn eta(state: &indicatif::ProgressState, w: &mut dyn std::fmt::Write) {
    let (pos, len) = (state.pos(), state.len().unwrap_or(0));
    let elapsed = state.elapsed().as_secs_f64();
    if elapsed < 1.0 || len == 0 || pos * 100 < len {
        let _ = write!(w, "…");
        return;
    }
    let left = elapsed * (len.saturating_sub(pos)) as f64 / pos as f64;
    let _ = write!(
        w,
        "{}",
        indicatif::HumanDuration(std::time::Duration::from_secs_f64(left.round()))
    );
}

impl Bar {
    /// A bar for `total` trials on stderr, if stderr is a terminal.
    pub fn new(total: u64) -> Option<Arc<Self>> {
        if !std::io::stderr().is_terminal() {
            return None;
        }
        let pb = indicatif::ProgressBar::new(total);
        pb.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:40} {percent:>3}% {human_pos}/{human_len} trials, {elapsed} so far, about {left} left",
            )
            .map(|s| s.with_key("left", eta))
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        Some(Arc::new(Self(pb)))
    }
}

/// A run's control: a bar for `total` trials (none for 0) and the signal stop flag.
pub fn control(total: u64) -> (Control, Option<Arc<Bar>>) {
    let bar = if total > 0 { Bar::new(total) } else { None };
    let ctl = Control {
        progress: bar.clone().map(|b| b as Arc<dyn Progress>),
        stop: Some(super::signals::stop_flag()),
    };
    (ctl, bar)
}

/// Clears the bar, if there is one.
pub fn finish(bar: Option<Arc<Bar>>) {
    if let Some(b) = bar {
        b.0.finish_and_clear();
    }
}
