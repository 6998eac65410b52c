//! `gaitmap-adapt batch`: a file of genomes evaluated on all cores, one JSON line per genome in
//! the file's order, saying how each evaluation ended (completed, collided, infeasible), at which
//! step and between which parts, and what it measured. The side of gaitmap that fidelity tools
//! and outside optimizers read.

use anyhow::{Context, Result};
use clap::Args;
use gaitmap_common::hexapod::damage::FailedLegs;
use gaitmap_common::hexapod::genome::Genome;
use gaitmap_common::sim::{Evaluation, Mode, SimSettings, Simulator, Termination};
use gaitmap_common::util::files::write_or_print;
use gaitmap_common::util::parallel::map_on_cores;
use std::path::PathBuf;

/// Flags of `gaitmap-adapt batch`.
#[derive(Args)]
pub struct BatchArgs {
    /// The genomes: one a line, 32 genes comma-separated or as a JSON array; blank lines and
    /// lines starting with `#` are skipped.
    genomes: PathBuf,
    /// Failed legs, e.g. `1,4`: the damaged-robot evaluation (without: map building).
    #[arg(long)]
    failed_legs: Option<FailedLegs>,
    /// Evaluation length in seconds.
    #[arg(long, default_value_t = 5.0, value_parser = gaitmap_cli::positive_seconds)]
    duration: f64,
    /// Threads to evaluate on (default: all cores); the results do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
    /// Write the JSON lines here instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Evaluates every genome of the file and writes one JSON line each.
pub fn run(args: &BatchArgs) -> Result<()> {
    let text = std::fs::read_to_string(&args.genomes)
        .with_context(|| format!("cannot read the genomes {}", args.genomes.display()))?;
    let mut genomes = Vec::new();
    for (number, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let genome = Genome::parse(line).with_context(|| {
            format!(
                "{} line {}: not a genome",
                args.genomes.display(),
                number + 1
            )
        })?;
        genomes.push((number + 1, genome));
    }
    let sim = Simulator::new(SimSettings {
        duration: args.duration,
        ..SimSettings::default()
    })?;
    let mode = Mode::with_failed(args.failed_legs.unwrap_or_default());
    let threads = gaitmap_cli::threads(args.threads);
    let results = map_on_cores(&genomes, threads, |(_, genome)| sim.evaluate(genome, mode));
    let mut out = String::new();
    for ((line, _), evaluation) in genomes.iter().zip(&results) {
        out += &outcome_json(*line, evaluation, args.duration).to_string();
        out.push('\n');
    }
    write_or_print(args.out.as_deref(), out.as_bytes()).with_context(|| match &args.out {
        Some(path) => format!("cannot write {}", path.display()),
        None => "cannot write to standard output".into(),
    })
}

/// One genome's line: `outcome` is the class a fidelity comparison counts (completed,
/// collided, infeasible or non-finite), `step` the physics step (from 0) after which the run
/// stopped, `parts` what touched.
fn outcome_json(line: usize, e: &Evaluation, duration: f64) -> serde_json::Value {
    let (outcome, step) = e.termination.outcome();
    let parts = match &e.termination {
        Termination::RobotCollision { first, second, .. } => {
            vec![first.describe(), second.describe()]
        }
        Termination::BodyGround { part, .. } => vec![part.describe(), "the ground".into()],
        _ => vec![],
    };
    serde_json::json!({
        "line": line,
        "outcome": outcome,
        "step": step,
        "parts": parts,
        "termination": e.termination.to_string(),
        "speed_m_per_s": e.performance / duration,
        "descriptor": e.descriptor,
    })
}
