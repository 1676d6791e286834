//! SSRL firmware example for a Cortex-M4F (the e-puck2's STM32F407).
//!
//! In QEMU (the default `qemu` feature, `cargo run --release`) it runs a self-test:
//!
//! 1. **Scripted run** — [`self_test::run`]: the paper's learner, seed
//!    [`SELF_TEST_SEED`], [`SELF_TEST_TRIALS`] trials of the real control loop
//!    ([`ssrl_nostd::run_trial`]) in the scripted world, every control step and every
//!    end-of-trial update timed. The host runs the very same function; the printed
//!    digest of μ and σ must match the host's bit for bit.
//! 2. **Board run** — the same learner goes on for [`BOARD_TRIALS`] trials through
//!    a [`Robot`] of separate drivers: [`board::DcWheels`] on embedded-hal 1.0 (PWM
//!    duty cycles and direction pins), here wired to simulated peripherals, a camera,
//!    a control clock and an arena over the same scripted world.
//!
//! It prints `key=value` lines over semihosting (the budgets among them), and exits 0
//! only when its checks hold; any failure exits 1, and so does a panic.
//!
//! With `--no-default-features --features rtt` it is the hardware build: the same
//! self-test, logs over defmt-rtt, costs in DWT CYCCNT cycles.
#![no_std]
#![no_main]
#![cfg_attr(feature = "force-panic", allow(unreachable_code, unused_variables))]
// The persistence build runs its own flow instead of the self-test.
#![cfg_attr(feature = "persist", allow(dead_code))]

mod board;
mod measure;
mod sim;

use core::mem::{MaybeUninit, size_of};

use cortex_m_rt::entry;
use ssrl_nostd::hal::Robot;
use ssrl_nostd::paper::{PaperLearner, PaperTask};
use ssrl_nostd::self_test::{self, Figures, SELF_TEST_SEED, SELF_TEST_TRIALS, ScriptedWorld};
use ssrl_nostd::{DefaultRng, TrialLimits, TrialRng, run_trial};

#[cfg(all(feature = "qemu", feature = "rtt"))]
compile_error!("choose one of the features `qemu` (default) and `rtt`");
#[cfg(not(any(feature = "qemu", feature = "rtt")))]
compile_error!("enable the feature `qemu` (default) or `rtt`");

#[cfg(feature = "rtt")]
use defmt_rtt as _;
// The hardware build links the STM32F407's device crate: its interrupt vectors, and
// the flash driver the `persist` build stores snapshots with.
#[cfg(feature = "rtt")]
use stm32f4xx_hal as _;

/// Prints one line: semihosting in QEMU, defmt on silicon. Arguments are integers
/// and `&str` only: float formatting would cost kilobytes of flash.
macro_rules! say {
    ($($arg:tt)*) => {{
        #[cfg(feature = "qemu")]
        cortex_m_semihosting::hprintln!($($arg)*);
        #[cfg(feature = "rtt")]
        defmt::println!($($arg)*);
    }};
}

#[cfg(feature = "persist")]
mod persist;

/// A panic fails the run: in QEMU it prints where it happened and exits 1; on silicon
/// it executes `udf`, and probe-rs reports the fault with a backtrace (file and line
/// from the ELF's debug info) and exits non-zero. The message is deliberately not
/// formatted: formatting it (as `panic-semihosting` and `panic-probe`'s `print-defmt`
/// do) links every panic message's formatting code, and one of them — `f32::clamp`'s
/// bounds assert in `Learner::end_trial` — pulls in core's float formatting, ~23 KiB
/// of flash. (On silicon not even the location is logged: defmt-rtt's logger can
/// itself panic, which would keep the message formatting alive.)
#[panic_handler]
fn panic(info: &core::panic::PanicInfo<'_>) -> ! {
    #[cfg(feature = "rtt")]
    {
        let _ = info;
        cortex_m::asm::udf()
    }
    #[cfg(not(feature = "rtt"))]
    {
        match info.location() {
            Some(at) => say!("panicked at {}:{}:{}", at.file(), at.line(), at.column()),
            None => say!("panicked"),
        }
        finish(false)
    }
}

/// Trials of the board run.
pub const BOARD_TRIALS: u32 = 20;

/// A float as a fixed-point integer of millionths, for printing without float
/// formatting (saturating; NaN prints as 0).
fn micro(x: f32) -> i32 {
    (x * 1.0e6) as i32
}

#[entry]
fn main() -> ! {
    #[cfg(feature = "persist")]
    static mut STORE_SCRATCH: [u8; persist::SCRATCH_LEN] = [0; persist::SCRATCH_LEN];
    #[cfg(all(feature = "persist", feature = "qemu"))]
    static mut FLASH_STAND_IN: [u8; persist::STAND_IN_LEN] = [0xFF; persist::STAND_IN_LEN];

    #[cfg(not(feature = "persist"))]
    let ok = self_test();
    #[cfg(feature = "persist")]
    let ok = persist_run(persist::Buffers {
        scratch: STORE_SCRATCH,
        #[cfg(feature = "qemu")]
        stand_in: FLASH_STAND_IN,
    });
    finish(ok)
}

/// The persistence run (feature `persist`): boot from the store, a baked-in
/// snapshot or fresh; trials with a save every 10; a simulated reset halfway.
#[cfg(feature = "persist")]
fn persist_run(buffers: persist::Buffers) -> bool {
    let Some(mut core) = cortex_m::Peripherals::take() else {
        say!("error=core peripherals taken");
        return false;
    };
    measure::start(&mut core);
    say!("ssrl-firmware persistence run");
    let Some(learner) = init_learner() else {
        say!("error=learner init");
        return false;
    };
    let ok = persist::run(buffers, learner, SELF_TEST_SEED);
    say!("result={}", if ok { "pass" } else { "fail" });
    ok
}

#[cfg(feature = "qemu")]
fn finish(ok: bool) -> ! {
    use cortex_m_semihosting::debug;
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    loop {
        cortex_m::asm::wfi();
    }
}

#[cfg(feature = "rtt")]
fn finish(ok: bool) -> ! {
    // probe-rs stops at the breakpoint; the log's last line says how it went.
    let _ = ok;
    loop {
        cortex_m::asm::bkpt();
    }
}

/// The learner in its static home (it is ~3.9 KiB, the stack budget 2 KiB), built by
/// a function of its own so that the construction's temporaries leave the stack
/// before the control loop runs.
#[inline(never)]
fn init_learner() -> Option<&'static mut PaperLearner> {
    let slot = cortex_m::singleton!(: MaybeUninit<PaperLearner> = MaybeUninit::uninit())?;
    self_test::init_in(slot, SELF_TEST_SEED).ok()
}

fn self_test() -> bool {
    let Some(mut core) = cortex_m::Peripherals::take() else {
        say!("error=core peripherals taken");
        return false;
    };
    // The stack pointer in this frame: the loop's stack is measured below it.
    let sp = measure::stack::pointer();
    measure::start(&mut core);

    say!("ssrl-firmware self-test");
    // The test's check that a panic fails the run (exit 1), not a path to ship.
    #[cfg(feature = "force-panic")]
    panic!("forced by the `force-panic` feature");
    say!("seed={} trials={}", SELF_TEST_SEED, SELF_TEST_TRIALS);
    let calibration = measure::calibrate();
    say!(
        "calibration instructions={} ticks={}",
        measure::CALIBRATION_INSTRUCTIONS,
        calibration
    );

    let Some(learner) = init_learner() else {
        say!("error=learner init");
        return false;
    };

    // 1. The scripted run, timed; the host runs the same call.
    let mut world = ScriptedWorld::new();
    let mut probe = measure::CostProbe::default();
    let figures = match self_test::run(
        learner,
        SELF_TEST_SEED,
        &mut world,
        SELF_TEST_TRIALS,
        &mut probe,
    ) {
        Ok(figures) => figures,
        Err(_) => {
            say!("error=scripted run failed");
            return false;
        }
    };
    // Below this frame so far: building the learner in place, then 200 trials of the
    // control loop (the deeper of the two).
    let stack_loop = sp - measure::stack::lowest_used();

    print_figures("scripted", &figures);
    say!("digest={}", figures.digest);
    let scripted_ok = match figures.check(learner.config()) {
        Ok(()) => true,
        Err(failure) => {
            say!("check_failed={}", failure_name(failure));
            false
        }
    };
    let steps_ok = probe.step.count == figures.steps && probe.update.count == figures.trials;

    // Budgets. Instructions = ticks × calibration instructions / calibration ticks.
    let to_instructions = |ticks: u64| {
        ticks * u64::from(measure::CALIBRATION_INSTRUCTIONS) / u64::from(calibration.max(1))
    };
    let mean = |s: &measure::Stats| s.sum / u64::from(s.count.max(1));
    // 2. The board run: the embedded-hal robot on simulated peripherals.
    let board_ok = board_run(learner, SELF_TEST_SEED);
    // 3. Where a step's instructions go (the learner's last use: it changes it), on the
    // next trial's stream.
    let rng = DefaultRng::for_trial(SELF_TEST_SEED, learner.trials());
    profile(learner, &rng, to_instructions);
    // 4. The step on the self-test's lifetime of before the per-trial streams (in the
    // measurement build: ~1 KB of flash the budgeted build does not carry).
    #[cfg(feature = "real-inputs")]
    let one_stream_ok = one_stream_lifetime(learner, &to_instructions);
    #[cfg(not(feature = "real-inputs"))]
    let one_stream_ok = true;
    // The deepest the stack went over the whole run, start-up included.
    let stack_total = measure::stack::top() - measure::stack::lowest_used();

    say!("budget learner_bytes={}", size_of::<PaperLearner>());
    say!("budget rng_bytes={}", size_of::<DefaultRng>());
    say!("budget world_bytes={}", size_of::<ScriptedWorld>());
    say!("budget stack_loop_bytes={}", stack_loop);
    say!("budget stack_total_bytes={}", stack_total);
    for (name, stats) in [("step", &probe.step), ("update", &probe.update)] {
        say!(
            "budget {}_count={} {}_ticks_min={} {}_ticks_max={} {}_ticks_sum={}",
            name,
            stats.count,
            name,
            stats.min,
            name,
            stats.max,
            name,
            stats.sum
        );
        #[cfg(feature = "qemu")]
        say!(
            "budget {}_instructions_max={} {}_instructions_mean={}",
            name,
            to_instructions(u64::from(stats.max)),
            name,
            to_instructions(mean(stats))
        );
        #[cfg(feature = "rtt")]
        {
            let _ = (to_instructions, mean);
            say!(
                "budget {}_cycles_max={} {}_cycles_mean={}",
                name,
                stats.max,
                name,
                mean(stats)
            );
        }
    }
    let ok = scripted_ok && steps_ok && board_ok && one_stream_ok;
    say!(
        "result={} scripted={} probe_counts={} board={}",
        if ok { "pass" } else { "fail" },
        scripted_ok,
        steps_ok,
        board_ok
    );
    ok
}

fn print_figures(run: &str, f: &Figures) {
    say!(
        "{} trials={} updates={} reached_red={} reached_green={} reached_blue={} timeouts={} steps={}",
        run,
        f.trials,
        f.updates,
        f.reached[0],
        f.reached[1],
        f.reached[2],
        f.timeouts,
        f.steps
    );
    say!(
        "{} reward_sum_bits={} reward_sum_micro={} mu_min_micro={} mu_max_micro={} sigma_min_micro={} sigma_max_micro={} mu_finite={}",
        run,
        f.reward_sum.to_bits(),
        micro(f.reward_sum),
        micro(f.mu_range.0),
        micro(f.mu_range.1),
        micro(f.sigma_range.0),
        micro(f.sigma_range.1),
        f.mu_finite
    );
}

fn failure_name(failure: self_test::CheckFailure) -> &'static str {
    use self_test::CheckFailure::*;
    match failure {
        MuNotFinite => "mu_not_finite",
        SigmaOutOfBounds => "sigma_out_of_bounds",
        UpdateCount => "update_count",
        NoVariety => "no_variety",
    }
}

/// The wheel speed of a full PWM duty in the board run, cm/s: the scripted world's
/// top speed, so a full activation of the paper's task is a full duty.
const TOP_SPEED: f32 = self_test::MAX_WHEEL;

/// [`BOARD_TRIALS`] more trials through a [`Robot`] of separate drivers on simulated
/// peripherals. Checks one update per trial, one control period per step, no refused
/// duty cycle, μ finite and σ in bounds.
#[inline(never)]
fn board_run(learner: &mut PaperLearner, seed: u64) -> bool {
    let bus = sim::SimBus::new(TOP_SPEED);
    let motor = |wheel| board::Motor {
        pwm: sim::SimPwm { bus: &bus, wheel },
        direction: sim::SimPin { bus: &bus, wheel },
    };
    let mut robot = Robot {
        sensor: sim::SimCamera(&bus),
        actuator: board::DcWheels {
            left: motor(sim::LEFT),
            right: motor(sim::RIGHT),
            top_speed: TOP_SPEED,
        },
        clock: sim::SimClock(&bus),
        arena: sim::SimArena(&bus),
    };
    let (mut updates, mut reached, mut steps) = (0u32, 0u32, 0u32);
    let mut task = PaperTask::PAPER;
    for _ in 0..BOARD_TRIALS {
        let mut rng = DefaultRng::for_trial(seed, learner.trials());
        match run_trial(
            &mut task,
            &TrialLimits::PAPER,
            learner,
            &mut robot,
            &mut rng,
        ) {
            Ok(outcome) => {
                updates += u32::from(outcome.expected_reward.is_some());
                reached += u32::from(outcome.reached.is_some());
                steps = steps.saturating_add(outcome.steps);
            }
            Err(_) => {
                say!("error=board run failed");
                return false;
            }
        }
    }
    let config = *learner.config();
    let mu_finite = learner.mu().iter().all(|m| m.is_finite());
    let sigma_ok = learner
        .sigma()
        .iter()
        .all(|s| (config.sigma_min..=config.sigma_max).contains(s));
    say!(
        "board trials={} updates={} reached={} steps={} periods={} faults={} mu_finite={} sigma_in_bounds={}",
        BOARD_TRIALS,
        updates,
        reached,
        steps,
        bus.periods.get(),
        bus.faults.get(),
        mu_finite,
        sigma_ok
    );
    updates == BOARD_TRIALS
        && steps == bus.periods.get()
        && bus.faults.get() == 0
        && mu_finite
        && sigma_ok
}

/// Where a loop iteration's instructions go: its phases timed alone, each averaged
/// over [`PROFILE_ROUNDS`] calls on the trained learner (the last use of it: the steps
/// change its traces), with copies of its generator; then the forward pass and the
/// whole step for k = 1, 2, 3, 4, 6, 10 and 19 active inputs (the bias and k − 1 camera
/// regions), binary and real-valued, from which the report fits the cost per active
/// input.
#[inline(never)]
fn profile(learner: &mut PaperLearner, rng: &DefaultRng, to_instructions: impl Fn(u64) -> u64) {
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
        let inputs = vision::encode(black_box(&line));
        black_box(vision::reached_light(&inputs));
    });
    let mut task = PaperTask::PAPER;
    let command = time(&mut || {
        black_box(task.command(black_box(&[0.3, -0.7])));
    });
    let window_mean = time(&mut || {
        black_box(black_box(learner.window()).mean());
    });

    say!(
        "profile rounds={} overhead={} next_u32={} normal={} wedge={} tail={} tanh={} tanh_large={} encode={} command={} window_mean={}",
        PROFILE_ROUNDS,
        overhead,
        next_u32,
        normal,
        wedge,
        tail,
        tanh,
        tanh_large,
        encode,
        command,
        window_mean
    );
    for k in [1, 2, 3, 4, 6, 10, 19] {
        let mut inputs = [false; vision::PAPER_INPUTS];
        inputs[vision::BIAS_INPUT] = true;
        for x in inputs.iter_mut().take(k - 1) {
            *x = true;
        }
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
            let x = inputs.map(|x| if x { 0.75 } else { 0.0 });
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
    let all = [true; vision::PAPER_INPUTS];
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
fn one_stream_lifetime(learner: &mut PaperLearner, to_instructions: &dyn Fn(u64) -> u64) -> bool {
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
