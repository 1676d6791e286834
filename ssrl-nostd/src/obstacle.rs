//! The e-puck's obstacle avoidance, the second task: eight infrared proximity readings
//! in (real-valued), two wheel speeds out, and a reward the robot computes itself — no
//! operator, no word from the arena.
//!
//! Per step the task scores the classic obstacle-avoidance fitness of Floreano &
//! Mondada (1994),
//!
//! ```text
//! Φ = V · (1 − √Δv) · (1 − i)
//! ```
//!
//! with, each in [0, 1]:
//! - V = (|a_l| + |a_r|) / 2, the mean wheel speed, from the activations a ∈ [−1, 1]
//!   (full activation is full speed). *Choice*: the speeds' magnitudes, as Floreano &
//!   Mondada's robots had them ("a measure of the average rotation speed"); a signed
//!   mean would reward standing still with 0.5 once mapped to [0, 1]. Driving backwards
//!   scores as forwards does: the e-puck has two rear sensors of eight, so the task
//!   still favours the front.
//! - Δv = |a_l − a_r| / 2, the wheels' difference (1 when they turn opposite at full
//!   speed): √Δv punishes turning on the spot.
//! - i = the largest proximity reading, normalised (0 nothing in range, 1 touching).
//!
//! A trial lasts up to t_m steps from a free pose; touching an obstacle ends it
//! ([`Collision`]), so a collision costs the rest of the trial. Its reward is the mean
//! fitness over the whole budget, r(τ) = ΣΦ / t_m ∈ [0, 1]: a trial cut short by a
//! collision at step t scores at most t / t_m.
//!
//! The Φ of a step uses that step's reading (before the move) and its command, so the
//! task keeps i from [`encode`](Task::encode) until [`command`](Task::command) adds the
//! step's Φ; [`begin_trial`](Task::begin_trial) clears the sum.
//!
//! ```
//! use ssrl_nostd::obstacle::{ObstacleTask, Proximity};
//! use ssrl_nostd::{Task, TrialEnd};
//!
//! let mut task = ObstacleTask::EPUCK;
//! task.begin_trial();
//! let free = Proximity { readings: [0.0; 8], contact: false };
//! let inputs = task.encode(&free)?;
//! assert_eq!(inputs.get()[8], 1.0); // the bias
//! task.command(&[1.0, 1.0]); // straight ahead at full speed, nothing near: Φ = 1
//! let end = TrialEnd::<_, ()> { reached: None, steps: 1, max_steps: 4 };
//! assert_eq!(task.reward(&end), 0.25); // ΣΦ / t_m
//!
//! let touching = Proximity { readings: [0.0, 1.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0], contact: false };
//! assert!(task.encode(&touching).is_err()); // a reading beyond 1: refused, not learned from
//! # Ok::<(), ssrl_nostd::Error>(())
//! ```

use crate::control::{Task, TrialEnd};
use crate::controller::check_reward;
use crate::drive::WheelSpeeds;
use crate::error::{ConfigField, Error};
use crate::inputs::RealInputs;
use crate::network::StepObserver;
use crate::{Controller, Inputs, Learner, RandomControl, TrialReport};

/// The e-puck's infrared proximity sensors.
pub const PROXIMITY_SENSORS: usize = 8;
/// Index of the bias input, after the eight readings.
pub const BIAS_INPUT: usize = PROXIMITY_SENSORS;
/// Inputs of the task's network: the eight readings and the bias.
pub const OBSTACLE_INPUTS: usize = PROXIMITY_SENSORS + 1;
/// Outputs: the left and the right wheel.
pub const OBSTACLE_OUTPUTS: usize = 2;

/// A learner for the task with a reward window of `W` trials.
pub type ObstacleLearner<const W: usize> = Learner<OBSTACLE_INPUTS, OBSTACLE_OUTPUTS, W>;
/// The random control, sized for the task.
pub type ObstacleRandomControl = RandomControl<OBSTACLE_INPUTS, OBSTACLE_OUTPUTS>;

/// One step's reading: the eight proximity sensors normalised to [0, 1] (0: nothing in
/// range, 1: touching; the e-puck's order, IR0 front right … IR7 front left) and
/// whether the body touches an obstacle (the simulator's collision; on a robot, what
/// its driver decides is contact).
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Proximity {
    /// The readings, each in [0, 1].
    pub readings: [f32; PROXIMITY_SENSORS],
    /// Whether the body touches an obstacle: it ends the trial.
    pub contact: bool,
}

impl Proximity {
    /// The largest reading, the i of Φ (the nearest obstacle), if every reading is
    /// one the task takes; else `InputOutOfRange` naming the first outside [0, 1]
    /// (NaN included). The one check of a reading: the task's, the link's and the
    /// host's referee's.
    ///
    /// ```
    /// use ssrl_nostd::obstacle::Proximity;
    /// let mut p = Proximity { readings: [0.0, 0.5, 0.25, 0.0, 0.0, 0.0, 0.0, 0.0], contact: false };
    /// assert_eq!(p.nearest(), Ok(0.5));
    /// p.readings[3] = f32::NAN;
    /// assert_eq!(p.nearest(), Err(ssrl_nostd::Error::InputOutOfRange { index: 3 }));
    /// ```
    pub fn nearest(&self) -> Result<f32, Error> {
        if let Some(index) = self.readings.iter().position(|r| !(0.0..=1.0).contains(r)) {
            return Err(Error::InputOutOfRange { index });
        }
        Ok(self.readings.iter().copied().fold(0.0, f32::max))
    }
}

/// What ends a trial early: the body touched an obstacle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Collision;

/// The obstacle-avoidance task (module docs): readings as real-valued inputs, the
/// activations as wheel speeds (±1 ↦ ±[`wheel_scale`](Self::wheel_scale) cm/s), and
/// the fitness of Floreano & Mondada as the trial's reward.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct ObstacleTask {
    wheel_scale: f32,
    /// ΣΦ of the trial so far.
    fitness: f32,
    /// i, the largest reading of the step in progress.
    nearest: f32,
}

impl ObstacleTask {
    /// Full activation is the e-puck's top speed, 12.8 cm/s (Enki's e-puck model).
    pub const EPUCK: ObstacleTask = ObstacleTask {
        wheel_scale: 12.8,
        fitness: 0.0,
        nearest: 0.0,
    };

    /// The task with full activation mapped to `wheel_scale` cm/s (finite, > 0).
    pub fn new(wheel_scale: f32) -> Result<ObstacleTask, Error> {
        if !(wheel_scale.is_finite() && wheel_scale > 0.0) {
            return Err(Error::InvalidConfig(ConfigField::WheelScale));
        }
        Ok(ObstacleTask {
            wheel_scale,
            ..ObstacleTask::EPUCK
        })
    }

    /// The wheel speed of a full activation, cm/s.
    pub const fn wheel_scale(&self) -> f32 {
        self.wheel_scale
    }

    /// ΣΦ of the trial so far.
    pub const fn fitness_so_far(&self) -> f32 {
        self.fitness
    }
}

impl Default for ObstacleTask {
    fn default() -> Self {
        ObstacleTask::EPUCK
    }
}

/// Φ = V · (1 − √Δv) · (1 − i) for activations `left`, `right` ∈ [−1, 1] and the largest
/// reading `nearest` ∈ [0, 1] (module docs); in [0, 1].
///
/// ```
/// use ssrl_nostd::obstacle::fitness;
/// assert_eq!(fitness(1.0, 1.0, 0.0), 1.0); // straight, full speed, nothing near
/// assert_eq!(fitness(1.0, -1.0, 0.0), 0.0); // spinning on the spot
/// assert_eq!(fitness(0.0, 0.0, 0.0), 0.0); // standing still
/// assert_eq!(fitness(0.5, 0.5, 0.5), 0.25);
/// ```
/// A non-finite activation counts as 0, as [`WheelSpeeds::from_activations`] drives it.
pub fn fitness(left: f32, right: f32, nearest: f32) -> f32 {
    let activation = |a: f32| {
        if a.is_finite() {
            a.clamp(-1.0, 1.0)
        } else {
            0.0
        }
    };
    let (left, right) = (activation(left), activation(right));
    let speed = (left.abs() + right.abs()) / 2.0;
    let difference = (left - right).abs() / 2.0;
    speed * (1.0 - libm::sqrtf(difference)) * (1.0 - nearest.clamp(0.0, 1.0))
}

/// A trial's reward from its summed fitness ΣΦ: ΣΦ / t_m in [0, 1] (a collision's
/// trial is scored over t_m too, so it loses the steps it did not drive). The task's
/// and the host's referee's.
///
/// ```
/// use ssrl_nostd::TrialEnd;
/// use ssrl_nostd::obstacle::{Collision, trial_reward};
/// let end = TrialEnd::<Collision, ()> { reached: Some((Collision, ())), steps: 50, max_steps: 200 };
/// assert_eq!(trial_reward(50.0, &end), 0.25);
/// ```
pub fn trial_reward(fitness: f32, end: &TrialEnd<Collision, ()>) -> f32 {
    (fitness / end.max_steps.max(1) as f32).clamp(0.0, 1.0)
}

impl Task<OBSTACLE_INPUTS, OBSTACLE_OUTPUTS> for ObstacleTask {
    type Observation = Proximity;
    type Inputs = RealInputs<OBSTACLE_INPUTS>;
    type Event = Collision;
    type Value = ();
    type Command = WheelSpeeds;

    fn begin_trial(&mut self) {
        self.fitness = 0.0;
        self.nearest = 0.0;
    }

    /// The eight readings and the bias; a reading outside [0, 1] (NaN, ±∞, negative,
    /// beyond 1) is refused with [`Error::InputOutOfRange`] naming it, and the task's
    /// state is left as it was.
    fn encode(&mut self, observation: &Proximity) -> Result<RealInputs<OBSTACLE_INPUTS>, Error> {
        let nearest = observation.nearest()?;
        let mut x = [1.0; OBSTACLE_INPUTS];
        x[..PROXIMITY_SENSORS].copy_from_slice(&observation.readings);
        let inputs = RealInputs::new(x)?;
        self.nearest = nearest;
        Ok(inputs)
    }

    fn terminal(
        &mut self,
        observation: &Proximity,
        _inputs: &RealInputs<OBSTACLE_INPUTS>,
    ) -> Option<Collision> {
        observation.contact.then_some(Collision)
    }

    /// The wheel speeds; adds this step's Φ (with the reading [`encode`](Task::encode)
    /// kept) to the trial's sum.
    fn command(&mut self, &[left, right]: &[f32; OBSTACLE_OUTPUTS]) -> WheelSpeeds {
        self.fitness += fitness(left, right, self.nearest);
        WheelSpeeds::from_activations([left, right], self.wheel_scale)
    }

    /// ΣΦ / t_m, whether the trial ran to t_m or ended on a collision.
    fn reward(&mut self, end: &TrialEnd<Collision, ()>) -> f32 {
        trial_reward(self.fitness, end)
    }
}

/// A hand-designed Braitenberg avoider: fixed weights from the eight readings to the
/// two wheels, the reference an e-puck user knows (the e-puck's classic obstacle
/// avoidance demo has this shape). No learning; a baseline for the learner.
///
/// Each wheel's activation is `1 + Σ wᵢ·xᵢ`, clamped to [−1, 1]: a reading on the
/// robot's right (IR0–IR2) slows the left wheel and speeds the right one, so the
/// robot turns left, away from it, and the mirror for the left (IR5–IR7); the rear
/// sensors (IR3, IR4) do nothing. Weights ±[`BRAITENBERG_GAIN`] for the front pairs,
/// half that for the sides.
///
/// ```
/// use ssrl_nostd::obstacle::{Braitenberg, OBSTACLE_INPUTS};
/// use ssrl_nostd::{Controller, DefaultRng, RealInputs};
/// use rand_core::SeedableRng;
///
/// let mut rng = DefaultRng::seed_from_u64(1);
/// let mut avoider = Braitenberg;
/// let mut x = [0.0; OBSTACLE_INPUTS];
/// x[OBSTACLE_INPUTS - 1] = 1.0; // the bias
/// let free = avoider.step(&RealInputs::new(x)?, &mut rng, &mut ());
/// assert_eq!(free, [1.0, 1.0]); // nothing near: full speed ahead
/// x[0] = 0.5; // something ahead on the right
/// let [left, right] = avoider.step(&RealInputs::new(x)?, &mut rng, &mut ());
/// assert!(left < right); // turns left, away from it
/// # Ok::<(), ssrl_nostd::Error>(())
/// ```
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Braitenberg;

/// The weight of the front sensors' readings in [`Braitenberg`]'s wheel sums. The
/// e-puck's IR readings stay small until an obstacle is a few centimetres away, so
/// the gain is large: chosen in `ssrl-arena`'s obstacle world (74 cm, four cylinders
/// and a box, trials of up to 1000 steps) on seeds 101–103, 100 trials each, for
/// the highest mean fitness: 0.567–0.569 (5 collisions in 100), against 0.37–0.39 at
/// 2, 0.55–0.58 at 4, 0.56–0.57 at 8 and 0.53 at 32 (which never collides but
/// turns away from everything). The tests use other seeds.
pub const BRAITENBERG_GAIN: f32 = 16.0;

/// [`Braitenberg`]'s weights on IR0 … IR7 for the left wheel; the right wheel's are
/// their negatives.
const LEFT_WEIGHTS: [f32; PROXIMITY_SENSORS] = [
    -BRAITENBERG_GAIN,
    -BRAITENBERG_GAIN,
    -0.5 * BRAITENBERG_GAIN,
    0.0,
    0.0,
    0.5 * BRAITENBERG_GAIN,
    BRAITENBERG_GAIN,
    BRAITENBERG_GAIN,
];

impl Controller<OBSTACLE_INPUTS, OBSTACLE_OUTPUTS> for Braitenberg {
    fn begin_trial<R: rand_core::Rng + ?Sized>(&mut self, _rng: &mut R) {}

    fn step<
        X: Inputs<OBSTACLE_INPUTS> + ?Sized,
        R: rand_core::Rng + ?Sized,
        Obs: StepObserver<OBSTACLE_INPUTS, OBSTACLE_OUTPUTS>,
    >(
        &mut self,
        inputs: &X,
        _rng: &mut R,
        _observer: &mut Obs,
    ) -> [f32; OBSTACLE_OUTPUTS] {
        let x = inputs.values();
        let (mut left, mut right) = (1.0f32, 1.0f32);
        for (w, &reading) in LEFT_WEIGHTS.iter().zip(&x[..PROXIMITY_SENSORS]) {
            left += w * reading;
            right -= w * reading;
        }
        // `RealInputs` holds no NaN; another `Inputs` might: a NaN sum stops the wheel.
        let activation = |a: f32| if a.is_nan() { 0.0 } else { a.clamp(-1.0, 1.0) };
        [activation(left), activation(right)]
    }

    fn end_trial(&mut self, reward: f32) -> Result<TrialReport, Error> {
        check_reward(reward)?;
        Ok(TrialReport {
            expected_reward: None,
        })
    }
}
