//! Learners as files: export a lifetime's learner at a trial, inspect it, start an
//! experiment's learners from it; the file is the one the firmware takes. The CLI's
//! export and inspect are tested in `sim-host/tests/snapshots.rs`.

use ssrl_lab::conditions::LEARNER;
use ssrl_lab::experiment::{ExperimentSpec, run_lifetime};
use ssrl_lab::snapshots::{export, summarise};
use ssrl_nostd::DefaultRng;
use ssrl_nostd::paper::PaperLearner;
use ssrl_nostd::snapshot::Lifetime;

fn small() -> ExperimentSpec {
    ExperimentSpec {
        lifetimes: 3,
        trials: 400,
        ..ExperimentSpec::paper(5)
    }
}

#[test]
fn an_export_is_the_lifetime_s_learner_at_that_trial_and_the_firmware_can_take_it() {
    let spec = small();
    let at_0 = export(&spec, 1, 0).unwrap();
    let at_150 = export(&spec, 1, 150).unwrap();
    assert_eq!(export(&spec, 1, 150).unwrap(), at_150, "deterministic");
    assert_ne!(export(&spec, 1, 151).unwrap(), at_150);
    let s = summarise(&at_150).unwrap();
    assert_eq!((s.sizes, s.trials), ((19, 2, 800), 150));
    assert_eq!(summarise(&at_0).unwrap().trials, 0);
    // The firmware's PaperLearner (window capacity 800) restores it.
    let mut firmware = Lifetime::<19, 2, 800, DefaultRng>::new(PaperLearner::blank(), 0);
    firmware.restore(&at_150).unwrap();
    assert_eq!(firmware.learner.trials(), 150);
    // With the lifetime's seed: trial 150 goes on with that lifetime's stream for it.
    let controller_seed = spec.seeds(1).condition(0).controller;
    assert_eq!(firmware.seed, controller_seed);
    assert_eq!(s.generator, (*b"x128", controller_seed));
    assert!((firmware.learner.expected_reward() - s.expected_reward).abs() < 1e-6);
    // Out of range: refused.
    assert!(export(&spec, 3, 0).is_err());
    assert!(export(&spec, 0, 401).is_err());
}

#[test]
fn learners_started_from_a_snapshot_begin_where_it_stands() {
    let spec = small();
    let bytes = export(&spec, 0, 300).unwrap();
    let expected = summarise(&bytes).unwrap().expected_reward;
    let warm = ExperimentSpec {
        learner_start: Some(Box::leak(bytes.into_boxed_slice())),
        ..spec
    };
    let run = run_lifetime(&warm, &LEARNER, 2, &[0], &|_| {}).unwrap();
    // The first trial's update compared its reward with the snapshot's r̄.
    let first = &run.recorded[0];
    assert_eq!(first.expected_reward, Some(expected));
    let fresh = run_lifetime(&spec, &LEARNER, 2, &[0], &|_| {}).unwrap();
    assert_eq!(fresh.recorded[0].expected_reward, Some(0.0));
    assert_ne!(run.trials, fresh.trials);
}
