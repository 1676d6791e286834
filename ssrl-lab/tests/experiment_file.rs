//! Experiments as files: the repo's paper.toml is the built-in default and the paper's
//! experiment; the window follows the lifetime; a window's numbers do not depend on
//! the host learner's capacity; bad files are refused naming the key and its line;
//! the resolved experiment parses back to itself.

use ssrl_lab::conditions::{Build, ControllerCondition, LEARNER, RANDOM};
use ssrl_lab::experiment::{ExperimentSpec, run_conditions, run_lifetime, window_for};
use ssrl_lab::experiment_file::{Experiment, ExperimentFile, Loaded, PAPER_TOML};
use ssrl_nostd::DefaultRng;
use ssrl_nostd::paper::PaperLearner;

fn resolve(text: &str) -> Result<Experiment, String> {
    Loaded::from_str("test.toml", text)
        .and_then(|l| l.resolve())
        .map_err(|e| e.to_string())
}

#[test]
fn the_repo_s_paper_toml_is_the_built_in_default_and_the_paper_s_experiment() {
    let on_disk = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../experiments/paper.toml"
    ))
    .unwrap();
    assert_eq!(on_disk, PAPER_TOML);
    let experiment = Loaded::builtin().resolve().unwrap();
    // The same spec as the built-in one, which was made in code and so records no file.
    assert!(experiment.spec.file.is_some());
    let from_code = ExperimentSpec {
        file: None,
        ..experiment.spec
    };
    assert_eq!(from_code, ExperimentSpec::paper(1));
    assert_eq!(experiment.spec.window, 800);
    let names: Vec<&str> = experiment.conditions.iter().map(|c| c.name()).collect();
    assert_eq!(names, ["learner", "random"]);
    // An empty file is the same experiment: every key defaults to paper.toml's value.
    assert_eq!(resolve("").unwrap().spec, experiment.spec);
}

#[test]
fn the_default_window_is_20_percent_of_the_lifetime_rounded() {
    for (trials, window) in [
        (4000, 800),
        (2000, 400),
        (30, 6),
        (301, 60),
        (303, 61),
        (2, 1),
    ] {
        assert_eq!(window_for(trials, 20.0), window, "{trials} trials");
        let e = resolve(&format!("trials = {trials}")).unwrap();
        assert_eq!(e.spec.window, window, "{trials} trials");
    }
    // 2.5 trials rounds up (halves up).
    assert_eq!(window_for(10, 25.0), 3);
    assert_eq!(
        resolve("trials = 2000\n[learner]\nwindow = 123")
            .unwrap()
            .spec
            .window,
        123
    );
    assert_eq!(
        resolve("trials = 2000\n[learner]\nwindow = \"10%\"")
            .unwrap()
            .spec
            .window,
        200
    );
}

/// The paper's learner, `Learner<19, 2, 800>`, as a condition on the learner's seed
/// stream: what the registry ran before windows had a runtime length.
static PAPER_LEARNER: ControllerCondition<PaperLearner> = ControllerCondition {
    name: "learner",
    description: "PaperLearner (capacity 800)",
    seed_stream: 0,
    defaults: ssrl_lab::conditions::Defaults::Learner,
    per_trial_figure: "unused.png",
    lights: Some(|build: &Build, rng: &mut DefaultRng| PaperLearner::new(build.config, rng)),
    obstacles: None,
};

#[test]
fn the_host_learner_gives_the_paper_learner_s_lifetimes() {
    // Capacity 100,000 with a window of 800 against capacity 800: the same trials.
    let spec = ExperimentSpec {
        lifetimes: 2,
        trials: 1000,
        ..ExperimentSpec::paper(5)
    };
    assert_eq!(spec.window, 800);
    for lifetime in 0..2 {
        let host = run_lifetime(&spec, &LEARNER, lifetime, &[], &|_| {}).unwrap();
        let paper = run_lifetime(&spec, &PAPER_LEARNER, lifetime, &[], &|_| {}).unwrap();
        assert_eq!(host.trials, paper.trials, "lifetime {lifetime}");
    }
    // A shorter window changes the learner's trials (and not the random control's).
    let short = ExperimentSpec { window: 50, ..spec };
    let a = run_conditions(&spec, &[&LEARNER, &RANDOM], 2, &|_| {}).unwrap();
    let b = run_conditions(&short, &[&LEARNER, &RANDOM], 2, &|_| {}).unwrap();
    assert_ne!(a[0].trials, b[0].trials);
    assert_eq!(a[2].trials, b[2].trials);
}

#[test]
fn the_resolved_experiment_parses_back_to_itself() {
    let text = "trials = 600\nseed = 9\nconditions = [\"random\"]\n[learner]\neta_mu = 0.3\nwindow = \"10%\"\n[arena]\nlight_wall = \"east\"\nlights = [0.3, 0.7]\n[rewards]\nvalues = [1.0, -0.5]\nswap = 100\n";
    let e = resolve(text).unwrap();
    assert_eq!(e.spec.window, 60);
    let written = e.to_toml();
    assert!(written.contains("window = 60"), "{written}");
    let again = resolve(&written).unwrap();
    assert_eq!(again.spec, e.spec);
    assert_eq!(again.to_toml(), written);
    assert_eq!(again.file, e.file);
    let names: Vec<&str> = again.conditions.iter().map(|c| c.name()).collect();
    assert_eq!(names, ["random"]);
}

/// `text` is refused; the message holds every one of `expected`.
fn assert_refused(text: &str, expected: &[&str]) {
    let message = resolve(text).expect_err(text);
    for part in expected {
        assert!(message.contains(part), "{text:?}: {message}");
    }
}

#[test]
fn bad_files_are_refused_with_the_key_s_name_and_line() {
    // Unknown keys, top level, in a section, in an inline table.
    assert_refused(
        "trials = 10\nlifetime = 3\n",
        &["test.toml line 2", "lifetime: unknown field `lifetime`"],
    );
    assert_refused(
        "[learner]\n\netamu = 0.3\n",
        &["line 3", "learner.etamu: unknown field `etamu`"],
    );
    assert_refused(
        "robot = { time_stop = 0.1 }\n",
        &["line 1", "robot.time_stop: unknown field"],
    );
    // Wrong types.
    assert_refused(
        "trials = \"many\"\n",
        &["line 1", "trials: invalid type: string \"many\""],
    );
    assert_refused("lifetimes = -3\n", &["line 1", "lifetimes"]);
    assert_refused(
        "[arena]\nlight_wall = \"up\"\n",
        &["line 2", "arena.light_wall: unknown variant `up`"],
    );
    // Out of range, each naming its key and line.
    for (text, key, line) in [
        ("trials = 0\n", "trials = 0", "line 1"),
        ("lifetimes = 10001\n", "lifetimes = 10001", "line 1"),
        (
            "[learner]\neta_mu = -0.5\n",
            "learner.eta_mu = -0.5",
            "line 2",
        ),
        (
            "[learner]\ndiscount_sigma = 1.5\n",
            "learner.discount_sigma = 1.5",
            "line 2",
        ),
        (
            "[learner]\nwindow = 100001\n",
            "learner.window = 100001",
            "line 2",
        ),
        ("[learner]\nwindow = 0\n", "learner.window = 0", "line 2"),
        (
            "[limits]\nmax_steps = 0\n",
            "limits.max_steps = 0",
            "line 2",
        ),
        (
            "[task]\nwheel_scale = 0.0\n",
            "task.wheel_scale = 0.0",
            "line 2",
        ),
        ("[arena]\nside = 10.0\n", "arena.side = 10.0", "line 2"),
        (
            "[arena]\nlights = [0.5, 0.2, 0.7]\n",
            "arena.lights = [0.5, 0.2, 0.7]",
            "line 2",
        ),
        (
            "[arena]\nlights = [0.1, 0.2, 0.3, 0.4]\n",
            "arena.lights",
            "line 2",
        ),
        (
            "[arena]\nlight_width = 40.0\n",
            "arena.light_width = 40.0",
            "line 2",
        ),
        (
            "[rewards]\nvalues = [0.9, 1e300, 0.1]\n",
            "rewards.values",
            "line 2",
        ),
        (
            "[robot]\ntime_step = 2.0\n",
            "robot.time_step = 2.0",
            "line 2",
        ),
        ("conditions = []\n", "conditions = []", "line 1"),
        (
            "conditions = [\"learner\", \"nobody\"]\n",
            "unknown condition `nobody` (known: learner, random, braitenberg, all-previous,",
            "line 1",
        ),
        (
            "conditions = [\"random\", \"random\"]\n",
            "named twice",
            "line 1",
        ),
    ] {
        assert_refused(text, &[key, line]);
    }
    // A rule broken by a default: the message names the default key.
    assert_refused(
        "[learner]\nsigma_max = 0.5\n",
        &[
            "learner.sigma_init = 0.9",
            "is not in the file: this is its default",
        ],
    );
    // Syntax errors have their line too.
    assert_refused("[learner\n", &["line 1"]);
}

#[test]
fn overrides_are_named_by_their_origin_and_refuse_unknown_keys() {
    let mut loaded = Loaded::builtin();
    let err = loaded
        .set(
            "learner.etamu",
            toml::Value::Float(0.1),
            "--set learner.etamu=0.1",
        )
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("--set learner.etamu=0.1: unknown key `learner.etamu`"),
        "{err}"
    );
    let err = loaded
        .set(
            "arena.lights",
            toml::Value::String("x".into()),
            "sweep.toml line 4",
        )
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("sweep.toml line 4: arena.lights: invalid type"),
        "{err}"
    );
    // A refused override changes nothing.
    assert_eq!(loaded.file, ExperimentFile::default());
    loaded
        .set(
            "learner.eta_mu",
            toml::Value::Float(-1.0),
            "--set learner.eta_mu=-1",
        )
        .unwrap();
    let err = loaded.resolve().unwrap_err().to_string();
    assert!(
        err.contains("--set learner.eta_mu=-1: learner.eta_mu = -1.0: must be finite and >= 0"),
        "{err}"
    );
}

#[test]
fn a_rule_between_two_keys_says_the_other_key_s_value() {
    // The mistake is sigma_min's, but sigma_max is the field refused: say both.
    let mut loaded = Loaded::builtin();
    loaded
        .set(
            "learner.sigma_min",
            toml::Value::Float(2.0),
            "--set learner.sigma_min=2",
        )
        .unwrap();
    let err = loaded.resolve().unwrap_err().to_string();
    assert!(
        err.contains("learner.sigma_max = 1.0: must be finite and >= learner.sigma_min (learner.sigma_min is 2)"),
        "{err}"
    );
    let mut loaded = Loaded::builtin();
    loaded
        .set("learner.sigma_init", toml::Value::Float(5.0), "--set")
        .unwrap();
    let err = loaded.resolve().unwrap_err().to_string();
    assert!(
        err.contains("(learner.sigma_min is 0.05, learner.sigma_max 1)"),
        "{err}"
    );
}
