//! FIL's lifetimes (`ssrl_remote::fil::run_lifetimes`) against the host's emulated
//! robot — `ssrl_link::brain::Brain`, what the firmware runs, in a thread behind a
//! socket pair — through the fault-injecting relay (`ssrl_link::fault::Faulty`),
//! faults aimed at single replies: `trials.csv` is `reproduce`'s, byte for byte,
//! whichever reply is lost.
//!
//! - A reply lost once, at every position of the first trials: the host resends
//!   under the same sequence number and the robot answers from its cache (counted as
//!   a duplicate), nothing is run twice.
//! - A reply lost `tries` times (the request given up, the trial abandoned and run
//!   again): the rerun starts from the world as that trial first began, so the
//!   motor noise the failed attempt drew is drawn again. Before that rewind, the
//!   rerun went on from the noise stream where the failed attempt left it, and
//!   trials.csv differed from the first rerun trial on.
//! - Watched (`sim-host fil --watch`): the observer is told every trial, the
//!   lifetime, and the poses of every trial — a trial run again too — which are the
//!   host-only run's; trials.csv is unchanged.

use std::os::unix::net::UnixStream;
use std::path::Path;
use std::sync::Mutex;
use std::thread::JoinHandle;
use std::time::Duration;

use ssrl_arena::geometry::Pose;
use ssrl_lab::conditions::LEARNER;
use ssrl_lab::experiment::{LifetimeRun, run_lifetime};
use ssrl_lab::experiment_file::{Experiment, ExperimentFile};
use ssrl_lab::observe::{Observer, Unwatched, WatchedTrial};
use ssrl_lab::output::Staging;
use ssrl_lab::reproduce::{Outputs, run_staged};
use ssrl_lab::summary;
use ssrl_link::Link;
use ssrl_link::brain::Brain;
use ssrl_link::controllers::RobotTask;
use ssrl_link::fault::{Aimed, FaultRates, Faulty, Way};
use ssrl_link::host::{Host, HostConfig};
use ssrl_link::obstacle::Obstacle;
use ssrl_link::paper::Paper;
use ssrl_link::stdio::FromStd;
use ssrl_remote::fil::{self, FilOptions, FilTask};

fn experiment(trials: u32) -> Experiment {
    ExperimentFile {
        conditions: vec!["learner".to_string()],
        lifetimes: 1,
        trials,
        seed: 1,
        ..ExperimentFile::default()
    }
    .resolve()
    .unwrap_or_else(|e| panic!("{e:?}"))
}

/// What one session did.
struct Session {
    csv: Vec<u8>,
    /// Reply frames that came from the robot (the relay's count).
    replies: u64,
    /// Reply frames the relay lost.
    lost: u64,
    /// Bytes the relay lost.
    bytes_lost: u64,
    /// Attempts given up and run again.
    failed_attempts: u32,
    /// Repeats the robot answered from its cache.
    duplicates: u32,
    /// Requests the robot handed to the brain.
    delivered: u32,
}

type Robot = JoinHandle<ssrl_link::LinkStats>;

/// The robot of task `K` in a thread, and the host's end of its socket pair.
fn robot<K: RobotTask>() -> (UnixStream, Robot) {
    let (host_end, robot_end) = UnixStream::pair().unwrap();
    let robot = std::thread::spawn(move || {
        let mut link = Link::<K, _>::new(FromStd(robot_end));
        let mut brain = Box::new(Brain::<K>::new());
        brain.serve(&mut link, &mut ()).expect("served until Stop");
        *link.stats()
    });
    host_end
        .set_read_timeout(Some(Duration::from_millis(1)))
        .unwrap();
    (host_end, robot)
}

fn session(experiment: &Experiment, aimed: &[(Way, u64, Aimed)], out: &Path) -> Session {
    watched_session::<Paper>(experiment, aimed, out, &Unwatched)
}

fn watched_session<K: FilTask + RobotTask>(
    experiment: &Experiment,
    aimed: &[(Way, u64, Aimed)],
    out: &Path,
    observer: &dyn Observer,
) -> Session {
    let (host_end, robot) = robot::<K>();
    let mut relay = Faulty::new(host_end, 0, FaultRates::NONE, FaultRates::NONE);
    for &(way, index, fault) in aimed {
        relay.aim(way, index, fault);
    }
    let options = FilOptions {
        host: HostConfig {
            reply_timeout: Duration::from_millis(20),
            tries: 3,
        },
        ..FilOptions::default()
    };
    let mut host = Host::<K, _>::new(relay, options.host);
    let (runs, lifetimes) = fil::run_lifetimes_observed(experiment, &options, &mut host, observer)
        .unwrap_or_else(|e| panic!("{e}"));
    host.stop().unwrap();
    let from = *host.transport().from_peer();
    drop(host);
    let link = robot.join().unwrap();
    std::fs::create_dir_all(out).unwrap();
    let path = out.join("trials.csv");
    summary::write_trials_csv(&path, &runs).unwrap();
    Session {
        csv: std::fs::read(&path).unwrap(),
        replies: from.frames,
        lost: from.frames_dropped,
        bytes_lost: from.frame_bytes_dropped,
        failed_attempts: lifetimes.iter().map(|l| l.failed_attempts).sum(),
        duplicates: link.duplicates,
        delivered: link.delivered,
    }
}

fn reproduce_csv(experiment: &Experiment, dir: &Path) -> Vec<u8> {
    let staging = Staging::new(dir).unwrap();
    let (_, files) =
        run_staged(experiment, 1, Outputs::Tables, &staging, &|_| {}, &|_| {}).unwrap();
    staging.commit(&files).unwrap();
    std::fs::read(dir.join("trials.csv")).unwrap()
}

#[test]
fn a_reply_lost_anywhere_in_the_first_trials_changes_no_byte_of_trials_csv() {
    let experiment = experiment(3);
    let dir = tempfile::tempdir().unwrap();
    let reference = reproduce_csv(&experiment, &dir.path().join("host"));
    let clean = session(&experiment, &[], &dir.path().join("clean"));
    assert!(clean.csv == reference, "the clean session is reproduce's");
    assert_eq!(
        (clean.lost, clean.duplicates, clean.failed_attempts),
        (0, 0, 0)
    );
    // Replies 0 and 1 are the Hello's and the BeginLifetime's; the first two trials'
    // follow, then the third's and the lifetime's status.
    let first_trials = clean.replies.saturating_sub(60).min(400);
    let (mut runs, mut lost, mut bytes_lost) = (0u64, 0u64, 0u64);
    for at in 2..first_trials {
        let s = session(
            &experiment,
            &[(Way::FromPeer, at, Aimed::Drop)],
            &dir.path().join("x"),
        );
        assert!(
            s.csv == reference,
            "reply {at} lost once: trials.csv differs"
        );
        assert_eq!(s.lost, 1);
        assert!(
            s.duplicates >= 1,
            "reply {at}: the resend answered from the cache"
        );
        assert_eq!(
            s.delivered, clean.delivered,
            "reply {at}: nothing run twice"
        );
        assert_eq!(s.failed_attempts, 0);
        (runs, lost, bytes_lost) = (runs + 1, lost + s.lost, bytes_lost + s.bytes_lost);
    }
    println!(
        "{runs} sessions, one reply lost in each ({lost} replies, {bytes_lost} bytes): trials.csv identical"
    );
}

#[test]
fn a_trial_run_again_after_its_replies_were_lost_is_the_host_only_trial() {
    let experiment = experiment(3);
    let dir = tempfile::tempdir().unwrap();
    let reference = reproduce_csv(&experiment, &dir.path().join("host"));
    let clean = session(&experiment, &[], &dir.path().join("clean"));
    let first_trials = clean.replies.saturating_sub(60).min(400);
    let (mut runs, mut lost, mut bytes_lost, mut reruns) = (0u64, 0u64, 0u64, 0u32);
    // Every 7th position: the reply and both resends lost, the request given up.
    for at in (2..first_trials).step_by(7) {
        let s = session(
            &experiment,
            &[(Way::FromPeer, at, Aimed::Cut { frames: 3 })],
            &dir.path().join("x"),
        );
        assert!(s.csv == reference, "replies {at}.. cut: trials.csv differs");
        assert_eq!(s.lost, 3);
        (runs, lost, bytes_lost) = (runs + 1, lost + s.lost, bytes_lost + s.bytes_lost);
        reruns += s.failed_attempts;
    }
    assert!(reruns > 0, "some trials were run again");
    println!(
        "{runs} sessions, 3 replies cut in each ({lost} replies, {bytes_lost} bytes), {reruns} trials run again: trials.csv identical"
    );
}

/// Asks for every trial's poses.
#[derive(Default)]
struct Everything {
    trials: Mutex<u64>,
    lifetimes: Mutex<Vec<LifetimeRun>>,
    poses: Mutex<Vec<(u32, Vec<Pose>)>>,
}

impl Observer for Everything {
    fn trials_done(&self, n: u64) {
        *self.trials.lock().unwrap() += n;
    }
    fn lifetime_done(&self, run: &LifetimeRun) {
        self.lifetimes.lock().unwrap().push(run.clone());
    }
    fn wants_poses(&self, _condition: &'static str, _lifetime: u32, _trial: u32) -> bool {
        true
    }
    fn trial_poses(&self, trial: &WatchedTrial<'_>) {
        self.poses
            .lock()
            .unwrap()
            .push((trial.trial, trial.poses.to_vec()));
    }
}

#[test]
fn a_watched_session_tells_every_trial_and_its_poses_even_a_trial_run_again() {
    let experiment = experiment(3);
    let dir = tempfile::tempdir().unwrap();
    let reference = reproduce_csv(&experiment, &dir.path().join("host"));
    let host_only = run_lifetime(&experiment.spec, &LEARNER, 0, &[0, 1, 2], &|_| {}).unwrap();
    // Replies 40.. cut three times: a trial given up and run again.
    let observer = Everything::default();
    let s = watched_session::<Paper>(
        &experiment,
        &[(Way::FromPeer, 40, Aimed::Cut { frames: 3 })],
        &dir.path().join("watched"),
        &observer,
    );
    assert!(s.failed_attempts > 0, "no trial was run again");
    assert!(s.csv == reference, "watching changed trials.csv");
    assert_eq!(*observer.trials.lock().unwrap(), 3);
    let lifetimes = observer.lifetimes.into_inner().unwrap();
    assert_eq!(lifetimes.len(), 1);
    assert_eq!(lifetimes[0].trials, host_only.trials);
    let poses = observer.poses.into_inner().unwrap();
    assert_eq!(poses.len(), 3);
    for ((trial, poses), recorded) in poses.iter().zip(&host_only.recorded) {
        assert_eq!(*trial, recorded.trial);
        assert!(
            *poses == recorded.poses,
            "trial {trial}: not the host-only poses"
        );
    }
}

/// The obstacle experiment (`experiments/obstacle.toml`: its arena, layouts, change
/// at the midpoint, 200-step trials), cut to one lifetime of `trials` trials of the
/// learner and the random control, the conditions the firmware runs.
fn obstacle_experiment(trials: u32) -> Experiment {
    let mut loaded = ssrl_lab::experiment_file::Loaded::from_str(
        "obstacle.toml",
        include_str!("../../experiments/obstacle.toml"),
    )
    .unwrap();
    loaded.file.conditions = vec!["learner".to_string(), "random".to_string()];
    loaded.file.lifetimes = 1;
    loaded.file.trials = trials;
    loaded.resolve().unwrap_or_else(|e| panic!("{e}"))
}

#[test]
fn the_obstacle_task_over_the_link_gives_reproduces_trials_csv_whichever_reply_is_lost() {
    // 8 trials: the layout changes at trial 4, and both layouts' trials collide and
    // time out (the learner's first trials in this arena do both).
    let experiment = obstacle_experiment(8);
    let dir = tempfile::tempdir().unwrap();
    let reference = reproduce_csv(&experiment, &dir.path().join("host"));
    let text = String::from_utf8(reference.clone()).unwrap();
    assert!(text.starts_with("condition,lifetime,trial,reward,collision,steps\n"));
    let rows: Vec<&str> = text.lines().skip(1).collect();
    assert_eq!(rows.len(), 16);
    assert!(
        rows.iter().any(|r| r.contains(",true,")),
        "no trial collided"
    );
    assert!(
        rows.iter().any(|r| r.contains(",false,200")),
        "no trial timed out"
    );
    let out = |name: &str| dir.path().join(name);
    let clean = watched_session::<Obstacle>(&experiment, &[], &out("clean"), &Unwatched);
    assert!(
        clean.csv == reference,
        "the clean obstacle session is reproduce's"
    );
    assert_eq!((clean.lost, clean.failed_attempts), (0, 0));
    // Every 11th reply lost once (answered from the cache), and every 13th cut three
    // times (the request given up: the trial abandoned and run again, or, for an
    // end-of-trial acknowledgement, its update recognised from the status).
    let (mut sessions, mut reruns) = (0u32, 0u32);
    for at in (2..clean.replies.saturating_sub(8)).step_by(11) {
        let s = watched_session::<Obstacle>(
            &experiment,
            &[(Way::FromPeer, at, Aimed::Drop)],
            &out("x"),
            &Unwatched,
        );
        assert!(s.csv == reference, "reply {at} lost: trials.csv differs");
        assert_eq!(
            s.delivered, clean.delivered,
            "reply {at}: nothing run twice"
        );
        sessions += 1;
    }
    for at in (2..clean.replies.saturating_sub(8)).step_by(13) {
        let s = watched_session::<Obstacle>(
            &experiment,
            &[(Way::FromPeer, at, Aimed::Cut { frames: 3 })],
            &out("x"),
            &Unwatched,
        );
        assert!(s.csv == reference, "replies {at}.. cut: trials.csv differs");
        assert_eq!(s.lost, 3);
        reruns += s.failed_attempts;
        sessions += 1;
    }
    assert!(reruns > 0, "some trials were run again");
    println!(
        "{sessions} obstacle sessions with replies lost, {reruns} trials run again: trials.csv identical"
    );
}

/// A two-trial obstacle session cut for `frames` replies from its last trial's
/// acknowledgement on (the host tries each request three times: 3 frames give that
/// request up, 6 the status asked after it too), and `reproduce`'s trials.csv of the
/// same experiment.
fn last_acknowledgement_cut(frames: u64) -> (Session, Vec<u8>) {
    let experiment = obstacle_experiment(2);
    let dir = tempfile::tempdir().unwrap();
    let reference = reproduce_csv(&experiment, &dir.path().join("host"));
    let clean =
        watched_session::<Obstacle>(&experiment, &[], &dir.path().join("clean"), &Unwatched);
    // The session's last replies: the last trial's acknowledgement, the lifetime's
    // status, the Stop's.
    let ack = clean.replies - 3;
    let cut = watched_session::<Obstacle>(
        &experiment,
        &[(Way::FromPeer, ack, Aimed::Cut { frames })],
        &dir.path().join("cut"),
        &Unwatched,
    );
    (cut, reference)
}

#[test]
fn an_end_of_trial_acknowledgement_lost_is_learned_from_the_status() {
    // The obstacle task's reward is the robot's own (the host checks it within a
    // bound): when its acknowledgement is lost for good, the status's copy of it
    // gives the robot's reward, and trials.csv stays reproduce's.
    let (s, reference) = last_acknowledgement_cut(3);
    assert!(
        s.csv == reference,
        "the lost acknowledgement changed trials.csv"
    );
    assert_eq!(s.lost, 3);
    assert_eq!(
        s.failed_attempts, 0,
        "the trial was not run again: its update happened"
    );
}

/// Why an obstacle host refuses `experiment`, checked to come before any request:
/// the robot saw no session.
fn refused_by_an_obstacle_host(experiment: &Experiment) -> fil::FilError {
    let (host_end, robot) = robot::<Obstacle>();
    let options = FilOptions::default();
    let mut host = Host::<Obstacle, _>::new(host_end, options.host);
    let error = fil::run_lifetimes(experiment, &options, &mut host).unwrap_err();
    assert_eq!(host.stats().requests, 0, "a request went out");
    drop(host);
    assert!(robot.join().is_err(), "the robot served a session");
    error
}

#[test]
fn a_camera_experiment_is_refused_by_an_obstacle_host_before_any_request() {
    let experiment = experiment(2);
    let error = refused_by_an_obstacle_host(&experiment);
    assert!(
        matches!(error, fil::FilError::NotTheFirmwares { what } if what.contains("camera")),
        "{error}"
    );
}

#[test]
fn a_condition_the_firmware_does_not_run_is_refused_before_any_request() {
    // experiments/obstacle.toml as it is: braitenberg, reinforce and srv beside the
    // learner and the random control.
    let experiment = ssrl_lab::experiment_file::Loaded::from_str(
        "obstacle.toml",
        include_str!("../../experiments/obstacle.toml"),
    )
    .and_then(|l| l.resolve())
    .unwrap();
    let error = refused_by_an_obstacle_host(&experiment);
    assert!(
        matches!(&error, fil::FilError::Condition(name) if name == "braitenberg"),
        "{error}"
    );
    assert!(error.to_string().contains("--conditions learner,random"));
}

#[test]
fn a_lost_acknowledgement_and_the_status_asked_after_it_are_survived() {
    // The last trial's acknowledgement and the status asked after it both given up
    // (three tries each): the next attempt's begin is refused (the robot is past the
    // trial), the status asked again, and the update recognised from it.
    let (s, reference) = last_acknowledgement_cut(6);
    assert!(s.csv == reference, "trials.csv changed");
    assert_eq!(s.lost, 6);
    assert_eq!(
        s.failed_attempts, 1,
        "one attempt found the robot past the trial"
    );
    // (The session's end checks the robot's count: 2 trials updated, none refused.)
}
