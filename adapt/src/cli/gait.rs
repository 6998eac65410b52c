//! `gaitmap-adapt gait`, and how every subcommand is told which gait to use: a named
//! reference gait, a genome on the command line, a genome file, or an elite of a map.

use crate::map_source::MapSource;
use anyhow::{bail, Context, Result};
use clap::Args;
use gaitmap_common::hexapod::controller::GaitController;
use gaitmap_common::hexapod::gaits::ReferenceGait;
use gaitmap_common::hexapod::genome::Genome;
use gaitmap_common::hexapod::robot::RobotModel;
use gaitmap_common::hexapod::robot::LEG_COUNT;
use gaitmap_common::qd::map_file::MapFile;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Which gait to use: a named reference gait, a genome, or an elite of a map.
#[derive(Args)]
pub struct GaitChoice {
    /// A named gait: tripod, wave or quadruped.
    #[arg(value_name = "GAIT")]
    #[arg(conflicts_with_all = ["genome", "genome_file", "map"], required_unless_present_any = ["genome", "genome_file", "map"])]
    name: Option<ReferenceGait>,
    /// A genome: 32 genes in [0, 1], comma-separated or as a JSON array.
    #[arg(long, allow_hyphen_values = true, conflicts_with = "map")]
    genome: Option<String>,
    /// A file holding a genome in either format.
    #[arg(long, conflicts_with_all = ["genome", "map"])]
    genome_file: Option<PathBuf>,
    /// A map file (archive_N.dat of a run directory, or a binary archive): the gait is the
    /// elite of --niche, or with --best its fastest.
    #[arg(long)]
    map: Option<PathBuf>,
    /// The centroid file that numbers a text map's niches (default: the run directory's
    /// centroids_K_6.dat beside the map).
    #[arg(long, requires = "map")]
    centroids: Option<PathBuf>,
    /// The niche whose elite to take, numbered as the map's CVT (and the live map page) number it.
    #[arg(long, requires = "map", conflicts_with = "best")]
    niche: Option<u32>,
    /// Take the map's fastest elite.
    #[arg(long, requires = "map")]
    best: bool,
}

impl GaitChoice {
    /// A label for reports: the gait's name, the map's niche, or "genome".
    pub fn label(&self) -> String {
        match (self.name, &self.map) {
            (Some(g), _) => g.to_string(),
            (None, Some(map)) => match self.niche {
                Some(niche) => format!("niche {niche} of {}", map.display()),
                None => format!("the best elite of {}", map.display()),
            },
            (None, None) => "genome".to_string(),
        }
    }

    /// The genome chosen on the command line.
    pub fn genome(&self) -> Result<Genome> {
        if let Some(gait) = self.name {
            return Ok(gait.genome());
        }
        if let Some(map) = &self.map {
            return self.elite(map);
        }
        let text = match (&self.genome, &self.genome_file) {
            (Some(text), _) => text.clone(),
            (None, Some(path)) => std::fs::read_to_string(path)
                .with_context(|| format!("cannot read the genome file {}", path.display()))?,
            (None, None) => bail!("give a gait name, --genome, --genome-file or --map"),
        };
        Genome::parse(&text).context("the genome is invalid")
    }

    /// The elite of `--niche` (or the fastest, with `--best`) in the map file `path`.
    fn elite(&self, path: &Path) -> Result<Genome> {
        if self.niche.is_none() && !self.best {
            bail!("--map needs --niche N (the elite of niche N) or --best (the fastest)");
        }
        let centroids = match (&self.centroids, self.niche) {
            (Some(c), _) => Some(c.clone()),
            // Numbering by line would take another niche's elite without a word.
            (None, Some(_)) => centroids_beside(path)?,
            (None, None) => None,
        };
        let map = MapSource::File {
            map: path.to_path_buf(),
            centroids,
        }
        .load()?;
        let index = match self.niche {
            Some(niche) => map.candidate_of(niche).with_context(|| {
                format!(
                    "niche {niche} holds no elite in {} ({} of its niches do, from {} to {}); \
                     give one of them or --best",
                    path.display(),
                    map.len(),
                    map.niches.iter().min().copied().unwrap_or_default(),
                    map.niches.iter().max().copied().unwrap_or_default()
                )
            })?,
            None => (0..map.len())
                .max_by(|&a, &b| map.performance[a].total_cmp(&map.performance[b]))
                .expect("a loaded map has an elite"),
        };
        Genome::new(map.genome(index)).context("the elite's genome is invalid")
    }
}

/// The centroid file of the run directory a text map sits in, for its niche numbers; None for
/// a binary archive, which numbers its own niches.
fn centroids_beside(map: &Path) -> Result<Option<PathBuf>> {
    if MapFile::is_binary(map)? {
        return Ok(None);
    }
    let dir = map
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let suffix = format!("_{LEG_COUNT}.dat");
    let mut found: Vec<PathBuf> = std::fs::read_dir(dir)
        .with_context(|| format!("cannot read {}", dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            p.file_name()
                .and_then(|n| n.to_str())
                .is_some_and(|n| n.starts_with("centroids_") && n.ends_with(&suffix))
        })
        .collect();
    match found.len() {
        1 => Ok(found.pop()),
        0 => bail!(
            "{} is a text map and its directory has no centroid file: its niche numbers come \
             from its CVT, so give --centroids FILE (or use --best)",
            map.display()
        ),
        n => bail!(
            "{} has {n} centroid files beside it: give the one of its CVT with --centroids",
            map.display()
        ),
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
