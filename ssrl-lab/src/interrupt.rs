//! Stopping a run cleanly: a signal handler (the CLI's) calls [`request`], and the
//! simulation checks [`check`] between trials and the output phase between files, so
//! an interrupted run ends with [`SimError::Interrupted`] and its staging folder is
//! removed (see [`crate::output`]) instead of leaving a truncated file behind.

use std::sync::atomic::{AtomicBool, Ordering};

use crate::error::SimError;

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Asks every running simulation in this process to stop at its next check.
pub fn request() {
    REQUESTED.store(true, Ordering::SeqCst);
}

/// Whether a stop was asked for.
pub fn requested() -> bool {
    REQUESTED.load(Ordering::SeqCst)
}

/// `Err(SimError::Interrupted)` once a stop was asked for.
pub fn check() -> Result<(), SimError> {
    if requested() {
        Err(SimError::Interrupted)
    } else {
        Ok(())
    }
}
