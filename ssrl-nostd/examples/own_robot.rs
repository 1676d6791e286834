//! Your own robot and task on the same control loop: a robot in a corridor with a
//! range finder instead of a camera, and the SSRL learner learning to drive to the
//! corridor's end.
//!
//! `cargo run -p ssrl-nostd --example own_robot`
//!
//! Three pieces, each the robot's or the task's, none of them the loop's:
//! - the **task** ([`Task`]): a range reading → 3 distance bits + bias; the trial ends
//!   when the end wall is within reach; activations → wheel speeds in cm/s; the reward
//!   is the share of the trial's time left when the end was reached, −0.25 if never;
//! - the **robot** (`Sensor`, `Actuator`, `ControlClock`, `Arena`): here a simulated
//!   corridor; on a real robot, a distance-sensor driver, a motor driver, a timer and
//!   an operator link;
//! - the **controller**: `Learner<4, 2, 200>`, sized for this task.

use core::convert::Infallible;

use ssrl_nostd::drive::WheelSpeeds;
use ssrl_nostd::hal::{Actuator, Arena, ControlClock, Sensor};
use ssrl_nostd::rand_core::SeedableRng;
use ssrl_nostd::{Config, DefaultRng, Learner, Task, TrialEnd, TrialLimits, run_trial};

/// The corridor's length and the distance at which its end counts as reached, cm.
const LENGTH: f32 = 100.0;
const REACH: f32 = 5.0;
/// One control period, s.
const PERIOD: f32 = 0.1;

/// The task: 3 distance bits (far, middle, near) + bias in; 2 wheels out.
struct DriveToTheEnd;

impl Task<4, 2> for DriveToTheEnd {
    type Observation = f32; // cm to the end wall
    type Inputs = [bool; 4];
    type Event = (); // the end wall reached
    type Value = (); // the arena has nothing to add: the task knows the reward
    type Command = WheelSpeeds;

    fn encode(&mut self, distance: &f32) -> Result<[bool; 4], ssrl_nostd::Error> {
        Ok([
            *distance > 60.0,
            (20.0..=60.0).contains(distance),
            *distance < 20.0,
            true, // the bias
        ])
    }
    fn terminal(&mut self, distance: &f32, _inputs: &[bool; 4]) -> Option<()> {
        (*distance <= REACH).then_some(())
    }
    fn command(&mut self, activations: &[f32; 2]) -> WheelSpeeds {
        WheelSpeeds::from_activations(*activations, 20.0) // ±20 cm/s at full activation
    }
    fn reward(&mut self, end: &TrialEnd<(), ()>) -> f32 {
        match end.reached {
            Some(_) => (end.max_steps - end.steps) as f32 / end.max_steps as f32,
            None => -0.25,
        }
    }
}

/// A simulated corridor: position along it and the speeds in force.
struct Corridor {
    position: f32,
    speeds: WheelSpeeds,
}

impl Sensor for Corridor {
    type Observation = f32;
    type Error = Infallible;
    fn sense(&mut self) -> Result<f32, Infallible> {
        Ok(LENGTH - self.position)
    }
}

impl Actuator for Corridor {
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

impl ControlClock for Corridor {
    type Error = Infallible;
    /// A period passes: the robot moves at its mean wheel speed, stopped by the walls.
    fn wait_for_tick(&mut self) -> Result<(), Infallible> {
        let forward = 0.5 * (self.speeds.left + self.speeds.right);
        self.position = (self.position + forward * PERIOD).clamp(0.0, LENGTH);
        Ok(())
    }
}

impl Arena for Corridor {
    type Event = ();
    type Value = ();
    type Error = Infallible;
    fn begin_trial(&mut self) -> Result<(), Infallible> {
        self.position = 0.0;
        Ok(())
    }
    fn raw_value(&mut self, _: ()) -> Result<(), Infallible> {
        Ok(())
    }
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut rng = DefaultRng::seed_from_u64(7);
    let mut learner = Learner::<4, 2, 200>::new(Config::PAPER, &mut rng)?;
    let mut corridor = Corridor {
        position: 0.0,
        speeds: WheelSpeeds::STOP,
    };
    let limits = TrialLimits::new(200)?;
    let mut rewards = Vec::new();
    for _ in 0..1000 {
        let outcome = run_trial(
            &mut DriveToTheEnd,
            &limits,
            &mut learner,
            &mut corridor,
            &mut rng,
        )?;
        rewards.push(outcome.reward);
    }
    let mean = |r: &[f32]| r.iter().sum::<f32>() / r.len() as f32;
    println!(
        "mean reward: first 50 trials {:.3}, last 50 trials {:.3} (at full speed all the way: 0.76)",
        mean(&rewards[..50]),
        mean(&rewards[950..])
    );
    let bias = learner.mu().columns().map(|c| c[3]);
    println!("bias synapse means after 1000 trials (left, right wheel): {bias:?}");
    Ok(())
}
