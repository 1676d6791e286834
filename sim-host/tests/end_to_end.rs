//! A short experiment (8 lifetimes of 300 trials): the learner, with the paper's settings, beats the random
//! control on these fixed seeds. Lifetimes are shortened (the swap at trial 150); the learner's reward window stays the paper's 800 trials.

use sim_host::experiment::{Condition, ExperimentSpec, run_conditions};
use sim_host::stats;

#[test]
fn the_learner_beats_the_random_control() {
    let spec = ExperimentSpec {
        lifetimes: 8,
        trials: 300,
        ..ExperimentSpec::paper(42)
    };
    let runs = run_conditions(&spec, &Condition::ALL, 2, &|_| {}).unwrap();
    let means = |c: Condition| -> Vec<f64> {
        runs.iter()
            .filter(|r| r.condition == c)
            .map(|r| r.mean_reward())
            .collect()
    };
    let (learner, random) = (means(Condition::Learner), means(Condition::Random));
    let (l, r) = (stats::mean(&learner), stats::mean(&random));
    assert!(
        l > r + 0.05,
        "learner {l:.3} vs random {r:.3} ({learner:?} vs {random:?})"
    );
    let ahead = learner.iter().zip(&random).filter(|(a, b)| a > b).count();
    assert!(
        ahead >= 3,
        "ahead in {ahead} of 4: {learner:?} vs {random:?}"
    );
    // The random control learns nothing: its second half is no better than its first.
    let halves: Vec<(f64, f64)> = runs
        .iter()
        .filter(|r| r.condition == Condition::Random)
        .map(|r| (r.mean_reward_in(0, 150), r.mean_reward_in(150, 300)))
        .collect();
    let (first, second): (Vec<f64>, Vec<f64>) = halves.into_iter().unzip();
    assert!((stats::mean(&first) - stats::mean(&second)).abs() < 0.1);
}
