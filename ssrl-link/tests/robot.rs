//! The robot's `Link`: sessions, duplicates, refusals, and what reaches the application.

mod common;

use common::{Drained, MemIo, decode_replies, encoded, frame_around};
use ssrl_link::frame::Frame;
use ssrl_link::paper::{Paper, Reply, Request, TrialResult};
use ssrl_link::*;

fn link() -> Link<Paper, MemIo> {
    Link::<Paper, _>::new(MemIo::default())
}

/// Puts `request` with `seq` on the link's input.
fn send(link: &mut Link<Paper, MemIo>, seq: u16, request: &Request) {
    link.transport_mut().rx.extend(encoded(seq, request));
}

/// Takes the replies the link wrote so far.
fn replies(link: &mut Link<Paper, MemIo>) -> Vec<Frame<Reply>> {
    let tx = std::mem::take(&mut link.transport_mut().tx);
    decode_replies(&tx)
}

fn hello() -> Request {
    Request::Hello {
        version: PROTOCOL_VERSION,
    }
}

fn ack() -> Reply {
    Reply::HelloAck(HelloAck {
        version: PROTOCOL_VERSION,
        task: Paper::ID,
    })
}

#[test]
fn requests_before_hello_are_refused() {
    let mut link = link();
    send(&mut link, 5, &Request::BeginTrial { trial: 0 });
    assert_eq!(link.recv(), Err(LinkError::Io(Drained)));
    assert_eq!(
        replies(&mut link),
        vec![Frame {
            seq: 5,
            message: Reply::Refused(Refusal::NoSession)
        }]
    );
    assert_eq!(link.stats().delivered, 0);
    assert_eq!(link.stats().refusals, 1);
}

#[test]
fn hello_is_answered_and_reported() {
    let mut link = link();
    send(&mut link, 1, &hello());
    assert_eq!(link.recv(), Ok(hello()));
    assert_eq!(
        replies(&mut link),
        vec![Frame {
            seq: 1,
            message: ack()
        }]
    );
    // Hello needs no reply from the application.
    assert_eq!(link.reply(&Reply::Stopped), Err(LinkError::NothingToAnswer));
    // A resent Hello (its ack was lost) is answered again, not reported again.
    send(&mut link, 1, &hello());
    assert_eq!(link.recv(), Err(LinkError::Io(Drained)));
    assert_eq!(
        replies(&mut link),
        vec![Frame {
            seq: 1,
            message: ack()
        }]
    );
    assert_eq!((link.stats().sessions, link.stats().duplicates), (1, 1));
}

#[test]
fn a_hello_of_another_version_is_refused() {
    let mut link = link();
    send(
        &mut link,
        1,
        &Request::Hello {
            version: PROTOCOL_VERSION + 1,
        },
    );
    assert_eq!(link.recv(), Err(LinkError::Io(Drained)));
    assert_eq!(
        replies(&mut link),
        vec![Frame {
            seq: 1,
            message: Reply::Refused(Refusal::UnsupportedVersion)
        }]
    );
    assert_eq!(link.stats().sessions, 0);
}

#[test]
fn a_repeated_request_is_answered_from_the_cache_only() {
    let mut link = link();
    send(&mut link, 1, &hello());
    link.recv().unwrap();
    send(
        &mut link,
        2,
        &Request::EndTrial {
            trial: 0,
            steps: 3,
            result: TrialResult::TimedOut,
        },
    );
    let request = link.recv().unwrap();
    assert!(matches!(request, Request::EndTrial { .. }));
    let answer = Reply::TrialEnded(TrialEndAck {
        trial: 0,
        reward: -0.25,
        expected_reward: Some(0.0),
        update: Update::Applied,
    });
    link.reply(&answer).unwrap();
    // The host did not get the ack and resends: twice.
    send(
        &mut link,
        2,
        &Request::EndTrial {
            trial: 0,
            steps: 3,
            result: TrialResult::TimedOut,
        },
    );
    send(
        &mut link,
        2,
        &Request::EndTrial {
            trial: 0,
            steps: 3,
            result: TrialResult::TimedOut,
        },
    );
    assert_eq!(
        link.recv(),
        Err(LinkError::Io(Drained)),
        "the application sees it once"
    );
    let got = replies(&mut link);
    assert_eq!(got.len(), 4);
    assert!(got[1..].iter().all(|f| f.seq == 2 && f.message == answer));
    assert_eq!(link.stats().duplicates, 2);
    assert_eq!(link.stats().delivered, 2);
}

#[test]
fn stale_requests_are_dropped_and_gaps_counted() {
    let mut link = link();
    send(&mut link, 100, &hello());
    link.recv().unwrap();
    send(&mut link, 99, &Request::Status);
    send(&mut link, 103, &Request::Status);
    assert_eq!(link.recv(), Ok(Request::Status));
    link.reply(&Reply::Stopped).unwrap();
    assert_eq!((link.stats().stale, link.stats().gaps), (1, 1));
    // Sequence numbers wrap: 65535 → 0 is the next one.
    let mut link = self::link();
    send(&mut link, u16::MAX, &hello());
    link.recv().unwrap();
    send(&mut link, 0, &Request::Stop);
    assert_eq!(link.recv(), Ok(Request::Stop));
    assert_eq!(link.stats().gaps, 0);
}

#[test]
fn an_unanswered_request_is_refused_by_the_link() {
    let mut link = link();
    send(&mut link, 1, &hello());
    link.recv().unwrap();
    send(&mut link, 2, &Request::Status);
    assert_eq!(link.recv(), Ok(Request::Status));
    // The application forgets to answer and asks for the next request.
    send(&mut link, 3, &Request::Stop);
    assert_eq!(link.recv(), Ok(Request::Stop));
    let got = replies(&mut link);
    assert_eq!(
        got[1],
        Frame {
            seq: 2,
            message: Reply::Refused(Refusal::Unanswered)
        }
    );
    link.refuse(Refusal::Unsupported).unwrap();
    assert_eq!(
        replies(&mut link),
        vec![Frame {
            seq: 3,
            message: Reply::Refused(Refusal::Unsupported)
        }]
    );
}

#[test]
fn sound_but_unusable_frames_are_refused_with_their_seq() {
    let mut link = link();
    send(&mut link, 1, &hello());
    link.recv().unwrap();
    replies(&mut link);
    let (v, h, r) = (
        PROTOCOL_VERSION,
        Direction::HostToRobot as u8,
        Direction::RobotToHost as u8,
    );
    let (p, o) = (Paper::ID, ssrl_link::obstacle::Obstacle::ID);
    for (payload, code) in [
        (vec![v + 1, h, p, 2, 0, 5], Refusal::UnsupportedVersion),
        (vec![v, h, p, 3, 0, 42], Refusal::UnknownRequest),
        (vec![v, h, p, 4, 0, 1], Refusal::MalformedRequest),
        (vec![v, h, p, 5, 0, 4, 0], Refusal::MalformedRequest),
        // A sound obstacle-task Status: another task's, never taken for this one's.
        (vec![v, h, o, 6, 0, 4], Refusal::WrongTask),
    ] {
        let seq = u16::from_le_bytes([payload[3], payload[4]]);
        link.transport_mut().rx.extend(frame_around(&payload));
        assert_eq!(link.recv(), Err(LinkError::Io(Drained)));
        assert_eq!(
            replies(&mut link),
            vec![Frame {
                seq,
                message: Reply::Refused(code)
            }]
        );
    }
    // An echo of a reply gets no answer; line noise gets Garbled (with the
    // session's last sequence number), so the host resends at once.
    link.transport_mut()
        .rx
        .extend(frame_around(&[v, r, p, 6, 0, 6]));
    link.transport_mut().rx.extend([9, 9, 9, 0]);
    assert_eq!(link.recv(), Err(LinkError::Io(Drained)));
    assert_eq!(
        replies(&mut link),
        vec![Frame {
            seq: 1,
            message: Reply::Garbled
        }]
    );
    assert_eq!(link.stats().garbled, 1);
    let errors = link.stats().frame_errors;
    assert_eq!(
        (
            errors.wrong_version,
            errors.unknown_message,
            errors.malformed,
            errors.non_canonical
        ),
        (1, 1, 1, 1)
    );
    assert_eq!(
        (
            errors.wrong_direction,
            errors.bad_cobs,
            errors.wrong_task,
            errors.total()
        ),
        (1, 1, 1, 7)
    );
    assert_eq!(
        link.stats().delivered,
        1,
        "none of them reached the application"
    );
}

#[test]
fn a_new_hello_restarts_the_session() {
    let mut link = link();
    send(&mut link, 500, &hello());
    link.recv().unwrap();
    send(&mut link, 501, &Request::Status);
    link.recv().unwrap();
    link.reply(&Reply::Stopped).unwrap();
    // The host restarted and begins again at 1: an older number, but a Hello.
    send(&mut link, 1, &hello());
    assert_eq!(link.recv(), Ok(hello()));
    send(&mut link, 2, &Request::Status);
    assert_eq!(link.recv(), Ok(Request::Status));
    assert_eq!(link.stats().sessions, 2);
}

#[test]
fn a_closed_transport_and_a_zero_write_are_errors() {
    let wire = encoded(1, &hello());
    let mut out = [0u8; 64];
    let mut link = Link::<Paper, _>::new(Duplex {
        rx: &wire[..],
        tx: &mut out[..],
    });
    assert_eq!(link.recv(), Ok(hello()));
    assert_eq!(link.recv(), Err(LinkError::Closed));
    // A full slice reports an error; a writer that takes nothing is WriteZero.
    let mut small = [0u8; 4];
    let mut link = Link::<Paper, _>::new(Duplex {
        rx: &wire[..],
        tx: &mut small[..],
    });
    assert!(matches!(
        link.recv(),
        Err(LinkError::Io(DuplexError::Write(_)))
    ));
    struct Stuck;
    impl embedded_io::ErrorType for Stuck {
        type Error = embedded_io::ErrorKind;
    }
    impl embedded_io::Write for Stuck {
        fn write(&mut self, _: &[u8]) -> Result<usize, Self::Error> {
            Ok(0)
        }
        fn flush(&mut self) -> Result<(), Self::Error> {
            Ok(())
        }
    }
    let mut link = Link::<Paper, _>::new(Duplex {
        rx: &wire[..],
        tx: Stuck,
    });
    assert_eq!(link.recv(), Err(LinkError::WriteZero));
}

#[test]
fn learner_errors_map_to_refusals() {
    assert_eq!(
        Refusal::from(ssrl_nostd::Error::NonFiniteReward),
        Refusal::NonFiniteReward
    );
    assert_eq!(
        Refusal::from(ssrl_nostd::Error::RewardOutOfRange),
        Refusal::RewardOutOfRange
    );
    assert_eq!(
        Refusal::from(ssrl_nostd::Error::NonFiniteUpdate),
        Refusal::NonFiniteUpdate
    );
}

#[test]
fn an_embedded_io_06_transport_works_through_the_adapter() {
    use embedded_io_06 as eio06;
    struct Uart06 {
        rx: Vec<u8>,
        tx: Vec<u8>,
    }
    impl eio06::ErrorType for Uart06 {
        type Error = eio06::ErrorKind;
    }
    impl eio06::Read for Uart06 {
        fn read(&mut self, buf: &mut [u8]) -> Result<usize, Self::Error> {
            if self.rx.is_empty() {
                return Err(eio06::ErrorKind::TimedOut);
            }
            let n = buf.len().min(self.rx.len());
            buf[..n].copy_from_slice(&self.rx[..n]);
            self.rx.drain(..n);
            Ok(n)
        }
    }
    impl eio06::Write for Uart06 {
        fn write(&mut self, buf: &[u8]) -> Result<usize, Self::Error> {
            self.tx.extend_from_slice(buf);
            Ok(buf.len())
        }
        fn flush(&mut self) -> Result<(), Self::Error> {
            Ok(())
        }
    }
    let mut link = Link::<Paper, _>::new(io06::Io06(Uart06 {
        rx: encoded(1, &hello()),
        tx: Vec::new(),
    }));
    assert_eq!(link.recv(), Ok(hello()));
    let err = link.recv().unwrap_err();
    assert!(matches!(
        err,
        LinkError::Io(io06::Io06Error(eio06::ErrorKind::TimedOut))
    ));
    assert_eq!(
        embedded_io::Error::kind(&io06::Io06Error(eio06::ErrorKind::TimedOut)),
        embedded_io::ErrorKind::TimedOut
    );
    let tx = link.into_inner().0.tx;
    assert_eq!(
        decode_replies(&tx),
        vec![Frame {
            seq: 1,
            message: ack()
        }]
    );
}

#[test]
fn refusing_a_stray_frame_keeps_the_cached_reply() {
    let mut link = link();
    send(&mut link, 1, &hello());
    link.recv().unwrap();
    send(&mut link, 2, &Request::BeginTrial { trial: 0 });
    link.recv().unwrap();
    link.reply(&Reply::TrialBegun { trial: 0 }).unwrap();
    // A sound frame of an unknown kind, then a Hello of another version, then the
    // host's resend of request 2 (its answer was lost).
    link.transport_mut().rx.extend(frame_around(&[
        PROTOCOL_VERSION,
        Direction::HostToRobot as u8,
        Paper::ID,
        3,
        0,
        99,
    ]));
    send(
        &mut link,
        4,
        &Request::Hello {
            version: PROTOCOL_VERSION + 1,
        },
    );
    send(&mut link, 2, &Request::BeginTrial { trial: 0 });
    assert_eq!(link.recv(), Err(LinkError::Io(Drained)));
    let got = replies(&mut link);
    assert_eq!(
        got[2..],
        [
            Frame {
                seq: 3,
                message: Reply::Refused(Refusal::UnknownRequest)
            },
            Frame {
                seq: 4,
                message: Reply::Refused(Refusal::UnsupportedVersion)
            },
            Frame {
                seq: 2,
                message: Reply::TrialBegun { trial: 0 }
            },
        ]
    );
    assert_eq!(link.stats().duplicates, 1);
}

#[test]
fn the_link_fits_a_small_robot() {
    // The robot's whole link state besides its transport, on this 64-bit host (the
    // docs quote it; a 32-bit target's `usize` fields make it 16 bytes smaller).
    let size = std::mem::size_of::<Link<Paper, ()>>();
    assert_eq!(size, 280);
}
