//! `sim-host trajectory`: one trial of one lifetime drawn as a PNG (paper Fig. 2).

use std::path::{Path, PathBuf};

use clap::Args;
use ssrl_arena::lifetime::colour_name;
use ssrl_lab::conditions;
use ssrl_lab::error::SimError;
use ssrl_lab::experiment::{ExperimentSpec, MAX_LIFETIMES, run_lifetime};
use ssrl_lab::figures::{self, TrajectoryPanel};
use ssrl_lab::output::prepare_output_dir;

use super::experiment_args::{ExperimentArgs, condition_name};

#[derive(Args, Debug)]
pub(crate) struct TrajectoryArgs {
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
    #[arg(long, default_value = "out/trajectory.png")]
    out: PathBuf,
}

/// Refuses a trajectory `--out` that is not a PNG file path, before simulating.
pub(crate) fn check_png_path(out: &Path) -> Result<(), SimError> {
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

pub(crate) fn run_trajectory(args: TrajectoryArgs) -> Result<(), SimError> {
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
    let lights = run.arena.lights().ok_or(SimError::NoTrajectories)?;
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
        lights,
        spec.world.body.radius,
        &[panel],
    )?;
    let outcome = match trial.outcome.reached {
        Some((c, v)) => format!("reached {} (raw {v})", colour_name(c)),
        None => "reached no light".to_string(),
    };
    let colours: Vec<&str> = lights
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
