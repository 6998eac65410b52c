//! A command's result as an exit status, its error on one line.

use std::process::ExitCode;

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
