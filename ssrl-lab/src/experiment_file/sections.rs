//! The experiment file's sections (`[learner]`, `[limits]`, `[task]`, `[arena]`,
//! `[rewards]`, `[robot]`, `[condition.<name>]`) with their defaults, and the values written two ways (a
//! window in trials or as a percentage, a swap trial or `halfway`).

use std::fmt;

use serde::de::{self, Visitor};
use serde::{Deserialize, Deserializer, Serialize, Serializer};

use crate::controller::HOST_WINDOW_CAPACITY;
use crate::experiment::window_for;
use ssrl_arena::geometry::Wall;
use ssrl_arena::lifetime::Swap;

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
    pub(super) fn swap(self) -> Swap {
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

/// `[condition.<name>]`: one condition's parameters, each key optional. A key left
/// out keeps the condition's default (the conditions table's `defaults`: the
/// `[learner]` section's value for the learner, the random control and the SSRL
/// variants, the baseline's own for `srv` and `reinforce`). The keys are
/// `[learner]`'s, without `start`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ConditionSection {
    /// η_μ (the baselines' α).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub eta_mu: Option<f64>,
    /// η_σ (SRV's ρ).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub eta_sigma: Option<f64>,
    /// d_μ.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub discount_mu: Option<f64>,
    /// d_σ.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub discount_sigma: Option<f64>,
    /// σ's lower clamp.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sigma_min: Option<f64>,
    /// σ's upper clamp.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sigma_max: Option<f64>,
    /// σ at the start of a lifetime (REINFORCE's fixed σ).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sigma_init: Option<f64>,
    /// Low end of μ's (w's) initial draw.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mu_init_min: Option<f64>,
    /// High end of μ's (w's) initial draw.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mu_init_max: Option<f64>,
    /// The reward window (REINFORCE's baseline window): trials, or a percentage.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub window: Option<Window>,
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
    /// A relative path is the experiment file's folder's (an override's: the working
    /// directory's). A resolved experiment names the copy its run writes beside it,
    /// [`START_SNAPSHOT`](super::START_SNAPSHOT).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start: Option<String>,
    /// The SHA-256 of the `start` file's bytes, 64 hex digits: when given, a file that
    /// does not match is refused; a resolved experiment always records it, so the same
    /// file cannot run from another snapshot tomorrow.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub start_sha256: Option<String>,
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
            start_sha256: None,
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

/// `[robot]`: the e-puck's body and the control period (see [`Body`](ssrl_arena::body::Body)).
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
