//! An output folder holds one run's outputs, never two mixed (issue 21, item 8): a
//! rerun with other settings removes the previous run's files it does not write
//! itself, and leaves alone every file the project did not write.

use std::path::Path;

use ssrl_lab::experiment_file::{Experiment, Loaded};
use ssrl_lab::output::{MANIFEST, Staging, manifest, publish};
use ssrl_lab::reproduce::{Outputs, output_files, reproduce};

fn experiment(conditions: &str) -> Experiment {
    Loaded::from_str(
        "test.toml",
        &format!("lifetimes = 2\ntrials = 20\nconditions = [{conditions}]\n"),
    )
    .unwrap()
    .resolve()
    .unwrap()
}

fn names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

fn expected(experiment: &Experiment, also: &[&str]) -> Vec<String> {
    let mut names: Vec<String> = output_files(experiment, Outputs::All)
        .into_iter()
        .chain(also.iter().copied())
        .map(String::from)
        .collect();
    names.sort();
    names
}

#[test]
fn a_rerun_with_other_conditions_leaves_none_of_the_previous_run_s_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    std::fs::write(out.join("notes.txt"), "the user's own").unwrap();
    let both = experiment("\"learner\", \"random\", \"last-reward\"");
    reproduce(&both, 1, out, &|_| {}, &|_| {}).unwrap();
    assert!(out.join("fig3c_last-reward_per_trial.png").is_file());
    assert_eq!(names(out), expected(&both, &[MANIFEST, "notes.txt"]));
    assert_eq!(manifest(out), output_files(&both, Outputs::All));

    // Without `last-reward`: its figure goes, the user's file stays.
    let fewer = experiment("\"learner\", \"random\"");
    reproduce(&fewer, 1, out, &|_| {}, &|_| {}).unwrap();
    assert!(!out.join("fig3c_last-reward_per_trial.png").exists());
    assert_eq!(names(out), expected(&fewer, &[MANIFEST, "notes.txt"]));
    assert_eq!(
        std::fs::read_to_string(out.join("notes.txt")).unwrap(),
        "the user's own"
    );
}

#[test]
fn a_manifest_never_removes_anything_outside_the_folder_or_hidden() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(dir.path().join("outside.txt"), "kept").unwrap();
    std::fs::create_dir(out.join(".sim-host-staging-1")).unwrap();
    std::fs::write(out.join(".hidden"), "kept").unwrap();
    std::fs::write(out.join("old.csv"), "an earlier run's").unwrap();
    std::fs::write(
        out.join(MANIFEST),
        "../outside.txt\n.hidden\n.sim-host-staging-1\n/etc/hostname\n\nold.csv\ngone.png\n",
    )
    .unwrap();
    assert_eq!(manifest(&out), ["old.csv", "gone.png"]);
    // A run that writes only new.csv: old.csv goes (gone.png already had).
    let staging = Staging::new(&out).unwrap();
    std::fs::write(staging.path("new.csv"), "this run's").unwrap();
    staging.commit(&["new.csv"]).unwrap();
    assert!(!out.join("old.csv").exists());
    assert!(dir.path().join("outside.txt").is_file());
    assert!(out.join(".hidden").is_file() && out.join(".sim-host-staging-1").is_dir());
    assert_eq!(manifest(&out), ["new.csv"]);
    // A manifest that is not text (or too long) lists nothing: nothing is removed.
    std::fs::write(out.join(MANIFEST), [0xff, 0xfe, b'\n']).unwrap();
    assert!(manifest(&out).is_empty());
    publish(&out, &["other.csv"]).unwrap();
    assert!(out.join("new.csv").is_file(), "not listed, so not removed");
    assert_eq!(manifest(&out), ["other.csv"]);
}
