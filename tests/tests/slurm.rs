//! The Slurm batch script on a real one-node Slurm cluster (`deploy/slurm/local-cluster.sh`
//! starts one; `.ci/run` does so before running this test): a master and two workers as three
//! tasks of one job, interrupted by the signal Slurm sends before the wall time (or killed
//! outright before its first checkpoint), requeued by the script, resumed, and finished with the
//! archive an uninterrupted local run produces.
//!
//! Ignored by plain `cargo test` (it needs the cluster and root); run it with
//! `cargo test --workspace --release --test slurm -- --ignored --test-threads 1` (one job at a
//! time: the cluster's four slots hold one three-task job).

use gaitmap_e2e::{binary, free_port, scratch};
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

const RUN_FLAGS: [&str; 10] = [
    "--task",
    "rastrigin",
    "--niches",
    "200",
    "--budget",
    "300000",
    "--batch-size",
    "100",
    "--dump-period",
    "1000000",
];

fn command(program: &str, args: &[&str]) -> String {
    let out = Command::new(program)
        .args(args)
        .output()
        .unwrap_or_else(|e| panic!("{program}: {e}"));
    assert!(
        out.status.success(),
        "{program} {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn job_state(job: &str) -> String {
    command("squeue", &["-h", "-j", job, "-o", "%T"])
        .trim()
        .to_string()
}

fn wait_for(what: &str, timeout: Duration, mut done: impl FnMut() -> bool) {
    let start = Instant::now();
    while !done() {
        assert!(start.elapsed() < timeout, "timed out waiting for {what}");
        std::thread::sleep(Duration::from_millis(200));
    }
}

fn log_lines(run: &Path) -> usize {
    std::fs::read_to_string(run.join("log.dat")).map_or(0, |t| t.lines().count())
}

/// The uninterrupted local run every Slurm run must end equal to.
fn reference(dir: &Path) -> PathBuf {
    let reference = dir.join("reference");
    let cache = dir.join("cache");
    let mut args = vec![
        "run",
        "--out",
        reference.to_str().unwrap(),
        "--cvt-cache",
        cache.to_str().unwrap(),
    ];
    args.extend(RUN_FLAGS);
    command(binary("gaitmap-master").to_str().unwrap(), &args);
    reference
}

/// Submits the batch script for `run` with a checkpoint every `checkpoint_seconds`; the job id.
fn submit(dir: &Path, run: &Path, checkpoint_seconds: &str) -> String {
    let cache = dir.join("cache");
    let script = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../deploy/slurm/gaitmap.sbatch");
    let bin = binary("gaitmap-master").parent().unwrap().to_path_buf();
    let mut sbatch = vec![
        "--parsable",
        "--chdir",
        dir.to_str().unwrap(),
        script.to_str().unwrap(),
        run.to_str().unwrap(),
        "--cvt-cache",
        cache.to_str().unwrap(),
    ];
    sbatch.extend(RUN_FLAGS);
    let port = free_port().to_string();
    let out = Command::new("sbatch")
        .args(&sbatch)
        .env("GAITMAP_BIN", &bin)
        .env("GAITMAP_PORT", &port)
        .env("GAITMAP_CHECKPOINT_SECONDS", checkpoint_seconds)
        .output()
        .expect("sbatch runs");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

/// Waits for `job` to be requeued and to finish, and returns its batch log.
fn requeued_and_finished(dir: &Path, run: &Path, job: &str) -> String {
    wait_for("the requeue", Duration::from_secs(60), || {
        job_state(job) == "PENDING"
    });
    assert!(log_lines(run) < 3000, "the run ended before it was stopped");
    // Slurm holds a requeued job back until its old credential expires (cred_expire, 10 s in
    // deploy/slurm/local-cluster.sh), then starts it again.
    wait_for("the job to finish", Duration::from_secs(300), || {
        run.join("summary.json").exists() && job_state(job).is_empty()
    });
    let batch_log = std::fs::read_to_string(dir.join(format!("gaitmap-{job}.out"))).unwrap();
    assert!(batch_log.contains("(restart 1): resuming"), "{batch_log}");
    assert!(batch_log.contains("finished"), "{batch_log}");
    batch_log
}

fn same_map(run: &Path, reference: &Path) {
    for file in ["archive_300000.dat", "log.dat"] {
        assert_eq!(
            std::fs::read(run.join(file)).unwrap(),
            std::fs::read(reference.join(file)).unwrap(),
            "{file} differs from the uninterrupted run"
        );
    }
}

#[test]
#[ignore = "needs a running Slurm cluster: deploy/slurm/local-cluster.sh"]
fn the_slurm_script_survives_a_wall_time_signal_by_requeue_and_resume() {
    let dir = scratch("slurm");
    let reference = reference(&dir);
    let run = dir.join("run");
    let job = submit(&dir, &run, "0");
    // Mid-run, the signal Slurm sends before the wall time (--signal=TERM@300).
    wait_for("the run to get going", Duration::from_secs(180), || {
        log_lines(&run) >= 300
    });
    command("scancel", &["--signal=TERM", &job]);
    let batch_log = requeued_and_finished(&dir, &run, &job);
    assert!(batch_log.contains("requeueing to resume"), "{batch_log}");
    let logs = dir.join("run.logs");
    for task in 0..3 {
        assert!(
            logs.join(format!("{job}-task{task}.log")).exists(),
            "task {task} has its log"
        );
    }
    let master_log = std::fs::read_to_string(logs.join(format!("{job}-task0.log"))).unwrap();
    assert!(
        master_log.contains("interrupted: the map so far is"),
        "{master_log}"
    );
    same_map(&run, &reference);
}

#[test]
#[ignore = "needs a running Slurm cluster: deploy/slurm/local-cluster.sh"]
fn a_job_killed_before_its_first_checkpoint_is_requeued_and_starts_again() {
    let dir = scratch("slurm-no-checkpoint");
    let reference = reference(&dir);
    let run = dir.join("run");
    // No checkpoint before the end; the job step killed outright mid-run, as a lost node is.
    let job = submit(&dir, &run, "100000");
    wait_for("the run to get going", Duration::from_secs(180), || {
        log_lines(&run) >= 300
    });
    command("scancel", &["--signal=KILL", &format!("{job}.0")]);
    let batch_log = requeued_and_finished(&dir, &run, &job);
    assert!(
        batch_log.contains("stopped before its first checkpoint")
            && batch_log.contains("requeueing to start it again"),
        "{batch_log}"
    );
    let master_log =
        std::fs::read_to_string(dir.join("run.logs").join(format!("{job}-task0.log"))).unwrap();
    assert!(
        master_log.contains("has no checkpoint to continue from: the run starts again"),
        "{master_log}"
    );
    same_map(&run, &reference);
}

/// Part C of REPRODUCTION.md as cluster jobs: its `gaitmap-experiments maps` command, read from
/// the report, with its budget cut to 4,980 evaluations (past the 100-niche map's random phase,
/// which ends at 4,692, into its offspring) and `--launcher slurm`, builds each map as a job of
/// the batch script, and the maps equal the ones the same command builds here.
#[test]
#[ignore = "needs a running Slurm cluster: deploy/slurm/local-cluster.sh"]
fn part_c_maps_build_as_slurm_jobs_as_they_build_here() {
    let dir = scratch("slurm-part-c");
    let report = std::fs::read_to_string(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../REPRODUCTION.md"),
    )
    .unwrap();
    let part_c = &report[report
        .find("## Part C")
        .expect("REPRODUCTION.md has a Part C")..];
    let line = part_c
        .lines()
        .find(|l| l.starts_with("$E maps runs/part-c "))
        .expect("Part C gives its maps command");
    let words: Vec<String> = line
        .split_whitespace()
        .skip(3)
        .map(|w| {
            if w == "200000" {
                "4980".into()
            } else {
                w.to_string()
            }
        })
        .collect();
    assert!(
        words.iter().any(|w| w == "4980"),
        "the budget is cut: {line}"
    );
    let experiments = binary("gaitmap-experiments");
    let bin = binary("gaitmap-master").parent().unwrap().to_path_buf();
    let build = |exp: &Path, launcher: &[&str]| {
        let mut args: Vec<String> = vec!["maps".into(), exp.display().to_string()];
        args.extend(launcher.iter().map(|s| s.to_string()));
        args.extend(words.iter().cloned());
        // From the checkout, where the launcher finds deploy/slurm/gaitmap.sbatch.
        let out = Command::new(&experiments)
            .args(&args)
            .current_dir(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join(".."))
            .env("GAITMAP_BIN", &bin)
            .output()
            .unwrap();
        assert!(
            out.status.success(),
            "{args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        String::from_utf8_lossy(&out.stdout).into_owned()
    };
    let here = dir.join("here");
    build(&here, &[]);
    let cluster = dir.join("cluster");
    // Three tasks a job (a master and two workers): the cluster's four slots run one at a time.
    let chdir = format!("--job-flag=--chdir={}", dir.display());
    let submitted = build(
        &cluster,
        &["--launcher", "slurm", "--job-flag=--ntasks=3", &chdir],
    );
    let maps = ["100-seed1", "200-seed1"];
    wait_for("both jobs to finish", Duration::from_secs(600), || {
        maps.iter()
            .all(|m| cluster.join("maps").join(m).join("summary.json").exists())
            && command("squeue", &["-h", "-o", "%i"]).trim().is_empty()
    });
    for map in maps {
        let archive = "archive_4980.dat";
        assert_eq!(
            std::fs::read(cluster.join("maps").join(map).join(archive)).unwrap(),
            std::fs::read(here.join("maps").join(map).join(archive)).unwrap(),
            "{map}: the Slurm job's map differs from the one built here ({submitted})"
        );
    }
}
