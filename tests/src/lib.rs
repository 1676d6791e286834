//! Fixtures shared by the integration tests in `tests/tests/`: a scripted robot that
//! implements the `ssrl-nostd` HAL traits without any physics, and a controller wrapper
//! that counts what the loop asked of it; [`qemu`]: the firmware tests' prerequisites;
//! [`layering`]: the module graph the layering test (`tests/tests/layering.rs`) checks.

pub mod layering;
pub mod qemu;

use rand_core::Rng;
use ssrl_nostd::drive::WheelSpeeds;
use ssrl_nostd::hal::{Actuator, Arena, ControlClock, Sensor};
use ssrl_nostd::paper::vision::{CAMERA_PIXELS, CameraLine, LightColour, Pixel};
use ssrl_nostd::{Controller, Error, Inputs, StepObserver, TrialReport};

/// A fault the scripted robot can inject, at a given period of the trial.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// The camera fails when read after this many periods.
    Sensor(u32),
    /// The wheels refuse the command of this period.
    Actuator(u32),
    /// The clock fails at the end of this period.
    Clock(u32),
    /// The arena cannot start the trial.
    BeginTrial,
}

/// What went wrong in the scripted robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Injected;

/// A robot whose camera shows `colour` filling the whole line once `reach_after`
/// control periods have passed (never, if `None`); the arena values that light at
/// `raw_value`.
#[derive(Clone, Debug)]
pub struct ScriptedRobot {
    /// Periods before the light fills the view.
    pub reach_after: Option<u32>,
    /// The light's colour.
    pub colour: LightColour,
    /// The light's raw reward r_v.
    pub raw_value: f32,
    /// Control periods passed in the trial under way.
    pub periods: u32,
    /// Every command received in the trial under way.
    pub commands: Vec<WheelSpeeds>,
    /// Calls of `begin_trial`.
    pub begins: u32,
    /// Calls of `stop`.
    pub stops: u32,
    /// Calls of `sense`.
    pub captures: u32,
    /// A fault to inject, if any.
    pub fault: Option<Fault>,
}

impl ScriptedRobot {
    /// A robot that reaches `colour` (worth `raw_value`) after `reach_after` periods.
    pub fn new(reach_after: Option<u32>, colour: LightColour, raw_value: f32) -> Self {
        ScriptedRobot {
            reach_after,
            colour,
            raw_value,
            periods: 0,
            commands: Vec::new(),
            begins: 0,
            stops: 0,
            captures: 0,
            fault: None,
        }
    }
}

impl Sensor for ScriptedRobot {
    type Observation = CameraLine;
    type Error = Injected;
    fn sense(&mut self) -> Result<CameraLine, Injected> {
        self.captures += 1;
        if self.fault == Some(Fault::Sensor(self.periods)) {
            return Err(Injected);
        }
        let reached = self.reach_after.is_some_and(|k| self.periods >= k);
        Ok([if reached {
            Pixel::Light(self.colour)
        } else {
            Pixel::Background
        }; CAMERA_PIXELS])
    }
}

impl Actuator for ScriptedRobot {
    type Command = WheelSpeeds;
    type Error = Injected;
    fn actuate(&mut self, command: WheelSpeeds) -> Result<(), Injected> {
        if self.fault == Some(Fault::Actuator(self.periods)) {
            return Err(Injected);
        }
        self.commands.push(command);
        Ok(())
    }
    fn stop(&mut self) -> Result<(), Injected> {
        self.stops += 1;
        Ok(())
    }
}

impl ControlClock for ScriptedRobot {
    type Error = Injected;
    fn wait_for_tick(&mut self) -> Result<(), Injected> {
        if self.fault == Some(Fault::Clock(self.periods)) {
            return Err(Injected);
        }
        self.periods += 1;
        Ok(())
    }
}

impl Arena for ScriptedRobot {
    type Event = LightColour;
    type Value = f32;
    type Error = Injected;
    fn begin_trial(&mut self) -> Result<(), Injected> {
        if self.fault == Some(Fault::BeginTrial) {
            return Err(Injected);
        }
        self.begins += 1;
        self.periods = 0;
        self.commands.clear();
        Ok(())
    }
    fn raw_value(&mut self, colour: LightColour) -> Result<f32, Injected> {
        assert_eq!(
            colour, self.colour,
            "the loop must report the colour it saw"
        );
        Ok(self.raw_value)
    }
}

/// Wraps a controller and counts the calls the control loop makes.
#[derive(Clone, Debug)]
pub struct Counting<C> {
    /// The wrapped controller.
    pub inner: C,
    /// `begin_trial` calls.
    pub begins: u32,
    /// `step` calls.
    pub steps: u32,
    /// `end_trial` calls that the inner controller accepted.
    pub updates: u32,
}

impl<C> Counting<C> {
    /// Wraps `inner` with all counts at zero.
    pub fn new(inner: C) -> Self {
        Counting {
            inner,
            begins: 0,
            steps: 0,
            updates: 0,
        }
    }
}

impl<const I: usize, const O: usize, C: Controller<I, O>> Controller<I, O> for Counting<C> {
    fn begin_trial<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        self.begins += 1;
        self.inner.begin_trial(rng);
    }
    fn step<X: Inputs<I> + ?Sized, R: Rng + ?Sized, Obs: StepObserver<I, O>>(
        &mut self,
        inputs: &X,
        rng: &mut R,
        observer: &mut Obs,
    ) -> [f32; O] {
        self.steps += 1;
        self.inner.step(inputs, rng, observer)
    }
    fn end_trial(&mut self, reward: f32) -> Result<TrialReport, Error> {
        let report = self.inner.end_trial(reward)?;
        self.updates += 1;
        Ok(report)
    }
}
