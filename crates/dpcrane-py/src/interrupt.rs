//! Long core calls that Ctrl-C can interrupt.
//!
//! Python runs signal handlers only on its main thread and only while it holds the GIL,
//! so a core call made inside `py.detach` would hold off a `KeyboardInterrupt` until it
//! returns (minutes for a fine simulation or a large optimal plan). [`run`] hands the call
//! to a worker thread instead and waits for it with the GIL released, taking the GIL back
//! every [`POLL`] to let Python run its handlers (`py.check_signals()`); the first handler
//! that raises ends the wait with its exception.
//!
//! The call runs under a stop flag of the core ([`dpcrane_core::cancel::scoped`]) that an
//! interrupted wait sets: the core's long loops (SLP steps, certification rounds, the
//! time and crossing searches, every 1024 simulation steps) see it and the call ends
//! with `Error::Cancelled` within one iteration, freeing its worker; the result is
//! dropped. Nothing a worker holds is shared with Python (calls own clones of their
//! scenario and plan).
//!
//! Workers are kept for reuse (at most [`MAX_IDLE`] idle ones): a fresh thread per call
//! would cost its start-up and lose the core's per-thread buffers (the grid of the last
//! plan) on every call.
//!
//! Handing a call to a worker costs two thread wake-ups (tens of µs on a loaded machine,
//! a fifth of a 73 µs plan). Calls whose cost has a small bound ([`plan_is_quick`],
//! [`simulation_is_quick`]: at most a few milliseconds) therefore run on the calling
//! thread ([`run_if`]); a Ctrl-C during one is raised when it returns.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;

/// How often a waiting call checks for signals: well below the 0.5 s a user notices,
/// and one GIL round trip per poll costs nothing measurable.
pub const POLL: Duration = Duration::from_millis(20);

/// Grid points up to which a polynomial plan is quick: its cost is about one dense check
/// (11 µs at 4001 points) per bisection step, at most ~50 steps, plus the grid.
pub const QUICK_GRID_POINTS: usize = 20_001;

/// Obstacle boxes up to which a plan counts as quick (each adds its crossing work).
pub const QUICK_OBSTACLES: usize = 16;

/// RK4 steps up to which a simulation is quick (~70 ns a step: 7 ms).
pub const QUICK_STEPS: f64 = 1e5;

/// Whether planning `s` has a bound of a few milliseconds: the polynomial planner on a
/// grid of at most [`QUICK_GRID_POINTS`] with at most [`QUICK_OBSTACLES`] boxes (the
/// optimal planner solves linear programs and always runs on a worker).
pub fn plan_is_quick(s: &dpcrane_core::Scenario) -> bool {
    s.planner.method == dpcrane_core::Method::Polynomial
        && s.search.grid_points <= QUICK_GRID_POINTS
        && s.obstacles.len() <= QUICK_OBSTACLES
}

/// Whether a simulation of at most `duration` seconds in steps of `dt` is quick (at most
/// [`QUICK_STEPS`] steps; invalid values count as quick: they are refused at once).
pub fn simulation_is_quick(duration: f64, dt: f64) -> bool {
    let steps = duration / dt;
    steps <= QUICK_STEPS || steps.is_nan()
}

/// [`run`] when `quick` is false; with `quick`, `f` runs on the calling thread with the
/// GIL released (no hand-off).
pub fn run_if<T, F>(py: Python<'_>, quick: bool, f: F) -> PyResult<T>
where
    T: Send + 'static,
    F: FnOnce() -> T + Send + 'static,
{
    if quick {
        Ok(py.detach(f))
    } else {
        run(py, f)
    }
}

/// Idle workers kept for reuse; a worker that finds this many idle ones ends.
pub const MAX_IDLE: usize = 64;

/// Work for a worker: computes, and returns what delivers the result to the caller (run
/// after the worker is back in the idle list, so that the caller's next call finds it).
type Job = Box<dyn FnOnce() -> Box<dyn FnOnce() + Send> + Send>;

/// The idle workers of the process whose id is the first field. A child made by
/// `fork` (multiprocessing) inherits the list but not the threads: it starts afresh.
static IDLE: Mutex<(u32, Vec<mpsc::Sender<Job>>)> = Mutex::new((0, Vec::new()));

fn idle() -> std::sync::MutexGuard<'static, (u32, Vec<mpsc::Sender<Job>>)> {
    // The list stays consistent whatever panicked while it was held (push/pop only).
    let mut list = IDLE.lock().unwrap_or_else(|e| e.into_inner());
    let pid = std::process::id();
    if list.0 != pid {
        *list = (pid, Vec::new());
    }
    list
}

fn spawn_worker() -> std::io::Result<mpsc::Sender<Job>> {
    let (tx, rx) = mpsc::channel::<Job>();
    let me = tx.clone();
    std::thread::Builder::new()
        .name("dpcrane-call".into())
        .spawn(move || {
            for job in rx.iter() {
                let deliver = job();
                {
                    let mut list = idle();
                    if list.1.len() >= MAX_IDLE {
                        deliver();
                        return;
                    }
                    list.1.push(me.clone());
                }
                deliver();
            }
        })?;
    Ok(tx)
}

/// Runs `f` on a worker thread with the GIL released and returns its value; raises the
/// exception of a signal handler (`KeyboardInterrupt` for Ctrl-C) as soon as one runs.
/// A panic of `f` resumes on the calling thread (PyO3 turns it into `PanicException`).
pub fn run<T, F>(py: Python<'_>, f: F) -> PyResult<T>
where
    T: Send + 'static,
    F: FnOnce() -> T + Send + 'static,
{
    // Capacity 1: the worker never blocks on send, even after the caller has gone.
    let (tx, rx) = mpsc::sync_channel(1);
    let stop = Arc::new(AtomicBool::new(false));
    let flag = Arc::clone(&stop);
    let mut job: Job = Box::new(move || {
        let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            dpcrane_core::cancel::scoped(&flag, f)
        }));
        Box::new(move || {
            let _ = tx.send(out);
        })
    });
    loop {
        let worker = idle().1.pop();
        let worker = match worker {
            Some(w) => w,
            None => spawn_worker().map_err(|e| {
                PyRuntimeError::new_err(format!("cannot start a worker thread: {e}"))
            })?,
        };
        // A worker that has ended returns the job: try the next one.
        match worker.send(job) {
            Ok(()) => break,
            Err(mpsc::SendError(back)) => job = back,
        }
    }
    let mut rx = rx;
    loop {
        // The receiver is not `Sync`: it moves into the GIL-free closure and back.
        let (got, back) = py.detach(move || (rx.recv_timeout(POLL), rx));
        rx = back;
        match got {
            Ok(Ok(v)) => return Ok(v),
            Ok(Err(panic)) => std::panic::resume_unwind(panic),
            Err(mpsc::RecvTimeoutError::Timeout) => {
                if let Err(e) = py.check_signals() {
                    // The core call ends within one loop iteration; its result is dropped.
                    stop.store(true, Ordering::Relaxed);
                    return Err(e);
                }
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => {
                return Err(PyRuntimeError::new_err(
                    "internal error: the worker thread ended without a result",
                ))
            }
        }
    }
}
