//! Where the self-test's instructions go: a loop iteration's phases timed alone, the
//! forward pass and the step per active input count (binary and, in the measurement
//! build, real-valued and nalgebra's), the worst end-of-trial update, and (measurement
//! build) the step on the self-test's lifetime of before the per-trial streams.

use firmware_example::{measure, say};
use ssrl_nostd::paper::{PaperLearner, PaperTask};
#[cfg(feature = "real-inputs")]
use ssrl_nostd::self_test::{self, SELF_TEST_SEED, SELF_TEST_TRIALS, ScriptedWorld};
use ssrl_nostd::{DefaultRng, InputBits};

/// Where a loop iteration's instructions go: its phases timed alone, each averaged
/// over [`PROFILE_ROUNDS`] calls on the trained learner (the last use of it: the steps
/// change its traces), with copies of its generator; then the forward pass and the
/// whole step for k = 1, 2, 3, 4, 6, 10 and 19 active inputs (the bias and k − 1 camera
/// regions), binary and real-valued, from which the report fits the cost per active
/// input.
#[inline(never)]
pub fn profile(learner: &mut PaperLearner, rng: &DefaultRng, to_instructions: impl Fn(u64) -> u64) {
    use core::hint::black_box;
    use rand_core::Rng;
    use ssrl_nostd::paper::vision;
    use ssrl_nostd::{Task, gaussian, network, tanh};
    let mut rng = rng.clone();
    let time = |f: &mut dyn FnMut()| {
        let begin = measure::now();
        for _ in 0..PROFILE_ROUNDS {
            f();
        }
        to_instructions(u64::from(measure::elapsed(begin, measure::now())))
            / u64::from(PROFILE_ROUNDS)
    };
    let overhead = time(&mut || {});
    let next_u32 = time(&mut || {
        black_box(rng.next_u32());
    });
    let mut rng2 = rng.clone();
    let normal = time(&mut || {
        black_box(gaussian::standard_normal(&mut rng2));
    });
    // The sampler's slow paths: a wedge (layer 5 at its bound: a uniform draw and an
    // expf, sometimes a redraw) and the tail (layer 0 past its bound: two logf a turn).
    let mut rng5 = rng.clone();
    let wedge = time(&mut || {
        let bits = black_box((7_700_000u32 << 8) | 5);
        black_box(gaussian::standard_normal_from_bits(bits, &mut rng5));
    });
    let mut rng6 = rng.clone();
    let tail = time(&mut || {
        let bits = black_box(0x7fff_ff00u32);
        black_box(gaussian::standard_normal_from_bits(bits, &mut rng6));
    });
    let tanh = time(&mut || {
        black_box(tanh::tanh(black_box(0.7)));
    });
    let tanh_large = time(&mut || {
        black_box(tanh::tanh(black_box(2.3)));
    });
    let mut line = [vision::Pixel::Background; vision::CAMERA_PIXELS];
    line[20..40].fill(vision::Pixel::GREEN);
    let encode = time(&mut || {
        black_box(vision::encode(black_box(&line)));
    });
    let inputs = vision::encode(&line);
    let reached_light = time(&mut || {
        black_box(vision::reached_light(black_box(inputs)));
    });
    let mut task = PaperTask::PAPER;
    let command = time(&mut || {
        black_box(task.command(black_box(&[0.3, -0.7])));
    });
    let window_mean = time(&mut || {
        black_box(black_box(learner.window()).mean());
    });

    say!(
        "profile rounds={} overhead={} next_u32={} normal={} wedge={} tail={} tanh={} tanh_large={} encode={} reached_light={} command={} window_mean={}",
        PROFILE_ROUNDS,
        overhead,
        next_u32,
        normal,
        wedge,
        tail,
        tanh,
        tanh_large,
        encode,
        reached_light,
        command,
        window_mean
    );
    for k in [1, 2, 3, 4, 6, 10, 19] {
        let mut active = [false; vision::PAPER_INPUTS];
        active[vision::BIAS_INPUT] = true;
        for x in active.iter_mut().take(k - 1) {
            *x = true;
        }
        // As the camera task's encoder gives them (one step's code in the firmware).
        let inputs = InputBits::from_bools(&active);
        let mut rng3 = rng.clone();
        let forward = time(&mut || {
            black_box(network::forward(
                learner.mu(),
                learner.sigma(),
                black_box(&inputs),
                &mut rng3,
                |_, _| {},
            ));
        });
        let mut rng4 = rng.clone();
        let step = time(&mut || {
            black_box(learner.step(black_box(&inputs), &mut rng4, &mut ()));
        });
        // The same active inputs real-valued (x = 0.75): the same draws, x·w in the sums
        // and x·e in the traces. Only in the `real-inputs` build (Cargo.toml).
        #[cfg(feature = "real-inputs")]
        let (real_step, real_forward, nalgebra_forward) = {
            let x = active.map(|x| if x { 0.75 } else { 0.0 });
            let real = ssrl_nostd::RealInputs::new(x)
                .unwrap_or_else(|_| unreachable!("0.75 and 0 are inputs"));
            let mut rng7 = rng.clone();
            let real_step = time(&mut || {
                black_box(learner.step(black_box(&real), &mut rng7, &mut ()));
            });
            let mut rng8 = rng.clone();
            let real_forward = time(&mut || {
                black_box(network::forward(
                    learner.mu(),
                    learner.sigma(),
                    black_box(&real),
                    &mut rng8,
                    |_, _| {},
                ));
            });
            let mut rng9 = rng.clone();
            let nalgebra_forward = time(&mut || {
                black_box(nalgebra_forward(learner, black_box(&x), &mut rng9));
            });
            (real_step, real_forward, nalgebra_forward)
        };
        #[cfg(not(feature = "real-inputs"))]
        let (real_step, real_forward, nalgebra_forward) = (0, 0, 0);
        say!(
            "profile_active k={} forward={} step={} real_step={} real_forward={} nalgebra_forward={}",
            k,
            forward,
            step,
            real_step,
            real_forward,
            nalgebra_forward
        );
    }
    // The worst end-of-trial update: the 800-slot window full and every synapse's
    // traces nonzero (all 19 inputs active in the step before). The steps are not timed.
    for _ in 0..ssrl_nostd::paper::PAPER_WINDOW {
        let _ = learner.end_trial(0.0);
    }
    let all = InputBits::from_bools(&[true; vision::PAPER_INPUTS]);
    let mut ticks = 0u64;
    for _ in 0..PROFILE_ROUNDS {
        black_box(learner.step(black_box(&all), &mut rng, &mut ()));
        let begin = measure::now();
        black_box(learner.end_trial(black_box(0.1)).ok());
        ticks += u64::from(measure::elapsed(begin, measure::now()));
    }
    let update_full_window = to_instructions(ticks) / u64::from(PROFILE_ROUNDS);
    say!("profile_update update_full_window={}", update_full_window);
}

/// Eq. 1 and 2 written with nalgebra (feature `real-inputs`): every weight drawn,
/// W = μ + σ ∘ Z, a = tanh(Wᵀx) — the dense forward pass a linear-algebra layer gives,
/// timed beside the hand-written one (which draws the active inputs' weights only).
#[cfg(feature = "real-inputs")]
#[inline(never)]
fn nalgebra_forward(
    learner: &PaperLearner,
    x: &[f32; ssrl_nostd::paper::vision::PAPER_INPUTS],
    rng: &mut DefaultRng,
) -> [f32; 2] {
    use nalgebra::{SMatrix, SVector};
    type M = SMatrix<f32, { ssrl_nostd::paper::vision::PAPER_INPUTS }, 2>;
    let (mu, sigma): (M, M) = ((*learner.mu()).into(), (*learner.sigma()).into());
    let z = M::from_fn(|_, _| ssrl_nostd::gaussian::standard_normal(rng));
    let w = mu + sigma.component_mul(&z);
    let sums = w.tr_mul(&SVector::from(*x));
    [
        ssrl_nostd::tanh::tanh(sums[0]),
        ssrl_nostd::tanh::tanh(sums[1]),
    ]
}

/// The self-test's lifetime as it ran before the per-trial streams: one generator,
/// `DefaultRng::seed_from_u64(SELF_TEST_SEED)`, for the initial μ and then every
/// trial's draws. Its load (2.37 active inputs a step) is the one the step's budget was
/// set on, so the step's cost on it compares with every earlier figure; its digest is
/// the earlier host = target digest, since the learner's arithmetic did not change.
#[cfg(feature = "real-inputs")]
#[inline(never)]
pub fn one_stream_lifetime(
    learner: &mut PaperLearner,
    to_instructions: &dyn Fn(u64) -> u64,
) -> bool {
    use ssrl_nostd::Config;
    use ssrl_nostd::rand_core::SeedableRng;
    let mut rng = DefaultRng::seed_from_u64(SELF_TEST_SEED);
    if learner.restart(Config::PAPER, &mut rng).is_err() {
        say!("error=paper config refused");
        return false;
    }
    let mut probe = measure::CostProbe::default();
    let mut streams = self_test::Streams::One(rng);
    let mut world = ScriptedWorld::new();
    if self_test::run_from(
        learner,
        &mut streams,
        &mut world,
        SELF_TEST_TRIALS,
        &mut probe,
    )
    .is_err()
    {
        say!("error=one-stream run failed");
        return false;
    }
    let steps = probe.step.count;
    say!(
        "one_stream digest={} steps={} step_instructions_mean={} step_instructions_max={}",
        self_test::digest(learner),
        steps,
        to_instructions(probe.step.sum / u64::from(steps.max(1))),
        to_instructions(u64::from(probe.step.max))
    );
    true
}

/// Calls per profiled part.
const PROFILE_ROUNDS: u32 = 1000;
