//! `sim-host diagnose` watches the learner without changing it, and detects the
//! absorbing state where it must be.

use ssrl_lab::conditions;
use ssrl_lab::dynamics::diagnose_lifetime;
use ssrl_lab::experiment::run_lifetime;
use ssrl_lab::experiment_file::Loaded;

fn spec(text: &str) -> ssrl_lab::experiment::ExperimentSpec {
    Loaded::from_str("test.toml", text)
        .unwrap()
        .resolve()
        .unwrap()
        .spec
}

#[test]
fn diagnose_gives_the_trials_reproduce_gives() {
    let spec = spec("lifetimes = 2\ntrials = 300\nseed = 5\n");
    for lifetime in 0..2 {
        let watched = diagnose_lifetime(&spec, lifetime).unwrap();
        let plain = run_lifetime(&spec, &conditions::LEARNER, lifetime, &[], &|_| {}).unwrap();
        assert_eq!(watched.run, plain, "lifetime {lifetime}");
        assert_eq!(watched.updates.len(), 300);
        for (u, t) in watched.updates.iter().zip(&plain.trials) {
            assert_eq!(u.reward, t.reward);
            assert_eq!(u.surprise, u.reward - u.expected);
            assert!(u.sigma_min <= u.sigma_mean && u.sigma_mean <= u.sigma_max);
            assert!((0.0..=1.0).contains(&u.last2_share), "{}", u.last2_share);
        }
    }
}

#[test]
fn a_window_full_of_timeouts_is_absorbing_from_the_trial_after_it_filled() {
    // One step per trial: every trial times out (the start faces away from the
    // lights). The 5-trial window holds five penalties after trial 4, so from trial 5
    // every surprise is exactly 0.
    let spec = spec("lifetimes = 1\ntrials = 20\n[learner]\nwindow = 5\n[limits]\nmax_steps = 1\n");
    let watched = diagnose_lifetime(&spec, 0).unwrap();
    assert!(watched.run.trials.iter().all(|t| t.reached.is_none()));
    let surprises: Vec<f32> = watched.updates.iter().map(|u| u.surprise).collect();
    assert!(surprises[..5].iter().all(|&s| s != 0.0), "{surprises:?}");
    assert!(surprises[5..].iter().all(|&s| s == 0.0), "{surprises:?}");
    assert!(!watched.updates[3].window_one_value && watched.updates[4].window_one_value);
    assert_eq!(watched.summary.absorbed_from, Some(5));
    assert_eq!(watched.summary.lock_in, [None, None]);
    // Nothing moves once absorbed.
    let last = watched.updates.last().unwrap();
    assert_eq!((last.dmu_bias, last.dmu_light), (0.0, 0.0));
}

#[test]
fn the_timeline_legend_names_the_run_s_light_values_not_the_paper_s() {
    let spec = spec("lifetimes = 1\ntrials = 40\nseed = 5\n[rewards]\nvalues = [0.8, 0.4, 0.2]\n");
    let lifetime = diagnose_lifetime(&spec, 0).unwrap();
    let texts: Vec<String> = ssrl_lab::dynamics_figures::timeline_legend(&[lifetime])
        .into_iter()
        .map(|e| e.text)
        .collect();
    let on = |v: &str| {
        texts
            .iter()
            .any(|t| t.contains("locked in") && t.ends_with(v))
    };
    assert!(
        on("then worth 0.8") && on("worth 0.4") && on("then worth 0.2"),
        "{texts:?}"
    );
    let locks: Vec<&String> = texts.iter().filter(|t| t.contains("locked in")).collect();
    assert_eq!(locks.len(), 3, "{texts:?}");
    assert!(
        !locks.iter().any(|t| t.contains("0.9") || t.contains("0.1")),
        "{texts:?}"
    );
}
