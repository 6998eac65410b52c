//! gaitmap-adapt: the operator's and researcher's client. It runs M-BOA adaptation sessions
//! against a map (simulated, or with a person measuring the real robot), and prints and
//! evaluates single gaits in simulation, intact or damaged.

mod eval;
mod manual;
mod map_source;
mod session;
mod session_log;

use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand};
use gaitmap_common::controller::GaitController;
use gaitmap_common::gaits::ReferenceGait;
use gaitmap_common::genome::Genome;
use gaitmap_common::robot::RobotModel;
use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    name = "gaitmap-adapt",
    version,
    about = "Gaits, evaluations and damage adaptation for the gaitmap hexapod"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print a gait's controller table as CSV: per leg and sample, the foot point and joint targets.
    #[command(
        after_help = "Examples:\n  gaitmap-adapt gait tripod\n  gaitmap-adapt gait --genome 0.7,0.6,0.5,...   (32 genes)\n  gaitmap-adapt gait --genome-file elite.json --output elite.csv\n\nAn infeasible genome prints the leg, sample and cause, and exits with status 3."
    )]
    Gait(GaitArgs),
    /// Evaluate a gait in the simulator and print the result as JSON (or a table per scenario).
    #[command(
        after_help = "Examples:\n  gaitmap-adapt eval tripod\n  gaitmap-adapt eval tripod --failed-legs 1,4\n  gaitmap-adapt eval tripod --scenario S1\n  gaitmap-adapt eval --genome-file elite.json --trace run.csv\n\nWithout failed legs the map-building evaluation runs (it stops at any self-collision or\nbody-ground contact); with failed legs or a scenario the damaged-robot evaluation runs."
    )]
    Eval(eval::EvalArgs),
    /// Adapt to damage with M-BOA: find a gait in the map that works with failed legs.
    #[command(
        after_help = "Examples:\n  gaitmap-adapt run --map runs/quick-seed1/archive_25000.dat --failed-legs 1\n  gaitmap-adapt run --map archive.dat --scenario S3\n  gaitmap-adapt run --master http://host:50051 --failed-legs 1,4 --json\n  gaitmap-adapt run --map archive.dat --failed-legs 2 --evaluator manual\n  gaitmap-adapt run --resume session-1765700000.jsonl --map archive.dat\n\nWith --evaluator manual every trial shows the gait to run and asks for the distance walked;\nevery trial goes to a JSON-lines log as it completes, and --resume continues a session."
    )]
    Run(session::RunArgs),
}

/// Which gait to use: a named reference gait or a genome.
#[derive(Args)]
pub struct GaitChoice {
    /// A named gait: tripod, wave or quadruped.
    #[arg(value_name = "GAIT")]
    #[arg(conflicts_with_all = ["genome", "genome_file"], required_unless_present_any = ["genome", "genome_file"])]
    name: Option<ReferenceGait>,
    /// A genome: 32 genes in [0, 1], comma-separated or as a JSON array.
    #[arg(long, allow_hyphen_values = true)]
    genome: Option<String>,
    /// A file holding a genome in either format.
    #[arg(long, conflicts_with = "genome")]
    genome_file: Option<PathBuf>,
}

impl GaitChoice {
    /// A label for reports: the gait's name, or "genome".
    pub fn label(&self) -> String {
        self.name
            .map_or_else(|| "genome".to_string(), |g| g.to_string())
    }

    /// The genome chosen on the command line.
    pub fn genome(&self) -> Result<Genome> {
        if let Some(gait) = self.name {
            return Ok(gait.genome());
        }
        let text = match (&self.genome, &self.genome_file) {
            (Some(text), _) => text.clone(),
            (None, Some(path)) => std::fs::read_to_string(path)
                .with_context(|| format!("cannot read the genome file {}", path.display()))?,
            (None, None) => bail!("give a gait name, --genome or --genome-file"),
        };
        Genome::parse(&text).context("the genome is invalid")
    }
}

#[derive(Args)]
struct GaitArgs {
    #[command(flatten)]
    gait: GaitChoice,
    /// Write the CSV here instead of standard output.
    #[arg(long, short)]
    output: Option<PathBuf>,
}

/// A failure that is not the user's input being malformed: the genome is valid but cannot walk.
#[derive(Debug, thiserror::Error)]
#[error("infeasible gait: {0}")]
pub struct InfeasibleGait(pub gaitmap_common::controller::Infeasible);

fn gait(args: &GaitArgs) -> Result<()> {
    let model = RobotModel::embedded()?;
    let table = GaitController::new(&model)
        .build(&args.gait.genome()?)
        .map_err(InfeasibleGait)?;
    match &args.output {
        Some(path) => {
            let mut file = gaitmap_common::files::AtomicFile::create(path)?;
            table.write_csv(BufWriter::new(&mut file))?;
            file.commit()?;
        }
        None => {
            let stdout = std::io::stdout().lock();
            let mut out = BufWriter::new(stdout);
            table.write_csv(&mut out)?;
            out.flush()?;
        }
    }
    Ok(())
}

/// A reader that stopped early (`| head`) is not an error.
fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.downcast_ref::<std::io::Error>()
        .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match &cli.command {
        Command::Gait(args) => gait(args),
        Command::Eval(args) => eval::run(args),
        Command::Run(args) => session::run(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) if is_broken_pipe(&err) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            if err.is::<InfeasibleGait>() {
                ExitCode::from(3)
            } else {
                ExitCode::FAILURE
            }
        }
    }
}
