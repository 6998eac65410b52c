//! The command line of gaitmap-experiments: the clap structs and what each subcommand does
//! with the library.

use crate::layout::{preset_name, preset_suffix, ExperimentDir, FinishedMap, PRESETS};
use crate::maps::{self, Launcher, MapPlan, MapStep};
use crate::{adaptation, plots, stats};
use anyhow::{bail, Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use gaitmap_common::hexapod::damage::FailedLegs;
use gaitmap_common::hexapod::gaits::ReferenceGait;
use gaitmap_common::hexapod::genome::Genome;
use gaitmap_common::mboa::Preset;
use std::path::{Path, PathBuf};

/// The command line of gaitmap-experiments.
#[derive(Parser)]
#[command(
    name = "gaitmap-experiments",
    version,
    about = "The paper's experiments: map sizes, adaptation to 21 damage combinations, statistics, figures"
)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand)]
pub enum Command {
    /// Build R maps per size (seeds 1..R), here or as cluster jobs, then their quality table.
    #[command(
        after_help = "Examples:\n  gaitmap-experiments maps exp --sizes 20000,40000 --repeats 20 -- --preset paper-20k\n  gaitmap-experiments maps small --sizes 100,200 --repeats 2 -- --budget 8000\n  gaitmap-experiments maps exp --sizes 20000,40000 --repeats 20 --launcher slurm -- --preset paper-20k\n\nFlags after -- go to every `gaitmap-master run`, and to `resume` (which refuses any that\nwould change a run). Finished maps are skipped and interrupted ones resumed, so the same\ncommand continues an experiment."
    )]
    Maps(MapsArgs),
    /// The quality metrics of every finished map, per size, to DIR/quality.csv.
    Quality(DirArgs),
    /// M-BOA on every finished map for S0 and each of the 21 damage combinations, and the tripod; resumable.
    #[command(
        after_help = "Examples:\n  gaitmap-experiments adapt exp\n  gaitmap-experiments adapt exp --preset cully2015\n\nWrites DIR/adaptation/records.jsonl (DIR/adaptation-cully2015/ with --preset cully2015; one\nrecord per case, appended as each finishes),\ncases.csv, performance_tripod.dat (clipped at 0 as in the paper), and per size trials_{size}.dat\nand performance_{size}.dat (a row per combination, a column per map). Run it again after an\ninterruption: finished cases are skipped."
    )]
    Adapt(AdaptArgs),
    /// Welch's t-tests: adapted vs tripod per size, and between sizes per scenario; DIR/stats.csv and stats.md (stats-cully2015.* for that preset's records).
    Stats(DirArgs),
    /// Every figure of the experiment (PNG and SVG) in DIR/figures, the adaptation figures per preset adapted with.
    Figures(DirArgs),
    /// A gait's gait diagram and body path (PNG and SVG).
    #[command(
        after_help = "Examples:\n  gaitmap-experiments gait tripod --out figures/tripod\n  gaitmap-experiments gait tripod --failed-legs 1 --out figures/tripod_leg1\n  gaitmap-experiments gait --genome 0.7,0.6,...   (32 genes)\n  gaitmap-experiments gait --map exp/maps/200-seed2 --niche 135 --failed-legs 1,4 --out figures/adapted\n\nWith --map, the elite of niche --niche in that finished map is drawn: the best_niche of an\nadaptation case (cases.csv) is the gait M-BOA found for it."
    )]
    Gait(GaitArgs),
}

/// Flags of a subcommand.
#[derive(Args)]
pub struct DirArgs {
    /// The experiment directory.
    dir: PathBuf,
}

/// The M-BOA presets by name.
#[derive(Clone, Copy, ValueEnum)]
enum PresetArg {
    Mailer2021,
    Cully2015,
}

impl PresetArg {
    fn preset(self) -> Preset {
        match self {
            PresetArg::Mailer2021 => Preset::Mailer2021,
            PresetArg::Cully2015 => Preset::Cully2015,
        }
    }
}

#[derive(Clone, Copy, ValueEnum)]
enum LauncherArg {
    Local,
    Slurm,
    Pbs,
}

/// Flags of a subcommand.
#[derive(Args)]
pub struct MapsArgs {
    /// The experiment directory.
    dir: PathBuf,
    /// Map sizes (niches), comma-separated.
    #[arg(long, value_delimiter = ',', required = true)]
    sizes: Vec<usize>,
    /// Maps per size (seeds 1..R).
    #[arg(long, default_value_t = 20)]
    repeats: u64,
    /// Where the maps are built: here, or one Slurm or PBS job per map.
    #[arg(long, value_enum, default_value = "local")]
    launcher: LauncherArg,
    /// The job script for slurm/pbs (default: deploy/slurm/gaitmap.sbatch or deploy/pbs/gaitmap.pbs).
    #[arg(long)]
    script: Option<PathBuf>,
    /// A flag for every sbatch/qsub call, e.g. --job-flag=--ntasks=240 --job-flag=--time=48:00:00.
    #[arg(long = "job-flag", allow_hyphen_values = true)]
    job_flags: Vec<String>,
    /// Flags for every `gaitmap-master run` (after --).
    #[arg(last = true)]
    run_flags: Vec<String>,
}

/// Flags of a subcommand.
#[derive(Args)]
pub struct AdaptArgs {
    /// The experiment directory.
    dir: PathBuf,
    /// M-BOA settings: mailer2021 (the paper's code; DIR/adaptation) or cully2015
    /// (DIR/adaptation-cully2015).
    #[arg(long, value_enum, default_value = "mailer2021")]
    preset: PresetArg,
    /// Threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
}

/// Flags of a subcommand.
#[derive(Args)]
pub struct GaitArgs {
    /// A named gait: tripod, wave or quadruped.
    #[arg(conflicts_with_all = ["genome", "map"], required_unless_present_any = ["genome", "map"])]
    name: Option<ReferenceGait>,
    /// A genome: 32 genes in [0, 1], comma-separated or as a JSON array.
    #[arg(long, allow_hyphen_values = true, conflicts_with = "map")]
    genome: Option<String>,
    /// A finished map's run directory (DIR/maps/200-seed1): draws the elite of --niche, e.g.
    /// the best_niche of an adaptation case.
    #[arg(long, requires = "niche")]
    map: Option<PathBuf>,
    /// The niche of --map whose elite to draw.
    #[arg(long, requires = "map")]
    niche: Option<usize>,
    /// Failed legs, e.g. `1,4`.
    #[arg(long, default_value = "none")]
    failed_legs: FailedLegs,
    /// Seconds of walking.
    #[arg(long, default_value_t = 5.0)]
    duration: f64,
    /// Output stem: writes STEM_diagram.png/.svg and STEM_path.png/.svg.
    #[arg(long, default_value = "gait")]
    out: PathBuf,
}

/// A sibling binary of this one (cargo puts the workspace's binaries side by side).
fn sibling(name: &str) -> Result<PathBuf> {
    let exe = std::env::current_exe().context("cannot find this program's path")?;
    let path = exe.with_file_name(name);
    if !path.exists() {
        bail!(
            "{} is missing: build the workspace (cargo build --release)",
            path.display()
        );
    }
    Ok(path)
}

fn write(path: &Path, text: &str) -> Result<()> {
    gaitmap_common::util::files::write_atomic(path, text.as_bytes())
        .with_context(|| format!("cannot write {}", path.display()))?;
    println!("wrote {}", path.display());
    Ok(())
}

fn maps_cmd(args: &MapsArgs) -> Result<()> {
    let exp = ExperimentDir::new(&args.dir);
    let plan = MapPlan {
        sizes: args.sizes.clone(),
        repeats: args.repeats,
        run_flags: args.run_flags.clone(),
        job_flags: args.job_flags.clone(),
    };
    let (launcher, default_script) = match args.launcher {
        LauncherArg::Local => (Launcher::Local, PathBuf::new()),
        LauncherArg::Slurm => (
            Launcher::Slurm,
            PathBuf::from("deploy/slurm/gaitmap.sbatch"),
        ),
        LauncherArg::Pbs => (Launcher::Pbs, PathBuf::from("deploy/pbs/gaitmap.pbs")),
    };
    let script = args.script.clone().unwrap_or(default_script);
    maps::build(
        &exp,
        &plan,
        launcher,
        &sibling("gaitmap-master")?,
        &script,
        &mut |name, step| match step {
            MapStep::AlreadyFinished => println!("map {name}: already finished"),
            MapStep::Built => println!("map {name}: built"),
            MapStep::Resumed => println!("map {name}: resumed and finished"),
            MapStep::Submitted(job) => println!("map {name}: submitted ({job})"),
        },
    )?;
    if launcher == Launcher::Local {
        quality_cmd(&exp)?;
    }
    Ok(())
}

fn quality_cmd(exp: &ExperimentDir) -> Result<()> {
    let (csv, _) = maps::quality_table(exp)?;
    write(&exp.root.join("quality.csv"), &csv)
}

fn adapt_cmd(args: &AdaptArgs) -> Result<()> {
    let exp = ExperimentDir::new(&args.dir);
    let preset = args.preset.preset();
    let threads = args
        .threads
        .unwrap_or_else(gaitmap_common::util::parallel::cores);
    let (ran, skipped) = adaptation::run(&exp, preset, threads, &|r| {
        eprintln!(
            "{} {} legs {}: {} trials, {:.4} m/s",
            r.kind,
            if r.map.is_empty() { "-" } else { &r.map },
            r.failed_legs,
            r.trials,
            r.speed_m_per_s
        );
    })?;
    println!(
        "{ran} cases run, {skipped} already recorded; tables in {}",
        exp.adaptation_dir(preset).display()
    );
    Ok(())
}

/// The tests of the paper's preset always, and of another preset once it has records, each to
/// its own stats{suffix}.csv and .md.
fn stats_cmd(exp: &ExperimentDir) -> Result<()> {
    let (_, quality) = maps::quality_table(exp)?;
    for preset in PRESETS {
        let records = adaptation::read_records(&exp.adaptation_records(preset))?;
        if records.is_empty() && preset != Preset::Mailer2021 {
            continue;
        }
        let (csv, table) = stats::render(&stats::compare(&records, &quality));
        let md = format!(
            "M-BOA preset {}\n\n{table}\n{}",
            preset_name(preset),
            stats::GROUPING_NOTE
        );
        let suffix = preset_suffix(preset);
        write(&exp.root.join(format!("stats{suffix}.csv")), &csv)?;
        write(&exp.root.join(format!("stats{suffix}.md")), &md)?;
        print!("{md}");
    }
    Ok(())
}

fn figures_cmd(exp: &ExperimentDir) -> Result<()> {
    for path in plots::experiment_figures(exp)? {
        println!("wrote {}", path.display());
    }
    Ok(())
}

/// The genome of niche `niche`'s elite in the finished map of run directory `dir`.
fn elite_of(dir: &Path, niche: usize) -> Result<Genome> {
    let map = FinishedMap::open(dir.to_path_buf())?.with_context(|| {
        format!(
            "{} is not a finished map's run directory (DIR/maps/{{niches}}-seed{{seed}} with a summary.json)",
            dir.display()
        )
    })?;
    let archive = map
        .load()
        .with_context(|| format!("cannot load map {}", map.name))?;
    if niche >= archive.niches() {
        bail!(
            "--niche {niche} is out of range: map {} has niches 0 to {}",
            map.name,
            archive.niches() - 1
        );
    }
    if archive.performance(niche).is_none() {
        bail!("niche {niche} of map {} holds no elite", map.name);
    }
    Genome::new(archive.genome(niche)).context("the elite's genome is invalid")
}

fn gait_cmd(args: &GaitArgs) -> Result<()> {
    if !(args.duration.is_finite() && args.duration > 0.0) {
        bail!(
            "--duration is {}: it must be a positive number of seconds",
            args.duration
        );
    }
    let (genome, label) = match (&args.name, &args.genome, &args.map) {
        (Some(g), _, _) => (g.genome(), g.to_string()),
        (None, Some(text), _) => (
            Genome::parse(text).context("the genome is invalid")?,
            "genome".to_string(),
        ),
        (None, None, Some(dir)) => {
            let niche = args.niche.unwrap_or_default();
            elite_of(dir, niche).map(|g| (g, format!("niche {niche}")))?
        }
        (None, None, None) => bail!("give a gait name, --genome or --map with --niche"),
    };
    for path in plots::gait_figures(&genome, &label, args.failed_legs, args.duration, &args.out)? {
        println!("wrote {}", path.display());
    }
    Ok(())
}

impl Command {
    /// Runs the subcommand.
    pub fn execute(&self) -> Result<()> {
        match self {
            Command::Maps(args) => maps_cmd(args),
            Command::Quality(args) => quality_cmd(&ExperimentDir::new(&args.dir)),
            Command::Adapt(args) => adapt_cmd(args),
            Command::Stats(args) => stats_cmd(&ExperimentDir::new(&args.dir)),
            Command::Figures(args) => figures_cmd(&ExperimentDir::new(&args.dir)),
            Command::Gait(args) => gait_cmd(args),
        }
    }
}
