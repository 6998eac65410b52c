//! What a run shows while it works: a progress bar on an interactive terminal, log lines
//! otherwise (a cluster job's output), for the CVT and for the generations.

use gaitmap_common::qd::archive::ArchiveStats;
use gaitmap_common::qd::cvt::CvtProgress;
use indicatif::{FormattedDuration, ProgressBar, ProgressStyle};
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
    total: u64,
    last_line: Instant,
    evaluations_at_last_line: u64,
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
            total,
            last_line: Instant::now(),
            evaluations_at_last_line: done,
        }
    }

    /// Shows the state after a generation.
    pub fn generation(&mut self, evaluations: u64, stats: &ArchiveStats) {
        self.bar.set_position(evaluations);
        self.bar
            .set_message(format!("{} elites, best {:.3}", stats.size, stats.max));
        if self.bar.is_hidden() && self.last_line.elapsed() > LOG_EVERY {
            // A cluster job's log has no bar: each line says the pace since the last one and
            // when the run would end at it.
            let pace = Pace::since(
                evaluations.saturating_sub(self.evaluations_at_last_line),
                self.last_line.elapsed(),
                self.total.saturating_sub(evaluations),
            );
            self.last_line = Instant::now();
            self.evaluations_at_last_line = evaluations;
            tracing::info!(
                evaluations,
                total = self.total,
                per_second = pace.per_second,
                // Quoted: past a day it reads "1d 02:03:04".
                eta = ?pace.eta.map_or("-".to_string(), |eta| FormattedDuration(eta).to_string()),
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

/// Evaluations a second over a stretch of a run (to a tenth), and the time the evaluations
/// left would take at that pace (none while nothing was evaluated).
#[derive(Debug, PartialEq)]
struct Pace {
    per_second: f64,
    eta: Option<Duration>,
}

impl Pace {
    /// The pace of `done` evaluations in `elapsed`, with `left` still to do.
    fn since(done: u64, elapsed: Duration, left: u64) -> Pace {
        let rate = done as f64 / elapsed.as_secs_f64().max(f64::MIN_POSITIVE);
        Pace {
            per_second: (rate * 10.0).round() / 10.0,
            eta: (done > 0).then(|| Duration::from_secs_f64(left as f64 / rate)),
        }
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

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_pace_is_the_stretch_since_the_last_line_and_the_eta_the_rest_at_it() {
        // 264 evaluations in 10 s with 187,200 left: 26.4 a second, 7,090.9 s to go.
        let pace = Pace::since(264, Duration::from_secs(10), 187_200);
        assert_eq!(pace.per_second, 26.4);
        let eta = pace.eta.unwrap();
        assert!(
            (eta.as_secs_f64() - 187_200.0 / 26.4).abs() < 1e-6,
            "{eta:?}"
        );
        assert_eq!(FormattedDuration(eta).to_string(), "01:58:10");
    }

    #[test]
    fn a_stretch_with_no_evaluation_has_no_eta() {
        assert_eq!(
            Pace::since(0, Duration::from_secs(12), 5_000),
            Pace {
                per_second: 0.0,
                eta: None
            }
        );
        // Nothing left: the run ends now.
        assert_eq!(
            Pace::since(100, Duration::from_secs(1), 0).eta,
            Some(Duration::ZERO)
        );
    }
}
