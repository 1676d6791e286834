//! `sim-host`: the paper's experiment in the simulated e-puck arena.
//!
//! ```text
//! sim-host reproduce [--lifetimes 30] [--trials 4000] [--seed 1] [--out results] [--jobs N]
//! sim-host trajectory --lifetime L --trial T [--seed 1] [--trials 4000] [--out trajectory.png]
//! sim-host calibrate [--lifetimes 30] [--trials 100] [--seed 1] [--sides ..] [--widths ..] [--time-steps ..]
//! ```

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::{Args, Parser, Subcommand, ValueEnum};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use sim_host::calibration::{self, Grid};
use sim_host::experiment::{Condition, ExperimentSpec, run_lifetime};
use sim_host::figures::{self, TrajectoryPanel};
use sim_host::lifetime::colour_name;
use sim_host::reproduce::{OUTPUT_FILES, prepare_output_dir, reproduce};
use sim_host::summary::Summary;
use sim_host::{SimError, WorldConfig};

/// The master seed used when none is given.
const DEFAULT_SEED: u64 = 1;

#[derive(Parser, Debug)]
#[command(
    name = "sim-host",
    version,
    about = "SSRL in a simulated e-puck arena: the paper's experiment, its statistics and figures"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run the paper's experiment (both conditions) and write trials.csv, summary.json and the figures.
    Reproduce(ReproduceArgs),
    /// Render one trial of one lifetime (paper Fig. 2) as a PNG.
    Trajectory(TrajectoryArgs),
    /// Sweep arena side, light width and time step with the random control (the calibration).
    Calibrate(CalibrateArgs),
}

#[derive(Args, Debug)]
struct ReproduceArgs {
    /// Lifetimes per condition.
    #[arg(long, default_value_t = 30)]
    lifetimes: u32,
    /// Trials per lifetime (the high and low values swap at trials / 2).
    #[arg(long, default_value_t = 4000)]
    trials: u32,
    /// Master seed; every lifetime's seeds derive from it.
    #[arg(long, default_value_t = DEFAULT_SEED)]
    seed: u64,
    /// Output folder (created if missing).
    #[arg(long, default_value = "results")]
    out: PathBuf,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long)]
    jobs: Option<usize>,
    /// No progress bar.
    #[arg(long)]
    quiet: bool,
    /// Arena side, cm (default: the calibrated 120). For sensitivity runs only.
    #[arg(long)]
    side: Option<f32>,
    /// Light width, cm (default: the calibrated 6). For sensitivity runs only.
    #[arg(long)]
    light_width: Option<f32>,
    /// Control period, s (default: the calibrated 0.1). For sensitivity runs only.
    #[arg(long)]
    time_step: Option<f32>,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum ConditionArg {
    Learner,
    Random,
}

#[derive(Args, Debug)]
struct TrajectoryArgs {
    /// Lifetime (0-based).
    #[arg(long, default_value_t = 0)]
    lifetime: u32,
    /// Trial (0-based); the lifetime is replayed up to it.
    #[arg(long, default_value_t = 0)]
    trial: u32,
    /// Master seed of the experiment the lifetime belongs to.
    #[arg(long, default_value_t = DEFAULT_SEED)]
    seed: u64,
    /// Trials per lifetime of that experiment (fixes the swap trial).
    #[arg(long, default_value_t = 4000)]
    trials: u32,
    /// Which condition.
    #[arg(long, value_enum, default_value_t = ConditionArg::Learner)]
    condition: ConditionArg,
    /// The PNG to write.
    #[arg(long, default_value = "trajectory.png")]
    out: PathBuf,
}

#[derive(Args, Debug)]
struct CalibrateArgs {
    /// Random-control lifetimes per grid point.
    #[arg(long, default_value_t = 30)]
    lifetimes: u32,
    /// Trials per lifetime (the random control's mean does not depend on it).
    #[arg(long, default_value_t = 100)]
    trials: u32,
    /// Master seed.
    #[arg(long, default_value_t = DEFAULT_SEED)]
    seed: u64,
    /// Worker threads (default: all cores).
    #[arg(long)]
    jobs: Option<usize>,
    /// Arena sides to try, cm.
    #[arg(long, value_delimiter = ',')]
    sides: Option<Vec<f32>>,
    /// Light widths to try, cm.
    #[arg(long, value_delimiter = ',')]
    widths: Option<Vec<f32>>,
    /// Control periods to try, s.
    #[arg(long, value_delimiter = ',')]
    time_steps: Option<Vec<f32>>,
}

fn default_jobs() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

fn progress_bar(total: u64, quiet: bool) -> ProgressBar {
    let bar = ProgressBar::new(total);
    if quiet {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    if let Ok(style) = ProgressStyle::with_template(
        "{elapsed_precise} [{bar:40.cyan/blue}] {pos}/{len} trials ({eta} left)",
    ) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

fn run_reproduce(args: ReproduceArgs) -> Result<(), SimError> {
    let mut spec = ExperimentSpec {
        lifetimes: args.lifetimes,
        trials: args.trials,
        ..ExperimentSpec::paper(args.seed)
    };
    if let Some(side) = args.side {
        spec.world.arena.side = side;
    }
    if let Some(width) = args.light_width {
        spec.world.arena.light_width = width;
    }
    if let Some(step) = args.time_step {
        spec.world.body.time_step = step;
    }
    spec.validate()?;
    let jobs = args.jobs.unwrap_or_else(default_jobs);
    if jobs == 0 {
        return Err(SimError::ZeroJobs);
    }
    prepare_output_dir(&args.out)?;
    let total = 2 * u64::from(spec.lifetimes) * u64::from(spec.trials);
    let bar = progress_bar(total, args.quiet);
    let started = Instant::now();
    let summary = reproduce(&spec, jobs, &args.out, &|n| bar.inc(n))?;
    bar.finish_and_clear();
    print_summary(&spec, &summary, jobs, started.elapsed().as_secs_f64());
    println!("\nwritten to {}:", args.out.display());
    for file in OUTPUT_FILES {
        println!("  {}", args.out.join(file).display());
    }
    Ok(())
}

fn print_summary(spec: &ExperimentSpec, s: &Summary, jobs: usize, seconds: f64) {
    println!(
        "SSRL e-puck arena: {} lifetimes x {} trials per condition, master seed {}, {} threads, {:.1} s",
        spec.lifetimes, spec.trials, spec.master_seed, jobs, seconds
    );
    println!(
        "arena {} cm square, lights {} cm wide, time step {} s\n",
        spec.world.arena.side, spec.world.arena.light_width, spec.world.body.time_step
    );
    println!(
        "{:<10} {:>7} {:>9} {:>9} {:>8} {:>7} {:>7} {:>7} {:>7}",
        "condition", "mean", "sd(life)", "1st half", "2nd half", "reached", "high", "medium", "low"
    );
    for (name, c) in [("learner", &s.learner), ("random", &s.random)] {
        let n = (c.light_counts.high
            + c.light_counts.medium
            + c.light_counts.low
            + c.light_counts.none)
            .max(1) as f64;
        println!(
            "{:<10} {:>7.3} {:>9.3} {:>9.3} {:>8.3} {:>6.1}% {:>6.1}% {:>6.1}% {:>6.1}%",
            name,
            c.mean,
            c.sd_of_lifetime_means,
            sim_host::stats::mean(&c.first_half_means),
            sim_host::stats::mean(&c.second_half_means),
            100.0 * c.reached_fraction,
            100.0 * c.light_counts.high as f64 / n,
            100.0 * c.light_counts.medium as f64 / n,
            100.0 * c.light_counts.low as f64 / n,
        );
    }
    println!(
        "\nlearner ahead of its paired random lifetime in {} of {}",
        s.comparison.learner_ahead_count, spec.lifetimes
    );
    match &s.comparison.welch_t_test {
        Some(w) => println!(
            "Welch t-test on lifetime means: t = {:.3}, df = {:.1}, p = {:.3e}",
            w.t, w.df, w.p
        ),
        None => println!("Welch t-test: needs at least 2 lifetimes with some variance"),
    }
    let ideal = &s.ideal_non_learner;
    let fmt_steps = |s: &Option<u32>| s.map_or("-".to_string(), |v| v.to_string());
    println!(
        "ideal non-learner: shortest steps to the lights {} / {} / {}; learner good {}, moderate {}, poor {} (random control: {} / {} / {})",
        fmt_steps(&ideal.shortest_steps[0]),
        fmt_steps(&ideal.shortest_steps[1]),
        fmt_steps(&ideal.shortest_steps[2]),
        ideal.learner_counts.good,
        ideal.learner_counts.moderate,
        ideal.learner_counts.poor,
        ideal.random_counts.good,
        ideal.random_counts.moderate,
        ideal.random_counts.poor,
    );
    println!("paper: learner 0.465, random 0.23, learner ahead in 28 of 30, p < 0.0001");
}

fn run_trajectory(args: TrajectoryArgs) -> Result<(), SimError> {
    let spec = ExperimentSpec {
        lifetimes: args.lifetime.saturating_add(1),
        trials: args.trials,
        ..ExperimentSpec::paper(args.seed)
    };
    spec.validate()?;
    if args.trial >= spec.trials {
        return Err(SimError::TrialOutOfRange {
            trial: args.trial,
            trials: spec.trials,
        });
    }
    if let Some(parent) = args.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        prepare_output_dir(parent)?;
    }
    let condition = match args.condition {
        ConditionArg::Learner => Condition::Learner,
        ConditionArg::Random => Condition::Random,
    };
    let run = run_lifetime(&spec, condition, args.lifetime, &[args.trial], &|_| {})?;
    let Some(trial) = run.recorded.first() else {
        return Err(SimError::TrialOutOfRange {
            trial: args.trial,
            trials: spec.trials,
        });
    };
    let panel = TrajectoryPanel {
        title: format!(
            "{condition} lifetime {}, trial {}",
            args.lifetime, args.trial
        ),
        trial,
    };
    figures::trajectories(
        &args.out,
        &spec.world.arena,
        &run.layout,
        spec.world.body.radius,
        &[panel],
    )?;
    let outcome = match trial.outcome.reached {
        Some((c, v)) => format!("reached {} (raw {v})", colour_name(c)),
        None => "reached no light".to_string(),
    };
    println!(
        "{condition} lifetime {} trial {} (seed {}): {} steps, reward {:.4}, {outcome}; lights west to east: {}",
        args.lifetime,
        args.trial,
        args.seed,
        trial.outcome.steps,
        trial.outcome.reward,
        run.layout.colours.map(colour_name).join(", "),
    );
    println!("written {}", args.out.display());
    Ok(())
}

fn run_calibrate(args: CalibrateArgs) -> Result<(), SimError> {
    let defaults = Grid::default_sweep();
    let grid = Grid {
        sides: args.sides.unwrap_or(defaults.sides),
        light_widths: args.widths.unwrap_or(defaults.light_widths),
        time_steps: args.time_steps.unwrap_or(defaults.time_steps),
    };
    if args.lifetimes == 0 {
        return Err(SimError::ZeroLifetimes);
    }
    if args.trials == 0 {
        return Err(SimError::ZeroTrials);
    }
    let jobs = args.jobs.unwrap_or_else(default_jobs);
    let chosen = WorldConfig::CALIBRATED;
    println!(
        "random control, {} lifetimes x {} trials per point, seed {}; target mean in [{}, {}] (paper {})",
        args.lifetimes,
        args.trials,
        args.seed,
        calibration::TARGET_RANGE.0,
        calibration::TARGET_RANGE.1,
        calibration::PAPER_RANDOM_MEAN
    );
    println!(
        "{:>8} {:>9} {:>9} {:>8} {:>9} {:>8} {:>11}",
        "side cm", "light cm", "step s", "mean", "sd(life)", "reached", "steps(hit)"
    );
    calibration::sweep(&grid, args.lifetimes, args.trials, args.seed, jobs, |p| {
        let chosen_mark = p.side == chosen.arena.side
            && p.light_width == chosen.arena.light_width
            && p.time_step == chosen.body.time_step;
        println!(
            "{:>8} {:>9} {:>9} {:>8.3} {:>9.3} {:>7.1}% {:>11.1} {}{}",
            p.side,
            p.light_width,
            p.time_step,
            p.mean_reward,
            p.lifetime_sd,
            100.0 * p.reached_fraction,
            p.mean_steps_reached,
            if p.in_target() { "in target" } else { "" },
            if chosen_mark { "  <- chosen" } else { "" },
        );
    })?;
    println!(
        "chosen: side {} cm, light width {} cm, time step {} s (nearest 0.23 at the usual 10 Hz e-puck control rate)",
        chosen.arena.side, chosen.arena.light_width, chosen.body.time_step
    );
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Reproduce(args) => run_reproduce(args),
        Command::Trajectory(args) => run_trajectory(args),
        Command::Calibrate(args) => run_calibrate(args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}
