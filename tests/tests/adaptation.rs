//! Adaptation sessions as a user runs them: `gaitmap-adapt run` against a map built by
//! `gaitmap-master`, read from the file and from a master serving it over gRPC; and a manual
//! session driven through a real pipe, quit and resumed.

use gaitmap_common::qd::cvt::Centroids;
use gaitmap_common::qd::map_file::TextMap;
use gaitmap_e2e::{binary, scratch, serve_map, succeeded};
use std::io::Write;
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::sync::Arc;

fn adapt(args: &[&str], stdin: &str) -> Output {
    let mut child = Command::new(binary("gaitmap-adapt"))
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("gaitmap-adapt starts");
    child
        .stdin
        .take()
        .expect("piped stdin")
        .write_all(stdin.as_bytes())
        .expect("the session reads its input");
    child.wait_with_output().expect("gaitmap-adapt ends")
}

fn json(out: &Output) -> serde_json::Value {
    serde_json::from_str(&succeeded(out)).expect("a JSON report")
}

/// A text map of 40 elites in the reference 45-column format, from a fixed generator.
fn write_small_map(path: &Path) {
    let mut state = 7u64;
    let mut next = || {
        state = state
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (state >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut text = String::new();
    for _ in 0..40 {
        let values: Vec<String> = std::iter::once(0.2 + 0.3 * next())
            .chain((0..44).map(|_| next()))
            .map(|v| v.to_string())
            .collect();
        text.push_str(&values.join(" "));
        text.push('\n');
    }
    std::fs::write(path, text).unwrap();
}

/// `eval --map --niche N` (and `--best`) walks the elite the map holds there: undamaged, with
/// the map's walk length, it measures the performance the map records for that niche.
fn replaying_a_niche_walks_as_the_map_says(map: &Path, centroids: &Path, dir: &Path) {
    let archive = TextMap::load(map, 6)
        .unwrap()
        .into_archive(Arc::new(Centroids::load(centroids).unwrap()));
    let map_arg = map.to_str().unwrap();
    let eval = |flags: &[&str]| {
        let mut args = vec!["eval", "--map", map_arg, "--duration", "1"];
        args.extend_from_slice(flags);
        adapt(&args, "")
    };
    // The filled niche with the highest number: numbered by line, another elite would walk.
    let niche = *archive.filled().iter().max().unwrap();
    let replay = dir.join("niche.html");
    let walked = json(&eval(&[
        "--niche",
        &niche.to_string(),
        "--replay",
        replay.to_str().unwrap(),
    ]));
    assert_eq!(
        walked["performance_m"].as_f64().unwrap(),
        archive.performance(niche as usize).unwrap(),
        "{walked}"
    );
    assert_eq!(walked["gait"], format!("niche {niche} of {map_arg}"));
    assert!(std::fs::metadata(&replay).unwrap().len() > 10_000);
    let best = json(&eval(&["--best"]));
    assert_eq!(best["performance_m"].as_f64().unwrap(), archive.stats().max);
    // An empty niche is named, with what the map does hold.
    let empty = (0..300u32).find(|n| !archive.filled().contains(n)).unwrap();
    let refused = eval(&["--niche", &empty.to_string()]);
    assert!(!refused.status.success());
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(
        stderr.contains(&format!("niche {empty} holds no elite")),
        "{stderr}"
    );
    let bare = eval(&[]);
    assert!(String::from_utf8_lossy(&bare.stderr).contains("--map needs --niche N"));
}

fn log_records(path: &Path) -> Vec<serde_json::Value> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect()
}

#[test]
fn a_manual_session_through_a_pipe_quits_resumes_and_ends_like_one_run_straight_through() {
    let dir = scratch("manual");
    let map = dir.join("map.dat");
    write_small_map(&map);
    let map_s = map.to_str().unwrap();
    let log = dir.join("session.jsonl");
    let log_s = log.to_str().unwrap();
    let start = [
        "run",
        "--map",
        map_s,
        "--failed-legs",
        "2",
        "--evaluator",
        "manual",
    ];

    // A bad number, two measured trials (one after a re-run), then a quit.
    let mut args = start.to_vec();
    args.extend(["--log", log_s]);
    let out = succeeded(&adapt(&args, "abc\n0.05\nr\n0.04\nq\n"));
    assert!(out.contains("\"abc\" is not a distance"), "{out}");
    assert!(out.contains("run it again"), "{out}");
    assert!(out.contains("firmware JSON: {"), "{out}");
    assert!(out.contains("(failed: keep it locked)"), "{out}");
    assert!(
        out.contains(&format!("gaitmap-adapt run --resume {log_s} --map {map_s}")),
        "{out}"
    );
    let records = log_records(&log);
    assert_eq!(records.len(), 3, "a header and two trials");
    assert_eq!(records[1]["measured_m"], 0.05);
    assert_eq!(records[2]["measured_m"], 0.04);

    // A crash mid-write left half a line: it is dropped, and the session resumes to its end.
    std::fs::OpenOptions::new()
        .append(true)
        .open(&log)
        .unwrap()
        .write_all(b"{\"record\":\"tri")
        .unwrap();
    let answers = "0.03\n".repeat(50);
    let resumed = adapt(
        &["run", "--resume", log_s, "--map", map_s, "--json"],
        &answers,
    );
    assert!(String::from_utf8_lossy(&resumed.stderr).contains("cut off mid-write"));
    let stdout = succeeded(&resumed);
    let report: serde_json::Value =
        serde_json::from_str(&stdout[stdout.find("\n{").expect("a JSON report") + 1..]).unwrap();
    let records = log_records(&log);
    assert_eq!(records.last().unwrap()["record"], "end");
    let trials = report["trials"].as_u64().unwrap() as usize;
    assert!(trials >= 3, "{report}");
    assert_eq!(records.len(), trials + 2);

    // The same answers in one go give the same session.
    let mut args = start.to_vec();
    let straight_log = dir.join("straight.jsonl");
    args.extend(["--log", straight_log.to_str().unwrap(), "--json"]);
    let straight = succeeded(&adapt(&args, &format!("0.05\n0.04\n{answers}")));
    let straight: serde_json::Value =
        serde_json::from_str(&straight[straight.find("\n{").unwrap() + 1..]).unwrap();
    assert_eq!(straight["all_trials"], report["all_trials"]);
    assert_eq!(straight["best"], report["best"]);

    // A finished session is not resumed, and another map is refused.
    let again = adapt(&["run", "--resume", log_s, "--map", map_s], "");
    assert!(!again.status.success());
    assert!(String::from_utf8_lossy(&again.stderr).contains("already finished"));
    let other = dir.join("other.dat");
    write_small_map(&other);
    std::fs::write(
        &other,
        std::fs::read_to_string(&other)
            .unwrap()
            .replacen('0', "1", 1),
    )
    .unwrap();
    let half = dir.join("half.jsonl");
    let mut args = start.to_vec();
    args.extend(["--log", half.to_str().unwrap()]);
    succeeded(&adapt(&args, "q\n"));
    let refused = adapt(
        &[
            "run",
            "--resume",
            half.to_str().unwrap(),
            "--map",
            other.to_str().unwrap(),
        ],
        "",
    );
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(stderr.contains("recorded against another map"), "{stderr}");
}

/// With the engine's small map, simulated adaptation to a failed leg 4 finds a gait faster
/// than the tripod; the same session reading the map from a master gives the same result.
///
/// To keep the test to about a minute, the map is built (and the trials run) with 1-s walks.
#[test]
fn adaptation_beats_the_tripod_and_reads_the_map_from_a_master() {
    let dir = scratch("adapt-sim");
    let out = dir.join("map");
    let cache = dir.join("cache");
    let built = Command::new(binary("gaitmap-master"))
        .args([
            "run",
            "--niches",
            "300",
            "--budget",
            "8000",
            "--batch-size",
            "200",
            "--duration",
            "1",
            "--out",
            out.to_str().unwrap(),
            "--cvt-cache",
            cache.to_str().unwrap(),
        ])
        .output()
        .unwrap();
    succeeded(&built);
    let map = out.join("archive_8000.dat");
    replaying_a_niche_walks_as_the_map_says(&map, &out.join("centroids_300_6.dat"), &dir);
    // Legs 1 and 4 (S2): the tripod walks nowhere, as in the paper, and a map's gait does.
    let session = ["run", "--failed-legs", "1,4", "--duration", "1", "--json"];
    let centroids = out.join("centroids_300_6.dat");
    let mut args = session.to_vec();
    args.extend([
        "--map",
        map.to_str().unwrap(),
        "--centroids",
        centroids.to_str().unwrap(),
    ]);
    let replay = dir.join("best.html");
    let mut with_replay = args.clone();
    with_replay.extend(["--replay", replay.to_str().unwrap()]);
    let local = json(&adapt(&with_replay, ""));
    // The replay is the best gait's 1-s walk under the session's damage: 240 steps of 19 links.
    let page = std::fs::read_to_string(&replay).expect("the replay was written");
    let data = page
        .split_once("const DATA = ")
        .and_then(|(_, rest)| rest.split_once(";\n"))
        .expect("the page holds its walk")
        .0;
    let data: serde_json::Value = serde_json::from_str(data).expect("the walk is JSON");
    assert_eq!(data["frames"].as_array().unwrap().len(), 240);
    assert_eq!(data["links"].as_array().unwrap().len(), 19);
    // Each link's shape, drawn by default: its hull as triangles over its vertices.
    let hulls = data["hulls"].as_array().unwrap();
    assert_eq!(hulls.len(), 19);
    for hull in hulls {
        let coordinates = hull["vertices"].as_array().unwrap().len();
        assert_eq!(coordinates % 3, 0, "{hull}");
        let triangles = hull["triangles"].as_array().unwrap();
        assert!(triangles.len() >= 4, "a solid has at least 4 faces: {hull}");
        assert!(triangles
            .iter()
            .flat_map(|t| t.as_array().unwrap())
            .all(|i| (i.as_u64().unwrap() as usize) < coordinates / 3));
    }
    assert_eq!(data["summary"]["failed_legs"], serde_json::json!([1, 4]));
    let title = format!("niche {},", local["best"]["niche"]);
    assert!(
        data["summary"]["title"]
            .as_str()
            .unwrap()
            .starts_with(&title),
        "{}",
        data["summary"]
    );
    let adapted = local["best"]["speed_m_per_s"].as_f64().unwrap();
    let tripod = local["tripod_speed_m_per_s"].as_f64().unwrap();
    assert!(
        adapted > tripod,
        "adapted {adapted} m/s, tripod {tripod} m/s: {local}"
    );
    // The report is consistent with its own trials: the best is the best measured, at the
    // trial number it names, and the stop reason holds.
    let trials = local["all_trials"].as_array().unwrap();
    assert_eq!(local["trials"].as_u64().unwrap() as usize, trials.len());
    let measured: Vec<f64> = trials
        .iter()
        .map(|t| t["measured"].as_f64().unwrap())
        .collect();
    let best = local["best"]["measured_m"].as_f64().unwrap();
    assert_eq!(best, measured.iter().cloned().fold(f64::MIN, f64::max));
    let at = local["best"]["trial"].as_u64().unwrap() as usize;
    assert_eq!(measured[at - 1], best, "{local}");
    assert_eq!(trials[at - 1]["niche"], local["best"]["niche"]);
    assert_eq!(
        adapted, best,
        "1-s trials: the speed is the distance per second"
    );
    match local["stop"]["reason"].as_str().unwrap() {
        "good-enough" => {
            assert_eq!(local["stop"]["best"].as_f64().unwrap(), best);
            assert!(
                best >= local["stop"]["threshold"].as_f64().unwrap(),
                "{local}"
            );
        }
        "already-tried" => assert!(
            trials.iter().any(|t| t["niche"] == local["stop"]["niche"]),
            "{local}"
        ),
        "trial-limit" => assert_eq!(
            local["stop"]["limit"].as_u64().unwrap() as usize,
            trials.len()
        ),
        other => panic!("unknown stop reason {other}: {local}"),
    }

    let (_server, port, _) = serve_map(&map, &centroids, false, &dir.join("serve.log"));
    let url = format!("http://127.0.0.1:{port}");
    let mut args = session.to_vec();
    args.extend(["--master", &url]);
    let remote = json(&adapt(&args, ""));
    assert_eq!(remote["best"], local["best"]);
    assert_eq!(remote["all_trials"], local["all_trials"]);
}
