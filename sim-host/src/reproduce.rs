//! The whole reproduction: run both conditions, write `trials.csv`, `summary.json`
//! and the figures into one folder.

use std::fs;
use std::path::{Path, PathBuf};

use crate::SimError;
use crate::experiment::{Condition, ExperimentSpec, LifetimeRun, run_conditions, run_lifetime};
use crate::figures::{self, LifetimePanel, TrajectoryPanel};
use crate::ideal::LearnerClass;
use crate::summary::{self, Summary};

/// The files a reproduction writes, relative to its output folder.
pub const OUTPUT_FILES: [&str; 7] = [
    "trials.csv",
    "summary.json",
    "fig2_trajectories.png",
    "fig3a_lifetime_means.png",
    "fig3b_random_per_trial.png",
    "fig3c_learner_per_trial.png",
    "fig4_lifetimes.png",
];

/// Makes `dir` (and its parents) and checks that a file can be written in it, so a
/// bad `--out` fails before the experiment runs rather than after.
pub fn prepare_output_dir(dir: &Path) -> Result<(), SimError> {
    let write_error = |path: PathBuf| move |source| SimError::Write { path, source };
    fs::create_dir_all(dir).map_err(write_error(dir.to_path_buf()))?;
    let probe = dir.join(".sim-host-write-probe");
    fs::write(&probe, b"").map_err(write_error(probe.clone()))?;
    fs::remove_file(&probe).map_err(write_error(probe))?;
    Ok(())
}

/// Runs the experiment and writes every output into `out`. `progress` is told of
/// completed trials.
pub fn reproduce(
    spec: &ExperimentSpec,
    jobs: usize,
    out: &Path,
    progress: &(dyn Fn(u64) + Sync),
) -> Result<Summary, SimError> {
    spec.validate()?;
    prepare_output_dir(out)?;
    let runs = run_conditions(spec, &Condition::ALL, jobs, progress)?;
    summary::write_trials_csv(&out.join("trials.csv"), &runs)?;
    let summary = summary::summarise(spec, &runs);
    summary::write_summary_json(&out.join("summary.json"), &summary)?;
    draw_figures(spec, &runs, &summary, out)?;
    Ok(summary)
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

/// The learner lifetime Fig. 2 and the trajectory command show by default: the
/// typical good learner, else the best learner.
pub fn showcase_lifetime(summary: &Summary) -> u32 {
    let classes = &summary.ideal_non_learner.learner_classes;
    let means = &summary.learner.lifetime_means;
    let good: Vec<(f64, u32)> = classes
        .iter()
        .enumerate()
        .filter(|(_, c)| **c == LearnerClass::Good)
        .map(|(i, _)| (means[i], i as u32))
        .collect();
    let pool: Vec<(f64, u32)> = if good.is_empty() {
        means
            .iter()
            .enumerate()
            .map(|(i, &m)| (m, i as u32))
            .collect()
    } else {
        good
    };
    let mut sorted = pool;
    sorted.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    if summary.ideal_non_learner.learner_counts.good > 0 {
        sorted[sorted.len() / 2].1
    } else {
        sorted.last().map_or(0, |m| m.1)
    }
}

fn draw_figures(
    spec: &ExperimentSpec,
    runs: &[LifetimeRun],
    summary: &Summary,
    out: &Path,
) -> Result<(), SimError> {
    let of =
        |c: Condition| -> Vec<&LifetimeRun> { runs.iter().filter(|r| r.condition == c).collect() };
    let (learner, random) = (of(Condition::Learner), of(Condition::Random));
    figures::lifetime_means(
        &out.join("fig3a_lifetime_means.png"),
        &summary.learner.lifetime_means,
        &summary.random.lifetime_means,
    )?;
    let swap = spec.trials / 2;
    figures::reward_per_trial(
        &out.join("fig3b_random_per_trial.png"),
        "Fig. 3b: random control, reward per trial",
        &random,
        swap,
        false,
    )?;
    figures::reward_per_trial(
        &out.join("fig3c_learner_per_trial.png"),
        "Fig. 3c: learning condition, reward per trial",
        &learner,
        swap,
        true,
    )?;

    let ideal = &summary.ideal_non_learner;
    let of_class = |class: LearnerClass| -> Vec<usize> {
        (0..learner.len())
            .filter(|&i| ideal.learner_classes[i] == class)
            .collect()
    };
    let all_random: Vec<usize> = (0..random.len()).collect();
    let mut panels = Vec::new();
    if let Some(i) = typical(&random, &all_random) {
        panels.push(LifetimePanel {
            title: format!(
                "random control, typical lifetime {} (mean {:.3})",
                i,
                random[i].mean_reward()
            ),
            run: Some(random[i]),
            ideal: Some(ideal.per_lifetime[i]),
        });
    }
    for (class, name) in [
        (LearnerClass::Good, "good"),
        (LearnerClass::Moderate, "moderate"),
        (LearnerClass::Poor, "poor"),
    ] {
        let members = of_class(class);
        panels.push(match typical(&learner, &members) {
            Some(i) => LifetimePanel {
                title: format!(
                    "{name} learner: lifetime {i} (mean {:.3}; {} of {} lifetimes are {name})",
                    learner[i].mean_reward(),
                    members.len(),
                    learner.len()
                ),
                run: Some(learner[i]),
                ideal: Some(ideal.per_lifetime[i]),
            },
            None => LifetimePanel {
                title: format!("{name} learner: no lifetime of this kind"),
                run: None,
                ideal: None,
            },
        });
    }
    figures::lifetimes(&out.join("fig4_lifetimes.png"), &panels)?;

    let lifetime = showcase_lifetime(summary);
    let late = spec.trials - 1;
    let replay = run_lifetime(spec, Condition::Learner, lifetime, &[0, late], &|_| {})?;
    let panels: Vec<TrajectoryPanel<'_>> = replay
        .recorded
        .iter()
        .map(|trial| TrajectoryPanel {
            title: format!("learner lifetime {lifetime}, trial {}", trial.trial),
            trial,
        })
        .collect();
    figures::trajectories(
        &out.join("fig2_trajectories.png"),
        &spec.world.arena,
        &replay.layout,
        spec.world.body.radius,
        &panels,
    )
}
