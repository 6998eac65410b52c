//! `run` and `resume`: the flags that choose a run's settings and its workers, and what the
//! user is told when it ends.

use super::access::AccessArgs;
use crate::launch::{launch, Services};
use crate::run::{LoopSettings, Outcome};
use anyhow::Result;
use clap::{Args, ValueEnum};
use gaitmap_common::qd::cvt::reference_file_name;
use gaitmap_common::sim::reference::TRIPOD_SPEED;
use gaitmap_rundir::config::{Preset, RunConfig, Scheduling, Task};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Duration;

/// Flags of `run`.
#[derive(Args)]
pub struct RunArgs {
    /// The run directory (default: runs/<preset>-seed<seed>).
    #[arg(long)]
    out: Option<PathBuf>,
    #[command(flatten, next_help_heading = "The run's settings")]
    settings: SettingsArgs,
    #[command(flatten, next_help_heading = "Workers, services and checkpoints")]
    workers: WorkerArgs,
}

/// The flags that choose a run's settings. `run` builds its config from them; `resume` checks
/// them against the config the run started with, so the command line that started a run (a
/// job script's, an experiment's) continues it unchanged and a changed one is refused.
#[derive(Args)]
pub struct SettingsArgs {
    /// Settings to start from [default: quick].
    #[arg(long, value_enum)]
    preset: Option<Preset>,
    /// A TOML config file (as written to a run directory's config.toml); replaces the preset.
    #[arg(long)]
    config: Option<PathBuf>,
    /// What to evaluate: hexapod, rastrigin (instant) or arm (instant).
    #[arg(long)]
    task: Option<Task>,
    /// Seed of the run's generator.
    #[arg(long)]
    seed: Option<u64>,
    /// Number of niches.
    #[arg(long)]
    niches: Option<usize>,
    /// Evaluation budget.
    #[arg(long)]
    budget: Option<u64>,
    /// Genomes per generation.
    #[arg(long)]
    batch_size: Option<usize>,
    /// Random genomes are bred while at most this share of the niches holds an elite
    /// (the paper: 0.01).
    #[arg(long)]
    random_init: Option<f64>,
    /// Evaluations between archive dumps (archive_N.dat; the final one is always written).
    #[arg(long)]
    dump_period: Option<u64>,
    /// Seconds of walking per evaluation.
    #[arg(long)]
    duration: Option<f64>,
    /// How generations are scheduled: generational (the paper's scheme) or pipelined (the next
    /// generation is bred one generation behind, so workers never wait at generation boundaries).
    #[arg(long, value_enum)]
    scheduling: Option<Scheduling>,
    /// Where computed centroids are cached (default: $XDG_CACHE_HOME/gaitmap or ~/.cache/gaitmap).
    /// A resumed run reads the centroids its directory holds.
    #[arg(long)]
    cvt_cache: Option<PathBuf>,
}

/// Who evaluates, and how progress is saved.
#[derive(Args)]
pub struct WorkerArgs {
    /// Threads for the CVT and the in-process workers (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Serve the evaluation service here so remote gaitmap-worker processes can join
    /// (e.g. 127.0.0.1:50051). With it, no in-process workers run unless --local-workers says so.
    #[arg(long)]
    listen: Option<std::net::SocketAddr>,
    /// Serve the live map page (/), /metrics (Prometheus) and /status (JSON) over HTTP here,
    /// e.g. 0.0.0.0:9090 [default: loopback, a free port, printed at the start].
    #[arg(long, conflicts_with = "no_http")]
    http: Option<std::net::SocketAddr>,
    /// Serve no HTTP at all.
    #[arg(long)]
    no_http: bool,
    /// In-process worker threads (default: all cores without --listen, none with it).
    #[arg(long)]
    local_workers: Option<usize>,
    /// Seconds a leased chunk may go without a heartbeat before it is sent to another worker.
    #[arg(long, default_value_t = 60.0, value_parser = gaitmap_cli::positive_seconds)]
    lease_seconds: f64,
    /// Write a checkpoint at the first generation boundary this many seconds after the last
    /// (0: every generation). SIGTERM or Ctrl-C always writes one before exiting.
    #[arg(long, default_value_t = 300.0, value_parser = gaitmap_cli::non_negative_seconds)]
    checkpoint_seconds: f64,
    #[command(flatten)]
    access: AccessArgs,
}

impl WorkerArgs {
    /// Who evaluates in-process, and how the loop saves.
    fn loop_settings(&self) -> Result<LoopSettings> {
        let local = self.local_workers.unwrap_or(if self.listen.is_some() {
            0
        } else {
            gaitmap_cli::threads(self.threads)
        });
        if local == 0 && self.listen.is_none() {
            anyhow::bail!("--local-workers 0 without --listen: nothing would evaluate the genomes");
        }
        Ok(LoopSettings {
            local,
            lease_time: Duration::from_secs_f64(self.lease_seconds),
            checkpoint_every: Duration::from_secs_f64(self.checkpoint_seconds),
        })
    }

    /// What the run serves on the network.
    fn services(&self) -> Result<Services> {
        Ok(Services {
            listen: self.listen,
            http: match (self.http, self.no_http) {
                (_, true) => None,
                (Some(addr), false) => Some(addr),
                (None, false) => Some(std::net::SocketAddr::from(([127, 0, 0, 1], 0))),
            },
            access: self.access.load(self.listen)?,
        })
    }
}

/// Flags of `resume`.
#[derive(Args)]
pub struct ResumeArgs {
    /// The run directory.
    dir: PathBuf,
    #[command(
        flatten,
        next_help_heading = "The run's settings (optional: they must match its config.toml)"
    )]
    settings: SettingsArgs,
    #[command(flatten, next_help_heading = "Workers, services and checkpoints")]
    workers: WorkerArgs,
}

impl SettingsArgs {
    /// The settings to start from, if the flags name them (a preset or a config file).
    fn base(&self) -> Result<Option<RunConfig>> {
        Ok(match (&self.config, self.preset) {
            (Some(path), _) => Some(RunConfig::load(path)?),
            (None, Some(preset)) => Some(RunConfig::preset(preset)),
            (None, None) => None,
        })
    }

    /// The config a new run gets: the base (the quick preset when none is named) with every
    /// flag given put over it, and a preset's dump period fitted to the niches and budget
    /// unless --dump-period is given (a config file's is kept as written).
    fn new_config(&self) -> Result<RunConfig> {
        let mut config = self
            .base()?
            .unwrap_or_else(|| RunConfig::preset(Preset::Quick));
        self.apply(&mut config);
        if self.dump_period.is_none() && self.config.is_none() {
            config.fit_dump_period();
        }
        config.validate()?;
        Ok(config)
    }

    /// Checks the flags against the run in `dir`, which started with `started`: a resumed run
    /// goes on as it began, or its checkpoints no longer fit it. Two settings are exempt: the
    /// dump period unless it is given (it never changes the map), and a budget above the
    /// run's, which extends it (returned, for `run::reopen` to record).
    fn resumed_budget(&self, started: &RunConfig, dir: &Path) -> Result<Option<u64>> {
        let mut asked = self.base()?.unwrap_or_else(|| started.clone());
        self.apply(&mut asked);
        if self.dump_period.is_none() {
            asked.engine.dump_period = started.engine.dump_period;
        }
        let budget = asked.engine.budget;
        if budget < started.engine.budget {
            anyhow::bail!(
                "--budget {budget} is below the budget of the run in {} ({}): a run's budget \
                 can grow, not shrink; its archive_*.dat dumps hold the map at earlier points",
                dir.display(),
                started.engine.budget
            );
        }
        asked.engine.budget = started.engine.budget;
        if asked != *started {
            // Both are the same struct written the same way, so their lines pair up.
            let (was, asked) = (started.to_toml(), asked.to_toml());
            let changed: Vec<&str> = asked
                .lines()
                .zip(was.lines())
                .filter(|(a, w)| a != w)
                .map(|(a, _)| a)
                .collect();
            anyhow::bail!(
                "the flags would change the run in {} ({}; see its config.toml): a resumed run \
                 keeps the settings it started with (only --budget may grow), so resume it \
                 without them or start a new run",
                dir.display(),
                changed.join(", ")
            );
        }
        Ok((budget > started.engine.budget).then_some(budget))
    }

    /// Puts every flag given over the preset's or the config file's setting.
    fn apply(&self, config: &mut RunConfig) {
        if let Some(task) = self.task {
            config.task = task;
        }
        if let Some(seed) = self.seed {
            config.engine.seed = seed;
        }
        if let Some(niches) = self.niches {
            config.niches = niches;
            config.cvt_samples = config.cvt_samples.max(niches * 20);
        }
        if let Some(budget) = self.budget {
            config.engine.budget = budget;
        }
        if let Some(batch) = self.batch_size {
            config.engine.batch_size = batch;
        }
        if let Some(share) = self.random_init {
            config.engine.random_init = share;
        }
        if let Some(period) = self.dump_period {
            config.engine.dump_period = period;
        }
        if let Some(duration) = self.duration {
            config.duration = duration;
        }
        if let Some(scheduling) = self.scheduling {
            config.scheduling = scheduling;
        }
    }
}

pub(super) fn run(args: &RunArgs, stop: &AtomicBool) -> Result<()> {
    let settings = &args.settings;
    let config = settings.new_config()?;
    let stem = match &settings.config {
        Some(p) => p
            .file_stem()
            .map_or("run".into(), |s| s.to_string_lossy().into_owned()),
        None => settings
            .preset
            .unwrap_or(Preset::Quick)
            .to_possible_value()
            .map_or("run".into(), |v| v.get_name().to_string()),
    };
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("runs").join(format!("{stem}-seed{}", config.engine.seed))
    });
    let cache = settings.cvt_cache.clone().unwrap_or_else(default_cache);
    let services = args.workers.services()?;
    let prepared = crate::run::start(
        &config,
        &out,
        &cache,
        gaitmap_cli::threads(args.workers.threads),
        args.workers.loop_settings()?,
    )?;
    report(launch(prepared, &services, stop)?, &out, &config);
    Ok(())
}

pub(super) fn resume(args: &ResumeArgs, stop: &AtomicBool) -> Result<()> {
    let started = RunConfig::load(&args.dir.join("config.toml"))?;
    let budget = args.settings.resumed_budget(&started, &args.dir)?;
    let services = args.workers.services()?;
    let prepared = crate::run::reopen(&args.dir, budget, args.workers.loop_settings()?)?;
    let config = prepared.config.clone();
    report(launch(prepared, &services, stop)?, &args.dir, &config);
    Ok(())
}

fn report(outcome: Outcome, dir: &Path, config: &RunConfig) {
    let summary = match outcome {
        Outcome::Interrupted {
            archive,
            checkpoint,
        } => {
            println!(
                "interrupted: the map so far is {}; continue from {} with `gaitmap-master resume {}`",
                archive.display(),
                checkpoint.display(),
                dir.display()
            );
            return;
        }
        Outcome::Finished(summary) => summary,
    };
    println!("map built in {}", dir.display());
    let best = summary.max_performance;
    let best = match config.task {
        Task::Hexapod => format!(
            "best {best:.3} m in {} s ({:.3} m/s)",
            config.duration,
            best / config.duration
        ),
        _ => format!("best performance {best:.3}"),
    };
    println!(
        "  {} evaluations; {} of {} niches filled; {best}; QD-score {:.2}; {:.1} s in this session",
        summary.evaluations,
        summary.elites,
        summary.niches,
        summary.qd_score,
        summary.wall_seconds_this_session,
    );
    println!(
        "  files: config.toml, {}, log.dat, archive_*.dat, checkpoint-*.bin, summary.json",
        reference_file_name(config.niches, config.descriptor_dim())
    );
    if config.task == Task::Hexapod {
        println!(
            "  for scale: the paper's hand-made tripod walks {TRIPOD_SPEED:.3} m/s; its 20,000-niche \
             maps reach 0.19 m/s (the median of its logs) 10 offspring batches after their random \
             phase, and 0.50 m/s after 40 M evaluations"
        );
    }
}

/// `$XDG_CACHE_HOME/gaitmap`, else `~/.cache/gaitmap`.
fn default_cache() -> PathBuf {
    std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
        .unwrap_or_else(|| PathBuf::from(".cache"))
        .join("gaitmap")
}
