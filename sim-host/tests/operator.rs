//! `sim-host operator` over TCP against a robot in software (the robot's end of the
//! link, `ssrl_link::Brain::serve_operated`, in a thread, its body a simulated world
//! that places itself after a stop), a terminal operator answering every prompt with
//! Enter: the files are byte-identical to `reproduce`'s for the same experiment. The
//! runner's other tests are `ssrl-remote/tests/operator.rs`.

use std::io::Write;
use std::path::Path;
use std::sync::{Arc, Mutex};

use rand_core::SeedableRng;
use ssrl_arena::SimWorld;
use ssrl_lab::experiment::LifetimeSeeds;
use ssrl_lab::experiment_file::{Experiment, ExperimentFile};
use ssrl_lab::output::Staging;
use ssrl_lab::reproduce::{Outputs, run_staged};
use ssrl_link::Link;
use ssrl_link::brain::Brain;
use ssrl_link::paper::Paper;
use ssrl_link::stdio::FromStd;
use ssrl_nostd::DefaultRng;
use ssrl_nostd::drive::WheelSpeeds;
use ssrl_nostd::hal::{Actuator, Arena, ControlClock, Sensor};
use ssrl_nostd::paper::vision::CameraLine;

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

/// A body that puts itself back at the start pose when a trial begins (its first step
/// after a stop): a robot in software for the command-line test, whose operator is a
/// terminal.
struct SelfPlacing {
    body: Body,
    idle: bool,
}

impl Sensor for SelfPlacing {
    type Observation = CameraLine;
    type Error = std::convert::Infallible;
    fn sense(&mut self) -> Result<CameraLine, Self::Error> {
        if self.idle {
            self.idle = false;
            self.body.0.lock().unwrap().begin_trial()?;
        }
        self.body.sense()
    }
}

impl Actuator for SelfPlacing {
    type Command = WheelSpeeds;
    type Error = std::convert::Infallible;
    fn actuate(&mut self, speeds: WheelSpeeds) -> Result<(), Self::Error> {
        self.body.actuate(speeds)
    }
    fn stop(&mut self) -> Result<(), Self::Error> {
        self.idle = true;
        self.body.stop()
    }
}

impl ControlClock for SelfPlacing {
    type Error = std::convert::Infallible;
    fn wait_for_tick(&mut self) -> Result<(), Self::Error> {
        self.body.wait_for_tick()
    }
}

#[test]
fn the_command_runs_a_lifetime_over_tcp_with_a_terminal_operator() {
    let experiment = experiment(&["learner"], 1, 15);
    let spec = experiment.spec;
    let seeds = LifetimeSeeds::derive(spec.master_seed, 0)
        .condition(experiment.conditions[0].seed_stream());
    let world = SimWorld::new(
        spec.world,
        spec.layout(0),
        DefaultRng::seed_from_u64(seeds.world),
    );
    let listener = std::net::TcpListener::bind(("127.0.0.1", 0)).unwrap();
    let port = listener.local_addr().unwrap().port();
    let robot = std::thread::spawn(move || {
        let (stream, _) = listener.accept().unwrap();
        let mut link = Link::<Paper, _>::new(FromStd(stream));
        let mut body = SelfPlacing {
            body: Body(Arc::new(Mutex::new(world))),
            idle: true,
        };
        let mut brain = Box::new(Brain::new());
        brain.serve_operated(&mut link, &mut body).is_ok()
    });
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("op");
    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_sim-host"))
        .args(["operator", "--tcp", &format!("127.0.0.1:{port}")])
        .args([
            "--lifetimes",
            "1",
            "--trials",
            "15",
            "--conditions",
            "learner",
        ])
        .args(["--seed", &SEED.to_string(), "--out"])
        .arg(&out)
        .stdin(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The terminal operator: Enter to every prompt (placed; the light is right).
    child
        .stdin
        .take()
        .unwrap()
        .write_all("\n".repeat(100).as_bytes())
        .unwrap();
    let output = child.wait_with_output().unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(
        stderr.contains("put the robot at its start pose"),
        "{stderr}"
    );
    assert!(robot.join().unwrap(), "the robot's session ends on Stop");
    reproduce(&experiment, &dir.path().join("host"));
    same_files(&out, &dir.path().join("host"));
}
