//! The open-file limit a master serving many workers needs: every worker holds one connection,
//! so a thousand workers need a thousand descriptors and the usual soft limit of 1,024 is too
//! low. The soft limit is raised to the hard one when the master starts serving (any process may
//! do that); above the hard limit only an administrator can help, so the log says what to set.

/// Descriptors the master needs beside its workers' connections (files, the HTTP endpoint).
const RESERVED: u64 = 64;

/// Raises the soft open-file limit to the hard limit and logs how many workers it allows.
// rlim_t is u64 on Linux but not on every Unix: the casts are kept.
#[allow(clippy::unnecessary_cast)]
pub fn raise_open_file_limit() {
    #[cfg(unix)]
    {
        let mut limit = libc::rlimit {
            rlim_cur: 0,
            rlim_max: 0,
        };
        // SAFETY: getrlimit and setrlimit only read and write the struct passed to them.
        if unsafe { libc::getrlimit(libc::RLIMIT_NOFILE, &mut limit) } != 0 {
            return;
        }
        let before = limit.rlim_cur;
        if limit.rlim_cur < limit.rlim_max {
            let raised = libc::rlimit {
                rlim_cur: limit.rlim_max,
                rlim_max: limit.rlim_max,
            };
            // SAFETY: as above.
            if unsafe { libc::setrlimit(libc::RLIMIT_NOFILE, &raised) } == 0 {
                limit = raised;
            }
        }
        let workers = (limit.rlim_cur as u64).saturating_sub(RESERVED);
        if limit.rlim_cur != before {
            tracing::info!(
                from = before as u64,
                to = limit.rlim_cur as u64,
                "raised the open-file limit"
            );
        }
        if workers < 4096 {
            tracing::warn!(
                limit = limit.rlim_cur as u64,
                workers,
                "the open-file limit allows about this many workers; for more, raise the hard \
                 limit (ulimit -Hn, LimitNOFILE= in a systemd unit, or nofile in \
                 /etc/security/limits.conf)"
            );
        }
    }
}
