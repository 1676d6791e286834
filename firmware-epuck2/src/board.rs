//! Boot checks: the clock tree the HAL programmed, read back from the registers and
//! compared with `epuck2::clocks` (which the host tests check against RM0090).

use epuck2::clocks::{self, PllConfig};
use stm32f4xx_hal::pac::{FLASH, RCC};
use stm32f4xx_hal::rcc::Clocks;

/// A register that does not hold what the clock plan says.
#[derive(Debug, PartialEq, Eq)]
pub enum ClockMismatch {
    /// The HAL's frozen clocks (SYSCLK, HCLK, PCLK1, PCLK2, Hz) differ from the plan.
    Frozen([u32; 4]),
    /// RCC_CR: HSE not bypassed, or HSE/PLL not ready.
    Oscillator {
        /// HSEBYP.
        bypass: bool,
        /// HSERDY.
        hse_ready: bool,
        /// PLLRDY.
        pll_ready: bool,
    },
    /// RCC_CFGR.SWS: the system clock is not the PLL (value read).
    Source(u8),
    /// RCC_PLLCFGR's M, N, P, Q (P as the divider) differ from `PllConfig::FIRMWARE`.
    Pll(PllConfig),
    /// FLASH_ACR.LATENCY differs from RM0090's wait states for 168 MHz at 3.0 V.
    FlashLatency {
        /// Read.
        found: u8,
        /// Wanted.
        wanted: u8,
    },
}

/// Checks the clock tree: HSE 24 MHz in bypass → PLL (M 12, N 168, P 2, Q 7) →
/// SYSCLK 168 MHz, 5 flash wait states, APB1 42 MHz, APB2 84 MHz.
pub fn check_clocks(frozen: &Clocks, rcc: &RCC, flash: &FLASH) -> Result<(), ClockMismatch> {
    let got = [
        frozen.sysclk().raw(),
        frozen.hclk().raw(),
        frozen.pclk1().raw(),
        frozen.pclk2().raw(),
    ];
    if got
        != [
            clocks::SYSCLK_HZ,
            clocks::HCLK_HZ,
            clocks::PCLK1_HZ,
            clocks::PCLK2_HZ,
        ]
    {
        return Err(ClockMismatch::Frozen(got));
    }
    let cr = rcc.cr().read();
    let (bypass, hse_ready, pll_ready) = (
        cr.hsebyp().bit_is_set(),
        cr.hserdy().bit_is_set(),
        cr.pllrdy().bit_is_set(),
    );
    if !(bypass && hse_ready && pll_ready) {
        return Err(ClockMismatch::Oscillator {
            bypass,
            hse_ready,
            pll_ready,
        });
    }
    let sws = rcc.cfgr().read().sws().bits();
    if sws != 0b10 {
        return Err(ClockMismatch::Source(sws));
    }
    let pll = rcc.pllcfgr().read();
    let found = PllConfig {
        m: u32::from(pll.pllm().bits()),
        n: u32::from(pll.plln().bits()),
        // PLLP encodes ÷2, ÷4, ÷6, ÷8 as 0–3.
        p: (u32::from(pll.pllp().bits()) + 1) * 2,
        q: u32::from(pll.pllq().bits()),
    };
    if found != PllConfig::FIRMWARE || !pll.pllsrc().bit_is_set() {
        return Err(ClockMismatch::Pll(found));
    }
    // Both constants are checked against RM0090 by epuck2's host tests.
    let wanted = clocks::flash_wait_states(clocks::HCLK_HZ, clocks::VDD_MV).unwrap_or(7);
    let latency = flash.acr().read().latency().bits();
    if latency != wanted {
        return Err(ClockMismatch::FlashLatency {
            found: latency,
            wanted,
        });
    }
    Ok(())
}

/// The pins GCtronic's board file drives at reset and this firmware otherwise leaves
/// floating, set to the same level (`VAL_GPIOx_MODER`/`VAL_GPIOx_ODR` in
/// `ChibiOS_ext/os/hal/boards/epuck2/board.h`, e-puck2/e-puck2_main-processor): push-pull
/// outputs at
///
/// | pin | what | level |
/// |---|---|---|
/// | PD5, PD6, PD10, PD11 | LED1, LED3, LED5, LED7 (red, active low: `set_led` in `src/leds.c` clears the pad to light one) | high: off |
/// | PB2, PD14 | body LED, front LED (active high) | low: off |
/// | PB12, PB14, PE2, PE3 | PULSE_0–3, the IR emitters' drive (returned, [`IrPulses`]) | low: off |
/// | PD7 | AUDIO_PWR, the amplifier's enable | low: off |
/// | PA15, PB10, PD12 | SPI1 chip-selects of the ESP32 and the two encoders' ports | high: deselected |
///
/// PA15 leaves its reset function (JTDI, AF0): SWD, on PA13/PA14, is unaffected.
#[allow(
    clippy::too_many_arguments,
    reason = "one argument per pin, named as board.h"
)]
pub fn safe_pins(
    led1: stm32f4xx_hal::gpio::PD5,
    led3: stm32f4xx_hal::gpio::PD6,
    led5: stm32f4xx_hal::gpio::PD10,
    led7: stm32f4xx_hal::gpio::PD11,
    body: stm32f4xx_hal::gpio::PB2,
    front: stm32f4xx_hal::gpio::PD14,
    pulses: (
        stm32f4xx_hal::gpio::PB12,
        stm32f4xx_hal::gpio::PB14,
        stm32f4xx_hal::gpio::PE2,
        stm32f4xx_hal::gpio::PE3,
    ),
    audio_pwr: stm32f4xx_hal::gpio::PD7,
    cs: (
        stm32f4xx_hal::gpio::PA15<stm32f4xx_hal::gpio::Alternate<0>>,
        stm32f4xx_hal::gpio::PB10,
        stm32f4xx_hal::gpio::PD12,
    ),
) -> IrPulses {
    use stm32f4xx_hal::gpio::PinState::{High, Low};
    let _ = body.into_push_pull_output_in_state(Low);
    let _ = front.into_push_pull_output_in_state(Low);
    let ir_pulses = [
        pulses.0.into_push_pull_output_in_state(Low).erase(),
        pulses.1.into_push_pull_output_in_state(Low).erase(),
        pulses.2.into_push_pull_output_in_state(Low).erase(),
        pulses.3.into_push_pull_output_in_state(Low).erase(),
    ];
    let _ = audio_pwr.into_push_pull_output_in_state(Low);
    let _ = cs.0.into_push_pull_output_in_state(High);
    let _ = cs.1.into_push_pull_output_in_state(High);
    let _ = cs.2.into_push_pull_output_in_state(High);
    let _ = led1.into_push_pull_output_in_state(High);
    let _ = led3.into_push_pull_output_in_state(High);
    let _ = led5.into_push_pull_output_in_state(High);
    let _ = led7.into_push_pull_output_in_state(High);
    ir_pulses
}

/// PULSE_0 … PULSE_3 (PB12, PB14, PE2, PE3) as push-pull outputs, low: returned by
/// [`safe_pins`] for the IR driver (mode 4); the other modes drop them, and an output
/// keeps its level when its handle is dropped.
pub type IrPulses = [stm32f4xx_hal::gpio::AnyPin<stm32f4xx_hal::gpio::Output>; 4];

/// The independent watchdog (IWDG), started with `epuck2::safety`'s registers and fed
/// only through [`feed`] with an event the policy accepts.
pub struct Watchdog;

impl Watchdog {
    /// Starts the IWDG at `epuck2::safety::WATCHDOG_TIMEOUT_MS` (it cannot be stopped
    /// until reset), and freezes it while a debugger halts the core (DBGMCU_APB1_FZ).
    pub fn start(
        iwdg: stm32f4xx_hal::pac::IWDG,
        dbgmcu: &stm32f4xx_hal::pac::DBGMCU,
    ) -> Result<Watchdog, epuck2::safety::WatchdogError> {
        let setup = epuck2::safety::IwdgSetup::for_timeout_ms(epuck2::safety::WATCHDOG_TIMEOUT_MS)?;
        dbgmcu.apb1_fz().modify(|_, w| w.dbg_iwdg_stop().set_bit());
        // ST's order (`HAL_IWDG_Init`, STM32CubeF4): start first (0xCCCC, which also
        // starts the LSI), then unlock PR/RLR (0x5555), write them, wait until PVU and
        // RVU clear (they need the LSI: up to 5 of its cycles, bounded here at 1 ms of
        // CPU cycles), then reload (0xAAAA). RM0090 §21.3.
        iwdg.kr().write(|w| w.key().start());
        iwdg.kr().write(|w| w.key().unlock());
        iwdg.pr().write(|w| w.pr().set(setup.pr));
        iwdg.rlr().write(|w| w.rl().set(setup.rlr));
        let t = cortex_m::peripheral::DWT::cycle_count();
        while iwdg.sr().read().bits() != 0
            && cortex_m::peripheral::DWT::cycle_count().wrapping_sub(t)
                < epuck2::clocks::SYSCLK_HZ / 1000
        {}
        iwdg.kr().write(|w| w.key().feed());
        Ok(Watchdog)
    }
}

/// Feeds the watchdog if `event` is one `epuck2::safety::feeds_watchdog` accepts.
/// Callable from anywhere (the control loop, the link's idle wait): the reload key is a
/// single write with no other effect.
pub fn feed(event: epuck2::safety::LoopEvent) {
    if epuck2::safety::feeds_watchdog(event) {
        // SAFETY: IWDG_KR is write-only; writing 0xAAAA only reloads the counter, and
        // it is the only register touched after `Watchdog::start`, so no owner's state
        // can be broken by the write.
        let iwdg = unsafe { stm32f4xx_hal::pac::IWDG::steal() };
        iwdg.kr().write(|w| w.key().feed());
    }
}

/// Sets the running watchdog's timeout to `timeout_ms` and reloads it: the long
/// `epuck2::safety::SAVE_WATCHDOG_TIMEOUT_MS` around a flash save (the CPU stalls
/// while its flash bank erases, and nothing can feed the watchdog), the loop's
/// `WATCHDOG_TIMEOUT_MS` after. Call it with the wheels stopped. RM0090 §21.3: PR and
/// RLR are writable after the 0x5555 key while the IWDG runs; their new values take
/// effect once PVU and RVU clear (waited for up to 1 ms of CPU cycles, as at start),
/// and the reload (0xAAAA) loads the counter from the new RLR.
pub fn set_watchdog_timeout(timeout_ms: u32) -> Result<(), epuck2::safety::WatchdogError> {
    let setup = epuck2::safety::IwdgSetup::for_timeout_ms(timeout_ms)?;
    // SAFETY: the IWDG is only ever written here, in `Watchdog::start` and in `feed`,
    // all from the single-threaded main loop (no interrupt touches it), so nothing
    // else is mid-sequence with its keys.
    let iwdg = unsafe { stm32f4xx_hal::pac::IWDG::steal() };
    iwdg.kr().write(|w| w.key().feed());
    iwdg.kr().write(|w| w.key().unlock());
    iwdg.pr().write(|w| w.pr().set(setup.pr));
    iwdg.rlr().write(|w| w.rl().set(setup.rlr));
    let t = cortex_m::peripheral::DWT::cycle_count();
    while iwdg.sr().read().bits() != 0
        && cortex_m::peripheral::DWT::cycle_count().wrapping_sub(t)
            < epuck2::clocks::SYSCLK_HZ / 1000
    {}
    iwdg.kr().write(|w| w.key().feed());
    Ok(())
}

/// DBGMCU_IDCODE: the chip's DEV_ID and REV_ID (RM0090 §38.6.1).
pub fn idcode(dbgmcu: &stm32f4xx_hal::pac::DBGMCU) -> u32 {
    dbgmcu.idcode().read().bits()
}

/// What reset the chip last, from RCC_CSR's flags (RM0090 §7.3.21), then clears them
/// (RMVF) so the next boot reports its own: `iwdg` (the watchdog: the control loop
/// stalled), `wwdg`, `software` (GDB's `kill`, a reset request), `brown_out`,
/// `power_on`, `pin` (the reset button, the programmer), `low_power`, or `unknown`.
pub fn reset_cause(rcc: &stm32f4xx_hal::pac::RCC) -> &'static str {
    let csr = rcc.csr().read();
    // Most specific first: a power-on also sets PINRSTF and BORRSTF.
    let cause = if csr.wdgrstf().bit_is_set() {
        "iwdg"
    } else if csr.wwdgrstf().bit_is_set() {
        "wwdg"
    } else if csr.lpwrrstf().bit_is_set() {
        "low_power"
    } else if csr.sftrstf().bit_is_set() {
        "software"
    } else if csr.porrstf().bit_is_set() {
        "power_on"
    } else if csr.borrstf().bit_is_set() {
        "brown_out"
    } else if csr.padrstf().bit_is_set() {
        "pin"
    } else {
        "unknown"
    };
    rcc.csr().modify(|_, w| w.rmvf().set_bit());
    cause
}
