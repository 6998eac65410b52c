//! The stop signals (SIGTERM and Ctrl-C), for async binaries and for synchronous ones.

use std::sync::atomic::{AtomicBool, Ordering};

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
