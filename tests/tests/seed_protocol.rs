//! The seed protocol of `docs/beyond.md`: variants are chosen on the training seeds and
//! reported once on the evaluation seeds, so the two lists must be disjoint, each at
//! least 8 seeds long, and no test may use one of them (a test tuned on a seed would
//! leak it into the choice).

use std::collections::BTreeSet;
use std::fs;
use std::path::{Path, PathBuf};

use ssrl_lab::sweep::Sweep;
use ssrl_tests::layering::rust_files;

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the repository")
        .to_path_buf()
}

fn seeds_of(file: &str) -> BTreeSet<u64> {
    let sweep = Sweep::load(&root().join("experiments").join(file))
        .unwrap_or_else(|e| panic!("{file}: {e}"));
    sweep.seeds.into_iter().collect()
}

/// The decimal numbers in `text`, as whole tokens: not after a letter, digit, `_` or
/// `.`, not before a `.` (a type suffix, `3101_u64`, is allowed).
fn numbers(text: &str) -> BTreeSet<u64> {
    let bytes = text.as_bytes();
    let mut found = BTreeSet::new();
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i].is_ascii_digit() {
            let start = i;
            while i < bytes.len() && bytes[i].is_ascii_digit() {
                i += 1;
            }
            let before = start.checked_sub(1).map(|j| bytes[j]);
            let joined = |b: u8| b.is_ascii_alphanumeric() || b == b'_' || b == b'.';
            if !before.is_some_and(joined)
                && bytes.get(i) != Some(&b'.')
                && let Ok(n) = text[start..i].parse()
            {
                found.insert(n);
            }
        } else {
            i += 1;
        }
    }
    found
}

#[test]
fn training_and_evaluation_seeds_are_disjoint_and_no_test_uses_them() {
    let training = seeds_of("beyond-training.toml");
    let evaluation = seeds_of("beyond-evaluation.toml");
    assert!(training.len() >= 8, "training seeds: {training:?}");
    assert!(evaluation.len() >= 8, "evaluation seeds: {evaluation:?}");
    assert!(
        training.is_disjoint(&evaluation),
        "{:?} are in both lists",
        training.intersection(&evaluation).collect::<Vec<_>>()
    );
    let protocol: BTreeSet<u64> = training.union(&evaluation).copied().collect();
    let mut sources = Vec::new();
    rust_files(&root(), &mut sources);
    assert!(sources.len() > 100, "found only {} sources", sources.len());
    let this_file = Path::new(file!()).file_name().unwrap();
    for source in sources {
        if source.file_name() == Some(this_file) {
            continue;
        }
        let text = fs::read_to_string(&source).unwrap();
        let used: Vec<u64> = numbers(&text).intersection(&protocol).copied().collect();
        assert!(
            used.is_empty(),
            "{} names the protocol's seeds {used:?}: give the test other seeds",
            source.display()
        );
    }
}

#[test]
fn the_number_scan_finds_whole_numbers_only() {
    assert_eq!(
        numbers("seed(3101), x3102, 3103_u64, 3.3104, [3105, 31066]"),
        BTreeSet::from([3101, 3103, 3105, 31066])
    );
}
