//! The whole reproduction: run an experiment's conditions, write `experiment.toml`
//! (the resolved experiment), `trials.csv`, `summary.json` and the figures into one
//! folder — all of them or none (see [`crate::output`]).

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::condition::Condition;
use crate::conditions::BASELINE;
use crate::error::SimError;
use crate::experiment::{ExperimentSpec, LifetimeRun, TaskKind, run_conditions, run_lifetime};
use crate::experiment_file::Experiment;
use crate::figures::{self, LifetimePanel, TrajectoryPanel};
use crate::ideal::LearnerClass;
use crate::interrupt;
use crate::observe::Observer;
use crate::output::Staging;
use crate::summary::{self, Summary};

/// Fig. 2, the trajectories of one learner.
pub const FIG2: &str = "fig2_trajectories.png";
/// Fig. 3a, every lifetime's mean reward.
pub const FIG3A: &str = "fig3a_lifetime_means.png";
/// Fig. 4, typical lifetimes.
pub const FIG4: &str = "fig4_lifetimes.png";

/// The resolved experiment: `reproduce --config` on it repeats the run.
pub const EXPERIMENT_TOML: &str = "experiment.toml";
/// The snapshot the learners started from (`learner.start`), copied beside
/// `experiment.toml`, which names it: only when the experiment has one.
pub use crate::experiment_file::START_SNAPSHOT;
/// One row per trial.
pub const TRIALS_CSV: &str = "trials.csv";
/// The statistics and every parameter and seed.
pub const SUMMARY_JSON: &str = "summary.json";

/// Which files a run writes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Outputs {
    /// `experiment.toml` and `summary.json` (a sweep's cells, by default).
    Summary,
    /// Those and `trials.csv`.
    Tables,
    /// Those and the figures (what `reproduce` writes).
    All,
}

/// The files a run of `experiment` writes, relative to its output folder, in the
/// order they are moved into place ([`START_SNAPSHOT`] first, when it has one).
pub fn output_files(experiment: &Experiment, outputs: Outputs) -> Vec<&'static str> {
    let conditions = &experiment.conditions;
    let mut files = Vec::new();
    if experiment.spec.learner_start.is_some() {
        files.push(START_SNAPSHOT);
    }
    files.push(EXPERIMENT_TOML);
    if outputs != Outputs::Summary {
        files.push(TRIALS_CSV);
    }
    if outputs == Outputs::All {
        // Fig. 2 and 4 show the lights task's trajectories and its ideal non-learner.
        let lights = experiment.spec.kind == TaskKind::Lights;
        if lights {
            files.push(FIG2);
        }
        files.push(FIG3A);
        files.extend(conditions.iter().map(|c| c.per_trial_figure()));
        if lights {
            files.push(FIG4);
        }
    }
    files.push(SUMMARY_JSON);
    files
}

/// What the output phase is doing, for a progress display.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Writing `trials.csv` and `summary.json`.
    Tables,
    /// Drawing the figures.
    Figures,
    /// Moving the finished files into place.
    Commit,
}

/// Runs the experiment and writes every output into `out`. `observer` is told of
/// the run as it goes (trials, lifetimes, poses it asks for), `phase` of the output
/// phases. Nothing lands in `out` unless
/// everything was written: on any error, or an interrupt, `out` keeps what it held.
pub fn reproduce(
    experiment: &Experiment,
    jobs: usize,
    out: &Path,
    observer: &dyn Observer,
    phase: &dyn Fn(Phase),
) -> Result<Summary, SimError> {
    experiment.spec.validate()?;
    let staging = Staging::new(out)?;
    let (summary, files) = run_staged(experiment, jobs, Outputs::All, &staging, observer, phase)?;
    interrupt::check()?;
    phase(Phase::Commit);
    staging.commit(&files)?;
    Ok(summary)
}

/// Runs the experiment and writes `outputs` into `staging`, returning the summary and
/// the files written (for [`Staging::commit`]; the caller may add its own first).
pub fn run_staged(
    experiment: &Experiment,
    jobs: usize,
    outputs: Outputs,
    staging: &Staging,
    observer: &dyn Observer,
    phase: &dyn Fn(Phase),
) -> Result<(Summary, Vec<&'static str>), SimError> {
    let (spec, conditions) = (&experiment.spec, experiment.conditions.as_slice());
    spec.validate()?;
    let runs = run_conditions(spec, conditions, jobs, observer)?;
    interrupt::check()?;
    phase(Phase::Tables);
    if let Some(start) = spec.learner_start {
        staging.write(START_SNAPSHOT, start)?;
    }
    staging.write(EXPERIMENT_TOML, experiment.to_toml().as_bytes())?;
    if outputs != Outputs::Summary {
        summary::write_trials_csv(&staging.path(TRIALS_CSV), &runs)?;
    }
    let summary = summary::summarise(spec, conditions, &runs);
    summary::write_summary_json(&staging.path(SUMMARY_JSON), &summary)?;
    interrupt::check()?;
    if outputs == Outputs::All {
        phase(Phase::Figures);
        draw_figures(spec, conditions, &runs, &summary, staging)?;
        interrupt::check()?;
    }
    Ok((summary, output_files(experiment, outputs)))
}

/// The lifetime whose mean is nearest the median of `candidates`' means.
fn typical(runs: &[&LifetimeRun], candidates: &[usize]) -> Option<usize> {
    let mut means: Vec<(f64, usize)> = candidates
        .iter()
        .map(|&i| (runs[i].mean_reward(), i))
        .collect();
    means.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    means.get(means.len() / 2).map(|m| m.1)
}

/// The condition Fig. 2 and Fig. 4 show as "the learner": the first that is not
/// the baseline (the paper's learner in the default run).
pub fn main_learner<'a>(conditions: &[&'a dyn Condition]) -> Option<&'a dyn Condition> {
    conditions.iter().copied().find(|c| c.name() != BASELINE)
}

/// The lifetime of `condition` that Fig. 2 and the trajectory command show by default:
/// its typical good lifetime, else its best.
pub fn showcase_lifetime(summary: &Summary, condition: &str) -> u32 {
    let (Some(classes), Some(stats)) = (summary.classes(condition), summary.condition(condition))
    else {
        return 0;
    };
    let means = &stats.lifetime_means;
    let good: Vec<(f64, u32)> = classes
        .classes
        .iter()
        .enumerate()
        .filter(|(_, c)| **c == LearnerClass::Good)
        .map(|(i, _)| (means[i], i as u32))
        .collect();
    let any_good = !good.is_empty();
    let mut pool: Vec<(f64, u32)> = if any_good {
        good
    } else {
        means
            .iter()
            .enumerate()
            .map(|(i, &m)| (m, i as u32))
            .collect()
    };
    pool.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    if any_good {
        pool[pool.len() / 2].1
    } else {
        pool.last().map_or(0, |m| m.1)
    }
}

fn draw_figures(
    spec: &ExperimentSpec,
    conditions: &[&dyn Condition],
    runs: &[LifetimeRun],
    summary: &Summary,
    staging: &Staging,
) -> Result<(), SimError> {
    let of =
        |name: &str| -> Vec<&LifetimeRun> { runs.iter().filter(|r| r.condition == name).collect() };
    let series: Vec<(&str, &[f64])> = summary
        .conditions
        .iter()
        .map(|c| (c.name, c.lifetime_means.as_slice()))
        .collect();
    figures::lifetime_means(&staging.path(FIG3A), &series)?;
    let swap = spec.change_trial();
    // Fig. 3b, 3c and 4 are read side by side: one reward axis for all of them.
    let ideal = summary.ideal_non_learner.as_ref();
    let ideal_per_lifetime = ideal.map_or(&[][..], |i| i.per_lifetime.as_slice());
    let rewards = figures::shared_reward_range(runs, ideal_per_lifetime);
    for condition in conditions {
        interrupt::check()?;
        figures::reward_per_trial(
            &staging.path(condition.per_trial_figure()),
            &format!(
                "Fig. 3{}: {}, reward per trial",
                if condition.name() == BASELINE {
                    "b"
                } else {
                    "c"
                },
                condition.name()
            ),
            &of(condition.name()),
            swap,
            condition.name() != BASELINE,
            rewards,
        )?;
    }

    let Some(ideal) = ideal else {
        // The obstacle task: no ideal non-learner, no trajectories (Fig. 4, Fig. 2).
        return Ok(());
    };
    interrupt::check()?;
    let learner = main_learner(conditions);
    let learner_runs = learner.map(|c| of(c.name())).unwrap_or_default();
    let baseline_runs = of(BASELINE);
    let mut panels = Vec::new();
    let all_baseline: Vec<usize> = (0..baseline_runs.len()).collect();
    if let Some(i) = typical(&baseline_runs, &all_baseline) {
        panels.push(LifetimePanel {
            title: format!(
                "random control, typical lifetime {} (mean {:.3})",
                i,
                baseline_runs[i].mean_reward()
            ),
            run: Some(baseline_runs[i]),
            ideal: Some(ideal.per_lifetime[i]),
        });
    }
    if let Some(classes) = learner.and_then(|c| summary.classes(c.name())) {
        for (class, name) in [
            (LearnerClass::Good, "good"),
            (LearnerClass::Moderate, "moderate"),
            (LearnerClass::Poor, "poor"),
        ] {
            let members: Vec<usize> = (0..learner_runs.len())
                .filter(|&i| classes.classes[i] == class)
                .collect();
            panels.push(match typical(&learner_runs, &members) {
                Some(i) => LifetimePanel {
                    title: format!(
                        "{name} learner: lifetime {i} (mean {:.3}; {} of {} lifetimes are {name})",
                        learner_runs[i].mean_reward(),
                        members.len(),
                        learner_runs.len()
                    ),
                    run: Some(learner_runs[i]),
                    ideal: Some(ideal.per_lifetime[i]),
                },
                None => LifetimePanel {
                    title: format!("{name} learner: no lifetime of this kind"),
                    run: None,
                    ideal: None,
                },
            });
        }
    }
    let light_values = spec.world.rewards.values.as_slice();
    figures::lifetimes(&staging.path(FIG4), &panels, light_values, rewards)?;

    interrupt::check()?;
    // Fig. 2: the first and last trial of the showcase lifetime, replayed.
    let shown = learner.or_else(|| conditions.first().copied());
    let Some(shown) = shown else {
        return Err(SimError::ZeroLifetimes);
    };
    let lifetime = showcase_lifetime(summary, shown.name());
    let late = spec.trials - 1;
    let replay = run_lifetime(spec, shown, lifetime, &[0, late], &|_| {})?;
    let panels: Vec<TrajectoryPanel<'_>> = replay
        .recorded
        .iter()
        .map(|trial| TrajectoryPanel {
            title: format!(
                "{} lifetime {lifetime}, trial {}",
                shown.name(),
                trial.trial
            ),
            trial,
        })
        .collect();
    figures::trajectories(
        &staging.path(FIG2),
        &spec.world.arena,
        replay.arena.lights().ok_or(SimError::NoTrajectories)?,
        spec.world.body.radius,
        &panels,
    )?;
    Ok(())
}
