//! The experiment's outputs: `trials.csv` (one row per trial) and `summary.json`
//! (parameters, seeds, per-condition statistics, the learner-vs-random comparison
//! and the good / moderate / poor classes).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use serde::Serialize;
use serde_json::{Value, json};
use ssrl_nostd::PAPER_WINDOW;

use crate::SimError;
use crate::camera;
use crate::experiment::{Condition, ExperimentSpec, LifetimeRun, LifetimeSeeds};
use crate::geometry::LIGHT_POSITIONS;
use crate::ideal::{self, IdealHalves, LearnerClass};
use crate::lifetime::{HIGH, LOW, LightLayout, colour_name};
use crate::stats::{self, Welch};

/// Writes one row per trial: `condition,lifetime,trial,reward,light_colour,
/// light_value,steps` (lifetimes and trials 0-based; `none` and an empty value on
/// a timeout). Rows are ordered by condition, lifetime, trial.
pub fn write_trials_csv(path: &Path, runs: &[LifetimeRun]) -> Result<(), SimError> {
    let csv_error = |source| SimError::Csv {
        path: path.to_path_buf(),
        source,
    };
    let file = File::create(path).map_err(|source| SimError::Write {
        path: path.to_path_buf(),
        source,
    })?;
    let mut writer = csv::Writer::from_writer(BufWriter::new(file));
    writer
        .write_record([
            "condition",
            "lifetime",
            "trial",
            "reward",
            "light_colour",
            "light_value",
            "steps",
        ])
        .map_err(csv_error)?;
    for run in runs {
        let condition = run.condition.name();
        let lifetime = run.lifetime.to_string();
        for (trial, record) in run.trials.iter().enumerate() {
            let (colour, value) = match record.reached {
                Some((c, v)) => (colour_name(c), v.to_string()),
                None => ("none", String::new()),
            };
            writer
                .write_record([
                    condition,
                    &lifetime,
                    &trial.to_string(),
                    &record.reward.to_string(),
                    colour,
                    &value,
                    &record.steps.to_string(),
                ])
                .map_err(csv_error)?;
        }
    }
    writer
        .into_inner()
        .map_err(|e| SimError::Write {
            path: path.to_path_buf(),
            source: e.into_error(),
        })?
        .flush()
        .map_err(|source| SimError::Write {
            path: path.to_path_buf(),
            source,
        })
}

/// Per-condition statistics.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ConditionSummary {
    /// Mean reward per trial over all lifetimes and trials.
    pub mean: f64,
    /// Sample sd of the per-lifetime means.
    pub sd_of_lifetime_means: f64,
    /// Sample sd of all single-trial rewards.
    pub sd_of_trials: f64,
    /// Mean reward of each lifetime.
    pub lifetime_means: Vec<f64>,
    /// Mean reward of each lifetime before the swap.
    pub first_half_means: Vec<f64>,
    /// Mean reward of each lifetime from the swap on.
    pub second_half_means: Vec<f64>,
    /// Fraction of trials that reached a light.
    pub reached_fraction: f64,
    /// Trials that ended at the light worth 0.9 / 0.5 / 0.1 at the time, or none.
    pub light_counts: LightCounts,
    /// Mean steps per trial.
    pub mean_steps: f64,
}

/// How many trials ended at each light rank.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize)]
pub struct LightCounts {
    /// At the light then worth 0.9.
    pub high: u64,
    /// At the light worth 0.5.
    pub medium: u64,
    /// At the light then worth 0.1.
    pub low: u64,
    /// At no light (timeout).
    pub none: u64,
}

impl ConditionSummary {
    /// Summarises the lifetimes of one condition.
    pub fn of(runs: &[&LifetimeRun]) -> ConditionSummary {
        let lifetime_means: Vec<f64> = runs.iter().map(|r| r.mean_reward()).collect();
        let halves = |first: bool| -> Vec<f64> {
            runs.iter()
                .map(|r| {
                    let swap = (r.layout.swap_trial as usize).min(r.trials.len());
                    if first {
                        r.mean_reward_in(0, swap)
                    } else {
                        r.mean_reward_in(swap, r.trials.len())
                    }
                })
                .collect()
        };
        let all: Vec<f64> = runs
            .iter()
            .flat_map(|r| r.trials.iter().map(|t| f64::from(t.reward)))
            .collect();
        let mut counts = LightCounts::default();
        let mut steps = 0u64;
        for t in runs.iter().flat_map(|r| r.trials.iter()) {
            steps += u64::from(t.steps);
            match t.reached {
                None => counts.none += 1,
                Some((_, v)) if v == HIGH => counts.high += 1,
                Some((_, v)) if v == LOW => counts.low += 1,
                Some(_) => counts.medium += 1,
            }
        }
        ConditionSummary {
            mean: stats::mean(&all),
            sd_of_lifetime_means: stats::sample_sd(&lifetime_means),
            sd_of_trials: stats::sample_sd(&all),
            lifetime_means,
            first_half_means: halves(true),
            second_half_means: halves(false),
            reached_fraction: 1.0 - counts.none as f64 / all.len().max(1) as f64,
            light_counts: counts,
            mean_steps: steps as f64 / all.len().max(1) as f64,
        }
    }
}

/// Learner against random, lifetime by lifetime and overall.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Comparison {
    /// Lifetimes (0-based) where the learner's mean beats its paired random lifetime's.
    pub learner_ahead_lifetimes: Vec<u32>,
    /// How many.
    pub learner_ahead_count: usize,
    /// Welch's t-test on the per-lifetime means, learner − random (None below 2 lifetimes).
    pub welch_t_test: Option<Welch>,
}

/// The ideal non-learner and the classes it defines.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IdealSummary {
    /// What the ideal non-learner is.
    pub definition: &'static str,
    /// Its steps to each light position, west to east (None: not reachable in t_m).
    pub shortest_steps: [Option<u32>; LIGHT_POSITIONS],
    /// Its expected reward per trial, per lifetime and half.
    pub per_lifetime: Vec<IdealHalves>,
    /// The class of each learner lifetime.
    pub learner_classes: Vec<LearnerClass>,
    /// Whether each learner lifetime beats the ideal overall.
    pub learner_beats_overall: Vec<bool>,
    /// Class counts of the learner.
    pub learner_counts: ClassCounts,
    /// Class counts of the random control, for reference.
    pub random_counts: ClassCounts,
}

/// Good / moderate / poor counts.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize)]
pub struct ClassCounts {
    /// Both halves beat the ideal non-learner.
    pub good: usize,
    /// Exactly one half.
    pub moderate: usize,
    /// Neither.
    pub poor: usize,
}

impl ClassCounts {
    fn of(classes: &[LearnerClass]) -> ClassCounts {
        let mut c = ClassCounts::default();
        for class in classes {
            match class {
                LearnerClass::Good => c.good += 1,
                LearnerClass::Moderate => c.moderate += 1,
                LearnerClass::Poor => c.poor += 1,
            }
        }
        c
    }
}

/// Everything the experiment found, as written to `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Every parameter and seed.
    pub parameters: Value,
    /// Each lifetime's seeds and layout.
    pub lifetimes: Value,
    /// The learner.
    pub learner: ConditionSummary,
    /// The random control.
    pub random: ConditionSummary,
    /// Learner against random.
    pub comparison: Comparison,
    /// The ideal non-learner and the classes.
    pub ideal_non_learner: IdealSummary,
    /// The paper's numbers, for the reader's comparison.
    pub paper: Value,
}

/// The definition of the ideal non-learner, as recorded in the summary.
pub const IDEAL_DEFINITION: &str = "On every trial the ideal non-learner picks one of the three lights uniformly at random and goes there the shortest way (noiseless body: spin in place at top speed to face the light's centre, then straight at top speed; steps counted by the same camera and reached predicate). Its expected reward per trial in a half is the mean over the three positions of (t_m - t_p)/t_m * r_v with that half's values. Good: the learner's half mean beats it in both halves; moderate: exactly one; poor: neither.";

fn layout_json(layout: &LightLayout) -> Value {
    json!({
        "colours_west_to_east": layout.colours.map(colour_name),
        "first_half_values": {
            "red": layout.first_half_values[0],
            "green": layout.first_half_values[1],
            "blue": layout.first_half_values[2],
        },
        "swap_trial": layout.swap_trial,
    })
}

/// Builds the summary. `runs` must hold `spec.lifetimes` lifetimes of each condition.
pub fn summarise(spec: &ExperimentSpec, runs: &[LifetimeRun]) -> Summary {
    let of = |c: Condition| -> Vec<&LifetimeRun> {
        let mut v: Vec<&LifetimeRun> = runs.iter().filter(|r| r.condition == c).collect();
        v.sort_by_key(|r| r.lifetime);
        v
    };
    let (learner_runs, random_runs) = (of(Condition::Learner), of(Condition::Random));
    let learner = ConditionSummary::of(&learner_runs);
    let random = ConditionSummary::of(&random_runs);

    let ahead: Vec<u32> = learner_runs
        .iter()
        .zip(&random_runs)
        .filter(|(l, r)| l.mean_reward() > r.mean_reward())
        .map(|(l, _)| l.lifetime)
        .collect();
    let comparison = Comparison {
        learner_ahead_count: ahead.len(),
        learner_ahead_lifetimes: ahead,
        welch_t_test: stats::welch(&learner.lifetime_means, &random.lifetime_means),
    };

    let steps = ideal::shortest_steps(&spec.world, &spec.limits);
    let per_lifetime: Vec<IdealHalves> = learner_runs
        .iter()
        .map(|r| ideal::ideal_halves(&steps, &r.layout, &spec.limits, spec.trials))
        .collect();
    let classify = |s: &ConditionSummary| -> Vec<LearnerClass> {
        per_lifetime
            .iter()
            .enumerate()
            .map(|(i, ideal)| {
                LearnerClass::classify(s.first_half_means[i], s.second_half_means[i], ideal)
            })
            .collect()
    };
    let learner_classes = classify(&learner);
    let random_classes = classify(&random);
    let ideal_summary = IdealSummary {
        definition: IDEAL_DEFINITION,
        shortest_steps: steps,
        learner_beats_overall: per_lifetime
            .iter()
            .zip(&learner.lifetime_means)
            .map(|(i, &m)| m > i.overall)
            .collect(),
        per_lifetime,
        learner_counts: ClassCounts::of(&learner_classes),
        random_counts: ClassCounts::of(&random_classes),
        learner_classes,
    };

    let w = &spec.world;
    let c = &spec.config;
    let parameters = json!({
        "lifetimes_per_condition": spec.lifetimes,
        "trials_per_lifetime": spec.trials,
        "master_seed": spec.master_seed,
        "seed_derivation": "lifetime seed = splitmix64(master, lifetime); per lifetime: layout = splitmix64(seed, 0), learner controller 1, learner world 2, random controller 3, random world 4; generators are Xoshiro128PlusPlus::seed_from_u64",
        "arena": {
            "side_cm": w.arena.side,
            "light_width_cm": w.arena.light_width,
            "light_centres_x_cm": (0..LIGHT_POSITIONS).map(|p| w.arena.light_centre_x(p)).collect::<Vec<_>>(),
            "light_wall": "north (y = side)",
            "reach_distance_cm": camera::reach_distance(&w.arena),
        },
        "body": w.body,
        "start": { "position": w.arena.centre(), "heading_deg": w.start_heading.to_degrees(), "facing": "south wall, opposite the lights" },
        "camera": { "pixels": ssrl_nostd::vision::CAMERA_PIXELS, "field_of_view_deg": 2.0 * camera::HALF_FIELD_OF_VIEW.to_degrees(), "mount": "front rim" },
        "limits": { "max_steps": spec.limits.max_steps, "timeout_penalty": spec.limits.timeout_penalty },
        "learner": {
            "eta_mu": c.eta_mu, "eta_sigma": c.eta_sigma,
            "discount_mu": c.discount_mu, "discount_sigma": c.discount_sigma,
            "sigma_min": c.sigma_min, "sigma_max": c.sigma_max, "sigma_init": c.sigma_init,
            "mu_init_min": c.mu_init_min, "mu_init_max": c.mu_init_max,
            "wheel_scale": c.wheel_scale,
            "reward_window": PAPER_WINDOW,
        },
    });
    let lifetimes = Value::Array(
        (0..spec.lifetimes)
            .map(|l| {
                let seeds: LifetimeSeeds = spec.seeds(l);
                json!({ "lifetime": l, "seeds": seeds, "layout": layout_json(&spec.layout(l)) })
            })
            .collect(),
    );
    Summary {
        parameters,
        lifetimes,
        learner,
        random,
        comparison,
        ideal_non_learner: ideal_summary,
        paper: json!({ "learner_mean": 0.465, "random_mean": 0.23, "learner_ahead": 28, "lifetimes": 30, "p": "< 0.0001" }),
    }
}

/// Writes `summary` as pretty JSON.
pub fn write_summary_json(path: &Path, summary: &Summary) -> Result<(), SimError> {
    let write_error = |source| SimError::Write {
        path: path.to_path_buf(),
        source,
    };
    let file = File::create(path).map_err(write_error)?;
    let mut out = BufWriter::new(file);
    serde_json::to_writer_pretty(&mut out, summary).map_err(|e| SimError::Write {
        path: path.to_path_buf(),
        source: e.into(),
    })?;
    out.write_all(b"\n").map_err(write_error)?;
    out.flush().map_err(write_error)
}
