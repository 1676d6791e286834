//! The eight infrared proximity sensors: which pins and ADC channels they are on,
//! when their emitters are pulsed and sampled, how a reflection is told from ambient
//! light, and how it becomes the obstacle task's normalised reading
//! ([`ssrl_nostd::obstacle::Proximity`]).
//!
//! Facts from GCtronic's firmware, e-puck2/e-puck2_main-processor (read, not copied):
//!
//! | fact | value | source |
//! |---|---|---|
//! | sensor order | IR0 front right, clockwise seen from above, to IR7 front left (the task's order) | `src/sensors/proximity.c`, the comment above `adcgrpcfg2.sqr3` ("starting from front-right sensor and turning clock wise") |
//! | ADC inputs | IR0 PC2 = IN12, IR1 PC3 = IN13, IR2 PC4 = IN14, IR3 PC5 = IN15, IR4 PB1 = IN9, IR5 PB0 = IN8, IR6 PC0 = IN10, IR7 PC1 = IN11 ([`ADC_CHANNELS`], [`SENSOR_PINS`]) | `proximity.c`, the same comment and the `ADC_SQRx_SQn_N` values; the pins as analog inputs in `ChibiOS_ext/os/hal/boards/epuck2/board.h` (`GPIOC_IR0_AN` 2 … `GPIOB_IR4_AN` 1, `PIN_MODE_ANALOG`) |
//! | ADC | one ADC for all eight (IN8–IN15 are on ADC1 and ADC2): `proximity_start` starts `ADCD1` (the comment says ADC2); 112-cycle sampling; ADC clock PCLK2 / 8 = 10.5 MHz, so one conversion takes (112 + 12) / 10.5 MHz ≈ 11.8 µs ([`conversion_ns`]) | `proximity.c`: `proximity_start`, `PROXIMITY_ADC_SAMPLE_TIME`, the timing comment at the top; `src/mcuconf.h`: `STM32_ADC_ADCPRE ADC_CCR_ADCPRE_DIV8` |
//! | emitters | four pulse lines, each lighting two opposite sensors: PULSE_0 PB12 → IR0 + IR4, PULSE_1 PB14 → IR1 + IR5, PULSE_2 PE2 → IR2 + IR6, PULSE_3 PE3 → IR3 + IR7 ([`PULSE_PINS`], [`PULSE_SENSORS`]); push-pull outputs, low (off) at reset | `proximity.c`: the pairing comment at the top and `pwm_reset_cb` (which pad it sets before which pair's reflected sample); `board.h`: `GPIOB_PULSE_0` 12, `GPIOB_PULSE_1` 14, `GPIOE_PULSE_2` 2, `GPIOE_PULSE_3` 3, `PIN_MODE_OUTPUT`, `PIN_ODR_LOW` |
//! | timing | a pulse lasts 300 µs ([`PULSE_US`]); the LED-on sample is taken 260 µs into it ([`SETTLE_US`]), early enough for both channels of the pair to convert while it is still on; the emitter's duty cycle must stay below 0.071 ([`MAX_DUTY_PERMILLE`]) | `proximity.c`: `FAST_TCRT1000_DC` (0.24 of the 1.25 ms period), `FAST_ON_MEASUREMENT_POS` (0.208), the comment "Max duty cycle is 0.071, 2x safety margin" |
//! | ambient subtraction | a pair is sampled once with its pulse off (ambient) and once with it on (reflected); reflected light *lowers* the count, so the reflection is ambient − reflected, and 0 when the LED-on count is the higher | `proximity.c`, `proximity_thd`: `delta[i] = ambient[i] - reflected[i]`, 0 if `reflected[i] > ambient[i]` |
//! | calibration | at start-up, with nothing near, the mean of 100 reflections of each sensor is stored; a calibrated reading is the reflection minus it, at least 0 | `proximity.c`: `calibrate_ir`, the `calibrationInProgress` branch of `proximity_thd` (100 samples, `calibrationSum[i]/100`), `get_calibrated_prox`; `src/main.c` calls `calibrate_ir()` before its selector loop |
//! | thresholds | GCtronic treats a calibrated reading below 5 as noise (`NOISE_THR`), and above 1000 as "an obstacle in front" | `src/behaviors.c` (`NOISE_THR 5`); `src/main.c`, selector position 2 (`prox_thr = 1000`) |
//!
//! ## How this firmware pulses and samples (its choices)
//!
//! GCtronic's firmware runs the sequence from TIM2's PWM: one pair per 1.25 ms
//! period, ambient in one period and reflected in the next, the ADC triggered by the
//! timer's second channel. This firmware's TIM2 is the control tick, and a reading is
//! needed once per control step (30 Hz), so the sequence runs in software at the start
//! of a step ([`scan::SCAN`]): for each pair, both ambient samples with all emitters
//! off, then its emitter on, a [`SETTLE_US`] wait, both reflected samples, its emitter
//! off. Ambient and reflected are then ~0.3 ms apart instead of 1.25 ms (less room
//! for a changing ambient light), a pulse lasts ~284 µs (260 µs + two conversions),
//! and at 30 scans a second an emitter's duty cycle is under 1 %, far below 7.1 %.
//!
//! ## From ADC counts to the task's reading (a choice, to be calibrated on hardware)
//!
//! The simulator's reading is Enki's raw value in [0, 3731] divided by 3731 and
//! clamped (`ssrl-proximity`, `sensor::normalise`; 3731 is Enki's maximum response, at
//! and below 0.3 cm). Enki's e-puck model was fitted to the e-puck's own readings, and
//! the e-puck2 has the same TCRT1000 sensors behind a 12-bit ADC, so the default here
//! takes **one ADC count of calibrated reflection as one Enki unit**:
//! `reading = min(calibrated / 3731, 1)` ([`reading::Normalisation::EPUCK2`]). That is
//! an assumption nobody has checked on a robot: the counts a given robot reads touching
//! a wall depend on its sensors, the surface and the light. `full_scale` (the counts
//! that read 1) is the knob to set from measurements.
//!
//! **Contact** (what ends a trial on the robot; the simulator's is its body touching):
//! any reading at or above [`reading::CONTACT_THRESHOLD`] = 0.9. Under Enki's response
//! 0.9 is a sensor ~0.56 cm from a surface, and a front sensor sits ~0.2 cm inside the
//! body's 3.7 cm radius, so the robot is within ~0.4 cm of touching (GCtronic's
//! "obstacle in front", 1000 counts, is 0.27 here: ~1.6 cm). A choice, like the scale.
//!
//! ## What is refused (typed errors, never a learner input)
//!
//! [`error::ReadingError`]: a sample beyond the 12-bit range; an ambient sample at 0
//! (the phototransistor saturated by ambient light: the pulse cannot show); a reflected
//! sample at 0 unless its reflection is already past full scale (then the reading is 1,
//! as the simulator's clamp); a reflected count above the ambient one by more than the
//! tolerance (GCtronic clamps any such case to 0; here only a difference within noise
//! is, a larger one is a fault: a changing light, a swapped pin); a sample missing from
//! a scan, or taken twice. [`reading::CalibrationError`]: a non-finite, negative or
//! too-high offset (something was in range while calibrating).
//!
//! | module | what |
//! |---|---|
//! | [`error`] | [`ReadingError`](error::ReadingError), shared by the two below |
//! | [`scan`] | the pulse/sample sequence, and a scan's record of its sixteen samples |
//! | [`reading`] | ambient subtraction, calibration, normalisation, contact |
//! | [`driver`] | the sequence over an ADC trait of this crate, embedded-hal `OutputPin`s and `DelayNs` |

pub mod driver;
pub mod error;
pub mod reading;
pub mod scan;

use ssrl_nostd::obstacle::PROXIMITY_SENSORS;

/// The eight sensors, IR0 … IR7.
pub const SENSORS: usize = PROXIMITY_SENSORS;

/// The four emitter pulse lines, PULSE_0 … PULSE_3.
pub const PULSES: usize = 4;

/// The ADC input of IR0 … IR7 (`proximity.c`, comment above `adcgrpcfg2.sqr3`).
pub const ADC_CHANNELS: [u8; SENSORS] = [12, 13, 14, 15, 9, 8, 10, 11];

/// A GPIO pin, as board.h names it: port letter and pin number.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct PinName {
    /// The port, `'A'` … `'E'`.
    pub port: char,
    /// The pin, 0–15.
    pub pin: u8,
}

const fn pin(port: char, pin: u8) -> PinName {
    PinName { port, pin }
}

/// The analog pin of IR0 … IR7 (`board.h`, `GPIOC_IR0_AN` … `GPIOB_IR4_AN`).
pub const SENSOR_PINS: [PinName; SENSORS] = [
    pin('C', 2),
    pin('C', 3),
    pin('C', 4),
    pin('C', 5),
    pin('B', 1),
    pin('B', 0),
    pin('C', 0),
    pin('C', 1),
];

/// The pins of PULSE_0 … PULSE_3 (`board.h`, `GPIOB_PULSE_0` …).
pub const PULSE_PINS: [PinName; PULSES] = [pin('B', 12), pin('B', 14), pin('E', 2), pin('E', 3)];

/// The two sensors each pulse lights (`proximity.c`, `pwm_reset_cb` and the pairing
/// comment: opposite sensors, for the least interference).
pub const PULSE_SENSORS: [[usize; 2]; PULSES] = [[0, 4], [1, 5], [2, 6], [3, 7]];

/// The pulse that lights `sensor`, `None` for a sensor beyond IR7.
pub const fn pulse_of(sensor: usize) -> Option<usize> {
    if sensor < SENSORS {
        Some(sensor % PULSES)
    } else {
        None
    }
}

/// The largest 12-bit count.
pub const ADC_MAX: u16 = 4095;

/// ADC sampling time, ADC clock cycles (`PROXIMITY_ADC_SAMPLE_TIME`, `ADC_SAMPLE_112`).
pub const ADC_SAMPLE_CYCLES: u32 = 112;

/// The 12-bit conversion after the sampling, ADC clock cycles (the timing comment of
/// `proximity.c`; RM0090, ADC "Conversion time": 12 cycles at 12 bits).
pub const ADC_CONVERSION_CYCLES: u32 = 12;

/// The ADC clock, Hz: PCLK2 (84 MHz) / 8 (`mcuconf.h`, `ADC_CCR_ADCPRE_DIV8`).
pub const ADC_CLOCK_HZ: u32 = crate::clocks::PCLK2_HZ / 8;

/// The emitter pulse's length in GCtronic's sequence, µs (0.24 × 1.25 ms).
pub const PULSE_US: u32 = 300;

/// From switching a pulse on to its reflected samples, µs (0.208 × 1.25 ms).
pub const SETTLE_US: u32 = 260;

/// The emitter's largest duty cycle, ‰ ("Max duty cycle is 0.071").
pub const MAX_DUTY_PERMILLE: u32 = 71;

/// One conversion (sampling and 12-bit conversion), ns, rounded up: 11,810 ns.
pub const fn conversion_ns() -> u32 {
    let cycles = (ADC_SAMPLE_CYCLES + ADC_CONVERSION_CYCLES) as u64;
    (cycles * 1_000_000_000).div_ceil(ADC_CLOCK_HZ as u64) as u32
}

/// How long one emitter is on in this firmware's sequence, ns: the settling wait and
/// its pair's two conversions (switching the pin takes nanoseconds more).
pub const fn pulse_on_ns() -> u32 {
    SETTLE_US * 1000 + 2 * conversion_ns()
}

/// An emitter's duty cycle, ‰ (rounded up), when the sequence runs `scans_per_second`
/// times a second (each emitter is on once a scan).
pub const fn duty_permille(scans_per_second: u32) -> u32 {
    (pulse_on_ns() as u64 * scans_per_second as u64).div_ceil(1_000_000) as u32
}
