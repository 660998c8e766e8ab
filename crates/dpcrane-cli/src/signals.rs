//! SIGINT, SIGTERM and SIGHUP: the temporary files of unfinished outputs are removed, then
//! the process ends as the signal's default action would (so a parent sees the signal).

use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
use signal_hook::iterator::Signals;

/// Starts the thread that handles the signals. If the handler cannot be installed the
/// signals keep their default action (the outputs are still never half-written, only a
/// temporary file may stay behind).
pub fn install() {
    let Ok(mut signals) = Signals::new([SIGINT, SIGTERM, SIGHUP]) else {
        return;
    };
    let _ = std::thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            if let Some(sig) = signals.forever().next() {
                crate::output::cleanup_then(|| {
                    // Default action: the process ends by the signal.
                    let _ = signal_hook::low_level::emulate_default_handler(sig);
                    std::process::exit(128 + sig);
                });
            }
        });
}
