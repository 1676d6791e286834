//! Firmware in the loop: the real firmware image runs in QEMU as the robot's brain,
//! this simulator is its body and arena, and they talk over the emulated UART — the
//! link a robot uses over its USB/UART passthrough or radio.
//!
//! [`run`] builds (or takes) `firmware-example`'s `fil` binary, starts
//! `qemu-system-arm` (`-machine netduinoplus2 -icount shift=0`, semihosting for the
//! firmware's log and exit status), with USART1 on a TCP chardev that QEMU connects
//! to a port this process listens on, and runs whole lifetimes through it:
//!
//! - each lifetime begins with [`Host::begin_lifetime`] and the controller seed the
//!   host-only run uses ([`LifetimeSeeds::derive`]`(master, lifetime).condition(stream)`);
//!   the firmware builds the controller itself and the host checks the digest of its
//!   initial μ and σ against its own build of it;
//! - the world (light layout, motor noise) stays here: [`SimWorld`], driven through
//!   the robot's answers by [`ssrl_link::remote`] in the order the host-only control
//!   loop drives it, so a firmware that computes the same bits gives the same
//!   trials;
//! - the outputs are `reproduce`'s `experiment.toml`, `trials.csv` and
//!   `summary.json` (byte-identical to `reproduce`'s for the same experiment), plus
//!   `fil.json`: the link's counters, the fault injector's, the firmware's measured
//!   link cost, and the speed of the run.
//!
//! The experiment is any experiment file's (the world — arena, lights, rewards, robot
//! — stays on the host), but the firmware runs the paper's learner parameters,
//! limits and wheel scale (`Config::PAPER`, `TrialLimits::PAPER`, `PaperTask::PAPER`)
//! with a reward window of at most 800 trials, and starts every lifetime fresh: an
//! experiment that asks for other values, or for `learner.start`, is refused before
//! QEMU starts. The firmware's conditions are the learner and the random control.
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

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use rand_core::SeedableRng;
use serde_json::json;
use ssrl_link::brain::digest;
use ssrl_link::fault::{FaultRates, Faulty};
use ssrl_link::host::{Host, HostConfig, HostError};
use ssrl_link::remote::{self, ForcedAbandon, Recovery, RemoteError};
use ssrl_link::{ControllerKind, LifetimeAck, Status};
use ssrl_nostd::drive::WheelSpeeds;
use ssrl_nostd::hal::{Actuator, Arena, ControlClock, Sensor};
use ssrl_nostd::paper::vision::{CameraLine, LightColour};
use ssrl_nostd::paper::{PAPER_WINDOW, PaperLearner, PaperRandomControl, PaperTask};
use ssrl_nostd::{Config, DefaultRng, LearnerOptions, TrialLimits, TrialRng};

use ssrl_arena::SimWorld;
use ssrl_lab::conditions::{self, Condition};
use ssrl_lab::error::SimError;
use ssrl_lab::experiment::{ExperimentSpec, LifetimeRun, LifetimeSeeds, TrialRecord};
use ssrl_lab::experiment_file::Experiment;
use ssrl_lab::output::Staging;
use ssrl_lab::reproduce::{EXPERIMENT_TOML, SUMMARY_JSON, TRIALS_CSV};
use ssrl_lab::{interrupt, summary};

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
    /// The experiment is not the one the firmware runs.
    #[error(
        "the firmware runs the paper's {what} (Config::PAPER, TrialLimits::PAPER, PaperTask::PAPER); this experiment's differs, so its trials could not match: run it with `reproduce` instead"
    )]
    NotThePaper {
        /// Which part differs.
        what: &'static str,
    },
    /// A condition the firmware does not run.
    #[error("the firmware runs the conditions `learner` and `random`; `{0}` is not one of them")]
    Condition(String),
    /// A bad option.
    #[error("{0}")]
    Option(String),
    /// The firmware could not be built, or the ELF given is missing.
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
            FilError::NotThePaper { .. } | FilError::Condition(_) | FilError::Option(_) => 2,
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
                ..HostConfig::default()
            },
            recovery: Recovery::default(),
            abandon: Vec::new(),
            progress: false,
        }
    }
}

/// `firmware-example/`, next to this crate in the repository.
pub fn firmware_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("firmware-example")
}

/// `program`, free of every variable an outer cargo set, so that rustup and cargo
/// resolve the firmware's toolchain and `.cargo/config.toml` from its own folder.
/// (The firmware tests in `tests/` build and run the firmware through this too.)
pub fn clean_command(program: &str) -> Command {
    let mut command = Command::new(program);
    for (key, _) in std::env::vars_os() {
        let key = key.to_string_lossy().into_owned();
        let keep =
            key == "CARGO_HOME" || key.starts_with("CARGO_NET_") || key.starts_with("CARGO_HTTP_");
        if (key.starts_with("CARGO") && !keep)
            || key.starts_with("RUSTC")
            || key.starts_with("RUSTDOC")
            || key == "RUSTUP_TOOLCHAIN"
            || key == "RUSTFLAGS"
        {
            command.env_remove(&key);
        }
    }
    command
}

/// Builds the `fil` firmware (`cargo build --release --features fil --bin fil` in
/// `firmware-example/`, into `target_dir` relative to it) and returns its ELF.
pub fn build_firmware(target_dir: &Path) -> Result<PathBuf, FilError> {
    let dir = firmware_dir();
    if !dir.join("Cargo.toml").is_file() {
        return Err(FilError::Firmware(format!(
            "no firmware-example/ at {}: give the firmware ELF with --elf",
            dir.display()
        )));
    }
    let status = clean_command("cargo")
        .current_dir(&dir)
        .args(["build", "--release", "--features", "fil", "--bin", "fil"])
        .arg("--target-dir")
        .arg(target_dir)
        .status()
        .map_err(|e| FilError::Firmware(format!("cannot run cargo to build the firmware: {e}")))?;
    if !status.success() {
        return Err(FilError::Firmware(format!(
            "the firmware build failed ({status}): cargo build --release --features fil --bin fil in {}",
            dir.display()
        )));
    }
    let target_dir = if target_dir.is_absolute() {
        target_dir.to_path_buf()
    } else {
        dir.join(target_dir)
    };
    Ok(target_dir.join("thumbv7em-none-eabihf/release/fil"))
}

/// The target folder `run` builds the firmware into, relative to `firmware-example/`.
pub const FIRMWARE_TARGET_DIR: &str = "target/variants/fil";

/// What QEMU printed, gathered by a thread per stream.
#[derive(Clone, Default)]
struct Log(Arc<Mutex<String>>);

impl Log {
    fn text(&self) -> String {
        self.0.lock().map(|s| s.clone()).unwrap_or_default()
    }

    fn gather(&self, mut from: impl Read + Send + 'static) -> JoinHandle<()> {
        let log = self.clone();
        std::thread::spawn(move || {
            let mut buf = [0u8; 4096];
            while let Ok(n) = from.read(&mut buf) {
                if n == 0 {
                    break;
                }
                if let Ok(mut s) = log.0.lock() {
                    s.push_str(&String::from_utf8_lossy(&buf[..n]));
                }
            }
        })
    }
}

/// A running QEMU, killed and reaped when dropped.
pub struct Qemu {
    child: Child,
    log: Log,
    readers: Vec<JoinHandle<()>>,
    /// The command line, for the report.
    pub command_line: String,
}

impl Qemu {
    /// Starts `qemu` on `elf` with USART1 connecting to `port` on this machine.
    fn start(qemu: &str, elf: &Path, port: u16) -> Result<Qemu, FilError> {
        let args: Vec<String> = [
            "-machine",
            "netduinoplus2",
            "-display",
            "none",
            "-monitor",
            "none",
            "-semihosting-config",
            "enable=on,target=native",
            "-icount",
            "shift=0",
            "-chardev",
            &format!("socket,id=link,host=127.0.0.1,port={port},nodelay=on"),
            "-serial",
            "chardev:link",
            "-kernel",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([elf.display().to_string()])
        .collect();
        let Some(program) = find_program(qemu) else {
            return Err(FilError::Qemu {
                what: format!(
                    "{qemu} is not on PATH; install it with `sudo apt-get install qemu-system-arm` (Debian/Ubuntu)"
                ),
                log: String::new(),
            });
        };
        // On Linux, util-linux's `setpriv` gives QEMU a parent-death signal: it is
        // killed by the kernel if this process dies without its cleanup (SIGKILL, a
        // second Ctrl-C). Without `setpriv`, QEMU starts directly.
        let guarded = cfg!(target_os = "linux")
            .then(|| find_program("setpriv"))
            .flatten();
        let mut command = match &guarded {
            Some(setpriv) => {
                let mut c = Command::new(setpriv);
                c.args(["--pdeathsig", "KILL", "--"]).arg(&program);
                c
            }
            None => Command::new(&program),
        };
        let mut child = command
            .args(&args)
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .map_err(|e| FilError::Qemu {
                what: format!("cannot start {}: {e}", program.display()),
                log: String::new(),
            })?;
        let log = Log::default();
        let mut readers = Vec::new();
        if let Some(out) = child.stdout.take() {
            readers.push(log.gather(out));
        }
        if let Some(err) = child.stderr.take() {
            readers.push(log.gather(err));
        }
        Ok(Qemu {
            child,
            log,
            readers,
            command_line: format!(
                "{}{} {}",
                if guarded.is_some() {
                    "setpriv --pdeathsig KILL -- "
                } else {
                    ""
                },
                program.display(),
                args.join(" ")
            ),
        })
    }

    /// Its exit status, if it exited.
    fn exited(&mut self) -> Option<ExitStatus> {
        self.child.try_wait().ok().flatten()
    }

    /// A QEMU error with `what` and its output so far.
    fn error(&mut self, what: impl Into<String>) -> FilError {
        let mut what = what.into();
        if let Some(status) = self.exited() {
            what.push_str(&format!(" (QEMU exited: {status})"));
        }
        FilError::Qemu {
            what,
            log: self.log.text(),
        }
    }

    /// Waits up to `timeout` for QEMU to exit by itself; returns its status and log.
    fn wait(mut self, timeout: Duration) -> Result<(ExitStatus, String), FilError> {
        let started = Instant::now();
        loop {
            if let Some(status) = self.exited() {
                for reader in self.readers.drain(..) {
                    let _ = reader.join();
                }
                return Ok((status, self.log.text()));
            }
            if started.elapsed() > timeout {
                return Err(self.error(format!(
                    "QEMU did not exit within {} s after the firmware answered Stop",
                    timeout.as_secs()
                )));
            }
            std::thread::sleep(Duration::from_millis(5));
        }
    }
}

impl Drop for Qemu {
    fn drop(&mut self) {
        if self.exited().is_none() {
            let _ = self.child.kill();
        }
        let _ = self.child.wait();
    }
}

/// `program` as a path: itself if it names a file (has a `/`), else the first match
/// on `PATH`.
fn find_program(program: &str) -> Option<PathBuf> {
    if program.contains('/') {
        let path = PathBuf::from(program);
        return path.is_file().then_some(path);
    }
    std::env::split_paths(&std::env::var_os("PATH")?)
        .map(|dir| dir.join(program))
        .find(|path| path.is_file())
}

/// Waits for QEMU to connect to `listener`, then for the firmware's ready byte.
fn connect(listener: &TcpListener, qemu: &mut Qemu) -> Result<TcpStream, FilError> {
    listener
        .set_nonblocking(true)
        .map_err(|e| qemu.error(format!("cannot poll the link's port: {e}")))?;
    let started = Instant::now();
    let stream = loop {
        match listener.accept() {
            Ok((stream, _)) => break stream,
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {}
            Err(e) => return Err(qemu.error(format!("cannot accept QEMU's connection: {e}"))),
        }
        interrupt::check()?;
        if qemu.exited().is_some() {
            return Err(qemu.error("QEMU exited before connecting its serial port"));
        }
        if started.elapsed() > START_TIMEOUT {
            return Err(qemu.error(format!(
                "QEMU did not connect its serial port within {} s",
                START_TIMEOUT.as_secs()
            )));
        }
        std::thread::sleep(Duration::from_millis(2));
    };
    let setup = |s: &TcpStream| -> std::io::Result<()> {
        s.set_nonblocking(false)?;
        s.set_nodelay(true)?;
        s.set_read_timeout(Some(READ_TIMEOUT))
    };
    setup(&stream).map_err(|e| qemu.error(format!("cannot set the link up: {e}")))?;
    // The firmware's ready signal: one delimiter once its receiver is enabled.
    let mut byte = [0u8; 1];
    let mut stream = stream;
    loop {
        match stream.read(&mut byte) {
            Ok(0) => return Err(qemu.error("the firmware closed the link before it was ready")),
            Ok(_) if byte[0] == 0 => return Ok(stream),
            Ok(_) => {
                return Err(qemu.error(format!(
                    "the firmware sent {:#04x} before its ready signal (is this the `fil` firmware?)",
                    byte[0]
                )));
            }
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                ) => {}
            Err(e) => return Err(qemu.error(format!("the link failed: {e}"))),
        }
        interrupt::check()?;
        if qemu.exited().is_some() {
            return Err(qemu.error("QEMU exited before the firmware was ready"));
        }
        if started.elapsed() > START_TIMEOUT {
            return Err(qemu.error(format!(
                "the firmware was not ready within {} s",
                START_TIMEOUT.as_secs()
            )));
        }
    }
}

/// The host's transport to the firmware: the TCP stream, through the fault injector
/// (which with no faults passes everything and counts the frames), checking the
/// interrupt flag on every read timeout so a Ctrl-C ends a wait at once.
pub struct Transport {
    inner: Faulty<TcpStream>,
}

impl Read for Transport {
    fn read(&mut self, buf: &mut [u8]) -> std::io::Result<usize> {
        // Not `ErrorKind::Interrupted`, which means "try again" to the host.
        if interrupt::requested() {
            return Err(std::io::Error::other("interrupted"));
        }
        self.inner.read(buf)
    }
}

impl Write for Transport {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.inner.write(buf)
    }
    fn flush(&mut self) -> std::io::Result<()> {
        self.inner.flush()
    }
}

/// One lifetime's world, with the trial under way: the raw value of a light is the
/// layout's for *this* trial index, whatever attempts it took (`SimWorld`'s own
/// `raw_value` counts trials begun, which a retried trial would advance).
struct TrialWorld {
    world: SimWorld,
    trial: u32,
}

impl Sensor for TrialWorld {
    type Observation = CameraLine;
    type Error = std::convert::Infallible;
    fn sense(&mut self) -> Result<CameraLine, Self::Error> {
        self.world.sense()
    }
}

impl Actuator for TrialWorld {
    type Command = WheelSpeeds;
    type Error = std::convert::Infallible;
    fn actuate(&mut self, speeds: WheelSpeeds) -> Result<(), Self::Error> {
        self.world.actuate(speeds)
    }
    fn stop(&mut self) -> Result<(), Self::Error> {
        self.world.stop()
    }
}

impl ControlClock for TrialWorld {
    type Error = std::convert::Infallible;
    fn wait_for_tick(&mut self) -> Result<(), Self::Error> {
        self.world.wait_for_tick()
    }
}

impl Arena for TrialWorld {
    type Event = LightColour;
    type Value = f32;
    type Error = std::convert::Infallible;
    fn begin_trial(&mut self) -> Result<(), Self::Error> {
        self.world.begin_trial()
    }
    fn raw_value(&mut self, colour: LightColour) -> Result<f32, Self::Error> {
        Ok(self.world.layout().value(colour, self.trial))
    }
}

/// The controller the firmware runs for `condition`.
pub(crate) fn controller_kind(condition: &dyn Condition) -> Result<ControllerKind, FilError> {
    match condition.name() {
        n if n == conditions::LEARNER.name => Ok(ControllerKind::Learner),
        n if n == conditions::RANDOM.name => Ok(ControllerKind::RandomControl),
        other => Err(FilError::Condition(other.to_string())),
    }
}

/// The learner's reward-window length: the experiment's (`learner.window`, by
/// default 20 % of the lifetime), as the host-only run builds its learner.
pub fn reward_window(spec: &ExperimentSpec) -> u32 {
    u32::try_from(spec.window).unwrap_or(u32::MAX)
}

/// The digest of the controller the host-only run builds for this lifetime: what the
/// firmware's [`LifetimeAck::digest`] must be.
pub(crate) fn expected_initial_digest(kind: ControllerKind, seed: u64, window: u32) -> Option<u64> {
    let mut rng = DefaultRng::lifetime_start(seed);
    match kind {
        ControllerKind::Learner => {
            let c = PaperLearner::new(
                LearnerOptions {
                    window: Some(window as usize),
                    ..Config::PAPER.into()
                },
                &mut rng,
            )
            .ok()?;
            Some(digest(c.mu(), c.sigma()))
        }
        ControllerKind::RandomControl => {
            let c = PaperRandomControl::new(Config::PAPER).ok()?;
            Some(digest(c.mu(), c.sigma()))
        }
    }
}

/// Refuses an experiment the firmware does not run.
pub(crate) fn check_paper(spec: &ExperimentSpec) -> Result<(), FilError> {
    if spec.config != Config::PAPER {
        return Err(FilError::NotThePaper {
            what: "learner parameters",
        });
    }
    if spec.limits != TrialLimits::PAPER {
        return Err(FilError::NotThePaper {
            what: "trial limits",
        });
    }
    if spec.task != PaperTask::PAPER {
        return Err(FilError::NotThePaper {
            what: "wheel scale",
        });
    }
    if spec.window > PAPER_WINDOW {
        return Err(FilError::Option(format!(
            "the firmware's learner holds a reward window of at most {PAPER_WINDOW} trials; this experiment's is {} (learner.window)",
            spec.window
        )));
    }
    if spec.learner_start.is_some() {
        return Err(FilError::Option(
            "the firmware starts every lifetime fresh: learner.start (a snapshot to start from) cannot be sent over the link yet"
                .to_string(),
        ));
    }
    Ok(())
}

/// One lifetime as the firmware ran it.
#[derive(Clone, Debug, PartialEq)]
pub struct FilLifetime {
    /// The condition.
    pub condition: &'static str,
    /// The lifetime.
    pub lifetime: u32,
    /// What the firmware built.
    pub begun: LifetimeAck,
    /// Attempts of its trials that failed and were retried.
    pub failed_attempts: u32,
    /// Trials abandoned on purpose, with the firmware's status around each.
    pub forced: Vec<ForcedAbandon>,
    /// The firmware's status at the lifetime's end.
    pub status: Status,
}

/// What a run did, besides its trials.
#[derive(Clone, Debug)]
pub struct FilReport {
    /// The firmware's lifetimes, in run order.
    pub lifetimes: Vec<FilLifetime>,
    /// The runs, as `reproduce` would have them (for `trials.csv`).
    pub runs: Vec<LifetimeRun>,
    /// The host's link counters.
    pub host: ssrl_link::host::HostStats,
    /// What the fault injector did: towards the firmware, and back.
    pub faults: (ssrl_link::fault::FaultStats, ssrl_link::fault::FaultStats),
    /// The firmware's status after the last lifetime, taken over a clean line (its
    /// link counters are exact).
    pub final_status: Status,
    /// The host's frames accepted, counted after that final exchange.
    pub host_frames_ok: u64,
    /// Seconds from the first request to the last.
    pub seconds: f64,
    /// The firmware's `fil …` log lines as `key=value` pairs, by line prefix.
    pub firmware: serde_json::Map<String, serde_json::Value>,
    /// QEMU's command line.
    pub qemu_command: String,
    /// QEMU's whole output.
    pub qemu_log: String,
    /// The ELF run.
    pub elf: PathBuf,
}

impl FilReport {
    /// Control steps driven (all lifetimes, retried attempts included).
    pub fn control_steps(&self) -> u64 {
        self.lifetimes.iter().map(|l| l.status.steps).sum()
    }

    /// Instructions per control step the firmware spent on the link — receiving,
    /// checking, decoding and unpacking the camera frame, encoding and sending the
    /// command, the UART's transmit register writes included, the gathering of
    /// received bytes and the measurement's own cost excluded — from its SysTick
    /// counts and calibration: the mean, and the worst step's.
    pub fn link_instructions_per_step(&self) -> Option<(f64, u64)> {
        let num =
            |line: &str, key: &str| -> Option<f64> { self.firmware.get(line)?.get(key)?.as_f64() };
        let per_tick =
            num("ready", "calibration_instructions")? / num("ready", "calibration_ticks")?;
        let overhead = num("meter", "overhead_ticks")?;
        let count = num("cost", "camera_count")?;
        let spans = count + num("cost", "command_count")?;
        let sum = num("cost", "camera_ticks_sum")? + num("cost", "command_ticks_sum")?;
        let worst = num("cost", "camera_ticks_max")? + num("cost", "command_ticks_max")?;
        (count > 0.0).then(|| {
            (
                (sum - spans * overhead) * per_tick / count,
                ((worst - 2.0 * overhead) * per_tick).round() as u64,
            )
        })
    }
}

/// The firmware's `fil <line> key=value …` lines, by `<line>`.
fn parse_firmware_log(log: &str) -> serde_json::Map<String, serde_json::Value> {
    let mut out = serde_json::Map::new();
    for line in log.lines() {
        let Some(rest) = line.strip_prefix("fil ") else {
            continue;
        };
        let mut words = rest.split_whitespace();
        let Some(name) = words.next() else { continue };
        let mut fields = serde_json::Map::new();
        for word in words {
            if let Some((k, v)) = word.split_once('=') {
                let value = v
                    .parse::<u64>()
                    .map(serde_json::Value::from)
                    .unwrap_or_else(|_| serde_json::Value::from(v));
                fields.insert(k.to_string(), value);
            }
        }
        out.insert(name.to_string(), serde_json::Value::Object(fields));
    }
    out
}

/// Runs `experiment`'s lifetimes through the firmware in QEMU, and writes
/// `experiment.toml`, `trials.csv`, `summary.json` and `fil.json` into `out` (all or
/// nothing, as `reproduce` does).
pub fn run(
    experiment: &Experiment,
    options: &FilOptions,
    out: &Path,
) -> Result<FilReport, FilError> {
    let (spec, conditions) = (&experiment.spec, experiment.conditions.as_slice());
    spec.validate()?;
    check_paper(spec)?;
    let kinds = conditions
        .iter()
        .map(|&c| controller_kind(c))
        .collect::<Result<Vec<_>, _>>()?;
    if let Some(f) = options.faults
        && !(0.0..=0.5).contains(&f.rate)
    {
        return Err(FilError::Option(format!(
            "the fault rate must be in [0, 0.5], not {}",
            f.rate
        )));
    }
    let staging = Staging::new(out)?;
    let elf = match &options.elf {
        Some(elf) if elf.is_file() => elf.clone(),
        Some(elf) => {
            return Err(FilError::Firmware(format!(
                "the firmware ELF {} does not exist",
                elf.display()
            )));
        }
        None => build_firmware(Path::new(FIRMWARE_TARGET_DIR))?,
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
    let transport = Transport {
        inner: Faulty::new(stream, fault_seed, rates, rates),
    };
    let mut host = Host::new(transport, options.host);
    let started = Instant::now();
    let (runs, lifetimes) = session(spec, conditions, &kinds, options, &mut host, &mut qemu)?;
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
    host.stop().map_err(|e| link_failed(e, &mut qemu))?;
    let qemu_command = qemu.command_line.clone();
    drop(host);
    let (status, log) = qemu.wait(EXIT_TIMEOUT)?;
    if !status.success() {
        return Err(FilError::Qemu {
            what: format!("the firmware did not exit cleanly after Stop ({status})"),
            log,
        });
    }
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

/// The session: Hello, every lifetime, in `run_conditions`' order (condition, then
/// lifetime).
fn session(
    spec: &ExperimentSpec,
    conditions: &[&dyn Condition],
    kinds: &[ControllerKind],
    options: &FilOptions,
    host: &mut Host<Transport>,
    qemu: &mut Qemu,
) -> Result<(Vec<LifetimeRun>, Vec<FilLifetime>), FilError> {
    let link = |condition: &'static str, lifetime: u32, error: RemoteError, qemu: &mut Qemu| {
        if interrupt::requested() {
            return FilError::Sim(SimError::Interrupted);
        }
        FilError::Link {
            condition,
            lifetime,
            error,
            log: qemu.log.text(),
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
            let seeds = LifetimeSeeds::derive(spec.master_seed, lifetime)
                .condition(condition.seed_stream());
            let layout = spec.layout(lifetime);
            let mut world = TrialWorld {
                world: SimWorld::new(spec.world, layout, DefaultRng::seed_from_u64(seeds.world)),
                trial: 0,
            };
            let window = reward_window(spec);
            let begun = host
                .begin_lifetime(kind, seeds.controller, window)
                .map_err(|e| link(name, lifetime, e.into(), qemu))?;
            if Some(begun.digest) != expected_initial_digest(kind, seeds.controller, window) {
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
                let completed = remote::drive_trial_recovering(
                    host,
                    &mut world,
                    trial,
                    &spec.limits,
                    &spec.task,
                    &options.recovery,
                    abandon_at,
                    kind,
                )
                .map_err(|e| link(name, lifetime, e, qemu))?;
                failed_attempts += completed.failed_attempts;
                forced.extend(completed.forced);
                trials.push(TrialRecord {
                    reward: completed.outcome.reward,
                    reached: completed.outcome.reached,
                    steps: completed.outcome.steps,
                });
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
            runs.push(LifetimeRun {
                condition: name,
                lifetime,
                layout,
                trials,
                recorded: Vec::new(),
            });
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

/// Writes `fil.json`: the run's parameters, the link's and the injector's counters,
/// the firmware's figures and the speed.
fn write_report(
    path: &Path,
    spec: &ExperimentSpec,
    conditions: &[&dyn Condition],
    options: &FilOptions,
    r: &FilReport,
) -> Result<(), FilError> {
    let h = &r.host;
    let fault_json = |f: &ssrl_link::fault::FaultStats| {
        json!({
            "frames": f.frames, "delivered": f.delivered, "clean": f.clean,
            "damaged": f.damaged, "run_into": f.run_into, "bytes_dropped": f.bytes_dropped,
            "bits_flipped": f.bits_flipped, "frames_duplicated": f.frames_duplicated,
            "frames_truncated": f.frames_truncated,
        })
    };
    let status_json = |s: &Status| {
        json!({
            "trials": s.trials, "refused": s.refused, "abandoned": s.abandoned,
            "steps": s.steps, "digest": format!("{:#018x}", s.digest), "healthy": s.healthy,
            "link": {
                "frames_ok": s.link.frames_ok, "frames_refused": s.link.frames_refused,
                "duplicates": s.link.duplicates, "garbled_sent": s.link.garbled_sent,
            },
        })
    };
    let steps = r.control_steps();
    let link_cost = r.link_instructions_per_step();
    let report = json!({
        "elf": r.elf.display().to_string(),
        "qemu_command": r.qemu_command,
        "lifetimes_per_condition": spec.lifetimes,
        "trials_per_lifetime": spec.trials,
        "master_seed": spec.master_seed,
        "conditions": conditions.iter().map(|c| c.name()).collect::<Vec<_>>(),
        "reward_window": reward_window(spec),
        "faults": options.faults.map(|f| json!({
            "byte_error_rate": f.rate, "seed": f.seed,
            "to_firmware": fault_json(&r.faults.0), "to_host": fault_json(&r.faults.1),
        })),
        "host_link": {
            "reply_timeout_ms": options.host.reply_timeout.as_secs_f64() * 1e3,
            "tries": options.host.tries,
            "requests": h.requests, "frames_sent": h.frames_sent, "resends": h.resends,
            "early_resends": h.early_resends, "timeouts": h.timeouts, "give_ups": h.give_ups,
            "frames_ok": h.frames_ok, "replies": h.replies, "stale": h.stale,
            "garbled_received": h.garbled, "frames_refused": h.frame_errors.total(),
        },
        "accounting": {
            "firmware_frames_ok": r.final_status.link.frames_ok,
            "injector_clean_to_firmware": r.faults.0.clean,
            "host_frames_ok": r.host_frames_ok,
            "injector_clean_to_host": r.faults.1.clean,
            "exact": u64::from(r.final_status.link.frames_ok) == r.faults.0.clean
                && r.host_frames_ok == r.faults.1.clean,
        },
        "lifetimes": r.lifetimes.iter().map(|l| json!({
            "condition": l.condition, "lifetime": l.lifetime,
            "seed": l.begun.seed, "window": l.begun.window,
            "initial_digest": format!("{:#018x}", l.begun.digest),
            "failed_attempts": l.failed_attempts,
            "forced_abandons": l.forced.iter().map(|f| json!({
                "trial": f.trial, "step": f.step,
                "before": status_json(&f.before), "after": status_json(&f.after),
            })).collect::<Vec<_>>(),
            "status": status_json(&l.status),
        })).collect::<Vec<_>>(),
        "speed": {
            "seconds": r.seconds,
            "round_trips": h.replies,
            "round_trips_per_second": h.replies as f64 / r.seconds.max(1e-9),
            "control_steps": steps,
            "control_steps_per_second": steps as f64 / r.seconds.max(1e-9),
        },
        "firmware": r.firmware,
        "link_instructions_per_step": link_cost.map(|(mean, worst)| json!({
            "mean": mean, "worst": worst,
        })),
    });
    let text = serde_json::to_string_pretty(&report).map_err(|e| {
        FilError::Sim(SimError::Write {
            path: path.to_path_buf(),
            source: e.into(),
        })
    })?;
    std::fs::write(path, text + "\n").map_err(|source| {
        FilError::Sim(SimError::Write {
            path: path.to_path_buf(),
            source,
        })
    })
}
