//! The control tick: TIM2 (32-bit) wraps every control period (1/30 s) exactly; the loop
//! waits for its update flag.

use epuck2::clocks::{ClockError, TIMCLK1_HZ, TimerPeriod};
use stm32f4xx_hal::pac::TIM2;
use stm32f4xx_hal::rcc::{Enable, Rcc, Reset};

/// The control loop's rate, Hz: Enki's control period, 1/30 s, which is the
/// simulator's default time step once issue 9 (branch `enki`) lands; until then
/// sim-host's `Body::CALIBRATED.time_step` is 0.1 s.
///
/// **The robot's period must equal the simulator's** for a policy (a learner
/// snapshot) carried from the simulator to the robot: the learned weights map a
/// camera line to wheel speeds held for one period, so on a robot whose period
/// differs every step drives a different distance than it did in training. A
/// lifetime learned from scratch on the robot runs at any period.
pub const CONTROL_HZ: u32 = 30;

/// The control period's timer.
pub struct ControlTick {
    tim: TIM2,
    overruns: u32,
}

impl ControlTick {
    /// Starts TIM2 at [`CONTROL_HZ`] with the exact registers `TimerPeriod` computes
    /// (PSC 0, ARR 2,799,999 at TIM2's 84 MHz: APB1 at 42 MHz
    /// with prescaler 4, so the timer clock is doubled, RM0090 §6.2).
    pub fn start(tim: TIM2, rcc: &mut Rcc) -> Result<ControlTick, ClockError> {
        let period = TimerPeriod::exact(TIMCLK1_HZ, CONTROL_HZ, 32)?;
        TIM2::enable(rcc);
        TIM2::reset(rcc);
        tim.psc().write(|w| w.psc().set(period.psc));
        tim.arr().write(|w| w.arr().set(period.arr));
        tim.egr().write(|w| w.ug().set_bit());
        tim.sr().modify(|_, w| w.uif().clear_bit());
        tim.cr1().modify(|_, w| w.cen().set_bit());
        Ok(ControlTick { tim, overruns: 0 })
    }

    /// Returns at the start of the next control period. A period that was already
    /// over when called (the step took longer than the 33.3 ms period) counts as an overrun and
    /// returns at once, so the loop catches up instead of drifting.
    pub fn wait(&mut self) {
        if self.tim.sr().read().uif().bit_is_set() {
            self.overruns = self.overruns.saturating_add(1);
        } else {
            while self.tim.sr().read().uif().bit_is_clear() {}
        }
        self.tim.sr().modify(|_, w| w.uif().clear_bit());
    }

    /// Starts a fresh period now (the counter from 0, the flag clear): a trial's first
    /// step after a wait for the operator gets a whole period, not the remains of a
    /// long-expired one, and that wait is no overrun.
    pub fn restart(&mut self) {
        self.tim.egr().write(|w| w.ug().set_bit());
        self.tim.sr().modify(|_, w| w.uif().clear_bit());
    }

    /// Periods that were over before the loop waited for them.
    pub fn overruns(&self) -> u32 {
        self.overruns
    }
}
