//! A short experiment (8 lifetimes of 300 trials): the learner, with the paper's settings, beats the random
//! control on these fixed seeds. Lifetimes are shortened (the swap at trial 150); the learner's reward window stays the paper's 800 trials.

use ssrl_lab::conditions;
use ssrl_lab::experiment::{ExperimentSpec, run_conditions};
use ssrl_lab::stats;

#[test]
fn the_learner_beats_the_random_control() {
    let spec = ExperimentSpec {
        lifetimes: 8,
        trials: 300,
        ..ExperimentSpec::paper(42)
    };
    let runs = run_conditions(&spec, &conditions::PAPER, 2, &|_| {}).unwrap();
    let means = |c: &str| -> Vec<f64> {
        runs.iter()
            .filter(|r| r.condition == c)
            .map(|r| r.mean_reward())
            .collect()
    };
    let (learner, random) = (means("learner"), means("random"));
    let (l, r) = (stats::mean(&learner), stats::mean(&random));
    // Measured (74 cm, 1/30 s): 0.418 vs 0.236.
    assert!(
        l > r + 0.05,
        "learner {l:.3} vs random {r:.3} ({learner:?} vs {random:?})"
    );
    let ahead = learner.iter().zip(&random).filter(|(a, b)| a > b).count();
    // Measured: 8 of 8 (lowest learner lifetime 0.324, highest random 0.254).
    assert!(
        ahead >= 6,
        "ahead in {ahead} of {}: {learner:?} vs {random:?}",
        learner.len()
    );
    // The random control learns nothing: its second half is no better than its first.
    let halves: Vec<(f64, f64)> = runs
        .iter()
        .filter(|r| r.condition == "random")
        .map(|r| (r.mean_reward_in(0, 150), r.mean_reward_in(150, 300)))
        .collect();
    let (first, second): (Vec<f64>, Vec<f64>) = halves.into_iter().unzip();
    assert!((stats::mean(&first) - stats::mean(&second)).abs() < 0.1);
}
