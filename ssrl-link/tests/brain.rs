//! The robot's brain (`brain::Brain`, the control loop's HAL over the link) against
//! the host's side (`remote`), the brain in a thread behind a socket pair, the world
//! the scripted one of `ssrl_nostd::self_test`: over the link the brain computes
//! exactly what the control loop computes alone; a trial abandoned in any way leaves
//! the learner untouched; out-of-place requests are refused; a noisy line still
//! updates every trial exactly once.

use std::os::unix::net::UnixStream;
use std::thread::JoinHandle;
use std::time::Duration;

use ssrl_link::brain::{Brain, digest};
use ssrl_link::fault::{self, FaultRates, Faulty};
use ssrl_link::host::{Host, HostConfig, HostError};
use ssrl_link::paper::{Light, PackedLine, Paper, Reply, Request, StepAction, TrialResult};
use ssrl_link::remote::{Recovery, drive_trial_recovering};
use ssrl_link::stdio::FromStd;
use ssrl_link::*;
use ssrl_nostd::Task;
use ssrl_nostd::paper::vision::{CAMERA_PIXELS, LightColour, Pixel};
use ssrl_nostd::paper::{PAPER_WINDOW, PaperLearner, PaperRandomControl, PaperTask};
use ssrl_nostd::self_test::ScriptedWorld;
use ssrl_nostd::{
    Config, DefaultRng, LearnerOptions, TrialLimits, TrialOutcome, TrialRng, run_trial,
};

type TestHost = Host<Paper, Faulty<UnixStream>>;

/// What the brain's thread ends with.
struct Ended {
    served: Result<(), String>,
    link: LinkStats,
}

/// A brain in a thread, and a host talking to it through a fault injector.
fn start(seed: u64, rates: FaultRates, config: HostConfig) -> (TestHost, JoinHandle<Ended>) {
    let (host_end, robot_end) = UnixStream::pair().expect("a socket pair");
    let robot = std::thread::spawn(move || {
        let mut link = Link::<Paper, _>::new(FromStd(robot_end));
        let mut brain = Brain::<Paper>::new();
        let served = brain
            .serve(&mut link, &mut ())
            .map_err(|e| format!("{e:?}"));
        Ended {
            served,
            link: *link.stats(),
        }
    });
    host_end
        .set_read_timeout(Some(Duration::from_millis(1)))
        .expect("a read timeout");
    let host = Host::<Paper, _>::new(Faulty::new(host_end, seed, rates, rates), config);
    (host, robot)
}

/// The same lifetime without the link: the control loop on the scripted world, trial
/// t on the lifetime's stream for it.
fn host_only(
    kind: ControllerKind,
    seed: u64,
    window: usize,
    trials: u32,
) -> (Vec<TrialOutcome<LightColour, f32>>, u64) {
    let mut world = ScriptedWorld::new();
    let (mut task, limits) = (PaperTask::PAPER, TrialLimits::PAPER);
    let mut start = DefaultRng::lifetime_start(seed);
    match kind {
        ControllerKind::Learner => {
            let mut c = PaperLearner::new(
                LearnerOptions {
                    window: Some(window),
                    ..Config::PAPER.into()
                },
                &mut start,
            )
            .unwrap();
            let outcomes = (0..trials)
                .map(|t| {
                    let mut rng = DefaultRng::for_trial(seed, t);
                    run_trial(&mut task, &limits, &mut c, &mut world, &mut rng).unwrap()
                })
                .collect();
            (outcomes, digest(c.mu(), c.sigma()))
        }
        ControllerKind::RandomControl => {
            let mut c = PaperRandomControl::new(Config::PAPER).unwrap();
            let outcomes = (0..trials)
                .map(|t| {
                    let mut rng = DefaultRng::for_trial(seed, t);
                    run_trial(&mut task, &limits, &mut c, &mut world, &mut rng).unwrap()
                })
                .collect();
            (outcomes, digest(c.mu(), c.sigma()))
        }
    }
}

/// Drives trials `from..to` with recovery; returns the outcomes and the failed attempts.
fn drive(
    host: &mut TestHost,
    world: &mut ScriptedWorld,
    kind: ControllerKind,
    trials: std::ops::Range<u32>,
    abandon: &[(u32, u32)],
) -> (Vec<TrialOutcome<LightColour, f32>>, u32) {
    let mut outcomes = Vec::new();
    let mut failed = 0;
    for trial in trials {
        let abandon_at = abandon.iter().find(|a| a.0 == trial).map(|a| a.1);
        let done = drive_trial_recovering(
            host,
            world,
            trial,
            &TrialLimits::PAPER,
            &mut { PaperTask::PAPER },
            &Recovery::default(),
            abandon_at,
            kind,
        )
        .unwrap_or_else(|e| panic!("trial {trial}: {e}"));
        assert_eq!(done.forced.is_some(), abandon_at.is_some());
        failed += done.failed_attempts;
        outcomes.push(done.outcome);
    }
    (outcomes, failed)
}

fn stop(mut host: TestHost, robot: JoinHandle<Ended>) -> Ended {
    host.stop().expect("the robot stops");
    let ended = robot.join().expect("the brain's thread");
    assert_eq!(ended.served, Ok(()));
    ended
}

#[test]
fn over_the_link_the_brain_learns_exactly_what_the_loop_learns_alone() {
    const TRIALS: u32 = 30;
    // A seed whose 30 trials both reach lights and time out, for both controllers.
    const SEED: u64 = 43;
    for kind in [ControllerKind::Learner, ControllerKind::RandomControl] {
        let (reference, reference_digest) = host_only(kind, SEED, 300, TRIALS);
        assert!(reference.iter().any(|o| o.reached.is_some()));
        assert!(reference.iter().any(|o| o.reached.is_none()));

        let (mut host, robot) = start(1, FaultRates::NONE, HostConfig::default());
        host.hello().unwrap();
        let ack = host
            .begin_lifetime(kind, SEED, 300, &TrialLimits::PAPER)
            .unwrap();
        if kind == ControllerKind::Learner {
            let built = PaperLearner::new(
                LearnerOptions {
                    window: Some(300),
                    ..Config::PAPER.into()
                },
                &mut DefaultRng::lifetime_start(SEED),
            )
            .unwrap();
            assert_eq!(ack.digest, digest(built.mu(), built.sigma()));
            assert_eq!(
                ack.digest,
                ssrl_nostd::self_test::digest(&built),
                "the brain's digest is the self-test's"
            );
        }
        let mut world = ScriptedWorld::new();
        let (outcomes, failed) = drive(&mut host, &mut world, kind, 0..TRIALS, &[]);
        assert_eq!(failed, 0);
        for (t, (got, want)) in outcomes.iter().zip(&reference).enumerate() {
            assert_eq!(got, want, "{kind:?} trial {t}");
            assert_eq!(got.reward.to_bits(), want.reward.to_bits());
        }
        let status = host.status().unwrap();
        assert_eq!(
            (
                status.trials,
                status.refused,
                status.abandoned,
                status.in_trial
            ),
            (TRIALS, 0, 0, None)
        );
        assert_eq!(
            status.digest, reference_digest,
            "{kind:?}: μ/σ bit-identical"
        );
        assert!(status.healthy);
        assert_eq!(
            status.steps,
            reference.iter().map(|o| u64::from(o.steps)).sum::<u64>()
        );
        let ended = stop(host, robot);
        assert_eq!(ended.link.frame_errors.total(), 0);
        assert_eq!(ended.link.duplicates, 0);
    }
}

/// The status between trials, for comparing before and after.
fn status(host: &mut TestHost) -> Status {
    let s = host.status().unwrap();
    assert_eq!(s.in_trial, None);
    s
}

/// Asserts that `after` is `before` with one more abandoned trial and nothing learned.
fn one_more_abandoned(before: &Status, after: &Status) {
    assert_eq!(
        (after.trials, after.refused, after.digest, after.in_trial),
        (before.trials, before.refused, before.digest, None),
        "nothing learned"
    );
    assert_eq!(after.abandoned, before.abandoned + 1);
}

#[test]
fn a_lifetime_runs_its_trials_to_the_trial_limit_it_began_with() {
    // t_m = 3: the robot drives steps 0, 1 and 2 and is out of steps at 3; its
    // acknowledgement is the status's last end, as sent.
    let (mut host, robot) = start(2, FaultRates::NONE, HostConfig::default());
    host.hello().unwrap();
    let limits = TrialLimits::new(3).unwrap();
    let ack = host
        .begin_lifetime(ControllerKind::Learner, 7, 10, &limits)
        .unwrap();
    assert_eq!(ack.max_steps, 3);
    assert_eq!(status(&mut host).last_end, None);
    let dark = PackedLine::pack(&[Pixel::Background; CAMERA_PIXELS]);
    host.begin_trial(0).unwrap();
    for step in 0..3 {
        assert!(matches!(host.step(step, dark), Ok(StepAction::Drive(_))));
    }
    assert_eq!(host.step(3, dark).unwrap(), StepAction::OutOfSteps);
    let ended = host.end_trial(0, 3, TrialResult::TimedOut).unwrap();
    let timed_out = TrialResult::TimedOut.end(3, 3);
    assert_eq!(ended.reward, { PaperTask::PAPER }.reward(&timed_out));
    assert_eq!(status(&mut host).last_end, Some(ended));
    stop(host, robot);
}

#[test]
fn a_trial_abandoned_in_any_way_leaves_the_learner_untouched() {
    let (mut host, robot) = start(2, FaultRates::NONE, HostConfig::default());
    host.hello().unwrap();
    host.begin_lifetime(
        ControllerKind::Learner,
        7,
        PAPER_WINDOW as u32,
        &TrialLimits::PAPER,
    )
    .unwrap();
    let mut world = ScriptedWorld::new();
    // Learn a little first, with two abandons on the way (the driver checks each).
    let (_, failed) = drive(
        &mut host,
        &mut world,
        ControllerKind::Learner,
        0..6,
        &[(2, 5), (4, 0)],
    );
    assert_eq!(failed, 0);
    let dark = PackedLine::pack(&[Pixel::Background; CAMERA_PIXELS]);
    let red = PackedLine::pack(&[Pixel::RED; CAMERA_PIXELS]);

    // An explicit abandon after a few steps.
    let before = status(&mut host);
    host.begin_trial(6).unwrap();
    for step in 0..3 {
        assert!(matches!(host.step(step, dark), Ok(StepAction::Drive(_))));
    }
    host.abandon_trial(6).unwrap();
    let after = status(&mut host);
    one_more_abandoned(&before, &after);
    assert_eq!(after.steps, before.steps + 3, "the steps were driven");

    // A camera frame of the wrong step.
    host.begin_trial(6).unwrap();
    host.step(0, dark).unwrap();
    assert!(matches!(
        host.step(2, dark),
        Err(HostError::Refused(Refusal::OutOfOrder))
    ));
    let again = status(&mut host);
    one_more_abandoned(&after, &again);

    // An ending that contradicts what the robot reported.
    host.begin_trial(6).unwrap();
    assert_eq!(
        host.step(0, red).unwrap(),
        StepAction::Ended(Light(LightColour::Red))
    );
    let wrong = TrialResult::Ended {
        event: Light(LightColour::Green),
        value: 0.5,
    };
    assert!(matches!(
        host.end_trial(6, 0, wrong),
        Err(HostError::Refused(Refusal::Mismatch))
    ));
    let after_mismatch = status(&mut host);
    one_more_abandoned(&again, &after_mismatch);

    // A trial end at another step than the one reported.
    host.begin_trial(6).unwrap();
    host.step(0, dark).unwrap();
    assert_eq!(
        host.step(1, red).unwrap(),
        StepAction::Ended(Light(LightColour::Red))
    );
    let right_colour = TrialResult::Ended {
        event: Light(LightColour::Red),
        value: 0.9,
    };
    assert!(matches!(
        host.end_trial(6, 0, right_colour),
        Err(HostError::Refused(Refusal::Mismatch))
    ));
    let after_steps = status(&mut host);
    one_more_abandoned(&after_mismatch, &after_steps);

    // A new session in the middle of a trial.
    host.begin_trial(6).unwrap();
    host.step(0, dark).unwrap();
    host.hello().unwrap();
    let after_hello = status(&mut host);
    one_more_abandoned(&after_steps, &after_hello);

    // The same trial begun again in the middle of it: the first attempt is
    // abandoned, the second runs.
    host.begin_trial(6).unwrap();
    host.step(0, dark).unwrap();
    host.begin_trial(6).unwrap();
    let mid = host.status().unwrap();
    assert_eq!(mid.in_trial, Some(6));
    assert_eq!(mid.abandoned, after_hello.abandoned + 1);
    assert_eq!(mid.digest, after_hello.digest);
    // (Three steps driven first: a light reached at step 0 leaves the traces, and so
    // μ and σ, as they were.)
    for step in 0..3 {
        host.step(step, dark).unwrap();
    }
    assert_eq!(
        host.step(3, red).unwrap(),
        StepAction::Ended(Light(LightColour::Red))
    );
    let ack = host.end_trial(6, 3, right_colour).unwrap();
    assert_eq!(ack.update, Update::Applied);
    assert_eq!(ack.reward, ssrl_nostd::paper::reward_for(3, 1000, 0.9));
    let learned = status(&mut host);
    assert_eq!(learned.trials, 7);
    assert_ne!(
        learned.digest, mid.digest,
        "a completed trial is learned from"
    );

    // A reward the learner refuses: counted as refused, nothing learned, and the
    // next trial index moves on.
    host.begin_trial(7).unwrap();
    assert_eq!(
        host.step(0, red).unwrap(),
        StepAction::Ended(Light(LightColour::Red))
    );
    let poisoned = TrialResult::Ended {
        event: Light(LightColour::Red),
        value: f32::NAN,
    };
    let ack = host.end_trial(7, 0, poisoned).unwrap();
    assert_eq!(ack.update, Update::Refused(Refusal::NonFiniteReward));
    assert_eq!(ack.expected_reward, None);
    let refused = status(&mut host);
    assert_eq!(
        (
            refused.trials,
            refused.refused,
            refused.abandoned,
            refused.digest
        ),
        (7, 1, learned.abandoned, learned.digest)
    );
    assert!(refused.healthy);
    assert!(matches!(
        host.begin_trial(7),
        Err(HostError::Refused(Refusal::OutOfOrder))
    ));
    host.begin_trial(8).unwrap();

    // Stop in the middle of a trial: the trial is abandoned, the session ends.
    host.step(0, dark).unwrap();
    stop(host, robot);
}

#[test]
fn requests_out_of_place_are_refused() {
    let (mut host, robot) = start(3, FaultRates::NONE, HostConfig::default());
    host.hello().unwrap();
    let refused = |r: Result<Reply, HostError>| match r {
        Ok(Reply::Refused(code)) => code,
        other => panic!("{other:?}"),
    };
    assert_eq!(
        refused(host.request(&Request::BeginTrial { trial: 0 })),
        Refusal::NoLifetime
    );
    let dark = PackedLine::pack(&[Pixel::Background; CAMERA_PIXELS]);
    for request in [
        Request::Observe {
            step: 0,
            observation: dark,
        },
        Request::EndTrial {
            trial: 0,
            steps: 0,
            result: TrialResult::TimedOut,
        },
        Request::AbandonTrial { trial: 0 },
    ] {
        assert_eq!(refused(host.request(&request)), Refusal::NotInTrial);
    }
    for window in [0, PAPER_WINDOW as u32 + 1, u32::MAX] {
        assert!(matches!(
            host.begin_lifetime(ControllerKind::Learner, 1, window, &TrialLimits::PAPER),
            Err(HostError::Refused(Refusal::InvalidConfig))
        ));
    }
    // A trial limit of 0 steps (which `TrialLimits` cannot hold, but the wire can).
    let no_steps = Request::BeginLifetime {
        controller: ControllerKind::Learner,
        seed: 1,
        window: 1,
        max_steps: 0,
    };
    assert_eq!(refused(host.request(&no_steps)), Refusal::InvalidConfig);
    assert_eq!(host.status().unwrap().controller, None, "nothing was built");
    host.begin_lifetime(ControllerKind::RandomControl, 1, 1, &TrialLimits::PAPER)
        .unwrap();
    assert_eq!(
        refused(host.request(&Request::BeginTrial { trial: 1 })),
        Refusal::OutOfOrder
    );
    let status = host.status().unwrap();
    assert_eq!(status.controller, Some(ControllerKind::RandomControl));
    assert_eq!(
        (status.trials, status.abandoned, status.in_trial),
        (0, 0, None)
    );
    stop(host, robot);
}

#[test]
fn a_noisy_line_still_updates_every_trial_exactly_once() {
    const TRIALS: u32 = 10;
    let (reference, _) = host_only(ControllerKind::Learner, 9, 100, TRIALS);
    // 0.3 % of the bytes damaged: about one frame in six, so thousands of resends, but
    // eight losses of one request in a row (a give-up) about once in 400 runs, and in
    // the forced abandon's few requests, where a give-up is not recovered, about once
    // in 20,000. At 1 % (one frame in three lost) give-ups came ten a run, and CI once
    // saw one inside the forced abandon.
    let rates = FaultRates::byte_error_rate(0.003);
    // The brain answers within microseconds, but on a loaded machine its thread may
    // not run for milliseconds: a reply later than the timeout counts as lost and adds
    // a resend. 50 ms is far beyond any scheduling delay.
    let config = HostConfig {
        reply_timeout: Duration::from_millis(50),
        tries: 8,
    };
    let (mut host, robot) = start(0x0FA1, rates, config);
    host.hello().unwrap();
    host.begin_lifetime(ControllerKind::Learner, 9, 100, &TrialLimits::PAPER)
        .unwrap();
    let mut world = ScriptedWorld::new();
    let (outcomes, failed) = drive(
        &mut host,
        &mut world,
        ControllerKind::Learner,
        0..TRIALS,
        &[(5, 17)],
    );
    // The counters are read exactly over a clean line.
    host.transport_mut()
        .set_rates(FaultRates::NONE, FaultRates::NONE);
    host.drain_input().unwrap();
    let status = host.status().unwrap();
    host.drain_input().unwrap();
    let (to_robot, to_host) = (*host.transport().to_peer(), *host.transport().from_peer());
    println!(
        "{failed} failed attempts; host {:?}; to robot {to_robot:?}; to host {to_host:?}; robot {:?}",
        host.stats(),
        status.link
    );
    assert_eq!(status.trials, TRIALS, "every trial updated once");
    assert_eq!(status.refused, 0);
    assert!(
        status.abandoned >= 1 && status.abandoned <= failed + 1,
        "the forced abandon, and at most one per failed attempt: {} of {failed}",
        status.abandoned
    );
    assert!(status.healthy, "μ finite, σ in bounds");
    // Exactly the frames the injector left intact were accepted, each way.
    assert_eq!(u64::from(status.link.frames_ok), to_robot.clean);
    assert_eq!(host.stats().frames_ok, to_host.clean);
    assert!(
        to_robot.damaged > 10 && to_host.damaged > 10,
        "faults were injected"
    );
    assert!(status.link.frames_refused > 0 && host.stats().frame_errors.total() > 0);
    assert!(host.stats().early_resends > 0);
    // The trials before the forced abandon are the fault-free ones, bit for bit.
    if failed == 0 {
        assert_eq!(outcomes[..5], reference[..5]);
    }
    stop(host, robot);
}

/// A link cut for `lost` frames one way, just before the next request: how a
/// status request fares with `tries` tries of `timeout`.
fn cut_status(
    way: fault::Way,
    lost: u64,
    tries: u32,
) -> (
    Result<Status, HostError>,
    Duration,
    TestHost,
    JoinHandle<Ended>,
) {
    let config = HostConfig {
        reply_timeout: Duration::from_millis(20),
        tries,
    };
    let (mut host, robot) = start(5, FaultRates::NONE, config);
    host.hello().unwrap();
    host.begin_lifetime(ControllerKind::Learner, 43, 300, &TrialLimits::PAPER)
        .unwrap();
    let relay = host.transport_mut();
    let next = relay.frames(way);
    relay.aim(way, next, fault::Aimed::Cut { frames: lost });
    let started = std::time::Instant::now();
    let result = host.status();
    (result, started.elapsed(), host, robot)
}

#[test]
fn a_link_loss_up_to_the_bound_is_survived_by_resends_alone() {
    // The bound (`host` module docs): a request is answered when one of its `tries`
    // copies and the reply to it get through, so a cut of `tries - 1` frames either
    // way costs `tries - 1` reply timeouts and nothing else.
    const TRIES: u32 = 4;
    for way in [fault::Way::ToPeer, fault::Way::FromPeer] {
        let (result, elapsed, host, robot) = cut_status(way, u64::from(TRIES - 1), TRIES);
        let status = result.unwrap_or_else(|e| panic!("{way:?}: {e}"));
        assert_eq!(status.trials, 0);
        assert_eq!(host.stats().resends, u64::from(TRIES - 1), "{way:?}");
        assert_eq!(host.stats().give_ups, 0);
        assert!(
            elapsed >= Duration::from_millis(20) * (TRIES - 1),
            "{way:?}: {elapsed:?}"
        );
        let lost = match way {
            fault::Way::ToPeer => host.transport().to_peer().frames_dropped,
            fault::Way::FromPeer => host.transport().from_peer().frames_dropped,
        };
        assert_eq!(lost, u64::from(TRIES - 1));
        let ended = stop(host, robot);
        // A lost reply's resends were answered from the cache, never run again.
        let repeats = if way == fault::Way::FromPeer {
            TRIES - 1
        } else {
            0
        };
        assert_eq!(ended.link.duplicates, repeats, "{way:?}");
    }
}

#[test]
fn past_the_bound_the_robot_is_not_answering_and_the_run_resumes() {
    // One frame more than the bound: the request is given up after `tries` tries
    // (`HostConfig::patience`), with an error that says so; the line back, the same
    // host goes on, and a trial cut this way is recovered and learned exactly once.
    const TRIES: u32 = 4;
    for way in [fault::Way::ToPeer, fault::Way::FromPeer] {
        let (result, elapsed, mut host, robot) = cut_status(way, u64::from(TRIES), TRIES);
        let error = result.expect_err("past the bound");
        assert!(
            matches!(error, HostError::Timeout { tries: TRIES, .. }),
            "{error:?}"
        );
        assert!(
            error.to_string().contains("the robot is not answering"),
            "{error}"
        );
        let patience = HostConfig {
            reply_timeout: Duration::from_millis(20),
            tries: TRIES,
        }
        .patience();
        assert!(elapsed >= patience, "{elapsed:?} < {patience:?}");
        // Resumable: the session and the lifetime are intact.
        let status = host.status().unwrap();
        assert_eq!((status.trials, status.in_trial), (0, None));
        // A cut past the bound in the middle of a trial: given up, abandoned, run again.
        let (reference, reference_digest) = host_only(ControllerKind::Learner, 43, 300, 3);
        let mut world = ScriptedWorld::new();
        let relay = host.transport_mut();
        let at = relay.frames(way) + 20;
        relay.aim(
            way,
            at,
            fault::Aimed::Cut {
                frames: u64::from(TRIES),
            },
        );
        let (outcomes, failed) = drive(&mut host, &mut world, ControllerKind::Learner, 0..3, &[]);
        assert_eq!(failed, 1, "{way:?}: one attempt given up");
        assert_eq!(outcomes, reference);
        let status = host.status().unwrap();
        assert_eq!((status.trials, status.abandoned), (3, 1));
        assert_eq!(status.digest, reference_digest);
        stop(host, robot);
    }
}
