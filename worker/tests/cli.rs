//! The worker's command line: an unreachable master is a one-line error, not a hang or a panic.

use std::process::Command;

#[test]
fn an_unreachable_master_is_reported_in_one_line() {
    let out = Command::new(env!("CARGO_BIN_EXE_gaitmap-worker"))
        .args(["--master", "http://127.0.0.1:9", "--give-up-after", "1"])
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    let last = stderr.lines().last().unwrap_or_default();
    assert!(
        last.starts_with("error: cannot reach the master at http://127.0.0.1:9"),
        "{stderr}"
    );
}
