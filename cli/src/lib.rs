//! The plumbing every gaitmap binary shares, written once: logging to standard error, the stop
//! signals (SIGTERM and Ctrl-C), the core count, clap parsers for durations, and turning a
//! command's result into an exit status with a one-line error.

#![warn(missing_docs)]

use std::process::ExitCode;
use std::sync::atomic::{AtomicBool, Ordering};

/// Logs to standard error at `info` (or as `RUST_LOG` says), as JSON lines when `json`, with
/// colours only on a terminal.
pub fn init_logging(json: bool) {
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

/// The threads to use: `requested`, else every core the process may run on; at least 1.
pub fn threads(requested: Option<usize>) -> usize {
    requested
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1)
}

/// A clap value parser for a positive, finite number of seconds.
pub fn positive_seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(s) if s.is_finite() && s > 0.0 => Ok(s),
        _ => Err(format!("{text:?} is not a positive number of seconds")),
    }
}

/// A clap value parser for a finite number of seconds, 0 allowed.
pub fn non_negative_seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(s) if s.is_finite() && s >= 0.0 => Ok(s),
        _ => Err(format!("{text:?} is not a number of seconds (0 or more)")),
    }
}

/// Resolves at the first SIGTERM or Ctrl-C (for binaries that already run a tokio runtime).
pub async fn stop_signal() {
    let ctrl_c = tokio::signal::ctrl_c();
    let mut term = match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
        Ok(term) => term,
        Err(_) => return ctrl_c.await.unwrap_or(()),
    };
    tokio::select! {
        _ = ctrl_c => {}
        _ = term.recv() => {}
    }
}

/// Raises `flag` at the first SIGTERM or Ctrl-C, from a thread of its own (for binaries whose
/// work is synchronous and polls the flag at safe points).
pub fn raise_on_stop_signal(flag: &'static AtomicBool) {
    std::thread::spawn(move || {
        let Ok(runtime) = tokio::runtime::Builder::new_current_thread()
            .enable_all()
            .build()
        else {
            tracing::warn!("cannot watch for stop signals: SIGTERM and Ctrl-C will not checkpoint");
            return;
        };
        runtime.block_on(stop_signal());
        tracing::warn!("stop requested: finishing at the next safe point");
        flag.store(true, Ordering::SeqCst);
    });
}

/// The exit status of a command: success, or the error on one line of standard error and the
/// status `failure_status` picks for it (1 unless it says otherwise). An error from a reader that
/// stopped early (`| head`) is success.
pub fn exit_status(
    result: anyhow::Result<()>,
    failure_status: impl Fn(&anyhow::Error) -> Option<u8>,
) -> ExitCode {
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(err) if is_broken_pipe(&err) => ExitCode::SUCCESS,
        Err(err) => {
            eprintln!("error: {err:#}");
            failure_status(&err).map_or(ExitCode::FAILURE, ExitCode::from)
        }
    }
}

/// Whether the error is a closed standard output.
fn is_broken_pipe(err: &anyhow::Error) -> bool {
    err.chain().any(|cause| {
        cause
            .downcast_ref::<std::io::Error>()
            .is_some_and(|e| e.kind() == std::io::ErrorKind::BrokenPipe)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn seconds_parsers_accept_what_they_name_and_nothing_else() {
        assert_eq!(positive_seconds("2.5"), Ok(2.5));
        assert!(positive_seconds("0").is_err());
        assert!(positive_seconds("-1").is_err());
        assert!(positive_seconds("inf").is_err());
        assert!(positive_seconds("soon").is_err());
        assert_eq!(non_negative_seconds("0"), Ok(0.0));
        assert!(non_negative_seconds("-0.5").is_err());
        assert!(non_negative_seconds("NaN").is_err());
    }

    #[test]
    fn threads_is_what_was_asked_and_never_zero() {
        assert_eq!(threads(Some(3)), 3);
        assert_eq!(threads(Some(0)), 1);
        assert!(threads(None) >= 1);
    }

    #[test]
    fn a_closed_pipe_is_success_and_other_errors_pick_their_status() {
        let pipe = anyhow::Error::from(std::io::Error::from(std::io::ErrorKind::BrokenPipe));
        assert_eq!(exit_status(Err(pipe), |_| Some(9)), ExitCode::SUCCESS);
        assert_eq!(
            exit_status(Err(anyhow::anyhow!("bad")), |_| Some(3)),
            ExitCode::from(3)
        );
        assert_eq!(
            exit_status(Err(anyhow::anyhow!("bad")), |_| None),
            ExitCode::FAILURE
        );
        assert_eq!(exit_status(Ok(()), |_| Some(3)), ExitCode::SUCCESS);
    }
}
