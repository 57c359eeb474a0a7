//! A progress bar for long runs: an [`Observer`] like any other.
//!
//! May import: `planner`, `plan` (the README's code map; `tests/structure.rs` checks it).

use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::planner::Observer;
use crate::planner::observer::{CONTINUE, Flow};
use crate::planner::observer::{IterationDone, TreeStarted};

/// Shows a spinner with the tree and its size once a run has taken a second.
#[derive(Debug)]
pub struct Progress {
    bar: Option<ProgressBar>,
    quiet: bool,
    started: Instant,
    phase: String,
}

impl Progress {
    /// A progress display on standard error; `quiet` shows nothing.
    pub fn new(quiet: bool) -> Progress {
        Progress {
            bar: None,
            quiet,
            started: Instant::now(),
            phase: String::new(),
        }
    }

    /// Clears the bar.
    pub fn finish(&mut self) {
        if let Some(bar) = self.bar.take() {
            bar.finish_and_clear();
        }
    }
}

impl Observer for Progress {
    fn tree_started(&mut self, ev: &TreeStarted<'_>) -> Flow {
        self.phase = ev.phase.to_string();
        CONTINUE
    }

    fn iteration_done(&mut self, ev: &IterationDone) -> Flow {
        if self.quiet || !ev.iteration.is_multiple_of(64) {
            return CONTINUE;
        }
        if self.bar.is_none() && self.started.elapsed() > Duration::from_secs(1) {
            let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
            bar.set_style(
                ProgressStyle::with_template("{spinner} {elapsed} {msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_spinner()),
            );
            self.bar = Some(bar);
        }
        if let Some(bar) = &self.bar {
            bar.set_message(format!(
                "{} tree: iteration {}, {} nodes{}",
                self.phase,
                ev.iteration,
                ev.tree_size,
                ev.best_cost
                    .map(|c| format!(", best {c:.4}"))
                    .unwrap_or_default()
            ));
            bar.tick();
        }
        CONTINUE
    }
}
