//! The command line of gaitmap-master: the clap structs, how their flags override a run's
//! config, and what each subcommand does with the library.

mod access;
mod map_tools;
mod run;
mod serving;

use clap::{Parser, Subcommand};
use std::sync::atomic::AtomicBool;

/// The command line of gaitmap-master.
#[derive(Parser)]
#[command(
    name = "gaitmap-master",
    version,
    about = "Build behaviour-performance maps of hexapod gaits with CVT-MAP-Elites"
)]
pub struct Cli {
    /// Log as JSON lines instead of text.
    #[arg(long, global = true)]
    pub json_logs: bool,
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand)]
pub enum Command {
    /// Build a map (locally on all cores, or with remote workers) and leave a run directory.
    #[command(
        after_help = "Examples:\n  gaitmap-master run                          # the quick preset, into runs/quick-seed1\n  gaitmap-master run --preset paper-20k --seed 3 --out runs/20k-3\n  gaitmap-master run --config my.toml --budget 100000\n  gaitmap-master run --task rastrigin         # instant task, to try the machinery\n  gaitmap-master run --listen 127.0.0.1:50051 # wait for gaitmap-worker processes\n\nThe run directory holds config.toml (the settings as used), centroids_K_DIM.dat, log.dat\n(one line per generation: n_evals archive_size max mean median p5 p95), archive_N.dat dumps\n(one line per elite: performance, centroid, descriptor, genome), checkpoint-*.bin and\nsummary.json. SIGTERM or Ctrl-C writes a checkpoint and exits 0; `resume` continues."
    )]
    Run(run::RunArgs),
    /// Continue an interrupted run from its newest good checkpoint, or extend a finished one.
    #[command(
        mut_arg("preset", |a| a.help("The preset the run started from (optional: its config.toml decides)")),
        mut_arg("budget", |a| a.help("Evaluation budget: above the run's, the run is extended to it")),
        after_help = "Examples:\n  gaitmap-master resume runs/quick-seed1\n  gaitmap-master resume runs/20k-3 --listen 0.0.0.0:50051\n  gaitmap-master resume runs/20k-3 --preset paper-20k --seed 3   # the flags it started with\n  gaitmap-master resume runs/quick-seed1 --budget 50000          # extend the map to 50,000\n\nThe config, the centroid file and the simulator build must be those the run started with;\nthe resumed run ends with the same archive, byte for byte, as an uninterrupted one. A run\nkilled before its first checkpoint starts again from its config.toml (and ends as it would\nhave). Settings flags (--preset, --seed, ...) may be repeated but not changed, so a job\nscript or an experiment can pass the same flags to run and resume; --budget may grow, which\nextends the run (recorded in changes.tsv) to the map a run started with that budget builds."
    )]
    Resume(run::ResumeArgs),
    /// Ask a running master how its run is going (evaluations, elites, best), as JSON.
    #[command(
        after_help = "Example:\n  gaitmap-master status http://127.0.0.1:50051\n\nThe token, if the master has one, comes from GAITMAP_TOKEN or --token-file."
    )]
    Status(serving::StatusArgs),
    /// Serve a finished map through the archive service (for remote adaptation clients).
    #[command(
        after_help = "Examples:\n  gaitmap-master serve runs/20k-1/archive_40001430.dat --centroids runs/20k-1/centroids_20000_6.dat\n  gaitmap-master serve map.bin --listen 0.0.0.0:50051     # needs GAITMAP_TOKEN or --insecure"
    )]
    Serve(serving::ServeArgs),
    /// Walk an outside optimizer's genomes (gaitmap.Cluster in Python) on remote workers.
    #[command(
        after_help = "Examples:\n  gaitmap-master backend --listen 127.0.0.1:50051\n  gaitmap-master backend --listen 0.0.0.0:50051   # needs GAITMAP_TOKEN or --insecure\n\nWorkers join with `gaitmap-worker --master http://HOST:50051`; a batch sent over the Batches\nservice is cut into chunks of 10 and leased to them as a map's generations are, and comes back\nwhole and in order, also when a worker dies mid-batch. No map is built."
    )]
    Backend(serving::BackendArgs),
    /// Compute CVT centroids and write them in the reference format.
    #[command(
        after_help = "Example:\n  gaitmap-master cvt --niches 20000 --samples 1000000 --out centroids_20000_6.dat"
    )]
    Cvt(map_tools::CvtArgs),
    /// Quality metrics of maps of one size (global performance, reliability, precision, coverage) as CSV.
    #[command(
        after_help = "Example:\n  gaitmap-master quality --centroids runs/20k-1/centroids_20000_6.dat runs/20k-*/archive_40001430.dat"
    )]
    Quality(map_tools::QualityArgs),
    /// Children of a map's elites, bred with the paper's operator (SBX, eta 10), one genome a line.
    #[command(
        after_help = "Example:\n  gaitmap-master offspring runs/20k-2/archive_499510.dat --count 1000 --seed 1 --out offspring.csv\n\nEach child's two parents are drawn uniformly from the map's elites, as a run's generation\nafter the random phase draws them; `gaitmap-adapt batch` evaluates the file."
    )]
    Offspring(map_tools::OffspringArgs),
    /// A map's progress over evaluations (max and mean speed, filled share) from its log.dat, as CSV.
    #[command(
        after_help = "Example:\n  gaitmap-master progress --niches 20000 runs/20k-1/log.dat"
    )]
    Progress(map_tools::ProgressArgs),
}

impl Command {
    /// Runs the subcommand; `stop` is raised by SIGTERM or SIGINT (a run then writes a
    /// checkpoint and exits 0, `serve` stops).
    pub fn execute(&self, stop: &AtomicBool) -> anyhow::Result<()> {
        match self {
            Command::Run(args) => run::run(args, stop),
            Command::Resume(args) => run::resume(args, stop),
            Command::Status(args) => serving::status(args),
            Command::Serve(args) => serving::serve(args, stop),
            Command::Backend(args) => serving::backend(args, stop),
            Command::Cvt(args) => map_tools::cvt(args),
            Command::Quality(args) => map_tools::quality(args),
            Command::Progress(args) => map_tools::progress(args),
            Command::Offspring(args) => map_tools::offspring(args),
        }
    }
}
