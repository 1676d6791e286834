//! The obstacle task in the lab: `experiments/obstacle.toml` resolves and runs through
//! the same runner, statistics, tables and figures as the paper's task; its results do
//! not depend on the threads or on which conditions run beside each other; a bad
//! `[obstacles]` section, a condition without a controller for the task and a snapshot
//! to start from are refused before any trial, naming the key.

use rand_core::SeedableRng;
use ssrl_arena::ObstacleWorld;
use ssrl_lab::conditions::{self, Condition};
use ssrl_lab::experiment::{LifetimeArena, TaskKind, run_conditions};
use ssrl_lab::experiment_file::{Experiment, Loaded};
use ssrl_lab::reproduce::{self, Outputs, output_files};
use ssrl_nostd::DefaultRng;
use ssrl_nostd::drive::WheelSpeeds;
use ssrl_nostd::hal::{Actuator, Arena, ControlClock};

const OBSTACLE_TOML: &str = include_str!("../../experiments/obstacle.toml");

/// `experiments/obstacle.toml` with `overrides` (`key=value`, TOML values).
fn obstacle(overrides: &[(&str, &str)]) -> Experiment {
    try_obstacle(overrides).unwrap()
}

fn try_obstacle(overrides: &[(&str, &str)]) -> Result<Experiment, ssrl_lab::SimError> {
    let mut loaded = Loaded::from_str("obstacle.toml", OBSTACLE_TOML)?;
    for (key, value) in overrides {
        let origin = format!("--set {key}={value}");
        loaded.set(key, ssrl_lab::experiment_file::parse_value(value), &origin)?;
    }
    loaded.resolve()
}

/// A short obstacle experiment (2 lifetimes × 30 trials, 60-step trials).
fn short(conditions: &str, seed: u64) -> Experiment {
    obstacle(&[
        ("conditions", conditions),
        ("lifetimes", "2"),
        ("trials", "30"),
        ("limits.max_steps", "60"),
        ("seed", &seed.to_string()),
    ])
}

/// Why `text` is refused, when it is read or when it is resolved.
fn refusal(text: &str) -> String {
    match Loaded::from_str("mine.toml", text).and_then(|l| l.resolve()) {
        Ok(_) => panic!("accepted:\n{text}"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn the_obstacle_file_resolves_to_the_obstacle_task_with_its_layouts() {
    let experiment = obstacle(&[]);
    let TaskKind::Obstacles(setting) = experiment.spec.kind else {
        panic!("experiments/obstacle.toml is not the obstacle task");
    };
    assert_eq!(setting.world.before.obstacles().len(), 4);
    assert_eq!(setting.world.after.obstacles().len(), 3);
    assert_eq!(setting.world.change_at, experiment.spec.trials / 2);
    assert_eq!(setting.task.wheel_scale(), 12.8);
    let names: Vec<&str> = experiment.conditions.iter().map(|c| c.name()).collect();
    assert_eq!(
        names,
        ["learner", "random", "braitenberg", "reinforce", "srv"]
    );
    // The resolved file repeats itself: its own TOML resolves to the same spec.
    let again = Loaded::from_str("experiment.toml", &experiment.to_toml())
        .unwrap()
        .resolve()
        .unwrap();
    assert_eq!(again.spec, experiment.spec);
}

#[test]
fn a_run_writes_the_task_s_tables_and_figures_and_no_lights_figure() {
    let experiment = short("[\"learner\", \"random\", \"braitenberg\"]", 7);
    let out = tempfile::tempdir().unwrap();
    let summary = reproduce::reproduce(&experiment, 2, out.path(), &|_| {}, &|_| {}).unwrap();
    let files = output_files(&experiment, Outputs::All);
    assert!(!files.contains(&reproduce::FIG2) && !files.contains(&reproduce::FIG4));
    for file in &files {
        assert!(out.path().join(file).is_file(), "{file} missing");
    }
    let csv = std::fs::read_to_string(out.path().join("trials.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(
        lines.next(),
        Some("condition,lifetime,trial,reward,collision,steps")
    );
    assert_eq!(lines.count(), 3 * 2 * 30);
    // Every reward is the fitness sum over t_m: in [0, 1]; a collision cut the trial short.
    for row in csv.lines().skip(1) {
        let cells: Vec<&str> = row.split(',').collect();
        let reward: f32 = cells[3].parse().unwrap();
        let steps: u32 = cells[5].parse().unwrap();
        assert!((0.0..=1.0).contains(&reward), "{row}");
        assert_eq!(cells[4] == "true", steps < 60, "{row}");
        assert!(reward <= steps as f32 / 60.0 + 1e-6, "{row}");
    }
    let json = std::fs::read_to_string(out.path().join("summary.json")).unwrap();
    for lights_only in [
        "ideal_non_learner",
        "light_counts",
        "reached_fraction",
        "\"paper\"",
    ] {
        assert!(
            !json.contains(lights_only),
            "{lights_only} in an obstacle summary"
        );
    }
    let learner = summary.condition("learner").unwrap();
    assert!(learner.collision_fraction.is_some() && learner.light_counts.is_none());
    assert!(
        learner.first_half_means.is_some(),
        "the layout changes halfway"
    );
    assert_eq!(summary.comparisons.len(), 2);
}

#[test]
fn obstacle_lifetimes_do_not_depend_on_threads_or_on_the_conditions_beside_them() {
    let all = short("[\"learner\", \"random\", \"braitenberg\", \"srv\"]", 3);
    let alone = short("[\"srv\"]", 3);
    let one = run_conditions(&all.spec, &all.conditions, 1, &|_| {}).unwrap();
    let two = run_conditions(&all.spec, &all.conditions, 2, &|_| {}).unwrap();
    assert_eq!(one, two);
    let srv_alone = run_conditions(&alone.spec, &alone.conditions, 2, &|_| {}).unwrap();
    let srv_beside: Vec<_> = one.into_iter().filter(|r| r.condition == "srv").collect();
    assert_eq!(srv_alone, srv_beside);
    assert!(
        srv_alone
            .iter()
            .all(|r| r.arena == LifetimeArena::Obstacles { change_at: 15 })
    );
}

#[test]
fn every_condition_meets_the_same_start_poses_whatever_the_noise() {
    // The start poses come from the lifetime's layout stream, not the condition's
    // world stream: two worlds with other noise, driven differently, start alike.
    let experiment = obstacle(&[]);
    let TaskKind::Obstacles(setting) = experiment.spec.kind else {
        unreachable!()
    };
    let starts = || DefaultRng::seed_from_u64(11);
    let mut a = ObstacleWorld::new(
        setting.world.clone(),
        DefaultRng::seed_from_u64(1),
        starts(),
    )
    .unwrap();
    let mut b = ObstacleWorld::new(
        setting.world.clone(),
        DefaultRng::seed_from_u64(2),
        starts(),
    )
    .unwrap();
    for trial in 0..40 {
        a.begin_trial().unwrap();
        b.begin_trial().unwrap();
        assert_eq!(a.pose(), b.pose(), "trial {trial}");
        a.actuate(WheelSpeeds {
            left: 5.0,
            right: -3.0,
        })
        .unwrap();
        for _ in 0..trial {
            a.wait_for_tick().unwrap();
        }
    }
}

#[test]
fn the_braitenberg_avoider_beats_the_random_control_on_every_lifetime() {
    // The hand-designed reference works in this arena (seeds 21 and 22: 4 lifetimes).
    for seed in [21, 22] {
        let experiment = short("[\"random\", \"braitenberg\"]", seed);
        let runs = run_conditions(&experiment.spec, &experiment.conditions, 2, &|_| {}).unwrap();
        let (random, avoider) = runs.split_at(2);
        for (r, b) in random.iter().zip(avoider) {
            assert!(
                b.mean_reward() > r.mean_reward() + 0.2,
                "seed {seed} lifetime {}: braitenberg {} random {}",
                b.lifetime,
                b.mean_reward(),
                r.mean_reward()
            );
        }
    }
}

#[test]
fn a_condition_without_a_controller_for_the_task_is_refused_naming_it() {
    let message = try_obstacle(&[("conditions", "[\"learner\", \"all-previous\"]")])
        .unwrap_err()
        .to_string();
    assert!(
        message.contains("conditions") && message.contains("`all-previous`"),
        "{message}"
    );
    let message = refusal("conditions = [\"random\", \"braitenberg\"]\n");
    assert!(
        message.contains("`braitenberg`") && message.contains("lights task"),
        "{message}"
    );
    // Run directly, not through a file: the typed error, before any trial.
    let lights = ssrl_lab::ExperimentSpec::paper(1);
    let error = conditions::BRAITENBERG
        .run_lifetime(&lights, 0, &[], &|_| {})
        .unwrap_err();
    assert!(
        matches!(error, ssrl_lab::SimError::WrongTask { .. }),
        "{error}"
    );
}

#[test]
fn bad_obstacle_layouts_are_refused_with_the_key_and_the_obstacle() {
    let base = "conditions = [\"learner\"]\n[obstacles]\nside = 100.0\n";
    let cylinder = |x: f64, y: f64, r: f64| {
        format!("[[obstacles.before]]\nshape = \"cylinder\"\ncentre = [{x}, {y}]\nradius = {r}\n")
    };
    // Two cylinders overlapping by 1 cm.
    let overlap = format!(
        "{base}{}{}",
        cylinder(30.0, 30.0, 5.0),
        cylinder(39.0, 30.0, 5.0)
    );
    let message = refusal(&overlap);
    assert!(message.contains("obstacles.before"), "{message}");
    assert!(message.contains("overlap"), "{message}");
    // Touching is not overlapping: 10 cm apart, radii 5.
    let touching = format!(
        "{base}{}{}",
        cylinder(30.0, 30.0, 5.0),
        cylinder(40.0, 30.0, 5.0)
    );
    Loaded::from_str("t.toml", &touching)
        .unwrap()
        .resolve()
        .unwrap();
    // Out of the arena by 1 cm.
    let message = refusal(&format!("{base}{}", cylinder(96.0, 50.0, 5.0)));
    assert!(
        message.contains("obstacles.before") && message.contains("outside"),
        "{message}"
    );
    // A box filling the arena: no free start.
    let full = format!(
        "{base}[[obstacles.after]]\nshape = \"box\"\ncentre = [50.0, 50.0]\nsize = [99.0, 99.0]\n"
    );
    let message = refusal(&full);
    assert!(message.contains("obstacles.after"), "{message}");
    // A non-finite radius, a non-positive one, an unknown shape, an unknown key.
    for (text, key) in [
        (
            format!("{base}{}", cylinder(50.0, 50.0, 1.5)).replace("1.5", "nan"),
            "obstacles.before",
        ),
        (
            format!("{base}{}", cylinder(50.0, 50.0, 0.0)),
            "obstacles.before",
        ),
        (
            format!("{base}[[obstacles.before]]\nshape = \"cone\"\ncentre = [5.0, 5.0]\n"),
            "cone",
        ),
        (
            format!(
                "{base}[[obstacles.before]]\nshape = \"cylinder\"\ncentre = [50.0, 50.0]\nradius = 3.0\ncolour = \"red\"\n"
            ),
            "colour",
        ),
        (
            format!("{base}wheel_scale = 0.0\n"),
            "obstacles.wheel_scale",
        ),
        (base.replace("100.0", "-1.0"), "obstacles.side"),
    ] {
        let message = refusal(&text);
        assert!(message.contains(key), "{key}: {message}");
    }
}

#[test]
fn the_change_trial_must_leave_both_parts_trials_and_a_snapshot_start_is_refused() {
    for (trial, ok) in [(0, false), (1, true), (1999, true), (2000, false)] {
        let result = try_obstacle(&[("obstacles.change", &trial.to_string())]);
        assert_eq!(result.is_ok(), ok, "change at {trial}: {result:?}");
        if let Err(e) = result {
            assert!(e.to_string().contains("obstacles.change"), "{e}");
        }
    }
    let never = obstacle(&[("obstacles.change", "\"never\"")]);
    assert_eq!(never.spec.change_trial(), u32::MAX);
    let message = try_obstacle(&[("learner.start", "\"start.ssrl\"")])
        .unwrap_err()
        .to_string();
    assert!(message.contains("learner.start"), "{message}");
}

#[test]
fn the_per_trial_figure_marks_the_layout_change_not_a_light_swap() {
    let experiment = short("[\"random\"]", 5);
    let runs = run_conditions(&experiment.spec, &experiment.conditions, 1, &|_| {}).unwrap();
    let of: Vec<_> = runs.iter().collect();
    let dir = tempfile::tempdir().unwrap();
    let figure = ssrl_lab::figures::reward_per_trial(
        &dir.path().join("random.png"),
        "random",
        &of,
        experiment.spec.change_trial(),
        false,
        (0.0, 1.0),
    )
    .unwrap();
    let own = figure.panels.first().and_then(|p| p.legend.clone());
    let legend = figure.legend.or(own).expect("a legend").entries;
    assert_eq!(legend, ["mean", "± sd", "layout change (from trial 15)"]);
}
