//! Cooperative cancellation of long computations (a study, an identification run).
//!
//! The host registers a check with [`set_hook`] (the Python bindings: "has SIGINT arrived?");
//! long loops call [`requested`] every iteration, which runs the check at most every
//! [`POLL_INTERVAL`] of wall time, and stop early when it answers yes; the host then calls
//! [`take`] to learn that the result is partial and discard it. Without a hook nothing is
//! ever cancelled.
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

/// Wall time between two calls of the hook from one [`Poll`].
pub const POLL_INTERVAL: Duration = Duration::from_millis(50);

static HOOK: OnceLock<fn() -> bool> = OnceLock::new();
static CANCELLED: AtomicBool = AtomicBool::new(false);
static EPOCH: OnceLock<Instant> = OnceLock::new();
static NEXT_NS: AtomicU64 = AtomicU64::new(0);

/// Registers the check a [`Poll`] runs; the first registration wins.
pub fn set_hook(check: fn() -> bool) {
    let _ = HOOK.set(check);
}

/// Whether a computation stopped because of a cancellation since the last call; clears it.
pub fn take() -> bool {
    CANCELLED.swap(false, Ordering::SeqCst)
}

/// Records that a computation stopped early on a cancellation (for [`take`]).
fn requested_flag() {
    CANCELLED.store(true, Ordering::SeqCst);
}

/// True when the host's hook says stop (then recorded, and true again, until [`take`]). The hook runs at
/// most every [`POLL_INTERVAL`] over all callers, so calling this every iteration is cheap.
pub fn requested() -> bool {
    let Some(hook) = HOOK.get() else {
        return false;
    };
    if CANCELLED.load(Ordering::SeqCst) {
        return true; // sticky until taken: every loop of the computation stops
    }
    let epoch = *EPOCH.get_or_init(Instant::now);
    let now = epoch.elapsed().as_nanos() as u64;
    let next = NEXT_NS.load(Ordering::Relaxed);
    if now < next
        || NEXT_NS
            .compare_exchange(
                next,
                now + POLL_INTERVAL.as_nanos() as u64,
                Ordering::Relaxed,
                Ordering::Relaxed,
            )
            .is_err()
    {
        return false;
    }
    let stop = hook();
    if stop {
        requested_flag();
    }
    stop
}
