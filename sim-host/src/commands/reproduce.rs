//! `sim-host reproduce`: an experiment file's run, its files and its summary.

use std::path::PathBuf;
use std::sync::Mutex;
use std::time::Instant;

use clap::Args;
use ssrl_lab::error::SimError;
use ssrl_lab::experiment::{ExperimentSpec, TaskKind};
use ssrl_lab::experiment_file::Experiment;
use ssrl_lab::output::prepare_output_dir;
use ssrl_lab::reproduce::{
    EXPERIMENT_TOML, FIG2, FIG3A, FIG4, Outputs, Phase, START_SNAPSHOT, SUMMARY_JSON, TRIALS_CSV,
    output_files, reproduce,
};
use ssrl_lab::summary::Summary;
use ssrl_lab::sweep::process_cpu_seconds;

use super::experiment_args::ExperimentArgs;
use super::workers::{check_size, displayed, jobs};

#[derive(Args, Debug)]
pub(crate) struct ReproduceArgs {
    #[command(flatten)]
    experiment: ExperimentArgs,
    /// Worker threads (default: all cores; at most 4 per core). Results do not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..), allow_negative_numbers = true)]
    jobs: Option<u32>,
    /// Output folder (created if missing). Files land there only when the whole run succeeded.
    #[arg(long, default_value = "out/reproduce")]
    out: PathBuf,
    /// No progress display.
    #[arg(long)]
    quiet: bool,
    /// Show the run live in the terminal: lifetimes finished, running mean reward and reward curve per condition, the latest trial's trajectory. q or Ctrl-C stops the run (status 130, nothing written); once it finished, q closes the view. With stdout not a terminal: the plain progress.
    #[arg(long, conflicts_with = "quiet")]
    watch: bool,
    /// After the summary, where the time went: each phase's CPU time (all threads) and wall time.
    #[arg(long)]
    verbose: bool,
}

/// The phases of a run as `reproduce` tells them (`Phase`), each with the process's
/// CPU time (all threads) and the wall time since the last: where the time goes
/// without a profiler. Only printed (`--verbose`): the run's files stay the same bytes
/// from run to run, which timings would not.
struct PhaseClock {
    marks: Mutex<Vec<(&'static str, Option<f64>, Instant)>>,
}

impl PhaseClock {
    fn start() -> PhaseClock {
        PhaseClock {
            marks: Mutex::new(vec![("simulate", process_cpu_seconds(), Instant::now())]),
        }
    }

    /// The phase `name` starts now (and the one before it ends).
    fn mark(&self, name: &'static str) {
        let mut marks = self.marks.lock().unwrap_or_else(|e| e.into_inner());
        marks.push((name, process_cpu_seconds(), Instant::now()));
    }

    fn phase(&self, phase: Phase) {
        self.mark(match phase {
            Phase::Tables => "statistics and tables",
            Phase::Figures => "figures",
            Phase::Commit => "moving into place",
        });
    }

    /// Each phase's (name, CPU seconds if the system tells, wall seconds), up to the
    /// last mark (the run's end).
    fn phases(&self) -> Vec<(&'static str, Option<f64>, f64)> {
        let marks = self.marks.lock().unwrap_or_else(|e| e.into_inner());
        marks
            .windows(2)
            .map(|w| {
                let cpu = w[1].1.zip(w[0].1).map(|(b, a)| b - a);
                (w[0].0, cpu, w[1].2.duration_since(w[0].2).as_secs_f64())
            })
            .collect()
    }
}

pub(crate) fn run_reproduce(args: ReproduceArgs) -> Result<(), SimError> {
    let experiment = args.experiment.load()?;
    let spec = &experiment.spec;
    check_size(spec.lifetimes, spec.trials, experiment.conditions.len())?;
    let jobs = jobs(args.jobs)?;
    prepare_output_dir(&args.out)?;
    let started = Instant::now();
    let clock = PhaseClock::start();
    let title = format!("reproduce into {}", args.out.display());
    let summary = displayed(
        args.watch,
        args.quiet,
        title,
        &experiment,
        |observer, phase| {
            let result = reproduce(&experiment, jobs, &args.out, observer, &|p| {
                clock.phase(p);
                phase(p)
            });
            // Here, not after the live view closes: the view may wait for `q`.
            clock.mark("end");
            result
        },
    )?;
    print_summary(spec, &summary, jobs, started.elapsed().as_secs_f64());
    if args.verbose {
        say!("\nwhere the time went (CPU seconds over all threads / wall seconds):");
        for (name, cpu, wall) in clock.phases() {
            let cpu = cpu.map_or("-".to_string(), |c| format!("{c:.2}"));
            say!("  {name:<22} {cpu:>8} / {wall:.2}");
        }
    }
    say!("\nwritten to {}:", args.out.display());
    for file in output_files(&experiment, Outputs::All) {
        say!("  {:<28} {}", file, what_it_is(&experiment, file));
    }
    say!(
        "open first: {} (each lifetime's mean reward, per condition), then {} (the statistics above, with every parameter and seed)",
        args.out.join(FIG3A).display(),
        args.out.join(SUMMARY_JSON).display()
    );
    Ok(())
}

/// One line on what an output file holds, for the list printed at the end of a run.
fn what_it_is(experiment: &Experiment, file: &str) -> String {
    let per_trial = experiment
        .conditions
        .iter()
        .find(|c| c.per_trial_figure() == file);
    if let Some(condition) = per_trial {
        return format!(
            "reward per trial of {}, over its lifetimes (mean and spread)",
            condition.name()
        );
    }
    match file {
        START_SNAPSHOT => "the snapshot the learners started from",
        EXPERIMENT_TOML => "the run, fully resolved: --config it to repeat the run byte for byte",
        TRIALS_CSV => "one row per trial: condition, lifetime, trial, reward, light reached (or collision), steps",
        SUMMARY_JSON => "the statistics, every parameter and seed",
        FIG2 => "Fig. 2: one learner lifetime's first and last trial, the robot's path",
        FIG3A => "Fig. 3a: each lifetime's mean reward, per condition",
        FIG4 => "Fig. 4: typical lifetimes, which light each trial reached",
        _ => "",
    }
    .to_string()
}

pub(crate) fn print_summary(spec: &ExperimentSpec, s: &Summary, jobs: usize, seconds: f64) {
    say!(
        "SSRL e-puck arena: {} lifetimes x {} trials per condition, master seed {}, {} threads, {:.1} s",
        spec.lifetimes,
        spec.trials,
        spec.master_seed,
        jobs,
        seconds
    );
    // A window longer than the lifetime is allowed (a snapshot for a longer run needs
    // it), but it never fills: said here rather than passed over.
    let never_fills = if spec.window > spec.trials as usize {
        " (longer than the lifetime: it never fills, its unwritten slots count as 0)"
    } else {
        ""
    };
    match spec.kind {
        TaskKind::Lights => say!(
            "arena {} cm square, lights {} cm wide, time step {} s, reward window {} trials{never_fills}\n",
            spec.world.arena.side,
            spec.world.arena.light_width,
            spec.world.body.time_step,
            spec.window
        ),
        TaskKind::Obstacles(setting) => say!(
            "obstacle task: arena {} cm square, {} then {} obstacles (the change at trial {}), time step {} s, reward window {} trials{never_fills}\n",
            setting.world.before.side(),
            setting.world.before.obstacles().len(),
            setting.world.after.obstacles().len(),
            setting.world.change_at,
            setting.world.body.time_step,
            spec.window
        ),
    }
    if spec.kind != TaskKind::Lights {
        say!(
            "{:<12} {:>7} {:>9} {:>9} {:>8} {:>9} {:>7}",
            "condition",
            "mean",
            "sd(life)",
            "1st half",
            "2nd half",
            "collided",
            "steps"
        );
    } else {
        say!(
            "{:<10} {:>7} {:>9} {:>9} {:>8} {:>7} {:>7} {:>7} {:>7}",
            "condition",
            "mean",
            "sd(life)",
            "1st half",
            "2nd half",
            "reached",
            "high",
            "medium",
            "low"
        );
    }
    for c in &s.conditions {
        let (first, second) = (
            half_mean(c.first_half_means.as_deref()),
            half_mean(c.second_half_means.as_deref()),
        );
        match (c.light_counts, c.reached_fraction) {
            (Some(counts), Some(reached)) => {
                let n = (counts.high + counts.medium + counts.low + counts.none).max(1) as f64;
                say!(
                    "{:<10} {:>7.3} {:>9.3} {:>9} {:>8} {:>6.1}% {:>6.1}% {:>6.1}% {:>6.1}%",
                    c.name,
                    c.mean,
                    c.sd_of_lifetime_means,
                    first,
                    second,
                    100.0 * reached,
                    100.0 * counts.high as f64 / n,
                    100.0 * counts.medium as f64 / n,
                    100.0 * counts.low as f64 / n,
                );
            }
            _ => say!(
                "{:<12} {:>7.3} {:>9.3} {:>9} {:>8} {:>8.1}% {:>7.1}",
                c.name,
                c.mean,
                c.sd_of_lifetime_means,
                first,
                second,
                100.0 * c.collision_fraction.unwrap_or(0.0),
                c.mean_steps,
            ),
        }
    }
    for cmp in &s.comparisons {
        say!(
            "\n{} ahead of its paired {} lifetime in {} of {}",
            cmp.condition,
            cmp.baseline,
            cmp.ahead_count,
            spec.lifetimes
        );
        match &cmp.welch_t_test {
            Some(w) => say!(
                "Welch t-test on lifetime means: t = {:.3}, df = {:.1}, p = {:.3e}",
                w.t,
                w.df,
                w.p
            ),
            None => say!("Welch t-test: needs at least 2 lifetimes with some variance"),
        }
    }
    let Some(ideal) = &s.ideal_non_learner else {
        if let Some(why) = s.no_halves {
            say!("  no halves: {why}");
        }
        return;
    };
    let steps: Vec<String> = ideal
        .shortest_steps
        .iter()
        .map(|s| s.map_or("-".to_string(), |v| v.to_string()))
        .collect();
    say!(
        "\nideal non-learner: shortest steps to the lights {}",
        steps.join(" / ")
    );
    for c in &ideal.classes {
        say!(
            "  {}: good {}, moderate {}, poor {}",
            c.condition,
            c.counts.good,
            c.counts.moderate,
            c.counts.poor
        );
    }
    if let Some(why) = s.no_halves {
        say!("  no halves table: {why}");
    }
    say!("paper: learner 0.465, random 0.23, learner ahead in 28 of 30, p < 0.0001");
}

/// A half's mean over the lifetimes, `{:.3}`, or `-` when there are no halves.
fn half_mean(means: Option<&[f64]>) -> String {
    means.map_or("-".into(), |m| format!("{:.3}", ssrl_lab::stats::mean(m)))
}
