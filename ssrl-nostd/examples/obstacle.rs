//! Real-valued inputs on the same control loop: a differential-drive robot with 8
//! proximity sensors learns to drive on in a walled square without touching a wall.
//!
//! `cargo run -p ssrl-nostd --example obstacle`
//!
//! - the **task** ([`Task`]): 8 proximities in [0, 1] + bias → [`RealInputs<9>`] (a
//!   NaN reading is refused there, never learned from); touching a wall ends the trial;
//!   activations → wheel speeds. The reward is the task's own, from the speeds it
//!   commanded: the distance driven forward, as a share of full speed all trial long,
//!   −0.25 on a collision (which already forfeits the rest of the trial). On seeds
//!   1–48, −0.5 left 2 learners turning on the spot or in tight circles (slow, but
//!   safe), and no penalty left 1 driving straight into a wall in every trial.
//! - the **robot**: a simulated 100 cm square, an e-puck's body and sensor angles.
//! - the **controller**: `Learner<9, 2, 50>`. The reward is earned over the whole
//!   trial, so the traces must remember most of it: d = 0.99, ~100 steps (the paper's
//!   0.5 credits only the last few before the end). Such a trace sums ~100 steps of
//!   deviations, ~7σ, so η_μ = 0.07 (not 0.5) keeps one trial's change of a μ near
//!   0.1. Eq. 7's e_σ averages −0.2σ a step: at η_σ = η_μ the bias's σ fell to the
//!   paper's σ_min = 0.05 within 200 trials and learning stalled (measured), hence
//!   η_σ = 0.005 and σ_min = 0.2. A window of 50 trials keeps r̄ up with the reward.

use core::convert::Infallible;
use core::f32::consts::TAU;

use ssrl_nostd::drive::WheelSpeeds;
use ssrl_nostd::hal::{Actuator, Arena, ControlClock, Sensor};
use ssrl_nostd::rand_core::SeedableRng;
use ssrl_nostd::{Config, DefaultRng, Learner, RealInputs, Task, TrialEnd, TrialLimits, run_trial};

/// The square's side, an e-puck's body radius and wheel base (cm), its top wheel
/// speed (cm/s), and one control period (s).
const SIDE: f32 = 100.0;
const RADIUS: f32 = 3.7;
const WHEEL_BASE: f32 = 5.1;
const TOP_SPEED: f32 = 12.8;
const PERIOD: f32 = 0.1;
/// The sensors' directions from forward, degrees (the e-puck's ring), and how far
/// beyond the body they see, cm.
const SENSORS: [f32; 8] = [18.0, 45.0, 90.0, 142.0, -142.0, -90.0, -45.0, -18.0];
const RANGE: f32 = 10.0;
/// The reward's penalty for touching a wall.
const PENALTY: f32 = 0.25;
/// The learner's parameters, chosen above.
const CONFIG: Config = Config {
    eta_mu: 0.07,
    eta_sigma: 0.005,
    discount_mu: 0.99,
    discount_sigma: 0.99,
    sigma_min: 0.2,
    ..Config::PAPER
};
/// A lifetime: trials of 30 s.
const TRIALS: usize = 3000;
const STEPS: u32 = 300;

/// A reading: each sensor's proximity (1 touching, 0 out of range) and the bumper.
struct Proximity {
    sensors: [f32; 8],
    bumped: bool,
}

/// The task; its per-trial state is the distance driven so far, cm.
#[derive(Default)]
struct AvoidWalls {
    driven: f32,
}

impl Task<9, 2> for AvoidWalls {
    type Observation = Proximity;
    type Inputs = RealInputs<9>;
    type Event = (); // a wall touched
    type Value = (); // the task knows the reward: the arena has nothing to add
    type Command = WheelSpeeds;

    fn begin_trial(&mut self) {
        self.driven = 0.0;
    }
    fn encode(&mut self, reading: &Proximity) -> Result<RealInputs<9>, ssrl_nostd::Error> {
        let mut x = [1.0; 9]; // x[8] is the bias
        x[..8].copy_from_slice(&reading.sensors);
        RealInputs::new(x)
    }
    fn terminal(&mut self, reading: &Proximity, _: &RealInputs<9>) -> Option<()> {
        reading.bumped.then_some(())
    }
    /// Also the odometry: the distance this command drives forward.
    fn command(&mut self, activations: &[f32; 2]) -> WheelSpeeds {
        let speeds = WheelSpeeds::from_activations(*activations, TOP_SPEED);
        self.driven += 0.5 * (speeds.left + speeds.right) * PERIOD;
        speeds
    }
    fn reward(&mut self, end: &TrialEnd<(), ()>) -> f32 {
        let best = TOP_SPEED * PERIOD * end.max_steps as f32;
        self.driven / best - if end.reached.is_some() { PENALTY } else { 0.0 }
    }
}

/// A simulated square: the robot's pose (cm, rad), its speeds, the trials begun.
#[derive(Default)]
struct Square {
    x: f32,
    y: f32,
    heading: f32,
    speeds: WheelSpeeds,
    trials: u32,
}

impl Sensor for Square {
    type Observation = Proximity;
    type Error = Infallible;
    /// Each sensor is a ray from the centre to the nearest wall.
    fn sense(&mut self) -> Result<Proximity, Infallible> {
        let sensors = SENSORS.map(|degrees| {
            let (sin, cos) = (self.heading + degrees.to_radians()).sin_cos();
            // Along the ray to the wall it faces; ∞ for a ray parallel to it (d = ±0).
            let to_wall = |p: f32, d: f32| (if d > 0.0 { SIDE - p } else { -p } / d).abs();
            let gap = to_wall(self.x, cos).min(to_wall(self.y, sin)) - RADIUS;
            (1.0 - gap / RANGE).clamp(0.0, 1.0)
        });
        let bumped = self.x.min(self.y) <= RADIUS || self.x.max(self.y) >= SIDE - RADIUS;
        Ok(Proximity { sensors, bumped })
    }
}

impl Actuator for Square {
    type Command = WheelSpeeds;
    type Error = Infallible;
    fn actuate(&mut self, speeds: WheelSpeeds) -> Result<(), Infallible> {
        self.speeds = speeds;
        Ok(())
    }
    fn stop(&mut self) -> Result<(), Infallible> {
        self.actuate(WheelSpeeds::STOP)
    }
}

impl ControlClock for Square {
    type Error = Infallible;
    /// A period passes: differential-drive kinematics, stopped by the walls.
    fn wait_for_tick(&mut self) -> Result<(), Infallible> {
        let WheelSpeeds { left, right } = self.speeds;
        self.heading += (right - left) / WHEEL_BASE * PERIOD;
        let (step, (sin, cos)) = (0.5 * (left + right) * PERIOD, self.heading.sin_cos());
        let free = |v: f32| v.clamp(RADIUS, SIDE - RADIUS); // touching, at worst
        (self.x, self.y) = (free(self.x + step * cos), free(self.y + step * sin));
        Ok(())
    }
}

impl Arena for Square {
    type Event = ();
    type Value = ();
    type Error = Infallible;
    /// A start pose 15 cm or more from the walls (out of the sensors' reach), any
    /// heading: trial k's is the k-th point of the R3 quasi-random sequence.
    fn begin_trial(&mut self) -> Result<(), Infallible> {
        self.trials += 1;
        let r3 = |a: f32| (self.trials as f32 * a).fract();
        (self.x, self.y) = (15.0 + 70.0 * r3(0.819_172_5), 15.0 + 70.0 * r3(0.671_043_6));
        self.heading = TAU * r3(0.549_700_5);
        Ok(())
    }
    fn raw_value(&mut self, _: ()) -> Result<(), Infallible> {
        Ok(())
    }
}

/// What every seed must gain, last 100 trials over its first 100: measured, 0.33 to
/// 0.74 on seeds 1–8 (0.33 to 0.80 on 1–48; 0.15 to 0.80 with other start poses).
const MARGIN: f32 = 0.1;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let limits = TrialLimits::new(STEPS)?;
    let mean = |r: &[f32]| r.iter().sum::<f32>() / r.len() as f32;
    for seed in 1..=8 {
        let mut rng = DefaultRng::seed_from_u64(seed);
        let mut learner = Learner::<9, 2, 50>::new(CONFIG, &mut rng)?;
        let (mut task, mut square) = (AvoidWalls::default(), Square::default());
        let (mut rewards, mut collisions) = (Vec::new(), Vec::new()); // collisions in %
        for _ in 0..TRIALS {
            let outcome = run_trial(&mut task, &limits, &mut learner, &mut square, &mut rng)?;
            rewards.push(outcome.reward);
            collisions.push(outcome.reached.map_or(0.0, |_| 100.0));
        }
        let (first, last) = (..100, TRIALS - 100..);
        let (start, end) = (mean(&rewards[first]), mean(&rewards[last.clone()]));
        let (hit, hit_late) = (mean(&collisions[first]), mean(&collisions[last]));
        println!(
            "seed {seed}: mean reward, first 100 trials {start:.3}, last 100 {end:.3} \
             (collisions {hit} % → {hit_late} %)"
        );
        let gain = end - start;
        assert!(gain > MARGIN, "seed {seed} did not learn: gained {gain:.3}");
    }
    Ok(())
}
