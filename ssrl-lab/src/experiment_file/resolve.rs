//! An experiment file resolved: every key checked and turned into the
//! [`ExperimentSpec`] and the conditions it runs, or refused naming the key.

use ssrl_nostd::paper::PaperTask;
use ssrl_nostd::{Config, ConfigField, TrialLimits};

use crate::condition::Condition;
use crate::condition::Defaults;
use crate::conditions;
use crate::controller::HOST_WINDOW_CAPACITY;
use crate::error::SimError;
use crate::experiment::{ExperimentSpec, MAX_LIFETIMES, MAX_TRIALS, Parameters, TaskKind};
use crate::spec::MAX_SET_CONDITIONS;
use ssrl_arena::body::{self, Body};
use ssrl_arena::geometry::{ArenaGeometry, MAX_LIGHTS, MAX_SIDE, MIN_LIGHT_WIDTH, PerLight};
use ssrl_arena::lifetime::{Rewards, Swap};
use ssrl_arena::world::WorldConfig;
use std::path::Path;

use super::sections::{ConditionSection, Window};
use super::{Experiment, ExperimentFile, Invalid, invalid};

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

/// Reads the snapshot `learner.start` names and checks it: a snapshot of the paper's
/// network, whose configuration and window are the experiment's. Its bytes are kept
/// for the run's lifetime (a run reads one such file once).
/// Where two learner configurations differ, key by key: `learner.eta_mu = 0.25 in
/// the snapshot, 0.5 here`.
fn config_differences(snapshot: &Config, here: &Config) -> String {
    let fields = |c: &Config| {
        [
            ("eta_mu", c.eta_mu),
            ("eta_sigma", c.eta_sigma),
            ("discount_mu", c.discount_mu),
            ("discount_sigma", c.discount_sigma),
            ("sigma_min", c.sigma_min),
            ("sigma_max", c.sigma_max),
            ("sigma_init", c.sigma_init),
            ("mu_init_min", c.mu_init_min),
            ("mu_init_max", c.mu_init_max),
        ]
    };
    fields(snapshot)
        .iter()
        .zip(fields(here))
        .filter(|((_, a), (_, b))| a.to_bits() != b.to_bits())
        .map(|((key, a), (_, b))| format!("learner.{key} = {a} in the snapshot, {b} here"))
        .collect::<Vec<_>>()
        .join("; ")
}

/// The snapshot at `path` (relative: under `dir`), checked against `config`, `window`
/// and the digest the file gives; returns its bytes and their SHA-256 in hex.
fn check_start(
    dir: &Path,
    path: &str,
    sha256: Option<&str>,
    config: &Config,
    window: usize,
) -> Result<(&'static [u8], String), Invalid> {
    let full = dir.join(path);
    let path = full.display();
    let bytes = match crate::input::read_limited(&full, crate::input::SNAPSHOT_LIMIT) {
        Ok(bytes) => bytes,
        Err(SimError::Read { source, .. }) => {
            return invalid("learner.start", format!("cannot read {path}: {source}"));
        }
        Err(e) => return invalid("learner.start", e.to_string()),
    };
    let digest = crate::input::sha256_hex(&bytes);
    if let Some(expected) = sha256 {
        if expected.len() != 64 || !expected.bytes().all(|b| b.is_ascii_hexdigit()) {
            return invalid(
                "learner.start_sha256",
                "must be 64 hex digits (the SHA-256 of the start snapshot, as `sha256sum` prints it)",
            );
        }
        if !expected.eq_ignore_ascii_case(&digest) {
            return invalid(
                "learner.start_sha256",
                format!("{path} is not this snapshot: its SHA-256 is {digest}"),
            );
        }
    }
    let summary = match crate::snapshots::summarise(&bytes) {
        Ok(summary) => summary,
        Err(e) => return invalid("learner.start", format!("{path} is refused: {e}")),
    };
    if summary.config != *config {
        return invalid(
            "learner.start",
            format!(
                "{path} holds a learner of another configuration ({}); give [learner] its values",
                config_differences(&summary.config, config)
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
    Ok((Box::leak(bytes.into_boxed_slice()), digest))
}

impl ExperimentFile {
    /// Checks every key and builds the experiment; the first problem found names its
    /// key. Every spec this accepts also passes [`ExperimentSpec::validate`].
    pub fn resolve(&self) -> Result<Experiment, Invalid> {
        self.resolve_in(Path::new(""))
    }

    /// [`resolve`](Self::resolve), a relative `learner.start` taken from `dir`.
    pub fn resolve_in(&self, dir: &Path) -> Result<Experiment, Invalid> {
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
        config.validate().map_err(|e| refused_config(e, &config))?;
        let window = check_window(l.window, self.trials, "learner.window")?;
        let condition_parameters =
            self.check_condition_parameters(&conditions, config, l.window)?;
        let start = match &l.start {
            None if l.start_sha256.is_some() => {
                return invalid(
                    "learner.start_sha256",
                    "is the digest of learner.start, which is not given",
                );
            }
            None => None,
            Some(path) => Some(check_start(
                dir,
                path,
                l.start_sha256.as_deref(),
                &config,
                window,
            )?),
        };
        let learner_start = start.as_ref().map(|(bytes, _)| *bytes);
        let limits = TrialLimits::new(self.limits.max_steps).map_err(refused)?;
        let task = PaperTask::new(
            self.task.wheel_scale as f32,
            self.limits.timeout_penalty as f32,
        )
        .map_err(refused)?;
        let body = self.check_robot()?;
        let arena = self.check_arena(body.radius)?;
        let rewards = self.check_rewards(arena.light_count())?;
        let kind = match &self.obstacles {
            None => TaskKind::Lights,
            Some(section) => {
                if self.learner.start.is_some() {
                    return invalid(
                        "learner.start",
                        "a snapshot holds the lights task's network (19 x 2): the obstacle task's learners start fresh",
                    );
                }
                // Leaked, like the start snapshot: one per resolved experiment.
                TaskKind::Obstacles(Box::leak(Box::new(section.check(self.trials, body)?)))
            }
        };
        if let Some(c) = conditions.iter().find(|c| !c.runs(&kind)) {
            let (task, other) = match kind {
                TaskKind::Lights => ("lights", "obstacle"),
                TaskKind::Obstacles(_) => ("obstacle", "lights"),
            };
            return invalid(
                "conditions",
                format!(
                    "`{}` has no controller for the {task} task (only the {other} task's): leave it out",
                    c.name()
                ),
            );
        }
        let spec = ExperimentSpec {
            kind,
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
            condition_parameters,
            file: None,
        };
        // A backstop: every rule of the simulator, whether or not checked above.
        if let Err(e) = spec.validate() {
            return invalid("", e.to_string());
        }
        let mut file = self.clone();
        file.learner.window = Window::Trials(window as u32);
        // The run writes the snapshot beside its experiment.toml, which names that
        // copy and its digest: the results folder repeats the run wherever it goes.
        if let Some((_, digest)) = start {
            file.learner.start = Some(super::START_SNAPSHOT.to_string());
            file.learner.start_sha256 = Some(digest);
        }
        // Leaked, like the start snapshot: one per resolved experiment.
        let recorded = serde_json::to_value(&file).expect("an experiment file serialises");
        let spec = ExperimentSpec {
            file: Some(Box::leak(Box::new(recorded))),
            ..spec
        };
        Ok(Experiment {
            spec,
            conditions,
            file,
        })
    }

    /// Every `[condition.<name>]` table over its condition's defaults, checked, and the
    /// defaults of every condition run checked too.
    fn check_condition_parameters(
        &self,
        run: &[&'static dyn Condition],
        learner: Config,
        learner_window: Window,
    ) -> Result<[Option<(&'static str, Parameters)>; MAX_SET_CONDITIONS], Invalid> {
        let mut set = [None; MAX_SET_CONDITIONS];
        if self.condition.len() > MAX_SET_CONDITIONS {
            return invalid(
                "condition",
                format!("set the parameters of at most {MAX_SET_CONDITIONS} conditions"),
            );
        }
        for (slot, (name, section)) in set.iter_mut().zip(&self.condition) {
            let Some(c) = conditions::by_name(name) else {
                return invalid(
                    leak(format!("condition.{name}")),
                    format!(
                        "unknown condition `{name}` (known: {})",
                        conditions::names().join(", ")
                    ),
                );
            };
            let parameters = self.condition_parameters(c, section, learner, learner_window)?;
            *slot = Some((c.name(), parameters));
        }
        for c in run {
            if !self.condition.contains_key(c.name()) {
                self.condition_parameters(
                    *c,
                    &ConditionSection::default(),
                    learner,
                    learner_window,
                )?;
            }
        }
        Ok(set)
    }

    /// `section` over `condition`'s defaults, checked; a refusal names
    /// `condition.<name>.<key>`.
    fn condition_parameters(
        &self,
        condition: &'static dyn Condition,
        section: &ConditionSection,
        learner: Config,
        learner_window: Window,
    ) -> Result<Parameters, Invalid> {
        let name = condition.name();
        let (mut config, default_window) = match condition.defaults() {
            Defaults::Learner => (learner, learner_window),
            Defaults::Own {
                config,
                window_percent,
            } => (config, Window::Percent(window_percent)),
        };
        let s = section;
        for (field, value) in [
            (&mut config.eta_mu, s.eta_mu),
            (&mut config.eta_sigma, s.eta_sigma),
            (&mut config.discount_mu, s.discount_mu),
            (&mut config.discount_sigma, s.discount_sigma),
            (&mut config.sigma_min, s.sigma_min),
            (&mut config.sigma_max, s.sigma_max),
            (&mut config.sigma_init, s.sigma_init),
            (&mut config.mu_init_min, s.mu_init_min),
            (&mut config.mu_init_max, s.mu_init_max),
        ] {
            if let Some(v) = value {
                *field = v as f32;
            }
        }
        let prefix = format!("condition.{name}.");
        config.validate().map_err(|e| {
            let mut refusal = refused_config(e, &config);
            if let Some(key) = refusal.key.strip_prefix("learner.") {
                refusal.key = leak(format!("{prefix}{key}"));
                refusal.message = refusal.message.replace("learner.", "");
            }
            refusal
        })?;
        let window = check_window(
            s.window.unwrap_or(default_window),
            self.trials,
            leak(format!("{prefix}window")),
        )?;
        Ok(Parameters { config, window })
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
            swap: self.check_swap()?,
        })
    }

    /// The swap, if a trial number splits the lifetime into two halves that both have
    /// trials (a first swapped trial in 1..trials, 0-based), or `halfway`, or `never`.
    /// A lifetime too short to have two halves (`never`, or `halfway` in 1 trial) is
    /// allowed: its summary has no halves, and says so.
    fn check_swap(&self) -> Result<Swap, Invalid> {
        let trials = self.trials;
        let swap = self.rewards.swap.swap();
        match swap {
            Swap::AtTrial(t) if t == 0 || t >= trials => invalid(
                "rewards.swap",
                format!(
                    "the first swapped trial (0-based) must be in 1..={} for a lifetime of {trials} trials, so that both halves have trials: give \"never\" for no swap",
                    trials.saturating_sub(1)
                ),
            ),
            swap => Ok(swap),
        }
    }
}

/// A key made at run time, kept for the refusal that names it (one per refusal).
fn leak(key: String) -> &'static str {
    Box::leak(key.into_boxed_str())
}

/// `window` resolved for a lifetime of `trials`, refused under `key` if it is 0 or
/// more than the host learner holds. A window longer than the lifetime is accepted:
/// it never fills, its slots not yet written count as zeros (as early in every
/// lifetime), and the learner keeps its length, as a snapshot exported from a short
/// run for a longer one must (`learner.start` checks that the window matches;
/// `sim-host/tests/snapshots.rs` exports a window of 800 from 400 trials).
fn check_window(window: Window, trials: u32, key: &'static str) -> Result<usize, Invalid> {
    if let Window::Trials(0) = window {
        return invalid(key, "must be 1 or more trials");
    }
    let resolved = window.resolve(trials);
    if resolved > HOST_WINDOW_CAPACITY {
        let given = match window {
            Window::Trials(_) => String::new(),
            Window::Percent(p) => format!(" ({p}% of {trials} trials)"),
        };
        return invalid(
            key,
            format!(
                "a window of {resolved} trials{given} is more than the host learner holds: give at most {HOST_WINDOW_CAPACITY} trials"
            ),
        );
    }
    Ok(resolved)
}

/// [`refused`] for a learner configuration: a rule that names other keys
/// (`>= learner.sigma_min`) says their values too, since the refused key's own value
/// may be fine and the other one the mistake (`--set learner.sigma_min=2`).
fn refused_config(e: ssrl_nostd::Error, config: &Config) -> Invalid {
    let mut refusal = refused(e);
    let others = match e {
        ssrl_nostd::Error::InvalidConfig(ConfigField::SigmaMax) => {
            format!("learner.sigma_min is {}", config.sigma_min)
        }
        ssrl_nostd::Error::InvalidConfig(ConfigField::SigmaInit) => format!(
            "learner.sigma_min is {}, learner.sigma_max {}",
            config.sigma_min, config.sigma_max
        ),
        ssrl_nostd::Error::InvalidConfig(ConfigField::MuInitMax) => {
            format!("learner.mu_init_min is {}", config.mu_init_min)
        }
        _ => return refusal,
    };
    refusal.message = format!("{} ({others})", refusal.message);
    refusal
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
