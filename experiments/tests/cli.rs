//! The command line's refusals: one line that names the problem, and a failing exit status.

use std::process::Command;

fn run(args: &[&str]) -> (bool, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_gaitmap-experiments"))
        .args(args)
        .output()
        .expect("gaitmap-experiments runs");
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn missing_experiments_and_bad_gaits_are_named_in_one_line() {
    let dir = std::env::temp_dir().join(format!("gaitmap-exp-cli-{}", std::process::id()));
    let dir_s = dir.to_str().unwrap();
    for command in ["quality", "adapt", "stats", "figures"] {
        let (ok, stderr) = run(&[command, dir_s]);
        assert!(!ok, "{command}");
        assert_eq!(stderr.lines().count(), 1, "{command}: {stderr}");
        assert!(
            stderr.contains("has no maps/ directory"),
            "{command}: {stderr}"
        );
    }
    let (ok, stderr) = run(&["gait", "--genome", "0.5,0.5"]);
    assert!(!ok);
    assert!(
        stderr.starts_with("error: the genome is invalid"),
        "{stderr}"
    );
    let (ok, stderr) = run(&["gait", "tripod", "--duration", "0"]);
    assert!(!ok);
    assert!(stderr.contains("--duration is 0:"), "{stderr}");
}
