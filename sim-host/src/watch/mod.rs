//! `--watch`: a live view of a run in the terminal (ratatui on its crossterm
//! backend): per condition the lifetimes finished and the running mean reward, the
//! reward curve so far, and the latest recorded trial in its arena.
//!
//! The view is an [`Observer`] of the run like the plain progress is: the lab tells
//! it of trials done and of each lifetime it finished, and hands it the poses of the
//! trials it asks for — the next trial to start after [`POSES_EVERY`] has passed since
//! the last one it asked for, so a lifetime shows a fresh trajectory a few times a
//! second whatever its length. Recording does not change the simulation and those
//! trials are not kept in the results: a run's files are the same with and without
//! `--watch`. The modules, lowest first: [`model`] (what is shown), [`draw`] (how),
//! [`terminal`] (the screen, its restoring, the keys).

pub(crate) mod draw;
pub(crate) mod model;
pub(crate) mod terminal;

use std::io::IsTerminal;
use std::sync::{Mutex, MutexGuard};
use std::time::{Duration, Instant};

use ssrl_lab::experiment::LifetimeRun;
use ssrl_lab::experiment_file::Experiment;
use ssrl_lab::observe::{Observer, WatchedTrial};
use ssrl_lab::reproduce::Phase;

use model::{Model, RunState};

/// The least time between two trials recorded for the view.
pub(crate) const POSES_EVERY: Duration = Duration::from_millis(250);

/// Set (to anything) in the environment, the view's observer panics when the first
/// lifetime finishes, on the run's worker thread: how `tests/watch.rs` checks that a
/// panic leaves the terminal as it was found. Nothing else reads it.
pub(crate) const PANIC_FOR_TESTS: &str = "SIM_HOST_WATCH_PANIC_FOR_TESTS";

/// Whether `--watch` can show its view: only when stdout is a terminal. When it is
/// not (a log, a pipe), says so on stderr: the run then shows the plain progress.
pub(crate) fn can_show(watch: bool) -> bool {
    if watch && !std::io::stdout().is_terminal() {
        eprintln!("--watch: stdout is not a terminal; showing the plain progress instead");
        return false;
    }
    watch
}

/// The terminal, taken for the live view, when `--watch` can show it; `None` (said on
/// stderr: the run then shows the plain progress) when stdout is not a terminal or the
/// terminal cannot be taken.
pub(crate) fn screen(watch: bool) -> Option<terminal::Screen> {
    if !can_show(watch) {
        return None;
    }
    match terminal::enter() {
        Ok(screen) => Some(screen),
        Err(e) => {
            eprintln!(
                "--watch: cannot take the terminal ({e}); showing the plain progress instead"
            );
            None
        }
    }
}

/// The view's model, fed by the run's threads, read by the drawing thread.
pub(crate) struct Watcher {
    model: Mutex<Model>,
    last_poses: Mutex<Option<Instant>>,
    /// Every note, in order, for the log once the view is gone.
    notes: Mutex<Vec<String>>,
    /// [`PANIC_FOR_TESTS`] was set.
    panic_for_tests: bool,
}

impl Watcher {
    /// A view of `experiment`'s run, titled `title`.
    pub(crate) fn new(title: String, experiment: &Experiment) -> Watcher {
        Watcher {
            model: Mutex::new(model_of(title, experiment)),
            last_poses: Mutex::new(None),
            notes: Mutex::new(Vec::new()),
            panic_for_tests: std::env::var_os(PANIC_FOR_TESTS).is_some(),
        }
    }

    /// The model (a panicked writer's model is still shown).
    pub(crate) fn model(&self) -> MutexGuard<'_, Model> {
        self.model.lock().unwrap_or_else(|e| e.into_inner())
    }

    /// The view shows another run (a sweep's next cell) from now on.
    pub(crate) fn restart(&self, title: String, experiment: &Experiment) {
        let note = std::mem::take(&mut self.model().note);
        let mut model = model_of(title, experiment);
        model.note = note;
        *self.model() = model;
        // The new run's first trial is drawn at once.
        *self.last_poses.lock().unwrap_or_else(|e| e.into_inner()) = None;
    }

    /// The output phase the run is in.
    pub(crate) fn phase(&self, phase: Phase) {
        let mut model = self.model();
        if model.state != RunState::Stopping {
            model.state = RunState::Writing(phase);
        }
    }

    /// A line for the user under the header (kept for [`take_notes`](Self::take_notes)).
    pub(crate) fn note(&self, note: String) {
        self.model().note = note.clone();
        self.notes
            .lock()
            .unwrap_or_else(|e| e.into_inner())
            .push(note);
    }

    /// The notes so far, taken (to print them once the view is gone).
    pub(crate) fn take_notes(&self) -> Vec<String> {
        std::mem::take(&mut *self.notes.lock().unwrap_or_else(|e| e.into_inner()))
    }
}

fn model_of(title: String, experiment: &Experiment) -> Model {
    let names: Vec<&'static str> = experiment.conditions.iter().map(|c| c.name()).collect();
    Model::new(title, &experiment.spec, &names)
}

impl Observer for Watcher {
    fn trials_done(&self, n: u64) {
        self.model().trials_done += n;
    }

    fn lifetime_done(&self, run: &LifetimeRun) {
        assert!(!self.panic_for_tests, "{PANIC_FOR_TESTS} is set");
        self.model().lifetime_done(run);
    }

    fn wants_poses(&self, _condition: &'static str, _lifetime: u32, _trial: u32) -> bool {
        // Another thread deciding right now has it covered.
        let Ok(mut last) = self.last_poses.try_lock() else {
            return false;
        };
        if last.is_some_and(|t| t.elapsed() < POSES_EVERY) {
            return false;
        }
        *last = Some(Instant::now());
        true
    }

    fn trial_poses(&self, trial: &WatchedTrial<'_>) {
        self.model().trial_poses(trial);
    }
}
