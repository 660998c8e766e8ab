//! A spinner on stderr for a plan that takes over a second (the co-optimizer takes
//! seconds): hidden when stderr is not a terminal, so pipes, files and tests see nothing.

use std::io::{self, IsTerminal};
use std::sync::{Arc, Condvar, Mutex};
use std::thread;
use std::time::Duration;

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

/// How long work runs before the spinner shows.
const SHOW_AFTER: Duration = Duration::from_secs(1);

/// Runs `work`; when stderr is a terminal and it runs over [`SHOW_AFTER`], a spinner
/// with `what` and the elapsed time is shown until it returns, then cleared.
pub fn with_spinner<T>(what: String, work: impl FnOnce() -> T) -> T {
    if !io::stderr().is_terminal() {
        return work();
    }
    let done = Arc::new((Mutex::new(false), Condvar::new()));
    let watcher = {
        let done = Arc::clone(&done);
        thread::spawn(move || {
            let (lock, cv) = &*done;
            let Ok(guard) = lock.lock() else { return };
            let Ok((guard, _)) = cv.wait_timeout_while(guard, SHOW_AFTER, |d| !*d) else {
                return;
            };
            if *guard {
                return;
            }
            let bar = ProgressBar::with_draw_target(None, ProgressDrawTarget::stderr());
            if let Ok(style) = ProgressStyle::with_template("{spinner} {msg} [{elapsed}]") {
                bar.set_style(style);
            }
            bar.set_message(what);
            bar.enable_steady_tick(Duration::from_millis(100));
            let _held = cv.wait_while(guard, |d| !*d);
            bar.finish_and_clear();
        })
    };
    let out = work();
    let (lock, cv) = &*done;
    if let Ok(mut d) = lock.lock() {
        *d = true;
    }
    cv.notify_all();
    let _ = watcher.join();
    out
}

/// What a plan of `s` is doing, for the spinner.
pub fn planning(s: &dpcrane_core::Scenario) -> String {
    let m = s.planner.method;
    if m == dpcrane_core::Method::Optimal {
        format!(
            "planning (optimal method, {} hoist)",
            s.planner.optimal.hoist.name()
        )
    } else {
        format!("planning ({} method)", m.name())
    }
}
