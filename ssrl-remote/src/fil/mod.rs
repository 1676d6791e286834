//! Firmware in the loop: the real firmware image runs in QEMU as the robot's brain,
//! this simulator is its body and arena, and they talk over the emulated UART — the
//! link a robot uses over its USB/UART passthrough or radio.
//!
//! [`run`] builds (or takes) `firmware-example`'s firmware for the experiment's task
//! (`fil` for the camera task, `fil-obstacle` for the obstacle task: [`FilTask`]),
//! starts `qemu-system-arm` (`-machine netduinoplus2 -icount shift=0`, semihosting for
//! the firmware's log and exit status), with USART1 on a TCP chardev that QEMU
//! connects to a port this process listens on, and runs whole lifetimes through it:
//!
//! - each lifetime begins with [`Host::begin_lifetime`], the controller seed the
//!   host-only run uses ([`LifetimeSeeds::derive`]`(master, lifetime).condition(stream)`)
//!   and the experiment's trial limit t_m; the firmware builds the controller itself
//!   and the host checks the digest of its initial μ and σ against its own build of it;
//! - the world stays here (the camera task's [`SimWorld`](ssrl_arena::SimWorld) of
//!   lights, the obstacle task's [`ObstacleWorld`](ssrl_arena::ObstacleWorld)), driven
//!   through the robot's answers by [`ssrl_link::remote`] in the order the host-only
//!   control loop drives it, every answer checked by the task's referee, so a
//!   firmware that computes the same bits gives the same trials;
//! - the outputs are `reproduce`'s `experiment.toml`, `trials.csv` and
//!   `summary.json` (byte-identical to `reproduce`'s for the same experiment), plus
//!   `fil.json`: the link's counters, the fault injector's, the firmware's measured
//!   link cost, and the speed of the run.
//!
//! The experiment is any experiment file's of either task (the world — arena,
//! lights or obstacles, rewards, robot, t_m — stays on the host), but the firmware
//! runs the paper's learner parameters (`Config::PAPER`) and its task's wheel scale
//! (`PaperTask::PAPER`, `ObstacleTask::EPUCK`) with a reward window of at most 800
//! trials, and starts every lifetime fresh: an experiment that asks for other values,
//! or for `learner.start`, is refused before QEMU starts. The firmware's conditions
//! are the learner and the random control (an obstacle experiment's `braitenberg`,
//! `reinforce` or `srv` is refused: run it with `--conditions learner,random`).
//!
//! QEMU is stopped on every path: a [`Qemu`] kills and reaps its child when dropped
//! (success, error, panic), and the run checks [`interrupt`] on every read timeout,
//! so a first Ctrl-C (or SIGTERM) ends it within milliseconds. A terminal's Ctrl-C
//! also reaches QEMU itself (it shares the terminal's process group). Should this
//! process die without its cleanup (SIGKILL, a second Ctrl-C), QEMU started through
//! util-linux's `setpriv --pdeathsig KILL` (on Linux, when `setpriv` is installed) is
//! killed by the kernel; failing that, the firmware exits by itself once its host
//! has been silent for 2²⁷ SysTick ticks (0.8 s of virtual time, minutes of real
//! time: QEMU polls the UART at a few million instructions a second).
//!
//! Its pieces: `qemu` (the firmware's build, QEMU's process and the transport to it),
//! `report` (what a run measured, and `fil.json`), `task` (what the host keeps of
//! each task: world, referee, rows); this module checks the experiment, runs the
//! lifetimes and writes the files.

use std::io::{Read, Write};
use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use ssrl_link::ControllerKind;
use ssrl_link::fault::{Aimed, FaultRates, Faulty, Way};
use ssrl_link::host::{Host, HostConfig, HostError};
use ssrl_link::obstacle::Obstacle;
use ssrl_link::paper::Paper;
use ssrl_link::remote::{self, Recovery, RemoteError};
use ssrl_nostd::Config;

use ssrl_lab::conditions::{self, Condition};
use ssrl_lab::error::SimError;
use ssrl_lab::experiment::{ExperimentSpec, LifetimeRun, LifetimeSeeds, TaskKind};
use ssrl_lab::experiment_file::Experiment;
use ssrl_lab::observe::{Observer, Unwatched, WatchedTrial};
use ssrl_lab::output::Staging;
use ssrl_lab::reproduce::{EXPERIMENT_TOML, SUMMARY_JSON, TRIALS_CSV};
use ssrl_lab::{interrupt, summary};

mod qemu;
mod report;
mod task;

pub use qemu::{
    FIRMWARE_TARGET_DIR, Qemu, Transport, build_firmware, clean_command, firmware_dir, firmware_elf,
};
pub use report::{FilLifetime, FilReport};
pub use task::FilTask;

use qemu::{connect, find_program};
use report::{parse_firmware_log, write_report};
use task::TrialWorld;

/// The files a run writes into its output folder: `reproduce`'s tables, and the
/// link's report.
pub const OUTPUT_FILES: [&str; 4] = [EXPERIMENT_TOML, TRIALS_CSV, SUMMARY_JSON, FIL_JSON];
/// The link's report.
pub const FIL_JSON: &str = "fil.json";

/// How long QEMU may take to connect its serial port, and the firmware to say it is
/// ready.
const START_TIMEOUT: Duration = Duration::from_secs(30);
/// How long QEMU may take to exit after the firmware answered `Stop`.
const EXIT_TIMEOUT: Duration = Duration::from_secs(10);
/// The host transport's read timeout: how often a waiting host checks its deadlines
/// and the interrupt flag.
const READ_TIMEOUT: Duration = Duration::from_millis(2);

/// Why a firmware-in-the-loop run failed.
#[derive(Debug, thiserror::Error)]
pub enum FilError {
    /// The simulator refused the experiment, could not write, or was interrupted.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The experiment is not one the firmware runs.
    #[error(
        "the firmware runs another {what}; this experiment's differs, so its trials could not match: run it with `reproduce` instead"
    )]
    NotTheFirmwares {
        /// Which part differs.
        what: &'static str,
    },
    /// A condition the firmware does not run.
    #[error(
        "the firmware runs the conditions `learner` and `random`; `{0}` is not one of them (choose them with `--conditions learner,random` or the file's `conditions`)"
    )]
    Condition(String),
    /// A bad option: a fault rate out of range, a missing QEMU, an `--elf` that is
    /// missing or not an ELF file.
    #[error("{0}")]
    Option(String),
    /// The firmware could not be built.
    #[error("{0}")]
    Firmware(String),
    /// QEMU could not start, connect or be waited for.
    #[error("{what}{}", log_tail(log))]
    Qemu {
        /// What went wrong.
        what: String,
        /// The end of QEMU's output.
        log: String,
    },
    /// The link to the firmware failed (the run stops; QEMU is stopped).
    #[error("{condition} lifetime {lifetime}: {error}{}", log_tail(log))]
    Link {
        /// The condition.
        condition: &'static str,
        /// The lifetime.
        lifetime: u32,
        /// What failed.
        error: RemoteError,
        /// The end of QEMU's output (the firmware's log).
        log: String,
    },
    /// The firmware's state contradicts the run.
    #[error("{condition} lifetime {lifetime}: {what}")]
    Robot {
        /// The condition.
        condition: &'static str,
        /// The lifetime.
        lifetime: u32,
        /// What differs.
        what: String,
    },
}

impl FilError {
    /// The exit status: 2 refused before anything ran, 130 interrupted, 1 failed.
    pub fn exit_code(&self) -> u8 {
        match self {
            FilError::Sim(e) => e.exit_code(),
            FilError::NotTheFirmwares { .. } | FilError::Condition(_) | FilError::Option(_) => 2,
            _ => 1,
        }
    }
}

/// The last lines of a process's output, for an error message.
fn log_tail(log: &str) -> String {
    let lines: Vec<&str> = log.lines().collect();
    if lines.is_empty() {
        return String::new();
    }
    let tail = &lines[lines.len().saturating_sub(12)..];
    format!(
        "\nQEMU's output (last {} lines):\n  {}",
        tail.len(),
        tail.join("\n  ")
    )
}

/// Faults the runner's link layer injects, both ways.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Faults {
    /// The byte error rate ([`FaultRates::byte_error_rate`]).
    pub rate: f64,
    /// The injector's seed.
    pub seed: u64,
}

impl Faults {
    /// Refuses a rate outside [0, [`MAX_FAULT_RATE`]] (NaN included), as
    /// [`parse_fault_rate`] does on the command line: for callers of the library.
    pub fn check(&self) -> Result<(), FilError> {
        if (0.0..=MAX_FAULT_RATE).contains(&self.rate) {
            return Ok(());
        }
        Err(FilError::Option(format!(
            "the fault rate must be in [0, {MAX_FAULT_RATE}], not {}",
            self.rate
        )))
    }
}

/// A trial to abandon on purpose (a test of the firmware's guarantee that an
/// abandoned trial is not learned from).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Abandon {
    /// The condition's name.
    pub condition: &'static str,
    /// The lifetime.
    pub lifetime: u32,
    /// The trial.
    pub trial: u32,
    /// The step its first attempt is abandoned at.
    pub step: u32,
}

/// How to run the firmware.
#[derive(Clone, Debug, PartialEq)]
pub struct FilOptions {
    /// The firmware ELF; `None` builds `firmware-example`'s `fil` binary.
    pub elf: Option<PathBuf>,
    /// The QEMU program.
    pub qemu: String,
    /// Faults to inject, if any.
    pub faults: Option<Faults>,
    /// The host's timeouts and tries.
    pub host: HostConfig,
    /// How often a trial is retried.
    pub recovery: Recovery,
    /// Trials to abandon on purpose.
    pub abandon: Vec<Abandon>,
    /// Faults aimed at single frames (on top of [`faults`](Self::faults)): which
    /// way, the frame's index that way (from 0, the session's first frame), what.
    pub aimed: Vec<(Way, u64, Aimed)>,
    /// Progress lines on stderr.
    pub progress: bool,
}

impl Default for FilOptions {
    /// Build the firmware, `qemu-system-arm`, no faults, 250 ms × 40 tries (a clean
    /// line never times out; a long stall of a loaded machine must not give a
    /// request up), the default recovery.
    fn default() -> Self {
        FilOptions {
            elf: None,
            qemu: "qemu-system-arm".to_string(),
            faults: None,
            host: HostConfig {
                reply_timeout: Duration::from_millis(250),
                tries: 40,
            },
            recovery: Recovery::default(),
            abandon: Vec::new(),
            aimed: Vec::new(),
            progress: false,
        }
    }
}

/// Refuses a `--elf` that is missing or not an ELF file (QEMU would run its bytes as
/// code and the link would just fail later).
fn check_elf(elf: &Path) -> Result<(), FilError> {
    let mut magic = [0u8; 4];
    let read = std::fs::File::open(elf).and_then(|mut f| {
        use std::io::Read as _;
        f.read_exact(&mut magic)
    });
    let short = |e: &std::io::Error| e.kind() == std::io::ErrorKind::UnexpectedEof;
    match read {
        Ok(()) if magic == *b"\x7fELF" => Ok(()),
        Ok(()) => Err(FilError::Option(format!(
            "{} is not an ELF file (it does not start with 0x7f 'E' 'L' 'F'): give --elf the firmware's ELF, e.g. firmware-example/target/thumbv7em-none-eabihf/release/fil",
            elf.display()
        ))),
        Err(e) if short(&e) => Err(FilError::Option(format!(
            "{} is not an ELF file (shorter than an ELF header)",
            elf.display()
        ))),
        Err(e) if elf.is_file() => Err(FilError::Option(format!(
            "cannot read the firmware ELF {}: {e}",
            elf.display()
        ))),
        Err(_) => Err(FilError::Option(format!(
            "the firmware ELF {} does not exist",
            elf.display()
        ))),
    }
}

/// The controller the firmware runs for `condition`.
fn controller_kind(condition: &dyn Condition) -> Result<ControllerKind, FilError> {
    match condition.name() {
        n if n == conditions::LEARNER.name => Ok(ControllerKind::Learner),
        n if n == conditions::RANDOM.name => Ok(ControllerKind::RandomControl),
        other => Err(FilError::Condition(other.to_string())),
    }
}

/// The controller the firmware runs for each of `conditions`, or the first it does
/// not run.
pub(crate) fn controller_kinds(
    conditions: &[&dyn Condition],
) -> Result<Vec<ControllerKind>, FilError> {
    conditions.iter().map(|&c| controller_kind(c)).collect()
}

/// `experiment` checked before anything starts for task `K`'s firmware: a valid
/// spec, one the firmware runs ([`check_firmware`]), conditions it has controllers
/// for. Returns the task's referee and each condition's controller.
fn prepare<K: FilTask>(
    experiment: &Experiment,
) -> Result<(K::Referee, Vec<ControllerKind>), FilError> {
    experiment.spec.validate()?;
    let referee = check_firmware::<K>(&experiment.spec)?;
    Ok((referee, controller_kinds(&experiment.conditions)?))
}

/// The learner's reward-window length: the experiment's (`learner.window`, by
/// default 20 % of the lifetime), as the host-only run builds its learner.
pub fn reward_window(spec: &ExperimentSpec) -> u32 {
    u32::try_from(spec.window).unwrap_or(u32::MAX)
}

/// The digest of the controller the host-only run builds for a lifetime of the
/// camera task: what the firmware's
/// [`LifetimeAck::digest`](ssrl_link::LifetimeAck::digest) must be
/// ([`FilTask::initial_digest`] for any task).
pub fn expected_initial_digest(kind: ControllerKind, seed: u64, window: u32) -> Option<u64> {
    <Paper as FilTask>::initial_digest(kind, seed, window)
}

/// The most a byte error rate for the fault relay may be (`--fault-rate`): past it,
/// hardly a frame would get through.
pub const MAX_FAULT_RATE: f64 = 0.5;

/// Parses `--fault-rate`: a number in [0, [`MAX_FAULT_RATE`]]; NaN, an infinity or a
/// negative rate is refused, not taken for "no faults".
pub fn parse_fault_rate(text: &str) -> Result<f64, String> {
    match text.trim().parse::<f64>() {
        Ok(rate) if (0.0..=MAX_FAULT_RATE).contains(&rate) => Ok(rate),
        Ok(rate) => Err(format!("{rate} is not in [0, {MAX_FAULT_RATE}]")),
        Err(_) => Err(format!("`{text}` is not a number in [0, {MAX_FAULT_RATE}]")),
    }
}

/// Refuses a camera-task experiment the e-puck2's operated mode does not run (the
/// operator's check): [`check_firmware`]'s, and the paper's t_m, which the board's
/// dead-man timeout is sized for (it reads the link only between trials and at a
/// light).
pub(crate) fn check_paper(spec: &ExperimentSpec) -> Result<(), FilError> {
    check_firmware::<Paper>(spec)?;
    if spec.limits != ssrl_nostd::TrialLimits::PAPER {
        return Err(FilError::NotTheFirmwares {
            what: "trial limit (TrialLimits::PAPER, 1000 steps)",
        });
    }
    Ok(())
}

/// The referee of `spec`'s task `K`, or why the firmware cannot give the host-only
/// run's trials for `spec`: another task or wheel scale, other learner parameters, a
/// window past the firmware's learner's capacity, a snapshot to start from. The
/// trial limit t_m is the experiment's (the host sends it with every lifetime).
pub(crate) fn check_firmware<K: FilTask>(spec: &ExperimentSpec) -> Result<K::Referee, FilError> {
    let referee = K::referee(spec)?;
    if spec.config != Config::PAPER {
        return Err(FilError::NotTheFirmwares {
            what: "learner parameters (Config::PAPER)",
        });
    }
    if spec.window > K::WINDOW_CAPACITY {
        return Err(FilError::Option(format!(
            "the firmware's learner holds a reward window of at most {} trials; this experiment's is {} (learner.window)",
            K::WINDOW_CAPACITY,
            spec.window
        )));
    }
    if spec.learner_start.is_some() {
        return Err(FilError::Option(
            "the firmware starts every lifetime fresh: learner.start (a snapshot to start from) cannot be sent over the link yet"
                .to_string(),
        ));
    }
    Ok(referee)
}

/// Runs `experiment`'s lifetimes through the firmware in QEMU, and writes
/// `experiment.toml`, `trials.csv`, `summary.json` and `fil.json` into `out` (all or
/// nothing, as `reproduce` does).
pub fn run(
    experiment: &Experiment,
    options: &FilOptions,
    out: &Path,
) -> Result<FilReport, FilError> {
    run_observed(experiment, options, out, &Unwatched)
}

/// [`run`], telling `observer` of every trial, of each lifetime as it ends and of the
/// poses of the trials it asks for (as `reproduce` tells its observer; the outputs
/// are the same whoever watches).
pub fn run_observed(
    experiment: &Experiment,
    options: &FilOptions,
    out: &Path,
    observer: &dyn Observer,
) -> Result<FilReport, FilError> {
    match experiment.spec.kind {
        TaskKind::Lights => run_task::<Paper>(experiment, options, out, observer),
        TaskKind::Obstacles(_) => run_task::<Obstacle>(experiment, options, out, observer),
    }
}

/// The firmware binary that serves `spec`'s task, built (with the other) into
/// `target_dir` as [`build_firmware`] does: what `run` starts when given no ELF.
pub fn build_firmware_for(spec: &ExperimentSpec, target_dir: &Path) -> Result<PathBuf, FilError> {
    build_firmware(target_dir)?;
    let binary = match spec.kind {
        TaskKind::Lights => <Paper as FilTask>::BINARY,
        TaskKind::Obstacles(_) => <Obstacle as FilTask>::BINARY,
    };
    Ok(firmware_elf(target_dir, binary))
}

/// [`run_observed`] for the experiment's task `K`.
fn run_task<K: FilTask>(
    experiment: &Experiment,
    options: &FilOptions,
    out: &Path,
    observer: &dyn Observer,
) -> Result<FilReport, FilError> {
    let (spec, conditions) = (&experiment.spec, experiment.conditions.as_slice());
    let (referee, kinds) = prepare::<K>(experiment)?;
    if let Some(f) = options.faults {
        f.check()?;
    }
    // Both checked before the firmware's build (minutes on a fresh machine).
    if find_program(&options.qemu).is_none() {
        return Err(FilError::Option(format!(
            "the QEMU program `{}` is not found{}: install qemu-system-arm (./x setup) or give --qemu PATH",
            options.qemu,
            if options.qemu.contains('/') {
                ""
            } else {
                " on PATH"
            }
        )));
    }
    if let Some(elf) = &options.elf {
        check_elf(elf)?;
    }
    let staging = Staging::new(out)?;
    let elf = match &options.elf {
        Some(elf) => elf.clone(),
        None => build_firmware_for(spec, Path::new(FIRMWARE_TARGET_DIR))?,
    };
    interrupt::check()?;

    let no_port = |e: std::io::Error| FilError::Qemu {
        what: format!("cannot listen on 127.0.0.1 for QEMU's serial port: {e}"),
        log: String::new(),
    };
    let listener = TcpListener::bind(("127.0.0.1", 0)).map_err(no_port)?;
    let port = listener.local_addr().map_err(no_port)?.port();
    let mut qemu = Qemu::start(&options.qemu, &elf, port)?;
    let stream = connect(&listener, &mut qemu)?;
    let rates = options
        .faults
        .map_or(FaultRates::NONE, |f| FaultRates::byte_error_rate(f.rate));
    let fault_seed = options.faults.map_or(0, |f| f.seed);
    let mut relay = Faulty::new(stream, fault_seed, rates, rates);
    for &(way, index, fault) in &options.aimed {
        relay.aim(way, index, fault);
    }
    let transport = Transport { inner: relay };
    let mut host = Host::<K, _>::new(transport, options.host);
    let started = Instant::now();
    let (runs, lifetimes) = session(
        spec,
        conditions,
        &kinds,
        options,
        &referee,
        &mut host,
        observer,
        &mut || qemu.log.text(),
    )?;
    // The last exchange over a clean line, so every counter is exact.
    host.transport_mut()
        .inner
        .set_rates(FaultRates::NONE, FaultRates::NONE);
    let link_failed = |error: HostError, qemu: &mut Qemu| FilError::Link {
        condition: "session",
        lifetime: 0,
        error: RemoteError::Host(error),
        log: qemu.log.text(),
    };
    host.drain_input().map_err(|e| link_failed(e, &mut qemu))?;
    let final_status = host.status().map_err(|e| link_failed(e, &mut qemu))?;
    let seconds = started.elapsed().as_secs_f64();
    // Everything up to the status reply, and any late repeat behind it.
    host.drain_input().map_err(|e| link_failed(e, &mut qemu))?;
    let faults = (
        *host.transport().inner.to_peer(),
        *host.transport().inner.from_peer(),
    );
    let host_stats = *host.stats();
    // Every trial has arrived: the run is complete. A lost acknowledgement of the
    // Stop (or a firmware that does not exit after it) is a warning in the report,
    // not a reason to discard the trials.
    let mut warnings = Vec::new();
    if let Err(e) = host.stop() {
        warnings.push(format!("the firmware did not acknowledge Stop: {e}"));
    }
    let qemu_command = qemu.command_line.clone();
    drop(host);
    let log = match qemu.wait(EXIT_TIMEOUT) {
        Ok((status, log)) => {
            if !status.success() {
                warnings.push(format!(
                    "the firmware did not exit cleanly after Stop ({status})"
                ));
            }
            log
        }
        Err(FilError::Qemu { what, log }) => {
            warnings.push(what);
            log
        }
        Err(e) => return Err(e),
    };
    let report = FilReport {
        lifetimes,
        runs,
        host: host_stats,
        faults,
        final_status,
        host_frames_ok: host_stats.frames_ok,
        seconds,
        firmware: parse_firmware_log(&log),
        qemu_command,
        qemu_log: log,
        elf,
        warnings,
    };
    interrupt::check()?;
    let toml = staging.path(EXPERIMENT_TOML);
    std::fs::write(&toml, experiment.to_toml())
        .map_err(|source| SimError::Write { path: toml, source })?;
    summary::write_trials_csv(&staging.path(TRIALS_CSV), &report.runs)?;
    let summary = summary::summarise(spec, conditions, &report.runs);
    summary::write_summary_json(&staging.path(SUMMARY_JSON), &summary)?;
    write_report(&staging.path(FIL_JSON), spec, conditions, options, &report)?;
    interrupt::check()?;
    staging.commit(&OUTPUT_FILES)?;
    Ok(report)
}

/// [`run`]'s lifetimes against the robot at the other end of `host` — the firmware
/// in QEMU, or an emulated robot (`ssrl_link::brain::Brain` in a thread): Hello, then
/// every lifetime, in `reproduce`'s order (condition, then lifetime). Returns what
/// `trials.csv` is written from and each lifetime's figures; sends no `Stop`.
pub fn run_lifetimes<K: FilTask, T: Read + Write, C: ssrl_link::host::Clock>(
    experiment: &Experiment,
    options: &FilOptions,
    host: &mut Host<K, T, C>,
) -> Result<(Vec<LifetimeRun>, Vec<FilLifetime>), FilError> {
    run_lifetimes_observed(experiment, options, host, &Unwatched)
}

/// [`run_lifetimes`], telling `observer` as [`run_observed`] does.
pub fn run_lifetimes_observed<K: FilTask, T: Read + Write, C: ssrl_link::host::Clock>(
    experiment: &Experiment,
    options: &FilOptions,
    host: &mut Host<K, T, C>,
    observer: &dyn Observer,
) -> Result<(Vec<LifetimeRun>, Vec<FilLifetime>), FilError> {
    let (spec, conditions) = (&experiment.spec, experiment.conditions.as_slice());
    let (referee, kinds) = prepare::<K>(experiment)?;
    session(
        spec,
        conditions,
        &kinds,
        options,
        &referee,
        host,
        observer,
        &mut String::new,
    )
}

/// The session: Hello, every lifetime, in `run_conditions`' order (condition, then
/// lifetime), told to `observer` trial by trial (a trial through the firmware takes
/// milliseconds: the call is nothing beside it). `log` gives the robot's log for an
/// error message.
#[allow(clippy::too_many_arguments)] // the run's parts, each its own
fn session<K: FilTask, T: Read + Write, C: ssrl_link::host::Clock>(
    spec: &ExperimentSpec,
    conditions: &[&dyn Condition],
    kinds: &[ControllerKind],
    options: &FilOptions,
    referee: &K::Referee,
    host: &mut Host<K, T, C>,
    observer: &dyn Observer,
    log: &mut dyn FnMut() -> String,
) -> Result<(Vec<LifetimeRun>, Vec<FilLifetime>), FilError> {
    let qemu = log;
    let link = |condition: &'static str,
                lifetime: u32,
                error: RemoteError,
                log: &mut dyn FnMut() -> String| {
        if interrupt::requested() {
            return FilError::Sim(SimError::Interrupted);
        }
        FilError::Link {
            condition,
            lifetime,
            error,
            log: log(),
        }
    };
    host.hello()
        .map_err(|e| link("session", 0, e.into(), qemu))?;
    let total = u64::from(spec.lifetimes) * u64::from(spec.trials) * conditions.len() as u64;
    let mut done = 0u64;
    let mut last_progress = Instant::now();
    let started = Instant::now();
    let mut runs = Vec::new();
    let mut lifetimes = Vec::new();
    for (&condition, &kind) in conditions.iter().zip(kinds) {
        for lifetime in 0..spec.lifetimes {
            let name = condition.name();
            let lifetime_seeds = LifetimeSeeds::derive(spec.master_seed, lifetime);
            let seeds = lifetime_seeds.condition(condition.seed_stream());
            let layout = spec.layout(lifetime);
            let mut world = TrialWorld::new(K::world(spec, &lifetime_seeds, &seeds, &layout)?);
            let window = reward_window(spec);
            let begun = host
                .begin_lifetime(kind, seeds.controller, window, &spec.limits)
                .map_err(|e| link(name, lifetime, e.into(), qemu))?;
            if Some(begun.digest) != K::initial_digest(kind, seeds.controller, window) {
                return Err(FilError::Robot {
                    condition: name,
                    lifetime,
                    what: format!(
                        "the firmware's initial μ/σ digest {:#018x} is not the host's build of the same controller",
                        begun.digest
                    ),
                });
            }
            let mut trials = Vec::with_capacity(spec.trials as usize);
            let mut failed_attempts = 0;
            let mut forced = Vec::new();
            for trial in 0..spec.trials {
                interrupt::check()?;
                world.trial = trial;
                let abandon_at = options
                    .abandon
                    .iter()
                    .find(|a| a.condition == name && a.lifetime == lifetime && a.trial == trial)
                    .map(|a| a.step);
                // Set before the trial begins, so that a retried attempt, which starts
                // from the world as the first one began, records too.
                let watched = observer.wants_poses(name, lifetime, trial);
                K::set_recording(&mut world.world, watched);
                let mut referee = referee.clone();
                let completed = remote::drive_trial_recovering(
                    host,
                    &mut world,
                    trial,
                    &spec.limits,
                    &mut referee,
                    &options.recovery,
                    abandon_at,
                    kind,
                )
                .map_err(|e| link(name, lifetime, e, qemu))?;
                failed_attempts += completed.failed_attempts;
                forced.extend(completed.forced);
                let record = K::record(&completed.outcome);
                if let (true, Some(poses)) = (watched, K::trajectory(&world.world)) {
                    observer.trial_poses(&WatchedTrial {
                        condition: name,
                        lifetime,
                        layout: &layout,
                        trial,
                        poses,
                        outcome: record,
                    });
                }
                trials.push(record);
                observer.trials_done(1);
                done += 1;
                if options.progress && last_progress.elapsed() >= Duration::from_secs(5) {
                    last_progress = Instant::now();
                    eprintln!(
                        "progress: {done} / {total} trials through the firmware, {:.0} requests/s",
                        host.stats().requests as f64 / started.elapsed().as_secs_f64().max(1e-9)
                    );
                }
            }
            let status = host
                .status()
                .map_err(|e| link(name, lifetime, e.into(), qemu))?;
            let robot = |what: String| FilError::Robot {
                condition: name,
                lifetime,
                what,
            };
            if status.trials != spec.trials || status.refused != 0 {
                return Err(robot(format!(
                    "the firmware updated {} trials and refused {}; the host completed {}",
                    status.trials, status.refused, spec.trials
                )));
            }
            if status.abandoned > failed_attempts + forced.len() as u32 {
                return Err(robot(format!(
                    "the firmware abandoned {} trials; the host gave up {} attempts",
                    status.abandoned,
                    failed_attempts + forced.len() as u32
                )));
            }
            if !status.healthy {
                return Err(robot("μ is not finite or σ is out of bounds".to_string()));
            }
            let run = LifetimeRun {
                condition: name,
                lifetime,
                arena: K::arena(spec, layout)?,
                trials,
                recorded: Vec::new(),
            };
            observer.lifetime_done(&run);
            runs.push(run);
            lifetimes.push(FilLifetime {
                condition: name,
                lifetime,
                begun,
                failed_attempts,
                forced,
                status,
            });
        }
    }
    Ok((runs, lifetimes))
}
