//! The seed protocols of `docs/beyond.md` and `docs/obstacle.md`: a variant or a
//! parameter is chosen on the training seeds and reported once on the evaluation
//! seeds, so the two lists of a protocol must be disjoint, the evaluation list at least
//! 8 seeds long (a claim about the learner is made over ≥ 8 master seeds), and no test
//! may use one of their seeds (a test tuned on a seed would leak it into the choice).

/// Each protocol: its training sweep, its evaluation sweep, and the fewest training
/// seeds it takes (issue 24 chose among variants on 8; issue 20's parameter grid of 16
/// points ran on 4 seeds of 10 lifetimes each, for the CPU time).
const PROTOCOLS: [(&str, &str, usize); 2] = [
    ("beyond-training.toml", "beyond-evaluation.toml", 8),
    ("obstacle-training.toml", "obstacle-evaluation.toml", 4),
];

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
    let mut protocol = BTreeSet::new();
    for (training, evaluation, fewest) in PROTOCOLS {
        let (training, evaluation) = (seeds_of(training), seeds_of(evaluation));
        assert!(training.len() >= fewest, "training seeds: {training:?}");
        assert!(evaluation.len() >= 8, "evaluation seeds: {evaluation:?}");
        assert!(
            training.is_disjoint(&evaluation),
            "{:?} are in both lists",
            training.intersection(&evaluation).collect::<Vec<_>>()
        );
        protocol.extend(training.union(&evaluation));
    }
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
