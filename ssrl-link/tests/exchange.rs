//! The host and the robot's `Link` over an in-memory wire, with and without faults:
//! a scripted lifetime of trials completes, every request reaches the robot's
//! application exactly once, and the decoders accept exactly the frames the fault
//! injector left intact.

mod common;

use std::time::Duration;

use common::sim::{Robot, SimClock, Wire};
use common::{Drained, MemIo};
use rand_core::{Rng, SeedableRng};
use rand_xoshiro::Xoshiro256PlusPlus;
use ssrl_link::fault::{FaultRates, FaultStats, Faulty};
use ssrl_link::host::{Host, HostConfig, HostError, HostStats};
use ssrl_link::paper::{Light, PackedLine, Paper, Reply, Request, StepAction, TrialResult};
use ssrl_link::*;
use ssrl_nostd::paper::vision::{CAMERA_PIXELS, LightColour, Pixel};

/// t_m of the scripted trials.
const MAX_STEPS: u32 = 30;
/// The timeout penalty.
const PENALTY: f32 = -0.25;

/// The scripted robot's policy: speeds from the pixel counts, so the host can check
/// every answer.
fn policy(step: u32, line: &[Pixel; CAMERA_PIXELS]) -> WheelSpeeds {
    let count = |p: Pixel| line.iter().filter(|&&q| q == p).count() as f32;
    WheelSpeeds {
        left_cm_s: 0.2 * count(Pixel::RED) - 0.1 * step as f32,
        right_cm_s: 0.2 * (count(Pixel::GREEN) + count(Pixel::BLUE)) - 6.0,
    }
}

/// The light a line shows everywhere (at least 55 of 60 pixels), if any.
fn light_seen(line: &[Pixel; CAMERA_PIXELS]) -> Option<LightColour> {
    LightColour::ALL
        .into_iter()
        .find(|&c| line.iter().filter(|&&p| p == Pixel::Light(c)).count() >= 55)
}

/// Eq. 8 with the scripted t_m.
fn reward(steps: u32, result: TrialResult) -> f32 {
    match result {
        TrialResult::Ended {
            value: raw_value, ..
        } => (MAX_STEPS - steps.min(MAX_STEPS)) as f32 / MAX_STEPS as f32 * raw_value,
        TrialResult::TimedOut => PENALTY,
    }
}

/// A robot application behind a real `Link`: it checks the order of everything it
/// is asked, and logs what it carried out.
struct ScriptedRobot {
    link: Link<Paper, MemIo>,
    in_trial: Option<u32>,
    next_trial: u32,
    next_step: u32,
    /// What the robot reported as the trial's end: the light (or none) and the step.
    seen_end: Option<(Option<LightColour>, u32)>,
    rewards: Vec<f32>,
    steps_total: u64,
    /// Every (trial, step) the application carried out, in order.
    camera_log: Vec<(u32, u32)>,
    sessions_seen: u32,
}

impl ScriptedRobot {
    fn new() -> Self {
        ScriptedRobot {
            link: Link::<Paper, _>::new(MemIo::default()),
            in_trial: None,
            next_trial: 0,
            next_step: 0,
            seen_end: None,
            rewards: Vec::new(),
            steps_total: 0,
            camera_log: Vec::new(),
            sessions_seen: 0,
        }
    }

    fn digest(&self) -> u64 {
        self.rewards.iter().fold(0xcbf2_9ce4_8422_2325u64, |h, r| {
            (h ^ u64::from(r.to_bits())).wrapping_mul(0x100_0000_01b3)
        })
    }

    fn answer(&mut self, request: Request) -> Option<Reply> {
        Some(match request {
            Request::Hello { .. } => {
                self.sessions_seen += 1;
                self.in_trial = None;
                return None;
            }
            Request::BeginTrial { trial } => {
                if self.in_trial.is_some() {
                    Reply::Refused(Refusal::InTrial)
                } else if trial != self.next_trial {
                    Reply::Refused(Refusal::OutOfOrder)
                } else {
                    self.in_trial = Some(trial);
                    self.next_step = 0;
                    self.seen_end = None;
                    Reply::TrialBegun { trial }
                }
            }
            // This test robot's host is its body: nothing to poll.
            Request::Outcome { .. } => Reply::Refused(Refusal::Unsupported),
            Request::Observe {
                step,
                observation: line,
            } => match self.in_trial {
                None => Reply::Refused(Refusal::NotInTrial),
                Some(_) if step != self.next_step || self.seen_end.is_some() => {
                    Reply::Refused(Refusal::OutOfOrder)
                }
                Some(trial) => {
                    self.camera_log.push((trial, step));
                    self.next_step += 1;
                    let line = line.unpack();
                    let action = if let Some(colour) = light_seen(&line) {
                        self.seen_end = Some((Some(colour), step));
                        StepAction::Ended(Light(colour))
                    } else if step == MAX_STEPS {
                        self.seen_end = Some((None, step));
                        StepAction::OutOfSteps
                    } else {
                        self.steps_total += 1;
                        StepAction::Drive(policy(step, &line))
                    };
                    Reply::Step { step, action }
                }
            },
            Request::EndTrial {
                trial,
                steps,
                result,
            } => {
                let consistent = match (self.seen_end, result) {
                    (
                        Some((Some(c), s)),
                        TrialResult::Ended {
                            event: Light(colour),
                            ..
                        },
                    ) => c == colour && s == steps,
                    (Some((None, s)), TrialResult::TimedOut) => s == steps,
                    _ => false,
                };
                if self.in_trial != Some(trial) {
                    Reply::Refused(Refusal::NotInTrial)
                } else if !consistent {
                    Reply::Refused(Refusal::Mismatch)
                } else {
                    let r = reward(steps, result);
                    let expected = if self.rewards.is_empty() {
                        0.0
                    } else {
                        self.rewards.iter().sum::<f32>() / self.rewards.len() as f32
                    };
                    self.rewards.push(r);
                    self.in_trial = None;
                    self.next_trial += 1;
                    Reply::TrialEnded(TrialEndAck {
                        trial,
                        reward: r,
                        expected_reward: Some(expected),
                        update: Update::Applied,
                    })
                }
            }
            Request::Status => Reply::Status(Status {
                version: PROTOCOL_VERSION,
                controller: None,
                in_trial: self.in_trial,
                trials: self.rewards.len() as u32,
                refused: 0,
                abandoned: 0,
                steps: self.steps_total,
                digest: self.digest(),
                healthy: true,
                last_end: None,
                link: self.link.stats().counters(),
            }),
            // This scripted robot has no lifetimes (the brain's tests cover them).
            Request::BeginLifetime { .. } | Request::AbandonTrial { .. } => {
                Reply::Refused(Refusal::Unsupported)
            }
            Request::Stop => Reply::Stopped,
        })
    }
}

impl Robot for ScriptedRobot {
    fn pump(&mut self, input: &[u8]) -> Vec<u8> {
        self.link.transport_mut().rx.extend(input);
        loop {
            match self.link.recv() {
                Ok(request) => {
                    if let Some(reply) = self.answer(request) {
                        self.link
                            .reply(&reply)
                            .expect("a memory transport takes everything");
                    }
                }
                Err(LinkError::Io(Drained)) => break,
                Err(e) => panic!("link failed: {e:?}"),
            }
        }
        std::mem::take(&mut self.link.transport_mut().tx)
    }
}

type TestHost = Host<Paper, Faulty<Wire<ScriptedRobot>>, SimClock>;

fn host(seed: u64, (to_robot, to_host): (FaultRates, FaultRates), tries: u32) -> TestHost {
    let clock = SimClock::default();
    let wire = Wire::new(
        ScriptedRobot::new(),
        clock.clone(),
        Duration::from_millis(5),
    );
    let faulty = Faulty::new(wire, seed, to_robot, to_host);
    let config = HostConfig {
        reply_timeout: Duration::from_millis(20),
        tries,
    };
    Host::<Paper, _, _>::with_clock(faulty, config, clock)
}

/// The host's side of a scripted lifetime: `trials` trials over a seeded arena, every
/// answer checked against what the robot must reply.
fn run_lifetime(host: &mut TestHost, trials: u32, seed: u64) -> Result<u32, HostError> {
    let mut arena = Xoshiro256PlusPlus::seed_from_u64(seed);
    let ack = host.hello()?;
    assert_eq!(
        ack,
        HelloAck {
            version: PROTOCOL_VERSION,
            task: Paper::ID,
        }
    );
    let mut rewards: Vec<f32> = Vec::new();
    let mut steps_total = 0u64;
    let mut camera_frames = 0;
    for trial in 0..trials {
        host.begin_trial(trial)?;
        // The light comes into full view at a random step, or never.
        let reach_at = arena.next_u32() % (MAX_STEPS + 10);
        let colour = LightColour::ALL[(arena.next_u32() % 3) as usize];
        let mut step = 0;
        let (steps, result) = loop {
            let mut line = [Pixel::Background; CAMERA_PIXELS];
            if step == reach_at {
                line = [Pixel::Light(colour); CAMERA_PIXELS];
            } else {
                for p in line.iter_mut() {
                    *p = match arena.next_u32() % 8 {
                        0 => Pixel::RED,
                        1 => Pixel::GREEN,
                        2 => Pixel::BLUE,
                        _ => Pixel::Background,
                    };
                }
            }
            let action = host.step(step, PackedLine::pack(&line))?;
            camera_frames += 1;
            match action {
                StepAction::Drive(speeds) => {
                    assert_eq!(speeds, policy(step, &line), "trial {trial} step {step}");
                    steps_total += 1;
                }
                StepAction::Ended(Light(c)) => {
                    assert_eq!((c, step), (colour, reach_at));
                    break (
                        step,
                        TrialResult::Ended {
                            event: Light(c),
                            value: [0.9, 0.5, 0.1][c as usize],
                        },
                    );
                }
                StepAction::OutOfSteps => {
                    assert_eq!(step, MAX_STEPS);
                    break (step, TrialResult::TimedOut);
                }
            }
            step += 1;
        };
        let ack = host.end_trial(trial, steps, result)?;
        let expected = if rewards.is_empty() {
            0.0
        } else {
            rewards.iter().sum::<f32>() / rewards.len() as f32
        };
        assert_eq!(
            ack.reward.to_bits(),
            reward(steps, result).to_bits(),
            "the same reward, bit for bit"
        );
        assert_eq!(ack.expected_reward, Some(expected));
        assert_eq!(ack.update, Update::Applied);
        rewards.push(ack.reward);
        if trial % 10 == 9 {
            let status = host.status()?;
            assert_eq!((status.trials, status.steps), (trial + 1, steps_total));
        }
    }
    host.stop()?;
    host.drain_input()?;
    Ok(camera_frames)
}

/// What a run left: host, robot link, and injector counters.
struct Outcome {
    host: HostStats,
    link: LinkStats,
    to_robot: FaultStats,
    to_host: FaultStats,
    camera_frames: u32,
}

fn run(seed: u64, rates: FaultRates, trials: u32, tries: u32) -> Outcome {
    run_ways(seed, (rates, rates), trials, tries)
}

/// [`run`] with the requests' and the replies' rates apart.
fn run_ways(
    seed: u64,
    (to_robot, to_host): (FaultRates, FaultRates),
    trials: u32,
    tries: u32,
) -> Outcome {
    let mut host = host(seed, (to_robot, to_host), tries);
    let camera_frames = match run_lifetime(&mut host, trials, seed ^ 0xA5A5) {
        Ok(n) => n,
        Err(e) => panic!(
            "the lifetime failed: {e:?}\nhost {:?}\nlink {:?}\nto robot {:?}\nto host {:?}",
            host.stats(),
            host.transport().get_ref().robot.link.stats(),
            host.transport().to_peer(),
            host.transport().from_peer()
        ),
    };
    let faulty = host.transport();
    let robot = &faulty.get_ref().robot;
    // The application carried out every step once, in order, and every trial once.
    let mut expected_log = Vec::new();
    let mut last = None;
    for &(trial, step) in &robot.camera_log {
        match last {
            Some((t, s)) if t == trial => assert_eq!(step, s + 1),
            Some((t, _)) => assert_eq!((trial, step), (t + 1, 0)),
            None => assert_eq!((trial, step), (0, 0)),
        }
        last = Some((trial, step));
        expected_log.push((trial, step));
    }
    assert_eq!(robot.camera_log.len() as u32, camera_frames);
    assert_eq!(robot.rewards.len() as u32, trials);
    assert_eq!(robot.sessions_seen, 1);
    let outcome = Outcome {
        host: *host.stats(),
        link: *robot.link.stats(),
        to_robot: *faulty.to_peer(),
        to_host: *faulty.from_peer(),
        camera_frames,
    };
    // Exactly the intact frames were accepted, each way; all others were refused.
    assert_eq!(
        outcome.link.frames_ok as u64, outcome.to_robot.clean,
        "robot side"
    );
    assert_eq!(outcome.host.frames_ok, outcome.to_host.clean, "host side");
    assert_eq!(
        outcome.to_robot.delivered,
        outcome.to_robot.clean + outcome.to_robot.damaged + outcome.to_robot.run_into
    );
    assert_eq!(outcome.host.give_ups, 0);
    assert_eq!(outcome.host.replies, outcome.host.requests);
    assert_eq!(
        outcome.link.delivered as u64, outcome.host.requests,
        "each request reached the application once"
    );
    outcome
}

#[test]
fn a_clean_link_needs_no_retries() {
    let o = run(1, FaultRates::NONE, 60, 1);
    assert_eq!(o.host.resends, 0);
    assert_eq!(o.host.timeouts, 0);
    assert_eq!(o.host.stale, 0);
    assert_eq!(o.host.frame_errors.total() + o.link.frame_errors.total(), 0);
    assert_eq!(o.to_robot.clean, o.host.frames_sent);
    assert!(o.camera_frames > 60 * 10, "{}", o.camera_frames);
}

fn report(name: &str, o: &Outcome) {
    println!(
        "{name}: {} requests ({} camera frames), {} resends, {} timeouts; to robot: {} copies, {} damaged, {} run into, refused {}; to host: {} copies, {} damaged, {} run into, refused {}; robot answered {} repeats from its cache",
        o.host.requests,
        o.camera_frames,
        o.host.resends,
        o.host.timeouts,
        o.to_robot.delivered,
        o.to_robot.damaged,
        o.to_robot.run_into,
        o.link.frame_errors.total(),
        o.to_host.delivered,
        o.to_host.damaged,
        o.to_host.run_into,
        o.host.frame_errors.total(),
        o.link.duplicates,
    );
}

#[test]
fn one_percent_byte_errors() {
    let o = run(0x0001_0001, FaultRates::byte_error_rate(0.01), 60, 30);
    report("1 %", &o);
    assert!(
        o.to_robot.damaged > 20 && o.to_host.damaged > 20,
        "faults were injected"
    );
    assert!(o.link.frame_errors.total() > 0 && o.host.frame_errors.total() > 0);
    assert!(o.host.resends > 0 && o.link.duplicates > 0 && o.host.stale > 0);
}

#[test]
fn five_percent_byte_errors() {
    let o = run(0x0005_0005, FaultRates::byte_error_rate(0.05), 60, 200);
    report("5 %", &o);
    assert!(
        o.to_robot.damaged > 500 && o.to_host.damaged > 500,
        "faults were injected"
    );
    assert!(o.link.frame_errors.bad_crc > 0 && o.host.frame_errors.bad_crc > 0);
    assert!(o.to_robot.frames_truncated > 0 && o.to_host.frames_duplicated > 0);
    assert!(
        o.host.resends > o.host.requests,
        "most requests needed a resend"
    );
}

#[test]
fn every_fault_kind_alone_is_survived() {
    for (i, rates) in [
        FaultRates {
            drop_byte: 0.05,
            ..FaultRates::NONE
        },
        FaultRates {
            flip_bit: 0.05,
            ..FaultRates::NONE
        },
        FaultRates {
            duplicate_frame: 0.3,
            ..FaultRates::NONE
        },
        FaultRates {
            truncate_frame: 0.2,
            ..FaultRates::NONE
        },
    ]
    .into_iter()
    .enumerate()
    {
        let o = run(100 + i as u64, rates, 12, 100);
        assert!(o.to_robot.delivered > o.to_robot.clean || o.to_robot.frames_duplicated > 0);
    }
}

#[test]
fn whole_frames_lost_reordered_and_delayed_are_survived() {
    // The relay's frame faults, each alone, both ways: every request still reaches
    // the application once, exactly the intact copies are accepted (`run` checks).
    type Counter = fn(&FaultStats) -> u64;
    // (Delays are the replies' only: a `Hello` delayed past the requests after it
    // reopens the robot's session — the robot cannot tell it from a restarted
    // host's, which may begin at any sequence number. Known, left for a session
    // nonce in `Hello`.)
    let cases: [(FaultRates, Counter); 3] = [
        (
            FaultRates {
                drop_frame: 0.1,
                ..FaultRates::NONE
            },
            |f| f.frames_dropped,
        ),
        (
            FaultRates {
                reorder_frame: 0.1,
                ..FaultRates::NONE
            },
            |f| f.frames_reordered,
        ),
        (
            FaultRates {
                delay_frame: 0.1,
                delay: std::time::Duration::from_micros(200),
                ..FaultRates::NONE
            },
            |f| f.frames_delayed,
        ),
    ];
    for (i, (rates, counter)) in cases.into_iter().enumerate() {
        let delayed = rates.delay_frame > 0.0;
        let to_robot = if delayed { FaultRates::NONE } else { rates };
        let o = run_ways(200 + i as u64, (to_robot, rates), 12, 100);
        assert!(
            (delayed || counter(&o.to_robot) > 0) && counter(&o.to_host) > 0,
            "{rates:?}"
        );
    }
}

#[test]
fn the_same_seed_gives_the_same_run() {
    let a = run(77, FaultRates::byte_error_rate(0.03), 15, 100);
    let b = run(77, FaultRates::byte_error_rate(0.03), 15, 100);
    assert_eq!(
        (a.host, a.link, a.to_robot, a.to_host),
        (b.host, b.link, b.to_robot, b.to_host)
    );
}
