//! Long calls: run without the GIL on all cores, report progress, stop on Ctrl-C.
//!
//! The work runs on a helper thread (and rayon's pool) while the calling thread,
//! which Python delivers signals to, waits without the GIL and wakes every
//! [`POLL_INTERVAL`] to run Python's signal handlers and the progress display. A
//! `KeyboardInterrupt` (or an exception from a progress callback) sets a flag. A map
//! build asks [`Monitor`] (its `dexterity::Progress` hook) `cancelled()` before every
//! item of every stage, so it stops within one cube's work and returns
//! `MapError::Cancelled`; the exception is raised instead. Other parallel work
//! (`ik_batch`) calls [`Monitor::check`] per item, which unwinds the worker with a
//! private payload that is caught here; nothing is left behind either way.

use dexspace::dexterity::Progress;
use pyo3::prelude::*;
use pyo3::types::PyAny;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc;
use std::time::Duration;

/// How often the waiting thread runs signal handlers and redraws progress.
pub const POLL_INTERVAL: Duration = Duration::from_millis(100);

/// Width of the text progress bar (characters).
const BAR_WIDTH: usize = 30;

/// The unwinding payload of a cancelled build.
struct Cancelled;

/// Progress and cancellation shared between the worker threads and the caller.
#[derive(Default)]
pub struct Monitor {
    cancelled: AtomicBool,
    done: AtomicU64,
    stage: Mutex<Stage>,
}

#[derive(Default, Clone, PartialEq)]
struct Stage {
    name: String,
    total: u64,
    /// Stages finished since the last report: (name, total).
    finished: Vec<(String, u64)>,
}

impl Monitor {
    /// Unwinds the calling worker if the call was cancelled. `resume_unwind` does not
    /// run the panic hook, so nothing is printed.
    pub fn check(&self) {
        if self.cancelled.load(Ordering::Relaxed) {
            resume_unwind(Box::new(Cancelled));
        }
    }

    fn stage(&self) -> std::sync::MutexGuard<'_, Stage> {
        self.stage.lock().unwrap_or_else(|p| p.into_inner())
    }
}

impl Progress for Monitor {
    fn start(&self, stage: &str, total: u64) {
        let mut s = self.stage();
        s.name = stage.to_string();
        s.total = total;
        self.done.store(0, Ordering::Relaxed);
    }
    fn advance(&self, n: u64) {
        self.done.fetch_add(n, Ordering::Relaxed);
    }
    fn finish(&self) {
        let mut s = self.stage();
        let done = (s.name.clone(), s.total);
        s.finished.push(done);
        s.name.clear();
    }
    fn cancelled(&self) -> bool {
        self.cancelled.load(Ordering::Relaxed)
    }
}

/// What `progress=` asked for.
pub enum Display {
    /// Nothing.
    Quiet,
    /// A text bar on `sys.stderr`.
    Bar,
    /// `callback(stage: str, done: int, total: int)`.
    Callback(Py<PyAny>),
}

impl Display {
    /// `progress=False | True | callable`.
    pub fn from_arg(progress: &Bound<'_, PyAny>) -> PyResult<Display> {
        if progress.is_callable() {
            return Ok(Display::Callback(progress.clone().unbind()));
        }
        let on: bool = progress
            .extract()
            .map_err(|_| crate::errors::value_error("progress: expected True, False or a callable"))?;
        Ok(if on { Display::Bar } else { Display::Quiet })
    }

    fn report(&self, py: Python<'_>, name: &str, done: u64, total: u64, last: bool) -> PyResult<()> {
        match self {
            Display::Quiet => Ok(()),
            Display::Callback(f) => f.call1(py, (name, done, total)).map(|_| ()),
            Display::Bar => {
                let filled = (BAR_WIDTH as u64 * done.min(total))
                    .checked_div(total)
                    .map_or(BAR_WIDTH, |f| f as usize);
                let line = format!(
                    "\r{name:>20} [{}{}] {done}/{total}{}",
                    "#".repeat(filled),
                    "-".repeat(BAR_WIDTH - filled),
                    if last { "\n" } else { "" }
                );
                let stderr = py.import("sys")?.getattr("stderr")?;
                stderr.call_method1("write", (line,))?;
                stderr.call_method0("flush")?;
                Ok(())
            }
        }
    }
}

/// Reports stages finished since the last call, then the running stage.
fn report(py: Python<'_>, monitor: &Monitor, display: &Display, shown: &mut (String, u64)) -> PyResult<()> {
    let (finished, name, total) = {
        let mut s = monitor.stage();
        (std::mem::take(&mut s.finished), s.name.clone(), s.total)
    };
    for (name, total) in finished {
        display.report(py, &name, total, total, true)?;
    }
    let done = monitor.done.load(Ordering::Relaxed);
    if !name.is_empty() && (name.as_str(), done) != (shown.0.as_str(), shown.1) {
        display.report(py, &name, done, total, false)?;
        *shown = (name, done);
    }
    Ok(())
}

/// Runs `work` without the GIL, polling Python signals (and the display) on the
/// calling thread; Ctrl-C or a failing callback cancels `work` through `monitor`
/// and raises that exception.
pub fn run_interruptible<T: Send>(
    py: Python<'_>,
    monitor: &Monitor,
    display: &Display,
    work: impl FnOnce() -> T + Send,
) -> PyResult<T> {
    let outcome = py.detach(|| {
        std::thread::scope(|scope| {
            let (sender, receiver) = mpsc::channel::<()>();
            let worker = scope.spawn(move || {
                let result = catch_unwind(AssertUnwindSafe(work));
                let _ = sender.send(());
                result
            });
            let mut error: Option<PyErr> = None;
            let mut shown = (String::new(), u64::MAX);
            let mut poll = || {
                if error.is_some() {
                    return;
                }
                let r = Python::attach(|py| {
                    py.check_signals()?;
                    report(py, monitor, display, &mut shown)
                });
                if let Err(e) = r {
                    monitor.cancelled.store(true, Ordering::Relaxed);
                    error = Some(e);
                }
            };
            while let Err(mpsc::RecvTimeoutError::Timeout) = receiver.recv_timeout(POLL_INTERVAL) {
                poll();
            }
            poll();
            let result = worker.join().unwrap_or_else(|payload| Err(payload));
            (result, error)
        })
    });
    match outcome {
        (_, Some(error)) => Err(error),
        (Ok(value), None) => Ok(value),
        (Err(payload), None) if payload.is::<Cancelled>() => {
            Err(pyo3::exceptions::PyKeyboardInterrupt::new_err("interrupted"))
        }
        (Err(payload), None) => resume_unwind(payload),
    }
}
