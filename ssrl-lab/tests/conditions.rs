//! Each condition owns its parameters (issue 24, item 1): it gives the same lifetimes,
//! bit for bit, whatever runs beside it, and the experiment file sets them per
//! condition (`[condition.<name>]`, `--set condition.<name>.<key>=...`).

use ssrl_lab::conditions::{self, Defaults, REINFORCE_CONFIG, SRV_CONFIG, parameters_of};
use ssrl_lab::experiment::{LifetimeRun, run_conditions};
use ssrl_lab::experiment_file::{Experiment, Loaded};
use ssrl_lab::summary::summarise;

/// A small experiment: `text` over 2 lifetimes of 12 trials, the conditions `names`.
fn experiment(text: &str, names: &[&str]) -> Experiment {
    let mut loaded = Loaded::from_str("small.toml", text).unwrap();
    loaded
        .set("lifetimes", toml::Value::Integer(2), "test")
        .unwrap();
    loaded
        .set("trials", toml::Value::Integer(12), "test")
        .unwrap();
    let list = names.iter().map(|n| toml::Value::String(n.to_string()));
    loaded
        .set("conditions", toml::Value::Array(list.collect()), "test")
        .unwrap();
    loaded.resolve().unwrap()
}

/// The lifetimes of `name` in a run of `experiment`.
fn lifetimes_of(experiment: &Experiment, name: &str) -> Vec<LifetimeRun> {
    run_conditions(&experiment.spec, &experiment.conditions, 2, &|_| {})
        .unwrap()
        .into_iter()
        .filter(|r| r.condition == name)
        .collect()
}

/// A lifetime's index, its swap trial, and every trial's reward bits and steps.
type Bits = (u32, u32, Vec<(u32, u32)>);

/// Every reward's bits and every trial's steps: equal means bit-identical.
fn bits(runs: &[LifetimeRun]) -> Vec<Bits> {
    runs.iter()
        .map(|r| {
            let trials = r.trials.iter().map(|t| (t.reward.to_bits(), t.steps));
            (r.lifetime, r.arena.change_trial(), trials.collect())
        })
        .collect()
}

#[test]
fn every_condition_gives_the_same_lifetimes_alone_and_beside_another() {
    // Each condition in each task it runs: the paper's lights, and the obstacles.
    let obstacles = include_str!("../../experiments/obstacle.toml");
    let tasks = [("", "lights"), (obstacles, "obstacles")];
    let mut runs = 0;
    for c in conditions::ALL {
        let name = c.name();
        for (text, task) in tasks {
            let kind = experiment(text, &["learner"]).spec.kind;
            if !c.runs(&kind) {
                continue;
            }
            let alone = lifetimes_of(&experiment(text, &[name]), name);
            assert_eq!(alone.len(), 2, "{name} ({task})");
            let other = if name == "learner" {
                "reinforce"
            } else {
                "learner"
            };
            let beside = lifetimes_of(&experiment(text, &[other, name]), name);
            assert_eq!(
                bits(&alone),
                bits(&beside),
                "{name} beside {other} ({task})"
            );
            assert_eq!(alone, beside, "{name} beside {other} ({task})");
            runs += 1;
        }
    }
    // Every condition of the table but braitenberg runs the lights; five run the
    // obstacles (learner, random, braitenberg, reinforce, srv).
    assert_eq!(runs, conditions::ALL.len() - 1 + 5);
}

#[test]
fn the_baselines_run_at_their_own_rates_whatever_the_learner_s_are() {
    // The bug of issue 24: `--conditions learner,reinforce` ran REINFORCE at the
    // learner's eta = 0.5 instead of its own 0.05.
    let paper = experiment("", &["learner", "reinforce", "srv"]);
    let other = experiment(
        "[learner]\neta_mu = 0.25\neta_sigma = 0.3\n",
        &["learner", "reinforce", "srv"],
    );
    for name in ["reinforce", "srv"] {
        assert_eq!(
            bits(&lifetimes_of(&paper, name)),
            bits(&lifetimes_of(&other, name)),
            "{name}"
        );
    }
    assert_ne!(
        bits(&lifetimes_of(&paper, "learner")),
        bits(&lifetimes_of(&other, "learner"))
    );
    let spec = &paper.spec;
    let reinforce = conditions::by_name("reinforce").unwrap();
    let srv = conditions::by_name("srv").unwrap();
    assert_eq!(parameters_of(spec, reinforce).config, REINFORCE_CONFIG);
    assert_eq!(parameters_of(spec, reinforce).config.eta_mu, 0.05);
    assert_eq!(parameters_of(spec, reinforce).window, 2); // 20 % of 12 trials
    assert_eq!(parameters_of(spec, srv).config, SRV_CONFIG);
    assert_eq!((SRV_CONFIG.eta_mu, SRV_CONFIG.eta_sigma), (0.05, 0.1));
    assert_eq!(parameters_of(spec, &conditions::LEARNER).config.eta_mu, 0.5);
}

#[test]
fn a_condition_table_of_the_file_and_a_set_override_are_the_same() {
    let from_file = experiment(
        "[condition.reinforce]\neta_mu = 0.2\nwindow = 5\n",
        &["learner", "reinforce"],
    );
    let mut loaded = Loaded::from_str("small.toml", "").unwrap();
    for (key, value) in [
        ("lifetimes", toml::Value::Integer(2)),
        ("trials", toml::Value::Integer(12)),
        ("condition.reinforce.eta_mu", toml::Value::Float(0.2)),
        ("condition.reinforce.window", toml::Value::Integer(5)),
    ] {
        loaded.set(key, value, "--set").unwrap();
    }
    let list = ["learner", "reinforce"].map(|n| toml::Value::String(n.into()));
    loaded
        .set("conditions", toml::Value::Array(list.to_vec()), "--set")
        .unwrap();
    let from_set = loaded.resolve().unwrap();
    assert_eq!(from_file.spec, from_set.spec);
    let reinforce = conditions::by_name("reinforce").unwrap();
    let p = parameters_of(&from_file.spec, reinforce);
    assert_eq!((p.config.eta_mu, p.window), (0.2, 5));
    assert_eq!(p.config.sigma_init, REINFORCE_CONFIG.sigma_init);
    // A different rate gives different lifetimes; the learner's do not change.
    let default = experiment("", &["learner", "reinforce"]);
    assert_ne!(
        bits(&lifetimes_of(&default, "reinforce")),
        bits(&lifetimes_of(&from_file, "reinforce"))
    );
    assert_eq!(
        bits(&lifetimes_of(&default, "learner")),
        bits(&lifetimes_of(&from_file, "learner"))
    );
    // The resolved file keeps the table, so experiment.toml repeats the run.
    let again = Loaded::from_str("experiment.toml", &from_file.to_toml())
        .unwrap()
        .resolve()
        .unwrap();
    assert_eq!(again.spec, from_file.spec);
    // A learner-family condition set by name takes the rest from [learner].
    let variant = experiment(
        "[learner]\nsigma_init = 0.8\n[condition.bounded-mu]\neta_mu = 0.1\n",
        &["bounded-mu"],
    );
    let p = parameters_of(&variant.spec, conditions::by_name("bounded-mu").unwrap());
    assert_eq!((p.config.eta_mu, p.config.sigma_init), (0.1, 0.8));
}

#[test]
fn a_summary_records_each_condition_s_parameters() {
    let e = experiment("[condition.srv]\neta_sigma = 0.2\n", &["random", "srv"]);
    let runs = run_conditions(&e.spec, &e.conditions, 2, &|_| {}).unwrap();
    let summary = summarise(&e.spec, &e.conditions, &runs);
    let json = serde_json::to_value(&summary).unwrap();
    let records = json["parameters"]["derived"]["conditions"]
        .as_array()
        .unwrap();
    assert_eq!(records[0]["name"], "random");
    assert_eq!(records[0]["parameters"]["eta_mu"], 0.5);
    assert_eq!(records[0]["parameters"]["window"], 2);
    assert_eq!(records[1]["name"], "srv");
    assert_eq!(records[1]["parameters"]["eta_mu"], 0.05f32 as f64);
    assert_eq!(records[1]["parameters"]["eta_sigma"], 0.2f32 as f64);
    let experiment = &json["parameters"]["experiment"];
    assert_eq!(experiment["learner"]["eta_mu"], 0.5);
    assert_eq!(experiment["condition"]["srv"]["eta_sigma"], 0.2);
}

#[test]
fn bad_condition_parameters_are_refused_with_the_key_line_value_and_range() {
    let refusal = |text: &str| {
        Loaded::from_str("bad.toml", text)
            .and_then(|l| l.resolve())
            .unwrap_err()
            .to_string()
    };
    let m = refusal("conditions = [\"reinforce\"]\n[condition.reinforce]\neta_mu = -1.0\n");
    assert!(
        m.contains("bad.toml line 3")
            && m.contains("condition.reinforce.eta_mu = -1.0: must be finite and >= 0"),
        "{m}"
    );
    let m = refusal("[condition.srv]\nsigma_init = 2.0\n");
    assert!(
        m.contains("line 2")
            && m.contains("condition.srv.sigma_init = 2.0: must lie in [sigma_min, sigma_max]"),
        "{m}"
    );
    let m = refusal("[condition.reinforce]\netta_mu = 0.1\n");
    assert!(
        m.contains("line 2") && m.contains("unknown field `etta_mu`"),
        "{m}"
    );
    let m = refusal("[condition.reinforcee]\neta_mu = 0.1\n");
    assert!(
        m.contains("condition.reinforcee") && m.contains("unknown condition `reinforcee`"),
        "{m}"
    );
    let m = refusal("trials = 1000000\nconditions = [\"reinforce\"]\n[learner]\nwindow = 800\n");
    assert!(
        m.contains("condition.reinforce.window") && m.contains("at most 100000 trials"),
        "{m}"
    );
    let mut loaded = Loaded::from_str("ok.toml", "").unwrap();
    for (key, expected) in [
        (
            "condition.reinforce.eta",
            "condition.reinforce.eta: unknown field `eta`, expected one of `eta_mu`",
        ),
        ("condition.nope.eta_mu", "unknown condition `nope`"),
        ("condition.reinforce", "condition.<name>.<key>"),
    ] {
        let m = loaded
            .set(key, toml::Value::Float(0.1), "--set x")
            .unwrap_err()
            .to_string();
        assert!(m.contains("--set x") && m.contains(expected), "{m}");
    }
    loaded
        .set(
            "condition.reinforce.eta_mu",
            toml::Value::Float(-2.0),
            "--set y",
        )
        .unwrap();
    let m = loaded.resolve().unwrap_err().to_string();
    assert!(
        m.contains("--set y: condition.reinforce.eta_mu = -2.0: must be finite and >= 0"),
        "{m}"
    );
}

#[test]
fn the_table_s_names_and_seed_streams_are_distinct_and_the_baselines_own_theirs() {
    let mut streams: Vec<u64> = conditions::ALL.iter().map(|c| c.seed_stream()).collect();
    streams.sort_unstable();
    streams.dedup();
    assert_eq!(streams.len(), conditions::ALL.len());
    let mut names = conditions::names();
    names.sort_unstable();
    names.dedup();
    assert_eq!(names.len(), conditions::ALL.len());
    for c in conditions::ALL {
        let own = matches!(c.defaults(), Defaults::Own { .. });
        assert_eq!(
            own,
            ["srv", "reinforce"].contains(&c.name()),
            "{}",
            c.name()
        );
    }
}

#[test]
fn a_condition_table_has_the_learner_section_s_keys() {
    // `[condition.<name>]` is `[learner]` with every field optional (and no `start`): a
    // parameter added to one and not the other fails here.
    use ssrl_lab::experiment_file::{ConditionSection, LearnerSection, Window};
    let keys = |v: toml::Value| -> Vec<String> {
        let mut k: Vec<String> = v.as_table().unwrap().keys().cloned().collect();
        k.sort();
        k
    };
    let learner = keys(toml::Value::try_from(LearnerSection::default()).unwrap());
    let all = ConditionSection {
        eta_mu: Some(0.1),
        eta_sigma: Some(0.1),
        discount_mu: Some(0.1),
        discount_sigma: Some(0.1),
        sigma_min: Some(0.1),
        sigma_max: Some(0.1),
        sigma_init: Some(0.1),
        mu_init_min: Some(0.1),
        mu_init_max: Some(0.1),
        window: Some(Window::Trials(1)),
    };
    let condition = keys(toml::Value::try_from(all).unwrap());
    assert_eq!(
        learner, condition,
        "[learner] (without start) and [condition.<name>]"
    );
}

#[test]
fn the_summary_records_the_experiment_file_itself_and_only_derived_values_beside_it() {
    // One type (issue 19): summary.json's `parameters.experiment` is the resolved file,
    // so a parameter added to a section of ExperimentFile is recorded with its key.
    let e = experiment(
        "trials = 12\n[condition.srv]\neta_sigma = 0.2\n",
        &["learner", "srv"],
    );
    let runs = run_conditions(&e.spec, &e.conditions, 1, &|_| {}).unwrap();
    let json = serde_json::to_value(summarise(&e.spec, &e.conditions, &runs)).unwrap();
    let parameters = json["parameters"].as_object().unwrap();
    let mut keys: Vec<&String> = parameters.keys().collect();
    keys.sort();
    assert_eq!(keys, ["derived", "experiment"]);
    assert_eq!(
        parameters["experiment"],
        serde_json::to_value(&e.file).unwrap()
    );
    let back: ssrl_lab::experiment_file::ExperimentFile =
        serde_json::from_value(parameters["experiment"].clone()).unwrap();
    assert_eq!(back, e.file, "the record reads back as the file");
    let derived = parameters["derived"].as_object().unwrap();
    let mut keys: Vec<&String> = derived.keys().collect();
    keys.sort();
    assert_eq!(
        keys,
        ["arena", "camera", "conditions", "seed_derivation", "start"]
    );
    let configured = serde_json::to_value(&e.file.arena).unwrap();
    for key in derived["arena"].as_object().unwrap().keys() {
        assert!(
            configured.get(key).is_none(),
            "derived.arena.{key} repeats [arena]"
        );
    }
    // Each condition's parameters, as run, have [learner]'s names.
    let learner = serde_json::to_value(&e.file.learner).unwrap();
    let ran = &derived["conditions"][0]["parameters"];
    let mut names: Vec<&String> = ran.as_object().unwrap().keys().collect();
    let mut expected: Vec<&String> = learner.as_object().unwrap().keys().collect();
    names.sort();
    expected.sort();
    assert_eq!(names, expected);
}
