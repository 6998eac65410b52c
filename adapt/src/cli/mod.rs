//! The command line of gaitmap-adapt: one module per subcommand, each turning its flags into
//! calls of the library (`gait`, `eval` and `batch` print what the simulator says; `run` starts
//! an adaptation session).

pub mod batch;
pub mod eval;
pub mod gait;
pub mod run;

use anyhow::Result;
use clap::{Parser, Subcommand};

/// The command line of gaitmap-adapt.
#[derive(Parser)]
#[command(
    name = "gaitmap-adapt",
    version,
    about = "Gaits, evaluations and damage adaptation for the gaitmap hexapod"
)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand)]
pub enum Command {
    /// Print a gait's controller table as CSV: per leg and sample, the foot point and joint targets.
    #[command(
        after_help = "Examples:\n  gaitmap-adapt gait tripod\n  gaitmap-adapt gait --genome 0.7,0.6,0.5,...   (32 genes)\n  gaitmap-adapt gait --genome-file elite.json --output elite.csv\n\nAn infeasible genome prints the leg, sample and cause, and exits with status 3."
    )]
    Gait(gait::GaitArgs),
    /// Evaluate a gait in the simulator and print the result as JSON (or a table per scenario).
    #[command(
        after_help = "Examples:\n  gaitmap-adapt eval tripod\n  gaitmap-adapt eval tripod --failed-legs 1,4\n  gaitmap-adapt eval tripod --scenario S1\n  gaitmap-adapt eval --genome-file elite.json --trace run.csv\n\nWithout failed legs the map-building evaluation runs (it stops at any self-collision or\nbody-ground contact); with failed legs or a scenario the damaged-robot evaluation runs."
    )]
    Eval(eval::EvalArgs),
    /// Evaluate a file of genomes on all cores: one JSON line per genome, in the file's order.
    #[command(
        after_help = "Examples:\n  gaitmap-adapt batch offspring.csv > outcomes.jsonl\n  gaitmap-adapt batch elites.csv --failed-legs 1,4 --out damaged.jsonl\n\nEach line says how the evaluation ended (outcome: completed, collided, infeasible or\nnon-finite), after which physics step and between which parts, and its speed and duty factors."
    )]
    Batch(batch::BatchArgs),
    /// Adapt to damage with M-BOA: find a gait in the map that works with failed legs.
    #[command(
        after_help = "Examples:\n  gaitmap-adapt run --map runs/quick-seed1/archive_10000.dat --failed-legs 1\n  gaitmap-adapt run --map archive.dat --scenario S3\n  gaitmap-adapt run --master http://host:50051 --failed-legs 1,4 --json\n  gaitmap-adapt run --map archive.dat --failed-legs 2 --evaluator manual\n  gaitmap-adapt run --resume session-1765700000.jsonl --map archive.dat\n\nWith --evaluator manual every trial shows the gait to run and asks for the distance walked;\nevery trial goes to a JSON-lines log as it completes, and --resume continues a session."
    )]
    Run(run::RunArgs),
}

impl Command {
    /// Runs the subcommand.
    pub fn execute(&self) -> Result<()> {
        match self {
            Command::Gait(args) => gait::run(args),
            Command::Eval(args) => eval::run(args),
            Command::Batch(args) => batch::run(args),
            Command::Run(args) => run::run(args),
        }
    }
}
