//! `sim-host calibrate`: the random control's sweep of the geometry, or the
//! bisection of the arena side.

use clap::Args;
use ssrl_arena::WorldConfig;
use ssrl_lab::calibration::{self, Grid};
use ssrl_lab::error::SimError;
use ssrl_lab::experiment::{MAX_LIFETIMES, MAX_TRIALS};

use super::experiment_args::DEFAULT_SEED;
use super::workers::{check_size, jobs};

/// The random control's runs of a calibration.
#[derive(Args, Debug)]
pub(crate) struct RunArgs {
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
pub(crate) struct CalibrateArgs {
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

pub(crate) fn run_calibrate(args: CalibrateArgs) -> Result<(), SimError> {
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
pub(crate) fn single(values: Option<Vec<f32>>, default: f32, flag: &str) -> Result<f32, SimError> {
    match values.as_deref() {
        None => Ok(default),
        Some([one]) => Ok(*one),
        Some(_) => Err(SimError::InvalidGrid(format!(
            "--bisect-side runs at one {flag}: give a single value"
        ))),
    }
}

pub(crate) fn run_bisect_side(args: CalibrateArgs) -> Result<(), SimError> {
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
