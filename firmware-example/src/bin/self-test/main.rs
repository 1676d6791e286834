//! The self-test and its budgets (the default binary: `cargo run --release` in
//! `firmware-example/`, QEMU through the runner in `.cargo/config.toml`).
//!
//! In QEMU (the default `qemu` feature) it runs:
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

mod board;
mod profile;
mod sim;

use core::mem::size_of;

use cortex_m_rt::entry;
use firmware_example::{finish, learner_in_static, measure, say};
use ssrl_nostd::hal::Robot;
use ssrl_nostd::paper::{PaperLearner, PaperTask};
use ssrl_nostd::self_test::{self, Figures, SELF_TEST_SEED, SELF_TEST_TRIALS, ScriptedWorld};
use ssrl_nostd::{DefaultRng, TrialLimits, TrialRng, run_trial};

/// Trials of the board run.
pub const BOARD_TRIALS: u32 = 20;

/// A float as a fixed-point integer of millionths, for printing without float
/// formatting (saturating; NaN prints as 0).
fn micro(x: f32) -> i32 {
    (x * 1.0e6) as i32
}

#[entry]
fn main() -> ! {
    finish(self_test())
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

    let Some(learner) = learner_in_static() else {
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
    profile::profile(learner, &rng, to_instructions);
    // 4. The step on the self-test's lifetime of before the per-trial streams (in the
    // measurement build: ~1 KB of flash the budgeted build does not carry).
    #[cfg(feature = "real-inputs")]
    let one_stream_ok = profile::one_stream_lifetime(learner, &to_instructions);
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
