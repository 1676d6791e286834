//! Same seed, same bytes: for one thread or two, and run after run.

use sim_host::experiment::{Condition, ExperimentSpec, LifetimeSeeds, run_conditions};
use sim_host::reproduce::reproduce;

fn small(seed: u64) -> ExperimentSpec {
    ExperimentSpec {
        lifetimes: 3,
        trials: 40,
        ..ExperimentSpec::paper(seed)
    }
}

#[test]
fn trials_csv_is_byte_identical_for_one_and_two_threads() {
    let spec = small(77);
    let one = tempfile::tempdir().unwrap();
    let two = tempfile::tempdir().unwrap();
    let s1 = reproduce(&spec, 1, one.path(), &|_| {}).unwrap();
    let s2 = reproduce(&spec, 2, two.path(), &|_| {}).unwrap();
    let read = |d: &tempfile::TempDir, f: &str| std::fs::read(d.path().join(f)).unwrap();
    let csv = read(&one, "trials.csv");
    assert_eq!(csv, read(&two, "trials.csv"));
    assert_eq!(read(&one, "summary.json"), read(&two, "summary.json"));
    assert_eq!(s1, s2);
    // 2 conditions × 3 lifetimes × 40 trials, plus the header.
    assert_eq!(csv.iter().filter(|&&b| b == b'\n').count(), 2 * 3 * 40 + 1);
}

#[test]
fn different_seeds_give_different_lifetimes() {
    let a = run_conditions(&small(1), &[Condition::Random], 2, &|_| {}).unwrap();
    let b = run_conditions(&small(2), &[Condition::Random], 2, &|_| {}).unwrap();
    assert_ne!(a[0].trials, b[0].trials);
    // Within one experiment, lifetimes differ from each other too.
    assert_ne!(a[0].trials, a[1].trials);
}

#[test]
fn seeds_are_derived_and_distinct() {
    let s = LifetimeSeeds::derive(5, 0);
    assert_eq!(s, LifetimeSeeds::derive(5, 0));
    let all = [
        s.layout,
        s.learner_controller,
        s.learner_world,
        s.random_controller,
        s.random_world,
        s.lifetime,
    ];
    let unique: std::collections::HashSet<_> = all.iter().collect();
    assert_eq!(unique.len(), all.len());
    assert_ne!(LifetimeSeeds::derive(5, 1).lifetime, s.lifetime);
    assert_ne!(LifetimeSeeds::derive(6, 0).lifetime, s.lifetime);
}

#[test]
fn both_conditions_of_a_lifetime_share_its_layout() {
    let runs = run_conditions(&small(9), &Condition::ALL, 2, &|_| {}).unwrap();
    for l in 0..3 {
        assert_eq!(runs[l].condition, Condition::Learner);
        assert_eq!(runs[3 + l].condition, Condition::Random);
        assert_eq!(runs[l].layout, runs[3 + l].layout);
    }
}
