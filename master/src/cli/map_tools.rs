//! The offline tools on maps and their logs: compute a `cvt`, the `quality` and `progress`
//! tables, and a map's `offspring`.

use crate::run::progress::CvtReporter;
use anyhow::{bail, Context, Result};
use clap::Args;
use gaitmap_common::qd::cvt::{reference_file_name, Centroids, CvtParams};
use gaitmap_common::qd::map_file::MapFile;
use gaitmap_common::qd::quality;
use gaitmap_common::qd::variation::Variation;
use gaitmap_common::util::files;
use std::path::PathBuf;
use std::sync::Arc;

/// Flags of `cvt`.
#[derive(Args)]
pub struct CvtArgs {
    /// Centroids to compute (the map's niches, k).
    #[arg(long)]
    niches: usize,
    /// Dimension of the behaviour space.
    #[arg(long, default_value_t = 6)]
    dim: usize,
    /// Uniform samples to compute them from.
    #[arg(long, default_value_t = 1_000_000)]
    samples: usize,
    /// Seed of the samples and of the k-means++ draws (with k and the samples, it fixes the
    /// centroids).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output file (default: centroids_{k}_{dim}.dat).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Threads to compute on (default: all cores); the centroids do not depend on it.
    #[arg(long)]
    threads: Option<usize>,
}

/// Flags of `quality`.
#[derive(Args)]
pub struct QualityArgs {
    /// The centroid file the maps were built on.
    #[arg(long)]
    centroids: PathBuf,
    /// The maps: text maps (numbered by --centroids) or binary archives built on that CVT.
    #[arg(required = true)]
    maps: Vec<PathBuf>,
    /// Write the CSV here instead of standard output.
    #[arg(long, short)]
    output: Option<PathBuf>,
}

/// Flags of `offspring`.
#[derive(Args)]
pub struct OffspringArgs {
    /// The map whose elites are the parents: a binary archive or a text map.
    map: PathBuf,
    /// Children to breed.
    #[arg(long, default_value_t = 1000)]
    count: usize,
    /// Seed of the parents' draws and of the operator.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Descriptor dimension of a text map.
    #[arg(long, default_value_t = 6)]
    dim: usize,
    /// Write the genomes here (one per line, comma-separated) instead of standard output.
    #[arg(long)]
    out: Option<PathBuf>,
}

/// Flags of `progress`.
#[derive(Args)]
pub struct ProgressArgs {
    /// Niches of the map (for the filled share).
    #[arg(long)]
    niches: usize,
    /// The run's log.dat.
    log: PathBuf,
    #[arg(long, short)]
    output: Option<PathBuf>,
}

pub(super) fn cvt(args: &CvtArgs) -> Result<()> {
    if args.niches < 1 || args.samples < args.niches {
        anyhow::bail!(
            "--samples ({}) must be at least --niches ({}), and --niches at least 1",
            args.samples,
            args.niches
        );
    }
    let params = CvtParams {
        k: args.niches,
        dim: args.dim,
        samples: args.samples,
        seed: args.seed,
    };
    let started = std::time::Instant::now();
    let reporter = CvtReporter::new(params.k);
    let centroids = Centroids::compute(params, gaitmap_cli::threads(args.threads), &mut |p| {
        reporter.report(p)
    });
    reporter.finish();
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(reference_file_name(args.niches, args.dim)));
    centroids
        .save(&out)
        .with_context(|| format!("cannot write {}", out.display()))?;
    println!(
        "{} centroids in {} dimensions written to {} ({:.1} s)",
        centroids.len(),
        args.dim,
        out.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(())
}

/// Writes `text` to `output`, or to standard output without one.
fn write_or_print(output: &Option<PathBuf>, text: &str) -> Result<()> {
    files::write_or_print(output.as_deref(), text.as_bytes()).with_context(|| match output {
        Some(path) => format!("cannot write {}", path.display()),
        None => "cannot write to standard output".into(),
    })
}

pub(super) fn quality(args: &QualityArgs) -> Result<()> {
    let centroids = Arc::new(Centroids::load(&args.centroids)?);
    let mut names = Vec::new();
    let mut maps = Vec::new();
    for path in &args.maps {
        let map = MapFile::open(path, Some(centroids.clone()), centroids.dim)?.archive;
        // A text map was numbered by `centroids` itself; only a binary one brings its own CVT.
        let own = map.centroids();
        if !Arc::ptr_eq(own, &centroids)
            && (own.len() != centroids.len()
                || (0..own.len()).any(|i| own.centroid(i) != centroids.centroid(i)))
        {
            bail!(
                "{} was built on another CVT than {} ({} niches)",
                path.display(),
                args.centroids.display(),
                own.len()
            );
        }
        maps.push(quality::niche_performances(&map));
        names.push(path.display().to_string());
    }
    let q = quality::map_quality(&maps)?;
    write_or_print(&args.output, &quality::quality_csv(&names, &q))
}

pub(super) fn progress(args: &ProgressArgs) -> Result<()> {
    let text = std::fs::read_to_string(&args.log)
        .with_context(|| format!("cannot read the log {}", args.log.display()))?;
    let log = quality::parse_log(&text, &args.log.display().to_string())?;
    write_or_print(&args.output, &quality::progress_csv(&log, args.niches))
}

pub(super) fn offspring(args: &OffspringArgs) -> Result<()> {
    let genomes: Vec<Vec<f64>> = MapFile::open(&args.map, None, args.dim)?
        .archive
        .elites()
        .map(|e| e.genome)
        .collect();
    if genomes.is_empty() {
        anyhow::bail!(
            "the map {} holds no elite to breed from",
            args.map.display()
        );
    }
    let parents: Vec<&[f64]> = genomes.iter().map(Vec::as_slice).collect();
    let children = Variation::default().offspring(&parents, args.count, args.seed);
    let mut text = String::new();
    for child in children.chunks(parents[0].len()) {
        let genes: Vec<String> = child.iter().map(f64::to_string).collect();
        text += &genes.join(",");
        text.push('\n');
    }
    write_or_print(&args.out, &text)
}
