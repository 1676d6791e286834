//! Watching a run while it runs: the [`Observer`] the runner tells of trials done,
//! of each lifetime it finished, and of the poses of the trials the observer asked to
//! see. One mechanism feeds a progress bar, a log's progress lines and a live view.
//!
//! Watching never changes a result: a trial's poses are recorded only when the
//! observer asks for them, and recording does not touch the simulation
//! (`SimWorld::set_recording`); a trial recorded for the observer is not added to its
//! lifetime's [`LifetimeRun::recorded`]. An observer is `Sync` because lifetimes run
//! on the runner's threads at once; its calls come from those threads, and an
//! observer that nobody watches costs one virtual call per trial.

use ssrl_arena::geometry::Pose;
use ssrl_arena::lifetime::LightLayout;

use crate::spec::{LifetimeRun, TrialRecord};

/// A trial whose poses an observer asked for ([`Observer::wants_poses`]).
#[derive(Clone, Copy, Debug)]
pub struct WatchedTrial<'a> {
    /// Its condition's name.
    pub condition: &'static str,
    /// Its lifetime (0-based).
    pub lifetime: u32,
    /// Its lifetime's lights.
    pub layout: &'a LightLayout,
    /// The trial (0-based).
    pub trial: u32,
    /// The start pose, then the pose after every step.
    pub poses: &'a [Pose],
    /// How it ended.
    pub outcome: TrialRecord,
}

/// What the runner tells while it runs. Every method has a default that ignores the
/// event, so an observer says only what it listens to. Any `Fn(u64) + Sync` closure
/// is an observer of trials done alone (`&|n| bar.inc(n)`, `&|_| {}`).
pub trait Observer: Sync {
    /// `n` more trials were completed (told in batches, not trial by trial).
    fn trials_done(&self, n: u64) {
        let _ = n;
    }
    /// A lifetime finished: its condition, index and every trial's record.
    fn lifetime_done(&self, run: &LifetimeRun) {
        let _ = run;
    }
    /// Whether the poses of this trial, about to start, should be recorded and
    /// handed to [`trial_poses`](Self::trial_poses).
    fn wants_poses(&self, condition: &'static str, lifetime: u32, trial: u32) -> bool {
        let _ = (condition, lifetime, trial);
        false
    }
    /// A trial [`wants_poses`](Self::wants_poses) asked for has ended.
    fn trial_poses(&self, trial: &WatchedTrial<'_>) {
        let _ = trial;
    }
}

impl<F: Fn(u64) + Sync> Observer for F {
    fn trials_done(&self, n: u64) {
        self(n)
    }
}

/// Nobody watches.
#[derive(Clone, Copy, Debug, Default)]
pub struct Unwatched;

impl Observer for Unwatched {}

/// Who a lifetime's trials belong to, for an observer's events.
#[derive(Clone, Copy)]
pub struct LifetimeWatch<'a> {
    /// The observer.
    pub observer: &'a dyn Observer,
    /// The condition's name.
    pub condition: &'static str,
    /// The lifetime.
    pub lifetime: u32,
    /// Its lights.
    pub layout: LightLayout,
}
