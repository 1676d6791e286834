//! The swap and the halves (issue 21, item 10): a swap that would leave a half without
//! trials is refused naming `rewards.swap`, its line and the bound; a lifetime that
//! never swaps has no halves, and the summary says so instead of giving NaN; a window
//! longer than the lifetime is accepted (it never fills), as a snapshot exported from a
//! short run for a longer one needs.

use ssrl_lab::experiment::run_conditions;
use ssrl_lab::experiment_file::{Experiment, Loaded};
use ssrl_lab::summary::{NO_HALVES, summarise};

fn resolve(text: &str) -> Result<Experiment, String> {
    Loaded::from_str("test.toml", text)
        .and_then(|l| l.resolve())
        .map_err(|e| e.to_string())
}

#[test]
fn a_swap_that_leaves_a_half_empty_is_refused_with_its_key_line_and_bound() {
    for (text, expected) in [
        (
            "trials = 30\n[rewards]\nswap = 0\n",
            "test.toml line 3, column 8: rewards.swap = 0: the first swapped trial (0-based) must be in 1..=29 for a lifetime of 30 trials",
        ),
        (
            "trials = 30\n[rewards]\nswap = 30\n",
            "rewards.swap = 30: the first swapped trial (0-based) must be in 1..=29",
        ),
        (
            "trials = 30\n[rewards]\nswap = 4000\n",
            "rewards.swap = 4000: the first swapped trial (0-based) must be in 1..=29",
        ),
    ] {
        let message = resolve(text).expect_err(text);
        assert!(message.contains(expected), "{text:?}: {message}");
    }
    for swap in ["1", "29", "\"halfway\"", "\"never\""] {
        resolve(&format!("trials = 30\n[rewards]\nswap = {swap}\n"))
            .unwrap_or_else(|e| panic!("{swap}: {e}"));
    }
    resolve("trials = 1\n[rewards]\nswap = \"never\"\n").unwrap();
    // Halfway through 1 trial is no swap at all: allowed, and the summary has no halves.
    resolve("trials = 1\n").unwrap();
}

#[test]
fn a_window_longer_than_the_lifetime_is_the_whole_lifetime_and_accepted() {
    let e = resolve("trials = 30\n[learner]\nwindow = 800\n").unwrap();
    assert_eq!(e.spec.window, 800);
    let e =
        resolve("trials = 30\nconditions = [\"reinforce\"]\n[condition.reinforce]\nwindow = 800\n")
            .unwrap();
    assert_eq!(e.spec.trials, 30);
}

#[test]
fn a_lifetime_that_never_swaps_has_no_halves_and_the_summary_says_so() {
    let run = |trials: u32, swap: &str| {
        let e = resolve(&format!(
            "lifetimes = 2\ntrials = {trials}\n[rewards]\nswap = {swap}\n"
        ))
        .unwrap();
        let runs = run_conditions(&e.spec, &e.conditions, 1, &|_| {}).unwrap();
        summarise(&e.spec, &e.conditions, &runs)
    };
    let never = run(20, "\"never\"");
    assert_eq!(never.no_halves, Some(NO_HALVES));
    for c in &never.conditions {
        assert_eq!(c.first_half_means, None, "{}", c.name);
        assert_eq!(c.second_half_means, None, "{}", c.name);
        assert!(c.mean.is_finite());
    }
    assert!(never.ideal_non_learner.as_ref().unwrap().classes.is_empty());
    let json = serde_json::to_string_pretty(&never).unwrap();
    assert!(json.contains("\"first_half_means\": null"), "{json}");
    assert!(json.contains("\"no_halves\": \"the lights' values do not swap"));

    let one_trial = run(1, "\"halfway\"");
    assert_eq!(one_trial.no_halves, Some(NO_HALVES));
    assert!(
        one_trial
            .conditions
            .iter()
            .all(|c| c.first_half_means.is_none())
    );

    let halfway = run(20, "\"halfway\"");
    assert_eq!(halfway.no_halves, None);
    for c in &halfway.conditions {
        let (first, second) = (c.first_half_means.as_ref(), c.second_half_means.as_ref());
        assert!(
            first
                .unwrap()
                .iter()
                .chain(second.unwrap())
                .all(|m| m.is_finite())
        );
    }
    assert_eq!(halfway.ideal_non_learner.as_ref().unwrap().classes.len(), 2);
    let json = serde_json::to_string_pretty(&halfway).unwrap();
    assert!(!json.contains("no_halves"), "absent when there are halves");
}
