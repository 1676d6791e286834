//! Per-step cost: one simulated step (physics + camera) and one full control step
//! (camera, encoding, reached check, the learner's step, physics).
//!
//! `cargo bench -p ssrl-arena --bench step`

// criterion_group! and criterion_main! generate undocumented items.
#![allow(missing_docs)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use rand_core::SeedableRng;
use ssrl_arena::lifetime::{LightLayout, Rewards};
use ssrl_arena::{SimWorld, WorldConfig};
use ssrl_nostd::drive::WheelSpeeds;
use ssrl_nostd::paper::{PaperLearner, PaperTask};
use ssrl_nostd::{Config, DefaultRng, Task};

fn world() -> SimWorld {
    let layout = LightLayout::random(&mut DefaultRng::seed_from_u64(1), &Rewards::PAPER, 4000);
    let mut world = SimWorld::new(
        WorldConfig::CALIBRATED,
        layout,
        DefaultRng::seed_from_u64(2),
    );
    // Face the lights so that the camera has light segments to project.
    let mut pose = world.pose();
    pose.heading = std::f32::consts::FRAC_PI_2;
    world.set_pose(pose);
    world
}

fn sim_step(c: &mut Criterion) {
    let mut world = world();
    // A wide circle: the robot keeps moving, turning and meeting walls.
    let command = WheelSpeeds {
        left: 9.0,
        right: 10.0,
    };
    c.bench_function("sim_step (physics + camera)", |b| {
        b.iter(|| {
            world.advance(black_box(command));
            black_box(world.render());
        })
    });
}

/// The camera's worst case: every frame projects all three lights.
fn sim_step_facing_lights(c: &mut Criterion) {
    let mut world = world();
    let start = world.pose();
    let command = WheelSpeeds {
        left: 9.0,
        right: 10.0,
    };
    c.bench_function("sim_step facing the lights (worst case)", |b| {
        b.iter(|| {
            world.set_pose(start);
            world.advance(black_box(command));
            black_box(world.render());
        })
    });
}

fn full_step(c: &mut Criterion) {
    let mut world = world();
    let mut rng = DefaultRng::seed_from_u64(3);
    let mut learner = PaperLearner::new(Config::PAPER, &mut rng).expect("paper config is valid");
    let mut task = PaperTask::PAPER;
    c.bench_function("full_step (camera + encode + learner + physics)", |b| {
        b.iter(|| {
            let line = world.render();
            let inputs = task
                .encode(&line)
                .expect("the paper's task refuses no line");
            black_box(task.terminal(&line, &inputs));
            let activations = learner.step(&inputs, &mut rng, &mut ());
            world.advance(task.command(&activations));
        });
        // Keep the traces from growing without bound across iterations: the real
        // loop ends a trial at most every 1000 steps.
        let _ = learner.end_trial(0.0);
    });
}

criterion_group!(benches, sim_step, sim_step_facing_lights, full_step);
criterion_main!(benches);
