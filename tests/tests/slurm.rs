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

/// Part C of REPRODUCTION.md as cluster jobs: the cluster command the report prints for the
/// maps that would decide claims 3 and 4, read from the report, cut to one map a size of 4,980
/// evaluations (past the 100-niche map's random phase, which ends at 4,692, into its offspring)
/// and three tasks a job, builds each map as a job of the batch script, and the maps equal the
/// ones the report's local `maps` command builds here at the same budget.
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
    // The words after `... maps runs/part-c`, the budget cut, one map a size, and the cluster's
    // three tasks a job (a master and two workers: its four slots run one job at a time).
    let cut = |line: &str| -> Vec<String> {
        let words: Vec<&str> = line.split_whitespace().skip(3).collect();
        let mut out = Vec::new();
        for (i, w) in words.iter().enumerate() {
            out.push(match *w {
                "200000" => "4980".to_string(),
                "--job-flag=--ntasks=N" => "--job-flag=--ntasks=3".to_string(),
                _ if i > 0 && words[i - 1] == "--repeats" => "1".to_string(),
                _ => w.to_string(),
            });
        }
        out
    };
    let find = |start: &str, what: &str| {
        part_c
            .lines()
            .find(|l| l.starts_with(start))
            .unwrap_or_else(|| panic!("Part C gives {what}"))
    };
    let local = cut(find("$E maps runs/part-c ", "its maps command"));
    let cluster_line = find(
        "gaitmap-experiments maps runs/part-c ",
        "its cluster command",
    );
    let mut on_slurm = cut(cluster_line);
    assert!(
        on_slurm.iter().any(|w| w == "4980") && on_slurm.contains(&"--launcher".to_string()),
        "the cluster command is cut and launches on Slurm: {cluster_line}"
    );
    let ntasks = on_slurm
        .iter()
        .position(|w| w == "--job-flag=--ntasks=3")
        .unwrap_or_else(|| panic!("the cluster command names its tasks a job: {cluster_line}"));
    on_slurm.insert(ntasks + 1, format!("--job-flag=--chdir={}", dir.display()));
    let experiments = binary("gaitmap-experiments");
    let bin = binary("gaitmap-master").parent().unwrap().to_path_buf();
    let build = |exp: &Path, words: &[String]| {
        let mut args: Vec<String> = vec!["maps".into(), exp.display().to_string()];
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
    build(&here, &local);
    let cluster = dir.join("cluster");
    let submitted = build(&cluster, &on_slurm);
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
