//! `learner.start` names its snapshot for good (issue 21, item 4): a relative path is
//! the experiment file's folder's, not the working directory's; the resolved
//! experiment records the snapshot's SHA-256, a digest given in the file must match,
//! and a run copies the snapshot beside its `experiment.toml`, so the results folder
//! repeats the run from wherever it is.

use std::path::Path;

use sha2::{Digest, Sha256};
use ssrl_lab::experiment::ExperimentSpec;
use ssrl_lab::experiment_file::{Experiment, Loaded};
use ssrl_lab::output::Staging;
use ssrl_lab::reproduce::{
    EXPERIMENT_TOML, Outputs, START_SNAPSHOT, SUMMARY_JSON, TRIALS_CSV, run_staged,
};
use ssrl_lab::snapshots::export;

/// A learner of the paper's configuration and window (800), after `trial` trials.
fn snapshot(trial: u32) -> Vec<u8> {
    let spec = ExperimentSpec {
        lifetimes: 1,
        trials: 40,
        ..ExperimentSpec::paper(5)
    };
    export(&spec, 0, trial).unwrap()
}

fn sha256(bytes: &[u8]) -> String {
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

const EXPERIMENT: &str =
    "lifetimes = 1\ntrials = 20\nconditions = [\"learner\"]\n[learner]\nwindow = 800\n";

/// `exp/warm.toml` starting from `exp/snaps/warm.ssrl` (a snapshot at trial 20), and
/// `extra` appended to the file's `[learner]`.
fn write_experiment(dir: &Path, extra: &str) -> std::path::PathBuf {
    std::fs::create_dir_all(dir.join("exp/snaps")).unwrap();
    std::fs::write(dir.join("exp/snaps/warm.ssrl"), snapshot(20)).unwrap();
    let file = dir.join("exp/warm.toml");
    std::fs::write(
        &file,
        format!("{EXPERIMENT}start = \"snaps/warm.ssrl\"\n{extra}"),
    )
    .unwrap();
    file
}

fn run_into(experiment: &Experiment, out: &Path) {
    let staging = Staging::new(out).unwrap();
    let (_, files) =
        run_staged(experiment, 1, Outputs::Tables, &staging, &|_| {}, &|_| {}).unwrap();
    assert_eq!(files[0], START_SNAPSHOT);
    staging.commit(&files).unwrap();
}

#[test]
fn a_relative_start_is_the_experiment_file_s_and_its_digest_is_recorded_and_copied() {
    let dir = tempfile::tempdir().unwrap();
    let file = write_experiment(dir.path(), "");
    // The working directory (the crate's) has no snaps/warm.ssrl: only the file's
    // folder does.
    assert!(!Path::new("snaps/warm.ssrl").exists());
    let experiment = Loaded::read(&file).unwrap().resolve().unwrap();
    let digest = sha256(&snapshot(20));
    assert_eq!(experiment.spec.learner_start, Some(&snapshot(20)[..]));
    assert_eq!(
        experiment.file.learner.start.as_deref(),
        Some(START_SNAPSHOT)
    );
    assert_eq!(experiment.file.learner.start_sha256.as_ref(), Some(&digest));
    let recorded = experiment.spec.file.unwrap();
    assert_eq!(recorded["learner"]["start_sha256"], digest.as_str());

    let first = dir.path().join("first");
    run_into(&experiment, &first);
    assert_eq!(
        std::fs::read(first.join(START_SNAPSHOT)).unwrap(),
        snapshot(20)
    );
    let toml = std::fs::read_to_string(first.join(EXPERIMENT_TOML)).unwrap();
    assert!(
        toml.contains(&format!(
            "start = \"{START_SNAPSHOT}\"\nstart_sha256 = \"{digest}\""
        )),
        "{toml}"
    );
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(first.join(SUMMARY_JSON)).unwrap()).unwrap();
    assert_eq!(
        summary["parameters"]["experiment"]["learner"]["start_sha256"],
        digest.as_str()
    );

    // The results folder moved elsewhere, the original snapshot gone: its own
    // experiment.toml repeats the run byte for byte.
    std::fs::remove_dir_all(dir.path().join("exp")).unwrap();
    let moved = dir.path().join("moved");
    std::fs::rename(&first, &moved).unwrap();
    let again = Loaded::read(&moved.join(EXPERIMENT_TOML))
        .unwrap()
        .resolve()
        .unwrap();
    let second = dir.path().join("second");
    run_into(&again, &second);
    for name in [START_SNAPSHOT, EXPERIMENT_TOML, TRIALS_CSV, SUMMARY_JSON] {
        assert_eq!(
            std::fs::read(moved.join(name)).unwrap(),
            std::fs::read(second.join(name)).unwrap(),
            "{name}"
        );
    }
}

#[test]
fn a_digest_that_does_not_match_or_is_malformed_or_alone_is_refused_with_its_line() {
    let dir = tempfile::tempdir().unwrap();
    let right = sha256(&snapshot(20));
    let other = sha256(&snapshot(21));
    let refused = |extra: &str| -> String {
        let file = write_experiment(dir.path(), extra);
        Loaded::read(&file)
            .unwrap()
            .resolve()
            .unwrap_err()
            .to_string()
    };
    // Given and right, in either case of hex: accepted.
    for digest in [right.clone(), right.to_uppercase()] {
        let file = write_experiment(dir.path(), &format!("start_sha256 = \"{digest}\"\n"));
        Loaded::read(&file).unwrap().resolve().unwrap();
    }
    // Another snapshot's digest: the file at the path is not the one meant.
    let message = refused(&format!("start_sha256 = \"{other}\"\n"));
    assert!(
        message.contains("line 7, column 16: learner.start_sha256")
            && message.contains(&format!("is not this snapshot: its SHA-256 is {right}")),
        "{message}"
    );
    // One digit short, or not hex.
    for bad in [&right[1..], &format!("{}g", &right[1..])] {
        let message = refused(&format!("start_sha256 = \"{bad}\"\n"));
        assert!(message.contains("must be 64 hex digits"), "{message}");
    }
    // A snapshot of another configuration: the keys that differ, both values.
    let message = refused("eta_mu = 0.25\n");
    assert!(
        message.contains("holds a learner of another configuration (learner.eta_mu = 0.5 in the snapshot, 0.25 here)"),
        "{message}"
    );
    // A digest with no snapshot to check.
    let file = dir.path().join("alone.toml");
    std::fs::write(&file, format!("{EXPERIMENT}start_sha256 = \"{right}\"\n")).unwrap();
    let message = Loaded::read(&file)
        .unwrap()
        .resolve()
        .unwrap_err()
        .to_string();
    assert!(message.contains("which is not given"), "{message}");
}

#[test]
fn an_override_s_relative_start_is_the_working_directory_s() {
    let dir = tempfile::tempdir().unwrap();
    let file = write_experiment(dir.path(), "");
    let mut loaded = Loaded::read(&file).unwrap();
    // The same relative path, now from the command line: not under the file's folder.
    loaded
        .set(
            "learner.start",
            toml::Value::String("snaps/warm.ssrl".into()),
            "--learner-start snaps/warm.ssrl",
        )
        .unwrap();
    let message = loaded.resolve().unwrap_err().to_string();
    assert!(
        message.contains("--learner-start snaps/warm.ssrl")
            && message.contains("cannot read snaps/warm.ssrl"),
        "{message}"
    );
    // An absolute path is itself, from either.
    let absolute = dir.path().join("exp/snaps/warm.ssrl");
    loaded
        .set(
            "learner.start",
            toml::Value::String(absolute.display().to_string()),
            "--learner-start",
        )
        .unwrap();
    loaded.resolve().unwrap();
}
