//! gaitmap-master: builds behaviour-performance maps. `run` builds one (in-process workers on
//! all cores, or remote gaitmap-worker processes over gRPC), `resume` continues an interrupted
//! run, `cvt` computes centroid files, `quality` and `progress` turn maps and logs into CSV.

mod build;
mod checkpoint;
mod config;
mod coordinator;
mod http;
mod limits;
mod live;
mod run_dir;
mod serve;
mod server;
mod service;
mod status;

use anyhow::{Context, Result};
use clap::{Args, Parser, Subcommand, ValueEnum};
use config::{Preset, RunConfig, Scheduling, Task};
use gaitmap_common::archive::TextMap;
use gaitmap_common::cvt::{reference_file_name, Centroids, CvtParams};
use gaitmap_common::files::write_atomic;
use gaitmap_common::quality;
use gaitmap_common::token::Token;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;

#[derive(Parser)]
#[command(
    name = "gaitmap-master",
    version,
    about = "Build behaviour-performance maps of hexapod gaits with CVT-MAP-Elites"
)]
struct Cli {
    /// Log as JSON lines instead of text.
    #[arg(long, global = true)]
    json_logs: bool,
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Build a map (locally on all cores, or with remote workers) and leave a run directory.
    #[command(
        after_help = "Examples:\n  gaitmap-master run                          # the quick preset, into runs/quick-seed1\n  gaitmap-master run --preset paper-20k --seed 3 --out runs/20k-3\n  gaitmap-master run --config my.toml --budget 100000\n  gaitmap-master run --task rastrigin         # instant task, to try the machinery\n  gaitmap-master run --listen 127.0.0.1:50051 # wait for gaitmap-worker processes\n\nThe run directory holds config.toml (the settings as used), centroids_{k}_{dim}.dat, log.dat\n(one line per generation: n_evals archive_size max mean median p5 p95), archive_{n}.dat dumps\n(one line per elite: performance, centroid, descriptor, genome), checkpoint-*.bin and\nsummary.json. SIGTERM or Ctrl-C writes a checkpoint and exits 0; `resume` continues."
    )]
    Run(RunArgs),
    /// Continue an interrupted run from its newest good checkpoint.
    #[command(
        after_help = "Examples:\n  gaitmap-master resume runs/quick-seed1\n  gaitmap-master resume runs/20k-3 --listen 0.0.0.0:50051\n\nThe config, the centroid file and the simulator build must be those the run started with;\nthe resumed run ends with the same archive, byte for byte, as an uninterrupted one."
    )]
    Resume(ResumeArgs),
    /// Ask a running master how its run is going (evaluations, elites, best), as JSON.
    #[command(
        after_help = "Example:\n  gaitmap-master status http://127.0.0.1:50051\n\nThe token, if the master has one, comes from GAITMAP_TOKEN or --token-file."
    )]
    Status(StatusArgs),
    /// Serve a finished map through the archive service (for remote adaptation clients).
    #[command(
        after_help = "Examples:\n  gaitmap-master serve runs/20k-1/archive_40001430.dat --centroids runs/20k-1/centroids_20000_6.dat\n  gaitmap-master serve map.bin --listen 0.0.0.0:50051     # needs GAITMAP_TOKEN or --insecure"
    )]
    Serve(ServeArgs),
    /// Compute CVT centroids and write them in the reference format.
    #[command(
        after_help = "Example:\n  gaitmap-master cvt --niches 20000 --samples 1000000 --out centroids_20000_6.dat"
    )]
    Cvt(CvtArgs),
    /// Quality metrics of maps of one size (global performance, reliability, precision, coverage) as CSV.
    #[command(
        after_help = "Example:\n  gaitmap-master quality --centroids runs/20k-1/centroids_20000_6.dat runs/20k-*/archive_40001430.dat"
    )]
    Quality(QualityArgs),
    /// A map's progress over evaluations (max and mean speed, filled share) from its log.dat, as CSV.
    #[command(
        after_help = "Example:\n  gaitmap-master progress --niches 20000 runs/20k-1/log.dat"
    )]
    Progress(ProgressArgs),
}

#[derive(Args)]
struct RunArgs {
    /// Settings to start from.
    #[arg(long, value_enum, default_value = "quick")]
    preset: Preset,
    /// A TOML config file (as written to a run directory's config.toml); replaces the preset.
    #[arg(long)]
    config: Option<PathBuf>,
    /// The run directory (default: runs/<preset>-seed<seed>).
    #[arg(long)]
    out: Option<PathBuf>,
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
    #[arg(long)]
    cvt_cache: Option<PathBuf>,
    #[command(flatten)]
    workers: WorkerArgs,
}

/// Who evaluates, and how progress is saved.
#[derive(Args)]
struct WorkerArgs {
    /// Threads for the CVT and the in-process workers (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// Serve the evaluation service here so remote gaitmap-worker processes can join
    /// (e.g. 127.0.0.1:50051). With it, no in-process workers run unless --local-workers says so.
    #[arg(long)]
    listen: Option<std::net::SocketAddr>,
    /// Serve /metrics (Prometheus) and /status (JSON) over HTTP here, e.g. 127.0.0.1:9090.
    #[arg(long)]
    http: Option<std::net::SocketAddr>,
    /// In-process worker threads (default: all cores without --listen, none with it).
    #[arg(long)]
    local_workers: Option<usize>,
    /// Seconds a leased chunk may go without a heartbeat before it is sent to another worker.
    #[arg(long, default_value_t = 60.0, value_parser = positive_seconds)]
    lease_seconds: f64,
    /// Write a checkpoint at the first generation boundary this many seconds after the last
    /// (0: every generation). SIGTERM or Ctrl-C always writes one before exiting.
    #[arg(long, default_value_t = 300.0, value_parser = non_negative_seconds)]
    checkpoint_seconds: f64,
    /// A file holding the bearer token workers must present (default: the GAITMAP_TOKEN
    /// environment variable; the token is never taken from the command line).
    #[arg(long)]
    token_file: Option<PathBuf>,
    /// Allow listening beyond loopback without a token (only on a network you trust).
    #[arg(long)]
    insecure: bool,
    #[command(flatten)]
    tls: TlsArgs,
}

/// TLS for the gRPC services.
#[derive(Args)]
struct TlsArgs {
    /// The server's TLS certificate chain (PEM); with --tls-key, clients must use https://.
    #[arg(long, requires = "tls_key")]
    tls_cert: Option<PathBuf>,
    /// The server's TLS private key (PEM).
    #[arg(long, requires = "tls_cert")]
    tls_key: Option<PathBuf>,
}

impl TlsArgs {
    fn load(&self) -> Result<Option<server::Tls>> {
        match (&self.tls_cert, &self.tls_key) {
            (Some(cert), Some(key)) => Ok(Some(server::Tls::load(cert, key)?)),
            _ => Ok(None),
        }
    }
}

impl WorkerArgs {
    fn workers(&self) -> Result<build::Workers> {
        let local = self.local_workers.unwrap_or(if self.listen.is_some() {
            0
        } else {
            threads(self.threads)
        });
        if local == 0 && self.listen.is_none() {
            anyhow::bail!("--local-workers 0 without --listen: nothing would evaluate the genomes");
        }
        let token = Token::load(self.token_file.as_deref()).map_err(anyhow::Error::msg)?;
        if let Some(addr) = self.listen {
            server::check_exposure(addr, token.as_ref(), self.insecure)?;
        }
        Ok(build::Workers {
            local,
            listen: self.listen,
            http: self.http,
            lease_time: Duration::from_secs_f64(self.lease_seconds),
            checkpoint_every: Duration::from_secs_f64(self.checkpoint_seconds),
            access: server::Access {
                token,
                tls: self.tls.load()?,
            },
        })
    }
}

#[derive(Args)]
struct ResumeArgs {
    /// The run directory.
    dir: PathBuf,
    #[command(flatten)]
    workers: WorkerArgs,
}

#[derive(Args)]
struct ServeArgs {
    /// The map: a binary archive, or an archive in the reference text format.
    map: PathBuf,
    /// The centroid file of a text map.
    #[arg(long)]
    centroids: Option<PathBuf>,
    /// Where to listen.
    #[arg(long, default_value = "127.0.0.1:50051")]
    listen: std::net::SocketAddr,
    /// A file holding the token clients must present (default: GAITMAP_TOKEN).
    #[arg(long)]
    token_file: Option<PathBuf>,
    /// Allow listening beyond loopback without a token.
    #[arg(long)]
    insecure: bool,
    #[command(flatten)]
    tls: TlsArgs,
}

fn status_cmd(args: &StatusArgs) -> Result<()> {
    let access =
        gaitmap_proto::ClientAccess::load(args.token_file.as_deref(), args.tls_ca.as_deref())
            .map_err(anyhow::Error::msg)?;
    status::status(&args.url, &access)
}

fn serve_cmd(args: &ServeArgs) -> Result<()> {
    let token = Token::load(args.token_file.as_deref()).map_err(anyhow::Error::msg)?;
    server::check_exposure(args.listen, token.as_ref(), args.insecure)?;
    let archive = serve::load_map(&args.map, args.centroids.as_deref())?;
    serve::serve(
        archive,
        args.listen,
        server::Access {
            token,
            tls: args.tls.load()?,
        },
        &STOP,
    )
}

#[derive(Args)]
struct StatusArgs {
    /// The master's address, e.g. http://127.0.0.1:50051.
    url: String,
    /// A file holding the master's token (default: GAITMAP_TOKEN).
    #[arg(long)]
    token_file: Option<PathBuf>,
    /// The PEM certificate of the CA that signed the master's TLS certificate (for https://).
    #[arg(long)]
    tls_ca: Option<PathBuf>,
}

#[derive(Args)]
struct CvtArgs {
    #[arg(long)]
    niches: usize,
    /// Dimension of the behaviour space.
    #[arg(long, default_value_t = 6)]
    dim: usize,
    /// Uniform samples to compute them from.
    #[arg(long, default_value_t = 1_000_000)]
    samples: usize,
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Output file (default: centroids_{k}_{dim}.dat).
    #[arg(long)]
    out: Option<PathBuf>,
    #[arg(long)]
    threads: Option<usize>,
}

#[derive(Args)]
struct QualityArgs {
    /// The centroid file the maps were built on.
    #[arg(long)]
    centroids: PathBuf,
    /// Archive files in the reference text format (one per map).
    #[arg(required = true)]
    maps: Vec<PathBuf>,
    /// Write the CSV here instead of standard output.
    #[arg(long, short)]
    output: Option<PathBuf>,
}

#[derive(Args)]
struct ProgressArgs {
    /// Niches of the map (for the filled share).
    #[arg(long)]
    niches: usize,
    /// The run's log.dat.
    log: PathBuf,
    #[arg(long, short)]
    output: Option<PathBuf>,
}

fn positive_seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(s) if s.is_finite() && s > 0.0 => Ok(s),
        _ => Err(format!("{text:?} is not a positive number of seconds")),
    }
}

fn non_negative_seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(s) if s.is_finite() && s >= 0.0 => Ok(s),
        _ => Err(format!("{text:?} is not a number of seconds (0 or more)")),
    }
}

fn threads(requested: Option<usize>) -> usize {
    requested
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1)
}

fn default_cache() -> PathBuf {
    std::env::var_os("XDG_CACHE_HOME")
        .map(PathBuf::from)
        .or_else(|| std::env::var_os("HOME").map(|h| PathBuf::from(h).join(".cache")))
        .unwrap_or_else(|| PathBuf::from(".cache"))
        .join("gaitmap")
}

/// Raised by SIGTERM or SIGINT: the run writes a checkpoint and exits 0.
static STOP: AtomicBool = AtomicBool::new(false);

/// Watches for SIGTERM and SIGINT on a thread of its own.
fn watch_signals() {
    std::thread::spawn(|| {
        let Ok(runtime) = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
        else {
            return;
        };
        runtime.block_on(async {
            let Ok(mut term) =
                tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate())
            else {
                return;
            };
            tokio::select! {
                _ = tokio::signal::ctrl_c() => {}
                _ = term.recv() => {}
            }
            tracing::warn!("stop requested: writing a checkpoint at the next opportunity");
            STOP.store(true, Ordering::SeqCst);
        });
    });
}

fn run(args: &RunArgs) -> Result<()> {
    let mut config = match &args.config {
        Some(path) => RunConfig::load(path)?,
        None => RunConfig::preset(args.preset),
    };
    if let Some(task) = args.task {
        config.task = task;
    }
    if let Some(seed) = args.seed {
        config.engine.seed = seed;
    }
    if let Some(niches) = args.niches {
        config.niches = niches;
        config.cvt_samples = config.cvt_samples.max(niches * 20);
    }
    if let Some(budget) = args.budget {
        config.engine.budget = budget;
    }
    if let Some(batch) = args.batch_size {
        config.engine.batch_size = batch;
    }
    if let Some(period) = args.dump_period {
        config.engine.dump_period = period;
    }
    if let Some(duration) = args.duration {
        config.duration = duration;
    }
    if let Some(scheduling) = args.scheduling {
        config.scheduling = scheduling;
    }
    config.validate()?;
    let stem = match &args.config {
        Some(p) => p
            .file_stem()
            .map_or("run".into(), |s| s.to_string_lossy().into_owned()),
        None => args
            .preset
            .to_possible_value()
            .map_or("run".into(), |v| v.get_name().to_string()),
    };
    let out = args.out.clone().unwrap_or_else(|| {
        PathBuf::from("runs").join(format!("{stem}-seed{}", config.engine.seed))
    });
    let cache = args.cvt_cache.clone().unwrap_or_else(default_cache);
    let outcome = build::run(
        &config,
        &out,
        &cache,
        threads(args.workers.threads),
        args.workers.workers()?,
        &STOP,
    )?;
    report(outcome, &out, &config);
    Ok(())
}

fn resume(args: &ResumeArgs) -> Result<()> {
    let config = RunConfig::load(&args.dir.join("config.toml"))?;
    let outcome = build::resume(&args.dir, args.workers.workers()?, &STOP)?;
    report(outcome, &args.dir, &config);
    Ok(())
}

fn report(outcome: build::Outcome, dir: &Path, config: &RunConfig) {
    let summary = match outcome {
        build::Outcome::Interrupted(checkpoint) => {
            println!(
                "interrupted: wrote {}; continue with `gaitmap-master resume {}`",
                checkpoint.display(),
                dir.display()
            );
            return;
        }
        build::Outcome::Finished(summary) => summary,
    };
    println!("map built in {}", dir.display());
    let best = summary["max_performance"].as_f64().unwrap_or(f64::NAN);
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
        summary["evaluations"],
        summary["elites"],
        summary["niches"],
        summary["qd_score"].as_f64().unwrap_or(0.0),
        summary["wall_seconds_this_session"].as_f64().unwrap_or(0.0),
    );
    println!(
        "  files: config.toml, {}, log.dat, archive_*.dat, checkpoint-*.bin, summary.json",
        reference_file_name(config.niches, config.descriptor_dim())
    );
}

fn cvt(args: &CvtArgs) -> Result<()> {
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
    let reporter = build::CvtReporter::new(params.k);
    let centroids = Centroids::compute(params, threads(args.threads), &mut |p| reporter.report(p));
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

fn write_or_print(output: &Option<PathBuf>, text: &str) -> Result<()> {
    match output {
        Some(path) => write_atomic(path, text.as_bytes())
            .with_context(|| format!("cannot write {}", path.display())),
        None => {
            print!("{text}");
            Ok(())
        }
    }
}

fn quality_cmd(args: &QualityArgs) -> Result<()> {
    let centroids = std::sync::Arc::new(Centroids::load(&args.centroids)?);
    let mut names = Vec::new();
    let mut maps = Vec::new();
    for path in &args.maps {
        let map = TextMap::load(path, centroids.dim)?;
        maps.push(quality::niche_performances(
            &map.into_archive(centroids.clone()),
        ));
        names.push(path.display().to_string());
    }
    let q = quality::map_quality(&maps).map_err(anyhow::Error::msg)?;
    write_or_print(&args.output, &quality::quality_csv(&names, &q))
}

fn progress_cmd(args: &ProgressArgs) -> Result<()> {
    let text = std::fs::read_to_string(&args.log)
        .with_context(|| format!("cannot read the log {}", args.log.display()))?;
    let log =
        quality::parse_log(&text, &args.log.display().to_string()).map_err(anyhow::Error::msg)?;
    write_or_print(&args.output, &quality::progress_csv(&log, args.niches))
}

fn init_tracing(json: bool) {
    let filter =
        tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into());
    let builder = tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_writer(std::io::stderr);
    if json {
        builder.json().init();
    } else {
        builder.init();
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    init_tracing(cli.json_logs);
    watch_signals();
    let result = match &cli.command {
        Command::Run(args) => run(args),
        Command::Resume(args) => resume(args),
        Command::Status(args) => status_cmd(args),
        Command::Serve(args) => serve_cmd(args),
        Command::Cvt(args) => cvt(args),
        Command::Quality(args) => quality_cmd(args),
        Command::Progress(args) => progress_cmd(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            ExitCode::FAILURE
        }
    }
}
