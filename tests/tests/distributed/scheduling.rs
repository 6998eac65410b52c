//! How many workers evaluate does not change the map.

use super::{finish, local_run, read, remote_master, run_flags, worker};
use gaitmap_e2e::{free_port, scratch, Process};

#[test]
fn three_workers_build_the_same_map_as_local_mode() {
    for scheduling in ["generational", "pipelined"] {
        let dir = scratch(&format!("three-workers-{scheduling}"));
        let flags = run_flags(
            "rastrigin",
            "200",
            "5000",
            "250",
            &["--scheduling", scheduling],
        );
        local_run(&dir, &flags);
        let port = free_port();
        let mut master = remote_master(&dir, &flags, port, "60");
        let _workers: Vec<Process> = (0..3)
            .map(|i| worker(&dir, port, &format!("w{i}")))
            .collect();
        finish(&mut master, &dir);
        assert_eq!(
            read(&dir.join("remote/archive_5000.dat")),
            read(&dir.join("local/archive_5000.dat")),
            "{scheduling}"
        );
        assert_eq!(
            read(&dir.join("remote/log.dat")),
            read(&dir.join("local/log.dat")),
            "{scheduling}"
        );
    }
}
