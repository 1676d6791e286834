//! The operator's end of a real robot's lifetimes (`sim-host operator`): the robot
//! (an e-puck2 in selector position 2) runs its own camera, wheels and control loop,
//! and only the arena is here — a person who puts the robot back at its start pose
//! and says what the light it reached is worth.
//!
//! The protocol is `ssrl-link`'s, the host asking and the robot answering (see
//! `ssrl_link::operator` for why): per lifetime `BeginLifetime` (controller, seed,
//! window: the seeds `reproduce` uses), then per trial
//!
//! 1. the operator places the robot and presses Enter ([`Operator::place`]); the host
//!    sends `BeginTrial`, and the robot drives;
//! 2. the host polls `Outcome` until the robot, stopped at a light or out of steps,
//!    answers (for at most [`OperatorOptions::trial_patience`]);
//! 3. at a light, the operator confirms the colour the robot reports, names the
//!    light it really touched, or abandons the trial ([`Operator::verdict`]); the host
//!    sends `EndTrial` with that light's raw value — the values are assigned to the
//!    colours per lifetime exactly as in `reproduce` (shuffled from the master seed,
//!    swapped at the lifetime's swap trial: [`ExperimentSpec::layout`](ssrl_lab::experiment::ExperimentSpec::layout)) — and checks
//!    the reward the robot computed (Eq. 8) bit for bit against its own;
//! 4. an abandoned trial is not learned from (the robot's control loop guarantees
//!    it) and is run again under the same index.
//!
//! The outputs are `reproduce`'s `experiment.toml`, `trials.csv` and `summary.json`,
//! rewritten after every trial, each by an atomic rename: a Ctrl-C, a failed link or a
//! robot that stops leaves in the folder every trial done so far and no half-written
//! file. `summary.json` covers the conditions whose lifetimes are all done (it pairs
//! conditions lifetime by lifetime); at the end of a run it is `reproduce`'s.

use std::io::{BufRead, Read, Write};
use std::path::{Path, PathBuf};
use std::sync::mpsc;
use std::time::Duration;

use ssrl_link::Update;
use ssrl_link::fault::{FaultRates, Faulty};
use ssrl_link::host::{Host, HostConfig, HostError};
use ssrl_link::paper::{Light, Paper, TrialReport, TrialResult};
use ssrl_link::textlog::LogLines;
use ssrl_nostd::paper::vision::LightColour;

use crate::fil::{self, FilError};
use ssrl_lab::error::SimError;
use ssrl_lab::experiment::{LifetimeArena, LifetimeRun, LifetimeSeeds, TrialRecord};
use ssrl_lab::experiment_file::Experiment;
use ssrl_lab::output::{prepare_output_dir, publish, write_atomically};
use ssrl_lab::reproduce::{EXPERIMENT_TOML, SUMMARY_JSON, TRIALS_CSV};
use ssrl_lab::{interrupt, summary};

/// Why an operator's run stopped.
#[derive(Debug, thiserror::Error)]
pub enum OperatorError {
    /// The experiment is not one the robot runs, an option is bad, or writing failed.
    #[error(transparent)]
    Fil(#[from] FilError),
    /// The link to the robot failed.
    #[error("{condition} lifetime {lifetime} trial {trial}: {error}")]
    Link {
        /// The condition.
        condition: &'static str,
        /// The lifetime.
        lifetime: u32,
        /// The trial.
        trial: u32,
        /// What failed.
        error: HostError,
    },
    /// The robot's answer contradicts the run.
    #[error("{condition} lifetime {lifetime} trial {trial}: {what}")]
    Robot {
        /// The condition.
        condition: &'static str,
        /// The lifetime.
        lifetime: u32,
        /// The trial.
        trial: u32,
        /// What is wrong.
        what: String,
    },
    /// The operator stopped the run (the files hold the trials done).
    #[error("the operator stopped the run")]
    Quit,
    /// The serial port or TCP address could not be opened.
    #[error("{0}")]
    Open(String),
}

impl From<SimError> for OperatorError {
    fn from(e: SimError) -> Self {
        OperatorError::Fil(FilError::Sim(e))
    }
}

impl OperatorError {
    /// The exit status: 2 refused before anything ran, 130 interrupted, 1 otherwise.
    pub fn exit_code(&self) -> u8 {
        match self {
            OperatorError::Fil(e) => e.exit_code(),
            OperatorError::Open(_) => 2,
            _ => 1,
        }
    }
}

/// Where the operator is asked to put the robot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Placement {
    /// The robot is at its start pose.
    Placed,
    /// Stop the run here.
    Quit,
}

/// What the operator says about a light the robot reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// The robot touched the light it reports.
    Accept,
    /// It touched this light instead: its value is the trial's.
    Touched(LightColour),
    /// Something went wrong (it was bumped, it touched two): the trial is run again.
    Abandon,
}

/// Where a trial is, as the operator is asked about it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TrialAt {
    /// The condition.
    pub condition: &'static str,
    /// The lifetime.
    pub lifetime: u32,
    /// The trial.
    pub trial: u32,
}

/// The person at the arena (a terminal: [`Terminal`]; a script in tests).
pub trait Operator {
    /// Asks for the robot at its start pose; returns when it is there (or to quit).
    fn place(&mut self, at: TrialAt) -> Result<Placement, OperatorError>;
    /// The robot reports `colour` after `steps` steps (worth `values[colour]` now).
    fn verdict(
        &mut self,
        at: TrialAt,
        colour: LightColour,
        steps: u32,
        values: [f32; 3],
    ) -> Result<Verdict, OperatorError>;
    /// The trial's result, for the operator to see.
    fn result(&mut self, _at: TrialAt, _record: &TrialRecord) {}
}

/// The operator at this terminal: prompts on stderr, answers read from stdin (a
/// thread reads the lines, so a Ctrl-C ends a prompt at once).
pub struct Terminal {
    lines: mpsc::Receiver<String>,
}

impl Default for Terminal {
    fn default() -> Self {
        Terminal::new()
    }
}

impl Terminal {
    /// Starts reading stdin.
    pub fn new() -> Terminal {
        let (send, lines) = mpsc::channel();
        std::thread::spawn(move || {
            for line in std::io::stdin().lock().lines() {
                let Ok(line) = line else { break };
                if send.send(line).is_err() {
                    break;
                }
            }
        });
        Terminal { lines }
    }

    /// The next line, or an interrupt, or `Quit` at the end of stdin.
    fn line(&mut self) -> Result<String, OperatorError> {
        loop {
            interrupt::check()?;
            match self.lines.recv_timeout(Duration::from_millis(100)) {
                Ok(line) => return Ok(line.trim().to_lowercase()),
                Err(mpsc::RecvTimeoutError::Timeout) => {}
                Err(mpsc::RecvTimeoutError::Disconnected) => return Err(OperatorError::Quit),
            }
        }
    }
}

fn colour_name(colour: LightColour) -> &'static str {
    match colour {
        LightColour::Red => "red",
        LightColour::Green => "green",
        LightColour::Blue => "blue",
    }
}

impl Operator for Terminal {
    fn place(&mut self, at: TrialAt) -> Result<Placement, OperatorError> {
        eprint!(
            "{} lifetime {} trial {}: put the robot at its start pose, then Enter (q + Enter: stop) ",
            at.condition, at.lifetime, at.trial
        );
        match self.line()?.as_str() {
            "q" | "quit" => Ok(Placement::Quit),
            _ => Ok(Placement::Placed),
        }
    }

    fn verdict(
        &mut self,
        at: TrialAt,
        colour: LightColour,
        steps: u32,
        values: [f32; 3],
    ) -> Result<Verdict, OperatorError> {
        loop {
            eprint!(
                "trial {}: the robot reports {} (worth {}) after {steps} steps. Enter: yes; r/g/b + Enter: it touched that light; a + Enter: abandon the trial ",
                at.trial,
                colour_name(colour),
                values[colour as usize]
            );
            match self.line()?.as_str() {
                "" | "y" | "yes" => return Ok(Verdict::Accept),
                "r" => return Ok(Verdict::Touched(LightColour::Red)),
                "g" => return Ok(Verdict::Touched(LightColour::Green)),
                "b" => return Ok(Verdict::Touched(LightColour::Blue)),
                "a" => return Ok(Verdict::Abandon),
                other => eprintln!("`{other}`: not an answer"),
            }
        }
    }

    fn result(&mut self, at: TrialAt, r: &TrialRecord) {
        match r.reached {
            Some((c, v)) => eprintln!(
                "trial {}: {} (raw value {v}) in {} steps, reward {}",
                at.trial,
                colour_name(c),
                r.steps,
                r.reward
            ),
            None => eprintln!(
                "trial {}: no light in {} steps, reward {}",
                at.trial, r.steps, r.reward
            ),
        }
    }
}

/// How the host talks to the robot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OperatorOptions {
    /// Timeouts and tries of every request but the `Outcome` poll.
    pub host: HostConfig,
    /// How long a trial may take on the robot before the link counts as failed: t_m
    /// control periods and then some.
    pub trial_patience: Duration,
}

impl Default for OperatorOptions {
    /// 250 ms × 8 tries; a trial patience of 120 s (t_m = 1000 periods of 1/30 s is
    /// 33 s).
    fn default() -> Self {
        OperatorOptions {
            host: HostConfig::default(),
            trial_patience: Duration::from_secs(120),
        }
    }
}

/// What a run did.
#[derive(Clone, Debug, PartialEq)]
pub struct OperatorReport {
    /// The lifetimes, complete or (the last, when the run stopped) partial.
    pub runs: Vec<LifetimeRun>,
    /// Trials abandoned and run again.
    pub abandoned: u32,
    /// What went wrong once every trial had arrived (the robot's acknowledgement of
    /// the final `Stop` lost): the run is complete, its files written.
    pub warnings: Vec<String>,
}

/// Rewrites `experiment.toml`, `trials.csv` (every trial so far) and `summary.json`
/// in `out` from `runs`, each through a temporary file and a rename. The summary pairs
/// conditions lifetime by lifetime and classifies every lifetime, so it covers the
/// conditions whose lifetimes are all done (none at first: then it is not written);
/// once the run is over it is `reproduce`'s.
fn write_outputs(
    experiment: &Experiment,
    runs: &[LifetimeRun],
    out: &Path,
) -> Result<(), SimError> {
    let (spec, conditions) = (&experiment.spec, experiment.conditions.as_slice());
    write_atomically(&out.join(EXPERIMENT_TOML), experiment.to_toml().as_bytes())?;
    let temp = out.join(format!(".{TRIALS_CSV}.operator-{}", std::process::id()));
    summary::write_trials_csv(&temp, runs)?;
    rename(&temp, &out.join(TRIALS_CSV))?;
    let complete = |name: &str| {
        runs.iter()
            .filter(|r| r.condition == name && r.trials.len() == spec.trials as usize)
            .count()
            == spec.lifetimes as usize
    };
    let done: Vec<&dyn ssrl_lab::conditions::Condition> = conditions
        .iter()
        .copied()
        .filter(|c| complete(c.name()))
        .collect();
    if done.is_empty() {
        return Ok(());
    }
    let done_runs: Vec<LifetimeRun> = runs
        .iter()
        .filter(|r| done.iter().any(|c| c.name() == r.condition))
        .cloned()
        .collect();
    let temp = out.join(format!(".{SUMMARY_JSON}.operator-{}", std::process::id()));
    summary::write_summary_json(&temp, &summary::summarise(spec, &done, &done_runs))?;
    rename(&temp, &out.join(SUMMARY_JSON))
}

fn rename(from: &Path, to: &Path) -> Result<(), SimError> {
    std::fs::rename(from, to).map_err(|source| {
        let _ = std::fs::remove_file(from);
        SimError::Write {
            path: to.to_path_buf(),
            source,
        }
    })
}

/// Runs `experiment`'s lifetimes on the robot at the other end of `host`, asking
/// `operator`, writing the outputs into `out` after every trial. Returns what was
/// done; on an error the files hold every trial completed before it.
pub fn run<T: Read + Write, O: Operator>(
    experiment: &Experiment,
    host: &mut Host<Paper, T>,
    operator: &mut O,
    options: &OperatorOptions,
    out: &Path,
) -> Result<OperatorReport, OperatorError> {
    let (spec, conditions) = (&experiment.spec, experiment.conditions.as_slice());
    spec.validate()?;
    fil::check_paper(spec)?;
    let kinds = fil::controller_kinds(conditions)?;
    prepare_output_dir(out)?;
    // Its files appear trial by trial: the folder's previous run goes first, so the
    // folder never holds this run's files beside another's.
    publish(out, &[EXPERIMENT_TOML, TRIALS_CSV, SUMMARY_JSON])?;
    let mut report = OperatorReport {
        runs: Vec::new(),
        abandoned: 0,
        warnings: Vec::new(),
    };
    let session = |error| OperatorError::Link {
        condition: "session",
        lifetime: 0,
        trial: 0,
        error,
    };
    host.hello().map_err(session)?;
    for (&condition, &kind) in conditions.iter().zip(&kinds) {
        for lifetime in 0..spec.lifetimes {
            let name = condition.name();
            let seeds = LifetimeSeeds::derive(spec.master_seed, lifetime)
                .condition(condition.seed_stream());
            let layout = spec.layout(lifetime);
            let window = fil::reward_window(spec);
            let link = |trial: u32| {
                move |error| OperatorError::Link {
                    condition: name,
                    lifetime,
                    trial,
                    error,
                }
            };
            let robot = |trial: u32, what: String| OperatorError::Robot {
                condition: name,
                lifetime,
                trial,
                what,
            };
            let begun = host
                .begin_lifetime(kind, seeds.controller, window, &spec.limits)
                .map_err(link(0))?;
            if Some(begun.digest) != fil::expected_initial_digest(kind, seeds.controller, window) {
                return Err(robot(
                    0,
                    format!(
                        "the robot's initial μ/σ digest {:#018x} is not the host's build of the same controller",
                        begun.digest
                    ),
                ));
            }
            report.runs.push(LifetimeRun {
                condition: name,
                lifetime,
                arena: LifetimeArena::Lights(layout),
                trials: Vec::with_capacity(spec.trials as usize),
                recorded: Vec::new(),
            });
            let mut trial = 0;
            while trial < spec.trials {
                interrupt::check()?;
                let at = TrialAt {
                    condition: name,
                    lifetime,
                    trial,
                };
                if operator.place(at)? == Placement::Quit {
                    return Err(OperatorError::Quit);
                }
                host.begin_trial(trial).map_err(link(trial))?;
                let record = match host
                    .outcome(trial, options.trial_patience)
                    .map_err(link(trial))?
                {
                    TrialReport::TimedOut { steps, ack } => {
                        if steps != spec.limits.max_steps()
                            || ack.trial != trial
                            || ack.reward.to_bits() != spec.task.timeout_penalty().to_bits()
                        {
                            return Err(robot(
                                trial,
                                format!(
                                    "a timeout report that is not this trial's: {steps} steps, {ack:?}"
                                ),
                            ));
                        }
                        if ack.update != Update::Applied {
                            return Err(robot(
                                trial,
                                format!("the robot's update was {}", ack.update),
                            ));
                        }
                        TrialRecord {
                            reward: ack.reward,
                            reached: None,
                            collision: false,
                            steps,
                        }
                    }
                    // The control loop looks for a light before it counts the
                    // timeout, so a light seen on the last observation (t_c = t_m,
                    // reward 0) is a reach, as in the simulator; a reach *after* t_m
                    // is no report this loop can make (a robot built with another
                    // t_m, say). Refused before the operator is asked: the robot
                    // drops the trial unlearned, and the run stops, saying why.
                    TrialReport::Ended {
                        event: Light(colour),
                        steps,
                    } if steps > spec.limits.max_steps() => {
                        host.abandon_trial(trial).map_err(link(trial))?;
                        return Err(robot(
                            trial,
                            format!(
                                "the robot reports reaching the {} light after {steps} steps, past the trial's limit t_m = {} (limits.max_steps): the trial had timed out; refused, and abandoned on the robot unlearned",
                                colour_name(colour),
                                spec.limits.max_steps()
                            ),
                        ));
                    }
                    TrialReport::Ended {
                        event: Light(colour),
                        steps,
                    } => {
                        let values = [LightColour::Red, LightColour::Green, LightColour::Blue]
                            .map(|c| layout.value(c, trial));
                        let touched = match operator.verdict(at, colour, steps, values)? {
                            Verdict::Accept => colour,
                            Verdict::Touched(other) => other,
                            Verdict::Abandon => {
                                host.abandon_trial(trial).map_err(link(trial))?;
                                report.abandoned += 1;
                                continue;
                            }
                        };
                        let raw_value = layout.value(touched, trial);
                        let ack = host
                            .end_trial(
                                trial,
                                steps,
                                TrialResult::Ended {
                                    event: Light(touched),
                                    value: raw_value,
                                },
                            )
                            .map_err(link(trial))?;
                        let reward = ssrl_nostd::paper::reward_for(
                            steps,
                            spec.limits.max_steps(),
                            raw_value,
                        );
                        if ack.reward.to_bits() != reward.to_bits() {
                            return Err(robot(
                                trial,
                                format!(
                                    "the robot's reward {} is not Eq. 8's {reward}",
                                    ack.reward
                                ),
                            ));
                        }
                        if ack.update != Update::Applied {
                            return Err(robot(
                                trial,
                                format!("the robot's update was {}", ack.update),
                            ));
                        }
                        TrialRecord {
                            reward,
                            reached: Some((touched, raw_value)),
                            collision: false,
                            steps,
                        }
                    }
                };
                operator.result(at, &record);
                if let Some(run) = report.runs.last_mut() {
                    run.trials.push(record);
                }
                write_outputs(experiment, &report.runs, out)?;
                trial += 1;
            }
            let status = host.status().map_err(link(spec.trials))?;
            if status.trials != spec.trials || !status.healthy {
                return Err(robot(
                    spec.trials,
                    format!(
                        "the robot updated {} trials (healthy: {}); the host completed {}",
                        status.trials, status.healthy, spec.trials
                    ),
                ));
            }
        }
    }
    // Every trial has arrived and is in the files: a lost acknowledgement of the Stop
    // does not undo the run.
    if let Err(e) = host.stop() {
        report
            .warnings
            .push(format!("the robot did not acknowledge Stop: {e}"));
    }
    Ok(report)
}

/// Where `run_on_port` finds the robot and puts the results (`sim-host operator`'s
/// options; the experiment's come from its file and overrides, as `reproduce`'s do).
#[derive(Clone, Debug)]
pub struct PortOptions {
    /// The robot's serial port (the e-puck2 programmer's second port, e.g.
    /// /dev/ttyACM1); opened raw, no echo, at `baud` ([`open_serial`]).
    pub serial: Option<PathBuf>,
    /// Baud rate of the serial port (the e-puck2's UART passthrough: 115200).
    pub baud: u32,
    /// A TCP address instead of a serial port (a robot in software, a serial server).
    pub tcp: Option<String>,
    /// Output folder (created if missing); rewritten after every trial.
    pub out: PathBuf,
    /// How long one trial may take on the robot, s, before the link counts as failed.
    pub trial_seconds: u64,
    /// Faults to inject into the link, both ways (the relay FIL and the tests use,
    /// `ssrl_link::fault::Faulty`; without faults it passes everything on).
    pub faults: Option<fil::Faults>,
}

/// The read timeout of the robot's serial port: how often a waiting host checks its
/// deadlines and the interrupt flag (the `stty … min 0 time 1` it replaces).
pub const SERIAL_READ_TIMEOUT: Duration = Duration::from_millis(100);

/// The robot's serial line as a transport ([`open_serial`]): a read that times out
/// or returns nothing is "nothing yet" (`WouldBlock`), not an end of stream, and a
/// Ctrl-C ends a wait.
pub struct SerialLine<P>(pub P);

impl<P: Read> Read for SerialLine<P> {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        interrupted()?;
        match self.0.read(buf) {
            Ok(0) => Err(std::io::ErrorKind::WouldBlock.into()),
            Err(e) if e.kind() == std::io::ErrorKind::TimedOut => {
                Err(std::io::ErrorKind::WouldBlock.into())
            }
            other => other,
        }
    }
}

impl<P: Write> Write for SerialLine<P> {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.0.flush()
    }
}

/// A TCP stream that gives up its waits on a Ctrl-C.
struct Tcp(std::net::TcpStream);

impl Read for Tcp {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        interrupted()?;
        self.0.read(buf)
    }
}

impl Write for Tcp {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.0.flush()
    }
}

/// An error (not `Interrupted`, which the host takes for "try again") once Ctrl-C.
fn interrupted() -> std::io::Result<()> {
    if interrupt::requested() {
        Err(std::io::Error::other("interrupted"))
    } else {
        Ok(())
    }
}

/// Opens the robot's serial port with the `serialport` crate: raw (no echo, no line
/// editing, no CR/LF translation), 8 data bits, no parity, 1 stop bit, no flow
/// control, `baud`, reads timing out after [`SERIAL_READ_TIMEOUT`], and exclusive
/// (a second opener is refused).
pub fn open_serial(
    path: &Path,
    baud: u32,
) -> Result<SerialLine<Box<dyn serialport::SerialPort>>, OperatorError> {
    serialport::new(path.to_string_lossy(), baud)
        .data_bits(serialport::DataBits::Eight)
        .parity(serialport::Parity::None)
        .stop_bits(serialport::StopBits::One)
        .flow_control(serialport::FlowControl::None)
        .timeout(SERIAL_READ_TIMEOUT)
        .open()
        .map(SerialLine)
        .map_err(|e| {
            OperatorError::Open(format!(
                "cannot open {} at {baud} baud: {e}",
                path.display()
            ))
        })
}

/// Runs `experiment` on the robot at `args`' serial port or TCP address, the person
/// at the arena at this terminal ([`Terminal`]) and the robot's log lines on stderr.
pub fn run_on_port(
    experiment: &Experiment,
    args: &PortOptions,
) -> Result<OperatorReport, OperatorError> {
    let options = OperatorOptions {
        trial_patience: Duration::from_secs(args.trial_seconds.max(1)),
        ..OperatorOptions::default()
    };
    // The robot's log lines (it ends each with a NUL) are shown, not decoded.
    let show = |line: &str| eprintln!("robot: {line}");
    let mut operator = Terminal::new();
    let rates = args
        .faults
        .map_or(FaultRates::NONE, |f| FaultRates::byte_error_rate(f.rate));
    let seed = args.faults.map_or(0, |f| f.seed);
    if let Some(f) = args.faults {
        f.check().map_err(OperatorError::Fil)?;
    }
    match (&args.serial, &args.tcp) {
        (Some(path), _) => {
            let port = LogLines::new(
                Faulty::new(open_serial(path, args.baud)?, seed, rates, rates),
                show,
            );
            run(
                experiment,
                &mut Host::<Paper, _>::new(port, options.host),
                &mut operator,
                &options,
                &args.out,
            )
        }
        (None, Some(addr)) => {
            let stream = std::net::TcpStream::connect(addr)
                .map_err(|e| OperatorError::Open(format!("cannot connect to {addr}: {e}")))?;
            stream
                .set_read_timeout(Some(Duration::from_millis(20)))
                .map_err(|e| OperatorError::Open(format!("cannot set up {addr}: {e}")))?;
            let port = LogLines::new(Faulty::new(Tcp(stream), seed, rates, rates), show);
            run(
                experiment,
                &mut Host::<Paper, _>::new(port, options.host),
                &mut operator,
                &options,
                &args.out,
            )
        }
        (None, None) => Err(OperatorError::Open(
            "give --serial PATH or --tcp ADDRESS".into(),
        )),
    }
}
