//! Your own arena experiment: two lights on the east wall, worth 1.0 and 0.2, that
//! swap after 150 trials, the SSRL learner against the random control.
//!
//! `cargo run --release -p ssrl-lab --example own_arena`
//!
//! The world, the conditions and the statistics are the library's; what differs from
//! the paper's experiment is a few fields of [`WorldConfig`].

use ssrl_arena::geometry::{PerLight, Wall};
use ssrl_arena::lifetime::{Rewards, Swap};
use ssrl_lab::conditions;
use ssrl_lab::experiment::{ExperimentSpec, run_conditions};
use ssrl_lab::summary::summarise;

fn main() -> Result<(), ssrl_lab::SimError> {
    let mut spec = ExperimentSpec {
        lifetimes: 6,
        trials: 300,
        ..ExperimentSpec::paper(11)
    };
    let world = &mut spec.world;
    world.arena.light_wall = Wall::East;
    world.arena.lights = PerLight::new(&[0.3, 0.7])?; // fractions of the wall, left to right
    world.arena.light_width = 8.0;
    world.rewards = Rewards {
        values: PerLight::new(&[1.0, 0.2])?,
        swap: Swap::AtTrial(150),
    };
    // Start facing the west wall, away from the lights, as the paper's robot does.
    world.start_heading = Wall::West.facing();
    spec.validate()?;

    let runs = run_conditions(&spec, &conditions::PAPER, 2, &|_| {})?;
    let summary = summarise(&spec, &conditions::PAPER, &runs);
    const HALVES: &str = "the swap at trial 150 of 300 makes two halves";
    for c in &summary.conditions {
        println!(
            "{:<8} mean reward {:.3} (first half {:.3}, second half {:.3}), {:.0} % of trials reached a light",
            c.name,
            c.mean,
            ssrl_lab::stats::mean(c.first_half_means.as_deref().expect(HALVES)),
            ssrl_lab::stats::mean(c.second_half_means.as_deref().expect(HALVES)),
            100.0
                * c.reached_fraction
                    .expect("a lights experiment counts the lights reached")
        );
    }
    if let Some(cmp) = summary.comparison("learner") {
        println!(
            "learner ahead of random in {} of {} lifetimes",
            cmp.ahead_count, spec.lifetimes
        );
    }
    Ok(())
}
