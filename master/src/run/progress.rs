//! What a run shows while it works: a progress bar on an interactive terminal, log lines
//! otherwise (a cluster job's output), for the CVT and for the generations.

use gaitmap_common::qd::archive::ArchiveStats;
use gaitmap_common::qd::cvt::CvtProgress;
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Shows a CVT computation's progress.
pub struct CvtReporter {
    bar: ProgressBar,
}

impl CvtReporter {
    /// A reporter for seeding `k` centres and then iterating.
    pub fn new(k: usize) -> CvtReporter {
        CvtReporter {
            bar: progress_bar(k as u64, "centres seeded"),
        }
    }

    /// Shows one progress event.
    pub fn report(&self, progress: CvtProgress) {
        match progress {
            CvtProgress::Seeding { done, .. } => self.bar.set_position(done as u64),
            CvtProgress::Iteration {
                iteration,
                shift,
                tolerance,
            } if self.bar.is_hidden() => {
                tracing::info!(iteration, shift, tolerance, "CVT Lloyd iteration")
            }
            CvtProgress::Iteration {
                iteration,
                shift,
                tolerance,
            } => self.bar.set_message(format!(
                "Lloyd iteration {iteration}: shift {shift:.2e} (stop at {tolerance:.2e})"
            )),
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// Evaluations done of the run's total, and the archive after each generation.
pub struct GenerationProgress {
    bar: ProgressBar,
    last_line: Instant,
}

/// How often a run without a terminal logs a generation line.
const LOG_EVERY: Duration = Duration::from_secs(10);

impl GenerationProgress {
    /// Progress over `total` evaluations, `done` of them before this session.
    pub fn new(total: u64, done: u64) -> GenerationProgress {
        let bar = progress_bar(total, "evaluations");
        bar.set_position(done);
        GenerationProgress {
            bar,
            last_line: Instant::now(),
        }
    }

    /// Shows the state after a generation.
    pub fn generation(&mut self, evaluations: u64, stats: &ArchiveStats) {
        self.bar.set_position(evaluations);
        self.bar
            .set_message(format!("{} elites, best {:.3}", stats.size, stats.max));
        if self.bar.is_hidden() && self.last_line.elapsed() > LOG_EVERY {
            self.last_line = Instant::now();
            tracing::info!(
                evaluations,
                elites = stats.size,
                max = stats.max,
                mean = stats.mean,
                "generation"
            );
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// A bar on an interactive terminal, hidden otherwise (log lines take over).
fn progress_bar(len: u64, what: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len);
    let template =
        format!("{{elapsed_precise}} [{{bar:30}}] {{pos}}/{{len}} {what} (eta {{eta}}) {{msg}}");
    bar.set_style(
        ProgressStyle::with_template(&template)
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar
}
