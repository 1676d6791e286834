//! The experiment's outputs: `trials.csv` (one row per trial) and `summary.json`
//! (parameters, seeds, per-condition statistics, the learner-vs-random comparison
//! and the good / moderate / poor classes).

use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::Path;

use std::collections::BTreeMap;

use serde::Serialize;

use crate::condition::Condition;
use crate::conditions::BASELINE;
use crate::error::SimError;
use crate::experiment::{ConditionSeeds, ExperimentSpec, LifetimeRun, LifetimeSeeds, TaskKind};
use crate::ideal::{self, IdealHalves, LearnerClass};
use crate::stats::{self, Welch};
use ssrl_arena::camera;
use ssrl_arena::lifetime::{LightLayout, colour_name};

/// Writes one row per trial: `condition,lifetime,trial,reward,light_colour,
/// light_value,steps` for the lights task (lifetimes and trials 0-based; `none` and
/// an empty value on a timeout), `condition,lifetime,trial,reward,collision,steps`
/// for the obstacle task (`collision` is `true` or `false`). Rows are ordered by
/// condition, lifetime, trial.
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
    let lights = runs.iter().all(|r| r.arena.lights().is_some());
    let event_columns: &[&str] = if lights {
        &["light_colour", "light_value"]
    } else {
        &["collision"]
    };
    let header = ["condition", "lifetime", "trial", "reward"]
        .iter()
        .chain(event_columns)
        .chain(&["steps"]);
    writer.write_record(header).map_err(csv_error)?;
    for run in runs {
        let condition = run.condition;
        let lifetime = run.lifetime.to_string();
        for (trial, record) in run.trials.iter().enumerate() {
            let (trial, reward, steps) = (
                trial.to_string(),
                record.reward.to_string(),
                record.steps.to_string(),
            );
            let (colour, value) = match record.reached {
                Some((c, v)) => (colour_name(c), v.to_string()),
                None => ("none", String::new()),
            };
            let collision = if record.collision { "true" } else { "false" };
            let row: &[&str] = if lights {
                &[
                    condition, &lifetime, &trial, &reward, colour, &value, &steps,
                ]
            } else {
                &[condition, &lifetime, &trial, &reward, collision, &steps]
            };
            writer.write_record(row).map_err(csv_error)?;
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
    /// The condition's name.
    pub name: &'static str,
    /// Mean reward per trial over all lifetimes and trials.
    pub mean: f64,
    /// Sample sd of the per-lifetime means.
    pub sd_of_lifetime_means: f64,
    /// Sample sd of all single-trial rewards.
    pub sd_of_trials: f64,
    /// Mean reward of each lifetime.
    pub lifetime_means: Vec<f64>,
    /// Mean reward of each lifetime before the swap (null: the lifetimes have no two
    /// halves, [`Summary::no_halves`] says why).
    pub first_half_means: Option<Vec<f64>>,
    /// Mean reward of each lifetime from the swap on (null as the first).
    pub second_half_means: Option<Vec<f64>>,
    /// Fraction of trials that reached a light (the lights task only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub reached_fraction: Option<f64>,
    /// Trials that ended at the light worth 0.9 / 0.5 / 0.1 at the time, or none (the
    /// lights task only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub light_counts: Option<LightCounts>,
    /// Fraction of trials that a collision ended (the obstacle task only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub collision_fraction: Option<f64>,
    /// Mean steps per trial.
    pub mean_steps: f64,
}

/// How many trials ended at each light rank: the light then worth the most, the
/// least, or neither (with three lights: 0.9, 0.1 and 0.5).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, Serialize)]
pub struct LightCounts {
    /// At the light then worth the most (paper: 0.9).
    pub high: u64,
    /// At a light worth neither the most nor the least (paper: 0.5).
    pub medium: u64,
    /// At the light then worth the least (paper: 0.1).
    pub low: u64,
    /// At no light (timeout).
    pub none: u64,
}

impl ConditionSummary {
    /// Summarises the lifetimes of one condition.
    pub fn of(name: &'static str, runs: &[&LifetimeRun]) -> ConditionSummary {
        let lifetime_means: Vec<f64> = runs.iter().map(|r| r.mean_reward()).collect();
        // Two halves only when every lifetime swaps after its first trial and before
        // its last: otherwise one half would be empty, its mean NaN.
        let halved = runs.iter().all(|r| {
            let swap = r.arena.change_trial() as usize;
            0 < swap && swap < r.trials.len()
        });
        let halves = |first: bool| -> Option<Vec<f64>> {
            halved.then(|| {
                runs.iter()
                    .map(|r| {
                        let swap = r.arena.change_trial() as usize;
                        if first {
                            r.mean_reward_in(0, swap)
                        } else {
                            r.mean_reward_in(swap, r.trials.len())
                        }
                    })
                    .collect()
            })
        };
        let all: Vec<f64> = runs
            .iter()
            .flat_map(|r| r.trials.iter().map(|t| f64::from(t.reward)))
            .collect();
        let mut counts = LightCounts::default();
        let (mut steps, mut collisions) = (0u64, 0u64);
        let mut lights = false;
        for run in runs {
            let ranks = run.arena.lights().map(|l| l.high_and_low);
            lights |= ranks.is_some();
            for t in &run.trials {
                steps += u64::from(t.steps);
                collisions += u64::from(t.collision);
                let Some((high, low)) = ranks else { continue };
                match t.reached {
                    None => counts.none += 1,
                    Some((_, v)) if v == high => counts.high += 1,
                    Some((_, v)) if v == low => counts.low += 1,
                    Some(_) => counts.medium += 1,
                }
            }
        }
        let trials = all.len().max(1) as f64;
        ConditionSummary {
            name,
            mean: stats::mean(&all),
            sd_of_lifetime_means: stats::sample_sd(&lifetime_means),
            sd_of_trials: stats::sample_sd(&all),
            lifetime_means,
            first_half_means: halves(true),
            second_half_means: halves(false),
            reached_fraction: lights.then(|| 1.0 - counts.none as f64 / trials),
            light_counts: lights.then_some(counts),
            collision_fraction: (!lights).then(|| collisions as f64 / trials),
            mean_steps: steps as f64 / trials,
        }
    }
}

/// A condition against the baseline, lifetime by lifetime and overall.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Comparison {
    /// The condition compared.
    pub condition: &'static str,
    /// What it is compared with (the random control).
    pub baseline: &'static str,
    /// Lifetimes (0-based) where its mean beats the baseline's paired lifetime's.
    pub ahead_lifetimes: Vec<u32>,
    /// How many.
    pub ahead_count: usize,
    /// Welch's t-test on the per-lifetime means, condition − baseline (None below 2
    /// lifetimes).
    pub welch_t_test: Option<Welch>,
}

/// The good / moderate / poor classes of one condition's lifetimes.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Classes {
    /// The condition.
    pub condition: &'static str,
    /// The class of each lifetime.
    pub classes: Vec<LearnerClass>,
    /// Whether each lifetime beats the ideal non-learner overall.
    pub beats_overall: Vec<bool>,
    /// Class counts.
    pub counts: ClassCounts,
}

/// The ideal non-learner and the classes it defines.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IdealSummary {
    /// What the ideal non-learner is.
    pub definition: &'static str,
    /// Its steps to each light position, leftmost first (None: not reachable in t_m).
    pub shortest_steps: Vec<Option<u32>>,
    /// Its expected reward per trial, per lifetime and half.
    pub per_lifetime: Vec<IdealHalves>,
    /// The classes of each condition.
    pub classes: Vec<Classes>,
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

/// Every parameter of the run, as `summary.json` records it: the experiment as
/// configured (the resolved experiment file itself, its keys the file's) and what is
/// derived from it. A new parameter is a field of a section of
/// [`ExperimentFile`](crate::experiment_file::ExperimentFile), recorded here by
/// construction.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Parameters {
    /// The resolved experiment file (`experiment.toml`'s keys and values; the window
    /// in trials). Absent for a spec built in code rather than resolved from a file.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub experiment: Option<&'static serde_json::Value>,
    /// What follows from it: nothing here is a key of the file.
    pub derived: Derived,
}

/// What the run derives from its experiment file (none of it configured directly).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Derived {
    /// How every seed derives from the master seed.
    pub seed_derivation: &'static str,
    /// The conditions run, in order: what each is, its seed stream and the
    /// parameters it ran at.
    pub conditions: Vec<ConditionRecord>,
    /// The arena's derived geometry (the lights task only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub arena: Option<ArenaRecord>,
    /// The start pose (the lights task only: the obstacle task's are drawn).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start: Option<StartRecord>,
    /// The camera (the lights task only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub camera: Option<CameraRecord>,
}

/// A condition run.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ConditionRecord {
    /// Its name.
    pub name: &'static str,
    /// What it is.
    pub description: &'static str,
    /// Its seed stream.
    pub seed_stream: u64,
    /// The parameters it ran at (its own: see `crate::condition::parameters_of`).
    pub parameters: LearnerRecord,
}

/// The arena's derived geometry.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct ArenaRecord {
    /// Each light's centre, world frame, cm.
    pub light_centres_cm: Vec<[f32; 2]>,
    /// The distance from which a light straight ahead counts as reached, cm.
    pub reach_distance_cm: f32,
}

/// Where every trial starts.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StartRecord {
    /// The body's centre, cm.
    pub position: [f32; 2],
    /// Its heading, degrees.
    pub heading_deg: f32,
}

/// The camera.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CameraRecord {
    /// Pixels in the line.
    pub pixels: usize,
    /// Field of view, degrees.
    pub field_of_view_deg: f32,
    /// Where it is mounted.
    pub mount: &'static str,
}

/// The parameters a condition ran at (as the run uses them: `f32`, the window in
/// trials).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LearnerRecord {
    /// η_μ.
    pub eta_mu: f32,
    /// η_σ.
    pub eta_sigma: f32,
    /// d_μ.
    pub discount_mu: f32,
    /// d_σ.
    pub discount_sigma: f32,
    /// Lower σ clamp.
    pub sigma_min: f32,
    /// Upper σ clamp.
    pub sigma_max: f32,
    /// σ at the start of a lifetime.
    pub sigma_init: f32,
    /// Low end of μ's initial draw.
    pub mu_init_min: f32,
    /// High end of μ's initial draw.
    pub mu_init_max: f32,
    /// The reward window's length, trials.
    pub window: usize,
}

/// One lifetime's seeds and layout.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LifetimeRecord {
    /// 0-based index.
    pub lifetime: u32,
    /// Its seeds.
    pub seeds: LifetimeSeeds,
    /// Each condition's generator seeds.
    pub condition_seeds: BTreeMap<&'static str, ConditionSeeds>,
    /// Its lights (the lights task only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub layout: Option<LayoutRecord>,
}

/// A lifetime's lights.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LayoutRecord {
    /// The colour at each position, leftmost (seen facing the light wall) first.
    pub colours: Vec<&'static str>,
    /// Each colour's raw value before the swap.
    pub first_half_values: BTreeMap<&'static str, f32>,
    /// The first swapped trial (absent: never).
    pub swap_trial: Option<u32>,
}

/// The paper's numbers, for the reader's comparison.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PaperNumbers {
    /// The learner's mean reward per trial.
    pub learner_mean: f64,
    /// The random control's.
    pub random_mean: f64,
    /// Lifetimes where the learner beat its paired random lifetime.
    pub learner_ahead: u32,
    /// Lifetimes per condition.
    pub lifetimes: u32,
    /// The t-test's p value.
    pub p: &'static str,
}

/// Everything the experiment found, as written to `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Every parameter and seed.
    pub parameters: Parameters,
    /// Each lifetime's seeds and layout.
    pub lifetimes: Vec<LifetimeRecord>,
    /// Each condition's statistics, in run order.
    pub conditions: Vec<ConditionSummary>,
    /// Each condition against the baseline (when the baseline ran).
    pub comparisons: Vec<Comparison>,
    /// The ideal non-learner and the classes (none without halves; the lights task
    /// only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ideal_non_learner: Option<IdealSummary>,
    /// Why the lifetimes have no halves, no half means and no classes (absent when
    /// they have: the paper's swap halfway, or any swap within the lifetime).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub no_halves: Option<&'static str>,
    /// The paper's numbers, for the reader's comparison (the lights task only).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub paper: Option<PaperNumbers>,
}

impl Summary {
    /// The statistics of the condition called `name`.
    pub fn condition(&self, name: &str) -> Option<&ConditionSummary> {
        self.conditions.iter().find(|c| c.name == name)
    }

    /// `name` against the baseline.
    pub fn comparison(&self, name: &str) -> Option<&Comparison> {
        self.comparisons.iter().find(|c| c.condition == name)
    }

    /// The classes of `name`'s lifetimes.
    pub fn classes(&self, name: &str) -> Option<&Classes> {
        self.ideal_non_learner
            .as_ref()?
            .classes
            .iter()
            .find(|c| c.condition == name)
    }
}

/// Why a summary has no halves ([`Summary::no_halves`]).
pub const NO_HALVES: &str = "the lights' values do not swap within the lifetime (rewards.swap = \"never\", or \"halfway\" in a lifetime of 1 trial): there are no two halves, so no half means (null) and no good / moderate / poor classes";

/// Why an obstacle task's summary has no halves ([`Summary::no_halves`]).
pub const NO_OBSTACLE_HALVES: &str = "the obstacle layout does not change within the lifetime (obstacles.change = \"never\", or \"halfway\" in a lifetime of 1 trial): there are no two halves, so no half means (null)";

/// The definition of the ideal non-learner, as recorded in the summary.
pub const IDEAL_DEFINITION: &str = "On every trial the ideal non-learner picks one of the lights uniformly at random and goes there the shortest way (noiseless body: spin in place at top speed to face the light's centre, then straight at top speed; steps counted by the same camera and reached predicate). Its expected reward per trial in a half is the mean over the light positions of (t_m - t_p)/t_m * r_v with that half's values. Good: the lifetime's half mean beats it in both halves; moderate: exactly one; poor: neither.";

fn layout_record(layout: &LightLayout) -> LayoutRecord {
    LayoutRecord {
        colours: layout
            .colours
            .as_slice()
            .iter()
            .map(|&c| colour_name(c))
            .collect(),
        first_half_values: ssrl_nostd::paper::vision::LightColour::ALL
            .iter()
            .filter_map(|&c| Some((colour_name(c), layout.first_half_values[c as usize]?)))
            .collect(),
        swap_trial: (layout.swap_trial != u32::MAX).then_some(layout.swap_trial),
    }
}

fn parameters(spec: &ExperimentSpec, conditions: &[&dyn Condition]) -> Parameters {
    let w = &spec.world;
    let lights = spec.kind == TaskKind::Lights;
    Parameters {
        experiment: spec.file,
        derived: Derived {
            seed_derivation: "lifetime seed = splitmix64(master)[lifetime]; per lifetime: layout = splitmix64(seed)[0], a condition with seed stream s: controller splitmix64(seed)[1 + 2s], world splitmix64(seed)[2 + 2s] (splitmix64(x)[i]: the i-th output, 0-based, of rand_xoshiro's SplitMix64 seeded with x); generators are Xoshiro128PlusPlus::seed_from_u64",
            conditions: conditions
                .iter()
                .map(|c| ConditionRecord {
                    name: c.name(),
                    description: c.description(),
                    seed_stream: c.seed_stream(),
                    parameters: learner_record(crate::condition::parameters_of(spec, *c)),
                })
                .collect(),
            arena: lights.then(|| ArenaRecord {
                light_centres_cm: (0..w.arena.light_count())
                    .map(|p| {
                        let c = w.arena.light_centre(p);
                        [c.x, c.y]
                    })
                    .collect(),
                reach_distance_cm: camera::reach_distance(&w.arena),
            }),
            start: lights.then(|| StartRecord {
                position: [w.arena.centre().x, w.arena.centre().y],
                heading_deg: w.start_heading.to_degrees(),
            }),
            camera: lights.then(|| CameraRecord {
                pixels: ssrl_nostd::paper::vision::CAMERA_PIXELS,
                field_of_view_deg: 2.0 * camera::HALF_FIELD_OF_VIEW.to_degrees(),
                mount: "front rim",
            }),
        },
    }
}

fn learner_record(p: crate::spec::Parameters) -> LearnerRecord {
    let c = &p.config;
    LearnerRecord {
        eta_mu: c.eta_mu,
        eta_sigma: c.eta_sigma,
        discount_mu: c.discount_mu,
        discount_sigma: c.discount_sigma,
        sigma_min: c.sigma_min,
        sigma_max: c.sigma_max,
        sigma_init: c.sigma_init,
        mu_init_min: c.mu_init_min,
        mu_init_max: c.mu_init_max,
        window: p.window,
    }
}

/// Builds the summary of `runs`, the lifetimes of `conditions` (every one of them
/// `spec.lifetimes` long, in the order [`crate::experiment::run_conditions`] gives).
pub fn summarise(
    spec: &ExperimentSpec,
    conditions: &[&dyn Condition],
    runs: &[LifetimeRun],
) -> Summary {
    let of = |name: &str| -> Vec<&LifetimeRun> {
        let mut v: Vec<&LifetimeRun> = runs.iter().filter(|r| r.condition == name).collect();
        v.sort_by_key(|r| r.lifetime);
        v
    };
    let summaries: Vec<ConditionSummary> = conditions
        .iter()
        .map(|c| ConditionSummary::of(c.name(), &of(c.name())))
        .collect();
    let baseline_runs = of(BASELINE);
    let baseline = summaries.iter().find(|s| s.name == BASELINE);
    let comparisons: Vec<Comparison> = match baseline {
        None => Vec::new(),
        Some(base) => summaries
            .iter()
            .filter(|s| s.name != BASELINE)
            .map(|s| {
                let ahead: Vec<u32> = of(s.name)
                    .iter()
                    .zip(&baseline_runs)
                    .filter(|(a, b)| a.mean_reward() > b.mean_reward())
                    .map(|(a, _)| a.lifetime)
                    .collect();
                Comparison {
                    condition: s.name,
                    baseline: BASELINE,
                    ahead_count: ahead.len(),
                    ahead_lifetimes: ahead,
                    welch_t_test: stats::welch(&s.lifetime_means, &base.lifetime_means),
                }
            })
            .collect(),
    };

    let lights = spec.kind == TaskKind::Lights;
    let ideal_non_learner = lights.then(|| ideal_summary(spec, &summaries));
    let lifetimes = (0..spec.lifetimes)
        .map(|l| {
            let seeds = spec.seeds(l);
            LifetimeRecord {
                lifetime: l,
                seeds,
                condition_seeds: conditions
                    .iter()
                    .map(|c| (c.name(), seeds.condition(c.seed_stream())))
                    .collect(),
                layout: lights.then(|| layout_record(&spec.layout(l))),
            }
        })
        .collect();
    let no_halves = summaries
        .iter()
        .any(|s| s.first_half_means.is_none())
        .then_some(if lights {
            NO_HALVES
        } else {
            NO_OBSTACLE_HALVES
        });
    Summary {
        parameters: parameters(spec, conditions),
        lifetimes,
        conditions: summaries,
        comparisons,
        no_halves,
        ideal_non_learner,
        paper: lights.then_some(PaperNumbers {
            learner_mean: 0.465,
            random_mean: 0.23,
            learner_ahead: 28,
            lifetimes: 30,
            p: "< 0.0001",
        }),
    }
}

/// The ideal non-learner of the lights task and each condition's classes against it.
fn ideal_summary(spec: &ExperimentSpec, summaries: &[ConditionSummary]) -> IdealSummary {
    let steps = ideal::shortest_steps(&spec.world, &spec.limits);
    let per_lifetime: Vec<IdealHalves> = (0..spec.lifetimes)
        .map(|l| {
            ideal::ideal_halves(
                &steps,
                &spec.layout(l),
                &spec.limits,
                &spec.task,
                spec.trials,
            )
        })
        .collect();
    let classes = summaries
        .iter()
        .filter_map(|s| {
            let (Some(first), Some(second)) = (&s.first_half_means, &s.second_half_means) else {
                return None;
            };
            let classes: Vec<LearnerClass> = per_lifetime
                .iter()
                .enumerate()
                .map(|(i, ideal)| LearnerClass::classify(first[i], second[i], ideal))
                .collect();
            Some(Classes {
                condition: s.name,
                counts: ClassCounts::of(&classes),
                beats_overall: per_lifetime
                    .iter()
                    .zip(&s.lifetime_means)
                    .map(|(i, &m)| m > i.overall)
                    .collect(),
                classes,
            })
        })
        .collect();

    IdealSummary {
        definition: IDEAL_DEFINITION,
        shortest_steps: steps,
        per_lifetime,
        classes,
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
