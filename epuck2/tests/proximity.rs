//! The proximity layer: its facts, the sequence, the reading's arithmetic and every
//! refusal just outside its case, and the driver against a model of the peripheral
//! (an ADC whose counts depend on which emitters are on and for how long).

use std::cell::RefCell;
use std::rc::Rc;

use embedded_hal::delay::DelayNs;
use embedded_hal::digital::{ErrorKind, ErrorType, OutputPin};
use epuck2::proximity::driver::{DriverError, ProximityAdc, ProximityDriver};
use epuck2::proximity::error::ReadingError;
use epuck2::proximity::reading::{
    AMBIENT_TOLERANCE, CONTACT_THRESHOLD, Calibration, CalibrationError, Calibrator, FULL_SCALE,
    MAX_OFFSET, Normalisation, NormalisationError, Reflection, proximity, reflection,
};
use epuck2::proximity::scan::{Action, RawScan, SCAN, Scan};
use epuck2::proximity::{
    ADC_CHANNELS, ADC_CLOCK_HZ, ADC_MAX, MAX_DUTY_PERMILLE, PULSE_PINS, PULSE_SENSORS, PULSE_US,
    PinName, SENSOR_PINS, SETTLE_US, conversion_ns, duty_permille, pulse_of, pulse_on_ns,
};

// ---------------------------------------------------------------- facts and timing

#[test]
fn channels_pins_and_pulses_are_gctronics() {
    assert_eq!(ADC_CHANNELS, [12, 13, 14, 15, 9, 8, 10, 11]);
    let p = |port, pin| PinName { port, pin };
    assert_eq!(
        SENSOR_PINS,
        [
            p('C', 2),
            p('C', 3),
            p('C', 4),
            p('C', 5),
            p('B', 1),
            p('B', 0),
            p('C', 0),
            p('C', 1)
        ]
    );
    assert_eq!(PULSE_PINS, [p('B', 12), p('B', 14), p('E', 2), p('E', 3)]);
    assert_eq!(PULSE_SENSORS, [[0, 4], [1, 5], [2, 6], [3, 7]]);
    for (pulse, pair) in PULSE_SENSORS.iter().enumerate() {
        for &s in pair {
            assert_eq!(pulse_of(s), Some(pulse));
        }
    }
    assert_eq!(pulse_of(8), None);
    assert_eq!(pulse_of(usize::MAX), None);
}

#[test]
fn a_conversion_takes_11_8_us_and_a_pulse_stays_within_gctronics_300_us() {
    assert_eq!(ADC_CLOCK_HZ, 10_500_000);
    // (112 + 12) / 10.5 MHz = 11.8095 µs, rounded up to the ns.
    assert_eq!(conversion_ns(), 11_810);
    assert_eq!(pulse_on_ns(), 260_000 + 2 * 11_810);
    assert!(pulse_on_ns() <= PULSE_US * 1000);
    // Both conversions of a pair fit between the settle and the end of the pulse.
    assert!(SETTLE_US * 1000 + 2 * conversion_ns() <= PULSE_US * 1000);
}

#[test]
fn duty_cycle_at_the_control_rate_is_far_below_the_emitters_limit() {
    // 30 scans a second: 283.6 µs × 30 = 8.5 ms a second, 9 ‰ rounded up.
    assert_eq!(duty_permille(30), 9);
    assert!(duty_permille(30) < MAX_DUTY_PERMILLE);
    // The limit is reached at about 250 scans a second, not far above.
    assert_eq!(duty_permille(250), 71);
    assert!(duty_permille(251) > MAX_DUTY_PERMILLE);
    assert_eq!(duty_permille(0), 0);
}

// ---------------------------------------------------------------- the sequence

/// Replays [`SCAN`]: which emitters are on at each sample, and whether a settle came
/// after the emitter went on.
#[test]
fn the_sequence_samples_ambient_dark_and_reflected_lit_settled_and_alone() {
    let mut on = [false; 4];
    let mut settled = [false; 4];
    let mut ambient = [0; 8];
    let mut reflected = [0; 8];
    for action in SCAN {
        match action {
            Action::Pulse { pulse, on: level } => {
                on[pulse] = level;
                settled[pulse] = false;
            }
            Action::Settle => settled = on,
            Action::Sample { sensor, led_on } => {
                let own = pulse_of(sensor).unwrap();
                if led_on {
                    reflected[sensor] += 1;
                    assert!(on[own] && settled[own], "IR{sensor} lit and settled");
                    let others = (0..4).filter(|&p| p != own && on[p]).count();
                    assert_eq!(others, 0, "IR{sensor}: only its own emitter on");
                } else {
                    ambient[sensor] += 1;
                    assert_eq!(on, [false; 4], "IR{sensor}'s ambient sample in the dark");
                }
            }
        }
    }
    assert_eq!(ambient, [1; 8]);
    assert_eq!(reflected, [1; 8]);
    assert_eq!(on, [false; 4], "every emitter off at the end");
}

fn full_scan(ambient: [u16; 8], reflected: [u16; 8]) -> Scan {
    let mut scan = Scan::new();
    for s in 0..8 {
        scan.record(s, false, ambient[s]).unwrap();
        scan.record(s, true, reflected[s]).unwrap();
    }
    scan
}

#[test]
fn a_scan_keeps_counts_up_to_4095_and_refuses_4096() {
    let mut scan = Scan::new();
    assert_eq!(scan.record(3, false, ADC_MAX), Ok(()));
    assert_eq!(
        scan.record(3, true, ADC_MAX + 1),
        Err(ReadingError::OutOfRange {
            sensor: 3,
            led_on: true,
            count: 4096
        })
    );
    assert_eq!(
        scan.record(2, false, u16::MAX),
        Err(ReadingError::OutOfRange {
            sensor: 2,
            led_on: false,
            count: u16::MAX
        })
    );
    // A refused count recorded nothing: the slot is still free.
    assert_eq!(scan.record(3, true, 0), Ok(()));
}

#[test]
fn a_scan_refuses_ir8_and_a_second_sample() {
    let mut scan = Scan::new();
    assert_eq!(
        scan.record(8, false, 1),
        Err(ReadingError::NoSuchSensor { sensor: 8 })
    );
    assert_eq!(scan.record(7, true, 1), Ok(()));
    assert_eq!(
        scan.record(7, true, 1),
        Err(ReadingError::Repeated {
            sensor: 7,
            led_on: true
        })
    );
    // The other sample of the same sensor is not a repeat.
    assert_eq!(scan.record(7, false, 1), Ok(()));
}

#[test]
fn a_scan_missing_one_sample_is_refused_and_names_it() {
    for missing in 0..16 {
        let (sensor, led_on) = (missing / 2, missing % 2 == 1);
        let mut scan = Scan::new();
        for s in 0..8 {
            for lit in [false, true] {
                if (s, lit) != (sensor, led_on) {
                    scan.record(s, lit, 2_000).unwrap();
                }
            }
        }
        assert_eq!(scan.finish(), Err(ReadingError::Missing { sensor, led_on }));
    }
    let raw = full_scan([2_000; 8], [1_500; 8]).finish().unwrap();
    assert_eq!(raw.ambient, [2_000; 8]);
    assert_eq!(raw.reflected, [1_500; 8]);
}

// ---------------------------------------------------------------- ambient subtraction

#[test]
fn the_reflection_is_ambient_minus_reflected() {
    let r = reflection(0, 3_900, 2_900, AMBIENT_TOLERANCE).unwrap();
    assert_eq!(
        r,
        Reflection {
            counts: 1_000,
            saturated: false
        }
    );
    assert_eq!(reflection(0, 3_900, 3_900, 0).unwrap().counts, 0);
}

#[test]
fn reflected_above_ambient_is_zero_within_the_tolerance_and_refused_one_count_past() {
    let t = AMBIENT_TOLERANCE;
    let at = reflection(5, 2_000, 2_000 + t, t).unwrap();
    assert_eq!(at.counts, 0);
    assert!(!at.saturated);
    assert_eq!(
        reflection(5, 2_000, 2_000 + t + 1, t),
        Err(ReadingError::ReflectedAboveAmbient {
            sensor: 5,
            ambient: 2_000,
            reflected: 2_000 + t + 1
        })
    );
    // A zero tolerance refuses a single count.
    assert!(reflection(5, 2_000, 2_001, 0).is_err());
}

#[test]
fn an_ambient_count_of_0_is_saturated_and_1_is_not() {
    assert_eq!(
        reflection(2, 0, 0, AMBIENT_TOLERANCE),
        Err(ReadingError::AmbientSaturated { sensor: 2 })
    );
    assert_eq!(
        reflection(2, 1, 0, AMBIENT_TOLERANCE),
        Ok(Reflection {
            counts: 1,
            saturated: true
        })
    );
    assert!(!reflection(2, 1, 1, AMBIENT_TOLERANCE).unwrap().saturated);
}

// ---------------------------------------------------------------- readings and contact

#[test]
fn readings_are_calibrated_counts_over_3731_as_the_simulators_normalise() {
    // ssrl-proximity's `sensor::normalise`: raw / 3731 clamped to [0, 1]. One count of
    // calibrated reflection is one Enki unit by default, so the two agree everywhere.
    let norm = Normalisation::EPUCK2;
    for counts in 0..=ADC_MAX {
        let r = Reflection {
            counts,
            saturated: false,
        };
        let ours = norm.reading(0, r, 0.0).unwrap();
        let simulator = (f32::from(counts) / 3731.0).clamp(0.0, 1.0);
        assert_eq!(ours, simulator, "{counts} counts");
    }
    assert_eq!(FULL_SCALE, 3731.0);
}

#[test]
fn the_offset_is_subtracted_and_the_reading_never_goes_below_0() {
    let norm = Normalisation::EPUCK2;
    let r = |counts| Reflection {
        counts,
        saturated: false,
    };
    assert_eq!(norm.reading(0, r(100), 40.0).unwrap(), 60.0 / 3731.0);
    assert_eq!(norm.reading(0, r(40), 40.0).unwrap(), 0.0);
    assert_eq!(norm.reading(0, r(39), 40.0).unwrap(), 0.0);
}

#[test]
fn a_saturated_reflection_reads_1_past_full_scale_and_is_refused_short_of_it() {
    let norm = Normalisation::new(1_000.0, 0.9, 64).unwrap();
    let sat = |counts| Reflection {
        counts,
        saturated: true,
    };
    assert_eq!(norm.reading(1, sat(1_000), 0.0), Ok(1.0));
    assert_eq!(norm.reading(1, sat(1_500), 0.0), Ok(1.0));
    assert_eq!(
        norm.reading(1, sat(999), 0.0),
        Err(ReadingError::ReflectionSaturated { sensor: 1 })
    );
    // The offset counts: 1,000 counts less a 1-count offset is short of full scale.
    assert_eq!(
        norm.reading(1, sat(1_000), 1.0),
        Err(ReadingError::ReflectionSaturated { sensor: 1 })
    );
}

fn raw_with(reflections: [u16; 8]) -> RawScan {
    let ambient = [3_900; 8];
    let mut reflected = [0; 8];
    for s in 0..8 {
        reflected[s] = 3_900 - reflections[s];
    }
    RawScan { ambient, reflected }
}

#[test]
fn contact_is_any_reading_at_the_threshold_and_not_just_below() {
    // Full scale 1,000 counts: contact at 900 counts exactly (0.9 is not exact in
    // binary, but 900 / 1000 rounds to the same f32 as 0.9).
    let norm = Normalisation::new(1_000.0, CONTACT_THRESHOLD, 64).unwrap();
    let mut r = [0; 8];
    r[6] = 900;
    let p = proximity(&raw_with(r), &Calibration::NONE, &norm).unwrap();
    assert!(p.contact);
    assert_eq!(p.readings[6], 0.9);
    r[6] = 899;
    assert!(
        !proximity(&raw_with(r), &Calibration::NONE, &norm)
            .unwrap()
            .contact
    );
    // Any one sensor is enough.
    for s in 0..8 {
        let mut r = [0; 8];
        r[s] = 950;
        assert!(
            proximity(&raw_with(r), &Calibration::NONE, &norm)
                .unwrap()
                .contact
        );
    }
}

#[test]
fn a_reading_names_the_first_bad_sensor_and_gives_nothing() {
    let mut raw = raw_with([10; 8]);
    raw.ambient[4] = 0;
    assert_eq!(
        proximity(&raw, &Calibration::NONE, &Normalisation::EPUCK2),
        Err(ReadingError::AmbientSaturated { sensor: 4 })
    );
    let mut raw = raw_with([10; 8]);
    raw.reflected[6] = 0; // 3,900 counts of reflection: past 3,731, reads 1
    let p = proximity(&raw, &Calibration::NONE, &Normalisation::EPUCK2).unwrap();
    assert_eq!(p.readings[6], 1.0);
    raw.ambient[6] = 3_000; // 3,000 counts and still at the rail: unknown
    assert_eq!(
        proximity(&raw, &Calibration::NONE, &Normalisation::EPUCK2),
        Err(ReadingError::ReflectionSaturated { sensor: 6 })
    );
}

#[test]
fn every_accepted_reading_is_a_task_input_on_random_counts() {
    // Seeded: the same 20,000 scans every run.
    use rand_core::{Rng, SeedableRng};
    let mut rng = rand_xoshiro::Xoshiro256PlusPlus::seed_from_u64(20);
    let norm = Normalisation::EPUCK2;
    let calibration = Calibration::new([30.0, 0.0, 5.5, 900.0, 12.0, 0.25, 100.0, 7.0]).unwrap();
    let (mut accepted, mut refused) = (0, 0);
    let mut task = ssrl_nostd::obstacle::ObstacleTask::EPUCK;
    for _ in 0..20_000 {
        let mut scan = Scan::new();
        let mut bad = false;
        for s in 0..8 {
            for lit in [false, true] {
                let count = (rng.next_u32() % 4_200) as u16;
                bad |= scan.record(s, lit, count).is_err();
            }
        }
        let Ok(raw) = scan.finish() else {
            assert!(bad);
            refused += 1;
            continue;
        };
        match proximity(&raw, &calibration, &norm) {
            Ok(p) => {
                accepted += 1;
                assert!(p.readings.iter().all(|r| (0.0..=1.0).contains(r)));
                assert_eq!(p.contact, p.readings.iter().any(|&r| r >= 0.9));
                ssrl_nostd::Task::encode(&mut task, &p).unwrap();
            }
            Err(_) => refused += 1,
        }
    }
    assert!(accepted > 0 && refused > 0, "{accepted} {refused}");
}

// ---------------------------------------------------------------- calibration

#[test]
fn a_calibration_refuses_nan_infinity_negative_and_too_high_offsets() {
    let with = |s: usize, v: f32| {
        let mut o = [10.0; 8];
        o[s] = v;
        Calibration::new(o)
    };
    assert_eq!(
        with(3, f32::NAN),
        Err(CalibrationError::NonFinite { sensor: 3 })
    );
    assert_eq!(
        with(0, f32::INFINITY),
        Err(CalibrationError::NonFinite { sensor: 0 })
    );
    assert_eq!(
        with(7, f32::NEG_INFINITY),
        Err(CalibrationError::NonFinite { sensor: 7 })
    );
    assert_eq!(
        with(1, -1e-6),
        Err(CalibrationError::Negative { sensor: 1 })
    );
    assert!(with(1, 0.0).is_ok());
    assert_eq!(MAX_OFFSET, 3731.0 / 4.0);
    assert!(with(2, MAX_OFFSET).is_ok());
    assert_eq!(
        with(2, MAX_OFFSET + 0.001),
        Err(CalibrationError::TooHigh { sensor: 2 })
    );
}

fn reflections(counts: [u16; 8]) -> [Reflection; 8] {
    counts.map(|counts| Reflection {
        counts,
        saturated: false,
    })
}

#[test]
fn a_calibrator_averages_its_samples_and_ignores_any_past_the_last() {
    assert_eq!(Calibrator::new(0), Err(CalibrationError::NoSamples));
    let mut c = Calibrator::new(4).unwrap();
    assert!(!c.add(&reflections([10, 0, 1, 2, 3, 4, 5, 6])));
    assert_eq!(
        c.finish(),
        Err(CalibrationError::Incomplete {
            added: 1,
            wanted: 4
        })
    );
    assert!(!c.add(&reflections([20, 0, 1, 2, 3, 4, 5, 6])));
    assert!(!c.add(&reflections([30, 0, 1, 2, 3, 4, 5, 6])));
    assert!(c.add(&reflections([41, 1, 1, 2, 3, 4, 5, 6])));
    // Past the last: ignored.
    assert!(c.add(&reflections([4_000; 8])));
    let cal = c.finish().unwrap();
    assert_eq!(cal.offsets(), &[25.25, 0.25, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0]);
}

#[test]
fn a_calibration_with_something_in_range_is_refused() {
    let mut c = Calibrator::new(1).unwrap();
    c.add(&reflections([0, 0, 0, 0, 0, 1_000, 0, 0]));
    assert_eq!(c.finish(), Err(CalibrationError::TooHigh { sensor: 5 }));
}

#[test]
fn a_normalisation_refuses_a_bad_scale_or_threshold() {
    for bad in [f32::NAN, f32::INFINITY, 0.0, -1.0, 4_095.5] {
        assert_eq!(
            Normalisation::new(bad, 0.9, 64),
            Err(NormalisationError::FullScale),
            "{bad}"
        );
    }
    assert!(Normalisation::new(4_095.0, 0.9, 64).is_ok());
    assert!(Normalisation::new(f32::MIN_POSITIVE, 0.9, 64).is_ok());
    for bad in [f32::NAN, 0.0, -0.5, 1.000_001, f32::INFINITY] {
        assert_eq!(
            Normalisation::new(3731.0, bad, 64),
            Err(NormalisationError::Contact),
            "{bad}"
        );
    }
    assert!(Normalisation::new(3731.0, 1.0, 0).is_ok());
    let n = Normalisation::EPUCK2;
    assert_eq!(
        (n.full_scale(), n.contact(), n.tolerance()),
        (3731.0, 0.9, 64)
    );
}

// ---------------------------------------------------------------- the driver over a model

/// The peripheral: per sensor an ambient count and the counts its own emitter's
/// reflection takes off once lit for `SETTLE_US`; any other emitter on lowers every
/// count by `CROSSTALK` (so a sample taken with the wrong LED on shows). Time passes
/// with each conversion and each delay.
#[derive(Default)]
struct Model {
    ambient: [u16; 8],
    reflection: [u16; 8],
    on_since: [Option<u64>; 4],
    now_ns: u64,
    pulse_ns: Vec<u64>,
    conversions: usize,
    /// The conversion (0-based) that fails, if any.
    adc_fails_at: Option<usize>,
    /// A count returned instead of the model's at that conversion.
    adc_returns_at: Option<(usize, u16)>,
    /// The pulse pin whose set_high fails.
    pin_fails: Option<usize>,
    /// The pulse pin whose set_low fails (the emitter stays as it was).
    pin_low_fails: Option<usize>,
    /// set_low calls, per pin.
    lows: [u32; 4],
}

const CROSSTALK: u16 = 777;

type Shared = Rc<RefCell<Model>>;

struct FakeAdc(Shared);
struct FakePin(Shared, usize);
struct FakeDelay(Shared);

impl ProximityAdc for FakeAdc {
    type Error = &'static str;
    fn sample(&mut self, sensor: usize) -> Result<u16, &'static str> {
        let mut m = self.0.borrow_mut();
        let k = m.conversions;
        m.conversions += 1;
        m.now_ns += u64::from(conversion_ns());
        if m.adc_fails_at == Some(k) {
            return Err("conversion failed");
        }
        if let Some((at, count)) = m.adc_returns_at
            && at == k
        {
            return Ok(count);
        }
        let own = pulse_of(sensor).ok_or("no such sensor")?;
        let mut count = m.ambient[sensor];
        // Lit and settled by the time the conversion's sampling started.
        let sampling_started = m.now_ns - u64::from(conversion_ns());
        if let Some(t) = m.on_since[own]
            && sampling_started >= t + u64::from(SETTLE_US) * 1000
        {
            count -= m.reflection[sensor];
        }
        if (0..4).any(|p| p != own && m.on_since[p].is_some()) {
            count = count.saturating_sub(CROSSTALK);
        }
        Ok(count)
    }
}

impl ErrorType for FakePin {
    type Error = ErrorKind;
}

impl OutputPin for FakePin {
    fn set_low(&mut self) -> Result<(), ErrorKind> {
        let mut m = self.0.borrow_mut();
        m.lows[self.1] += 1;
        if m.pin_low_fails == Some(self.1) {
            return Err(ErrorKind::Other);
        }
        if let Some(t) = m.on_since[self.1].take() {
            let length = m.now_ns - t;
            m.pulse_ns.push(length);
        }
        Ok(())
    }
    fn set_high(&mut self) -> Result<(), ErrorKind> {
        let mut m = self.0.borrow_mut();
        if m.pin_fails == Some(self.1) {
            return Err(ErrorKind::Other);
        }
        let now = m.now_ns;
        m.on_since[self.1].get_or_insert(now);
        Ok(())
    }
}

impl DelayNs for FakeDelay {
    fn delay_ns(&mut self, ns: u32) {
        self.0.borrow_mut().now_ns += u64::from(ns);
    }
}

type Driver = ProximityDriver<FakeAdc, FakePin, FakeDelay>;

fn driver(model: Model, calibration: Calibration) -> (Driver, Shared) {
    let shared = Rc::new(RefCell::new(model));
    let pins = [0, 1, 2, 3].map(|i| FakePin(shared.clone(), i));
    let d = ProximityDriver::new(
        FakeAdc(shared.clone()),
        pins,
        FakeDelay(shared.clone()),
        calibration,
        Normalisation::EPUCK2,
    )
    .unwrap();
    (d, shared)
}

fn room() -> Model {
    Model {
        ambient: [3_900, 3_800, 3_700, 3_600, 3_500, 3_400, 3_300, 3_200],
        reflection: [1_000, 20, 0, 5, 3_000, 40, 373, 2],
        ..Model::default()
    }
}

#[test]
fn the_driver_reads_the_models_reflections_exactly() {
    let (mut ir, model) = driver(
        room(),
        Calibration::new([0.0, 20.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]).unwrap(),
    );
    let p = ir.read().unwrap();
    let want = [1_000.0, 0.0, 0.0, 5.0, 3_000.0, 40.0, 373.0, 2.0].map(|c: f32| c / 3731.0);
    assert_eq!(p.readings, want);
    assert!(!p.contact);
    let m = model.borrow();
    assert_eq!(m.on_since, [None; 4], "every emitter off");
    assert_eq!(m.conversions, 16);
    assert_eq!(m.pulse_ns.len(), 4);
    for &t in &m.pulse_ns {
        assert_eq!(t, u64::from(pulse_on_ns()));
        assert!(t <= u64::from(PULSE_US) * 1000);
    }
}

#[test]
fn the_driver_sees_contact_when_the_model_is_touching() {
    let mut m = room();
    m.ambient[7] = 4_000;
    m.reflection[7] = 3_200; // 3,200 / 3,731 = 0.858: not yet
    let (mut ir, _) = driver(m, Calibration::NONE);
    assert!(!ir.read().unwrap().contact);
    let mut m = room();
    m.ambient[7] = 4_000;
    m.reflection[7] = 3_400; // 0.911
    let (mut ir, _) = driver(m, Calibration::NONE);
    assert!(ir.read().unwrap().contact);
}

#[test]
fn a_conversion_that_fails_anywhere_leaves_every_emitter_off() {
    for k in 0..16 {
        let (mut ir, model) = driver(
            Model {
                adc_fails_at: Some(k),
                ..room()
            },
            Calibration::NONE,
        );
        assert!(matches!(
            ir.read(),
            Err(DriverError::Adc("conversion failed"))
        ));
        let m = model.borrow();
        assert_eq!(m.on_since, [None; 4], "failure at conversion {k}");
        assert_eq!(m.conversions, k + 1, "the scan stops at the failure");
    }
}

#[test]
fn a_count_past_12_bits_or_a_saturated_one_from_the_adc_is_refused_emitters_off() {
    // Conversion 2 is IR0's reflected sample (ambient IR0, IR4, then lit IR0).
    let (mut ir, model) = driver(
        Model {
            adc_returns_at: Some((2, 4_096)),
            ..room()
        },
        Calibration::NONE,
    );
    assert_eq!(
        ir.read(),
        Err(DriverError::Reading(ReadingError::OutOfRange {
            sensor: 0,
            led_on: true,
            count: 4_096
        }))
    );
    assert_eq!(model.borrow().on_since, [None; 4]);
    // IR4's ambient sample (conversion 1) at 0.
    let (mut ir, _) = driver(
        Model {
            adc_returns_at: Some((1, 0)),
            ..room()
        },
        Calibration::NONE,
    );
    assert_eq!(
        ir.read(),
        Err(DriverError::Reading(ReadingError::AmbientSaturated {
            sensor: 4
        }))
    );
}

#[test]
fn a_pulse_pin_that_fails_is_reported_and_the_others_stay_off() {
    let (mut ir, model) = driver(
        Model {
            pin_fails: Some(2),
            ..room()
        },
        Calibration::NONE,
    );
    assert_eq!(ir.read(), Err(DriverError::Pin(ErrorKind::Other)));
    let m = model.borrow();
    assert_eq!(m.on_since, [None; 4]);
    // PULSE_0 and PULSE_1 ran; the scan stopped at PULSE_2 (IR2, IR6's ambient taken).
    assert_eq!(m.pulse_ns.len(), 2);
    assert_eq!(m.conversions, 10);
}

#[test]
fn calibration_over_the_driver_takes_the_mean_and_a_failed_one_keeps_the_old() {
    let mut m = room();
    m.reflection = [12, 7, 0, 30, 1, 2, 3, 4];
    let (mut ir, model) = driver(m, Calibration::NONE);
    let mut between = 0;
    let cal = ir.calibrate(5, || between += 1).unwrap();
    assert_eq!(between, 5);
    assert_eq!(cal.offsets(), &[12.0, 7.0, 0.0, 30.0, 1.0, 2.0, 3.0, 4.0]);
    assert_eq!(ir.calibration(), &cal);
    // Now calibrated: the same room reads nothing.
    assert_eq!(ir.read().unwrap().readings, [0.0; 8]);
    // Something in range during a new calibration: refused, the old one kept.
    model.borrow_mut().reflection[5] = 2_000;
    assert_eq!(
        ir.calibrate(3, || {}),
        Err(DriverError::Calibration(CalibrationError::TooHigh {
            sensor: 5
        }))
    );
    assert_eq!(ir.calibration(), &cal);
    // A failed scan too.
    let done = model.borrow().conversions;
    model.borrow_mut().adc_fails_at = Some(done + 3);
    assert!(matches!(ir.calibrate(3, || {}), Err(DriverError::Adc(_))));
    assert_eq!(ir.calibration(), &cal);
    assert!(matches!(
        ir.calibrate(0, || {}),
        Err(DriverError::Calibration(CalibrationError::NoSamples))
    ));
}

#[test]
fn a_sequence_without_the_settle_would_read_no_reflection() {
    // The model is strict about settling: a lit sample taken at once sees nothing.
    let shared = Rc::new(RefCell::new(room()));
    let mut adc = FakeAdc(shared.clone());
    let mut pin = FakePin(shared.clone(), 0);
    pin.set_high().unwrap();
    assert_eq!(adc.sample(0).unwrap(), 3_900);
    FakeDelay(shared.clone()).delay_us(SETTLE_US);
    assert_eq!(adc.sample(0).unwrap(), 2_900);
    // And a lit neighbour is crosstalk on an ambient sample.
    assert_eq!(adc.sample(1).unwrap(), 3_800 - CROSSTALK);
}

#[test]
fn a_new_driver_switches_every_emitter_off_first() {
    let mut m = room();
    m.on_since = [Some(0), None, Some(0), Some(0)]; // lit at reset, say
    let (_, model) = driver(m, Calibration::NONE);
    let m = model.borrow();
    assert_eq!(m.on_since, [None; 4]);
    assert_eq!(m.lows, [1; 4]);
}

#[test]
fn switching_off_tries_every_pin_even_after_one_fails() {
    let shared = Rc::new(RefCell::new(Model {
        on_since: [Some(0); 4],
        pin_low_fails: Some(0),
        ..room()
    }));
    let pins = [0, 1, 2, 3].map(|i| FakePin(shared.clone(), i));
    let made = ProximityDriver::new(
        FakeAdc(shared.clone()),
        pins,
        FakeDelay(shared.clone()),
        Calibration::NONE,
        Normalisation::EPUCK2,
    );
    assert!(matches!(made, Err(DriverError::Pin(ErrorKind::Other))));
    let m = shared.borrow();
    // PULSE_0 failed and stays on; PULSE_1-3 were still switched off.
    assert_eq!(m.on_since, [Some(0), None, None, None]);
    assert_eq!(m.lows, [1; 4]);
}
