//! The watchdog's registers and feeding policy, the dead-man at and just past its
//! bound, and the selector's debounce.

use epuck2::safety::{
    DeadMan, DeadManError, IwdgSetup, LSI_MAX_HZ, LSI_MIN_HZ, LSI_TYPICAL_HZ, LoopEvent,
    OPERATOR_DEADMAN_STEPS, SAVE_WATCHDOG_TIMEOUT_MS, SECTOR_ERASE_MAX_MS, STEP_DEADMAN_TICKS,
    Verdict, WATCHDOG_TIMEOUT_MS, WatchdogError, feeds_watchdog,
};
use epuck2::selector::{ATTEMPTS, SelectorError, debounce, position, read_stable};

#[test]
fn the_watchdog_s_500_ms_is_prescaler_4_reload_3999() {
    // 500 ms × 32 kHz = 16,000 LSI counts: ÷4 needs 4,000 reload counts (≤ 4096), so
    // PR 0 and RLR 3,999.
    let s = IwdgSetup::for_timeout_ms(WATCHDOG_TIMEOUT_MS).unwrap();
    assert_eq!(s, IwdgSetup { pr: 0, rlr: 3999 });
    assert_eq!(s.timeout_us(LSI_TYPICAL_HZ), 500_000);
    // At the LSI's extremes: 340 ms (still above the 250 ms capture timeout plus a
    // 33.3 ms control period) and 941 ms.
    assert_eq!(s.timeout_us(LSI_MAX_HZ), 340_425);
    assert_eq!(s.timeout_us(LSI_MIN_HZ), 941_176);
    assert!(s.timeout_us(LSI_MAX_HZ) > 250_000 + 33_334);
}

#[test]
fn the_prescaler_steps_up_just_past_each_range_and_the_ends_are_refused() {
    // ÷4 reaches 4096 × 4 / 32 kHz = 512 ms exactly; 513 ms needs ÷8.
    assert_eq!(
        IwdgSetup::for_timeout_ms(512),
        Ok(IwdgSetup { pr: 0, rlr: 4095 })
    );
    assert_eq!(
        IwdgSetup::for_timeout_ms(513),
        Ok(IwdgSetup { pr: 1, rlr: 2051 })
    );
    // The longest: ÷256 × 4096 = 32,768 ms; one more is refused.
    assert_eq!(
        IwdgSetup::for_timeout_ms(32_768),
        Ok(IwdgSetup { pr: 6, rlr: 4095 })
    );
    assert_eq!(
        IwdgSetup::for_timeout_ms(32_769),
        Err(WatchdogError::TooLong)
    );
    assert_eq!(
        IwdgSetup::for_timeout_ms(u32::MAX),
        Err(WatchdogError::TooLong)
    );
    // 0 ms is no count at all; 1 ms is 8 counts of ÷4.
    assert_eq!(IwdgSetup::for_timeout_ms(0), Err(WatchdogError::TooShort));
    assert_eq!(
        IwdgSetup::for_timeout_ms(1),
        Ok(IwdgSetup { pr: 0, rlr: 7 })
    );
    // An LSI of 0 Hz (nonsense) does not divide by zero.
    let _ = IwdgSetup { pr: 0, rlr: 1 }.timeout_us(0);
}

#[test]
fn only_a_healthy_step_or_a_safe_idle_wait_feeds_the_watchdog() {
    assert!(feeds_watchdog(LoopEvent::StepHealthy));
    assert!(feeds_watchdog(LoopEvent::IdleWheelsStopped));
    assert!(!feeds_watchdog(LoopEvent::StepFailed));
    assert!(!feeds_watchdog(LoopEvent::IdleWheelsRunning));
}

/// A model of the firmware: the loop kicks every `period` ticks for `healthy` steps,
/// then stalls; the watcher ticks every tick. Returns the tick the wheels stopped.
fn stall_after(bound: u32, period: u32, healthy: u32, start: u32) -> Option<u32> {
    let mut kicks = 0u32;
    let mut dm = DeadMan::new(bound, start, kicks).unwrap();
    for i in 0..(healthy * period + 3 * bound) {
        let now = start.wrapping_add(i);
        if i % period == 0 && i / period < healthy {
            kicks = kicks.wrapping_add(1);
        }
        match dm.on_tick(now, kicks) {
            Verdict::Alive => {}
            Verdict::Tripped => return Some(i),
            Verdict::Stopped => panic!("stopped before tripping"),
        }
    }
    None
}

#[test]
fn the_dead_man_is_alive_at_exactly_its_bound_and_trips_one_tick_past_it() {
    let mut dm = DeadMan::new(100, 0, 0).unwrap();
    assert_eq!(dm.on_tick(100, 0), Verdict::Alive);
    assert_eq!(dm.on_tick(101, 0), Verdict::Tripped);
    assert_eq!(dm.on_tick(102, 0), Verdict::Stopped);
    assert_eq!(dm.on_tick(5_000, 0), Verdict::Stopped);
    assert_eq!(dm.trips(), 1);
    // A kick revives it and restarts the count from the tick it was seen.
    assert_eq!(dm.on_tick(6_000, 1), Verdict::Alive);
    assert_eq!(dm.on_tick(6_100, 1), Verdict::Alive);
    assert_eq!(dm.on_tick(6_101, 1), Verdict::Tripped);
    assert_eq!(dm.trips(), 2);
}

#[test]
fn a_loop_kicking_every_period_never_trips_and_a_stalled_one_trips_one_bound_later() {
    // The firmware's numbers: kicks every control period (1,667 ticks of 50 kHz),
    // bound 5,000 ticks. 90 healthy steps: the last kick at tick 89 × 1,667; the stop
    // one bound and one tick later.
    let period = 50_000 / 30;
    let tripped = stall_after(STEP_DEADMAN_TICKS, period, 90, 0);
    assert_eq!(tripped, Some(89 * period + STEP_DEADMAN_TICKS + 1));
    // A kick exactly every `bound` ticks is on time (alive at exactly the bound) …
    assert_eq!(stall_after(10, 10, 50, 0), Some(49 * 10 + 11));
    // … so is one every bound + 1 ticks (the watcher sees the kick on the tick it
    // lands, never a tick more than `bound` old) …
    assert_eq!(stall_after(10, 11, 50, 0), Some(49 * 11 + 11));
    // … and one every bound + 2 ticks is not: it trips on the tick before the second.
    assert_eq!(stall_after(10, 12, 50, 0), Some(11));
}

#[test]
fn the_dead_man_counts_across_the_tick_counter_s_wrap() {
    let start = u32::MAX - 1_000;
    assert_eq!(
        stall_after(STEP_DEADMAN_TICKS, 1_667, 3, start),
        Some(2 * 1_667 + STEP_DEADMAN_TICKS + 1)
    );
    let mut dm = DeadMan::new(10, u32::MAX - 5, 7).unwrap();
    assert_eq!(dm.on_tick(4, 7), Verdict::Alive); // 10 ticks later, across 0
    assert_eq!(dm.on_tick(5, 7), Verdict::Tripped);
}

#[test]
fn dead_man_bounds_of_zero_or_half_the_counter_are_refused() {
    assert_eq!(DeadMan::new(0, 0, 0), Err(DeadManError::Bound));
    assert_eq!(DeadMan::new(1 << 31, 0, 0), Err(DeadManError::Bound));
    assert_eq!(
        DeadMan::new((1 << 31) - 1, 0, 0).map(|d| d.bound()),
        Ok((1 << 31) - 1)
    );
    // The operator's bound: a whole 1,000-step trial fits, with 100 steps to spare.
    let mut dm = DeadMan::new(OPERATOR_DEADMAN_STEPS, 0, 0).unwrap();
    assert_eq!(dm.on_tick(1_000, 0), Verdict::Alive);
    assert_eq!(dm.on_tick(1_100, 0), Verdict::Alive);
    assert_eq!(dm.on_tick(1_101, 0), Verdict::Tripped);
}

#[test]
fn the_selector_position_is_gctronic_s_sum_of_the_four_bits() {
    assert_eq!(position([false; 4]), 0);
    assert_eq!(position([true, false, false, false]), 1);
    assert_eq!(position([false, true, false, false]), 2);
    assert_eq!(position([false, false, false, true]), 8);
    assert_eq!(position([true; 4]), 15);
}

#[test]
fn two_reads_agreeing_give_the_position_and_disagreeing_ones_an_error() {
    let two = [false, true, false, false];
    assert_eq!(debounce(two, two), Ok(2));
    assert_eq!(
        debounce([false; 4], two),
        Err(SelectorError::Unstable {
            first: 0,
            second: 2
        })
    );
}

#[test]
fn the_first_read_waits_for_the_pulls_and_a_settling_switch_is_read_once_stable() {
    // Pins that read 0 until the pulls settle (after the first wait), then 5.
    let mut waited = 0;
    let reads = std::cell::Cell::new(0);
    let got = read_stable(
        || {
            reads.set(reads.get() + 1);
            [true, false, true, false]
        },
        || waited += 1,
    );
    assert_eq!(got, Ok(5));
    assert_eq!((waited, reads.get()), (2, 2), "wait, read, wait, read");

    // A switch bouncing for the first three reads, then settled at 9.
    let seq = [0u8, 9, 3, 9, 9, 9];
    let i = std::cell::Cell::new(0);
    let got = read_stable(
        || {
            let p = seq[i.get().min(seq.len() - 1)];
            i.set(i.get() + 1);
            [p & 1 != 0, p & 2 != 0, p & 4 != 0, p & 8 != 0]
        },
        || {},
    );
    assert_eq!(got, Ok(9));
    assert_eq!(i.get(), 6, "pairs (0, 9), (3, 9), then (9, 9)");
}

#[test]
fn a_switch_that_never_settles_is_an_error_after_the_last_attempt() {
    let n = std::cell::Cell::new(0u8);
    let got = read_stable(
        || {
            let p = n.get() % 2;
            n.set(n.get() + 1);
            [p == 1, false, false, false]
        },
        || {},
    );
    assert_eq!(
        got,
        Err(SelectorError::Unstable {
            first: 0,
            second: 1
        })
    );
    assert_eq!(n.get(), 2 * ATTEMPTS);
}

#[test]
fn resting_with_the_wheels_stopped_never_trips_and_a_stall_counts_from_the_last_rest() {
    let mut dm = DeadMan::new(100, 0, 0).unwrap();
    for now in 0..1_000 {
        dm.rest(now, 0);
    }
    assert_eq!(dm.trips(), 0);
    // The wheels were commanded at tick 999 (the last rest); no kick since.
    assert_eq!(dm.on_tick(1_099, 0), Verdict::Alive);
    assert_eq!(dm.on_tick(1_100, 0), Verdict::Tripped);
    // A rest after a trip clears it.
    dm.rest(1_200, 0);
    assert_eq!(dm.on_tick(1_300, 0), Verdict::Alive);
    assert_eq!(dm.on_tick(1_301, 0), Verdict::Tripped);
    assert_eq!(dm.trips(), 2);
}

/// A model of the IWDG: a down-counter loaded with RLR, one count per `4 << PR` LSI
/// cycles, reset at 0 (RM0090's IWDG block); `feed` reloads it. Time in µs.
struct IwdgModel {
    setup: IwdgSetup,
    lsi_hz: u64,
    last_feed_us: u64,
}

impl IwdgModel {
    fn new(setup: IwdgSetup, lsi_hz: u32) -> IwdgModel {
        IwdgModel {
            setup,
            lsi_hz: u64::from(lsi_hz),
            last_feed_us: 0,
        }
    }
    /// Whether the chip has been reset by `now_us`.
    fn reset_by(&self, now_us: u64) -> bool {
        let counts =
            (now_us - self.last_feed_us) * self.lsi_hz / 1_000_000 / (4u64 << self.setup.pr);
        counts > u64::from(self.setup.rlr)
    }
    fn event(&mut self, now_us: u64, event: LoopEvent) {
        if feeds_watchdog(event) {
            self.last_feed_us = now_us;
        }
    }
}

/// Runs a 30 Hz loop whose step `k` ends with `events(k)`, for `steps` steps; returns the
/// step during which the watchdog reset the chip, if it did.
fn run_loop(lsi_hz: u32, steps: u64, events: impl Fn(u64) -> Option<LoopEvent>) -> Option<u64> {
    let setup = IwdgSetup::for_timeout_ms(WATCHDOG_TIMEOUT_MS).unwrap();
    let mut wd = IwdgModel::new(setup, lsi_hz);
    let period_us = 33_333;
    for k in 0..steps {
        let now = k * period_us;
        if wd.reset_by(now) {
            return Some(k);
        }
        if let Some(e) = events(k) {
            wd.event(now, e);
        }
    }
    None
}

#[test]
fn a_healthy_loop_never_resets_and_a_stalled_one_does_within_the_timeout_at_any_lsi() {
    for lsi in [LSI_MIN_HZ, LSI_TYPICAL_HZ, LSI_MAX_HZ] {
        // 10 minutes of healthy steps.
        assert_eq!(
            run_loop(lsi, 18_000, |_| Some(LoopEvent::StepHealthy)),
            None,
            "{lsi} Hz"
        );
        // A loop that stops feeding at step 100 (hangs, or keeps failing) is reset: at
        // the LSI's fastest 340 ms later (11 periods), at its slowest 941 ms (29).
        let stalled = run_loop(lsi, 1_000, |k| (k < 100).then_some(LoopEvent::StepHealthy));
        let failing = run_loop(lsi, 1_000, |k| {
            Some(if k < 100 {
                LoopEvent::StepHealthy
            } else {
                LoopEvent::StepFailed
            })
        });
        assert_eq!(stalled, failing);
        let after = stalled.expect("reset") - 99;
        let limit_periods = match lsi {
            LSI_MAX_HZ => 11,
            LSI_TYPICAL_HZ => 16,
            _ => 29,
        };
        assert_eq!(
            after, limit_periods,
            "{lsi} Hz: reset {after} periods after the last feed"
        );
    }
}

#[test]
fn one_failed_capture_does_not_reset_but_a_wait_with_the_wheels_turning_does() {
    for lsi in [LSI_MIN_HZ, LSI_TYPICAL_HZ, LSI_MAX_HZ] {
        // The camera's worst single failure: a step that took the 250 ms capture
        // timeout (8 periods without a feed), then healthy again.
        let one_failure = run_loop(lsi, 3_000, |k| {
            if (100..108).contains(&k) {
                None
            } else if k == 108 {
                Some(LoopEvent::StepFailed)
            } else {
                Some(LoopEvent::StepHealthy)
            }
        });
        assert_eq!(one_failure, None, "{lsi} Hz");
        // Waiting for the operator with the wheels stopped, for minutes: no reset.
        let idle = run_loop(lsi, 9_000, |k| {
            Some(if k < 10 {
                LoopEvent::StepHealthy
            } else {
                LoopEvent::IdleWheelsStopped
            })
        });
        assert_eq!(idle, None);
        // The same wait with a wheel still turning: reset.
        let running = run_loop(lsi, 9_000, |k| {
            Some(if k < 10 {
                LoopEvent::StepHealthy
            } else {
                LoopEvent::IdleWheelsRunning
            })
        });
        assert!(running.is_some());
    }
}

#[test]
fn the_save_timeout_outlasts_two_sector_erases_at_the_fastest_lsi_and_fits_the_iwdg() {
    let save = IwdgSetup::for_timeout_ms(SAVE_WATCHDOG_TIMEOUT_MS).unwrap();
    // Two 4 s erases (the first write of a boot, one retry), at the LSI's fastest.
    let two_erases_us = 2 * u64::from(SECTOR_ERASE_MAX_MS) * 1000;
    assert!(save.timeout_us(LSI_MAX_HZ) > two_erases_us);
    assert_eq!(save.timeout_us(LSI_MAX_HZ) / 1000, 10_893);
    // Half the timeout would not: the bound is not loose by accident of rounding.
    let half = IwdgSetup::for_timeout_ms(SAVE_WATCHDOG_TIMEOUT_MS / 2).unwrap();
    assert!(half.timeout_us(LSI_MAX_HZ) < two_erases_us);
    // The loop's own timeout is far shorter: the long one is only for the save.
    const { assert!(WATCHDOG_TIMEOUT_MS * 10 < SAVE_WATCHDOG_TIMEOUT_MS) };
}
