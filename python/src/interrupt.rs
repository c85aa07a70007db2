//! Long calls without the GIL, interruptible with Ctrl-C.
//!
//! The work runs on a scoped worker thread while the calling (main) thread,
//! the only one on which Python runs signal handlers, waits without the GIL
//! and takes it back every few milliseconds to check for signals. A signal
//! sets a flag; the work looks at the flag where the Rust API gives it a
//! chance (the explorer's progress report after each layer of regions, the
//! verifier between traces) and stops by unwinding with a [`Cancelled`]
//! payload, which the worker catches. The call then raises the signal's
//! exception (KeyboardInterrupt for Ctrl-C).

use std::panic::{self, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

/// How often the waiting thread checks for signals.
const POLL: Duration = Duration::from_millis(20);

/// The unwinding payload of a cancelled call.
pub struct Cancelled;

/// Shared between the waiting thread and the work.
#[derive(Default)]
pub struct Cancel {
    flag: AtomicBool,
}

impl Cancel {
    /// Stops the work (by unwinding) once a signal has been seen.
    pub fn checkpoint(&self) {
        if self.flag.load(Ordering::Relaxed) {
            panic::resume_unwind(Box::new(Cancelled));
        }
    }

    fn set(&self) {
        self.flag.store(true, Ordering::Relaxed);
    }
}

/// Runs `work` without the GIL on a worker thread; Ctrl-C (any signal whose
/// handler raises) cancels it at its next checkpoint.
pub fn run<T: Send>(py: Python<'_>, work: impl FnOnce(&Cancel) -> T + Send) -> PyResult<T> {
    let cancel = Cancel::default();
    let (result, signal) = py.detach(|| {
        std::thread::scope(|scope| {
            let (tx, rx) = mpsc::channel();
            let cancel = &cancel;
            scope.spawn(move || {
                let outcome = panic::catch_unwind(AssertUnwindSafe(|| work(cancel)));
                // The receiver waits for this message; it cannot be gone.
                let _ = tx.send(outcome);
            });
            let mut signal: Option<PyErr> = None;
            loop {
                match rx.recv_timeout(POLL) {
                    Ok(outcome) => return (Some(outcome), signal),
                    Err(mpsc::RecvTimeoutError::Timeout) => {
                        if signal.is_none() {
                            if let Err(e) = Python::attach(|py| py.check_signals()) {
                                cancel.set();
                                signal = Some(e);
                            }
                        }
                    }
                    Err(mpsc::RecvTimeoutError::Disconnected) => return (None, signal),
                }
            }
        })
    });
    if let Some(e) = signal {
        return Err(e);
    }
    // A signal that came after the last poll still belongs to this call.
    py.check_signals()?;
    match result {
        Some(Ok(value)) => Ok(value),
        Some(Err(payload)) => {
            let text = payload
                .downcast_ref::<&str>()
                .map(|s| s.to_string())
                .or_else(|| payload.downcast_ref::<String>().cloned())
                .unwrap_or_else(|| "unknown panic".into());
            Err(PyRuntimeError::new_err(format!(
                "internal error in empc (please report): {text}"
            )))
        }
        None => Err(PyRuntimeError::new_err(
            "internal error in empc: the worker thread ended without a result",
        )),
    }
}
