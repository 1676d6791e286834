//! The host's end against robots that misbehave: silence, late repeats, refusals,
//! wrong answers, torn snapshots.

mod common;

use std::time::Duration;

use common::encoded;
use common::sim::{Robot, SimClock, Wire};
use ssrl_link::frame::{Frame, RequestDecoder};
use ssrl_link::host::{Host, HostConfig, HostError};
use ssrl_link::paper::{PackedLine, Paper, Reply, Request};
use ssrl_link::*;

/// A robot that answers each decoded request with what `answer` returns (raw
/// frames, so it can say anything, with any sequence number).
struct Raw<F> {
    decoder: RequestDecoder<Paper>,
    answer: F,
    requests: Vec<Frame<Request>>,
}

impl<F: FnMut(&Frame<Request>, usize) -> Vec<(u16, Reply)>> Robot for Raw<F> {
    fn pump(&mut self, input: &[u8]) -> Vec<u8> {
        let mut out = Vec::new();
        for frame in self
            .decoder
            .frames(input)
            .filter_map(Result::ok)
            .collect::<Vec<_>>()
        {
            let n = self.requests.len();
            for (seq, reply) in (self.answer)(&frame, n) {
                out.extend(encoded(seq, &reply));
            }
            self.requests.push(frame);
        }
        out
    }
}

const TIMEOUT: Duration = Duration::from_millis(20);
const READ_STEP: Duration = Duration::from_millis(5);

fn new_host<F>(tries: u32, answer: F) -> (Host<Paper, Wire<Raw<F>>, SimClock>, SimClock)
where
    F: FnMut(&Frame<Request>, usize) -> Vec<(u16, Reply)>,
{
    let clock = SimClock::default();
    let robot = Raw {
        decoder: RequestDecoder::<Paper>::new(),
        answer,
        requests: Vec::new(),
    };
    let wire = Wire::new(robot, clock.clone(), READ_STEP);
    let config = HostConfig {
        reply_timeout: TIMEOUT,
        tries,
    };
    (
        Host::<Paper, _, _>::with_clock(wire, config, clock.clone()),
        clock,
    )
}

#[test]
fn a_silent_robot_is_given_up_after_every_try() {
    let (mut host, clock) = new_host(4, |_, _| vec![]);
    match host.status() {
        Err(HostError::Timeout { seq: 1, tries: 4 }) => {}
        other => panic!("{other:?}"),
    }
    let stats = host.stats();
    assert_eq!(
        (
            stats.frames_sent,
            stats.resends,
            stats.timeouts,
            stats.give_ups
        ),
        (4, 3, 4, 1)
    );
    // Simulated time: four tries of one timeout each, nothing more.
    assert_eq!(clock.0.get(), 4 * TIMEOUT);
    // Every try sent the same frame (same sequence number) to the robot.
    let robot = &host.transport().robot;
    assert_eq!(robot.requests.len(), 4);
    assert!(
        robot
            .requests
            .iter()
            .all(|f| f.seq == 1 && f.message == Request::Status)
    );
    // The next request has a new number.
    let _ = host.stop();
    assert_eq!(host.transport().robot.requests[4].seq, 2);
}

#[test]
fn a_reply_on_the_third_try_is_taken() {
    let (mut host, clock) = new_host(5, |f, n| {
        if n >= 2 {
            vec![(f.seq, Reply::Stopped)]
        } else {
            vec![]
        }
    });
    host.stop().unwrap();
    assert_eq!((host.stats().frames_sent, host.stats().timeouts), (3, 2));
    assert_eq!(clock.0.get(), 2 * TIMEOUT);
}

#[test]
fn late_repeats_and_foreign_numbers_are_dropped() {
    // Each answer comes with a repeat of the previous one and one for a made-up number.
    let (mut host, _) = new_host(2, |f, _| {
        vec![
            (f.seq.wrapping_sub(1), Reply::Stopped),
            (f.seq.wrapping_add(7), Reply::Stopped),
            (
                f.seq,
                Reply::TrialBegun {
                    trial: f.seq as u32,
                },
            ),
        ]
    });
    host.begin_trial(1).unwrap();
    host.begin_trial(2).unwrap();
    host.drain_input().unwrap();
    let stats = host.stats();
    assert_eq!(
        (stats.replies, stats.stale, stats.frames_ok, stats.resends),
        (2, 4, 6, 0)
    );
}

#[test]
fn refusals_and_wrong_answers_are_typed() {
    let (mut host, _) = new_host(2, |f, _| {
        let reply = match f.message {
            Request::Hello { .. } => Reply::HelloAck(HelloAck {
                version: PROTOCOL_VERSION + 1,
                task: Paper::ID,
            }),
            Request::BeginTrial { trial } => Reply::TrialBegun { trial: trial + 1 },
            Request::Observe { .. } => Reply::Refused(Refusal::NotInTrial),
            Request::Status => Reply::Stopped,
            _ => Reply::Refused(Refusal::Unsupported),
        };
        vec![(f.seq, reply)]
    });
    assert!(
        matches!(host.hello(), Err(HostError::Version { robot }) if robot == PROTOCOL_VERSION + 1)
    );
    match host.begin_trial(3) {
        Err(HostError::Unexpected { request, reply }) => {
            assert_eq!(request, "BeginTrial");
            assert_eq!(reply, format!("{:?}", Reply::TrialBegun { trial: 4 }));
        }
        other => panic!("{other:?}"),
    }
    assert!(matches!(
        host.step(0, PackedLine::default()),
        Err(HostError::Refused(Refusal::NotInTrial))
    ));
    let err = host.status().unwrap_err();
    assert!(matches!(err, HostError::Unexpected { .. }), "{err:?}");
    // The request by kind, the reply in full.
    assert_eq!(
        err.to_string(),
        "the robot answered Stopped to Status, which does not answer it (a robot of another build, or out of step with this host)"
    );
    assert!(matches!(
        host.stop(),
        Err(HostError::Refused(Refusal::Unsupported))
    ));
    // The raw request API hands refusals back as replies.
    assert_eq!(
        host.request(&Request::Stop).unwrap(),
        Reply::Refused(Refusal::Unsupported)
    );
    let err = host.stop().unwrap_err();
    assert_eq!(
        err.to_string(),
        "the robot refused: the robot does not implement this request (Unsupported)"
    );
}

#[test]
fn an_echoing_line_is_never_taken_for_the_robot() {
    // A loop-back cable: the host reads its own requests back.
    struct Echo(Vec<u8>);
    impl std::io::Read for Echo {
        fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
            if self.0.is_empty() {
                return Err(std::io::ErrorKind::TimedOut.into());
            }
            let n = buf.len().min(self.0.len());
            buf[..n].copy_from_slice(&self.0[..n]);
            self.0.drain(..n);
            Ok(n)
        }
    }
    impl std::io::Write for Echo {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            self.0.extend_from_slice(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    let config = HostConfig {
        reply_timeout: Duration::ZERO,
        tries: 3,
    };
    let mut host = Host::<Paper, _>::new(Echo(Vec::new()), config);
    assert!(matches!(host.status(), Err(HostError::Timeout { .. })));
    assert_eq!(host.stats().frame_errors.wrong_direction, 3);
    assert_eq!(host.stats().frames_ok, 0);
}

#[test]
fn a_closed_transport_ends_the_request() {
    struct Closed;
    impl std::io::Read for Closed {
        fn read(&mut self, _: &mut [u8]) -> std::io::Result<usize> {
            Ok(0)
        }
    }
    impl std::io::Write for Closed {
        fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
            Ok(buf.len())
        }
        fn flush(&mut self) -> std::io::Result<()> {
            Ok(())
        }
    }
    let mut host = Host::<Paper, _>::new(Closed, HostConfig::default());
    assert!(matches!(host.status(), Err(HostError::Closed)));
}

#[test]
fn a_robot_of_another_version_is_recognised_at_once() {
    // The robot answers every request in version + 1 framing (same header layout).
    let clock = SimClock::default();
    struct NewerRobot(RequestDecoder<Paper>);
    impl Robot for NewerRobot {
        fn pump(&mut self, input: &[u8]) -> Vec<u8> {
            let mut out = Vec::new();
            for frame in self
                .0
                .frames(input)
                .filter_map(Result::ok)
                .collect::<Vec<_>>()
            {
                let [lo, hi] = frame.seq.to_le_bytes();
                out.extend(common::frame_around(&[
                    PROTOCOL_VERSION + 1,
                    b'R',
                    Paper::ID,
                    lo,
                    hi,
                    6,
                ]));
            }
            out
        }
    }
    let wire = Wire::new(
        NewerRobot(RequestDecoder::<Paper>::new()),
        clock.clone(),
        READ_STEP,
    );
    let config = HostConfig {
        reply_timeout: TIMEOUT,
        tries: 5,
    };
    let mut host = Host::<Paper, _, _>::with_clock(wire, config, clock);
    assert!(
        matches!(host.hello(), Err(HostError::Version { robot }) if robot == PROTOCOL_VERSION + 1)
    );
    assert_eq!(host.stats().frames_sent, 1, "no retries");
    assert_eq!(host.stats().frame_errors.wrong_version, 1);
}

#[test]
fn a_robot_of_another_task_is_recognised_at_once() {
    // An obstacle-task robot: the link refuses the camera task's frames, in frames of
    // its own task, which the camera task's host recognises without retrying.
    let clock = SimClock::default();
    struct ObstacleRobot(ssrl_link::Link<ssrl_link::obstacle::Obstacle, common::MemIo>);
    impl Robot for ObstacleRobot {
        fn pump(&mut self, input: &[u8]) -> Vec<u8> {
            self.0.transport_mut().rx.extend(input.iter().copied());
            while !self.0.transport().rx.is_empty() {
                let _ = self.0.recv();
            }
            std::mem::take(&mut self.0.transport_mut().tx)
        }
    }
    let robot = ObstacleRobot(ssrl_link::Link::new(common::MemIo::default()));
    let wire = Wire::new(robot, clock.clone(), READ_STEP);
    let config = HostConfig {
        reply_timeout: TIMEOUT,
        tries: 5,
    };
    let mut host = Host::<Paper, _, _>::with_clock(wire, config, clock);
    let err = host.hello().unwrap_err();
    assert!(
        matches!(err, HostError::Task { robot: 2, host: 1 }),
        "{err:?}"
    );
    assert_eq!(host.stats().frames_sent, 1, "no retries");
    assert_eq!(host.stats().frame_errors.wrong_task, 1);
    let robot = &host.transport().robot.0;
    assert_eq!(robot.stats().frame_errors.wrong_task, 1);
    assert_eq!(robot.stats().refusals, 1, "refused as another task's");
}
