//! Mode 4: obstacle avoidance, learned on the robot with no operator and no host —
//! `ssrl_nostd::obstacle::ObstacleTask` through `ssrl_nostd::run_trial`, trial after
//! trial, the learned state saved to flash.
//!
//! | seam | here |
//! |---|---|
//! | `Sensor` | the eight IR sensors (`ir.rs`, `epuck2::proximity`): calibrated, normalised readings and contact |
//! | `Actuator` | the steppers (`robot::StepperWheels`: cm/s → step rates, clamped at 12.8 cm/s); a healthy command feeds the watchdog |
//! | `ControlClock` | TIM2 at 30 Hz, restarted at a trial's first step |
//! | `Arena` | the robot itself: a trial begins where it is; after a contact it first backs off and turns away (`epuck2::standalone::recovery`) |
//!
//! At boot: 100 IR scans with nothing in range for the calibration (GCtronic's
//! `calibrate_ir`); then the learner from the store's latest snapshot (ssrl-store in
//! flash sectors 10–11), else a fresh one from [`FRESH_SEED`]. A snapshot the
//! learner refuses (damaged past the store's CRC, another shape) is logged with the
//! reason and ignored. Then trials of up to [`LIMITS`] steps; every
//! `epuck2::standalone::SAVE_EVERY` trials learned a save, between trials, wheels
//! stopped, under the long save watchdog timeout. After
//! `epuck2::standalone::MAX_CONSECUTIVE_FAILURES` failed trials in a row the mode
//! saves what it learned since the last save, stops the wheels and waits for a reset.

use core::convert::Infallible;

use epuck2::safety::{LoopEvent, SAVE_WATCHDOG_TIMEOUT_MS, WATCHDOG_TIMEOUT_MS};
use epuck2::standalone::{self, Failures, Turn};
use epuck2::stepper::StepRate;
use ssrl_nostd::drive::WheelSpeeds;
use ssrl_nostd::hal::{Actuator, Arena, ControlClock, Sensor};
use ssrl_nostd::obstacle::{Collision, ObstacleLearner, ObstacleTask, Proximity};
use ssrl_nostd::snapshot;
use ssrl_nostd::{Config, DefaultRng, TrialLimits, TrialRng};
use ssrl_store::stm32f4::Stm32f4Flash;
use ssrl_store::stm32f407::STORE_REGION;
use ssrl_store::{BlockingAsync, SnapshotStore, scratch_len};
use stm32f4xx_hal::pac::FLASH;

use crate::board;
use crate::ir::{Ir, IrError};
use crate::log;
use crate::log::Log;
use crate::motors::Wheels;
use crate::robot::{DriveError, StepperWheels};
use crate::tick::ControlTick;

/// The reward window, trials: 20 % of a 500-trial lifetime, as the paper's 800 is of
/// 4,000 (a choice: 500 trials of up to 33 s are about 4.6 hours on the robot).
pub const WINDOW: usize = 100;

/// The learner of this mode.
pub type Learner = ObstacleLearner<WINDOW>;

/// A trial's step budget t_m: the paper's 1,000 (33 s at 30 Hz).
pub const LIMITS: TrialLimits = TrialLimits::PAPER;

/// The seed of a fresh lifetime (a snapshot carries its own): fixed, so two fresh
/// robots draw the same streams and a run can be repeated. A choice.
pub const FRESH_SEED: u64 = 20;

/// The largest snapshot of this learner.
const SNAPSHOT_MAX: usize = snapshot::max_len::<9, 2, WINDOW>();
/// The store's buffer: one frame of the largest snapshot.
const SCRATCH_LEN: usize = scratch_len(SNAPSHOT_MAX);

type Store = SnapshotStore<'static, BlockingAsync<Stm32f4Flash>>;

/// The robot's body for the task: IR, wheels, tick, and itself as the arena.
pub struct ObstacleBody<'a> {
    ir: &'a mut Ir,
    wheels: &'a mut Wheels,
    tick: &'a mut ControlTick,
    idle: bool,
    last: Option<Proximity>,
}

impl Sensor for ObstacleBody<'_> {
    type Observation = Proximity;
    type Error = IrError;
    #[inline(never)]
    fn sense(&mut self) -> Result<Proximity, IrError> {
        if self.idle {
            self.tick.restart();
            self.idle = false;
        }
        let seen = self.ir.read();
        self.last = seen.ok();
        seen
    }
}

impl Actuator for ObstacleBody<'_> {
    type Command = WheelSpeeds;
    type Error = DriveError;
    #[inline(never)]
    fn actuate(&mut self, speeds: WheelSpeeds) -> Result<(), DriveError> {
        let result = StepperWheels(self.wheels).actuate(speeds);
        board::feed(if result.is_ok() {
            LoopEvent::StepHealthy
        } else {
            LoopEvent::StepFailed
        });
        result
    }
    fn stop(&mut self) -> Result<(), DriveError> {
        self.idle = true;
        self.wheels.stop();
        Ok(())
    }
}

impl ControlClock for ObstacleBody<'_> {
    type Error = Infallible;
    fn wait_for_tick(&mut self) -> Result<(), Infallible> {
        self.tick.wait();
        Ok(())
    }
}

impl Arena for ObstacleBody<'_> {
    type Event = Collision;
    type Value = ();
    type Error = Infallible;

    /// Where the robot is; after a contact (the last reading of the trial before),
    /// backs off and turns away from it first.
    fn begin_trial(&mut self) -> Result<(), Infallible> {
        if let Some(at_contact) = self.last.take().filter(|p| p.contact) {
            self.recover(standalone::turn_away(&at_contact));
        }
        Ok(())
    }

    fn raw_value(&mut self, _: Collision) -> Result<(), Infallible> {
        Ok(())
    }
}

impl ObstacleBody<'_> {
    /// The recovery manoeuvres, blind, each control period a command and a healthy
    /// step for the watchdog; then the wheels stopped and the next step's period
    /// fresh.
    #[inline(never)]
    fn recover(&mut self, turn: Turn) {
        self.tick.restart();
        for m in standalone::recovery(turn) {
            let (Ok(left), Ok(right)) = (
                StepRate::from_surface_speed(m.left_cm_s),
                StepRate::from_surface_speed(m.right_cm_s),
            ) else {
                continue;
            };
            for _ in 0..m.ticks {
                self.wheels.set(left, right);
                board::feed(LoopEvent::StepHealthy);
                self.tick.wait();
            }
        }
        self.wheels.stop();
        self.idle = true;
    }
}

/// Waits with the wheels stopped until a reset, the watchdog fed (the robot is safe).
fn stay_stopped(wheels: &mut Wheels, tick: &mut ControlTick) -> ! {
    loop {
        wheels.stop();
        board::feed(LoopEvent::IdleWheelsStopped);
        tick.wait();
    }
}

/// The learner at boot: the store's snapshot, else fresh. Returns the lifetime seed.
#[inline(never)]
fn boot(store: &mut Store, learner: &mut Learner, log: &mut Log) -> u64 {
    let mut seed = 0;
    match store.load_in_place() {
        Ok(Some(bytes)) => {
            let len = bytes.len();
            match snapshot::restore::<9, 2, WINDOW, DefaultRng>(learner, &mut seed, bytes) {
                Ok(()) => {
                    log!(
                        log,
                        "store=resumed trials={} bytes={} seed={} expected_milli={}",
                        learner.trials(),
                        len,
                        seed,
                        milli(learner.expected_reward())
                    );
                    return seed;
                }
                Err(e) => log!(log, "store=refused reason={} bytes={}", e.name(), len),
            }
        }
        Ok(None) => log!(log, "store=empty"),
        Err(e) => log!(log, "store=error {:?}", e),
    }
    if learner
        .restart(Config::PAPER, &mut DefaultRng::lifetime_start(FRESH_SEED))
        .is_err()
    {
        log!(log, "learner=FAIL config=paper");
    }
    log!(log, "learner=fresh seed={}", FRESH_SEED);
    FRESH_SEED
}

/// Serialises the lifetime into the store's buffer and saves it in place.
#[inline(never)]
fn save_once(store: &mut Store, learner: &Learner, seed: u64) -> Result<usize, &'static str> {
    let len = snapshot::save::<9, 2, WINDOW, DefaultRng>(learner, seed, store.blob_buffer())
        .map_err(|_| "snapshot_too_large")?;
    store.save_in_place(len).map(|()| len).map_err(|e| match e {
        ssrl_store::StoreError::NotMounted => "not_mounted",
        ssrl_store::StoreError::VerifyFailed => "verify_failed",
        ssrl_store::StoreError::Flash(_) => "flash",
        _ => "store",
    })
}

/// Saves the lifetime (wheels stopped, the watchdog's long timeout meanwhile).
#[inline(never)]
fn save(store: &mut Store, learner: &Learner, seed: u64, log: &mut Log) -> bool {
    board::feed(LoopEvent::IdleWheelsStopped);
    let long = board::set_watchdog_timeout(SAVE_WATCHDOG_TIMEOUT_MS);
    let mut saved = save_once(store, learner, seed);
    if saved == Err("not_mounted") {
        // The boot's load failed on a flash error: read the region again, then save.
        let _ = store.load_in_place();
        saved = save_once(store, learner, seed);
    }
    let _ = board::set_watchdog_timeout(WATCHDOG_TIMEOUT_MS);
    match (saved, long) {
        (Ok(len), Ok(())) => log!(
            log,
            "save trials={} bytes={} ok=true",
            learner.trials(),
            len
        ),
        (Ok(len), Err(e)) => log!(
            log,
            "save trials={} bytes={} ok=true watchdog_long=FAIL {:?}",
            learner.trials(),
            len,
            e
        ),
        (Err(why), _) => log!(
            log,
            "save trials={} ok=false error={}",
            learner.trials(),
            why
        ),
    }
    saved.is_ok()
}

/// A value in thousandths, rounded toward 0 (NaN: 0): the log prints integers, so
/// the firmware carries no float formatting.
fn milli(x: f32) -> i32 {
    (x * 1000.0) as i32
}

/// Logs the learned means μ (inputs IR0 … IR7 and the bias, left wheel then right), in
/// thousandths.
fn log_mu(learner: &Learner, log: &mut Log) {
    use core::fmt::Write as _;
    let _ = log.write_str("mu_milli=");
    for (k, mu) in learner.mu().iter().enumerate() {
        let sep = if k == 0 { "" } else { "," };
        let _ = write!(log, "{}{}", sep, milli(*mu));
    }
    let _ = log.write_str("\r\n\0");
}

/// The IR calibration (the robot kept clear of obstacles), logged; false if refused.
#[inline(never)]
fn calibrate(ir: &mut Ir, tick: &mut ControlTick, log: &mut Log) -> bool {
    let calibration = ir.calibrate(epuck2::proximity::reading::CALIBRATION_SAMPLES, || {
        board::feed(LoopEvent::IdleWheelsStopped);
        tick.wait();
    });
    match calibration {
        Ok(c) => {
            let o = c.offsets();
            log!(
                log,
                "ir_calibration=ok offsets={},{},{},{},{},{},{},{}",
                o[0] as u32,
                o[1] as u32,
                o[2] as u32,
                o[3] as u32,
                o[4] as u32,
                o[5] as u32,
                o[6] as u32,
                o[7] as u32
            );
        }
        Err(e) => {
            log!(log, "ir_calibration=FAIL {:?} obstacle=stopped", e);
            return false;
        }
    }
    true
}

/// One trial through the control loop, kept out of line (one copy, and its size in the
/// symbol table for the budget).
#[inline(never)]
fn one_trial(
    task: &mut ObstacleTask,
    learner: &mut Learner,
    body: &mut ObstacleBody<'_>,
    rng: &mut DefaultRng,
) -> Result<ssrl_nostd::TrialOutcome<Collision, ()>, ssrl_nostd::RunError<ObstacleBody<'static>>> {
    ssrl_nostd::run_trial(task, &LIMITS, learner, body, rng)
}

/// Mode 4 (module docs): never returns.
pub fn run(
    ir: &mut Ir,
    wheels: &mut Wheels,
    tick: &mut ControlTick,
    flash: FLASH,
    log: &mut Log,
) -> ! {
    log!(
        log,
        "mode=obstacle window={} max_steps={} save_every={} calibrating=keep_clear",
        WINDOW,
        LIMITS.max_steps(),
        standalone::SAVE_EVERY
    );
    wheels.stop();
    if !calibrate(ir, tick, log) {
        stay_stopped(wheels, tick);
    }
    let (Some(scratch), Some(learner)) = (
        cortex_m::singleton!(: [u8; SCRATCH_LEN] = [0; SCRATCH_LEN]),
        cortex_m::singleton!(: Learner = Learner::blank()),
    ) else {
        log!(log, "obstacle=stopped statics_taken");
        stay_stopped(wheels, tick);
    };
    let mut store = match Store::new_blocking(
        Stm32f4Flash::new(flash, STORE_REGION),
        STORE_REGION,
        &mut scratch[..],
    ) {
        Ok(s) => s,
        Err(e) => {
            log!(log, "store=FAIL {:?} obstacle=stopped", e);
            stay_stopped(wheels, tick);
        }
    };
    let seed = boot(&mut store, learner, log);
    log_mu(learner, log);
    let mut saved_at = learner.trials();
    let mut failures = Failures::new();
    let mut task = ObstacleTask::EPUCK;
    let mut body = ObstacleBody {
        ir,
        wheels,
        tick,
        idle: true,
        last: None,
    };
    loop {
        let trial = learner.trials();
        let mut rng = DefaultRng::for_trial(seed, trial);
        let outcome = one_trial(&mut task, learner, &mut body, &mut rng);
        match outcome {
            Ok(o) => {
                failures.succeeded();
                log!(
                    log,
                    "trial={} reward_milli={} steps={} end={} expected_milli={} overruns={}",
                    trial,
                    milli(o.reward),
                    o.steps,
                    if o.reached.is_some() {
                        "contact"
                    } else {
                        "timeout"
                    },
                    milli(o.expected_reward.unwrap_or(f32::NAN)),
                    body.tick.overruns()
                );
            }
            Err(e) => {
                log!(log, "trial={} failed={:?}", trial, e);
                if failures.failed() {
                    log!(
                        log,
                        "obstacle=stopped failures_in_a_row={}",
                        failures.in_a_row()
                    );
                    // Keep what was learned since the last save before waiting.
                    if learner.trials() != saved_at {
                        body.wheels.stop();
                        save(&mut store, learner, seed, log);
                    }
                    stay_stopped(body.wheels, body.tick);
                }
                // A second's rest, wheels stopped, before the next try.
                for _ in 0..crate::tick::CONTROL_HZ {
                    board::feed(LoopEvent::IdleWheelsStopped);
                    body.tick.wait();
                }
            }
        }
        if standalone::save_due(learner.trials(), saved_at) {
            body.wheels.stop();
            save(&mut store, learner, seed, log);
            log_mu(learner, log);
            saved_at = learner.trials();
        }
    }
}
