//! Experiments as files: a TOML file says everything a run is — the conditions, their
//! lifetimes and trials, the master seed, the learner's parameters and reward window,
//! the trial limits, the task, the arena, the lights' values and their swap, the robot.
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

use std::collections::BTreeMap;
use std::fmt;
use std::path::Path;

use serde::de::{self, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};
use ssrl_nostd::paper::PaperTask;
use ssrl_nostd::{Config, ConfigField, TrialLimits};

use crate::conditions::{self, Condition, HOST_WINDOW_CAPACITY};
use crate::error::SimError;
use crate::experiment::{ExperimentSpec, MAX_LIFETIMES, MAX_TRIALS, window_for};
use ssrl_arena::body::{self, Body};
use ssrl_arena::geometry::{ArenaGeometry, MAX_LIGHTS, MAX_SIDE, MIN_LIGHT_WIDTH, PerLight, Wall};
use ssrl_arena::lifetime::{Rewards, Swap};
use ssrl_arena::world::WorldConfig;

/// The repo's `experiments/paper.toml`, compiled in: the default experiment.
pub const PAPER_TOML: &str = include_str!("../../experiments/paper.toml");

/// Keys a file may leave out with no value at all (absent from a resolved file when
/// unset), which an override may still set.
const OPTIONAL_KEYS: [&str; 1] = ["learner.start"];

/// The name the built-in default goes by in messages.
pub const PAPER_TOML_NAME: &str = "experiments/paper.toml (built in)";

/// The reward window's length: trials, or a percentage of the lifetime.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Window {
    /// This many trials (`window = 800`).
    Trials(u32),
    /// This percentage of `trials`, rounded to the nearest trial, halves up, at least
    /// 1 (`window = "20%"`; see [`window_for`]).
    Percent(f64),
}

impl Window {
    /// The length for a lifetime of `trials` trials.
    pub fn resolve(self, trials: u32) -> usize {
        match self {
            Window::Trials(n) => n as usize,
            Window::Percent(p) => window_for(trials, p),
        }
    }
}

impl Serialize for Window {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Window::Trials(n) => s.serialize_u32(*n),
            Window::Percent(p) => s.serialize_str(&format!("{p}%")),
        }
    }
}

impl<'de> Deserialize<'de> for Window {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Window, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Window;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a number of trials (800) or a percentage of the lifetime (\"20%\")")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Window, E> {
                u32::try_from(v).map(Window::Trials).map_err(|_| {
                    E::custom(format!(
                        "a window of {v} trials is out of range: give 1..={HOST_WINDOW_CAPACITY}"
                    ))
                })
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Window, E> {
                self.visit_i64(i64::try_from(v).unwrap_or(-1))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Window, E> {
                let percent = v
                    .trim()
                    .strip_suffix('%')
                    .and_then(|p| p.trim().parse::<f64>().ok())
                    .filter(|p| p.is_finite() && *p > 0.0 && *p <= 100.0);
                percent.map(Window::Percent).ok_or_else(|| {
                    E::custom(format!(
                        "`{v}` is not a window: give a number of trials (800) or a percentage of the lifetime in (0, 100] (\"20%\")"
                    ))
                })
            }
        }
        d.deserialize_any(V)
    }
}

/// When the highest and the lowest raw values swap, as a file says it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SwapSetting {
    /// `"halfway"`: at trial `trials / 2` (0-based).
    Halfway,
    /// `"never"`.
    Never,
    /// A 0-based trial number.
    AtTrial(u32),
}

impl SwapSetting {
    fn swap(self) -> Swap {
        match self {
            SwapSetting::Halfway => Swap::Halfway,
            SwapSetting::Never => Swap::Never,
            SwapSetting::AtTrial(t) => Swap::AtTrial(t),
        }
    }
}

impl Serialize for SwapSetting {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            SwapSetting::Halfway => s.serialize_str("halfway"),
            SwapSetting::Never => s.serialize_str("never"),
            SwapSetting::AtTrial(t) => s.serialize_u32(*t),
        }
    }
}

impl<'de> Deserialize<'de> for SwapSetting {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<SwapSetting, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = SwapSetting;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("\"halfway\", \"never\" or a 0-based trial number")
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<SwapSetting, E> {
                u32::try_from(v).map(SwapSetting::AtTrial).map_err(|_| {
                    E::custom(format!(
                        "swap trial {v} is out of range: give a 0-based trial number (0..={})",
                        u32::MAX
                    ))
                })
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<SwapSetting, E> {
                self.visit_i64(i64::try_from(v).unwrap_or(-1))
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<SwapSetting, E> {
                match v {
                    "halfway" => Ok(SwapSetting::Halfway),
                    "never" => Ok(SwapSetting::Never),
                    _ => Err(E::custom(format!(
                        "unknown swap `{v}`: give \"halfway\", \"never\" or a 0-based trial number"
                    ))),
                }
            }
        }
        d.deserialize_any(V)
    }
}

/// `[learner]`: the learner's parameters (see [`ssrl_nostd::Config`]), its window, and
/// where it starts.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LearnerSection {
    /// η_μ (Eq. 3).
    pub eta_mu: f64,
    /// η_σ (Eq. 6).
    pub eta_sigma: f64,
    /// d_μ, the mean trace's per-step discount.
    pub discount_mu: f64,
    /// d_σ, the deviation trace's per-step discount.
    pub discount_sigma: f64,
    /// σ's lower clamp (Eq. 5); the random control's lowest σ.
    pub sigma_min: f64,
    /// σ's upper clamp; the random control's highest σ.
    pub sigma_max: f64,
    /// σ at the start of a lifetime.
    pub sigma_init: f64,
    /// Low end of μ's initial draw.
    pub mu_init_min: f64,
    /// High end of μ's initial draw.
    pub mu_init_max: f64,
    /// The reward window: trials, or a percentage of the lifetime.
    pub window: Window,
    /// A snapshot file (`sim-host export`) every learner lifetime starts from instead
    /// of a fresh learner: its μ, σ, reward window and trial count (each lifetime
    /// keeps its own generator). Its configuration and window must be this section's.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
}

impl Default for LearnerSection {
    fn default() -> Self {
        // Config::PAPER's values as written (an f32 widened would print 0.05 as
        // 0.05000000074505806); a test checks they give Config::PAPER.
        LearnerSection {
            eta_mu: 0.5,
            eta_sigma: 0.5,
            discount_mu: 0.5,
            discount_sigma: 0.5,
            sigma_min: 0.05,
            sigma_max: 1.0,
            sigma_init: 0.9,
            mu_init_min: 0.0,
            mu_init_max: 1.0,
            window: Window::Percent(20.0),
            start: None,
        }
    }
}

/// `[limits]`: t_m and the timeout penalty.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LimitsSection {
    /// Control steps per trial at most (t_m of Eq. 8).
    pub max_steps: u32,
    /// The reward of a trial that reaches no light.
    pub timeout_penalty: f64,
}

impl Default for LimitsSection {
    fn default() -> Self {
        LimitsSection {
            max_steps: 1000,
            timeout_penalty: -0.25,
        }
    }
}

/// `[task]`: how activations become wheel speeds.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TaskSection {
    /// Wheel speed at full activation, cm/s.
    pub wheel_scale: f64,
}

impl Default for TaskSection {
    fn default() -> Self {
        TaskSection { wheel_scale: 15.0 }
    }
}

/// `[arena]`: the square, its lights, the start.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ArenaSection {
    /// Side of the square, cm.
    pub side: f64,
    /// Width of each light, cm.
    pub light_width: f64,
    /// The wall the lights stand on.
    pub light_wall: Wall,
    /// One entry per light: its centre as a fraction of the side along the wall.
    pub lights: Vec<f64>,
    /// The wall the robot faces at the start of every trial.
    pub start_facing: Wall,
}

impl Default for ArenaSection {
    fn default() -> Self {
        ArenaSection {
            // ArenaGeometry::CALIBRATED's (tested: an empty file resolves to it).
            side: 74.0,
            light_width: 6.0,
            light_wall: Wall::North,
            lights: vec![0.25, 0.5, 0.75],
            start_facing: Wall::South,
        }
    }
}

/// `[rewards]`: the lights' raw values and their swap.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RewardsSection {
    /// One raw value per light.
    pub values: Vec<f64>,
    /// When the highest and the lowest swap.
    pub swap: SwapSetting,
}

impl Default for RewardsSection {
    fn default() -> Self {
        RewardsSection {
            values: vec![0.9, 0.5, 0.1],
            swap: SwapSetting::Halfway,
        }
    }
}

/// `[robot]`: the e-puck's body and the control period (see [`Body`]).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotSection {
    /// Control period, s.
    pub time_step: f64,
    /// Relative motor noise amplitude.
    pub motor_noise: f64,
    /// Wheel speed clamp, cm/s.
    pub max_wheel_speed: f64,
    /// Body radius, cm.
    pub radius: f64,
    /// Wheel distance, cm.
    pub wheel_distance: f64,
}

impl Default for RobotSection {
    fn default() -> Self {
        RobotSection {
            // Enki's 1/30 s, written as the shortest decimal that parses to the same
            // f32 as 1.0 / 30.0 (Body::CALIBRATED's): what experiment.toml files show.
            time_step: 0.033333335,
            motor_noise: 0.05,
            max_wheel_speed: 12.8,
            radius: 3.7,
            wheel_distance: 5.1,
        }
    }
}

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
        }
    }
}

/// A value out of range: the key (`learner.eta_mu`) and why.
#[derive(Clone, Debug, PartialEq)]
pub struct Invalid {
    /// The dotted key.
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

/// The dotted key of a learner or loop field that `ssrl-nostd` refused, and its rule.
fn config_field(field: ConfigField) -> (&'static str, &'static str) {
    match field {
        ConfigField::EtaMu => ("learner.eta_mu", "must be finite and >= 0"),
        ConfigField::EtaSigma => ("learner.eta_sigma", "must be finite and >= 0"),
        ConfigField::DiscountMu => ("learner.discount_mu", "must lie in [0, 1]"),
        ConfigField::DiscountSigma => ("learner.discount_sigma", "must lie in [0, 1]"),
        ConfigField::SigmaMin => ("learner.sigma_min", "must be finite and > 0"),
        ConfigField::SigmaMax => (
            "learner.sigma_max",
            "must be finite and >= learner.sigma_min",
        ),
        ConfigField::SigmaInit => (
            "learner.sigma_init",
            "must lie in [learner.sigma_min, learner.sigma_max]",
        ),
        ConfigField::MuInitMin => ("learner.mu_init_min", "must be finite"),
        ConfigField::MuInitMax => (
            "learner.mu_init_max",
            "must be finite and >= learner.mu_init_min",
        ),
        ConfigField::WheelScale => ("task.wheel_scale", "must be finite and > 0"),
        ConfigField::WindowLength => ("learner.window", "must be 1 or more trials"),
        ConfigField::MaxSteps => ("limits.max_steps", "must be at least 1"),
        ConfigField::TimeoutPenalty => (
            "limits.timeout_penalty",
            "must be finite and within ±1e6 (MAX_ABS_REWARD)",
        ),
        // Set by a condition of the registry, not by a key.
        ConfigField::MuLimit => ("a condition's mu limit", "must be > 0"),
        // A field this version of the file does not set.
        _ => ("a learner or loop field", "is out of range"),
    }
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

/// Reads the snapshot `learner.start` names and checks it: a snapshot of the paper's
/// network, whose configuration and window are the experiment's. Its bytes are kept
/// for the run's lifetime (a run reads one such file once).
fn check_start(path: &str, config: &Config, window: usize) -> Result<&'static [u8], Invalid> {
    let bytes = match std::fs::read(path) {
        Ok(bytes) => bytes,
        Err(e) => return invalid("learner.start", format!("cannot read {path}: {e}")),
    };
    let summary = match crate::snapshots::summarise(&bytes) {
        Ok(summary) => summary,
        Err(e) => return invalid("learner.start", format!("{path} is refused: {e}")),
    };
    if summary.config != *config {
        return invalid(
            "learner.start",
            format!(
                "{path} holds a learner of another configuration ({:?}); give [learner] its values",
                summary.config
            ),
        );
    }
    if summary.sizes.2 as usize != window {
        return invalid(
            "learner.start",
            format!(
                "{path} holds a reward window of {} trials, this experiment's learner.window is {window}",
                summary.sizes.2
            ),
        );
    }
    Ok(Box::leak(bytes.into_boxed_slice()))
}

impl ExperimentFile {
    /// Checks every key and builds the experiment; the first problem found names its
    /// key. Every spec this accepts also passes [`ExperimentSpec::validate`].
    pub fn resolve(&self) -> Result<Experiment, Invalid> {
        let conditions = self.check_conditions()?;
        if !(1..=MAX_LIFETIMES).contains(&self.lifetimes) {
            return invalid("lifetimes", format!("must be in 1..={MAX_LIFETIMES}"));
        }
        if !(1..=MAX_TRIALS).contains(&self.trials) {
            return invalid("trials", format!("must be in 1..={MAX_TRIALS}"));
        }
        if i64::try_from(self.seed).is_err() {
            return invalid(
                "seed",
                format!("must be in 0..={} (a TOML integer)", i64::MAX),
            );
        }
        let l = &self.learner;
        let config = Config {
            eta_mu: l.eta_mu as f32,
            eta_sigma: l.eta_sigma as f32,
            discount_mu: l.discount_mu as f32,
            discount_sigma: l.discount_sigma as f32,
            sigma_min: l.sigma_min as f32,
            sigma_max: l.sigma_max as f32,
            sigma_init: l.sigma_init as f32,
            mu_init_min: l.mu_init_min as f32,
            mu_init_max: l.mu_init_max as f32,
        };
        config.validate().map_err(refused)?;
        let window = l.window.resolve(self.trials);
        if let Window::Trials(0) = l.window {
            return invalid("learner.window", "must be 1 or more trials");
        }
        if window > HOST_WINDOW_CAPACITY {
            let given = match l.window {
                Window::Trials(_) => String::new(),
                Window::Percent(p) => format!(" ({p}% of {} trials)", self.trials),
            };
            return invalid(
                "learner.window",
                format!(
                    "a window of {window} trials{given} is more than the host learner holds: give at most {HOST_WINDOW_CAPACITY} trials"
                ),
            );
        }
        let learner_start = match &l.start {
            None => None,
            Some(path) => Some(check_start(path, &config, window)?),
        };
        let limits = TrialLimits::new(self.limits.max_steps).map_err(refused)?;
        let task = PaperTask::new(
            self.task.wheel_scale as f32,
            self.limits.timeout_penalty as f32,
        )
        .map_err(refused)?;
        let body = self.check_robot()?;
        let arena = self.check_arena(body.radius)?;
        let rewards = self.check_rewards(arena.light_count())?;
        let spec = ExperimentSpec {
            lifetimes: self.lifetimes,
            trials: self.trials,
            master_seed: self.seed,
            world: WorldConfig {
                arena,
                body,
                start_heading: self.arena.start_facing.facing(),
                rewards,
            },
            limits,
            task,
            config,
            window,
            learner_start,
        };
        // A backstop: every rule of the simulator, whether or not checked above.
        if let Err(e) = spec.validate() {
            return invalid("", e.to_string());
        }
        let mut file = self.clone();
        file.learner.window = Window::Trials(window as u32);
        Ok(Experiment {
            spec,
            conditions,
            file,
        })
    }

    fn check_conditions(&self) -> Result<Vec<&'static dyn Condition>, Invalid> {
        if self.conditions.is_empty() {
            return invalid(
                "conditions",
                format!(
                    "name at least one condition (known: {})",
                    conditions::names().join(", ")
                ),
            );
        }
        let mut chosen: Vec<&'static dyn Condition> = Vec::new();
        for name in &self.conditions {
            let Some(c) = conditions::by_name(name) else {
                return invalid(
                    "conditions",
                    format!(
                        "unknown condition `{name}` (known: {})",
                        conditions::names().join(", ")
                    ),
                );
            };
            if chosen.iter().any(|d| d.name() == c.name()) {
                return invalid("conditions", format!("condition `{name}` is named twice"));
            }
            chosen.push(c);
        }
        Ok(chosen)
    }

    fn check_robot(&self) -> Result<Body, Invalid> {
        let r = &self.robot;
        let positive = |x: f32| x.is_finite() && x > 0.0;
        let time_step = r.time_step as f32;
        if !(positive(time_step)
            && (body::MIN_TIME_STEP..=body::MAX_TIME_STEP).contains(&time_step))
        {
            return invalid(
                "robot.time_step",
                "time step must lie in [0.001, 1] s: a control period of an e-puck-class robot",
            );
        }
        let motor_noise = r.motor_noise as f32;
        if !(motor_noise.is_finite() && (0.0..1.0).contains(&motor_noise)) {
            return invalid("robot.motor_noise", "motor noise must be in [0, 1)");
        }
        for (key, value) in [
            ("robot.max_wheel_speed", r.max_wheel_speed),
            ("robot.radius", r.radius),
            ("robot.wheel_distance", r.wheel_distance),
        ] {
            if !positive(value as f32) {
                return invalid(key, "must be finite and > 0");
            }
        }
        Ok(Body {
            time_step,
            motor_noise,
            max_wheel_speed: r.max_wheel_speed as f32,
            radius: r.radius as f32,
            wheel_distance: r.wheel_distance as f32,
        })
    }

    fn check_arena(&self, radius: f32) -> Result<ArenaGeometry, Invalid> {
        let a = &self.arena;
        let side = a.side as f32;
        if !(side.is_finite() && side > 4.0 * radius) {
            return invalid(
                "arena.side",
                format!(
                    "arena side must exceed four body radii ({} cm)",
                    4.0 * radius
                ),
            );
        }
        if side > MAX_SIDE {
            return invalid(
                "arena.side",
                "arena side must be at most 1000 cm (10 m): an e-puck's camera sees nothing across more",
            );
        }
        let light_width = a.light_width as f32;
        if !(light_width.is_finite() && light_width >= MIN_LIGHT_WIDTH) {
            return invalid(
                "arena.light_width",
                "light width must be at least 1 cm: a thinner light is never reached",
            );
        }
        if a.lights.is_empty() || a.lights.len() > MAX_LIGHTS {
            return invalid(
                "arena.lights",
                format!(
                    "an arena holds one to {MAX_LIGHTS} lights: give one to {MAX_LIGHTS} positions"
                ),
            );
        }
        let lights: Vec<f32> = a.lights.iter().map(|&x| x as f32).collect();
        if !lights.iter().all(|x| x.is_finite() && *x > 0.0 && *x < 1.0) {
            return invalid(
                "arena.lights",
                "light positions are fractions of the side, strictly inside (0, 1)",
            );
        }
        if lights.windows(2).any(|w| w[0] >= w[1]) {
            return invalid(
                "arena.lights",
                "light positions must increase along the wall",
            );
        }
        let arena = ArenaGeometry {
            side,
            light_width,
            light_wall: a.light_wall,
            lights: PerLight::new(&lights).map_err(|e| Invalid {
                key: "arena.lights",
                message: e.to_string(),
            })?,
        };
        let spans: Vec<(f32, f32)> = (0..arena.light_count())
            .map(|p| arena.light_span(p))
            .collect();
        if spans.iter().any(|&(l, r)| l <= 0.0 || r >= side) {
            return invalid(
                "arena.light_width",
                "every light must lie inside its wall, clear of the corners (arena.lights, arena.light_width)",
            );
        }
        if spans.windows(2).any(|w| w[0].1 >= w[1].0) {
            return invalid(
                "arena.light_width",
                "lights may not touch or overlap (arena.lights, arena.light_width)",
            );
        }
        Ok(arena)
    }

    fn check_rewards(&self, lights: usize) -> Result<Rewards, Invalid> {
        let r = &self.rewards;
        if r.values.len() != lights {
            return invalid(
                "rewards.values",
                format!(
                    "give one raw value per light: {lights} in arena.lights, {} here",
                    r.values.len()
                ),
            );
        }
        let values: Vec<f32> = r.values.iter().map(|&v| v as f32).collect();
        if !values
            .iter()
            .all(|v| v.is_finite() && v.abs() <= ssrl_nostd::MAX_ABS_REWARD)
        {
            return invalid(
                "rewards.values",
                format!(
                    "raw values must be finite and within ±{}",
                    ssrl_nostd::MAX_ABS_REWARD
                ),
            );
        }
        Ok(Rewards {
            values: PerLight::new(&values).map_err(|e| Invalid {
                key: "rewards.values",
                message: e.to_string(),
            })?,
            swap: r.swap.swap(),
        })
    }
}

fn refused(e: ssrl_nostd::Error) -> Invalid {
    let (key, message) = match e {
        ssrl_nostd::Error::InvalidConfig(field) => {
            let (key, rule) = config_field(field);
            (key, rule.to_string())
        }
        other => ("", other.to_string()),
    };
    Invalid { key, message }
}

/// A text file and its name, for messages that quote a line.
#[derive(Clone, Debug)]
pub struct Source {
    /// How messages name it (a path, or [`PAPER_TOML_NAME`]).
    pub name: String,
    /// Its text.
    pub text: String,
}

impl Source {
    /// Reads `path`.
    pub fn read(path: &Path) -> Result<Source, SimError> {
        let text = std::fs::read_to_string(path).map_err(|source| SimError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Ok(Source {
            name: path.display().to_string(),
            text,
        })
    }

    /// The 1-based line and column of byte `offset`.
    pub fn line_col(&self, offset: usize) -> (usize, usize) {
        let offset = offset.min(self.text.len());
        let before = &self.text[..offset];
        let line = before.matches('\n').count() + 1;
        let column = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
        (line, column)
    }

    /// `name line L, column C: message`, then the line quoted with a caret.
    pub fn at(&self, span: std::ops::Range<usize>, message: &str) -> String {
        let (line, column) = self.line_col(span.start);
        let text = self.text.lines().nth(line - 1).unwrap_or("");
        let width = self.text[span.start.min(self.text.len())..span.end.min(self.text.len())]
            .lines()
            .next()
            .map_or(1, |s| s.chars().count().max(1));
        let gutter = " ".repeat(line.to_string().len());
        format!(
            "{} line {line}, column {column}: {message}\n{gutter} |\n{line} | {text}\n{gutter} | {}{}",
            self.name,
            " ".repeat(column - 1),
            "^".repeat(width)
        )
    }

    /// A TOML error from this file, with the key and its line when it has a span.
    pub fn toml_error(&self, e: &toml::de::Error) -> String {
        match e.span() {
            Some(span) => {
                let message = match self.key_at(span.start) {
                    Some(key) => format!("{key}: {}", e.message()),
                    None => e.message().to_string(),
                };
                self.at(span, &message)
            }
            None => format!("{}: {}", self.name, e.message()),
        }
    }

    /// The dotted key whose name or value covers byte `offset`, the innermost one.
    pub fn key_at(&self, offset: usize) -> Option<String> {
        fn walk(table: &toml::de::DeTable<'_>, prefix: &str, offset: usize) -> Option<String> {
            for (key, value) in table.iter() {
                let name = if prefix.is_empty() {
                    key.get_ref().to_string()
                } else {
                    format!("{prefix}.{}", key.get_ref())
                };
                let inside = |r: std::ops::Range<usize>| {
                    r.start <= offset && offset < r.end.max(r.start + 1)
                };
                if let Some(t) = value.get_ref().as_table()
                    && let Some(deeper) = walk(t, &name, offset)
                {
                    return Some(deeper);
                }
                if inside(key.span()) || (!value.get_ref().is_table() && inside(value.span())) {
                    return Some(name);
                }
            }
            None
        }
        let root = toml::de::DeTable::parse(&self.text).ok()?;
        walk(root.get_ref(), "", offset)
    }

    /// The span of the value of the dotted `key` in this TOML file, if it is there.
    pub fn span_of(&self, key: &str) -> Option<std::ops::Range<usize>> {
        let root = toml::de::DeTable::parse(&self.text).ok()?;
        let mut parts = key.split('.');
        let first = parts.next()?;
        let mut value = root.get_ref().get(first)?;
        for part in parts {
            value = value.get_ref().as_table()?.get(part)?;
        }
        Some(value.span())
    }
}

/// An experiment file read and parsed, with the overrides applied to it so far.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// The file's keys with the overrides.
    pub file: ExperimentFile,
    /// The file it came from.
    pub source: Source,
    /// For each overridden key, where its value came from (a flag, a sweep entry).
    pub overrides: BTreeMap<String, String>,
}

impl Loaded {
    /// The built-in default: the repo's `experiments/paper.toml`.
    pub fn builtin() -> Loaded {
        Loaded::from_str(PAPER_TOML_NAME, PAPER_TOML).expect("experiments/paper.toml parses")
    }

    /// Reads and parses the experiment file at `path`.
    pub fn read(path: &Path) -> Result<Loaded, SimError> {
        let source = Source::read(path)?;
        Loaded::parse(source)
    }

    /// `read`, or the built-in default for `None`.
    pub fn read_or_builtin(path: Option<&Path>) -> Result<Loaded, SimError> {
        match path {
            Some(p) => Loaded::read(p),
            None => Ok(Loaded::builtin()),
        }
    }

    /// Parses `text`, named `name` in messages.
    #[allow(clippy::should_implement_trait)] // two arguments: not FromStr
    pub fn from_str(name: &str, text: &str) -> Result<Loaded, SimError> {
        Loaded::parse(Source {
            name: name.to_string(),
            text: text.to_string(),
        })
    }

    fn parse(source: Source) -> Result<Loaded, SimError> {
        let file: ExperimentFile = toml::from_str(&source.text)
            .map_err(|e| SimError::Experiment(source.toml_error(&e)))?;
        Ok(Loaded {
            file,
            source,
            overrides: BTreeMap::new(),
        })
    }

    /// Sets the dotted `key` (`learner.eta_mu`, `trials`, `arena.lights`) to `value`,
    /// as if the file said so; `origin` names where the value came from in messages.
    /// An unknown key or a value of the wrong type is refused and nothing changes.
    pub fn set(&mut self, key: &str, value: toml::Value, origin: &str) -> Result<(), SimError> {
        let fail = |message: String| SimError::Experiment(format!("{origin}: {message}"));
        let mut root = toml::Table::try_from(&self.file)
            .map_err(|e| fail(format!("cannot represent the experiment: {e}")))?;
        let parts: Vec<&str> = key.split('.').collect();
        let (last, path) = parts
            .split_last()
            .ok_or_else(|| fail("an empty key".into()))?;
        let mut table = &mut root;
        for (i, part) in path.iter().enumerate() {
            match table.get_mut(*part).and_then(|v| v.as_table_mut()) {
                Some(t) => table = t,
                None => return Err(fail(unknown_key(&parts[..=i].join(".")))),
            }
        }
        let optional = OPTIONAL_KEYS.contains(&key);
        if (!optional && !table.contains_key(*last))
            || table.get(*last).is_some_and(|v| v.is_table())
        {
            let known: Vec<String> = table
                .iter()
                .filter(|(_, v)| !v.is_table())
                .map(|(k, _)| k.clone())
                .collect();
            return Err(fail(format!(
                "{} (keys here: {})",
                unknown_key(key),
                known.join(", ")
            )));
        }
        table.insert((*last).to_string(), value);
        let file: ExperimentFile = toml::Value::Table(root)
            .try_into()
            .map_err(|e: toml::de::Error| fail(format!("{key}: {}", e.message())))?;
        self.file = file;
        self.overrides.insert(key.to_string(), origin.to_string());
        Ok(())
    }

    /// Checks every key and builds the experiment. A value out of range is refused
    /// naming its key and where it came from: the file's line, the override, or the
    /// default it has when neither gave it.
    pub fn resolve(&self) -> Result<Experiment, SimError> {
        self.file
            .resolve()
            .map_err(|e| SimError::Experiment(self.explain(&e)))
    }

    /// Where `e`'s key got its value, and what is wrong with it.
    pub fn explain(&self, e: &Invalid) -> String {
        if e.key.is_empty() {
            return format!("{}: {}", self.source.name, e.message);
        }
        let value = self.value_text(e.key);
        let message = format!("{} = {value}: {}", e.key, e.message);
        if let Some(origin) = self.overrides.get(e.key) {
            return format!("{origin}: {message}");
        }
        match self.source.span_of(e.key) {
            Some(span) => self.source.at(span, &message),
            None => format!(
                "{}: {message} ({} is not in the file: this is its default, from experiments/paper.toml)",
                self.source.name, e.key
            ),
        }
    }

    fn value_text(&self, key: &str) -> String {
        let Ok(root) = toml::Value::try_from(&self.file) else {
            return "?".into();
        };
        let mut value = &root;
        for part in key.split('.') {
            match value.get(part) {
                Some(v) => value = v,
                None => return "?".into(),
            }
        }
        value.to_string()
    }
}

fn unknown_key(key: &str) -> String {
    format!("unknown key `{key}`")
}

/// Parses a command-line value as TOML (`0.25`, `[0.2, 0.5]`, `"east"`); a bare word
/// that is not TOML is taken as a string (`east`).
pub fn parse_value(text: &str) -> toml::Value {
    let document = format!("v = {text}");
    match toml::from_str::<toml::Table>(&document) {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or_else(|| toml::Value::String(text.into())),
        Err(_) => toml::Value::String(text.to_string()),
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
        assert_eq!(e.spec, ExperimentSpec::paper(1));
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
