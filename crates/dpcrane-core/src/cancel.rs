//! Cancellation of long core calls (Ctrl-C in Python, a stopped sweep).
//!
//! The caller installs a stop flag for the current thread with [`scoped`]; the public
//! entry points keep their signatures (`plan(&Scenario)`, `simulate(..)`). Every long
//! loop of the planners and the simulation polls the flag at the head of each iteration
//! ([`requested`]: one thread-local read and one relaxed atomic load) and, when it is
//! set, leaves the loop at once. The entry points run under [`guarded`]: a flag set
//! before the call returns [`Error::Cancelled`] before anything is solved, and a flag set
//! during it returns [`Error::Cancelled`] in place of whatever the cut-short loops
//! produced, so a cancelled call never presents a partial result as a plan.
//!
//! The planners run on the calling thread (no inner parallelism), so a thread-local flag
//! reaches every loop of a call. A sweep installs its stop flag on each worker for the
//! points it runs.
//!
//! Each poll is counted per [`Loop`] and thread ([`polls`]), and [`scoped_trip`] sets the
//! flag at a loop's n-th poll: tests show with these that each loop consults the flag on
//! every iteration and that a cancellation from inside it ends the call, without timing.

use std::cell::Cell;
use std::sync::atomic::{AtomicBool, Ordering};

use crate::error::{Error, Result};

/// The long loops that poll the flag.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Loop {
    /// The co-optimizer's SLP steps (`optimal/coopt.rs`) and its refinement rounds.
    Slp,
    /// The certification rounds of the LP planner (`optimal/certify.rs`).
    Certification,
    /// The LP planner's secant search on T (`optimal/time_search.rs`).
    TimeSearch,
    /// The crossing-fraction search (`optimal/crossing_search.rs`).
    CrossingSearch,
    /// The polynomial planner's bisection and ITP search (`search.rs`).
    Bisection,
    /// The simulation's RK4 steps, every [`SIMULATION_POLL_STEPS`] steps.
    Simulation,
}

impl Loop {
    /// Every loop, in declaration order.
    pub const ALL: [Loop; 6] = [
        Loop::Slp,
        Loop::Certification,
        Loop::TimeSearch,
        Loop::CrossingSearch,
        Loop::Bisection,
        Loop::Simulation,
    ];
}

/// RK4 steps between two polls of the simulation (about 70 µs of steps: far below the
/// 0.2 s a Ctrl-C may take, and the poll costs nothing beside them).
pub const SIMULATION_POLL_STEPS: usize = 1024;

thread_local! {
    /// The flag of the innermost [`scoped`] call on this thread (null: none).
    static FLAG: Cell<*const AtomicBool> = const { Cell::new(std::ptr::null()) };
    /// Polls per [`Loop`] on this thread.
    static POLLS: Cell<[u64; Loop::ALL.len()]> = const { Cell::new([0; Loop::ALL.len()]) };
    /// [`scoped_trip`]'s loop and poll count.
    static TRIP: Cell<Option<(Loop, u64)>> = const { Cell::new(None) };
    /// The polls of every loop on this thread when the last trip set its flag.
    static TRIPPED_AT: Cell<Option<u64>> = const { Cell::new(None) };
    /// Dense grid checks on this thread ([`count_check`]).
    static CHECKS: Cell<u64> = const { Cell::new(0) };
    /// The dense checks on this thread when the last trip set its flag.
    static CHECKS_AT_TRIP: Cell<Option<u64>> = const { Cell::new(None) };
}

/// Counts one dense grid check on this thread (the expensive unit of work the loops'
/// polls stand between).
#[inline]
pub(crate) fn count_check() {
    CHECKS.with(|c| c.set(c.get() + 1));
}

/// This thread's dense grid checks so far.
#[doc(hidden)]
pub fn checks() -> u64 {
    CHECKS.with(Cell::get)
}

/// The dense grid checks on this thread since the last [`scoped_trip`] set its flag: the
/// work a call did after its cancellation. `None` when no trip has fired on this thread.
#[doc(hidden)]
pub fn checks_since_trip() -> Option<u64> {
    CHECKS_AT_TRIP.with(Cell::get).map(|at| checks() - at)
}

/// Restores the previous flag when a scope ends (also when it unwinds).
struct Restore(*const AtomicBool);

impl Drop for Restore {
    fn drop(&mut self) {
        FLAG.with(|f| f.set(self.0));
    }
}

/// Runs `f` with `flag` as this thread's stop flag (scopes nest: the innermost flag
/// counts; the previous one is restored when `f` returns or unwinds).
pub fn scoped<R>(flag: &AtomicBool, f: impl FnOnce() -> R) -> R {
    let _restore = Restore(FLAG.with(|c| c.replace(flag as *const AtomicBool)));
    f()
}

/// Whether this thread's stop flag is set (false without one).
pub fn is_set() -> bool {
    let p = FLAG.with(Cell::get);
    // SAFETY: a non-null pointer was installed by `scoped` from a reference that outlives
    // the scope, and `Restore` removes it before the scope returns or unwinds.
    !p.is_null() && unsafe { &*p }.load(Ordering::Relaxed)
}

/// A poll of `at`: counts it and tells whether the loop should stop.
#[inline]
pub fn requested(at: Loop) -> bool {
    let i = at as usize;
    let n = POLLS.with(|c| {
        let mut v = c.get();
        v[i] += 1;
        c.set(v);
        v[i]
    });
    if let Some((l, after)) = TRIP.with(Cell::get) {
        if l == at && n >= after {
            let p = FLAG.with(Cell::get);
            if !p.is_null() && !is_set() {
                TRIPPED_AT.with(|t| t.set(Some(polls_total())));
                CHECKS_AT_TRIP.with(|t| t.set(Some(checks())));
                // SAFETY: as in `is_set`.
                unsafe { &*p }.store(true, Ordering::Relaxed);
            }
        }
    }
    is_set()
}

/// [`requested`] as a result: `Err(Error::Cancelled)` when the loop should stop.
#[inline]
pub fn check(at: Loop) -> Result<()> {
    if requested(at) {
        Err(Error::Cancelled)
    } else {
        Ok(())
    }
}

/// Runs an entry point: [`Error::Cancelled`] without calling `f` when the flag is set
/// already, and in place of `f`'s result when it was set meanwhile.
pub fn guarded<T>(f: impl FnOnce() -> Result<T>) -> Result<T> {
    if is_set() {
        return Err(Error::Cancelled);
    }
    let r = f();
    if is_set() {
        return Err(Error::Cancelled);
    }
    r
}

/// This thread's polls of `at` so far.
pub fn polls(at: Loop) -> u64 {
    POLLS.with(|c| c.get()[at as usize])
}

/// This thread's polls of every loop so far.
pub fn polls_total() -> u64 {
    POLLS.with(|c| c.get().iter().sum())
}

/// The polls of every loop on this thread between the moment the last [`scoped_trip`]
/// set its flag (that poll excluded) and now: how far a call ran on after its
/// cancellation. `None` when no trip has fired on this thread.
pub fn polls_since_trip() -> Option<u64> {
    TRIPPED_AT.with(Cell::get).map(|at| polls_total() - at)
}

/// Test hook: runs `f` with a fresh stop flag that the `after`-th poll of `at` (counted
/// from the start of `f`) sets, as if the user pressed Ctrl-C during that iteration.
#[doc(hidden)]
pub fn scoped_trip<R>(at: Loop, after: u64, f: impl FnOnce() -> R) -> R {
    struct Untrip(Option<(Loop, u64)>);
    impl Drop for Untrip {
        fn drop(&mut self) {
            TRIP.with(|t| t.set(self.0));
        }
    }
    let flag = AtomicBool::new(false);
    let target = polls(at) + after.max(1);
    let _untrip = Untrip(TRIP.with(|t| t.replace(Some((at, target)))));
    TRIPPED_AT.with(|t| t.set(None));
    CHECKS_AT_TRIP.with(|t| t.set(None));
    scoped(&flag, f)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scopes_nest_and_restore() {
        assert!(!is_set());
        let outer = AtomicBool::new(true);
        let inner = AtomicBool::new(false);
        scoped(&outer, || {
            assert!(is_set());
            scoped(&inner, || assert!(!is_set()));
            assert!(is_set());
        });
        assert!(!is_set());
        let r = std::panic::catch_unwind(|| scoped(&outer, || panic!("unwinds")));
        assert!(r.is_err());
        assert!(!is_set());
    }

    #[test]
    fn guarded_refuses_a_set_flag_and_replaces_a_result() {
        let set = AtomicBool::new(true);
        let mut ran = false;
        let r: Result<u32> = scoped(&set, || {
            guarded(|| {
                ran = true;
                Ok(1)
            })
        });
        assert_eq!(r, Err(Error::Cancelled));
        assert!(!ran);
        let later = AtomicBool::new(false);
        let r: Result<u32> = scoped(&later, || {
            guarded(|| {
                later.store(true, Ordering::Relaxed);
                Ok(1)
            })
        });
        assert_eq!(r, Err(Error::Cancelled));
    }

    #[test]
    fn a_trip_sets_the_flag_at_the_nth_poll() {
        scoped_trip(Loop::Simulation, 3, || {
            assert!(!requested(Loop::Simulation));
            assert!(!requested(Loop::Slp));
            assert!(!requested(Loop::Simulation));
            assert!(requested(Loop::Simulation));
            assert!(is_set());
        });
        assert!(!is_set());
    }
}
