//! # epuck2
//!
//! The logic of a board layer for GCtronic/EPFL's **e-puck2** robot (STM32F407), kept
//! apart from any chip HAL so that every part of it builds and is tested on the host.
//! `firmware-epuck2` puts it on the robot with stm32f4xx-hal.
//!
//! ## Design goals
//!
//! - **Facts with sources.** Every pin, register value, table and limit is the robot's
//!   published one, and each module says where it was read (GCtronic's e-puck2
//!   firmware, e-puck.org, ST's RM0090). Their code was read, not copied.
//! - **Pure where it can be.** The stepper sequencer and step timing, the speed
//!   conversion, the sensor's register sequence, the line reduction and the clock
//!   arithmetic are state machines and functions, tested against hand-computed values.
//!   Only [`stepper::Motor`], [`camera::po8030::Po8030`] and
//!   [`proximity::driver::ProximityDriver`] touch I/O, through embedded-hal 1.0 traits
//!   (and, for the ADC, [`proximity::driver::ProximityAdc`]), tested over
//!   embedded-hal-mock or a model of the peripheral.
//! - **`no_std`, no allocation, no panics.** Bad input is a typed error
//!   ([`stepper::StepperError`], [`camera::po8030::WindowError`],
//!   [`camera::line::BandError`], [`clocks::ClockError`],
//!   [`proximity::error::ReadingError`]); nothing indexes out of
//!   bounds or overflows on any input the API accepts.
//! - **The command unit is the simulator's**: a wheel's surface speed in cm/s.
//!
//! ## Layout
//!
//! | module | what |
//! |---|---|
//! | [`stepper`] | phase table, sequencer, cm/s → step rate, the timer-tick state machine (power save, release on stop), a driver over four `OutputPin`s |
//! | [`camera::po8030`] | the PO8030's I²C address, registers and set-up sequence for a band of rows; a driver over `I2c` |
//! | [`camera::line`] | a DCMI band of RGB565 rows → 60 classified pixels (bins, orientation, white balance, thresholds) |
//! | [`camera::capture`] | the DMA flags' verdicts (FEIF), the double-buffered capture's frame accounting, the band's timing arithmetic |
//! | [`clocks`] | HSE 24 MHz → 168 MHz PLL checks, flash wait states, timer and UART dividers |
//! | [`proximity`] | the eight IR sensors' pins, ADC channels and pulse lines; the pulse/sample sequence, ambient subtraction, calibration, normalisation to the obstacle task's [0, 1] readings and contact; a driver over an ADC trait, `OutputPin`s and `DelayNs` |
//! | [`safety`] | the IWDG's registers and feeding policy, the dead-man (steps, operator) |
//! | [`standalone`] | the standalone obstacle mode's rules: the recovery after a contact (back off, turn away), the save schedule, giving up after failed trials |
//! | [`selector`] | the 16-position switch: settle, read twice, agree |
//! | [`bringup`] | the bring-up report: per-device checks, figures against healthy ranges, the band dump, chip IDs |
//!
//! ## Example
//!
//! ```
//! use epuck2::stepper::{Mounting, StepRate, Stepper};
//! // The simulator's top speed, 12.8 cm/s, is 993.8 steps/s on the robot.
//! let rate = StepRate::from_surface_speed(12.8)?;
//! assert!((rate.steps_per_second() - 993.75).abs() < 0.01);
//! let mut left = Stepper::new(Mounting::Left, 50_000)?;
//! left.set_rate(rate);
//! # Ok::<(), epuck2::stepper::StepperError>(())
//! ```
#![no_std]
#![forbid(unsafe_code)]

pub mod bringup;
pub mod camera;
pub mod clocks;
pub mod proximity;
pub mod safety;
pub mod selector;
pub mod standalone;
pub mod stepper;
