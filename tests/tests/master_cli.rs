//! `gaitmap-master` as a user runs it: real processes, real run directories, reference formats.

use gaitmap_common::qd::cvt::Centroids;
use gaitmap_common::qd::map_file::TextMap;
use gaitmap_common::qd::quality::parse_log;
use gaitmap_e2e::{binary, scratch, succeeded};
use std::path::Path;
use std::process::{Command, Output};

fn master(args: &[&str]) -> Output {
    Command::new(binary("gaitmap-master"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

fn check_run_dir(
    dir: &Path,
    niches: usize,
    dim: usize,
    genome_len: usize,
    generations: usize,
    final_evals: u64,
) {
    let centroids = Centroids::load(&dir.join(format!("centroids_{niches}_{dim}.dat"))).unwrap();
    assert_eq!((centroids.len(), centroids.dim), (niches, dim));
    let log = parse_log(
        &std::fs::read_to_string(dir.join("log.dat")).unwrap(),
        "log",
    )
    .unwrap();
    assert_eq!(log.len(), generations);
    assert_eq!(log.last().unwrap().evaluations, final_evals);
    let map = TextMap::load(&dir.join(format!("archive_{final_evals}.dat")), dim).unwrap();
    assert_eq!(map.genome_len, genome_len);
    assert_eq!(map.elites.len(), log.last().unwrap().archive_size);
    // Every centroid column of the map is one of the run's centroids.
    for c in &map.centroids {
        let niche = centroids.niche_of(c);
        assert_eq!(centroids.centroid(niche), c.as_slice());
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["evaluations"], final_evals);
    let config = std::fs::read_to_string(dir.join("config.toml")).unwrap();
    assert!(config.contains(&format!("niches = {niches}")), "{config}");
}

#[test]
fn an_analytic_run_leaves_a_complete_run_directory() {
    let dir = scratch("rastrigin");
    // A 100-niche Rastrigin run of `budget` evaluations into dir/`name`, with `extra` flags.
    let run = |name: &str, budget: &str, extra: &[&str]| {
        let (out, cache) = (dir.join(name), dir.join("cache"));
        let mut args = vec![
            "run",
            "--task",
            "rastrigin",
            "--niches",
            "100",
            "--budget",
            budget,
        ];
        args.extend_from_slice(extra);
        args.extend(["--out", out.to_str().unwrap()]);
        args.extend(["--cvt-cache", cache.to_str().unwrap()]);
        master(&args)
    };
    let out = run("run", "2000", &["--batch-size", "100"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert!(
        text(&out.stdout).contains("2000 evaluations"),
        "{}",
        text(&out.stdout)
    );
    // Without --http the live page is served on loopback, on a port the system chose.
    assert!(
        text(&out.stdout).contains("live map page: http://127.0.0.1:"),
        "{}",
        text(&out.stdout)
    );
    check_run_dir(&dir.join("run"), 100, 6, 32, 20, 2000);
    let quiet = run("quiet", "200", &["--no-http"]);
    assert!(quiet.status.success(), "{}", text(&quiet.stderr));
    assert!(!text(&quiet.stdout).contains("live map page"));
    // The quick preset dumps every 2,000 evaluations: only the final dump exists here.
    assert!(dir.join("run/archive_2000.dat").exists());

    // More niches and a larger budget than the preset's: its dump period of 2,000 is fitted
    // to the run (at most 10 dumps before the final one, none before 2 evaluations a niche).
    // A Rastrigin run of the quick preset into dir/`name` with `flags`.
    let run_with = |name: &str, flags: &[&str]| {
        let (out, cache) = (dir.join(name), dir.join("cache"));
        let mut args = vec!["run", "--task", "rastrigin", "--no-http"];
        args.extend_from_slice(flags);
        args.extend(["--out", out.to_str().unwrap()]);
        args.extend(["--cvt-cache", cache.to_str().unwrap()]);
        master(&args)
    };
    let big = run_with(
        "big",
        &[
            "--niches",
            "3000",
            "--budget",
            "30000",
            "--batch-size",
            "500",
        ],
    );
    assert!(big.status.success(), "{}", text(&big.stderr));
    let config = std::fs::read_to_string(dir.join("big/config.toml")).unwrap();
    assert!(config.contains("dump_period = 10000"), "{config}");
    let mut dumps: Vec<String> = std::fs::read_dir(dir.join("big"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("archive_"))
        .collect();
    dumps.sort();
    assert_eq!(
        dumps,
        [
            "archive_10000.dat",
            "archive_20000.dat",
            "archive_30000.dat"
        ]
    );
    // Given, it is kept as given.
    let given = run_with(
        "given",
        &[
            "--niches",
            "3000",
            "--budget",
            "3000",
            "--dump-period",
            "1000",
        ],
    );
    assert!(given.status.success(), "{}", text(&given.stderr));
    let config = std::fs::read_to_string(dir.join("given/config.toml")).unwrap();
    assert!(config.contains("dump_period = 1000"), "{config}");

    // The same directory is not overwritten.
    let again = run("run", "2000", &[]);
    assert!(!again.status.success());
    assert!(
        text(&again.stderr).contains("already holds a run"),
        "{}",
        text(&again.stderr)
    );
}

#[test]
fn a_short_simulated_map_builds_from_one_command() {
    let dir = scratch("hexapod");
    let out = master(&[
        "run",
        "--niches",
        "40",
        "--budget",
        "3000",
        "--batch-size",
        "500",
        "--duration",
        "0.5",
        "--out",
        dir.join("run").to_str().unwrap(),
        "--cvt-cache",
        dir.join("cache").to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    check_run_dir(&dir.join("run"), 40, 6, 32, 6, 3000);
    // The closing lines put the best gait beside the tripod's speed.
    assert!(
        text(&out.stdout).contains("the paper's hand-made tripod walks 0.283 m/s"),
        "{}",
        text(&out.stdout)
    );
}

#[test]
fn the_paper_presets_are_named_as_documented() {
    let help = master(&["run", "--help"]);
    let usage = text(&help.stdout);
    assert!(
        usage.contains("paper-20k") && usage.contains("paper-40k"),
        "{usage}"
    );
    // clap reads `{n}` in help text as a line break: the files are named with capitals.
    assert!(
        usage.contains("archive_N.dat dumps") && usage.contains("centroids_K_DIM.dat"),
        "{usage}"
    );
    // `resume` takes its settings from the run's config.toml: no preset is a default there.
    let resume = text(&master(&["resume", "--help"]).stdout);
    assert!(resume.contains("its config.toml decides"), "{resume}");
    assert!(!resume.contains("[default: quick]"), "{resume}");
    assert!(resume.contains("the run is extended to it"), "{resume}");
    let bad = master(&["run", "--preset", "paper-30k"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        text(&bad.stderr).contains("possible values: quick, paper-20k, paper-40k"),
        "{}",
        text(&bad.stderr)
    );
}

#[test]
fn quality_and_progress_turn_runs_into_csv() {
    let dir = scratch("quality");
    let cache = dir.join("cache");
    for seed in ["1", "2"] {
        let out = master(&[
            "run",
            "--task",
            "arm",
            "--niches",
            "50",
            "--budget",
            "1000",
            "--batch-size",
            "100",
            "--seed",
            seed,
            "--out",
            dir.join(seed).to_str().unwrap(),
            "--cvt-cache",
            cache.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{}", text(&out.stderr));
    }
    let out = master(&[
        "quality",
        "--centroids",
        dir.join("1/centroids_50_2.dat").to_str().unwrap(),
        dir.join("1/archive_1000.dat").to_str().unwrap(),
        dir.join("2/archive_1000.dat").to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let csv = text(&out.stdout);
    assert!(
        csv.starts_with("map,global_performance,global_reliability,precision,coverage,qd_score\n")
    );
    assert_eq!(csv.lines().count(), 3);
    let out = master(&[
        "progress",
        "--niches",
        "50",
        dir.join("1/log.dat").to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    assert_eq!(text(&out.stdout).lines().count(), 11);
    let missing = master(&["progress", "--niches", "50", "/nonexistent/log.dat"]);
    assert_eq!(text(&missing.stderr).lines().count(), 1);
    assert!(text(&missing.stderr).starts_with("error: cannot read the log /nonexistent/log.dat"));
}

#[test]
fn a_maps_offspring_are_bred_and_evaluated_as_files() {
    let dir = scratch("offspring");
    let map =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../common/tests/data/pymap_elites_archive.dat");
    let children = dir.join("children.csv");
    let bred = |seed: &str, out: &Path| {
        let args = [
            "offspring",
            map.to_str().unwrap(),
            "--count",
            "12",
            "--seed",
            seed,
            "--out",
        ];
        succeeded(&master(&[&args[..], &[out.to_str().unwrap()]].concat()))
    };
    bred("4", &children);
    let text_of = |p: &Path| std::fs::read_to_string(p).unwrap();
    let genomes: Vec<Vec<f64>> = text_of(&children)
        .lines()
        .map(|l| l.split(',').map(|g| g.parse().unwrap()).collect())
        .collect();
    assert_eq!(genomes.len(), 12);
    assert!(genomes
        .iter()
        .all(|g| g.len() == 32 && g.iter().all(|x| (0.0..=1.0).contains(x))));
    let again = dir.join("again.csv");
    bred("4", &again);
    assert_eq!(
        text_of(&children),
        text_of(&again),
        "the seed fixes the children"
    );
    bred("5", &again);
    assert_ne!(text_of(&children), text_of(&again));

    let adapt = |args: &[&str]| {
        Command::new(binary("gaitmap-adapt"))
            .args(args)
            .output()
            .expect("the binary runs")
    };
    let out = adapt(&["batch", children.to_str().unwrap(), "--threads", "2"]);
    let lines: Vec<serde_json::Value> = succeeded(&out)
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(lines.len(), 12);
    for (i, line) in lines.iter().enumerate() {
        assert_eq!(line["line"], i + 1);
        let outcome = line["outcome"].as_str().unwrap();
        assert!(
            ["completed", "collided", "infeasible"].contains(&outcome),
            "{line}"
        );
        assert_eq!(line["step"].is_null(), outcome != "collided", "{line}");
    }

    let bad = dir.join("bad.csv");
    std::fs::write(
        &bad,
        format!("{}\n0.5,0.5\n", text_of(&children).lines().next().unwrap()),
    )
    .unwrap();
    let out = adapt(&["batch", bad.to_str().unwrap()]);
    assert!(!out.status.success());
    let stderr = text(&out.stderr);
    assert!(stderr.contains("line 2: not a genome"), "{stderr}");
    let empty = dir.join("empty.dat");
    std::fs::write(&empty, "").unwrap();
    let out = master(&["offspring", empty.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(
        text(&out.stderr).contains("holds no elite"),
        "{}",
        text(&out.stderr)
    );
}
