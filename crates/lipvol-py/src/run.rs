//! Running core work with the GIL released, without losing Ctrl-C.
//!
//! The work runs on a helper thread (which fans out over all cores through rayon); the
//! calling thread releases the GIL and waits for it, waking every [`POLL`] to take the GIL
//! briefly and run `PyErr_CheckSignals`. When a signal handler raises (Ctrl-C raises
//! `KeyboardInterrupt`):
//! - [`run_cancellable`] sets the work's cancel flag, waits for the work to stop (the core
//!   checks the flag between tiles and ray chunks and returns `Error::Interrupted`), and
//!   returns the handler's exception. Nothing half-done is returned or kept.
//! - [`run_detached`] (for work the core cannot cancel: hierarchy builds, file reads)
//!   returns the exception at once and lets the helper thread run to its end in the
//!   background, where its result is dropped.
//!
//! Signal handlers only run on the main thread; elsewhere the poll is a no-op and the call
//! simply waits.

use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, RecvTimeoutError};
use std::time::{Duration, Instant};

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

/// How often a waiting call checks for signals.
pub const POLL: Duration = Duration::from_millis(50);

/// Runs `work(cancel)` on a helper thread with the GIL released. `work` must honour the
/// flag (stop soon after it turns true) and return `Err(e)` as it likes; errors are turned
/// into Python exceptions by `to_py`.
pub fn run_cancellable<R, E>(
    py: Python<'_>,
    work: impl FnOnce(&AtomicBool) -> Result<R, E> + Send,
    to_py: impl FnOnce(E) -> PyErr,
) -> PyResult<R>
where
    R: Send,
    E: Send,
{
    let cancel = AtomicBool::new(false);
    let (outcome, signal) = py.detach(|| {
        std::thread::scope(|s| {
            let (tx, rx) = mpsc::channel::<()>();
            let cancel = &cancel;
            let handle = std::thread::Builder::new()
                .name("lipvol-work".into())
                .spawn_scoped(s, move || {
                    let out = work(cancel);
                    let _ = tx.send(());
                    out
                });
            let handle = match handle {
                Ok(h) => h,
                Err(e) => return (Err(Failure::Spawn(e.to_string())), None),
            };
            // After a signal, the work sees the cancel flag and stops within a tile; the
            // join below waits for that, so nothing runs on after the call returns.
            let signal = match wait(&rx, || cancel.store(true, Ordering::Relaxed)) {
                Waited::Signal(e) => Some(e),
                Waited::Done(()) | Waited::Gone => None,
            };
            let outcome = handle.join().map_err(|p| Failure::Panic(panic_message(&p)));
            (outcome, signal)
        })
    });
    // A signal handler's exception wins over whatever the cancelled work returned.
    if let Some(e) = signal {
        return Err(e);
    }
    match outcome {
        Ok(Ok(r)) => Ok(r),
        Ok(Err(e)) => Err(to_py(e)),
        Err(f) => Err(f.into_py()),
    }
}

/// Runs `work` on a helper thread with the GIL released; a signal handler's exception is
/// returned at once, leaving the work to finish in the background (its result dropped).
pub fn run_detached<R, E>(
    py: Python<'_>,
    work: impl FnOnce() -> Result<R, E> + Send + 'static,
    to_py: impl FnOnce(E) -> PyErr,
) -> PyResult<R>
where
    R: Send + 'static,
    E: Send + 'static,
{
    let outcome = py.detach(|| {
        let (tx, rx) = mpsc::channel::<std::thread::Result<Result<R, E>>>();
        let spawned = std::thread::Builder::new()
            .name("lipvol-work".into())
            .spawn(move || {
                let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(work));
                // After an interrupt nobody listens any more: the result is dropped here.
                let _ = tx.send(out);
            });
        if let Err(e) = spawned {
            return Err(Failure::Spawn(e.to_string()));
        }
        match wait(&rx, || {}) {
            Waited::Signal(e) => Err(Failure::Signal(e)),
            Waited::Done(Ok(out)) => Ok(out),
            Waited::Done(Err(p)) => Err(Failure::Panic(panic_message(&p))),
            Waited::Gone => Err(Failure::Panic(
                "the worker thread ended without a result".into(),
            )),
        }
    });
    match outcome {
        Ok(Ok(r)) => Ok(r),
        Ok(Err(e)) => Err(to_py(e)),
        Err(f) => Err(f.into_py()),
    }
}

enum Waited<T> {
    Done(T),
    /// The worker ended without sending (it panicked before sending).
    Gone,
    Signal(PyErr),
}

/// Waits for the worker's message on `rx`, checking for Python signals every [`POLL`]. On
/// the first exception raised by a signal handler, calls `on_signal` and returns it.
fn wait<T>(rx: &mpsc::Receiver<T>, on_signal: impl FnOnce()) -> Waited<T> {
    loop {
        match rx.recv_timeout(POLL) {
            Ok(v) => return Waited::Done(v),
            Err(RecvTimeoutError::Disconnected) => return Waited::Gone,
            Err(RecvTimeoutError::Timeout) => {
                if let Err(e) = Python::attach(|py| py.check_signals()) {
                    on_signal();
                    return Waited::Signal(e);
                }
            }
        }
    }
}

enum Failure {
    Spawn(String),
    Panic(String),
    Signal(PyErr),
}

impl Failure {
    fn into_py(self) -> PyErr {
        match self {
            Failure::Spawn(e) => {
                PyRuntimeError::new_err(format!("lipvol: cannot start a worker thread: {e}"))
            }
            Failure::Panic(m) => pyo3::panic::PanicException::new_err(format!(
                "lipvol: internal error (a bug, please report it): {m}"
            )),
            Failure::Signal(e) => e,
        }
    }
}

fn panic_message(p: &Box<dyn std::any::Any + Send>) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        s.to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "panic".to_string()
    }
}

/// `(Instant, time.perf_counter())` read together at import, to report native timestamps
/// on Python's clock.
static CLOCK: OnceLock<(Instant, f64)> = OnceLock::new();

pub fn calibrate_clock(py: Python<'_>) -> PyResult<()> {
    if CLOCK.get().is_none() {
        let perf = py.import("time")?.getattr("perf_counter")?;
        let before = Instant::now();
        let p: f64 = perf.call0()?.extract()?;
        let _ = CLOCK.set((before, p));
    }
    Ok(())
}

/// `t` as a `time.perf_counter()` value.
pub fn perf_counter(t: Instant) -> f64 {
    match CLOCK.get() {
        Some(&(i0, p0)) => {
            p0 + t.saturating_duration_since(i0).as_secs_f64()
                - i0.saturating_duration_since(t).as_secs_f64()
        }
        None => 0.0,
    }
}

/// Runs `work` on a rayon pool of `threads` workers built for this call (`None`: the
/// global pool, one worker per core), as the CLI's `--threads` sizes its pool.
pub fn in_pool<R: Send>(
    threads: Option<usize>,
    work: impl FnOnce() -> lipvol::Result<R> + Send,
) -> lipvol::Result<R> {
    match threads {
        None => work(),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .thread_name(|i| format!("lipvol-{i}"))
            .build()
            .map_err(|e| lipvol::Error::Invalid(format!("cannot start {n} threads: {e}")))?
            .install(work),
    }
}
