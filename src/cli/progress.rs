//! The engine's progress reported on the terminal: an indicatif bar on
//! stderr when it is a terminal, nothing otherwise; and for a command of
//! several stages (`reproduce`) one bar over all of them, or a line per
//! stage when stderr is not a terminal (a log, a batch job).

use std::io::IsTerminal;
use std::sync::Arc;

use crate::engine::{Control, Progress};

/// A progress bar over trials (and, for a search, what it is doing).
#[derive(Debug)]
pub struct Bar(indicatif::ProgressBar, bool);

impl Progress for Bar {
    fn advance(&self, n: u64) {
        self.0.inc(n);
    }
    fn planned(&self, n: u64) {
        self.0.inc_length(n);
    }
    fn doing(&self, what: &str) {
        if self.1 {
            self.0.set_message(what.to_string());
        }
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
        Some(Arc::new(Self(pb, false)))
    }

    /// A bar for a search followed by `total` trials of Monte Carlo (at
    /// least one, so that the search shows): what the search is doing,
    /// then the trials.
    pub fn searching(total: u64) -> Option<Arc<Self>> {
        if !std::io::stderr().is_terminal() {
            return None;
        }
        let pb = indicatif::ProgressBar::new(total.max(1));
        pb.set_style(
            indicatif::ProgressStyle::with_template(
                "{bar:30} {percent:>3}% of {human_len} trials, {elapsed} so far: {msg}",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        pb.enable_steady_tick(std::time::Duration::from_millis(200));
        Some(Arc::new(Self(pb, true)))
    }
}

/// A search's control: a [`Bar::searching`] and the signal stop flag.
pub fn searching(total: u64) -> (Control, Option<Arc<Bar>>) {
    let bar = Bar::searching(total);
    let ctl = Control {
        progress: bar.clone().map(|b| b as Arc<dyn Progress>),
        stop: Some(super::signals::stop_flag()),
    };
    (ctl, bar)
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

/// The stages of one command: one bar over every stage's trials (each
/// stage adds its own as it starts), its message the stage; or, when
/// stderr is not a terminal, a line on stderr as each stage ends.
pub struct Stages {
    command: &'static str,
    bar: Option<Arc<Bar>>,
    ctl: Control,
    count: usize,
    done: usize,
    t0: std::time::Instant,
    stage_t0: std::time::Instant,
    name: String,
}

impl Stages {
    /// `count` stages of `command`, the bar starting from `planned` trials.
    pub fn new(command: &'static str, count: usize, planned: u64) -> Self {
        let bar = Bar::new(planned.max(1));
        if let Some(b) = &bar {
            b.0.set_style(
                indicatif::ProgressStyle::with_template(
                    "{msg} {bar:30} {percent:>3}% of {human_len} trials, {elapsed} so far",
                )
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
            );
        }
        let ctl = Control {
            progress: bar.clone().map(|b| b as Arc<dyn Progress>),
            stop: Some(super::signals::stop_flag()),
        };
        let now = std::time::Instant::now();
        Self {
            command,
            bar,
            ctl,
            count,
            done: 0,
            t0: now,
            stage_t0: now,
            name: String::new(),
        }
    }

    /// The control every stage runs under.
    pub fn control(&self) -> &Control {
        &self.ctl
    }

    /// Starts the next stage, `name`, which adds `trials` to the bar.
    pub fn start(&mut self, name: &str, trials: u64) {
        self.name = name.to_string();
        self.stage_t0 = std::time::Instant::now();
        if let Some(b) = &self.bar {
            if self.done > 0 {
                b.0.inc_length(trials);
            }
            b.0.set_message(format!("{}/{} {name}", self.done + 1, self.count));
        }
    }

    /// Ends the stage begun last: a line on stderr without a bar.
    pub fn end(&mut self) {
        self.done += 1;
        if self.bar.is_none() {
            eprintln!(
                "{}: stage {}/{} {} done in {:.2} s ({:.2} s so far)",
                self.command,
                self.done,
                self.count,
                self.name,
                self.stage_t0.elapsed().as_secs_f64(),
                self.t0.elapsed().as_secs_f64()
            );
        }
    }

    /// Clears the bar.
    pub fn finish(self) {
        finish(self.bar);
    }
}

/// Clears the bar, if there is one.
pub fn finish(bar: Option<Arc<Bar>>) {
    if let Some(b) = bar {
        b.0.finish_and_clear();
    }
}
