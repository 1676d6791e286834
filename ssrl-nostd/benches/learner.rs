//! Host time of the learner's hot paths: `cargo bench -p ssrl-nostd`.
#![allow(missing_docs)] // criterion_group! generates undocumented items

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use rand_core::SeedableRng;
use ssrl_nostd::paper::vision::{self, CAMERA_PIXELS, Pixel};
use ssrl_nostd::paper::{PaperLearner, PaperTask};
use ssrl_nostd::{Config, DefaultRng, RealInputs, Task, gaussian, tanh};

/// A typical frame: a green light filling the centre regions.
fn frame() -> [Pixel; CAMERA_PIXELS] {
    let mut line = [Pixel::Background; CAMERA_PIXELS];
    line[20..40].fill(Pixel::GREEN);
    line
}

fn benches(c: &mut Criterion) {
    let mut rng = DefaultRng::seed_from_u64(1);
    c.bench_function("gaussian::standard_normal", |b| {
        b.iter(|| gaussian::standard_normal(&mut rng))
    });

    let mut learner = PaperLearner::new(Config::PAPER, &mut rng).unwrap();
    let inputs = vision::encode(&frame()); // as the task gives them: an `InputBits`
    // The frame lights the bias and two green regions: 3 active inputs, 6 weights drawn.
    c.bench_function(
        "learner step (3 active inputs: 6 draws, 2 tanh, traces)",
        |b| b.iter(|| learner.step(black_box(&inputs), &mut rng, &mut ())),
    );
    // The same three inputs, real-valued: the same draws, and x·e where the binary path
    // has e.
    let real = RealInputs::new(inputs.to_bools().map(|x| if x { 0.75 } else { 0.0 })).unwrap();
    c.bench_function(
        "learner step, real-valued inputs (3 active: 6 draws, 2 tanh, traces)",
        |b| b.iter(|| learner.step(black_box(&real), &mut rng, &mut ())),
    );

    let line = frame();
    let mut task = PaperTask::PAPER;
    c.bench_function(
        "control step (encode + reached check + learner step + wheel speeds)",
        |b| {
            b.iter(|| {
                let line = black_box(&line);
                let inputs = task.encode(line).unwrap();
                black_box(task.terminal(line, &inputs));
                let a = learner.step(&inputs, &mut rng, &mut ());
                task.command(&a)
            })
        },
    );

    c.bench_function(
        "end of trial (r̄ of 800 slots in O(1), μ/σ update)",
        |b| b.iter(|| learner.end_trial(black_box(0.3)).unwrap()),
    );

    c.bench_function("tanh::tanh", |b| b.iter(|| tanh::tanh(black_box(0.7))));
    c.bench_function("libm::tanhf", |b| b.iter(|| libm::tanhf(black_box(0.7))));
}

criterion_group!(learner_benches, benches);
criterion_main!(learner_benches);
