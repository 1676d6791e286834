//! `--watch` in a pseudo-terminal: the real binary draws its view, updates it, stops
//! the run on `q` and on Ctrl-C (status 130, the output folder untouched), closes on
//! `q` once the run finished, and leaves the terminal as it found it (its termios,
//! the alternate screen left, the cursor shown). A watched run writes the same bytes
//! as a run nobody watched; with stdout not a terminal `--watch` falls back to the
//! plain progress. `fil --watch` likewise, with the firmware in QEMU (skipped
//! without QEMU unless `SSRL_REQUIRE_QEMU=1`).
//!
//! The pseudo-terminal is `portable-pty`'s (it makes the pty the child's controlling
//! terminal); the screen is read back with `vt100`, since the view rewrites only the
//! cells that change. Every wait is for content, with a generous deadline.

use std::io::{Read, Write};
use std::path::Path;
use std::process::Command;
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use portable_pty::{Child, CommandBuilder, MasterPty, PtySize, SlavePty, native_pty_system};

const ROWS: u16 = 40;
const COLS: u16 = 130;
/// Far longer than any wait needs on a loaded machine; only a hang reaches it.
const DEADLINE: Duration = Duration::from_secs(120);
const ENTER_ALTERNATE: &[u8] = b"\x1b[?1049h";
const LEAVE_ALTERNATE: &[u8] = b"\x1b[?1049l";
const SHOW_CURSOR: &[u8] = b"\x1b[?25h";

/// `sim-host` on a pseudo-terminal, its output read as it comes.
struct Watched {
    child: Box<dyn Child + Send + Sync>,
    master: Box<dyn MasterPty + Send>,
    // Held open so that the terminal's settings can be read after the child exits.
    _slave: Box<dyn SlavePty + Send>,
    keys: Box<dyn Write + Send>,
    output: Arc<Mutex<Vec<u8>>>,
    /// The terminal's settings before the child started.
    before: String,
}

impl Watched {
    fn spawn(args: &[&str]) -> Watched {
        Watched::spawn_in(args, None)
    }

    fn spawn_in(args: &[&str], dir: Option<&Path>) -> Watched {
        Watched::spawn_with(args, dir, &[])
    }

    fn spawn_with(args: &[&str], dir: Option<&Path>, env: &[(&str, &str)]) -> Watched {
        let pair = native_pty_system()
            .openpty(PtySize {
                rows: ROWS,
                cols: COLS,
                pixel_width: 0,
                pixel_height: 0,
            })
            .unwrap();
        let before = format!(
            "{:?}",
            pair.master.get_termios().expect("the pty's settings")
        );
        let mut command = CommandBuilder::new(env!("CARGO_BIN_EXE_sim-host"));
        command.args(args);
        command.env("TERM", "xterm-256color");
        command.env_remove("SLURM_ARRAY_TASK_ID");
        // A panic's message, not pages of backtrace, on the 40 rows.
        command.env("RUST_BACKTRACE", "0");
        for (key, value) in env {
            command.env(key, value);
        }
        if let Some(dir) = dir {
            command.cwd(dir);
        }
        let child = pair.slave.spawn_command(command).unwrap();
        let mut reader = pair.master.try_clone_reader().unwrap();
        let output = Arc::new(Mutex::new(Vec::new()));
        let sink = Arc::clone(&output);
        std::thread::spawn(move || {
            let mut buffer = [0u8; 8192];
            while let Ok(n @ 1..) = reader.read(&mut buffer) {
                sink.lock().unwrap().extend_from_slice(&buffer[..n]);
            }
        });
        let keys = pair.master.take_writer().unwrap();
        Watched {
            child,
            master: pair.master,
            _slave: pair.slave,
            keys,
            output,
            before,
        }
    }

    fn bytes(&self) -> Vec<u8> {
        self.output.lock().unwrap().clone()
    }

    /// The screen as a terminal shows it now.
    fn screen(&self) -> String {
        let size = |n: u16| std::num::NonZero::new(n).unwrap();
        let mut parser = vt100::Parser::new(size(ROWS), size(COLS), 0);
        parser.process(&self.bytes());
        parser.screen().contents()
    }

    /// Waits until the screen satisfies `ready`; panics with the screen at the deadline.
    fn wait_for(&self, what: &str, ready: impl Fn(&str) -> bool) -> String {
        let started = Instant::now();
        loop {
            let screen = self.screen();
            if ready(&screen) {
                return screen;
            }
            assert!(
                started.elapsed() < DEADLINE,
                "never saw {what}; the screen:\n{screen}"
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn press(&mut self, bytes: &[u8]) {
        self.keys.write_all(bytes).unwrap();
        self.keys.flush().unwrap();
    }

    fn exit_code(&mut self) -> u32 {
        let started = Instant::now();
        loop {
            if let Some(status) = self.child.try_wait().unwrap() {
                return status.exit_code();
            }
            assert!(
                started.elapsed() < DEADLINE,
                "the view never exited; the screen:\n{}",
                self.screen()
            );
            std::thread::sleep(Duration::from_millis(50));
        }
    }

    fn termios(&self) -> String {
        format!(
            "{:?}",
            self.master.get_termios().expect("the pty's settings")
        )
    }

    /// After the exit: the view's last bytes left the alternate screen and showed the
    /// cursor, and the terminal's settings are those it started with.
    fn assert_terminal_restored(&self) {
        let started = Instant::now();
        let tail = loop {
            let bytes = self.bytes();
            let entered = find_last(&bytes, ENTER_ALTERNATE).expect("the view entered it");
            let tail = bytes[entered..].to_vec();
            if find_last(&tail, LEAVE_ALTERNATE).is_some()
                && find_last(&tail, SHOW_CURSOR).is_some()
            {
                break tail;
            }
            assert!(
                started.elapsed() < DEADLINE,
                "the alternate screen was not left or the cursor not shown: {:?}",
                String::from_utf8_lossy(&tail[tail.len().saturating_sub(400)..])
            );
            std::thread::sleep(Duration::from_millis(50));
        };
        assert!(!tail.is_empty());
        assert_eq!(
            self.termios(),
            self.before,
            "the terminal's settings changed"
        );
    }
}

fn find_last(haystack: &[u8], needle: &[u8]) -> Option<usize> {
    haystack.windows(needle.len()).rposition(|w| w == needle)
}

/// The trials done the header shows (`trials N / M`), once it shows them.
fn trials_done(screen: &str) -> Option<u64> {
    let at = screen.find("trials ")?;
    screen[at + 7..].split_whitespace().next()?.parse().ok()
}

/// The paper's run, far longer than the tests wait: it is still running when the
/// key comes.
fn long_run(out: &Path) -> Vec<String> {
    ["reproduce", "--watch", "--jobs", "1", "--out"]
        .iter()
        .map(|s| s.to_string())
        .chain([out.display().to_string()])
        .collect()
}

fn stop_with(key: &[u8]) {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("results");
    std::fs::create_dir(&out).unwrap();
    std::fs::write(out.join("kept.txt"), "from before").unwrap();
    let args = long_run(&out);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let mut view = Watched::spawn(&args);
    let first = view.wait_for("the view's title and panel", |s| {
        s.contains("sim-host --watch") && s.contains("lifetimes finished")
    });
    assert!(
        first.contains("learner") && first.contains("random"),
        "{first}"
    );
    view.wait_for("trials done counting up", |s| {
        trials_done(s).is_some_and(|n| n > 0)
    });
    assert_ne!(
        view.termios(),
        view.before,
        "raw mode was not on while the view showed"
    );
    view.press(key);
    assert_eq!(view.exit_code(), 130, "{}", view.screen());
    view.assert_terminal_restored();
    let after = view.wait_for("the interrupt's message", |s| s.contains("interrupted"));
    assert!(after.contains("keeps what it held"), "{after}");
    let left: Vec<_> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, ["kept.txt"], "the output folder changed");
    assert_eq!(
        std::fs::read_to_string(out.join("kept.txt")).unwrap(),
        "from before"
    );
}

#[test]
fn q_stops_a_watched_run_and_restores_the_terminal() {
    stop_with(b"q");
}

#[test]
fn ctrl_c_stops_a_watched_run_and_restores_the_terminal() {
    // Raw mode: Ctrl-C reaches the view as the byte 0x03, not as SIGINT.
    stop_with(&[0x03]);
}

#[test]
fn a_panic_under_the_view_leaves_the_terminal_as_it_was_found() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("results");
    let args = long_run(&out);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    // The view's observer panics on a worker thread when the first lifetime ends.
    let env = [("SIM_HOST_WATCH_PANIC_FOR_TESTS", "1")];
    let mut view = Watched::spawn_with(&args, None, &env);
    assert_eq!(view.exit_code(), 101, "{}", view.screen());
    view.assert_terminal_restored();
    let after = view.wait_for("the panic's message", |s| s.contains("panicked"));
    assert!(
        after.contains("SIM_HOST_WATCH_PANIC_FOR_TESTS is set"),
        "{after}"
    );
}

fn run_files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let e = e.unwrap();
            (
                e.file_name().to_string_lossy().into_owned(),
                std::fs::read(e.path()).unwrap(),
            )
        })
        .collect();
    files.sort();
    files
}

const SMALL: [&str; 7] = [
    "reproduce",
    "--lifetimes",
    "2",
    "--trials",
    "200",
    "--jobs",
    "2",
];

#[test]
fn a_watched_run_finishes_waits_for_q_and_writes_what_an_unwatched_run_writes() {
    let dir = tempfile::tempdir().unwrap();
    let (watched, plain) = (dir.path().join("watched"), dir.path().join("plain"));
    let mut args: Vec<&str> = SMALL.to_vec();
    let watched_str = watched.display().to_string();
    args.extend(["--watch", "--out", &watched_str]);
    let mut view = Watched::spawn(&args);
    let done = view.wait_for("the finished run", |s| {
        s.contains("finished, results written")
    });
    for name in ["learner", "random"] {
        let row = done
            .lines()
            .find(|l| l.contains(name) && l.contains(" / 2"))
            .unwrap_or_else(|| panic!("no row for {name}:\n{done}"));
        assert!(row.contains("2 / 2"), "{done}");
        assert!(row.contains("0."), "no mean reward: {done}");
    }
    assert!(done.contains("trials 800 / 800"), "{done}");
    assert!(
        done.contains(", trial ") && done.contains(": r = "),
        "{done}"
    );
    assert!(!done.contains("no trial recorded yet"), "{done}");
    view.press(b"q");
    assert_eq!(view.exit_code(), 0, "{}", view.screen());
    view.assert_terminal_restored();
    let summary = view.wait_for("the summary", |s| s.contains("written to"));
    assert!(summary.contains("SSRL e-puck arena"), "{summary}");

    let output = Command::new(env!("CARGO_BIN_EXE_sim-host"))
        .args(SMALL)
        .arg("--out")
        .arg(&plain)
        .output()
        .unwrap();
    assert!(output.status.success(), "{output:?}");
    let (a, b) = (run_files(&watched), run_files(&plain));
    assert!(a.iter().any(|(name, _)| name == "trials.csv"), "{a:?}");
    assert_eq!(
        a.iter().map(|f| &f.0).collect::<Vec<_>>(),
        b.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    for ((name, watched), (_, plain)) in a.iter().zip(&b) {
        assert!(watched == plain, "{name} differs with --watch");
    }
}

#[test]
fn watch_without_a_terminal_falls_back_to_the_plain_progress() {
    let dir = tempfile::tempdir().unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_sim-host"))
        .args(SMALL)
        .args(["--watch", "--out"])
        .arg(dir.path())
        .env("SIM_HOST_LOG_EVERY_SECS", "0")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(
        stderr.contains("--watch: stdout is not a terminal"),
        "{stderr}"
    );
    assert!(stderr.contains(" / 800 trials"), "{stderr}");
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(!stdout.contains("\x1b[?1049h"), "{stdout}");
    assert!(stdout.contains("written to"), "{stdout}");
}

#[test]
fn watch_and_quiet_together_are_refused() {
    let output = Command::new(env!("CARGO_BIN_EXE_sim-host"))
        .args(["reproduce", "--watch", "--quiet"])
        .output()
        .unwrap();
    assert_eq!(output.status.code(), Some(2));
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(stderr.contains("cannot be used with"), "{stderr}");
}

/// Two cells of two tiny lifetimes each.
const SWEEP: &str = r#"
seeds = [3, 4]
[set]
lifetimes = 2
trials = 60
"#;

#[test]
fn a_watched_sweep_shows_each_cell_and_writes_what_an_unwatched_sweep_writes() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("tiny.toml"), SWEEP).unwrap();
    fn sweep(out: &str) -> [&str; 7] {
        [
            "sweep",
            "--config",
            "tiny.toml",
            "--jobs",
            "1",
            "--out",
            out,
        ]
    }
    let mut watched = sweep("watched").to_vec();
    watched.push("--watch");
    let mut view = Watched::spawn_in(&watched, Some(dir.path()));
    let done = view.wait_for("the finished sweep", |s| {
        s.contains("finished, results written")
    });
    assert!(
        done.contains("(2 of 2)"),
        "the last cell is not shown: {done}"
    );
    assert!(done.contains("2 / 2"), "{done}");
    assert!(!done.contains("no trial recorded yet"), "{done}");
    view.press(b"q");
    assert_eq!(view.exit_code(), 0, "{}", view.screen());
    view.assert_terminal_restored();
    let after = view.wait_for("the sweep's lines and merge", |s| {
        s.contains("in the aggregate")
    });
    assert!(after.contains("(1 of 2): done in"), "{after}");

    let plain = Command::new(env!("CARGO_BIN_EXE_sim-host"))
        .args(sweep("plain"))
        .current_dir(dir.path())
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .unwrap();
    assert!(plain.status.success(), "{plain:?}");
    let cells = |out: &str| -> Vec<(String, Vec<u8>)> {
        let mut files = Vec::new();
        for cell in std::fs::read_dir(dir.path().join(out).join("cells")).unwrap() {
            let cell = cell.unwrap().path();
            for name in ["summary.json", "experiment.toml"] {
                let name_in = format!("{}/{name}", cell.file_name().unwrap().to_string_lossy());
                files.push((name_in, std::fs::read(cell.join(name)).unwrap()));
            }
        }
        files.sort();
        files
    };
    let (a, b) = (cells("watched"), cells("plain"));
    assert_eq!(
        a.len(),
        4,
        "{:?}",
        a.iter().map(|f| &f.0).collect::<Vec<_>>()
    );
    assert!(a == b, "a cell's files differ with --watch");
}

#[test]
fn a_watched_fil_run_shows_the_firmwares_lifetime_and_writes_reproduces_files() {
    let test = "a_watched_fil_run_shows_the_firmwares_lifetime_and_writes_reproduces_files";
    if !ssrl_tests::qemu::ready(test, true) {
        return;
    }
    let elf = ssrl_remote::fil::build_firmware(Path::new(ssrl_remote::fil::FIRMWARE_TARGET_DIR))
        .unwrap_or_else(|e| panic!("{e}"));
    let dir = tempfile::tempdir().unwrap();
    let (watched, host) = (dir.path().join("fil"), dir.path().join("host"));
    let run: [&str; 7] = [
        "--lifetimes",
        "1",
        "--trials",
        "4",
        "--conditions",
        "learner",
        "--out",
    ];
    let (watched_str, elf_str) = (watched.display().to_string(), elf.display().to_string());
    let mut args = vec!["fil", "--watch", "--elf", &elf_str];
    args.extend(run);
    args.push(&watched_str);
    let mut view = Watched::spawn(&args);
    let done = view.wait_for("the finished FIL run", |s| {
        s.contains("finished, results written")
    });
    assert!(done.contains("fil into"), "{done}");
    assert!(
        done.contains("1 / 1") && done.contains("trials 4 / 4"),
        "{done}"
    );
    assert!(done.contains("learner lifetime 0, trial"), "{done}");
    view.press(b"q");
    assert_eq!(view.exit_code(), 0, "{}", view.screen());
    view.assert_terminal_restored();

    let output = Command::new(env!("CARGO_BIN_EXE_sim-host"))
        .arg("reproduce")
        .args(run)
        .arg(&host)
        .output()
        .unwrap();
    assert!(output.status.success(), "{output:?}");
    for file in ["trials.csv", "summary.json", "experiment.toml"] {
        let read = |d: &Path| std::fs::read(d.join(file)).unwrap();
        assert!(
            read(&watched) == read(&host),
            "{file}: the watched FIL run's differs"
        );
    }
}
