//! Same seed, same bytes: for one thread or two, and run after run.

use ssrl_lab::conditions::{self, LEARNER, RANDOM};
use ssrl_lab::experiment::{ExperimentSpec, LifetimeSeeds, derive_seed, run_conditions};
use ssrl_lab::experiment_file::{Experiment, ExperimentFile};
use ssrl_lab::reproduce::reproduce;

fn small_experiment(seed: u64) -> Experiment {
    ExperimentFile {
        lifetimes: 3,
        trials: 40,
        seed,
        ..ExperimentFile::default()
    }
    .resolve()
    .unwrap()
}

fn small(seed: u64) -> ExperimentSpec {
    small_experiment(seed).spec
}

#[test]
fn trials_csv_is_byte_identical_for_one_and_two_threads() {
    let experiment = small_experiment(77);
    let one = tempfile::tempdir().unwrap();
    let two = tempfile::tempdir().unwrap();
    let s1 = reproduce(&experiment, 1, one.path(), &|_| {}, &|_| {}).unwrap();
    let s2 = reproduce(&experiment, 2, two.path(), &|_| {}, &|_| {}).unwrap();
    let read = |d: &tempfile::TempDir, f: &str| std::fs::read(d.path().join(f)).unwrap();
    let csv = read(&one, "trials.csv");
    assert_eq!(csv, read(&two, "trials.csv"));
    assert_eq!(read(&one, "summary.json"), read(&two, "summary.json"));
    assert_eq!(read(&one, "experiment.toml"), read(&two, "experiment.toml"));
    assert_eq!(s1, s2);
    // 2 conditions × 3 lifetimes × 40 trials, plus the header.
    assert_eq!(csv.iter().filter(|&&b| b == b'\n').count(), 2 * 3 * 40 + 1);
}

#[test]
fn different_seeds_give_different_lifetimes() {
    let a = run_conditions(&small(1), &[&RANDOM], 2, &|_| {}).unwrap();
    let b = run_conditions(&small(2), &[&RANDOM], 2, &|_| {}).unwrap();
    assert_ne!(a[0].trials, b[0].trials);
    // Within one experiment, lifetimes differ from each other too.
    assert_ne!(a[0].trials, a[1].trials);
}

#[test]
fn seeds_are_derived_and_distinct() {
    let s = LifetimeSeeds::derive(5, 0);
    assert_eq!(s, LifetimeSeeds::derive(5, 0));
    let (learner, random) = (s.condition(0), s.condition(1));
    let all = [
        s.layout,
        learner.controller,
        learner.world,
        random.controller,
        random.world,
        s.lifetime,
    ];
    let unique: std::collections::HashSet<_> = all.iter().collect();
    assert_eq!(unique.len(), all.len());
    assert_ne!(LifetimeSeeds::derive(5, 1).lifetime, s.lifetime);
    assert_ne!(LifetimeSeeds::derive(6, 0).lifetime, s.lifetime);
}

#[test]
fn both_conditions_of_a_lifetime_share_its_layout() {
    let runs = run_conditions(&small(9), &conditions::PAPER, 2, &|_| {}).unwrap();
    for l in 0..3 {
        assert_eq!(runs[l].condition, "learner");
        assert_eq!(runs[3 + l].condition, "random");
        assert_eq!(runs[l].arena, runs[3 + l].arena);
    }
}

#[test]
fn seeds_follow_rand_xoshiro_s_splitmix64_stream() {
    // The reference splitmix64.c's outputs for this state (as rand_xoshiro's own
    // test quotes them): the derivation is SplitMix64 itself.
    assert_eq!(
        derive_seed(1_477_776_061_723_855_037, 0),
        1_985_237_415_132_408_290
    );
    assert_eq!(
        derive_seed(1_477_776_061_723_855_037, 1),
        2_979_275_885_539_914_483
    );
    // A lifetime's seed is the master stream's `lifetime`-th output; a condition's
    // generators are its lifetime stream's outputs 1 + 2s and 2 + 2s.
    let s = LifetimeSeeds::derive(5, 3);
    assert_eq!(s.lifetime, derive_seed(5, 3));
    assert_eq!(s.layout, derive_seed(s.lifetime, 0));
    assert_eq!(s.condition(1).world, derive_seed(s.lifetime, 4));
}

#[test]
fn a_condition_run_alone_gives_the_lifetimes_it_gives_in_the_full_experiment() {
    let spec = small(13);
    let both = run_conditions(&spec, &conditions::PAPER, 2, &|_| {}).unwrap();
    let alone = run_conditions(&spec, &[&LEARNER], 1, &|_| {}).unwrap();
    assert_eq!(&both[..3], &alone[..]);
}
