//! The clock tree against RM0090's limits and hand-computed dividers.

use epuck2::clocks::{
    self, ClockError, PllConfig, PllOutputs, TimerPeriod, flash_wait_states, timer_clock, usart_brr,
};

#[test]
fn both_pll_settings_give_168_mhz_and_48_mhz_from_the_24_mhz_hse() {
    assert_eq!(
        PllConfig::FIRMWARE.check(clocks::HSE_HZ),
        Ok(PllOutputs {
            vco_in_hz: 2_000_000,
            vco_out_hz: 336_000_000,
            sysclk_hz: 168_000_000,
            pll48_hz: 48_000_000,
        })
    );
    let gctronic = PllConfig::GCTRONIC.check(clocks::HSE_HZ).unwrap();
    assert_eq!(
        (gctronic.vco_in_hz, gctronic.sysclk_hz, gctronic.pll48_hz),
        (1_000_000, 168_000_000, 48_000_000)
    );
}

#[test]
fn pll_settings_outside_rm0090_are_refused_with_the_broken_limit() {
    let base = PllConfig::FIRMWARE;
    let hse = clocks::HSE_HZ;
    assert_eq!(
        PllConfig { m: 1, ..base }.check(hse),
        Err(ClockError::PllM(1))
    );
    assert_eq!(
        PllConfig { m: 8, ..base }.check(hse),
        Err(ClockError::VcoInput(3_000_000))
    );
    assert_eq!(
        PllConfig { n: 49, ..base }.check(hse),
        Err(ClockError::PllN(49))
    );
    assert_eq!(
        PllConfig { n: 300, ..base }.check(hse),
        Err(ClockError::VcoOutput(600_000_000))
    );
    assert_eq!(
        PllConfig { p: 3, ..base }.check(hse),
        Err(ClockError::PllP(3))
    );
    assert_eq!(
        PllConfig { q: 1, ..base }.check(hse),
        Err(ClockError::PllQ(1))
    );
    // 2 MHz × 180 = 360 MHz VCO, / 2 = 180 MHz: over the F407's 168 MHz.
    assert_eq!(
        PllConfig { n: 180, ..base }.check(hse),
        Err(ClockError::Sysclk(180_000_000))
    );
}

#[test]
fn flash_wait_states_follow_rm0090_table_10() {
    // (HCLK MHz, VDD mV, wait states).
    for (mhz, mv, ws) in [
        (168, 3000, 5),
        (150, 3000, 4),
        (151, 3300, 5),
        (30, 2700, 0),
        (31, 3600, 1),
        (168, 2400, 6),
        (168, 2100, 7),
        (160, 1800, 7),
        (16, 1800, 0),
    ] {
        assert_eq!(
            flash_wait_states(mhz * 1_000_000, mv),
            Ok(ws),
            "{mhz} MHz at {mv} mV"
        );
    }
    for (hz, mv) in [
        (169_000_000, 3000),
        (161_000_000, 2000),
        (16_000_000, 1700),
        (0, 3000),
        (8_000_000, 3700),
    ] {
        assert!(flash_wait_states(hz, mv).is_err(), "{hz} Hz at {mv} mV");
    }
}

#[test]
fn timer_clocks_double_behind_a_divided_apb() {
    assert_eq!(clocks::TIMCLK1_HZ, 84_000_000);
    assert_eq!(clocks::TIMCLK2_HZ, 168_000_000);
    assert_eq!(timer_clock(84_000_000, 1), 84_000_000);
}

#[test]
fn timer_periods_are_exact_with_the_smallest_prescaler() {
    let t = |clock, rate, bits| TimerPeriod::exact(clock, rate, bits);
    // Stepper tick, 50 kHz from 84 MHz.
    assert_eq!(
        t(84_000_000, 50_000, 16),
        Ok(TimerPeriod { psc: 0, arr: 1679 })
    );
    // Control tick, 30 Hz (Enki's 1/30 s period) on the 32-bit TIM2: TIM2 is on
    // APB1 (42 MHz, prescaler 4), so its clock is doubled to 84 MHz, and 84 MHz / 30
    // = 2 800 000 counts, exactly.
    assert_eq!(
        t(clocks::TIMCLK1_HZ, 30, 32),
        Ok(TimerPeriod {
            psc: 0,
            arr: 2_799_999
        })
    );
    assert_eq!(
        TimerPeriod {
            psc: 0,
            arr: 2_799_999
        }
        .rate_hz(clocks::TIMCLK1_HZ),
        30
    );
    // 30 Hz on a 16-bit timer: 2.8 M counts need a divider ≥ 43; the first that
    // divides 2 800 000 = 2⁷·5⁵·7 is 50.
    assert_eq!(
        t(84_000_000, 30, 16),
        Ok(TimerPeriod {
            psc: 49,
            arr: 55_999
        })
    );
    // The former 10 Hz tick, 32 bits.
    assert_eq!(
        t(84_000_000, 10, 32),
        Ok(TimerPeriod {
            psc: 0,
            arr: 8_399_999
        })
    );
    // 10 Hz on a 16-bit timer: 8.4 M counts need a divider ≥ 129; the first that
    // divides 8 400 000 = 2⁶·3·5⁵·7 is 140.
    assert_eq!(
        t(84_000_000, 10, 16),
        Ok(TimerPeriod {
            psc: 139,
            arr: 59_999
        })
    );
    // Camera clock, 21 MHz from 84 MHz.
    assert_eq!(
        t(84_000_000, 21_000_000, 16),
        Ok(TimerPeriod { psc: 0, arr: 3 })
    );
    assert_eq!(
        TimerPeriod {
            psc: 139,
            arr: 59_999
        }
        .rate_hz(84_000_000),
        10
    );
    // Zero rate, inexact division, an odd counter width, a prime count too long for 16 bits.
    for (clock, rate, bits) in [
        (84_000_000, 0, 16),
        (84_000_000, 11, 32),
        (84_000_000, 50_000, 8),
        (4_294_967_291, 1, 16),
    ] {
        assert!(
            t(clock, rate, bits).is_err(),
            "{clock} / {rate} on {bits} bits"
        );
    }
}

#[test]
fn the_uart_divider_for_115200_baud_is_within_a_fifth_of_a_percent() {
    let (brr, baud) = usart_brr(clocks::PCLK1_HZ, 115_200).unwrap();
    assert_eq!(brr, 365);
    assert!((f64::from(baud) / 115_200.0 - 1.0).abs() < 0.002);
    assert_eq!(usart_brr(clocks::PCLK1_HZ, 0), None);
    assert_eq!(usart_brr(1_000, 115_200), None);
}
