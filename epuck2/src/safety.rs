//! What stops the wheels when the firmware stops working: the independent watchdog
//! (IWDG), its feeding policy, and the dead-man that stops the motors when no control
//! step (or, in operator mode, no message from the operator) has come for a bounded
//! time.
//!
//! | fact | value | source |
//! |---|---|---|
//! | IWDG clock | the LSI, 32 kHz typical, 17–47 kHz over parts and temperature | RM0090 §21.3 (IWDG), the STM32F407 datasheet (DS8626), "LSI oscillator characteristics" |
//! | prescaler | PR 0–6: ÷4, ÷8 … ÷256 | RM0090 §21.4.2 (IWDG_PR) |
//! | reload | 12 bits, 0–4095; timeout = (RL + 1) × divider / f_LSI | RM0090, IWDG_RLR and its timeout table |
//!
//! GCtronic's e-puck2 firmware (e-puck2/e-puck2_main-processor) starts no watchdog:
//! these bounds are this firmware's own.
//!
//! ## The two guards
//!
//! - **The watchdog** resets the chip (and so releases every coil: the motor pins float
//!   back to inputs, then the start-up drives them low) when the control loop has not
//!   fed it for [`WATCHDOG_TIMEOUT_MS`]. [`feeds_watchdog`] is the policy: only a
//!   healthy control step feeds it, or the loop's idle wait while both wheels are
//!   stopped (between trials, waiting for the operator: the robot is safe, and the
//!   IWDG, once started, cannot be stopped).
//! - **The dead-man** ([`DeadMan`]) runs where the motors are stepped (the step
//!   interrupt): when the control loop has not commanded the wheels for its bound, the
//!   interrupt stops them itself, without waiting for a reset. In operator mode a
//!   second one counts control steps since the operator's last message.

/// The IWDG's clock, Hz: the LSI's typical frequency (DS8626, LSI oscillator characteristics: 17–47 kHz).
pub const LSI_TYPICAL_HZ: u32 = 32_000;
/// The LSI's lowest frequency over parts and temperature (DS8626).
pub const LSI_MIN_HZ: u32 = 17_000;
/// The LSI's highest frequency (DS8626).
pub const LSI_MAX_HZ: u32 = 47_000;

/// The watchdog's nominal timeout, ms: at the LSI's fastest (47 kHz) it fires after
/// 340 ms, still more than the camera's 250 ms capture timeout plus a control period
/// (33.3 ms), so a single failed capture does not reset the robot; at its slowest
/// (17 kHz) after 941 ms.
pub const WATCHDOG_TIMEOUT_MS: u32 = 500;

/// The longest erase of one 128 KiB flash sector, ms: 4 s at ×8 parallelism
/// (DS8626, "Flash memory programming", t_ERASE128KB max; ssrl-store's README quotes
/// the same 2–4 s). The CPU stalls while its own flash bank erases, so nothing feeds
/// the watchdog meanwhile.
pub const SECTOR_ERASE_MAX_MS: u32 = 4_000;

/// The watchdog's timeout while the firmware saves a snapshot to flash, ms: a save
/// erases at most two sectors (ssrl-store: the target half before its first write of a
/// boot, and once more to retry a frame that did not read back), 8 s, and at the LSI's
/// fastest (47 kHz) 16 s nominal fires after 10.9 s. The firmware sets it, with the
/// wheels stopped, just before a save and puts [`WATCHDOG_TIMEOUT_MS`] back just
/// after.
pub const SAVE_WATCHDOG_TIMEOUT_MS: u32 = 16_000;

/// IWDG register values for a timeout.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct IwdgSetup {
    /// IWDG_PR: the divider is 4 << pr.
    pub pr: u8,
    /// IWDG_RLR (12 bits).
    pub rlr: u16,
}

/// Why a watchdog timeout cannot be set.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum WatchdogError {
    /// Shorter than one count of the fastest prescaler (÷4 at 32 kHz: 125 µs).
    TooShort,
    /// Longer than the IWDG can count (÷256 × 4096 at 32 kHz: 32,768 ms).
    TooLong,
}

impl IwdgSetup {
    /// The smallest prescaler that reaches `timeout_ms` at [`LSI_TYPICAL_HZ`] (the
    /// finest reload step), and the reload that comes closest without exceeding it.
    pub const fn for_timeout_ms(timeout_ms: u32) -> Result<IwdgSetup, WatchdogError> {
        if timeout_ms > 32_768 {
            return Err(WatchdogError::TooLong);
        }
        // Counts of the LSI in the timeout: ≤ 32,768 × 32 = 1,048,576, fits a u32.
        let lsi_counts = timeout_ms * (LSI_TYPICAL_HZ / 1000);
        let mut pr = 0u8;
        while pr <= 6 {
            let divider = 4u32 << pr;
            let counts = lsi_counts / divider;
            if counts == 0 {
                return Err(WatchdogError::TooShort);
            }
            if counts <= 4096 {
                return Ok(IwdgSetup {
                    pr,
                    rlr: (counts - 1) as u16,
                });
            }
            pr += 1;
        }
        Err(WatchdogError::TooLong)
    }

    /// The timeout these registers give at an LSI of `lsi_hz`, in µs.
    pub const fn timeout_us(&self, lsi_hz: u32) -> u64 {
        let divider = 4u64 << self.pr;
        (self.rlr as u64 + 1) * divider * 1_000_000 / if lsi_hz == 0 { 1 } else { lsi_hz as u64 }
    }
}

/// What the control loop has just done, for the watchdog's policy.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum LoopEvent {
    /// A control step finished: sensed, decided, commanded the wheels, no error.
    StepHealthy,
    /// A control step failed (a capture error, a refused command).
    StepFailed,
    /// The loop is waiting (for the operator, the link) with both wheels stopped.
    IdleWheelsStopped,
    /// The loop is waiting while a wheel still has a non-zero rate.
    IdleWheelsRunning,
}

/// Whether `event` feeds the watchdog: a healthy step, or an idle wait with the wheels
/// stopped. A failed step or a wait with the wheels turning does not, so a loop that
/// keeps failing, or hangs with the motors on, is reset.
pub const fn feeds_watchdog(event: LoopEvent) -> bool {
    matches!(event, LoopEvent::StepHealthy | LoopEvent::IdleWheelsStopped)
}

/// What the dead-man says on a tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Verdict {
    /// The last kick is at most the bound old: the wheels may keep their rates.
    Alive,
    /// The bound has just been passed: stop the wheels (counted once per stall).
    Tripped,
    /// Still no kick since the trip: keep the wheels stopped.
    Stopped,
}

/// A dead-man switch over a free-running tick counter (wrapping `u32`) and a kick
/// counter (wrapping `u32`, incremented by whoever proves the loop is alive). It is
/// alive while the last kick is at most `bound` ticks old, and trips on the first
/// tick after that, until the next kick.
///
/// The kick is observed as a change of the kick counter, so the watcher (an interrupt)
/// and the kicker (the control loop) share nothing but two counters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct DeadMan {
    bound: u32,
    kicks_seen: u32,
    kicked_at: u32,
    tripped: bool,
    trips: u32,
}

/// Why a dead-man bound was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum DeadManError {
    /// Zero (it would trip on every tick) or 2³¹ ticks or more (wrapping arithmetic
    /// could no longer tell old from new).
    Bound,
}

impl DeadMan {
    /// A dead-man of `bound` ticks, counting from tick `now` with kick counter `kicks`.
    pub const fn new(bound: u32, now: u32, kicks: u32) -> Result<DeadMan, DeadManError> {
        if bound == 0 || bound >= 1 << 31 {
            return Err(DeadManError::Bound);
        }
        Ok(DeadMan {
            bound,
            kicks_seen: kicks,
            kicked_at: now,
            tripped: false,
            trips: 0,
        })
    }

    /// One tick of the watcher at tick count `now`, the kicker's counter at `kicks`.
    pub fn on_tick(&mut self, now: u32, kicks: u32) -> Verdict {
        if kicks != self.kicks_seen {
            self.kicks_seen = kicks;
            self.kicked_at = now;
            self.tripped = false;
        }
        if now.wrapping_sub(self.kicked_at) <= self.bound {
            Verdict::Alive
        } else if self.tripped {
            Verdict::Stopped
        } else {
            self.tripped = true;
            self.trips = self.trips.saturating_add(1);
            Verdict::Tripped
        }
    }

    /// Nothing to guard on this tick (both wheels already stopped): counts as a kick,
    /// so a stall is measured from the first tick the wheels are commanded to move
    /// and a loop that legitimately idles with the wheels stopped never trips.
    pub fn rest(&mut self, now: u32, kicks: u32) {
        self.kicks_seen = kicks;
        self.kicked_at = now;
        self.tripped = false;
    }

    /// Stalls caught so far.
    pub const fn trips(&self) -> u32 {
        self.trips
    }

    /// The bound, in ticks.
    pub const fn bound(&self) -> u32 {
        self.bound
    }
}

/// The step interrupt's dead-man bound, in 50 kHz ticks: three control periods
/// (100 ms, 5,000 ticks). A healthy loop commands the wheels every 33.3 ms; a loop
/// stalled for three periods has its wheels stopped by the interrupt itself.
pub const STEP_DEADMAN_TICKS: u32 = 5_000;

/// The operator-mode bound, in control steps: the longest trial (1,000 steps, the
/// paper's limit) plus 100 steps. The robot hears from the operator before every
/// trial; a trial that drives longer than this without one has lost its operator.
pub const OPERATOR_DEADMAN_STEPS: u32 = 1_100;
