//! `sim-host`: the paper's experiment in the simulated e-puck arena.
//!
//! ```text
//! sim-host reproduce [--config experiments/paper.toml] [--out results] [--jobs N] [overrides: --lifetimes N --trials N --seed S --conditions a,b --side CM --light-width CM --time-step S --set KEY=VALUE]
//! sim-host trajectory --lifetime L --trial T [--config FILE] [--seed S] [--trials N] [--condition learner] [--out trajectory.png]
//! sim-host calibrate [--lifetimes 30] [--trials 1000] [--seed 1] [--sides ..] [--widths ..] [--time-steps ..]
//! sim-host calibrate --bisect-side LO,HI [--target 0.23] [--resolution 0.5] [--check-trials 4000] [--widths W] [--time-steps S]
//! sim-host diagnose [--config FILE] [overrides as for reproduce] [--out dynamics]
//! sim-host sweep --config sweep.toml [--out DIR] [--shard I/N | slurm | all] [--jobs N]
//! sim-host sweep plan|merge|slurm --config sweep.toml [--out DIR]
//! sim-host fil [--config FILE] [overrides as for reproduce] [--out fil-results] [--elf ELF] [--fault-rate 0.01]
//! ```
//!
//! Exit status: 0 done; 1 the run failed (a file could not be written, …); 2 bad
//! arguments, refused before anything runs; 130 interrupted (SIGINT/SIGTERM): nothing
//! was written, the output folder keeps what it held.

use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use clap::{Args, Parser, Subcommand};
use indicatif::{ProgressBar, ProgressStyle};

use sim_host::calibration::{self, Grid};
use sim_host::conditions;
use sim_host::experiment::{ExperimentSpec, MAX_LIFETIMES, MAX_TRIALS, run_lifetime};
use sim_host::experiment_file::{Experiment, Loaded, parse_value};
use sim_host::figures::{self, TrajectoryPanel};
use sim_host::lifetime::colour_name;
use sim_host::output::prepare_output_dir;
use sim_host::reproduce::{Outputs, Phase, output_files, reproduce};
use sim_host::summary::Summary;
use sim_host::sweep::{CellStatus, Shard, SlurmPaths, Sweep};
use sim_host::{SimError, WorldConfig, interrupt};

/// `println!` that ends the process quietly, status 0, when stdout is closed (a pipe
/// into `head`): everything it prints comes after the run's files were written.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let mut out = std::io::stdout().lock();
        if let Err(e) = writeln!(out, $($arg)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(0);
            }
        }
    }};
}

/// The master seed used when none is given.
const DEFAULT_SEED: u64 = 1;
/// The largest master seed: a TOML integer.
const MAX_SEED: u64 = i64::MAX as u64;
/// The most trial records one run keeps in memory (≈ 20 B each: ~1 GB).
const MAX_TRIAL_RECORDS: u64 = 50_000_000;
/// How often a progress line is printed when stderr is not a terminal (the
/// environment variable `SIM_HOST_LOG_EVERY_SECS` overrides it).
const LOG_EVERY: Duration = Duration::from_secs(5);

fn log_every() -> Duration {
    std::env::var("SIM_HOST_LOG_EVERY_SECS")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s >= 0.0)
        .map_or(LOG_EVERY, Duration::from_secs_f64)
}

#[derive(Parser, Debug)]
#[command(
    name = "sim-host",
    version,
    about = "SSRL in a simulated e-puck arena: the paper's experiment, its statistics and figures",
    after_help = "Exit status: 0 done, 1 the run failed, 2 bad arguments (nothing ran), 130 interrupted (nothing written)."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run an experiment file (default: the paper's, experiments/paper.toml) and write experiment.toml, trials.csv, summary.json and the figures.
    Reproduce(ReproduceArgs),
    /// Render one trial of one lifetime (paper Fig. 2) as a PNG.
    Trajectory(TrajectoryArgs),
    /// Write a learner lifetime's snapshot after a number of trials (for `learner.start`, or to bake into the firmware).
    Export(ExportArgs),
    /// Check a snapshot file and describe it (exit 1 when it is refused).
    Inspect(InspectArgs),
    /// The calibration, on the random control only: bisect the arena side for a target mean (--bisect-side LO,HI), or sweep side, light width and time step on a grid.
    Calibrate(CalibrateArgs),
    /// The learner's dynamics: run an experiment's learner lifetimes watched, write dynamics.csv (one row per trial: r, r̄, r − r̄, σ statistics, the bias synapses, where the update's μ change went, the light, steps) and dynamics.json (absorbing state, lock-in, σ collapse per lifetime), and three figures of them (dynamics_sigma_collapse.png, dynamics_timeline.png, dynamics_credit.png).
    Diagnose(DiagnoseArgs),
    /// Firmware in the loop: the real firmware in QEMU learns in this arena over its UART (about 1,000 control steps a second: give --lifetimes and --trials); writes experiment.toml, trials.csv, summary.json, fil.json.
    Fil(FilArgs),
    /// Run lifetimes on a real robot (e-puck2, selector 2) over its serial link: you place it and confirm the light it reached; writes experiment.toml, trials.csv, summary.json after every trial.
    Operator(OperatorArgs),
    /// Run a sweep file's cells (all of them, or one shard's) and, when all ran here, merge them; or plan, merge, or write a Slurm array script.
    #[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
    Sweep(SweepArgs),
}

/// The sweep file and its output folder.
#[derive(Args, Debug)]
struct SweepFiles {
    /// The sweep file (TOML).
    #[arg(long, value_name = "FILE", required = true)]
    config: Option<PathBuf>,
    /// The sweep's output folder (default: sweeps/<the sweep file's stem>).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

impl SweepFiles {
    fn load(&self) -> Result<(Sweep, PathBuf), SimError> {
        let config = self
            .config
            .as_deref()
            .ok_or_else(|| SimError::Experiment("give the sweep file: --config FILE".into()))?;
        let sweep = Sweep::load(config)?;
        let out = self
            .out
            .clone()
            .unwrap_or_else(|| Path::new("sweeps").join(&sweep.name));
        Ok((sweep, out))
    }
}

#[derive(Args, Debug)]
struct SweepArgs {
    #[command(subcommand)]
    action: Option<SweepAction>,
    #[command(flatten)]
    files: SweepFiles,
    /// Which cells to run: I/N (the cells whose index is I modulo N), `slurm` (the shard of this Slurm array task, from SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT), or `all`. Default: `slurm` inside a Slurm array job, else `all`.
    #[arg(long, value_parser = shard_arg)]
    shard: Option<ShardArg>,
    /// Worker threads per cell (default: all cores; at most 4 per core). Results do not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..), allow_negative_numbers = true)]
    jobs: Option<u32>,
    /// No progress display.
    #[arg(long)]
    quiet: bool,
}

#[derive(Subcommand, Debug)]
enum SweepAction {
    /// Print the cells, their status in the output folder, and the task count.
    Plan(PlanArgs),
    /// Build the aggregate (CSV, JSON, Markdown, heat maps) from whatever cells exist, naming the missing ones.
    Merge(SweepFiles),
    /// Write a Slurm job-array script (and a merge job's) for the sweep.
    Slurm(SlurmArgs),
    /// Compare every condition of the finished cells with the random control, seed by seed (the cells need outputs = "tables"); prints the table and writes it to <out>/compare.md.
    Compare(SweepFiles),
}

#[derive(Args, Debug)]
struct PlanArgs {
    #[command(flatten)]
    files: SweepFiles,
    /// Print only the task count (the Slurm array size).
    #[arg(long)]
    count: bool,
}

#[derive(Args, Debug)]
struct SlurmArgs {
    #[command(flatten)]
    files: SweepFiles,
    /// Array tasks (default: the sweep file's `tasks`, else one per cell).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..), allow_negative_numbers = true)]
    tasks: Option<u32>,
    /// The sim-host binary the tasks run (default: this one).
    #[arg(long, value_name = "PATH")]
    binary: Option<PathBuf>,
}

/// What `--shard` asks for.
#[derive(Clone, Copy, Debug)]
enum ShardArg {
    All,
    Slurm,
    Part(Shard),
}

fn shard_arg(text: &str) -> Result<ShardArg, String> {
    match text {
        "all" => Ok(ShardArg::All),
        "slurm" => Ok(ShardArg::Slurm),
        part => part.parse().map(ShardArg::Part),
    }
}

/// The experiment file and the overrides of its keys.
#[derive(Args, Debug)]
struct ExperimentArgs {
    /// The experiment file (TOML). Default: the paper's experiment, experiments/paper.toml (built in).
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
    /// Override `lifetimes`: lifetimes per condition.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=i64::from(MAX_LIFETIMES)), allow_negative_numbers = true)]
    lifetimes: Option<u32>,
    /// Override `trials`: trials per lifetime (the default window, 20 %, follows).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=i64::from(MAX_TRIALS)), allow_negative_numbers = true)]
    trials: Option<u32>,
    /// Override `seed`: the master seed.
    #[arg(long, value_parser = clap::value_parser!(u64).range(..=MAX_SEED), allow_negative_numbers = true)]
    seed: Option<u64>,
    /// Override `conditions`: the conditions to run, by name, comma-separated.
    #[arg(long, value_delimiter = ',', value_parser = condition_name)]
    conditions: Option<Vec<String>>,
    /// Override `arena.side`, cm.
    #[arg(long, allow_negative_numbers = true)]
    side: Option<f64>,
    /// Override `arena.light_width`, cm.
    #[arg(long, allow_negative_numbers = true)]
    light_width: Option<f64>,
    /// Override `robot.time_step`, s.
    #[arg(long, allow_negative_numbers = true)]
    time_step: Option<f64>,
    /// Override `learner.start`: every learner lifetime starts from this snapshot (`sim-host export`).
    #[arg(long, value_name = "FILE")]
    learner_start: Option<PathBuf>,
    /// Override any key of the file: KEY=VALUE, the value in TOML (learner.eta_mu=0.25, arena.lights=[0.2,0.5,0.8], learner.window="10%"). Repeatable.
    #[arg(long = "set", value_name = "KEY=VALUE")]
    sets: Vec<String>,
}

impl ExperimentArgs {
    /// The file with every override applied, checked.
    fn load(&self) -> Result<Experiment, SimError> {
        let mut loaded = Loaded::read_or_builtin(self.config.as_deref())?;
        let mut set =
            |key: &str, value: toml::Value, origin: String| loaded.set(key, value, &origin);
        if let Some(n) = self.lifetimes {
            set(
                "lifetimes",
                toml::Value::Integer(n.into()),
                format!("--lifetimes {n}"),
            )?;
        }
        if let Some(n) = self.trials {
            set(
                "trials",
                toml::Value::Integer(n.into()),
                format!("--trials {n}"),
            )?;
        }
        if let Some(s) = self.seed {
            let value = i64::try_from(s).unwrap_or(i64::MAX);
            set("seed", toml::Value::Integer(value), format!("--seed {s}"))?;
        }
        if let Some(path) = &self.learner_start {
            let path = path.display().to_string();
            set(
                "learner.start",
                toml::Value::String(path.clone()),
                format!("--learner-start {path}"),
            )?;
        }
        if let Some(names) = &self.conditions {
            let list = names
                .iter()
                .map(|n| toml::Value::String(n.clone()))
                .collect();
            set(
                "conditions",
                toml::Value::Array(list),
                format!("--conditions {}", names.join(",")),
            )?;
        }
        for (key, flag, value) in [
            ("arena.side", "--side", self.side),
            ("arena.light_width", "--light-width", self.light_width),
            ("robot.time_step", "--time-step", self.time_step),
        ] {
            if let Some(v) = value {
                set(key, toml::Value::Float(v), format!("{flag} {v}"))?;
            }
        }
        for assignment in &self.sets {
            let Some((key, value)) = assignment.split_once('=') else {
                return Err(SimError::Experiment(format!(
                    "--set {assignment}: give KEY=VALUE, e.g. --set learner.eta_mu=0.25"
                )));
            };
            set(
                key.trim(),
                parse_value(value.trim()),
                format!("--set {assignment}"),
            )?;
        }
        loaded.resolve()
    }
}

/// The random control's runs of a calibration.
#[derive(Args, Debug)]
struct RunArgs {
    /// Lifetimes per point.
    #[arg(long, default_value_t = 30, value_parser = clap::value_parser!(u32).range(1..=i64::from(MAX_LIFETIMES)), allow_negative_numbers = true)]
    lifetimes: u32,
    /// Trials per lifetime at each point (the random control's mean does not depend on it; the bisection's chosen side is checked over --check-trials).
    #[arg(long, default_value_t = 1000, value_parser = clap::value_parser!(u32).range(1..=i64::from(MAX_TRIALS)), allow_negative_numbers = true)]
    trials: u32,
    /// Master seed; every lifetime's seeds derive from it.
    #[arg(long, default_value_t = DEFAULT_SEED, allow_negative_numbers = true)]
    seed: u64,
    /// Worker threads (default: all cores; at most 4 per core). Results do not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..), allow_negative_numbers = true)]
    jobs: Option<u32>,
}

#[derive(Args, Debug)]
struct ReproduceArgs {
    #[command(flatten)]
    experiment: ExperimentArgs,
    /// Worker threads (default: all cores; at most 4 per core). Results do not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..), allow_negative_numbers = true)]
    jobs: Option<u32>,
    /// Output folder (created if missing). Files land there only when the whole run succeeded.
    #[arg(long, default_value = "results")]
    out: PathBuf,
    /// No progress display.
    #[arg(long)]
    quiet: bool,
}

#[derive(Args, Debug)]
struct DiagnoseArgs {
    #[command(flatten)]
    experiment: ExperimentArgs,
    /// Output folder (created if missing).
    #[arg(long, default_value = "dynamics")]
    out: PathBuf,
}

#[derive(Args, Debug)]
struct FilArgs {
    /// The experiment (its file and overrides, as for `reproduce`).
    #[command(flatten)]
    experiment: ExperimentArgs,
    /// The firmware, QEMU and the link.
    #[command(flatten)]
    link: sim_host::fil::FilArgs,
}

#[derive(Args, Debug)]
struct OperatorArgs {
    /// The experiment (its file and overrides, as for `reproduce`).
    #[command(flatten)]
    experiment: ExperimentArgs,
    /// The robot's port and the output folder.
    #[command(flatten)]
    link: sim_host::operator::PortArgs,
}

#[derive(Args, Debug)]
struct TrajectoryArgs {
    /// Lifetime (0-based).
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    lifetime: u32,
    /// Trial (0-based); the lifetime is replayed up to it.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    trial: u32,
    /// The experiment the lifetime belongs to, and overrides of its keys.
    #[command(flatten)]
    experiment: ExperimentArgs,
    /// Which condition.
    #[arg(long, default_value = "learner", value_parser = condition_name)]
    condition: String,
    /// The PNG to write.
    #[arg(long, default_value = "trajectory.png")]
    out: PathBuf,
}

#[derive(Args, Debug)]
struct ExportArgs {
    /// Lifetime (0-based) of the learner condition.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    lifetime: u32,
    /// Trials done before the snapshot: the learner as it stands before this 0-based trial (0..=trials).
    #[arg(long, allow_negative_numbers = true)]
    trial: u32,
    /// The experiment the lifetime belongs to, and overrides of its keys.
    #[command(flatten)]
    experiment: ExperimentArgs,
    /// The snapshot file to write.
    #[arg(long, default_value = "policy.ssrl")]
    out: PathBuf,
}

#[derive(Args, Debug)]
struct InspectArgs {
    /// The snapshot file.
    file: PathBuf,
}

#[derive(Args, Debug)]
struct CalibrateArgs {
    #[command(flatten)]
    run: RunArgs,
    /// Arena sides to try, cm.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    sides: Option<Vec<f32>>,
    /// Light widths to try, cm.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    widths: Option<Vec<f32>>,
    /// Control periods to try, s.
    #[arg(long, value_delimiter = ',', allow_negative_numbers = true)]
    time_steps: Option<Vec<f32>>,
    /// Bisect the arena side in [LO, HI] cm for the random-control mean --target, at one light width (--widths, default the calibrated 6 cm) and one control period (--time-steps, default the calibrated 1/30 s), instead of a grid.
    #[arg(
        long,
        value_name = "LO,HI",
        value_delimiter = ',',
        allow_negative_numbers = true,
        conflicts_with = "sides"
    )]
    bisect_side: Option<Vec<f32>>,
    /// The bisection's target: the random control's mean reward per trial (the paper's).
    #[arg(long, default_value_t = calibration::PAPER_RANDOM_MEAN, allow_negative_numbers = true, requires = "bisect_side")]
    target: f64,
    /// The bisection's resolution, cm: sides are multiples of it.
    #[arg(long, default_value_t = calibration::SIDE_RESOLUTION, allow_negative_numbers = true, requires = "bisect_side")]
    resolution: f32,
    /// Trials per lifetime of the bisection's final check of the chosen side (0: none).
    #[arg(long, default_value_t = 4000, value_parser = clap::value_parser!(u32).range(0..=i64::from(MAX_TRIALS)), allow_negative_numbers = true, requires = "bisect_side")]
    check_trials: u32,
}

/// A condition's name, checked against the registry.
fn condition_name(name: &str) -> Result<String, String> {
    match conditions::by_name(name) {
        Some(_) => Ok(name.to_string()),
        None => Err(format!(
            "unknown condition `{name}` (known: {})",
            conditions::names().join(", ")
        )),
    }
}

fn cores() -> u32 {
    std::thread::available_parallelism().map_or(1, |n| n.get() as u32)
}

/// The worker threads: `--jobs`, or all cores; at most 4 per core.
fn jobs(asked: Option<u32>) -> Result<usize, SimError> {
    let max = 4 * cores();
    match asked {
        Some(jobs) if jobs > max => Err(SimError::TooManyJobs { asked: jobs, max }),
        Some(jobs) => Ok(jobs as usize),
        None => Ok(cores() as usize),
    }
}

/// Refuses a run too large to hold in memory, before anything is allocated.
fn check_size(lifetimes: u32, trials: u32, conditions: usize) -> Result<(), SimError> {
    let records = u64::from(lifetimes) * u64::from(trials) * conditions as u64;
    if records > MAX_TRIAL_RECORDS {
        return Err(SimError::TooLarge {
            records,
            max: MAX_TRIAL_RECORDS,
        });
    }
    Ok(())
}

/// Trials done, shown as a bar on a terminal and as a line every few seconds in a log.
struct Progress {
    total: u64,
    every: Duration,
    bar: Option<ProgressBar>,
    log: Option<Mutex<LogState>>,
}

struct LogState {
    started: Instant,
    last: Instant,
    done: u64,
}

impl Progress {
    fn new(total: u64, quiet: bool) -> Progress {
        if quiet {
            return Progress {
                total,
                every: log_every(),
                bar: None,
                log: None,
            };
        }
        if std::io::stderr().is_terminal() {
            let bar = ProgressBar::new(total);
            if let Ok(style) = ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40.cyan/blue}] {pos}/{len} trials ({eta} left) {msg}",
            ) {
                bar.set_style(style.progress_chars("=> "));
            }
            Progress {
                total,
                every: log_every(),
                bar: Some(bar),
                log: None,
            }
        } else {
            let now = Instant::now();
            Progress {
                total,
                every: log_every(),
                bar: None,
                log: Some(Mutex::new(LogState {
                    started: now,
                    last: now,
                    done: 0,
                })),
            }
        }
    }

    fn add(&self, n: u64) {
        if let Some(bar) = &self.bar {
            bar.inc(n);
        }
        if let Some(log) = &self.log {
            let Ok(mut s) = log.lock() else { return };
            s.done += n;
            if s.last.elapsed() >= self.every {
                s.last = Instant::now();
                let seconds = s.started.elapsed().as_secs_f64();
                let rate = s.done as f64 / seconds.max(1e-9);
                let eta = (self.total.saturating_sub(s.done)) as f64 / rate.max(1e-9);
                eprintln!(
                    "progress: {} / {} trials ({:.1} %), {:.0} trials/s, about {:.0} s left",
                    s.done,
                    self.total,
                    100.0 * s.done as f64 / self.total.max(1) as f64,
                    rate,
                    eta
                );
            }
        }
    }

    fn phase(&self, phase: Phase) {
        let what = match phase {
            Phase::Tables => "writing the tables (experiment.toml, summary.json, trials.csv)",
            Phase::Figures => "drawing the figures",
            Phase::Commit => "moving the results into place",
        };
        match &self.bar {
            Some(bar) => bar.set_message(what),
            None if self.log.is_some() => eprintln!("{what}"),
            None => {}
        }
    }

    fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

fn run_reproduce(args: ReproduceArgs) -> Result<(), SimError> {
    let experiment = args.experiment.load()?;
    let spec = &experiment.spec;
    check_size(spec.lifetimes, spec.trials, experiment.conditions.len())?;
    let jobs = jobs(args.jobs)?;
    prepare_output_dir(&args.out)?;
    let total =
        experiment.conditions.len() as u64 * u64::from(spec.lifetimes) * u64::from(spec.trials);
    let progress = Progress::new(total, args.quiet);
    let started = Instant::now();
    let result = reproduce(&experiment, jobs, &args.out, &|n| progress.add(n), &|p| {
        progress.phase(p)
    });
    progress.finish();
    let summary = result?;
    print_summary(spec, &summary, jobs, started.elapsed().as_secs_f64());
    say!("\nwritten to {}:", args.out.display());
    for file in output_files(&experiment.conditions, Outputs::All) {
        say!("  {}", args.out.join(file).display());
    }
    Ok(())
}

fn print_summary(spec: &ExperimentSpec, s: &Summary, jobs: usize, seconds: f64) {
    say!(
        "SSRL e-puck arena: {} lifetimes x {} trials per condition, master seed {}, {} threads, {:.1} s",
        spec.lifetimes,
        spec.trials,
        spec.master_seed,
        jobs,
        seconds
    );
    say!(
        "arena {} cm square, lights {} cm wide, time step {} s, reward window {} trials\n",
        spec.world.arena.side,
        spec.world.arena.light_width,
        spec.world.body.time_step,
        spec.window
    );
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
    for c in &s.conditions {
        let n = (c.light_counts.high
            + c.light_counts.medium
            + c.light_counts.low
            + c.light_counts.none)
            .max(1) as f64;
        say!(
            "{:<10} {:>7.3} {:>9.3} {:>9.3} {:>8.3} {:>6.1}% {:>6.1}% {:>6.1}% {:>6.1}%",
            c.name,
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
    let ideal = &s.ideal_non_learner;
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
    say!("paper: learner 0.465, random 0.23, learner ahead in 28 of 30, p < 0.0001");
}

/// Refuses a trajectory `--out` that is not a PNG file path, before simulating.
fn check_png_path(out: &Path) -> Result<(), SimError> {
    if out.is_dir() {
        return Err(SimError::NotAPng(out.to_path_buf()));
    }
    let png = out
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"));
    if !png {
        return Err(SimError::NotAPng(out.to_path_buf()));
    }
    if let Some(parent) = out.parent().filter(|p| !p.as_os_str().is_empty()) {
        prepare_output_dir(parent)?;
    }
    Ok(())
}

fn run_export(args: ExportArgs) -> Result<(), SimError> {
    let experiment = args.experiment.load()?;
    if args.out.is_dir() {
        return Err(SimError::NotAFolder(args.out.clone()));
    }
    if let Some(parent) = args.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        prepare_output_dir(parent)?;
    }
    let bytes = sim_host::snapshots::export(&experiment.spec, args.lifetime, args.trial)?;
    sim_host::output::write_atomically(&args.out, &bytes)?;
    println!(
        "learner lifetime {} after {} trials (seed {}): {} bytes written to {}",
        args.lifetime,
        args.trial,
        experiment.spec.master_seed,
        bytes.len(),
        args.out.display()
    );
    Ok(())
}

fn run_inspect(args: InspectArgs) -> Result<(), SimError> {
    let bytes = std::fs::read(&args.file).map_err(|source| SimError::Read {
        path: args.file.clone(),
        source,
    })?;
    let s = sim_host::snapshots::summarise(&bytes).map_err(SimError::Snapshot)?;
    let c = s.config;
    println!(
        "{}: an SSRL snapshot, {} bytes",
        args.file.display(),
        bytes.len()
    );
    println!(
        "network {} inputs x {} outputs, reward window {} trials",
        s.sizes.0, s.sizes.1, s.sizes.2
    );
    println!("trials completed {}", s.trials);
    println!("expected reward (window mean) {:.4}", s.expected_reward);
    println!(
        "mu in [{:.4}, {:.4}], sigma in [{:.4}, {:.4}]",
        s.mu_range.0, s.mu_range.1, s.sigma_range.0, s.sigma_range.1
    );
    println!(
        "config: eta_mu {} eta_sigma {} discount_mu {} discount_sigma {} sigma in [{}, {}] sigma_init {} mu_init [{}, {}]",
        c.eta_mu,
        c.eta_sigma,
        c.discount_mu,
        c.discount_sigma,
        c.sigma_min,
        c.sigma_max,
        c.sigma_init,
        c.mu_init_min,
        c.mu_init_max
    );
    Ok(())
}

fn run_trajectory(args: TrajectoryArgs) -> Result<(), SimError> {
    let experiment = args.experiment.load()?;
    // The lifetime's seeds depend on its index alone, not on how many lifetimes the
    // experiment has.
    let spec = ExperimentSpec {
        lifetimes: args.lifetime.saturating_add(1),
        ..experiment.spec
    };
    if args.lifetime >= MAX_LIFETIMES {
        return Err(SimError::LifetimeOutOfRange {
            lifetime: args.lifetime,
            max: MAX_LIFETIMES - 1,
        });
    }
    if args.trial >= spec.trials {
        return Err(SimError::TrialOutOfRange {
            trial: args.trial,
            trials: spec.trials,
        });
    }
    check_png_path(&args.out)?;
    let condition = conditions::by_name(&args.condition).ok_or(SimError::UnknownCondition {
        name: args.condition.clone(),
        known: conditions::names().join(", "),
    })?;
    let run = run_lifetime(&spec, condition, args.lifetime, &[args.trial], &|_| {})?;
    let Some(trial) = run.recorded.first() else {
        return Err(SimError::TrialOutOfRange {
            trial: args.trial,
            trials: spec.trials,
        });
    };
    let panel = TrajectoryPanel {
        title: format!(
            "{} lifetime {}, trial {}",
            condition.name(),
            args.lifetime,
            args.trial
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
    let colours: Vec<&str> = run
        .layout
        .colours
        .as_slice()
        .iter()
        .map(|&c| colour_name(c))
        .collect();
    say!(
        "{} lifetime {} trial {} (seed {}): {} steps, reward {:.4}, {outcome}; lights west to east: {}",
        condition.name(),
        args.lifetime,
        args.trial,
        spec.master_seed,
        trial.outcome.steps,
        trial.outcome.reward,
        colours.join(", "),
    );
    say!("written {}", args.out.display());
    Ok(())
}

fn run_calibrate(args: CalibrateArgs) -> Result<(), SimError> {
    if args.bisect_side.is_some() {
        return run_bisect_side(args);
    }
    let defaults = Grid::default_sweep();
    let grid = Grid {
        sides: args.sides.unwrap_or(defaults.sides),
        light_widths: args.widths.unwrap_or(defaults.light_widths),
        time_steps: args.time_steps.unwrap_or(defaults.time_steps),
    };
    let (lifetimes, trials, seed) = (args.run.lifetimes, args.run.trials, args.run.seed);
    let points = grid.sides.len() * grid.light_widths.len() * grid.time_steps.len();
    check_size(lifetimes, trials, points)?;
    let specs = calibration::plan(&grid, lifetimes, trials, seed)?;
    let jobs = jobs(args.run.jobs)?;
    let chosen = WorldConfig::CALIBRATED;
    say!(
        "random control, {lifetimes} lifetimes x {trials} trials per point, seed {seed}; target mean in [{}, {}] (paper {})",
        calibration::TARGET_RANGE.0,
        calibration::TARGET_RANGE.1,
        calibration::PAPER_RANDOM_MEAN
    );
    say!(
        "{:>8} {:>9} {:>9} {:>8} {:>9} {:>8} {:>11}",
        "side cm",
        "light cm",
        "step s",
        "mean",
        "sd(life)",
        "reached",
        "steps(hit)"
    );
    calibration::sweep(&specs, jobs, |p| {
        let chosen_mark = p.side == chosen.arena.side
            && p.light_width == chosen.arena.light_width
            && p.time_step == chosen.body.time_step;
        say!(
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
    say!(
        "the default world: side {} cm, light width {} cm, time step {} s (Enki's 1/30 s; the side bisected on the random control for the paper's 0.23: sim-host calibrate --bisect-side 60,90 --trials 4000)",
        chosen.arena.side,
        chosen.arena.light_width,
        chosen.body.time_step
    );
    Ok(())
}

/// The one value of a calibration axis the bisection runs at (default: the default
/// world's).
fn single(values: Option<Vec<f32>>, default: f32, flag: &str) -> Result<f32, SimError> {
    match values.as_deref() {
        None => Ok(default),
        Some([one]) => Ok(*one),
        Some(_) => Err(SimError::InvalidGrid(format!(
            "--bisect-side runs at one {flag}: give a single value"
        ))),
    }
}

fn run_bisect_side(args: CalibrateArgs) -> Result<(), SimError> {
    let range = args.bisect_side.unwrap_or_default();
    let [low, high] = range[..] else {
        return Err(SimError::InvalidGrid("give --bisect-side LO,HI".into()));
    };
    let world = WorldConfig::CALIBRATED;
    let bisection = calibration::SideBisection {
        low,
        high,
        target: args.target,
        resolution: args.resolution,
        light_width: single(args.widths, world.arena.light_width, "--widths")?,
        time_step: single(args.time_steps, world.body.time_step, "--time-steps")?,
        lifetimes: args.run.lifetimes,
        trials: args.run.trials,
        check_trials: args.check_trials,
        seed: args.run.seed,
    };
    let (lifetimes, trials) = (args.run.lifetimes, args.run.trials);
    check_size(lifetimes, trials.max(args.check_trials), 1)?;
    bisection.validate()?;
    let jobs = jobs(args.run.jobs)?;
    say!(
        "bisection of the arena side in [{low}, {high}] cm (resolution {} cm) for the random control's mean {}: light width {} cm, time step {} s, {lifetimes} lifetimes x {trials} trials per step, seed {}",
        bisection.resolution,
        bisection.target,
        bisection.light_width,
        bisection.time_step,
        bisection.seed
    );
    say!(
        "{:>4} {:>8} {:>8} {:>7} {:>8} {:>11}  bracket after",
        "step",
        "side cm",
        "mean",
        "se",
        "reached",
        "steps(hit)"
    );
    let mut n = 0;
    let result = calibration::bisect_side(&bisection, jobs, |s| {
        n += 1;
        let p = &s.point;
        say!(
            "{:>4} {:>8} {:>8.4} {:>7.4} {:>7.1}% {:>11.1}  [{}, {}]",
            n,
            p.side,
            p.mean_reward,
            s.standard_error,
            100.0 * p.reached_fraction,
            p.mean_steps_reached,
            s.bracket.0,
            s.bracket.1
        );
    })?;
    if result.non_monotone.is_empty() {
        say!("monotone: the mean falls with the side on every evaluated point");
    } else {
        for v in &result.non_monotone {
            say!(
                "NOT monotone: {} cm gives {:.4} but {} cm gives {:.4} (within the noise?); the bracket below is one crossing of the target, there may be others in the range",
                v.smaller.0,
                v.smaller.1,
                v.larger.0,
                v.larger.1
            );
        }
    }
    say!(
        "bracket [{}, {}] cm; chosen {} cm (the end nearer {})",
        result.bracket.0,
        result.bracket.1,
        result.chosen,
        bisection.target
    );
    if let Some(c) = &result.check {
        say!(
            "check at full length ({lifetimes} x {} trials): side {} cm, mean {:.4} (sd of lifetime means {:.4}), reached {:.1} %, {}",
            args.check_trials,
            c.side,
            c.mean_reward,
            c.lifetime_sd,
            100.0 * c.reached_fraction,
            if c.in_target() {
                "in the target range"
            } else {
                "OUTSIDE the target range"
            }
        );
    }
    Ok(())
}

fn run_diagnose(args: DiagnoseArgs) -> Result<(), SimError> {
    use sim_host::dynamics;
    let experiment = args.experiment.load()?;
    let spec = &experiment.spec;
    check_size(spec.lifetimes, spec.trials, 1)?;
    prepare_output_dir(&args.out)?;
    say!(
        "diagnose: {} learner lifetimes x {} trials, master seed {}, arena {} cm, time step {} s (one thread)",
        spec.lifetimes,
        spec.trials,
        spec.master_seed,
        spec.world.arena.side,
        spec.world.body.time_step
    );
    let mut lifetimes = Vec::new();
    for lifetime in 0..spec.lifetimes {
        let l = dynamics::diagnose_lifetime(spec, lifetime)?;
        let s = &l.summary;
        let lock = |h: usize| {
            s.lock_in[h].as_ref().map_or("-".to_string(), |k| {
                format!("{} {} from {}", k.colour, k.value, k.from)
            })
        };
        say!(
            "lifetime {:>2}: mean {:.3}, sigma collapse {}, absorbed from {}, locked in: 1st half {}, 2nd half {}, r-bar at swap {}",
            lifetime,
            s.mean_reward,
            s.sigma_collapse.map_or("-".into(), |t| t.to_string()),
            s.absorbed_from.map_or("-".into(), |t| t.to_string()),
            lock(0),
            lock(1),
            s.expected_at_swap.map_or("-".into(), |r| format!("{r:.3}"))
        );
        lifetimes.push(l);
    }
    let summary = dynamics::summary(spec.master_seed, &lifetimes);
    say!(
        "absorbed {} of {}; sigma collapsed in {} (median trial {}); locked in 1st / 2nd half {} / {} (on the 0.9 light {} / {}); r-bar at swap of the high-locked {}; share of |dmu| on bias {:.3}; mean last-2-steps share of the trace {:.3}",
        summary.absorbed,
        summary.lifetimes,
        summary.sigma_collapsed,
        summary
            .median_sigma_collapse
            .map_or("-".into(), |m| m.to_string()),
        summary.locked_in[0],
        summary.locked_in[1],
        summary.locked_on_high[0],
        summary.locked_on_high[1],
        summary
            .expected_at_swap_high_locked
            .map_or("-".into(), |r| format!("{r:.3}")),
        summary.dmu_bias_share,
        summary.mean_last2_share
    );
    let json =
        serde_json::to_string_pretty(&summary).map_err(|e| SimError::Experiment(e.to_string()))?;
    sim_host::output::write_atomically(
        &args.out.join("dynamics.csv"),
        dynamics::csv(&lifetimes).as_bytes(),
    )?;
    sim_host::output::write_atomically(&args.out.join("dynamics.json"), json.as_bytes())?;
    sim_host::dynamics_figures::write_all(&args.out, &lifetimes, &summary)?;
    say!(
        "written to {}: dynamics.csv, dynamics.json, {}",
        args.out.display(),
        sim_host::dynamics_figures::FILES.join(", ")
    );
    Ok(())
}

fn run_sweep(args: SweepArgs) -> Result<(), SimError> {
    let (sweep, out) = args.files.load()?;
    let env = |name: &str| std::env::var(name).ok();
    let shard = match args.shard {
        Some(ShardArg::All) => None,
        Some(ShardArg::Part(shard)) => Some(shard),
        Some(ShardArg::Slurm) => Some(Shard::from_slurm_env(env)?.ok_or_else(|| {
            SimError::Experiment(
                "--shard slurm: SLURM_ARRAY_TASK_ID is not set (not a Slurm array task): give --shard I/N or all".into(),
            )
        })?),
        None => Shard::from_slurm_env(env)?,
    };
    for cell in &sweep.cells {
        let spec = &cell.experiment.spec;
        check_size(
            spec.lifetimes,
            spec.trials,
            cell.experiment.conditions.len(),
        )?;
    }
    let jobs = jobs(args.jobs)?;
    prepare_output_dir(&out)?;
    let mine: Vec<_> = sweep
        .cells
        .iter()
        .filter(|c| shard.is_none_or(|s| s.owns(c.index)))
        .collect();
    match shard {
        Some(s) => eprintln!(
            "sweep {}: shard {s} runs {} of {} cells into {}, {jobs} threads",
            sweep.source.name,
            mine.len(),
            sweep.cells.len(),
            out.display()
        ),
        None => eprintln!(
            "sweep {}: {} cells into {}, {jobs} threads",
            sweep.source.name,
            sweep.cells.len(),
            out.display()
        ),
    }
    let started = Instant::now();
    for (k, cell) in mine.iter().enumerate() {
        interrupt::check()?;
        let place = format!("cell {} ({} of {})", cell.name, k + 1, mine.len());
        match sweep.status(&out, cell) {
            CellStatus::Done(_) => {
                eprintln!("{place}: finished before, skipped");
                continue;
            }
            CellStatus::Missing => {}
            other => eprintln!("{place}: {}, redoing it", other.word()),
        }
        let spec = &cell.experiment.spec;
        let total = cell.experiment.conditions.len() as u64
            * u64::from(spec.lifetimes)
            * u64::from(spec.trials);
        eprintln!("{place}: running {total} trials");
        let progress = Progress::new(total, args.quiet);
        let result = sweep.run_cell(&out, cell, jobs, &|n| progress.add(n), &|p| {
            progress.phase(p)
        });
        progress.finish();
        let record = result?;
        let outcome = match &record.comparison {
            Some(c) => format!(
                "{} - {} = {:+.3}, ahead in {} of {}",
                c.condition, c.baseline, c.difference, c.ahead, c.lifetimes
            ),
            None => record
                .conditions
                .iter()
                .map(|c| format!("{} {:.3}", c.name, c.mean))
                .collect::<Vec<_>>()
                .join(", "),
        };
        eprintln!(
            "{place}: done in {:.1} s: {outcome}",
            record.timing.wall_seconds
        );
    }
    eprintln!(
        "sweep: {} cells handled in {:.1} s",
        mine.len(),
        started.elapsed().as_secs_f64()
    );
    match shard {
        None => print_merge(&sweep, &out),
        Some(s) => {
            eprintln!(
                "shard {s} done; when every shard is: sim-host sweep merge --config {} --out {}",
                sweep.source.name,
                out.display()
            );
            Ok(())
        }
    }
}

fn print_merge(sweep: &Sweep, out: &Path) -> Result<(), SimError> {
    let merged = sweep.merge(out)?;
    let a = &merged.aggregate;
    say!(
        "sweep {}: {} of {} cells in the aggregate",
        sweep.source.name,
        a.cells_done,
        a.cells_planned
    );
    say!("\n{}", a.markdown());
    let t = &merged.timing;
    say!(
        "timing: {} cells, {:.1} s of cell wall time, {:.3} core-hours held (wall x threads), {:.3} CPU-hours used, {:.1} s from the first cell's start to the last one's end",
        t.cells,
        t.cell_seconds,
        t.core_hours,
        t.cpu_hours,
        t.span_seconds
    );
    say!("\nwritten to {}:", out.display());
    for file in sim_host::sweep::AGGREGATE_FILES
        .iter()
        .chain(&[sim_host::sweep::TIMING_JSON])
    {
        say!("  {}", out.join(file).display());
    }
    if !merged.missing.is_empty() {
        eprintln!(
            "incomplete: {} of {} cells missing: {}",
            merged.missing.len(),
            a.cells_planned,
            merged
                .missing
                .iter()
                .map(|m| format!("{} ({})", m.cell, m.status))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(())
}

fn run_sweep_compare(files: &SweepFiles) -> Result<(), SimError> {
    let (sweep, out) = files.load()?;
    let (results, missing) = sim_host::compare::compare(&sweep, &out)?;
    let table = sim_host::compare::markdown(&results, &missing);
    let path = out.join("compare.md");
    std::fs::write(&path, &table).map_err(|source| SimError::Write { path, source })?;
    say!("{table}");
    Ok(())
}

fn run_sweep_merge(files: &SweepFiles) -> Result<(), SimError> {
    let (sweep, out) = files.load()?;
    print_merge(&sweep, &out)
}

fn run_sweep_plan(args: PlanArgs) -> Result<(), SimError> {
    let (sweep, out) = args.files.load()?;
    if args.count {
        say!("{}", sweep.tasks);
        return Ok(());
    }
    let shape: Vec<String> = sweep
        .dimensions
        .iter()
        .map(|d| format!("{} ({})", d.labels.len(), d.name))
        .chain(std::iter::once(format!(
            "{} seed{}",
            sweep.seeds.len(),
            if sweep.seeds.len() == 1 { "" } else { "s" }
        )))
        .collect();
    say!(
        "sweep {}: {} cells = {}; {} tasks (--shard I/{}, or a Slurm array of {})",
        sweep.source.name,
        sweep.cells.len(),
        shape.join(" x "),
        sweep.tasks,
        sweep.tasks,
        sweep.tasks
    );
    say!("output folder: {}", out.display());
    let mut counts = std::collections::BTreeMap::new();
    for cell in &sweep.cells {
        let status = sweep.status(&out, cell);
        let spec = &cell.experiment.spec;
        *counts.entry(status.word()).or_insert(0usize) += 1;
        say!(
            "  {:<8} {} ({} x {} lifetimes x {} trials)",
            status.word(),
            cell.name,
            cell.experiment.conditions.len(),
            spec.lifetimes,
            spec.trials
        );
    }
    let parts: Vec<String> = counts.iter().map(|(w, n)| format!("{n} {w}")).collect();
    say!("{} cells: {}", sweep.cells.len(), parts.join(", "));
    Ok(())
}

fn absolute(path: &Path) -> Result<PathBuf, SimError> {
    std::path::absolute(path).map_err(|source| SimError::Read {
        path: path.to_path_buf(),
        source,
    })
}

fn run_sweep_slurm(args: SlurmArgs) -> Result<(), SimError> {
    let (sweep, out) = args.files.load()?;
    let tasks = args
        .tasks
        .map_or(sweep.tasks, |t| t as usize)
        .min(sweep.cells.len().max(1));
    prepare_output_dir(&out)?;
    let out = absolute(&out)?;
    let slurm_dir = out.join("slurm");
    let logs = slurm_dir.join("logs");
    prepare_output_dir(&logs)?;
    let binary = match args.binary {
        Some(b) => absolute(&b)?,
        None => std::env::current_exe().map_err(|source| SimError::Read {
            path: PathBuf::from("the running sim-host binary"),
            source,
        })?,
    };
    let config = args
        .files
        .config
        .as_deref()
        .ok_or_else(|| SimError::Experiment("give the sweep file: --config FILE".into()))?;
    let paths = SlurmPaths {
        binary,
        config: absolute(config)?,
        cwd: absolute(Path::new("."))?,
        script: slurm_dir.join("sweep.sbatch"),
        out: out.clone(),
        logs,
    };
    let script = sweep.slurm_script(&paths, tasks);
    sim_host::output::write_atomically(&paths.script, script.as_bytes())?;
    let merge = slurm_dir.join("merge.sbatch");
    sim_host::output::write_atomically(&merge, sweep.merge_script(&paths).as_bytes())?;
    say!(
        "wrote {} (an array of {tasks} tasks over {} cells, {} CPU(s) each) and {}",
        paths.script.display(),
        sweep.cells.len(),
        sweep.slurm.cpus_per_task.unwrap_or(1),
        merge.display()
    );
    say!("submit both, the merge after the array:");
    say!("  job=$(sbatch --parsable {})", paths.script.display());
    say!("  sbatch --dependency=afterany:$job {}", merge.display());
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let handler = ctrlc::set_handler(|| {
        if interrupt::requested() {
            // A second signal: stop at once (the staging folder may stay behind).
            eprintln!("\ninterrupted again: exiting now");
            std::process::exit(130);
        }
        eprintln!("\ninterrupt: stopping (press Ctrl-C again to exit at once)");
        interrupt::request();
    });
    if let Err(e) = handler {
        eprintln!("warning: cannot catch Ctrl-C ({e}); an interrupted run writes nothing anyway");
    }
    let result = match cli.command {
        Command::Reproduce(args) => run_reproduce(args),
        Command::Trajectory(args) => run_trajectory(args),
        Command::Export(args) => run_export(args),
        Command::Inspect(args) => run_inspect(args),
        Command::Calibrate(args) => run_calibrate(args),
        Command::Diagnose(args) => run_diagnose(args),
        Command::Sweep(args) => match args.action {
            None => run_sweep(args),
            Some(SweepAction::Plan(plan)) => run_sweep_plan(plan),
            Some(SweepAction::Merge(files)) => run_sweep_merge(&files),
            Some(SweepAction::Slurm(slurm)) => run_sweep_slurm(slurm),
            Some(SweepAction::Compare(files)) => run_sweep_compare(&files),
        },
        Command::Fil(args) => match args.experiment.load() {
            Ok(experiment) => return sim_host::fil::command(&experiment, args.link),
            Err(e) => Err(e),
        },
        Command::Operator(args) => match args.experiment.load() {
            Ok(experiment) => return sim_host::operator::command(&experiment, args.link),
            Err(e) => Err(e),
        },
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            if matches!(e, SimError::Interrupted) {
                eprintln!("the output folder keeps what it held before this run");
            }
            ExitCode::from(e.exit_code())
        }
    }
}
