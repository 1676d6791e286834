//! The robot glue: the e-puck2's drivers behind `ssrl-nostd`'s four HAL seams, put
//! together with [`ssrl_nostd::hal::Robot`] and run through the one control loop.
//!
//! | seam | here |
//! |---|---|
//! | `Sensor` | [`LineSensor`]: the PO8030 band → 60 classified pixels |
//! | `Actuator` | [`StepperWheels`]: cm/s → step rates, the one conversion of this robot |
//! | `ControlClock` | [`ControlTick`]: TIM2's update flag |
//! | `Arena` | the operator over USART3: `ssrl_link::Brain::serve_operated` on [`Body`] and [`Uart`] (mode 2) |
//!
//! The arena is the operator's (`sim-host operator` on the host): they put the robot
//! back at its start pose and say what the light it reached is worth, over the link
//! protocol on the UART the programmer passes through (`ssrl_link::operator` has the
//! exchange). A trial the operator abandons, or a link that fails, ends through the
//! arena's error, and the control loop leaves the learner untouched.

use core::cell::RefCell;
use core::convert::Infallible;
use core::sync::atomic::{AtomicU32, Ordering};

use epuck2::safety::{DeadMan, LoopEvent, OPERATOR_DEADMAN_STEPS, Verdict};

use ssrl_nostd::drive::WheelSpeeds;
use ssrl_nostd::hal::{Actuator, ControlClock, Robot, Sensor};
use ssrl_nostd::paper::vision::{CAMERA_PIXELS, CameraLine, Pixel};
use stm32f4xx_hal::pac::USART3;
use stm32f4xx_hal::serial::Rx;

use epuck2::stepper::{StepRate, StepperError};

use crate::board;
use crate::camera::{Camera as Epuck2Camera, CameraError};
use crate::log::Log;
use crate::motors::Wheels as Steppers;
use crate::tick::ControlTick;

/// The simulator's wheel-speed clamp, cm/s (Enki's e-puck, `MAX_WHEEL_SPEED` in
/// sim-host): commands are clamped here, not at the motors' 14.17 cm/s, so the robot
/// moves as the world the learner was trained in.
pub const SIM_TOP_SPEED_CM_S: f32 = 12.8;

/// The link's transport: USART3's receiver (PD9) and the log's transmitter (PD8), one
/// UART shared by the single-threaded firmware (the log writes between link calls).
///
/// The programmer passes both directions through in its `UART_407_PASSTHROUGH` mode:
/// `usb_to_uart_thd` forwards every byte from its second USB port to `UART_407`, and
/// `uart_to_usb_thd` the robot's bytes back while the host holds DTR high
/// (`src/communications.c`, e-puck2/e-puck2-programmer; 115200 baud, `ser_cfg_407`).
pub struct Uart<'a> {
    /// Requests from the operator.
    pub rx: Rx<USART3>,
    /// Replies go out where the log lines go.
    pub log: &'a RefCell<&'a mut Log>,
}

/// Bytes received from the operator so far (wrapping): the operator dead-man's kick.
static HEARD: AtomicU32 = AtomicU32::new(0);

impl embedded_io::ErrorType for Uart<'_> {
    type Error = Infallible;
}

impl embedded_io::Read for Uart<'_> {
    /// Waits for one byte. A parity, framing, noise or overrun error (the receiver
    /// holds one byte, and nobody reads it while a trial drives) means bytes were
    /// lost: the link's decoder refuses the damaged frame and the host resends.
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Infallible> {
        let Some(first) = buf.first_mut() else {
            return Ok(0);
        };
        loop {
            // Waiting for the operator (between trials, at a light) is healthy while
            // the wheels are stopped; with a wheel still turning it is not, and the
            // watchdog resets the robot.
            board::feed(if crate::motors::stopped() {
                LoopEvent::IdleWheelsStopped
            } else {
                LoopEvent::IdleWheelsRunning
            });
            match embedded_hal_nb::serial::Read::read(&mut self.rx) {
                Ok(byte) => {
                    HEARD.fetch_add(1, Ordering::Relaxed);
                    *first = byte;
                    return Ok(1);
                }
                Err(nb::Error::WouldBlock) | Err(nb::Error::Other(_)) => {}
            }
        }
    }
}

impl embedded_io::Write for Uart<'_> {
    fn write(&mut self, buf: &[u8]) -> Result<usize, Infallible> {
        if let Ok(mut log) = self.log.try_borrow_mut() {
            log.write_bytes(buf);
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> Result<(), Infallible> {
        if let Ok(mut log) = self.log.try_borrow_mut() {
            log.flush();
        }
        Ok(())
    }
}

/// The robot's own body for an operated lifetime: camera, wheels, control tick. After
/// a stop (a trial's end, or the wait at a light) the next step restarts the control
/// period, so a trial's first step gets a whole period after the operator's pause.
///
/// Every command is a control step: a healthy one feeds the watchdog, a refused one
/// does not. The operator's dead-man counts the steps driven since the last byte from
/// the operator: past `OPERATOR_DEADMAN_STEPS` (1,100, a whole 1,000-step trial and
/// 100 more) the wheels stop and the step fails with [`DriveError::OperatorLost`],
/// which ends the trial.
pub struct Body<'a> {
    /// The drivers, without an arena (the operator's is over the link).
    pub robot: Epuck2<'a, ()>,
    idle: bool,
    steps: u32,
    operator: Option<DeadMan>,
}

impl<'a> Body<'a> {
    /// The body of `robot`, idle (the first step starts a fresh period).
    pub fn new(robot: Epuck2<'a, ()>) -> Body<'a> {
        Body {
            robot,
            idle: true,
            steps: 0,
            operator: DeadMan::new(OPERATOR_DEADMAN_STEPS, 0, HEARD.load(Ordering::Relaxed)).ok(),
        }
    }
}

impl Sensor for Body<'_> {
    type Observation = CameraLine;
    type Error = CameraError;
    // Not inlined: `run_trial` is built twice (learner, random control), and the
    // capture and reduction would be copied into both.
    #[inline(never)]
    fn sense(&mut self) -> Result<CameraLine, CameraError> {
        if self.idle {
            self.robot.clock.0.restart();
            self.idle = false;
        }
        self.robot.sense()
    }
}

impl Actuator for Body<'_> {
    type Command = WheelSpeeds;
    type Error = DriveError;
    #[inline(never)]
    fn actuate(&mut self, speeds: WheelSpeeds) -> Result<(), DriveError> {
        self.steps = self.steps.wrapping_add(1);
        let heard = HEARD.load(Ordering::Relaxed);
        let lost = match self.operator.as_mut() {
            Some(dm) => dm.on_tick(self.steps, heard) != Verdict::Alive,
            // A bound the dead-man refused is a firmware constant gone wrong: drive
            // nothing rather than drive unguarded.
            None => true,
        };
        let result = if lost {
            let _ = self.robot.stop();
            Err(DriveError::OperatorLost)
        } else {
            self.robot.actuate(speeds)
        };
        board::feed(if result.is_ok() {
            LoopEvent::StepHealthy
        } else {
            LoopEvent::StepFailed
        });
        result
    }
    fn stop(&mut self) -> Result<(), DriveError> {
        self.idle = true;
        self.robot.stop()
    }
}

impl ControlClock for Body<'_> {
    type Error = Infallible;
    fn wait_for_tick(&mut self) -> Result<(), Infallible> {
        self.robot.wait_for_tick()
    }
}

/// Why a wheel command was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DriveError {
    /// A wheel speed was NaN or infinite.
    Speed(StepperError),
    /// No byte from the operator for `OPERATOR_DEADMAN_STEPS` control steps.
    OperatorLost,
}

/// The camera as a [`Sensor`].
pub struct LineSensor<'a>(pub &'a mut Epuck2Camera);

impl Sensor for LineSensor<'_> {
    type Observation = CameraLine;
    type Error = CameraError;
    fn sense(&mut self) -> Result<CameraLine, CameraError> {
        let mut line = [Pixel::Background; CAMERA_PIXELS];
        self.0.capture_line(&mut line)?;
        Ok(line)
    }
}

/// Both steppers as the paper robot's [`Actuator`]: wheel speeds in cm/s of wheel
/// surface become step rates (1000 steps per 12.88 cm revolution), clamped at the
/// simulator's top speed. It only drives: the period is the [`ControlTick`]'s.
pub struct StepperWheels<'a>(pub &'a mut Steppers);

// `f32::clamp` would link its "min > max" assert (and core's float formatting) for
// bounds that are constants.
#[allow(clippy::manual_clamp, reason = "no panic path for constant bounds")]
fn rate(cm_per_s: f32) -> Result<StepRate, DriveError> {
    // Non-finite speeds are refused by from_surface_speed before any clamp.
    let clamped = if cm_per_s.is_finite() {
        cm_per_s.max(-SIM_TOP_SPEED_CM_S).min(SIM_TOP_SPEED_CM_S)
    } else {
        cm_per_s
    };
    StepRate::from_surface_speed(clamped).map_err(DriveError::Speed)
}

impl Actuator for StepperWheels<'_> {
    type Command = WheelSpeeds;
    type Error = DriveError;

    /// Sets both step rates and returns at once; a refused command stops both wheels.
    fn actuate(&mut self, speeds: WheelSpeeds) -> Result<(), DriveError> {
        match rate(speeds.left).and_then(|l| Ok((l, rate(speeds.right)?))) {
            Ok((left, right)) => {
                self.0.set(left, right);
                Ok(())
            }
            Err(e) => {
                self.0.stop();
                Err(e)
            }
        }
    }

    /// Both wheels stopped, coils released.
    fn stop(&mut self) -> Result<(), DriveError> {
        self.0.stop();
        Ok(())
    }
}

/// The control period: TIM2 at the control rate (its own file, `tick.rs`).
pub struct Clock<'a>(pub &'a mut ControlTick);

impl ControlClock for Clock<'_> {
    type Error = core::convert::Infallible;
    fn wait_for_tick(&mut self) -> Result<(), Self::Error> {
        self.0.wait();
        Ok(())
    }
}

/// The e-puck2 assembled from its drivers.
pub type Epuck2<'a, A> = Robot<LineSensor<'a>, StepperWheels<'a>, Clock<'a>, A>;
