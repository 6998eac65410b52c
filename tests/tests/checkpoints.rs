//! Interrupting the master (kill -9, SIGTERM) and resuming must end with the archive an
//! uninterrupted run produces, byte for byte; bad checkpoints and changed run directories are
//! refused with a clear message.

use gaitmap_e2e::{binary, scratch, Process};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

/// Rastrigin over 1,000 generations of 100: fast, yet long enough to interrupt mid-run, and the
/// archive keeps changing until the end.
const FLAGS: [&str; 11] = [
    "--task",
    "rastrigin",
    "--niches",
    "200",
    "--budget",
    "100000",
    "--batch-size",
    "100",
    "--threads",
    "2",
    "--checkpoint-seconds",
];
const GENERATIONS: usize = 1000;

fn run_args(out: &Path, cache: &Path, scheduling: &str) -> Vec<String> {
    let mut args: Vec<String> = vec!["run".into()];
    args.extend(FLAGS.iter().map(|s| s.to_string()));
    args.push("0".into());
    args.extend(["--scheduling".into(), scheduling.into()]);
    args.extend([
        "--out".into(),
        out.display().to_string(),
        "--cvt-cache".into(),
        cache.display().to_string(),
    ]);
    args
}

fn master(args: &[String]) -> std::process::Output {
    Command::new(binary("gaitmap-master"))
        .args(args)
        .output()
        .expect("the master runs")
}

/// The uninterrupted reference run.
fn reference(dir: &Path, scheduling: &str) -> PathBuf {
    let out = dir.join(format!("reference-{scheduling}"));
    let done = master(&run_args(&out, &dir.join("cache"), scheduling));
    assert!(
        done.status.success(),
        "{}",
        String::from_utf8_lossy(&done.stderr)
    );
    out
}

/// Lines in a run's log.
fn log_lines(out: &Path) -> usize {
    std::fs::read_to_string(out.join("log.dat")).map_or(0, |l| l.lines().count())
}

/// Starts a run and returns once its log has `lines` lines.
fn start_and_wait(dir: &Path, out: &Path, lines: usize, scheduling: &str) -> Process {
    let args = run_args(out, &dir.join("cache"), scheduling);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let process = Process::start(
        &binary("gaitmap-master"),
        &args,
        &dir.join("interrupted.log"),
    );
    let start = Instant::now();
    while log_lines(out) < lines {
        assert!(
            start.elapsed() < Duration::from_secs(120),
            "the run made no progress"
        );
        std::thread::sleep(Duration::from_millis(10));
    }
    process
}

fn resume(out: &Path) -> std::process::Output {
    resume_with(out, &[])
}

/// Resumes with settings flags beside the worker flags.
fn resume_with(out: &Path, settings: &[&str]) -> std::process::Output {
    let mut args: Vec<String> = vec![
        "resume".into(),
        out.display().to_string(),
        "--threads".into(),
        "2".into(),
        "--checkpoint-seconds".into(),
        "0".into(),
    ];
    args.extend(settings.iter().map(|s| s.to_string()));
    master(&args)
}

fn same_result(a: &Path, b: &Path) {
    for file in ["archive_100000.dat", "log.dat"] {
        assert_eq!(
            std::fs::read(a.join(file)).unwrap(),
            std::fs::read(b.join(file)).unwrap(),
            "{file} differs"
        );
    }
}

/// Kills the master mid-run, resumes, and compares with an uninterrupted run in `dir`, whose
/// directory it returns.
fn kill_9_then_resume(dir: &Path, scheduling: &str) -> PathBuf {
    let reference = reference(dir, scheduling);
    let out = dir.join("run");
    let mut process = start_and_wait(dir, &out, 200, scheduling);
    process.kill();
    assert!(
        log_lines(&out) < GENERATIONS,
        "the run ended before it was killed"
    );
    let resumed = resume(&out);
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    assert!(String::from_utf8_lossy(&resumed.stdout).contains("100000 evaluations"));
    same_result(&reference, &out);
    reference
}

#[test]
fn kill_9_of_the_master_then_resume_gives_the_same_archive() {
    kill_9_then_resume(&scratch("kill-master"), "generational");
}

#[test]
fn a_pipelined_run_resumes_exactly_after_kill_9() {
    let dir = scratch("kill-pipelined");
    let pipelined = kill_9_then_resume(&dir, "pipelined");
    // Parents one generation older give another (still deterministic) archive.
    let generational = reference(&dir, "generational");
    assert_ne!(
        std::fs::read(pipelined.join("archive_100000.dat")).unwrap(),
        std::fs::read(generational.join("archive_100000.dat")).unwrap()
    );
    let summary = std::fs::read_to_string(pipelined.join("summary.json")).unwrap();
    assert!(
        summary.contains("\"scheduling\": \"pipelined\""),
        "{summary}"
    );
}

#[test]
fn sigterm_checkpoints_and_exits_0_and_resume_finishes_the_run() {
    // Pipelined: the checkpoint written at the signal holds two generations in flight.
    let dir = scratch("sigterm");
    let reference = reference(&dir, "pipelined");
    let out = dir.join("run");
    let mut process = start_and_wait(&dir, &out, 200, "pipelined");
    let pid = process.child.id().to_string();
    assert!(Command::new("kill")
        .args(["-TERM", &pid])
        .status()
        .unwrap()
        .success());
    let status = process
        .wait(Duration::from_secs(60))
        .expect("the master stops after SIGTERM");
    assert!(status.success(), "SIGTERM must exit 0");
    let log = std::fs::read_to_string(dir.join("interrupted.log")).unwrap();
    let archive = log
        .split("interrupted: the map so far is ")
        .nth(1)
        .and_then(|rest| rest.split(';').next())
        .unwrap_or_else(|| panic!("the stop names the map so far: {log}"));
    assert!(
        log_lines(&out) < GENERATIONS,
        "the run ended before SIGTERM arrived"
    );
    // The map left at the stop holds what the last logged generation counted.
    let logged = std::fs::read_to_string(out.join("log.dat")).unwrap();
    let last = logged.lines().last().expect("a generation was logged");
    let size: usize = last.split_whitespace().nth(1).unwrap().parse().unwrap();
    let elites = std::fs::read_to_string(archive).unwrap().lines().count();
    assert_eq!(elites, size, "{archive} against {last}");
    // The flags that started the run continue it; one that would change it is refused, naming
    // the setting, and the run directory is left as it was.
    let started = &FLAGS[..FLAGS.len() - 3];
    let log_before = std::fs::read(out.join("log.dat")).unwrap();
    let mut changed = started.to_vec();
    changed[7] = "50";
    let refused = resume_with(&out, &changed);
    assert!(!refused.status.success());
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(
        stderr.contains("would change the run") && stderr.contains("batch_size = 50"),
        "{stderr}"
    );
    assert_eq!(std::fs::read(out.join("log.dat")).unwrap(), log_before);
    let mut same = started.to_vec();
    same.extend(["--scheduling", "pipelined"]);
    let resumed = resume_with(&out, &same);
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    same_result(&reference, &out);
}

#[test]
fn a_corrupt_checkpoint_falls_back_and_a_changed_run_directory_is_refused() {
    let dir = scratch("corrupt");
    let reference = reference(&dir, "generational");
    let out = dir.join("run");
    let mut process = start_and_wait(&dir, &out, 300, "generational");
    process.kill();
    assert!(
        log_lines(&out) < GENERATIONS,
        "the run ended before it was killed"
    );
    let mut checkpoints: Vec<PathBuf> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .unwrap()
                .to_string_lossy()
                .starts_with("checkpoint-")
        })
        .collect();
    checkpoints.sort();
    // The last two are kept; a kill between writing a new one and removing the oldest leaves
    // three, which the next write prunes (checked after the resume below).
    assert!(
        (2..=3).contains(&checkpoints.len()),
        "the last two checkpoints are kept: {checkpoints:?}"
    );
    let newest = checkpoints.last().unwrap();
    let mut bytes = std::fs::read(newest).unwrap();
    let middle = bytes.len() / 2;
    bytes[middle] ^= 0x55;
    std::fs::write(newest, &bytes).unwrap();

    // A changed config is refused, naming the problem; nothing is modified.
    let config = out.join("config.toml");
    let original = std::fs::read_to_string(&config).unwrap();
    std::fs::write(&config, original.replace("seed = 1", "seed = 2")).unwrap();
    let refused = resume(&out);
    assert!(!refused.status.success());
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(stderr.contains("another config"), "{stderr}");
    std::fs::write(&config, original).unwrap();

    // With the config restored, resume falls back to the previous checkpoint and still ends
    // with the reference archive.
    let resumed = resume(&out);
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    assert!(String::from_utf8_lossy(&resumed.stderr).contains("checksum does not match"));
    same_result(&reference, &out);
    let left = std::fs::read_dir(&out)
        .unwrap()
        .filter(|e| {
            e.as_ref()
                .unwrap()
                .file_name()
                .to_string_lossy()
                .starts_with("checkpoint-")
        })
        .count();
    assert_eq!(left, 2, "a finished run keeps its last two checkpoints");
}

#[test]
fn a_run_directory_without_checkpoints_starts_again_and_ends_as_it_would_have() {
    let dir = scratch("no-checkpoint");
    let reference = reference(&dir, "generational");
    // A run killed before its first checkpoint: its config, centroids and part of its log.
    let out = dir.join("run");
    let mut process = start_and_wait(&dir, &out, 50, "generational");
    process.kill();
    for entry in std::fs::read_dir(&out).unwrap() {
        let path = entry.unwrap().path();
        let name = path.file_name().unwrap().to_string_lossy().into_owned();
        if name.starts_with("checkpoint-") || name.starts_with("archive_") {
            std::fs::remove_file(path).unwrap();
        }
    }
    assert!(
        log_lines(&out) >= 50,
        "the killed run had logged generations"
    );
    let resumed = resume(&out);
    assert!(
        resumed.status.success(),
        "{}",
        String::from_utf8_lossy(&resumed.stderr)
    );
    let stderr = String::from_utf8_lossy(&resumed.stderr);
    assert!(
        stderr.contains("has no checkpoint to continue from: the run starts again"),
        "{stderr}"
    );
    same_result(&reference, &out);
    // Not a run directory at all: the missing config is named.
    std::fs::create_dir_all(dir.join("empty")).unwrap();
    let refused = resume(&dir.join("empty"));
    assert!(String::from_utf8_lossy(&refused.stderr).starts_with("error: cannot read the config"));
}

/// `run_args` with another budget.
fn run_to(out: &Path, cache: &Path, scheduling: &str, budget: &str) -> Vec<String> {
    let mut args = run_args(out, cache, scheduling);
    let at = args.iter().position(|a| a == "--budget").unwrap() + 1;
    args[at] = budget.into();
    args
}

/// A map built to 3,000 evaluations, then extended with `resume --budget` to 100,000, equals the
/// map built to 100,000 from the start; a smaller budget is refused. Early, where most
/// generations change many niches: a pipelined extension bred from the wrong archive (its
/// final checkpoint's) would differ.
fn extend_then_compare(scheduling: &str) {
    let dir = scratch(&format!("extend-{scheduling}"));
    let reference = reference(&dir, scheduling);
    let out = dir.join("run");
    let half = master(&run_to(&out, &dir.join("cache"), scheduling, "3000"));
    assert!(
        half.status.success(),
        "{}",
        String::from_utf8_lossy(&half.stderr)
    );
    assert!(out.join("summary.json").exists());
    let log_before = std::fs::read(out.join("log.dat")).unwrap();
    let smaller = resume_with(&out, &["--budget", "2000"]);
    assert!(!smaller.status.success());
    let stderr = String::from_utf8_lossy(&smaller.stderr);
    assert!(stderr.contains("can grow, not shrink"), "{stderr}");
    assert_eq!(std::fs::read(out.join("log.dat")).unwrap(), log_before);
    assert!(!out.join("changes.tsv").exists());

    let extended = resume_with(&out, &["--budget", "100000"]);
    assert!(
        extended.status.success(),
        "{}",
        String::from_utf8_lossy(&extended.stderr)
    );
    assert!(String::from_utf8_lossy(&extended.stdout).contains("100000 evaluations"));
    same_result(&reference, &out);
    let config = std::fs::read_to_string(out.join("config.toml")).unwrap();
    assert!(config.contains("budget = 100000"), "{config}");
    let changes = std::fs::read_to_string(out.join("changes.tsv")).unwrap();
    let lines: Vec<&str> = changes.lines().collect();
    assert_eq!(lines.len(), 2, "{changes}");
    let fields: Vec<&str> = lines[1].split('\t').collect();
    assert_eq!(fields[1..4], ["budget", "3000", "100000"], "{changes}");
    // It continued from a checkpoint at or just before the end of the first budget.
    let at: u64 = fields[4].parse().unwrap();
    assert!((2_900..=3_000).contains(&at), "{changes}");
    // The summary's rate is this session's: the evaluations since that checkpoint over its
    // wall time, not the whole map's.
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    let rate = summary["evaluations_per_second"].as_f64().unwrap();
    let wall = summary["wall_seconds_this_session"].as_f64().unwrap();
    let this_session = (100_000 - at) as f64;
    assert!(
        (rate * wall - this_session).abs() < 1e-6 * this_session,
        "{rate} evaluations/s over {wall} s is not the {this_session} evaluated in the session"
    );
}

#[test]
fn a_generational_map_extended_with_resume_budget_equals_one_built_to_it() {
    extend_then_compare("generational");
}

#[test]
fn a_pipelined_map_extended_with_resume_budget_equals_one_built_to_it() {
    extend_then_compare("pipelined");
}
