//! The ideal non-learner of the paper's Fig. 4 caption, computed in the same arena.
//!
//! The paper (§III-A): "the best an agent with no learning capability could do would
//! be to visit the same light over and over again or to approximate this by selecting
//! a random light each time." We take the second form, which treats both halves of a
//! lifetime alike: on every trial the ideal non-learner picks one of the lights
//! uniformly at random and goes there the shortest way, so its expected reward per
//! trial in a half is the mean over the light positions of (t_m − t_p)/t_m · r_v,
//! with r_v the value of the light at that position in that half. (Always visiting
//! one fixed light gives the same lifetime mean, but would set a bar of 0.9 in one
//! half and 0.1 in the other when that light is the high or the low one.)
//!
//! "The shortest way" is simulated, not assumed: with the noiseless body, the agent
//! spins in place at top speed until it faces the light's centre (the last spin step
//! turns exactly the remaining angle), then drives straight at top speed; t_p is the
//! step at which the camera first shows the light in all six regions, exactly as the
//! control loop would count it. Turning in place and then going straight is the
//! shortest path in distance for a differential-drive robot.

use serde::Serialize;
use ssrl_nostd::drive::WheelSpeeds;
use ssrl_nostd::paper::vision::{self, LightColour};
use ssrl_nostd::paper::{self, PaperTask};
use ssrl_nostd::{DefaultRng, TrialLimits};

use rand_core::SeedableRng;

use ssrl_arena::geometry::{Pose, wrap_angle};
use ssrl_arena::lifetime::LightLayout;
use ssrl_arena::world::{SimWorld, WorldConfig};

/// The ideal non-learner's steps to each light position, `None` when it cannot
/// reach one within t_m.
pub fn shortest_steps(world: &WorldConfig, limits: &TrialLimits) -> Vec<Option<u32>> {
    (0..world.arena.light_count())
        .map(|position| steps_to(world, limits, position))
        .collect()
}

fn steps_to(config: &WorldConfig, limits: &TrialLimits, position: usize) -> Option<u32> {
    let noiseless = WorldConfig {
        body: config.body.noiseless(),
        ..*config
    };
    let n = config.arena.light_count();
    let layout = LightLayout::new(
        &LightColour::ALL[..n],
        [Some(0.0); vision::COLOURS],
        u32::MAX,
    )
    .expect("one colour per light, all valued");
    let mut world = SimWorld::new(noiseless, layout, DefaultRng::seed_from_u64(0));
    let body = noiseless.body;
    let target = noiseless.arena.light_centre(position);
    for steps in 0..=limits.max_steps() {
        if vision::reached_light(vision::encode(&world.render())).is_some() {
            return Some(steps);
        }
        let Pose { position, heading } = world.pose();
        let bearing = libm::atan2f(target.y - position.y, target.x - position.x);
        let error = wrap_angle(bearing - heading);
        // Spinning in place at wheel speed v turns 2v/b rad/s.
        let full_spin = 2.0 * body.max_wheel_speed / body.wheel_distance * body.time_step;
        let command = if error.abs() > 1e-6 {
            let spin = if error.abs() >= full_spin {
                body.max_wheel_speed
            } else {
                error.abs() / full_spin * body.max_wheel_speed
            };
            let spin = spin.copysign(error);
            WheelSpeeds {
                left: -spin,
                right: spin,
            }
        } else {
            WheelSpeeds {
                left: body.max_wheel_speed,
                right: body.max_wheel_speed,
            }
        };
        world.advance(command);
    }
    None
}

/// The ideal non-learner's expected reward per trial in each half of one lifetime.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct IdealHalves {
    /// Trials before the swap.
    pub first: f64,
    /// Trials from the swap on.
    pub second: f64,
    /// Over the whole lifetime (trial-weighted).
    pub overall: f64,
}

/// The ideal non-learner's expected rewards for `layout` over `trials` trials.
pub fn ideal_halves(
    steps: &[Option<u32>],
    layout: &LightLayout,
    limits: &TrialLimits,
    task: &PaperTask,
    trials: u32,
) -> IdealHalves {
    let half = |trial: u32| {
        let total: f64 = steps
            .iter()
            .enumerate()
            .map(|(p, s)| match s {
                Some(s) => f64::from(paper::reward_for(
                    *s,
                    limits.max_steps(),
                    layout.value_at_position(p, trial),
                )),
                None => f64::from(task.timeout_penalty()),
            })
            .sum();
        total / steps.len().max(1) as f64
    };
    let first = half(0);
    // A lifetime whose values never swap has one half: the first, all along.
    let second = if layout.swap_trial < trials {
        half(layout.swap_trial)
    } else {
        first
    };
    let n_first = f64::from(layout.swap_trial.min(trials));
    let n_second = f64::from(trials) - n_first;
    IdealHalves {
        first,
        second,
        overall: (first * n_first + second * n_second) / f64::from(trials),
    }
}

/// The paper's classes of learners (Fig. 4 caption).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum LearnerClass {
    /// Beats the ideal non-learner in both halves.
    Good,
    /// Beats it in exactly one half.
    Moderate,
    /// Beats it in neither half.
    Poor,
}

impl LearnerClass {
    /// The paper: "Good means outperforming this agent in both halves of its
    /// lifetime, moderate means exactly one half and overall, and poor means not
    /// outperforming in either." A lifetime that beats the ideal in exactly one half
    /// is moderate whether or not it also beats it overall (the caption's "and
    /// overall" leaves that case open; we report the overall comparison beside it).
    pub fn classify(first_half: f64, second_half: f64, ideal: &IdealHalves) -> LearnerClass {
        match (first_half > ideal.first, second_half > ideal.second) {
            (true, true) => LearnerClass::Good,
            (false, false) => LearnerClass::Poor,
            _ => LearnerClass::Moderate,
        }
    }
}
