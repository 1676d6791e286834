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
use ssrl_link::fault::{FaultRates, Faulty};
use ssrl_link::host::{Host, HostConfig};
use ssrl_link::stdio::FromStd;
use ssrl_link::textlog::LogLines;
use ssrl_link::{Link, Refusal};
use ssrl_nostd::DefaultRng;
use ssrl_nostd::drive::WheelSpeeds;
use ssrl_nostd::hal::{Actuator, Arena, ControlClock, Sensor};
use ssrl_nostd::paper::vision::{CameraLine, LightColour};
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

/// The robot's UART: every 7th frame written is followed by a log line ending in a
/// NUL, as the e-puck2 writes its log between link calls.
struct LoggingUart {
    stream: UnixStream,
    frames: u32,
}

impl std::io::Read for LoggingUart {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        self.stream.read(buf)
    }
}

impl Write for LoggingUart {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        let n = self.stream.write(buf)?;
        let ends = buf[..n].iter().filter(|&&b| b == 0).count() as u32;
        for _ in 0..ends {
            self.frames += 1;
            if self.frames.is_multiple_of(7) {
                write!(
                    self.stream,
                    "trial_log frames={} overruns=0\r\n\0",
                    self.frames
                )?;
            }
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

/// Runs `experiment` through a robot thread; returns the run's result, the
/// operator, the brain after the session, and the log lines the host took out.
fn run_session(
    experiment: &Experiment,
    operator: &mut Scripted,
    faults: Option<(u64, f64)>,
    out: &Path,
) -> (
    Result<operator::OperatorReport, OperatorError>,
    Brain,
    Vec<String>,
    u64,
) {
    let (host_end, robot_end) = UnixStream::pair().unwrap();
    let mut body = Body(operator.world.clone());
    let robot = std::thread::spawn(move || {
        let mut link = Link::new(FromStd(LoggingUart {
            stream: robot_end,
            frames: 0,
        }));
        // Boxed: the learner is ~4 KiB.
        let mut brain = Box::new(Brain::new());
        let served = brain.serve_operated(&mut link, &mut body);
        (served.is_ok(), brain)
    });
    host_end
        .set_read_timeout(Some(Duration::from_millis(2)))
        .unwrap();
    let rates = faults.map_or(FaultRates::NONE, |(_, r)| FaultRates::byte_error_rate(r));
    let faulty = Faulty::new(host_end, faults.map_or(0, |(s, _)| s), rates, rates);
    let lines = Arc::new(Mutex::new(Vec::new()));
    let sink = lines.clone();
    let transport = LogLines::new(faulty, move |l: &str| {
        sink.lock().unwrap().push(l.to_string())
    });
    let options = OperatorOptions {
        host: HostConfig {
            reply_timeout: Duration::from_millis(40),
            tries: 25,
            ..HostConfig::default()
        },
        trial_patience: Duration::from_secs(60),
    };
    let mut host = Host::new(transport, options.host);
    let result = operator::run(experiment, &mut host, operator, &options, out);
    let faulty = host.transport().get_ref();
    let damaged = faulty.to_peer().damaged + faulty.from_peer().damaged;
    if result.is_err() {
        // End the robot's session as a person would: Stop (the wheels stop).
        let _ = host.stop();
    }
    drop(host);
    let (served, brain) = robot.join().unwrap();
    assert!(served, "the robot's session ends cleanly on Stop");
    let lines = lines.lock().unwrap().clone();
    (result, *brain, lines, damaged)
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
    // No staging or temporary file is left behind.
    let names: Vec<String> = std::fs::read_dir(dir.path().join("op"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(names.iter().all(|n| !n.starts_with('.')), "{names:?}");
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
        let mut link = Link::new(FromStd(robot_end));
        let mut brain = Box::new(Brain::new());
        brain.serve_operated(&mut link, &mut body).is_ok()
    });
    host_end
        .set_read_timeout(Some(Duration::from_millis(5)))
        .unwrap();
    let mut host = Host::new(host_end, HostConfig::default());
    host.hello().unwrap();
    assert!(matches!(
        host.outcome(0, Duration::from_millis(50)),
        Err(ssrl_link::host::HostError::Refused(Refusal::NotInTrial))
    ));
    host.stop().unwrap();
    assert!(robot.join().unwrap());
}
