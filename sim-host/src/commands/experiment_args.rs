//! The experiment file and the overrides of its keys: the options `reproduce`,
//! `trajectory`, `export`, `diagnose`, `fil` and `operator` share.

use std::path::PathBuf;

use clap::Args;
use ssrl_lab::conditions;
use ssrl_lab::error::SimError;
use ssrl_lab::experiment::{MAX_LIFETIMES, MAX_TRIALS};
use ssrl_lab::experiment_file::{Experiment, Loaded, parse_value};

/// The master seed used when none is given.
pub(crate) const DEFAULT_SEED: u64 = 1;
/// The largest master seed: a TOML integer.
pub(crate) const MAX_SEED: u64 = i64::MAX as u64;

/// The experiment file and the overrides of its keys.
#[derive(Args, Debug)]
pub(crate) struct ExperimentArgs {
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
    pub(crate) fn load(&self) -> Result<Experiment, SimError> {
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

/// A condition's name, checked against the registry.
pub(crate) fn condition_name(name: &str) -> Result<String, String> {
    match conditions::by_name(name) {
        Some(_) => Ok(name.to_string()),
        None => Err(format!(
            "unknown condition `{name}` (known: {})",
            conditions::names().join(", ")
        )),
    }
}
