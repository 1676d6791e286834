//! A small deterministic scripted world, and the one self-test run on it that the host
//! and the firmware both execute, so that "same seed, same numbers" can be checked
//! across targets by comparing one digest. Test scaffolding, behind the `self-test`
//! feature: a robot needs none of it.
//!
//! [`ScriptedWorld`] is a toy, not a simulator: the robot only turns and moves along
//! its heading, each light keeps a fixed bearing and only its distance changes, and
//! a light's apparent half-width is inversely proportional to that distance. It uses
//! nothing but `f32` `+ − × ÷`, comparisons and `abs` — operations IEEE 754 rounds
//! identically everywhere — so it feeds the learner bit-identical inputs on every
//! target. It is allocation-free, has no error path and never panics: any
//! [`WheelSpeeds`] is accepted (non-finite speeds count as 0, the rest are clamped
//! to ±[`MAX_WHEEL`] cm/s).
//!
//! The camera line depends on the wheel commands (turning sweeps the lights across the
//! line, driving towards one widens it), some trials reach a light and some time out,
//! so the learner's updates vary from trial to trial.
//!
//! [`run`] runs a learner for a number of trials through
//! [`run_trial`] — the real control loop — and returns its
//! [`Figures`], including an FNV-1a [`digest`] of every μ and σ bit. A
//! [`Probe`] sees each control step and each end-of-trial update, which is how the
//! firmware counts their instructions without a second copy of the loop.
//!
//! ```
//! use ssrl_nostd::self_test::{self, SELF_TEST_SEED, SELF_TEST_TRIALS};
//!
//! let mut learner = self_test::init(SELF_TEST_SEED)?;
//! let mut world = self_test::ScriptedWorld::new();
//! let figures = self_test::run(&mut learner, SELF_TEST_SEED, &mut world, SELF_TEST_TRIALS, &mut ())
//!     .expect("the scripted world never fails");
//! assert_eq!(figures.updates, SELF_TEST_TRIALS);
//! figures.check(learner.config())?; // μ finite, σ in bounds, reached and timed-out trials
//! // Same seed, same world, same trials: the same bits.
//! let mut again = self_test::init(SELF_TEST_SEED)?;
//! let mut world = self_test::ScriptedWorld::new();
//! let repeat = self_test::run(&mut again, SELF_TEST_SEED, &mut world, SELF_TEST_TRIALS, &mut ())
//!     .expect("the scripted world never fails");
//! assert_eq!(figures.digest, repeat.digest);
//! # Ok::<(), Box<dyn core::error::Error>>(())
//! ```

use core::convert::Infallible;
use core::mem::MaybeUninit;

use crate::drive::WheelSpeeds;
use crate::hal::{Actuator, Arena, ControlClock, Sensor};
use crate::paper::vision::{CAMERA_PIXELS, COLOURS, CameraLine, LightColour, Pixel};
use crate::paper::{PaperLearner, PaperTask};
use crate::probe::{Probe, Probed};
use crate::{Config, DefaultRng, Error, RunError, TrialLimits, TrialOutcome, TrialRng, run_trial};

/// The seed of the self-test both the host and the firmware run.
pub const SELF_TEST_SEED: u64 = 0x55A1_2026;
/// The number of trials of that self-test.
pub const SELF_TEST_TRIALS: u32 = 200;

/// The largest wheel speed the world accepts (the paper's command range).
pub const MAX_WHEEL: f32 = 15.0;
/// Degrees of heading change per step per unit of wheel-speed difference.
const TURN_GAIN: f32 = 0.2;
/// Distance covered per step per unit of mean wheel speed.
const SPEED_GAIN: f32 = 0.01;
/// Apparent half-width of a light, in degrees, times its distance.
const LIGHT_SIZE: f32 = 150.0;
/// The closest the robot gets to a light (its half-width is then 50°, wider than the
/// camera's ±30°).
const MIN_DISTANCE: f32 = 3.0;
/// The farthest a light can get (the arena's walls).
const MAX_DISTANCE: f32 = 60.0;
/// Where the lights are at the start of a trial: (colour, bearing in degrees
/// counter-clockwise from the robot's start heading, distance). The robot starts
/// facing a neutral wall; the lights are behind it, as in the paper's arena.
const LIGHTS: [(LightColour, f32, f32); COLOURS] = [
    (LightColour::Red, 140.0, 30.0),
    (LightColour::Green, 180.0, 25.0),
    (LightColour::Blue, -140.0, 30.0),
];
/// Raw reward r_v of red, green and blue.
const VALUES: [f32; COLOURS] = [0.9, 0.5, 0.1];

/// Wraps an angle in degrees into [−180, 180) with one add at most (|a| < 540).
fn wrap(a: f32) -> f32 {
    if a >= 180.0 {
        a - 360.0
    } else if a < -180.0 {
        a + 360.0
    } else {
        a
    }
}

/// A wheel speed the world can use: finite, within ±[`MAX_WHEEL`].
fn sane(speed: f32) -> f32 {
    if speed.is_finite() {
        speed.clamp(-MAX_WHEEL, MAX_WHEEL)
    } else {
        0.0
    }
}

/// The toy world: a robot's heading, its distance to each of three lights, and the
/// wheel speeds in force.
#[derive(Clone, Debug, PartialEq)]
pub struct ScriptedWorld {
    /// Degrees counter-clockwise from the start heading, in [−180, 180).
    heading: f32,
    /// Distance to each light, in [`MIN_DISTANCE`, `MAX_DISTANCE`].
    distance: [f32; COLOURS],
    /// The command the next control period moves under.
    speeds: WheelSpeeds,
    /// Control periods driven since the world was made.
    periods: u32,
}

impl Default for ScriptedWorld {
    fn default() -> Self {
        Self::new()
    }
}

impl ScriptedWorld {
    /// A world with the robot at its start pose.
    pub const fn new() -> Self {
        ScriptedWorld {
            heading: 0.0,
            distance: [LIGHTS[0].2, LIGHTS[1].2, LIGHTS[2].2],
            speeds: WheelSpeeds::STOP,
            periods: 0,
        }
    }

    /// The robot's heading, degrees counter-clockwise from its start heading.
    pub fn heading(&self) -> f32 {
        self.heading
    }

    /// The robot's distance to the light of `colour`.
    pub fn distance(&self, colour: LightColour) -> f32 {
        self.distance[colour as usize]
    }

    /// Control periods driven so far (over all trials).
    pub fn periods(&self) -> u32 {
        self.periods
    }

    /// Advances one control period with both wheel speeds. Turning follows the
    /// speed difference; moving changes each light's distance by the forward motion
    /// times a triangle approximation of the cosine of its relative bearing.
    pub fn advance(&mut self, command: WheelSpeeds) {
        let (left, right) = (sane(command.left), sane(command.right));
        self.heading = wrap(self.heading + (right - left) * TURN_GAIN);
        let forward = (left + right) * 0.5 * SPEED_GAIN;
        for (distance, &(_, bearing, _)) in self.distance.iter_mut().zip(&LIGHTS) {
            let alignment = 1.0 - wrap(bearing - self.heading).abs() / 90.0;
            *distance = (*distance - forward * alignment).clamp(MIN_DISTANCE, MAX_DISTANCE);
        }
        self.periods = self.periods.wrapping_add(1);
    }

    /// The camera line: pixel i looks at −30° + i·60°/59 (pixel 0 on the right); it
    /// shows the nearest light whose apparent disc covers that angle.
    pub fn line(&self) -> CameraLine {
        let mut line = [Pixel::Background; CAMERA_PIXELS];
        for (i, pixel) in line.iter_mut().enumerate() {
            let angle = -30.0 + i as f32 * (60.0 / 59.0);
            let mut nearest = MAX_DISTANCE + 1.0;
            for (&distance, &(colour, bearing, _)) in self.distance.iter().zip(&LIGHTS) {
                let offset = (wrap(bearing - self.heading) - angle).abs();
                if offset * distance <= LIGHT_SIZE && distance < nearest {
                    nearest = distance;
                    *pixel = Pixel::Light(colour);
                }
            }
        }
        line
    }
}

impl Sensor for ScriptedWorld {
    type Observation = CameraLine;
    type Error = Infallible;
    fn sense(&mut self) -> Result<CameraLine, Infallible> {
        Ok(self.line())
    }
}

impl Actuator for ScriptedWorld {
    type Command = WheelSpeeds;
    type Error = Infallible;
    fn actuate(&mut self, speeds: WheelSpeeds) -> Result<(), Infallible> {
        self.speeds = speeds;
        Ok(())
    }
    fn stop(&mut self) -> Result<(), Infallible> {
        self.speeds = WheelSpeeds::STOP;
        Ok(())
    }
}

impl ControlClock for ScriptedWorld {
    type Error = Infallible;
    /// One period passes under the wheel speeds in force.
    fn wait_for_tick(&mut self) -> Result<(), Infallible> {
        self.advance(self.speeds);
        Ok(())
    }
}

impl Arena for ScriptedWorld {
    type Event = LightColour;
    type Value = f32;
    type Error = Infallible;
    /// Back to the start pose; the period count runs on.
    fn begin_trial(&mut self) -> Result<(), Infallible> {
        *self = ScriptedWorld {
            periods: self.periods,
            ..ScriptedWorld::new()
        };
        Ok(())
    }
    fn raw_value(&mut self, colour: LightColour) -> Result<f32, Infallible> {
        Ok(VALUES[colour as usize])
    }
}

/// The self-test's learner of the lifetime seeded by `seed`: `Config::PAPER`, μ drawn
/// from `DefaultRng::lifetime_start(seed)`.
pub fn init(seed: u64) -> Result<PaperLearner, Error> {
    PaperLearner::new(Config::PAPER, &mut DefaultRng::lifetime_start(seed))
}

/// [`init`] into caller-provided storage (a `static` on a microcontroller), so the
/// ~3.9 KiB learner is not returned through the stack once more.
pub fn init_in(
    slot: &mut MaybeUninit<PaperLearner>,
    seed: u64,
) -> Result<&mut PaperLearner, Error> {
    // Written and started in place: the learner never passes through the stack.
    let learner = slot.write(PaperLearner::blank());
    learner.restart(Config::PAPER, &mut DefaultRng::lifetime_start(seed))?;
    Ok(learner)
}

/// FNV-1a (64-bit) over the bits of every μ, then every σ, column-major.
pub fn digest(learner: &PaperLearner) -> u64 {
    let mut hash: u64 = 0xcbf2_9ce4_8422_2325;
    for value in learner.mu().iter().chain(learner.sigma().iter()) {
        for byte in value.to_bits().to_le_bytes() {
            hash = (hash ^ u64::from(byte)).wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    hash
}

/// What a self-test run did and where the learner ended.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Figures {
    /// Trials run.
    pub trials: u32,
    /// End-of-trial updates the learner made (it reports an expected reward).
    pub updates: u32,
    /// Trials that reached red, green and blue.
    pub reached: [u32; COLOURS],
    /// Trials that timed out.
    pub timeouts: u32,
    /// Control steps over all trials.
    pub steps: u32,
    /// Sum of the trials' rewards, in trial order.
    pub reward_sum: f32,
    /// Smallest and largest σ at the end.
    pub sigma_range: (f32, f32),
    /// Smallest and largest μ at the end (NaN-free only when every μ is finite).
    pub mu_range: (f32, f32),
    /// Whether every μ is finite.
    pub mu_finite: bool,
    /// [`digest`] of the learner at the end.
    pub digest: u64,
}

/// Why a self-test's figures are not what a working learner gives.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum CheckFailure {
    /// Some μ is NaN or infinite.
    MuNotFinite,
    /// Some σ left [σ_min, σ_max].
    SigmaOutOfBounds,
    /// Fewer or more updates than trials.
    UpdateCount,
    /// Every trial ended the same way (all reached a light, or all timed out), so the
    /// run did not exercise both kinds of update.
    NoVariety,
}

impl core::fmt::Display for CheckFailure {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            CheckFailure::MuNotFinite => "a mean is not finite",
            CheckFailure::SigmaOutOfBounds => "a standard deviation left its bounds",
            CheckFailure::UpdateCount => "updates != trials",
            CheckFailure::NoVariety => "every trial ended the same way",
        })
    }
}

impl core::error::Error for CheckFailure {}

impl Figures {
    /// The self-test's own checks: μ finite, σ within `config`'s bounds, one update
    /// per trial, and both reached and timed-out trials among them.
    pub fn check(&self, config: &Config) -> Result<(), CheckFailure> {
        let reached: u32 = self.reached.iter().sum();
        if !self.mu_finite {
            Err(CheckFailure::MuNotFinite)
        } else if !(config.sigma_min <= self.sigma_range.0
            && self.sigma_range.1 <= config.sigma_max)
        {
            Err(CheckFailure::SigmaOutOfBounds)
        } else if self.updates != self.trials {
            Err(CheckFailure::UpdateCount)
        } else if reached == 0 || self.timeouts == 0 {
            Err(CheckFailure::NoVariety)
        } else {
            Ok(())
        }
    }
}

/// The smallest and the largest of `values`. Out of line over a slice, so a firmware
/// keeps one small loop instead of an unrolled copy per matrix.
#[inline(never)]
fn range(values: &[f32]) -> (f32, f32) {
    let (mut lo, mut hi) = (f32::INFINITY, f32::NEG_INFINITY);
    for &v in values {
        // NaN compares false and is skipped, as `f32::min`/`max` skip it.
        if v < lo {
            lo = v;
        }
        if v > hi {
            hi = v;
        }
    }
    (lo, hi)
}

/// Runs `trials` trials of `learner` in `world` through [`run_trial`] with the
/// paper's task and [`TrialLimits::PAPER`], showing every step and update to `probe`;
/// trial t of the lifetime seeded by `seed` draws from `DefaultRng::for_trial(seed, t)`
/// (t counted by the learner, so a restored lifetime goes on with its own streams).
///
/// Started from [`init`] and [`ScriptedWorld::new`], the result is the same on every
/// target, bit for bit.
pub fn run<P: Probe>(
    learner: &mut PaperLearner,
    seed: u64,
    world: &mut ScriptedWorld,
    trials: u32,
    probe: &mut P,
) -> Result<Figures, RunError<ScriptedWorld>> {
    run_from(learner, &mut Streams::PerTrial(seed), world, trials, probe)
}

/// Where each trial of [`run_from`] draws its random numbers.
#[derive(Clone, Debug)]
pub enum Streams {
    /// Trial t from `DefaultRng::for_trial(seed, t)`, t counted by the learner: the
    /// self-test's ([`run`]).
    PerTrial(u64),
    /// One generator for every trial in turn, after the learner's initial μ: how the
    /// self-test drew before the per-trial streams. Its lifetime is the one the budgets
    /// measured until then, so figures on it compare with theirs.
    One(DefaultRng),
}

/// [`run`] with the trials' random numbers from `streams`.
#[inline(never)]
pub fn run_from<P: Probe>(
    learner: &mut PaperLearner,
    streams: &mut Streams,
    world: &mut ScriptedWorld,
    trials: u32,
    probe: &mut P,
) -> Result<Figures, RunError<ScriptedWorld>> {
    let mut figures = Figures {
        trials: 0,
        updates: 0,
        reached: [0; COLOURS],
        timeouts: 0,
        steps: 0,
        reward_sum: 0.0,
        sigma_range: (0.0, 0.0),
        mu_range: (0.0, 0.0),
        mu_finite: false,
        digest: 0,
    };
    let mut task = PaperTask::PAPER;
    for _ in 0..trials {
        let mut per_trial;
        let rng = match streams {
            Streams::PerTrial(seed) => {
                per_trial = DefaultRng::for_trial(*seed, learner.trials());
                &mut per_trial
            }
            Streams::One(rng) => rng,
        };
        let mut probed = Probed::new(&mut *learner, &mut *probe);
        let outcome: TrialOutcome<LightColour, f32> =
            run_trial(&mut task, &TrialLimits::PAPER, &mut probed, world, rng)?;
        figures.trials += 1;
        figures.updates += u32::from(outcome.expected_reward.is_some());
        match outcome.reached {
            Some((colour, _)) => figures.reached[colour as usize] += 1,
            None => figures.timeouts += 1,
        }
        figures.steps = figures.steps.saturating_add(outcome.steps);
        figures.reward_sum += outcome.reward;
    }
    figures.sigma_range = range(learner.sigma().as_slice());
    figures.mu_range = range(learner.mu().as_slice());
    figures.mu_finite = learner.mu().iter().all(|m| m.is_finite());
    figures.digest = digest(learner);
    Ok(figures)
}
