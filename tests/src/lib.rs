//! Fixtures shared by the integration tests in `tests/tests/`: scripted robots that
//! implement the `ssrl-nostd` HAL traits without any physics, and a controller wrapper
//! that counts what the loop asked of it.

use rand_core::Rng;
use ssrl_nostd::hal::{Arena, Camera, Wheels};
use ssrl_nostd::vision::{CameraLine, LightColour, Pixel, WheelCommand};
use ssrl_nostd::{Config, Controller, Error, StepObserver, TrialReport};

/// A fault the scripted robot can inject.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fault {
    /// The camera fails on this step.
    Camera(u32),
    /// The wheels fail on this step.
    Wheels(u32),
}

/// What went wrong in the scripted robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Injected;

/// A robot whose camera shows `colour` filling the whole line once it has driven
/// `reach_after` periods (never, if `None`); the arena values that light at `raw_value`.
#[derive(Clone, Debug)]
pub struct ScriptedRobot {
    /// Periods driven before the light fills the view.
    pub reach_after: Option<u32>,
    /// The light's colour.
    pub colour: LightColour,
    /// The light's raw reward r_v.
    pub raw_value: f32,
    /// Periods driven in the trial under way.
    pub driven: u32,
    /// Every command received in the trial under way.
    pub commands: Vec<WheelCommand>,
    /// Calls of `begin_trial`, `stop`, `capture`.
    pub begins: u32,
    /// Calls of `stop`.
    pub stops: u32,
    /// Calls of `capture`.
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
            driven: 0,
            commands: Vec::new(),
            begins: 0,
            stops: 0,
            captures: 0,
            fault: None,
        }
    }
}

impl Camera for ScriptedRobot {
    type Error = Injected;
    fn capture(&mut self, line: &mut CameraLine) -> Result<(), Injected> {
        self.captures += 1;
        if self.fault == Some(Fault::Camera(self.driven)) {
            return Err(Injected);
        }
        let reached = self.reach_after.is_some_and(|k| self.driven >= k);
        line.fill(if reached {
            Pixel::Light(self.colour)
        } else {
            Pixel::Background
        });
        Ok(())
    }
}

impl Wheels for ScriptedRobot {
    type Error = Injected;
    fn drive(&mut self, command: WheelCommand) -> Result<(), Injected> {
        if self.fault == Some(Fault::Wheels(self.driven)) {
            return Err(Injected);
        }
        self.commands.push(command);
        self.driven += 1;
        Ok(())
    }
    fn stop(&mut self) -> Result<(), Injected> {
        self.stops += 1;
        Ok(())
    }
}

impl Arena for ScriptedRobot {
    type Error = Injected;
    fn begin_trial(&mut self) -> Result<(), Injected> {
        self.begins += 1;
        self.driven = 0;
        self.commands.clear();
        Ok(())
    }
    fn light_value(&mut self, colour: LightColour) -> Result<f32, Injected> {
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

impl<C: Controller<19, 2>> Controller<19, 2> for Counting<C> {
    fn config(&self) -> &Config {
        self.inner.config()
    }
    fn begin_trial<R: Rng + ?Sized>(&mut self, rng: &mut R) {
        self.begins += 1;
        self.inner.begin_trial(rng);
    }
    fn step<R: Rng + ?Sized, Obs: StepObserver<19, 2>>(
        &mut self,
        inputs: &[bool; 19],
        rng: &mut R,
        observer: &mut Obs,
    ) -> [f32; 2] {
        self.steps += 1;
        self.inner.step(inputs, rng, observer)
    }
    fn end_trial(&mut self, reward: f32) -> Result<TrialReport, Error> {
        let report = self.inner.end_trial(reward)?;
        self.updates += 1;
        Ok(report)
    }
}
