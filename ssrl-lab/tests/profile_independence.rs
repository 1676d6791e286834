//! The default run gives the same bytes whatever the build profile: this test is built
//! with the test profile (opt-level 1, no LTO, debug assertions on) and compares its run
//! with `docs/figures/`, which the release profile wrote (`./x sim-host reproduce --out
//! docs/figures`). Rust does not reorder or fuse floating-point operations at any
//! optimisation level, so a difference here is a real dependence on the profile (or a
//! stale `docs/figures/`: regenerate it with that command).

use std::path::Path;

use ssrl_lab::experiment_file::Experiment;
use ssrl_lab::reproduce::{Outputs, TRIALS_CSV, output_files, reproduce};

#[test]
fn the_default_run_in_the_test_profile_equals_the_release_run_in_docs_figures() {
    let committed = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/figures");
    let experiment = Experiment::paper(1);
    let out = tempfile::tempdir().unwrap();
    reproduce(&experiment, 2, out.path(), &|_| {}, &|_| {}).unwrap();
    // trials.csv (8 MB) is not committed; summary.json holds every trial's statistics.
    let files: Vec<&str> = output_files(&experiment, Outputs::All)
        .into_iter()
        .filter(|&f| f != TRIALS_CSV)
        .collect();
    assert!(files.len() >= 7, "{files:?}");
    let differing: Vec<&str> = files
        .iter()
        .copied()
        .filter(|f| {
            let ours = std::fs::read(out.path().join(f)).unwrap();
            let theirs = std::fs::read(committed.join(f))
                .unwrap_or_else(|e| panic!("docs/figures/{f}: {e}"));
            ours != theirs
        })
        .collect();
    assert!(
        differing.is_empty(),
        "these files of the default run differ from docs/figures/ (written by the release \
         profile): {differing:?}; regenerate with `./x sim-host reproduce --out docs/figures` if the \
         change is meant"
    );
}
