//! The firmware and its emulator: `firmware-example`'s `fil` binaries built (or
//! taken), `qemu-system-arm` started with the UART on a TCP chardev, the link's
//! transport over it, and QEMU stopped on every path.

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use ssrl_link::fault::Faulty;

use ssrl_lab::interrupt;

use super::{FilError, READ_TIMEOUT, START_TIMEOUT};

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

/// The FIL binaries' cargo build, in `firmware-example/`: both tasks' brains in one
/// call (`fil`, the paper's camera task; `fil-obstacle`, the obstacle task).
const BUILD_ARGS: [&str; 8] = [
    "build",
    "--release",
    "--features",
    "fil",
    "--bin",
    "fil",
    "--bin",
    "fil-obstacle",
];

/// Builds the FIL firmware, both tasks' binaries (`cargo build --release --features
/// fil --bin fil --bin fil-obstacle` in `firmware-example/`, into `target_dir`
/// relative to it), and returns the paper task's ELF; [`firmware_elf`] names either.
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
        .args(BUILD_ARGS)
        .arg("--target-dir")
        .arg(target_dir)
        .status()
        .map_err(|e| FilError::Firmware(format!("cannot run cargo to build the firmware: {e}")))?;
    if !status.success() {
        return Err(FilError::Firmware(format!(
            "the firmware build failed ({status}): cargo {} in {}",
            BUILD_ARGS.join(" "),
            dir.display()
        )));
    }
    Ok(firmware_elf(target_dir, "fil"))
}

/// The ELF of firmware binary `binary` as [`build_firmware`] builds it into
/// `target_dir` (relative to `firmware-example/`, or absolute).
pub fn firmware_elf(target_dir: &Path, binary: &str) -> PathBuf {
    let target_dir = if target_dir.is_absolute() {
        target_dir.to_path_buf()
    } else {
        firmware_dir().join(target_dir)
    };
    target_dir
        .join("thumbv7em-none-eabihf/release")
        .join(binary)
}

/// The target folder `run` builds the firmware into, relative to `firmware-example/`.
pub const FIRMWARE_TARGET_DIR: &str = "target/variants/fil";

/// What QEMU printed, gathered by a thread per stream.
#[derive(Clone, Default)]
pub(super) struct Log(Arc<Mutex<String>>);

impl Log {
    pub(super) fn text(&self) -> String {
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
    pub(super) log: Log,
    readers: Vec<JoinHandle<()>>,
    /// The command line, for the report.
    pub command_line: String,
}

impl Qemu {
    /// Starts `qemu` on `elf` with USART1 connecting to `port` on this machine.
    pub(super) fn start(qemu: &str, elf: &Path, port: u16) -> Result<Qemu, FilError> {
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
    pub(super) fn exited(&mut self) -> Option<ExitStatus> {
        self.child.try_wait().ok().flatten()
    }

    /// A QEMU error with `what` and its output so far.
    pub(super) fn error(&mut self, what: impl Into<String>) -> FilError {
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
    pub(super) fn wait(mut self, timeout: Duration) -> Result<(ExitStatus, String), FilError> {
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
pub(super) fn find_program(program: &str) -> Option<PathBuf> {
    if program.contains('/') {
        let path = PathBuf::from(program);
        return path.is_file().then_some(path);
    }
    std::env::split_paths(&std::env::var_os("PATH")?)
        .map(|dir| dir.join(program))
        .find(|path| path.is_file())
}

/// Waits for QEMU to connect to `listener`, then for the firmware's ready byte.
pub(super) fn connect(listener: &TcpListener, qemu: &mut Qemu) -> Result<TcpStream, FilError> {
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
    pub(super) inner: Faulty<TcpStream>,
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
