//! Learners as files: export a lifetime's learner at a trial, inspect it, start an
//! experiment's learners from it; the file is the one the firmware takes.

use std::process::Command;

use sim_host::conditions::LEARNER;
use sim_host::experiment::{ExperimentSpec, run_lifetime};
use sim_host::snapshots::{export, summarise};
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

fn sim_host(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sim-host"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn the_cli_exports_inspects_and_refuses_a_damaged_file() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("policy.ssrl");
    let path = file.to_str().unwrap();
    let out = sim_host(&[
        "export",
        "--lifetime",
        "1",
        "--trial",
        "120",
        "--trials",
        "400",
        "--set",
        "learner.window=800",
        "--out",
        path,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = sim_host(&["inspect", path]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    assert!(text.contains("trials completed 120"), "{text}");
    assert!(text.contains("reward window 800 trials"), "{text}");
    // Damaged: one flipped bit.
    let mut bytes = std::fs::read(&file).unwrap();
    bytes[40] ^= 4;
    let damaged = dir.path().join("damaged.ssrl");
    std::fs::write(&damaged, &bytes).unwrap();
    let out = sim_host(&["inspect", damaged.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("the snapshot is refused: the snapshot is damaged (CRC mismatch)"),
        "{err}"
    );
    // An experiment that starts from it must agree with its window.
    let out = sim_host(&[
        "reproduce",
        "--trials",
        "400",
        "--learner-start",
        path,
        "--out",
        dir.path().join("r").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("holds a reward window of 800 trials"), "{err}");
}
