//! Experiments as files: a TOML file says everything a run is — the conditions, their
//! lifetimes and trials, the master seed, the learner's parameters and reward window,
//! the trial limits, the task, the arena, the lights' values and their swap, the robot,
//! and any condition's own parameters (`[condition.<name>]`, over the defaults its
//! entry in the conditions table gives).
//!
//! Design goals:
//! - **One mechanism.** `reproduce` runs a file (the built-in default is the repo's
//!   `experiments/paper.toml`, compiled in); its flags (`--trials`, `--seed`, `--side`,
//!   `--set key=value`, …) and a sweep's cells are overrides of the file's keys, applied
//!   by [`Loaded::set`], never a second path into the experiment.
//! - **Refused with the key's name and line.** Unknown keys (serde's
//!   `deny_unknown_fields`), values of the wrong type and values out of range all stop
//!   the run before it starts, naming the key, the file and the line (or the flag or
//!   sweep entry the value came from).
//! - **Repeatable from its own output.** [`Experiment::to_toml`] is the fully resolved
//!   experiment (every key explicit, the window as a number of trials); a run writes it
//!   to `experiment.toml`, and running that file gives the same bytes.
//!
//! A key left out of a file takes the paper's value ([`ExperimentFile::default`], which
//! equals `experiments/paper.toml`: tested).
//!
//! ```
//! use ssrl_lab::experiment_file::Loaded;
//!
//! let mut loaded = Loaded::from_str("mine.toml", "trials = 2000\n[learner]\neta_mu = 0.25\n")?;
//! loaded.set("learner.eta_sigma", toml::Value::Float(0.25), "--set learner.eta_sigma=0.25")?;
//! let experiment = loaded.resolve()?;
//! assert_eq!(experiment.spec.trials, 2000);
//! assert_eq!(experiment.spec.window, 400); // 20 % of 2000
//! assert_eq!(experiment.spec.config.eta_mu, 0.25);
//!
//! let bad = Loaded::from_str("bad.toml", "[learner]\neta_mu = -1.0\n")?.resolve();
//! let message = bad.unwrap_err().to_string();
//! assert!(message.contains("bad.toml line 2") && message.contains("learner.eta_mu"), "{message}");
//! # Ok::<(), ssrl_lab::SimError>(())
//! ```
//!
//! Its pieces: `sections` (the file's sections and their defaults), `obstacles` (the
//! obstacle task's `[obstacles]` section, its layouts as data), `resolve` (a file
//! checked and turned into an [`Experiment`]), `source` (where a file comes from and
//! its overrides: [`Source`], [`Loaded`]); this module holds the file, the resolved
//! experiment and the built-in paper's.

use std::collections::BTreeMap;
use std::fmt;

use serde::{Deserialize, Serialize};

use crate::condition::Condition;
use crate::conditions;
use crate::experiment::ExperimentSpec;

mod obstacles;
mod resolve;
mod sections;
mod source;

pub use obstacles::{DEFAULT_HEIGHT, ObstacleEntry, ObstaclesSection};

pub use sections::{
    ArenaSection, ConditionSection, LearnerSection, LimitsSection, RewardsSection, RobotSection,
    SwapSetting, TaskSection, Window,
};
pub use source::{Loaded, Source, parse_value};

/// The repo's `experiments/paper.toml`, compiled in: the default experiment.
pub const PAPER_TOML: &str = include_str!("../../../experiments/paper.toml");

/// Keys a file may leave out with no value at all (absent from a resolved file when
/// unset), which an override may still set.
const OPTIONAL_KEYS: [&str; 2] = ["learner.start", "learner.start_sha256"];

/// The name of the copy of the start snapshot (`learner.start`) a run writes beside
/// its `experiment.toml`; the resolved experiment names it.
pub const START_SNAPSHOT: &str = "start.ssrl";

/// The name the built-in default goes by in messages.
pub const PAPER_TOML_NAME: &str = "experiments/paper.toml (built in)";

/// An experiment file, as written (floats as the file gives them, in `f64`; the run
/// uses them as `f32`). Every key has the paper's value as its default.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ExperimentFile {
    /// The conditions, by name.
    pub conditions: Vec<String>,
    /// Lifetimes per condition.
    pub lifetimes: u32,
    /// Trials per lifetime.
    pub trials: u32,
    /// The master seed.
    pub seed: u64,
    /// `[learner]`.
    pub learner: LearnerSection,
    /// `[limits]`.
    pub limits: LimitsSection,
    /// `[task]`.
    pub task: TaskSection,
    /// `[arena]`.
    pub arena: ArenaSection,
    /// `[rewards]`.
    pub rewards: RewardsSection,
    /// `[robot]`.
    pub robot: RobotSection,
    /// `[obstacles]`: present, the experiment is the obstacle task's in this arena
    /// (`[arena]`, `[rewards]`, `[task]` and `limits.timeout_penalty` are then the
    /// lights task's, unused); absent, the paper's lights.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub obstacles: Option<ObstaclesSection>,
    /// `[condition.<name>]`: parameters of conditions by name (absent: every
    /// condition at its defaults).
    #[serde(skip_serializing_if = "BTreeMap::is_empty")]
    pub condition: BTreeMap<String, ConditionSection>,
}

impl Default for ExperimentFile {
    fn default() -> Self {
        ExperimentFile {
            conditions: conditions::PAPER.iter().map(|c| c.name().into()).collect(),
            lifetimes: 30,
            trials: 4000,
            seed: 1,
            learner: LearnerSection::default(),
            limits: LimitsSection::default(),
            task: TaskSection::default(),
            arena: ArenaSection::default(),
            rewards: RewardsSection::default(),
            robot: RobotSection::default(),
            obstacles: None,
            condition: BTreeMap::new(),
        }
    }
}

/// A value out of range: the key (`learner.eta_mu`) and why.
#[derive(Clone, Debug, PartialEq)]
pub struct Invalid {
    /// The dotted key (`condition.<name>.<key>` keys are leaked: one per refusal).
    pub key: &'static str,
    /// What is wrong, for the reader.
    pub message: String,
}

fn invalid<T>(key: &'static str, message: impl Into<String>) -> Result<T, Invalid> {
    Err(Invalid {
        key,
        message: message.into(),
    })
}

/// An experiment ready to run: its spec, its conditions, and the resolved file.
#[derive(Clone)]
pub struct Experiment {
    /// What the simulation runs.
    pub spec: ExperimentSpec,
    /// The conditions, in the file's order.
    pub conditions: Vec<&'static dyn Condition>,
    /// The file, fully resolved: the window as a number of trials.
    pub file: ExperimentFile,
}

impl fmt::Debug for Experiment {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Experiment")
            .field("spec", &self.spec)
            .field("conditions", &self.file.conditions)
            .finish()
    }
}

impl Experiment {
    /// The paper's experiment with master seed `seed` (the built-in file).
    pub fn paper(seed: u64) -> Experiment {
        let file = ExperimentFile {
            seed,
            ..ExperimentFile::default()
        };
        file.resolve().expect("the paper's experiment is valid")
    }

    /// The resolved experiment as a TOML file: what `experiment.toml` holds.
    pub fn to_toml(&self) -> String {
        let body = toml::to_string(&self.file).expect("an experiment file serialises");
        format!(
            "# The fully resolved experiment of a sim-host run: every key explicit, the\n\
             # reward window in trials. Repeat the run with\n\
             #   sim-host reproduce --config experiment.toml\n\n{body}"
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_built_in_file_is_the_paper_s_experiment() {
        let loaded = Loaded::builtin();
        assert_eq!(loaded.file, ExperimentFile::default());
        let e = loaded.resolve().unwrap();
        assert_eq!(
            ExperimentSpec {
                file: None,
                ..e.spec
            },
            ExperimentSpec::paper(1)
        );
        assert_eq!(
            e.spec.file,
            Some(&serde_json::to_value(&e.file).unwrap()),
            "the spec records its file"
        );
        assert_eq!(e.spec.window, 800);
    }

    #[test]
    fn windows_parse_as_trials_or_percent() {
        let w =
            |s: &str| toml::from_str::<LearnerSection>(&format!("window = {s}")).map(|l| l.window);
        assert_eq!(w("400").unwrap(), Window::Trials(400));
        assert_eq!(w("\"12.5%\"").unwrap(), Window::Percent(12.5));
        assert!(w("\"0%\"").is_err() && w("\"abc\"").is_err() && w("-3").is_err());
        assert_eq!(Window::Percent(20.0).resolve(2000), 400);
        assert_eq!(Window::Percent(20.0).resolve(2), 1);
    }

    #[test]
    fn command_line_values_parse_as_toml_or_as_a_word() {
        assert_eq!(parse_value("0.25"), toml::Value::Float(0.25));
        assert_eq!(parse_value("3"), toml::Value::Integer(3));
        assert_eq!(parse_value("east"), toml::Value::String("east".into()));
        assert!(parse_value("[0.2, 0.5]").is_array());
    }
}
