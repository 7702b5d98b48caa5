//! Per-call time limits ([`crate::PluginOptions::call_timeout`]).
//!
//! A native call cannot be interrupted in-process: there is no safe way to stop a thread
//! that runs a plugin's code. So a limited call runs on a worker thread of its own while
//! the caller waits at most the limit. On time-out the caller gets an error and the
//! worker is *abandoned*: it still runs to completion (or forever) in the background,
//! with everything it was handed moved into it, so nothing it touches is freed under it.
//! The attachment whose call was abandoned then refuses every further call, never calls
//! `destroy`, and keeps its library loaded until the process exits: the abandoned call
//! may still be using the context and the library's code.

use crate::crash::CallReport;
use std::sync::mpsc;
use std::time::Duration;

/// Moves a value that holds raw pointers to the worker thread.
struct AssertSend<T>(T);

// SAFETY: `run_limited`'s contract: the caller promises the value may be used on another
// thread (the plugin's context and the buffers it points into stay alive, and concurrent
// use is excluded by the caller's lock or allowed by the plugin's thread-safety flag).
unsafe impl<T> Send for AssertSend<T> {}

impl<T> AssertSend<T> {
    /// A method, not field access, so that closures capture the whole wrapper (edition
    /// 2021+ closures would otherwise capture the non-`Send` field alone).
    fn into_inner(self) -> T {
        self.0
    }
}

/// Why a limited call returned no value.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Late {
    /// The limit passed; the call was abandoned and may still be running.
    TimedOut,
    /// The worker thread could not be started, or ended without an answer (it panicked
    /// on the host side of the call).
    Lost,
}

/// Run `body`, a call into a plugin, with a time limit: inline when `limit` is `None`,
/// otherwise on a worker thread that is abandoned when the limit passes. Either way the
/// call runs under `report` (crate::crash), on the thread that makes it, so a crash in it
/// is reported with the plugin's name and the call.
///
/// # Safety
/// Everything `body` captures must stay valid for as long as `body` may run, even after
/// this function has returned [`Late::TimedOut`], and must be usable from another thread.
pub(crate) unsafe fn run_limited<T: 'static>(
    limit: Option<Duration>,
    report: CallReport,
    body: impl FnOnce() -> T + 'static,
) -> Result<T, Late> {
    let Some(limit) = limit else {
        return Ok(report.during(body));
    };
    let (sender, receiver) = mpsc::sync_channel(1);
    let body = AssertSend(body);
    let worker = std::thread::Builder::new()
        .name("tmpnav-plugin-call".to_owned())
        .spawn(move || {
            let body = body.into_inner();
            // The receiver is gone when the call was abandoned; the answer (and whatever
            // buffers it holds) is then leaked with it, which is the price of abandoning.
            let _ = sender.send(AssertSend(report.during(body)));
        });
    if worker.is_err() {
        return Err(Late::Lost);
    }
    match receiver.recv_timeout(limit) {
        Ok(value) => Ok(value.into_inner()),
        Err(mpsc::RecvTimeoutError::Timeout) => Err(Late::TimedOut),
        Err(mpsc::RecvTimeoutError::Disconnected) => Err(Late::Lost),
    }
}
