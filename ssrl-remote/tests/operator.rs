//! The operator's runner (`ssrl_remote::operator::run`) against a robot in software: the robot's end of the link
//! (`ssrl_link::Brain::serve_operated`, the paper learner and the real `run_trial`)
//! in a thread, its body a simulated world (camera, wheels, the control tick), and a
//! scripted operator who "places" the robot by resetting that world. What is compared:
//! with every verdict accepted, `experiment.toml`, `trials.csv` and `summary.json`
//! are byte-identical to `reproduce`'s for the same experiment — the robot computes
//! the same bits as the host-only run, and the host assigns the same raw values
//! (layout per lifetime from the master seed, swapped at halfway). The robot's log
//! lines are interleaved with its frames (each ends with a NUL, as the e-puck2's do)
//! and taken out by `LogLines`; a variant injects faults into the link. The command
//! itself, over TCP with a terminal operator, is tested in `sim-host/tests/operator.rs`.

use std::io::Write;
use std::os::unix::net::UnixStream;
use std::path::Path;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use rand_core::SeedableRng;
use ssrl_arena::SimWorld;
use ssrl_lab::TrialRecord;
use ssrl_lab::experiment::LifetimeSeeds;
use ssrl_lab::experiment_file::{Experiment, ExperimentFile};
use ssrl_lab::output::Staging;
use ssrl_lab::reproduce::{Outputs, run_staged};
use ssrl_link::brain::Brain;
use ssrl_link::fault::{Aimed, FaultRates, Faulty, Way};
use ssrl_link::host::{Host, HostConfig};
use ssrl_link::paper::{Light, Paper, Reply, Request, TrialReport};
use ssrl_link::stdio::FromStd;
use ssrl_link::textlog::LogLines;
use ssrl_link::{ControllerKind, LifetimeAck, Link, Refusal, Status, TrialEndAck, Update};
use ssrl_nostd::DefaultRng;
use ssrl_nostd::drive::WheelSpeeds;
use ssrl_nostd::hal::{Actuator, Arena, ControlClock, Sensor};
use ssrl_nostd::paper::vision::{CameraLine, LightColour};
use ssrl_remote::fil;
use ssrl_remote::operator::{
    self, Operator, OperatorError, OperatorOptions, Placement, TrialAt, Verdict,
};

const SEED: u64 = 3;

fn experiment(conditions: &[&str], lifetimes: u32, trials: u32) -> Experiment {
    ExperimentFile {
        conditions: conditions.iter().map(|c| c.to_string()).collect(),
        lifetimes,
        trials,
        seed: SEED,
        ..ExperimentFile::default()
    }
    .resolve()
    .unwrap_or_else(|e| panic!("{e:?}"))
}

/// The robot's body: a simulated world, shared with the operator who resets it.
#[derive(Clone)]
struct Body(Arc<Mutex<SimWorld>>);

impl Sensor for Body {
    type Observation = CameraLine;
    type Error = std::convert::Infallible;
    fn sense(&mut self) -> Result<CameraLine, Self::Error> {
        self.0.lock().unwrap().sense()
    }
}

impl Actuator for Body {
    type Command = WheelSpeeds;
    type Error = std::convert::Infallible;
    fn actuate(&mut self, speeds: WheelSpeeds) -> Result<(), Self::Error> {
        self.0.lock().unwrap().actuate(speeds)
    }
    fn stop(&mut self) -> Result<(), Self::Error> {
        self.0.lock().unwrap().stop()
    }
}

impl ControlClock for Body {
    type Error = std::convert::Infallible;
    fn wait_for_tick(&mut self) -> Result<(), Self::Error> {
        self.0.lock().unwrap().wait_for_tick()
    }
}

/// The robot's UART: after every 7th frame written, a log line ending in a NUL, as
/// the e-puck2 writes its log between link calls. The line goes out before the next
/// frame, not at once: after the session's last reply the host may already have
/// closed the line, and a real UART's write would not fail then.
struct LoggingUart<S> {
    stream: S,
    frames: u32,
    log_due: bool,
}

impl<S> LoggingUart<S> {
    fn new(stream: S) -> Self {
        LoggingUart {
            stream,
            frames: 0,
            log_due: false,
        }
    }
}

impl<S: std::io::Read> std::io::Read for LoggingUart<S> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.stream.read(buf)
    }
}

impl<S: Write> Write for LoggingUart<S> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if std::mem::take(&mut self.log_due) {
            write!(
                self.stream,
                "trial_log frames={} overruns=0\r\n\0",
                self.frames
            )?;
        }
        let n = self.stream.write(buf)?;
        let ends = buf[..n].iter().filter(|&&b| b == 0).count() as u32;
        for _ in 0..ends {
            self.frames += 1;
            self.log_due |= self.frames.is_multiple_of(7);
        }
        Ok(n)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.stream.flush()
    }
}

/// An operator who places the robot by building or resetting its world, accepts
/// every light, and abandons (the first attempt of) the trials listed, or quits at one.
struct Scripted {
    world: Arc<Mutex<SimWorld>>,
    experiment: Experiment,
    current: Option<(&'static str, u32)>,
    abandon: Vec<TrialAt>,
    abandoned: Vec<TrialAt>,
    quit_at: Option<TrialAt>,
    results: Vec<(TrialAt, TrialRecord)>,
}

impl Scripted {
    fn new(experiment: &Experiment, world: Arc<Mutex<SimWorld>>) -> Scripted {
        Scripted {
            world,
            experiment: experiment.clone(),
            current: None,
            abandon: Vec::new(),
            abandoned: Vec::new(),
            quit_at: None,
            results: Vec::new(),
        }
    }
}

impl Operator for Scripted {
    fn place(&mut self, at: TrialAt) -> Result<Placement, OperatorError> {
        if self.quit_at == Some(at) {
            return Ok(Placement::Quit);
        }
        let spec = &self.experiment.spec;
        let mut world = self.world.lock().unwrap();
        if self.current != Some((at.condition, at.lifetime)) {
            // A new lifetime: its arena (light layout) and its motor noise, as the
            // host-only run builds them.
            self.current = Some((at.condition, at.lifetime));
            let condition = self
                .experiment
                .conditions
                .iter()
                .find(|c| c.name() == at.condition)
                .unwrap();
            let seeds = LifetimeSeeds::derive(spec.master_seed, at.lifetime)
                .condition(condition.seed_stream());
            *world = SimWorld::new(
                spec.world,
                spec.layout(at.lifetime),
                DefaultRng::seed_from_u64(seeds.world),
            );
        }
        world.begin_trial().unwrap();
        Ok(Placement::Placed)
    }

    fn verdict(
        &mut self,
        at: TrialAt,
        _colour: LightColour,
        _steps: u32,
        _values: [f32; 3],
    ) -> Result<Verdict, OperatorError> {
        if let Some(i) = self.abandon.iter().position(|a| *a == at) {
            self.abandoned.push(self.abandon.remove(i));
            return Ok(Verdict::Abandon);
        }
        Ok(Verdict::Accept)
    }

    fn result(&mut self, at: TrialAt, record: &TrialRecord) {
        self.results.push((at, *record));
    }
}

/// Either end of a line between the host and the robot thread.
trait Line: std::io::Read + Write + Send {}
impl<T: std::io::Read + Write + Send> Line for T {}

/// What carries the bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Over {
    /// A Unix socket pair (the host end with a 2 ms read timeout).
    Socket,
    /// A pseudo-terminal: the host opens its slave by path with the operator's own
    /// `open_serial` (the `serialport` crate: raw, no echo, 115 200 baud, 100 ms read
    /// timeouts), the robot writes and reads the master, as on a USB serial adapter.
    Pty,
}

/// A pty master for the robot's end: its reads block (the robot waits for the host
/// as long as it takes); `serialport`'s read timeouts are waited through.
struct Blocking(serialport::TTYPort);

impl std::io::Read for Blocking {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        loop {
            match self.0.read(buf) {
                Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {}
                other => return other,
            }
        }
    }
}

impl Write for Blocking {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.0.flush()
    }
}

/// The host's end and the robot's end of a fresh line.
fn line(over: Over) -> (Box<dyn Line>, Box<dyn Line>) {
    match over {
        Over::Socket => {
            let (host_end, robot_end) = UnixStream::pair().unwrap();
            host_end
                .set_read_timeout(Some(Duration::from_millis(2)))
                .unwrap();
            (Box::new(host_end), Box::new(robot_end))
        }
        Over::Pty => {
            let (master, slave) = serialport::TTYPort::pair().expect("a pseudo-terminal pair");
            let path = serialport::SerialPort::name(&slave).expect("the slave's path");
            let host_end =
                operator::open_serial(Path::new(&path), 115_200).unwrap_or_else(|e| panic!("{e}"));
            // The host's own descriptor keeps the slave open from here.
            drop(slave);
            (Box::new(host_end), Box::new(Blocking(master)))
        }
    }
}

/// Runs `experiment` through a robot thread; returns the run's result, the
/// operator, the brain after the session, and the log lines the host took out.
fn run_session(
    experiment: &Experiment,
    operator: &mut Scripted,
    faults: Option<(u64, f64)>,
    out: &Path,
) -> (
    Result<operator::OperatorReport, OperatorError>,
    Brain<Paper>,
    Vec<String>,
    u64,
) {
    let (result, brain, lines, damaged, _) =
        run_session_over(Over::Socket, experiment, operator, faults, &[], out);
    (result, brain, lines, damaged)
}

/// [`run_session`] over `over`, `aimed` faults in the relay besides; returns the
/// frames (log lines included) that came from the robot too.
fn run_session_over(
    over: Over,
    experiment: &Experiment,
    operator: &mut Scripted,
    faults: Option<(u64, f64)>,
    aimed: &[(Way, u64, Aimed)],
    out: &Path,
) -> (
    Result<operator::OperatorReport, OperatorError>,
    Brain<Paper>,
    Vec<String>,
    u64,
    u64,
) {
    let (host_end, robot_end) = line(over);
    let mut body = Body(operator.world.clone());
    let robot = std::thread::spawn(move || {
        let mut link = Link::<Paper, _>::new(FromStd(LoggingUart::new(robot_end)));
        // Boxed: the learner is ~4 KiB.
        let mut brain = Box::new(Brain::new());
        let served = brain.serve_operated(&mut link, &mut body);
        (served.map_err(|e| format!("{e:?}")), brain)
    });
    let rates = faults.map_or(FaultRates::NONE, |(_, r)| FaultRates::byte_error_rate(r));
    let mut faulty = Faulty::new(host_end, faults.map_or(0, |(s, _)| s), rates, rates);
    for &(way, index, fault) in aimed {
        faulty.aim(way, index, fault);
    }
    let lines = Arc::new(Mutex::new(Vec::new()));
    let sink = lines.clone();
    let transport = LogLines::new(faulty, move |l: &str| {
        sink.lock().unwrap().push(l.to_string())
    });
    let options = OperatorOptions {
        host: HostConfig {
            reply_timeout: Duration::from_millis(40),
            tries: 25,
        },
        trial_patience: Duration::from_secs(60),
    };
    let mut host = Host::<Paper, _>::new(transport, options.host);
    let result = operator::run(experiment, &mut host, operator, &options, out);
    let faulty = host.transport().get_ref();
    let damaged = faulty.to_peer().damaged + faulty.from_peer().damaged;
    let from_robot = faulty.from_peer().frames;
    if result.is_err() {
        // End the robot's session as a person would: Stop (the wheels stop).
        let _ = host.stop();
    }
    drop(host);
    let (served, brain) = robot.join().unwrap();
    if let Err(e) = served {
        panic!("the robot's session ends cleanly on Stop, not with {e}");
    }
    let lines = lines.lock().unwrap().clone();
    (result, *brain, lines, damaged, from_robot)
}

/// `reproduce`'s three files for `experiment`, in `dir`.
fn reproduce(experiment: &Experiment, dir: &Path) {
    let staging = Staging::new(dir).unwrap();
    let (_, files) =
        run_staged(experiment, 1, Outputs::Tables, &staging, &|_| {}, &|_| {}).unwrap();
    staging.commit(&files).unwrap();
}

fn same_files(a: &Path, b: &Path) {
    for file in ["experiment.toml", "trials.csv", "summary.json"] {
        let (x, y) = (
            std::fs::read(a.join(file)).unwrap(),
            std::fs::read(b.join(file)).unwrap(),
        );
        assert!(x == y, "{file} differs from reproduce's");
    }
}

fn new_world() -> Arc<Mutex<SimWorld>> {
    let e = experiment(&["learner"], 1, 1);
    Arc::new(Mutex::new(SimWorld::new(
        e.spec.world,
        e.spec.layout(0),
        DefaultRng::seed_from_u64(0),
    )))
}

#[test]
fn an_operated_robot_computes_reproduces_bits() {
    let experiment = experiment(&["learner", "random"], 2, 25);
    let dir = tempfile::tempdir().unwrap();
    let mut operator = Scripted::new(&experiment, new_world());
    let (result, brain, lines, _) =
        run_session(&experiment, &mut operator, None, &dir.path().join("op"));
    let report = result.unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(report.abandoned, 0);
    assert_eq!(report.runs.len(), 4);
    reproduce(&experiment, &dir.path().join("host"));
    same_files(&dir.path().join("op"), &dir.path().join("host"));
    // Both kinds of trial end happened: lights reached and timeouts.
    let reached = operator
        .results
        .iter()
        .filter(|(_, r)| r.reached.is_some())
        .count();
    assert!(
        reached > 0 && reached < operator.results.len(),
        "{reached} of {}",
        operator.results.len()
    );
    assert!(!lines.is_empty() && lines.iter().all(|l| l.starts_with("trial_log frames=")));
    assert!(brain.controller().is_some());
}

#[test]
fn over_a_pseudo_terminal_the_serial_path_gives_the_same_bits() {
    // The serial path of `sim-host operator --serial` (`open_serial`: the
    // `serialport` crate, raw, no echo) against a robot on the pty's master: the same
    // files as over the socket pair, and as `reproduce`'s.
    let experiment = experiment(&["learner", "random"], 1, 12);
    let dir = tempfile::tempdir().unwrap();
    let mut outs = Vec::new();
    for (over, faults) in [
        (Over::Socket, None),
        (Over::Pty, None),
        (Over::Pty, Some((11, 0.01))),
    ] {
        let out = dir.path().join(format!("{over:?}-{}", faults.is_some()));
        let mut operator = Scripted::new(&experiment, new_world());
        let (result, brain, lines, damaged, _) =
            run_session_over(over, &experiment, &mut operator, faults, &[], &out);
        let report = result.unwrap_or_else(|e| panic!("{over:?}: {e}"));
        assert_eq!(report.abandoned, 0);
        assert_eq!(report.runs.len(), 2);
        // (The injector sits below `LogLines`: on the faulty line it damages log
        // lines too.)
        assert!(
            !lines.is_empty()
                && (faults.is_some() || lines.iter().all(|l| l.starts_with("trial_log frames="))),
            "{over:?}: {lines:?}"
        );
        assert!(brain.controller().is_some());
        assert_eq!(damaged > 0, faults.is_some(), "{over:?}");
        outs.push(out);
    }
    reproduce(&experiment, &dir.path().join("host"));
    for out in &outs {
        same_files(out, &dir.path().join("host"));
    }
}

#[test]
fn a_lost_acknowledgement_of_the_final_stop_is_a_warning() {
    // Every trial arrived; the reply to Stop (and to each resend: the robot has
    // left its session) is lost. Before, the run failed with a link error; now it
    // is complete, its files reproduce's, with a warning.
    let experiment = experiment(&["learner"], 1, 6);
    let dir = tempfile::tempdir().unwrap();
    let mut operator = Scripted::new(&experiment, new_world());
    let (result, _, _, _, from_robot) = run_session_over(
        Over::Socket,
        &experiment,
        &mut operator,
        None,
        &[],
        &dir.path().join("a"),
    );
    assert!(result.unwrap().warnings.is_empty());
    // The robot's replies, F of them, come with a log line after every 7th: F + F / 7
    // frames; the Stop's reply is the last reply.
    let replies = (1..=from_robot).find(|f| f + f / 7 == from_robot).unwrap();
    let stop_reply = (replies - 1) + (replies - 1) / 7;
    let mut operator = Scripted::new(&experiment, new_world());
    let out = dir.path().join("b");
    let (result, _, _, _, _) = run_session_over(
        Over::Socket,
        &experiment,
        &mut operator,
        None,
        &[(Way::FromPeer, stop_reply, Aimed::Drop)],
        &out,
    );
    let report = result.unwrap_or_else(|e| panic!("the run is complete: {e}"));
    assert_eq!(report.warnings.len(), 1, "{:?}", report.warnings);
    assert!(report.warnings[0].contains("Stop"), "{:?}", report.warnings);
    assert_eq!(report.runs[0].trials.len(), 6);
    reproduce(&experiment, &dir.path().join("host"));
    same_files(&out, &dir.path().join("host"));
}

#[test]
fn an_abandoned_trial_is_not_learned_and_is_run_again() {
    let experiment = experiment(&["learner"], 1, 12);
    let dir = tempfile::tempdir().unwrap();
    let mut operator = Scripted::new(&experiment, new_world());
    // Abandon the first attempt of the first three trials whose robot reports a light.
    operator.abandon = (0..12)
        .map(|trial| TrialAt {
            condition: "learner",
            lifetime: 0,
            trial,
        })
        .collect();
    let (result, brain, _, _) =
        run_session(&experiment, &mut operator, None, &dir.path().join("op"));
    let report = result.unwrap_or_else(|e| panic!("{e}"));
    let abandoned = operator.abandoned.len() as u32;
    assert!(abandoned > 0, "some trial reached a light");
    assert_eq!(report.abandoned, abandoned);
    let learner = brain.learner().expect("a learner lifetime");
    // Every trial was learned once; no abandoned attempt was.
    assert_eq!(learner.trials(), 12);
    let csv = std::fs::read_to_string(dir.path().join("op/trials.csv")).unwrap();
    assert_eq!(csv.lines().count(), 13);
}

#[test]
fn the_files_hold_every_trial_done_when_the_operator_stops() {
    let experiment = experiment(&["learner"], 1, 20);
    let dir = tempfile::tempdir().unwrap();
    let mut operator = Scripted::new(&experiment, new_world());
    operator.quit_at = Some(TrialAt {
        condition: "learner",
        lifetime: 0,
        trial: 7,
    });
    let (result, _, _, _) = run_session(&experiment, &mut operator, None, &dir.path().join("op"));
    assert!(matches!(result, Err(OperatorError::Quit)), "{result:?}");
    let csv = std::fs::read_to_string(dir.path().join("op/trials.csv")).unwrap();
    assert_eq!(csv.lines().count(), 8, "a header and the 7 trials done");
    // No condition is complete: no summary yet (it pairs whole lifetimes).
    assert!(!dir.path().join("op/summary.json").exists());
    // No staging or temporary file is left behind: only the list of the outputs.
    let names: Vec<String> = std::fs::read_dir(dir.path().join("op"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names
            .iter()
            .all(|n| !n.starts_with('.') || n == ssrl_lab::output::MANIFEST),
        "{names:?}"
    );
}

#[test]
fn a_faulty_link_changes_nothing_learned() {
    let experiment = experiment(&["learner"], 1, 30);
    let dir = tempfile::tempdir().unwrap();
    let mut operator = Scripted::new(&experiment, new_world());
    let (result, brain, _, damaged) = run_session(
        &experiment,
        &mut operator,
        Some((7, 0.01)),
        &dir.path().join("op"),
    );
    let report = result.unwrap_or_else(|e| panic!("{e}"));
    assert!(damaged > 0, "the injector damaged frames");
    assert_eq!(report.abandoned, 0);
    assert_eq!(brain.learner().unwrap().trials(), 30);
    reproduce(&experiment, &dir.path().join("host"));
    same_files(&dir.path().join("op"), &dir.path().join("host"));
}

#[test]
fn an_outcome_poll_out_of_place_is_refused() {
    // The robot answers `Outcome` only for the trial that ended last.
    let (host_end, robot_end) = UnixStream::pair().unwrap();
    let mut body = Body(new_world());
    let robot = std::thread::spawn(move || {
        let mut link = Link::<Paper, _>::new(FromStd(robot_end));
        let mut brain = Box::new(Brain::new());
        brain.serve_operated(&mut link, &mut body).is_ok()
    });
    host_end
        .set_read_timeout(Some(Duration::from_millis(5)))
        .unwrap();
    let mut host = Host::<Paper, _>::new(host_end, HostConfig::default());
    host.hello().unwrap();
    assert!(matches!(
        host.outcome(0, Duration::from_millis(50)),
        Err(ssrl_link::host::HostError::Refused(Refusal::NotInTrial))
    ));
    host.stop().unwrap();
    assert!(robot.join().unwrap());
}

/// A robot that speaks the protocol but reports each trial's light after
/// `steps[trial]` steps, whatever its loop's limit: what a robot built with another
/// t_m would say. It acknowledges every reached light with Eq. 8's reward and
/// returns the requests it saw.
fn misreporting_robot(
    robot_end: UnixStream,
    steps: Vec<u32>,
) -> std::thread::JoinHandle<Vec<Request>> {
    std::thread::spawn(move || {
        let mut link = Link::<Paper, _>::new(FromStd(robot_end));
        let mut seen = Vec::new();
        let mut done = 0;
        loop {
            let Ok(request) = link.recv() else {
                return seen;
            };
            seen.push(request);
            let reply = match request {
                Request::Hello { .. } => continue,
                Request::BeginLifetime {
                    controller,
                    seed,
                    window,
                    max_steps,
                } => Reply::LifetimeBegun(LifetimeAck {
                    controller,
                    seed,
                    window,
                    max_steps,
                    digest: fil::expected_initial_digest(controller, seed, window).unwrap(),
                }),
                Request::BeginTrial { trial } => Reply::TrialBegun { trial },
                Request::Outcome { trial } => Reply::Outcome {
                    trial,
                    report: TrialReport::Ended {
                        event: Light(LightColour::Red),
                        steps: steps[trial as usize],
                    },
                },
                Request::EndTrial {
                    trial,
                    steps,
                    result,
                } => {
                    done += 1;
                    let (_, raw_value) = result.end(steps, 1000).reached.unwrap();
                    Reply::TrialEnded(TrialEndAck {
                        trial,
                        reward: ssrl_nostd::paper::reward_for(steps, 1000, raw_value),
                        expected_reward: Some(0.0),
                        update: Update::Applied,
                    })
                }
                Request::AbandonTrial { trial } => Reply::TrialAbandoned { trial },
                Request::Status => Reply::Status(Status {
                    version: ssrl_link::PROTOCOL_VERSION,
                    controller: Some(ControllerKind::Learner),
                    in_trial: None,
                    trials: done,
                    refused: 0,
                    abandoned: 0,
                    steps: 0,
                    digest: 0,
                    healthy: true,
                    last_end: None,
                    link: Default::default(),
                }),
                Request::Stop => {
                    let _ = link.reply(&Reply::Stopped);
                    return seen;
                }
                _ => Reply::Refused(Refusal::Unsupported),
            };
            if link.reply(&reply).is_err() {
                return seen;
            }
        }
    })
}

#[test]
fn a_light_reported_after_the_trial_s_limit_is_refused_and_not_learned() {
    // t_m = 1000: a light on the last observation (1000 steps) is a reach worth 0;
    // one after 1001 steps cannot be, and stops the run before the operator is asked.
    let experiment = experiment(&["learner"], 1, 2);
    assert_eq!(experiment.spec.limits.max_steps(), 1000);
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("op");
    let (host_end, robot_end) = UnixStream::pair().unwrap();
    host_end
        .set_read_timeout(Some(Duration::from_millis(5)))
        .unwrap();
    let robot = misreporting_robot(robot_end, vec![1000, 1001]);
    let mut operator = Scripted::new(&experiment, new_world());
    let mut host = Host::<Paper, _>::new(host_end, HostConfig::default());
    let options = OperatorOptions {
        host: HostConfig::default(),
        trial_patience: Duration::from_secs(10),
    };
    let result = operator::run(&experiment, &mut host, &mut operator, &options, &out);
    let _ = host.stop();
    let seen = robot.join().unwrap();
    match &result {
        Err(OperatorError::Robot { trial: 1, what, .. }) => assert!(
            what.contains("after 1001 steps, past the trial's limit t_m = 1000")
                && what.contains("abandoned on the robot unlearned"),
            "{what}"
        ),
        other => panic!("{other:?}"),
    }
    // Trial 0 was learned as a reach worth 0; trial 1 was abandoned, never ended.
    assert!(
        seen.contains(&Request::AbandonTrial { trial: 1 }),
        "{seen:?}"
    );
    assert!(
        !seen
            .iter()
            .any(|r| matches!(r, Request::EndTrial { trial: 1, .. })),
        "{seen:?}"
    );
    assert_eq!(operator.results.len(), 1);
    let (_, first) = operator.results[0];
    assert_eq!((first.steps, first.reward), (1000, 0.0));
    assert!(first.reached.is_some());
    let csv = std::fs::read_to_string(out.join("trials.csv")).unwrap();
    assert_eq!(csv.lines().count(), 2, "a header and trial 0: {csv}");
}

#[test]
fn an_experiment_of_another_trial_limit_is_refused_before_any_request() {
    // The e-puck2's operated mode reads the link only between trials and at a
    // light; its dead-man timeout is sized for the paper's 1000 steps (FIL, whose
    // robot answers every step, takes any t_m).
    for max_steps in [999, 1001] {
        let mut file = ExperimentFile {
            conditions: vec!["learner".to_string()],
            lifetimes: 1,
            trials: 2,
            seed: SEED,
            ..ExperimentFile::default()
        };
        file.limits.max_steps = max_steps;
        let experiment = file.resolve().unwrap_or_else(|e| panic!("{e:?}"));
        let dir = tempfile::tempdir().unwrap();
        let mut operator = Scripted::new(&experiment, new_world());
        let (host_end, _robot_end) = UnixStream::pair().unwrap();
        let options = OperatorOptions {
            host: HostConfig::default(),
            trial_patience: Duration::from_secs(1),
        };
        let mut host = Host::<Paper, _>::new(host_end, options.host);
        let result = operator::run(&experiment, &mut host, &mut operator, &options, dir.path());
        match result {
            Err(OperatorError::Fil(e)) => assert!(e.to_string().contains("trial limit"), "{e}"),
            other => panic!("t_m {max_steps}: {:?}", other.map(|r| r.runs.len())),
        }
        assert_eq!(host.stats().requests, 0, "a request went out");
        assert!(operator.results.is_empty(), "something ran");
    }
}
