//! The gaitmap-adapt binary as a user runs it: real process, real arguments, real exit codes.

use std::process::{Command, Output};

fn run(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_gaitmap-adapt"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn text(bytes: &[u8]) -> String {
    String::from_utf8_lossy(bytes).into_owned()
}

#[test]
fn gait_prints_the_tripod_table() {
    let out = run(&["gait", "tripod"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), 1 + 6 * 240);
    assert!(lines[0].starts_with("leg,sample,time_s,phase,foot_x_m"));
    assert!(lines[1]
        .starts_with("1,0,0.000000,swing,0.085048,0.037500,-0.126000,0.415283,0.076256,-2.079887"));
}

#[test]
fn an_infeasible_genome_is_explained_with_status_3() {
    let genome = vec!["0.9"; 32].join(",");
    let out = run(&["gait", "--genome", &genome]);
    assert_eq!(out.status.code(), Some(3));
    let stderr = text(&out.stderr);
    assert!(
        stderr.starts_with("error: infeasible gait: leg 1, sample "),
        "{stderr}"
    );
    assert!(stderr.contains("out of reach"), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "one line: {stderr}");
}

#[test]
fn a_malformed_genome_names_the_gene() {
    let mut genes = vec!["0.5"; 32];
    genes[9] = "2";
    let out = run(&["gait", "--genome", &genes.join(",")]);
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        text(&out.stderr).trim(),
        "error: the genome is invalid: gene 9 (s of leg 2) is 2, outside [0, 1]"
    );
}

#[test]
fn eval_reports_json_for_a_damaged_tripod() {
    let out = run(&["eval", "tripod", "--failed-legs", "1,4", "--duration", "1"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).expect("JSON on stdout");
    assert_eq!(report["mode"], "damaged");
    assert_eq!(report["failed_legs"], serde_json::json!([1, 4]));
    assert_eq!(report["termination"], "completed");
    assert_eq!(report["descriptor"][0], 0.0);
    assert!(
        report["performance_m"].as_f64().unwrap().is_finite(),
        "{report}"
    );
    assert_eq!(
        report["descriptor"][3], 0.0,
        "leg 4 is locked off the ground"
    );
}

#[test]
fn eval_scenario_prints_a_row_per_combination() {
    let out = run(&["eval", "tripod", "--scenario", "S2", "--duration", "0.5"]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let stdout = text(&out.stdout);
    let rows: Vec<&str> = stdout.lines().skip(2).collect();
    let legs: Vec<&str> = rows
        .iter()
        .map(|r| r.split_whitespace().next().unwrap())
        .collect();
    assert_eq!(legs, ["1,4", "2,5", "3,6"]);
}

#[test]
fn eval_writes_a_trace_with_a_row_per_step() {
    let path = std::env::temp_dir().join(format!("gaitmap-trace-{}.csv", std::process::id()));
    let out = run(&[
        "eval",
        "tripod",
        "--duration",
        "0.25",
        "--trace",
        path.to_str().unwrap(),
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let trace = std::fs::read_to_string(&path).unwrap();
    assert_eq!(trace.lines().count(), 1 + 60);
    std::fs::remove_file(&path).unwrap();
}

#[test]
fn bad_flags_get_one_clear_line() {
    let out = run(&["eval", "tripod", "--failed-legs", "0"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(text(&out.stderr).contains("leg 0 does not exist: legs are numbered 1-6"));
    let out = run(&["eval", "tripod", "--duration", "0"]);
    assert!(!out.status.success());
    assert!(text(&out.stderr).contains("is not a duration in seconds"));
}
