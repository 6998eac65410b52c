//! `gaitmap-adapt gait`, and how every subcommand is told which gait to use: a named
//! reference gait, a genome on the command line, or a genome file.

use anyhow::{bail, Context, Result};
use clap::Args;
use gaitmap_common::hexapod::controller::GaitController;
use gaitmap_common::hexapod::gaits::ReferenceGait;
use gaitmap_common::hexapod::genome::Genome;
use gaitmap_common::hexapod::robot::RobotModel;
use std::io::{BufWriter, Write};
use std::path::PathBuf;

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

/// Flags of `gaitmap-adapt gait`.
#[derive(Args)]
pub struct GaitArgs {
    #[command(flatten)]
    gait: GaitChoice,
    /// Write the CSV here instead of standard output.
    #[arg(long, short)]
    output: Option<PathBuf>,
}

/// A failure that is not the user's input being malformed: the genome is valid but cannot walk.
#[derive(Debug, thiserror::Error)]
#[error("infeasible gait: {0}")]
pub struct InfeasibleGait(pub gaitmap_common::hexapod::controller::Infeasible);

/// Prints (or writes) the gait's controller table.
pub fn run(args: &GaitArgs) -> Result<()> {
    let model = RobotModel::embedded()?;
    let table = GaitController::new(&model)
        .build(&args.gait.genome()?)
        .map_err(InfeasibleGait)?;
    match &args.output {
        Some(path) => {
            let mut file = gaitmap_common::util::files::AtomicFile::create(path)?;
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
