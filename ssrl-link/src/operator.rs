//! The robot's end for a robot with its own body (a real e-puck2): its camera and
//! wheels are local, and only the **arena** is across the link — an operator who puts
//! the robot back at its start pose and says what the light it reached is worth
//! (`sim-host operator` is that operator's end).
//!
//! # Who is master: the host
//!
//! The host asks and the robot answers, as in firmware in the loop, so a real run is
//! the same protocol as a QEMU run: the same [`Link`] (sequence numbers, reply cache,
//! [`Reply::Garbled`]), the same host with bounded retries, the same requests
//! (`Hello`, `BeginLifetime`, `BeginTrial`, `EndTrial`, `AbandonTrial`, `Status`,
//! `Stop`), plus one poll, [`Request::Outcome`]. The other way round (the robot
//! asking) would put retransmission timers and a second sequence space on the robot,
//! which needs neither: it reads the link only where it waits anyway (between
//! trials, and once it has stopped at a light), and the PC, which has the clock,
//! keeps resending. While the robot drives a trial it does not read; the host's
//! repeated `Outcome` frames go unanswered (on the e-puck2 the UART drops them) until
//! the trial is over from the robot's side.
//!
//! | seam (called by `run_trial`) | here |
//! |---|---|
//! | `Sensor`, `Actuator`, `ControlClock` | the robot's own body (camera, wheels, the control tick) |
//! | `Arena::begin_trial` | answers the pending [`BeginTrial`](Request::BeginTrial) (the operator has placed the robot) with [`TrialBegun`](Reply::TrialBegun) |
//! | `Arena::raw_value(event)` | stops the wheels, answers every [`Outcome`](Request::Outcome) poll with [`TrialReport::Ended`] (the event, t_c) and waits for the [`EndTrial`](Request::EndTrial) that says what it is worth (the paper: a light's r_v; its colour may differ: the operator saw the robot touch another light), returns that value |
//! | after `run_trial` | a reached light: [`TrialEnded`](Reply::TrialEnded) answers the `EndTrial`; a timeout (the loop takes its penalty without asking the arena): the next `Outcome` poll is answered [`TrialReport::TimedOut`] with the update |
//!
//! A trial the operator cancels ([`AbandonTrial`](Request::AbandonTrial) while the
//! robot waits at a light), a new `Hello`, `BeginTrial`, `BeginLifetime` or `Stop`,
//! or a link that fails ends the trial through the arena's error, and the control
//! loop leaves the learner as it was: the trial counts as abandoned
//! ([`Status::abandoned`](crate::Status::abandoned)) and the same trial index may begin again. A body that
//! fails (camera, wheels) ends the trial the same way; the next `Outcome` poll is
//! refused [`Refusal::Hardware`].
//!
//! Lifetimes are built exactly as [`Brain`] builds them for firmware in the loop
//! (`BeginLifetime`: controller, seed, window; the paper's parameters): the same
//! [`Brain`] value serves both, through [`Brain::serve`] or [`Brain::serve_operated`],
//! for any [`RobotTask`].

use embedded_io::{Read, Write};
use ssrl_nostd::LoopError;
use ssrl_nostd::hal::{Actuator, Arena, ControlClock, Sensor};

use crate::brain::{Brain, Ran, Record, status_of};
use crate::controllers::RobotTask;
use crate::message::{ControllerKind, LinkTask, Refusal, Reply, Request, TrialReport, TrialResult};
use crate::robot::{Link, LinkError};

/// Why the operator's arena ended a trial.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ArenaError<E> {
    /// The link failed (the session ends with it).
    Link(LinkError<E>),
    /// The operator (or a new session or lifetime) abandoned the trial.
    Abandoned,
    /// The wheels would not stop before the wait for the operator.
    Stop,
}

impl<E> From<LinkError<E>> for ArenaError<E> {
    fn from(e: LinkError<E>) -> Self {
        ArenaError::Link(e)
    }
}

/// How the last trial ended, for the `Outcome` polls that come after it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Finished<K: LinkTask> {
    /// Timed out: the report to give.
    TimedOut(TrialReport<K>),
    /// The body failed.
    Failed,
}

/// The robot of one operated trial: its own body, and the arena over the link.
struct Operated<'a, K: LinkTask, T: Read + Write, B> {
    link: &'a mut Link<K, T>,
    body: &'a mut B,
    trial: u32,
    /// Commands applied in this trial: t when the trial ends.
    steps: u32,
    /// The `EndTrial` received (and not yet answered): t_c and the result.
    end: Option<(u32, TrialResult<K>)>,
    carried: &'a mut Option<Request<K>>,
    /// The lifetime's counts as the trial began, and its steps since.
    record: Record,
    kind: ControllerKind,
}

impl<K: LinkTask, T: Read + Write, B> Operated<'_, K, T, B> {
    /// Refuses the pending request with `code` and abandons the trial.
    fn abort<V>(&mut self, code: Refusal) -> Result<V, ArenaError<T::Error>> {
        self.link.refuse(code)?;
        Err(ArenaError::Abandoned)
    }
}

impl<K: LinkTask, T: Read + Write, B: Sensor> Sensor for Operated<'_, K, T, B> {
    type Observation = B::Observation;
    type Error = B::Error;
    fn sense(&mut self) -> Result<B::Observation, B::Error> {
        self.body.sense()
    }
}

impl<K: LinkTask, T: Read + Write, B: Actuator> Actuator for Operated<'_, K, T, B> {
    type Command = B::Command;
    type Error = B::Error;
    fn actuate(&mut self, command: B::Command) -> Result<(), B::Error> {
        self.body.actuate(command)?;
        self.steps = self.steps.saturating_add(1);
        self.record.steps = self.record.steps.saturating_add(1);
        Ok(())
    }
    fn stop(&mut self) -> Result<(), B::Error> {
        self.body.stop()
    }
}

impl<K: LinkTask, T: Read + Write, B: ControlClock> ControlClock for Operated<'_, K, T, B> {
    type Error = B::Error;
    fn wait_for_tick(&mut self) -> Result<(), B::Error> {
        self.body.wait_for_tick()
    }
}

impl<K: LinkTask, T: Read + Write, B: Actuator> Arena for Operated<'_, K, T, B> {
    type Event = K::Ending;
    type Value = K::Worth;
    type Error = ArenaError<T::Error>;

    /// Answers the pending `BeginTrial`: the operator has placed the robot.
    fn begin_trial(&mut self) -> Result<(), Self::Error> {
        self.link.reply(&Reply::TrialBegun { trial: self.trial })?;
        Ok(())
    }

    /// Stops the wheels, reports the event to every `Outcome` poll and waits for the
    /// operator's `EndTrial` (its value) or `AbandonTrial`.
    fn raw_value(&mut self, ending: K::Ending) -> Result<K::Worth, Self::Error> {
        // The wait for a person can last seconds: the robot must not drive on.
        self.body.stop().map_err(|_| ArenaError::Stop)?;
        let report = TrialReport::Ended {
            event: K::event(ending),
            steps: self.steps,
        };
        loop {
            match self.link.recv()? {
                Request::Outcome { trial } if trial == self.trial => {
                    self.link.reply(&Reply::Outcome { trial, report })?;
                }
                Request::EndTrial {
                    trial,
                    steps,
                    result: result @ TrialResult::Ended { value, .. },
                } if trial == self.trial && steps == self.steps => {
                    self.end = Some((steps, result));
                    return Ok(K::worth(value));
                }
                Request::EndTrial { .. } | Request::Outcome { .. } => {
                    return self.abort(Refusal::Mismatch);
                }
                Request::AbandonTrial { trial } if trial == self.trial => {
                    self.link.reply(&Reply::TrialAbandoned { trial })?;
                    return Err(ArenaError::Abandoned);
                }
                Request::AbandonTrial { .. } => return self.abort(Refusal::OutOfOrder),
                Request::Status => {
                    let status =
                        status_of(self.kind, &self.record, Some(self.trial), self.link.stats());
                    self.link.reply(&Reply::Status(status))?;
                }
                // No observations cross this link: the robot has its own sensors.
                Request::Observe { .. } => {
                    self.link.refuse(Refusal::Unsupported)?;
                }
                // A new session: the link answered the Hello; this trial is over.
                Request::Hello { .. } => return Err(ArenaError::Abandoned),
                next @ (Request::BeginTrial { .. }
                | Request::BeginLifetime { .. }
                | Request::Stop) => {
                    *self.carried = Some(next);
                    return Err(ArenaError::Abandoned);
                }
            }
        }
    }
}

impl<K: RobotTask> Brain<K> {
    /// Serves an operator (`sim-host operator`) for a robot with its own `body`
    /// (camera, wheels, control tick) until the operator sends
    /// [`Stop`](Request::Stop) (answered, then `Ok`) or the link fails. Outside a
    /// trial: `Hello` (the link answers it), `BeginLifetime`, `BeginTrial` (which runs
    /// the whole trial on the body), `Status`, and `Outcome` for the trial that ended
    /// last; see the [module docs](self).
    pub fn serve_operated<T, B>(
        &mut self,
        link: &mut Link<K, T>,
        body: &mut B,
    ) -> Result<(), LinkError<T::Error>>
    where
        T: Read + Write,
        B: Sensor<Observation = K::Sensed> + Actuator<Command = K::Actuated> + ControlClock,
    {
        let mut finished: Option<(u32, Finished<K>)> = None;
        loop {
            let request = match self.carried.take() {
                Some(request) => request,
                None => link.recv()?,
            };
            match request {
                Request::Hello { .. } => {}
                Request::BeginLifetime {
                    controller,
                    seed,
                    window,
                    max_steps,
                } => {
                    finished = None;
                    let reply = self.begin_lifetime(controller, seed, window, max_steps);
                    link.reply(&reply)?;
                }
                Request::BeginTrial { trial } => {
                    finished = self.operated_trial(link, body, trial)?.map(|f| (trial, f));
                }
                Request::Outcome { trial } => match finished {
                    Some((t, Finished::TimedOut(report))) if t == trial => {
                        link.reply(&Reply::Outcome { trial, report })?
                    }
                    Some((t, Finished::Failed)) if t == trial => link.refuse(Refusal::Hardware)?,
                    _ => link.refuse(Refusal::NotInTrial)?,
                },
                Request::Observe { .. }
                | Request::EndTrial { .. }
                | Request::AbandonTrial { .. } => link.refuse(Refusal::NotInTrial)?,
                Request::Status => {
                    let status = self.status(link.stats());
                    link.reply(&Reply::Status(status))?;
                }
                Request::Stop => {
                    // A body that will not stop has nothing better to say than Stopped.
                    let _ = body.stop();
                    link.reply(&Reply::Stopped)?;
                    return Ok(());
                }
            }
        }
    }

    /// Runs trial `trial` (its `BeginTrial` pending) on the body; returns how it
    /// ended when that is for a later `Outcome` poll to tell (a timeout, a failed body).
    /// Not inlined, nor its trials: a firmware's session loop stays small.
    #[inline(never)]
    fn operated_trial<T, B>(
        &mut self,
        link: &mut Link<K, T>,
        body: &mut B,
        trial: u32,
    ) -> Result<Option<Finished<K>>, LinkError<T::Error>>
    where
        T: Read + Write,
        B: Sensor<Observation = K::Sensed> + Actuator<Command = K::Actuated> + ControlClock,
    {
        let kind = match self.may_begin(trial) {
            Ok((kind, _)) => kind,
            Err(code) => {
                link.refuse(code)?;
                return Ok(None);
            }
        };
        let Some(lifetime) = self.lifetime.as_mut() else {
            link.refuse(Refusal::NoLifetime)?;
            return Ok(None);
        };
        let mut robot = Operated {
            link,
            body,
            trial,
            steps: 0,
            end: None,
            carried: &mut self.carried,
            record: lifetime.record,
            kind,
        };
        let ran = Self::run(&mut self.controllers, lifetime, trial, &mut robot, |r| {
            r.end
        });
        // `run` counted the trial, the body its steps.
        lifetime.record.steps = robot.record.steps;
        let (end, steps, link) = (robot.end, robot.steps, robot.link);
        match ran {
            // The `EndTrial` is pending when the robot ended on an event and the
            // operator said its worth; otherwise (a timeout) nothing is, and an
            // `Outcome` poll asks.
            Ran::Acked(ack) if end.is_some() => {
                link.reply(&Reply::TrialEnded(ack))?;
                Ok(None)
            }
            Ran::Acked(ack) => Ok(Some(Finished::TimedOut(TrialReport::TimedOut {
                steps,
                ack,
            }))),
            Ran::Failed(LoopError::Arena(e)) => match e {
                ArenaError::Link(e) => Err(e),
                ArenaError::Abandoned => Ok(None),
                ArenaError::Stop => Ok(Some(Finished::Failed)),
            },
            // The robot's own hardware failed (or the task refused its reading).
            Ran::Failed(_) if end.is_some() => {
                // The wheels failed to stop after the operator's answer.
                link.refuse(Refusal::Hardware)?;
                Ok(None)
            }
            Ran::Failed(_) => Ok(Some(Finished::Failed)),
        }
    }
}
