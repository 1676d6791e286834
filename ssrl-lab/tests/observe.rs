//! The observer of a run: told of every trial and every lifetime, handed the poses
//! of the trials it asks for, and never changing a result by watching.

use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, Ordering};

use ssrl_lab::conditions;
use ssrl_lab::experiment::{ExperimentSpec, LifetimeRun, run_conditions, run_lifetime};
use ssrl_lab::observe::{Observer, WatchedTrial};

fn small() -> ExperimentSpec {
    let mut spec = ExperimentSpec::paper(5);
    spec.lifetimes = 3;
    spec.trials = 120;
    spec.window = 24;
    spec
}

/// A trial's poses as told: condition, lifetime, trial, poses, reward.
type Told = (&'static str, u32, u32, usize, f32);

/// Asks for the poses of every trial whose index is a multiple of 7.
#[derive(Default)]
struct Everything {
    trials: AtomicU64,
    lifetimes: Mutex<Vec<LifetimeRun>>,
    poses: Mutex<Vec<Told>>,
}

impl Observer for Everything {
    fn trials_done(&self, n: u64) {
        self.trials.fetch_add(n, Ordering::SeqCst);
    }
    fn lifetime_done(&self, run: &LifetimeRun) {
        self.lifetimes.lock().unwrap().push(run.clone());
    }
    fn wants_poses(&self, _condition: &'static str, _lifetime: u32, trial: u32) -> bool {
        trial.is_multiple_of(7)
    }
    fn trial_poses(&self, trial: &WatchedTrial<'_>) {
        assert_eq!(trial.poses.len() as u32, trial.outcome.steps + 1);
        self.poses.lock().unwrap().push((
            trial.condition,
            trial.lifetime,
            trial.trial,
            trial.poses.len(),
            trial.outcome.reward,
        ));
    }
}

#[test]
fn an_observer_sees_every_trial_and_lifetime_and_changes_no_result() {
    let spec = small();
    let unwatched = run_conditions(&spec, &conditions::PAPER, 2, &|_| {}).unwrap();
    let observer = Everything::default();
    let watched = run_conditions(&spec, &conditions::PAPER, 2, &observer).unwrap();
    assert_eq!(watched, unwatched, "watching changed the runs");
    assert!(watched.iter().all(|r| r.recorded.is_empty()));
    assert_eq!(observer.trials.load(Ordering::SeqCst), 2 * 3 * 120);

    let mut told = observer.lifetimes.into_inner().unwrap();
    told.sort_by_key(|r| (r.condition != "learner", r.lifetime));
    assert_eq!(told, watched, "each lifetime told once, as it was returned");

    let mut poses = observer.poses.into_inner().unwrap();
    poses.sort_by_key(|p| (p.0, p.1, p.2));
    // Trials 0, 7, …, 119 of each of 6 lifetimes.
    assert_eq!(poses.len(), 6 * 18);
    for (condition, lifetime, trial, _, reward) in poses {
        let run = watched
            .iter()
            .find(|r| r.condition == condition && r.lifetime == lifetime)
            .unwrap();
        assert_eq!(run.trials[trial as usize].reward, reward);
    }
}

#[test]
fn trials_asked_for_by_the_caller_stay_recorded_when_an_observer_watches_too() {
    let spec = small();
    let plain = run_lifetime(&spec, &conditions::LEARNER, 1, &[0, 7, 50], &|_| {}).unwrap();
    let watched = run_lifetime(
        &spec,
        &conditions::LEARNER,
        1,
        &[0, 7, 50],
        &Everything::default(),
    )
    .unwrap();
    assert_eq!(plain, watched);
    let recorded: Vec<u32> = watched.recorded.iter().map(|r| r.trial).collect();
    assert_eq!(recorded, [0, 7, 50]);
}
