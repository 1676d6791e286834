//! The firmware in QEMU: builds `firmware-example/` for thumbv7em-none-eabihf (with
//! its own toolchain file and `.cargo/config.toml`), runs its self-test under
//! `qemu-system-arm`, checks the exit status, holds the printed budgets and the ELF's
//! sizes to upper bounds, and compares the firmware's μ/σ digest with the host's run
//! of the same function. It also builds the hardware variant (`rtt`), the build that
//! enables `ssrl-nostd`'s `defmt` feature.
//!
//! Without `qemu-system-arm` the firmware tests skip with a message, unless
//! `SSRL_REQUIRE_QEMU=1` (set by CI), when its absence fails them.
//!
//! `SSRL_WRITE_BUDGETS=1` also writes the measured figures to
//! `firmware-example/BUDGETS.md` (the committed budget report). The report's section
//! on the e-puck2 board binary (`firmware-epuck2`, which QEMU cannot run) is checked
//! against a fresh build of both binaries on every run, so it cannot go stale silently.

use std::collections::BTreeMap;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

use object::{Object, ObjectSection, ObjectSymbol};
use ssrl_nostd::Config;
use ssrl_nostd::paper::{PaperLearner, PaperTask};
use ssrl_nostd::rand_core::SeedableRng;
use ssrl_nostd::self_test::{self, SELF_TEST_SEED, SELF_TEST_TRIALS, ScriptedWorld};
use ssrl_nostd::{DefaultRng, StepObserver, StepRecord, TrialLimits, TrialRng, run_trial_observed};
use ssrl_tests::qemu::{clean_command, firmware_dir, ready};

/// QEMU runs the self-test in about 2 s here; anything near this is a hang.
const QEMU_TIMEOUT: Duration = Duration::from_secs(120);

/// Upper bounds: the figures measured with the pinned toolchain (BUDGETS.md, the
/// committed report, has them) plus a little headroom, so that a regression fails.
/// The targets are in [`target`]; these bounds hold what the code does today.
mod bound {
    /// Flash: .vector_table + .text + .rodata + .data. (31 KiB + 128: the word-wise
    /// `vision::encode` is 184 B more code for 230 fewer instructions a line.)
    pub const FLASH_BYTES: u64 = 31 * 1024 + 128;
    /// Flash of the hardware (`rtt`) build.
    pub const RTT_FLASH_BYTES: u64 = 30 * 1024;
    /// Static RAM: .data + .bss + .uninit.
    pub const STATIC_RAM_BYTES: u64 = 4 * 1024 + 512;
    /// The learner's own RAM (the project's budget for 19 × 2 × 800: 4 KiB).
    pub const LEARNER_BYTES: u64 = 4096;
    /// Stack below the self-test's frame through building the learner in place and
    /// 200 trials of the control loop (run_trial, step, end_trial, the scripted world).
    pub const STACK_LOOP_BYTES: u64 = 1024;
    /// Stack of the whole firmware since reset, start-up, main and harness included.
    pub const STACK_TOTAL_BYTES: u64 = 2 * 1024;
    /// Instructions of the longest control step and of the mean one. Both depend on
    /// the self-test's lifetime (how many inputs are active a step), which changed with
    /// the per-trial random streams: 416 at 2.37 active inputs a step before, 517 at
    /// the new lifetime's mean, 494 with the inputs' bit set (BUDGETS.md); the step's
    /// own cost is guarded apart from the lifetime by [`STEP_INSTRUCTIONS_AT_3_ACTIVE`].
    pub const STEP_INSTRUCTIONS_MAX: u64 = 1700;
    pub const STEP_INSTRUCTIONS_MEAN: u64 = 520;
    /// The mean step on the self-test's lifetime of before the per-trial streams (one
    /// stream for the whole lifetime: the load the step's budget was set on, 416 then,
    /// 386 with the inputs' bit set).
    pub const ONE_STREAM_STEP_INSTRUCTIONS_MEAN: u64 = 410;
    /// Instructions of one step with 3 active inputs, the same inputs every time (the
    /// profile's k = 3): the binary path's cost whatever the lifetime (509 before
    /// real-valued inputs and the per-trial streams, 500 before the inputs' bit set,
    /// 485 with it).
    pub const STEP_INSTRUCTIONS_AT_3_ACTIVE: u64 = 505;
    /// Instructions of the longest end-of-trial update in the self-test, whose 200
    /// trials fill a quarter of the window (the mean is O(1): the fill does not
    /// matter), and whose idle inputs' traces are replayed: it depends on the lifetime
    /// too (1904 before the per-trial streams, 2327 after).
    pub const UPDATE_INSTRUCTIONS_MAX: u64 = 2400;
    /// Instructions of an end-of-trial update with the full 800-slot window and every
    /// synapse's traces in use.
    pub const UPDATE_FULL_WINDOW_INSTRUCTIONS: u64 = 1850;
    /// Instructions to encode one camera line into the inputs' bits, and to check
    /// them for a light reached (177 and 23 when the inputs were 19 bools).
    pub const ENCODE_INSTRUCTIONS: u64 = 180;
    pub const REACHED_LIGHT_INSTRUCTIONS: u64 = 18;
}

/// The issue's targets.
mod target {
    /// Restoring the largest snapshot (issue 18).
    pub const RESTORE_INSTRUCTIONS: u64 = 50_000;
    /// The binary step on the load its budget was set on may not rise by more than 2 %
    /// over its 416 (issue 18).
    pub const ONE_STREAM_STEP_INSTRUCTIONS_MEAN: u64 = 424;
    pub const STEP_INSTRUCTIONS_MEAN: u64 = 400;
    pub const STEP_INSTRUCTIONS_MAX: u64 = 1300;
    pub const UPDATE_INSTRUCTIONS: u64 = 1800;
    pub const FLASH_BYTES: u64 = 32 * 1024;
    pub const STATIC_RAM_BYTES: u64 = 8 * 1024;
    pub const STACK_BYTES: u64 = 2 * 1024;
}

/// One firmware build at a time from this process (the variants share cargo's cache).
static BUILD_LOCK: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// `cargo build --release` in firmware-example/, free of everything the outer cargo
/// set, so that the firmware's `.cargo/config.toml` applies (the toolchain is the
/// workspace's pinned one, from the root `rust-toolchain.toml`). Each variant builds
/// into a target directory of its own, so no other build (from this process or
/// another) can swap the ELF under the test. Returns that ELF: the `persist` binary
/// for a variant with the `persist` feature, else the `self-test` binary (one binary
/// per concept: firmware-example/src/lib.rs).
fn build_firmware(variant: &str, extra_args: &[&str]) -> PathBuf {
    build_firmware_with(variant, extra_args, &[])
}

/// [`build_firmware`] with extra environment variables for its build script.
fn build_firmware_with(variant: &str, extra_args: &[&str], envs: &[(&str, &Path)]) -> PathBuf {
    let bin = if extra_args
        .iter()
        .any(|a| a.split(',').any(|f| f == "persist"))
    {
        "persist"
    } else {
        "self-test"
    };
    let _one_at_a_time = BUILD_LOCK
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    let dir = firmware_dir();
    let target_dir = format!("target/variants/{variant}");
    let mut cargo = clean_command("cargo");
    cargo
        .current_dir(&dir)
        .args([
            "build",
            "--release",
            "--target-dir",
            &target_dir,
            "--bin",
            bin,
        ])
        .args(extra_args)
        .envs(envs.iter().copied());
    let status = cargo.status().expect("run cargo for the firmware");
    assert!(
        status.success(),
        "firmware build failed: cargo build --release --bin {bin} {extra_args:?} in firmware-example/"
    );
    dir.join(target_dir)
        .join("thumbv7em-none-eabihf/release")
        .join(bin)
}

fn board_firmware_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("..")
        .join("firmware-epuck2")
}

/// `cargo build --release` of the e-puck2 board binary in firmware-epuck2/, with the
/// checkout's folder remapped to `/ssrl` in the paths the binary records: mode 4's
/// snapshot store (`ssrl-store`, a path dependency, so cargo gives rustc its absolute
/// path) drives async fns whose never-reached "resumed after completion" panics keep
/// their source locations in `.rodata`, so without the remap the figures would change
/// with the length of the checkout's path. The remap is added to the firmware's own
/// rustflags (cargo joins `--config` arrays with its config files'). Returns the ELF.
fn build_board_firmware() -> PathBuf {
    let _one_at_a_time = BUILD_LOCK
        .lock()
        .unwrap_or_else(|poisoned| poisoned.into_inner());
    let dir = board_firmware_dir();
    let checkout = std::fs::canonicalize(Path::new(env!("CARGO_MANIFEST_DIR")).join(".."))
        .expect("the checkout's folder");
    let remap = format!(
        "target.thumbv7em-none-eabihf.rustflags=[\"--remap-path-prefix={}={BOARD_REMAPPED_CHECKOUT}\"]",
        checkout.display()
    );
    let status = clean_command("cargo")
        .current_dir(&dir)
        .args(["build", "--release", "--config", &remap])
        .status()
        .expect("run cargo for the board firmware");
    assert!(
        status.success(),
        "board firmware build failed: cargo build --release --config {remap} in firmware-epuck2/"
    );
    dir.join("target/thumbv7em-none-eabihf/release/firmware-epuck2")
}

/// The board binary's figures are bytes of the ELF, deterministic for one toolchain and
/// one machine layout: `.rodata` holds the panic locations of the dependencies, whose
/// paths start with cargo's registry folder (`$CARGO_HOME/registry/src/index…/`). This
/// is that folder as the ELF spells it (none if no such path is in the ELF), so the
/// report can say where it was measured and the check can tell a different layout from
/// stale numbers.
fn registry_prefix(elf: &[u8]) -> String {
    let marker: &[u8] = b"/registry/src/";
    let Some(at) = elf.windows(marker.len()).position(|w| w == marker) else {
        return "none".into();
    };
    // Back to the start of the string (a byte outside printable ASCII), forward to the
    // end of the index folder's name.
    let start = elf[..at]
        .iter()
        .rposition(|&b| !(0x21..0x7f).contains(&b))
        .map_or(0, |i| i + 1);
    let rest = &elf[at + marker.len()..];
    let end = rest.iter().position(|&b| b == b'/').unwrap_or(rest.len());
    String::from_utf8_lossy(&elf[start..at + marker.len() + end]).into_owned()
}

/// The section of BUDGETS.md on the e-puck2 board binary: its flash and static RAM next
/// to the QEMU self-test build's, from the two ELFs.
fn board_report(qemu_elf: &[u8], board_elf: &[u8]) -> String {
    let qemu = section_sizes(qemu_elf);
    let board = section_sizes(board_elf);
    let size = |s: &BTreeMap<String, u64>, name: &str| s.get(name).copied().unwrap_or(0);
    let flash =
        |s| size(s, ".vector_table") + size(s, ".text") + size(s, ".rodata") + size(s, ".data");
    let ram = |s| size(s, ".data") + size(s, ".bss") + size(s, ".uninit");
    let mut r = String::new();
    r += "\n## The e-puck2 board binary (`firmware-epuck2`)\n\n";
    r += &format!(
        "Built with `cargo build --release` in `firmware-epuck2/` with the checkout's folder remapped to `{BOARD_REMAPPED_CHECKOUT}` (`--remap-path-prefix`: mode 4's snapshot store keeps the source locations of its async fns' unreachable panics; a build without the remap is larger by their paths' length beyond it) (stm32f4xx-hal, fat LTO, opt-level 3, every function 8-byte aligned, `.rodata` laid out by alignment, so neither size depends on the checkout's folder; "
    );
    r += "QEMU cannot run it: see firmware-epuck2/README.md). `cargo test -p ssrl-tests --test firmware_qemu` ";
    r +=
        "checks the board's column against a fresh build. `.rodata` holds the dependencies' panic ";
    r += "locations, so the bytes depend on their paths: the registry's for both binaries (measured with ";
    r += &format!(
        "`{}`), and for the QEMU build also the checkout's folder (its path dependencies'); the \
         test fails if the board binary's flash names that folder.\n\n",
        registry_prefix(board_elf)
    );
    r += "| figure | QEMU self-test build (`firmware-example`) | board binary (`firmware-epuck2`) | board bound in CI (`.ci/run`) |\n";
    r += "|---|---:|---:|---:|\n";
    for name in [".vector_table", ".text", ".rodata", ".data", ".bss"] {
        r += &format!(
            "| `{name}` | {} B | {} B | |\n",
            size(&qemu, name),
            size(&board, name)
        );
    }
    r += &format!(
        "| flash (vectors + text + rodata + data) | {} B | {} B | {} B |\n",
        flash(&qemu),
        flash(&board),
        BOARD_FLASH_BOUND_BYTES
    );
    r += &format!(
        "| static RAM (data + bss + uninit) | {} B | {} B | {} B |\n",
        ram(&qemu),
        ram(&board),
        BOARD_STATIC_RAM_BOUND_BYTES
    );
    r
}

/// The board binary's size bounds, the ones `.ci/run` gives `size.py` (160 KiB, 12 KiB).
const BOARD_FLASH_BOUND_BYTES: u64 = 160 * 1024;
const BOARD_STATIC_RAM_BOUND_BYTES: u64 = 12 * 1024;

/// The QEMU command line of the firmware's cargo runner (one source of truth).
fn runner() -> Vec<String> {
    let config = std::fs::read_to_string(firmware_dir().join(".cargo/config.toml"))
        .expect("read firmware-example/.cargo/config.toml");
    let line = config
        .lines()
        .find_map(|l| l.trim().strip_prefix("runner = \""))
        .expect("a `runner = \"...\"` line in firmware-example/.cargo/config.toml");
    line.trim_end_matches('"')
        .split_whitespace()
        .map(String::from)
        .collect()
}

/// Runs the ELF under QEMU, killing it after [`QEMU_TIMEOUT`]. Returns (exit code, stdout).
fn run_qemu(elf: &Path) -> (Option<i32>, String) {
    let runner = runner();
    let mut child = Command::new(&runner[0])
        .args(&runner[1..])
        .arg(elf)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .expect("start qemu-system-arm");
    let mut stdout = child.stdout.take().expect("piped stdout");
    let reader = std::thread::spawn(move || {
        let mut out = String::new();
        stdout.read_to_string(&mut out).map(|_| out)
    });
    let start = Instant::now();
    let status = loop {
        if let Some(status) = child.try_wait().expect("wait for qemu") {
            break status;
        }
        if start.elapsed() > QEMU_TIMEOUT {
            let _ = child.kill();
            let _ = child.wait();
            panic!("qemu did not exit within {QEMU_TIMEOUT:?}");
        }
        std::thread::sleep(Duration::from_millis(50));
    };
    let out = reader
        .join()
        .expect("reader thread")
        .expect("read qemu stdout");
    (status.code(), out)
}

/// Every `key=value` of the lines starting with `prefix`.
fn values(out: &str, prefix: &str) -> BTreeMap<String, String> {
    out.lines()
        .filter(|l| l.starts_with(prefix))
        .flat_map(|l| l.split_whitespace())
        .filter_map(|t| t.split_once('='))
        .map(|(k, v)| (k.to_string(), v.to_string()))
        .collect()
}

fn num(map: &BTreeMap<String, String>, key: &str) -> u64 {
    map.get(key)
        .unwrap_or_else(|| panic!("the firmware printed no `{key}`"))
        .parse()
        .unwrap_or_else(|e| panic!("`{key}` is not a number: {e}"))
}

/// The crates whose code is the learner's (everything else is harness and runtime).
const LEARNER_CRATES: [&str; 3] = ["ssrl_nostd", "libm", "rand_xoshiro"];

/// Section sizes by name.
fn section_sizes(elf: &[u8]) -> BTreeMap<String, u64> {
    let file = object::File::parse(elf).expect("the firmware is an ELF");
    file.sections()
        .filter_map(|s| Some((s.name().ok()?.to_string(), s.size())))
        .collect()
}

/// Bytes of the flash symbols (functions and data) whose mangled names mention any of
/// `crates`: the learner's own share of the flash, harness excluded. Anonymous
/// constants (the ziggurat tables among them) are not counted.
fn flash_bytes_of(elf: &[u8], crates: &[&str]) -> u64 {
    let file = object::File::parse(elf).expect("the firmware is an ELF");
    file.symbols()
        .filter(|sym| (0x0800_0000..0x0810_0000).contains(&sym.address()))
        .filter(|sym| {
            sym.name()
                .is_ok_and(|name| crates.iter().any(|c| name.contains(c)))
        })
        .map(|sym| sym.size())
        .sum()
}

/// The host half of host = target: the same function, seed, world and trial count.
fn host_run() -> (self_test::Figures, ssrl_nostd::Config) {
    let mut learner = self_test::init(SELF_TEST_SEED).expect("paper config is valid");
    let figures = self_test::run(
        &mut learner,
        SELF_TEST_SEED,
        &mut ScriptedWorld::new(),
        SELF_TEST_TRIALS,
        &mut (),
    )
    .expect("the scripted world never fails");
    (figures, *learner.config())
}

#[test]
fn host_self_test_passes_its_own_checks() {
    let (figures, config) = host_run();
    assert_eq!(figures.trials, SELF_TEST_TRIALS);
    figures
        .check(&config)
        .expect("the host self-test checks hold");
}

#[test]
fn firmware_runs_in_qemu_within_budgets_and_matches_the_host() {
    if !ready(
        "firmware_runs_in_qemu_within_budgets_and_matches_the_host",
        true,
    ) {
        return;
    }
    let elf = build_firmware("qemu", &[]);
    let (code, out) = run_qemu(&elf);
    println!("{out}");
    assert_eq!(
        code,
        Some(0),
        "the firmware's self-test failed (exit {code:?}):\n{out}"
    );
    // The measurement build (Cargo.toml's `real-inputs`): the real-valued step, the
    // nalgebra comparison, and the lifetime of before the per-trial streams, run again by
    // the firmware and the host with the same learner bits as then.
    let real_elf = build_firmware("real-inputs", &["--features", "real-inputs"]);
    let (real_code, real_out) = run_qemu(&real_elf);
    assert_eq!(
        real_code,
        Some(0),
        "the measurement build failed:\n{real_out}"
    );
    assert_eq!(
        num(&values(&real_out, "one_stream "), "digest"),
        ONE_STREAM_DIGEST,
        "the firmware's one-stream lifetime is not the self-test of before"
    );
    assert_eq!(self_test_mean_active(Streams::One).1, ONE_STREAM_DIGEST);
    assert!(
        out.lines().any(|l| l.starts_with("result=pass")),
        "no `result=pass` line:\n{out}"
    );

    // Host = target: same learner, seed, scripted inputs, trials.
    let (host, _) = host_run();
    let seed = values(&out, "seed=");
    assert_eq!(num(&seed, "seed"), SELF_TEST_SEED);
    assert_eq!(num(&seed, "trials"), u64::from(SELF_TEST_TRIALS));
    let run = values(&out, "scripted ");
    assert_eq!(
        num(&run, "steps"),
        u64::from(host.steps),
        "control steps differ"
    );
    assert_eq!(
        [
            num(&run, "reached_red"),
            num(&run, "reached_green"),
            num(&run, "reached_blue"),
            num(&run, "timeouts")
        ],
        [
            host.reached[0],
            host.reached[1],
            host.reached[2],
            host.timeouts
        ]
        .map(u64::from),
        "trial outcomes differ"
    );
    assert_eq!(
        num(&run, "reward_sum_bits"),
        u64::from(host.reward_sum.to_bits()),
        "reward sums differ"
    );
    let digest = num(&values(&out, "digest="), "digest");
    assert_eq!(
        digest, host.digest,
        "μ/σ digest: target {digest:#018x}, host {:#018x}",
        host.digest
    );

    // Budgets: deterministic figures, held to upper bounds.
    let b = values(&out, "budget ");
    let sections = section_sizes(&std::fs::read(&elf).expect("read the ELF"));
    let size = |name: &str| sections.get(name).copied().unwrap_or(0);
    let flash = size(".vector_table") + size(".text") + size(".rodata") + size(".data");
    let static_ram = size(".data") + size(".bss") + size(".uninit");
    let figures = [
        ("flash_bytes", flash, bound::FLASH_BYTES),
        ("static_ram_bytes", static_ram, bound::STATIC_RAM_BYTES),
        (
            "learner_bytes",
            num(&b, "learner_bytes"),
            bound::LEARNER_BYTES,
        ),
        (
            "stack_loop_bytes",
            num(&b, "stack_loop_bytes"),
            bound::STACK_LOOP_BYTES,
        ),
        (
            "stack_total_bytes",
            num(&b, "stack_total_bytes"),
            bound::STACK_TOTAL_BYTES,
        ),
        (
            "step_instructions_max",
            num(&b, "step_instructions_max"),
            bound::STEP_INSTRUCTIONS_MAX,
        ),
        (
            "step_instructions_mean",
            num(&b, "step_instructions_mean"),
            bound::STEP_INSTRUCTIONS_MEAN,
        ),
        (
            "one_stream_step_instructions_mean",
            num(&values(&real_out, "one_stream "), "step_instructions_mean"),
            bound::ONE_STREAM_STEP_INSTRUCTIONS_MEAN,
        ),
        (
            "step_instructions_at_3_active",
            profile_active(&out, 3, "step"),
            bound::STEP_INSTRUCTIONS_AT_3_ACTIVE,
        ),
        (
            "update_instructions_max",
            num(&b, "update_instructions_max"),
            bound::UPDATE_INSTRUCTIONS_MAX,
        ),
        (
            "update_full_window",
            num(&values(&out, "profile_update "), "update_full_window"),
            bound::UPDATE_FULL_WINDOW_INSTRUCTIONS,
        ),
        (
            "encode",
            num(&values(&out, "profile "), "encode"),
            bound::ENCODE_INSTRUCTIONS,
        ),
        (
            "reached_light",
            num(&values(&out, "profile "), "reached_light"),
            bound::REACHED_LIGHT_INSTRUCTIONS,
        ),
    ];
    assert_eq!(
        num(&b, "step_count"),
        u64::from(host.steps),
        "one timed step per control step"
    );
    assert_eq!(
        num(&b, "update_count"),
        u64::from(host.trials),
        "one timed update per trial"
    );
    if std::env::var("SSRL_WRITE_BUDGETS").is_ok_and(|v| v == "1") {
        let elf_bytes = std::fs::read(&elf).expect("read the ELF");
        // The measurement build's flash beyond the budgeted build's.
        let extra_flash = flash_and_ram(&real_elf).0.saturating_sub(flash);
        write_report(
            &out,
            (&real_out, extra_flash),
            &elf_bytes,
            flash,
            static_ram,
            host.digest == digest,
        );
    }
    for (name, measured, bound) in figures {
        assert!(
            measured <= bound,
            "{name} = {measured} exceeds its bound {bound}"
        );
    }
}

#[test]
fn a_panic_in_the_firmware_exits_1() {
    if !ready("a_panic_in_the_firmware_exits_1", true) {
        return;
    }
    let elf = build_firmware("force-panic", &["--features", "force-panic"]);
    let (code, out) = run_qemu(&elf);
    assert_eq!(code, Some(1), "a panic must fail the run:\n{out}");
    assert!(
        out.lines()
            .any(|l| l.starts_with("panicked at src/bin/self-test/main.rs")),
        "the panic's location is printed:\n{out}"
    );
}

#[test]
fn hardware_build_with_defmt_compiles() {
    if !ready("hardware_build_with_defmt_compiles", false) {
        return;
    }
    let elf = build_firmware("rtt", &["--no-default-features", "--features", "rtt"]);
    let sections = section_sizes(&std::fs::read(&elf).expect("read the ELF"));
    let size = |name: &str| sections.get(name).copied().unwrap_or(0);
    let flash = size(".vector_table") + size(".text") + size(".rodata") + size(".data");
    assert!(
        flash <= bound::RTT_FLASH_BYTES,
        "rtt flash {flash} exceeds its bound {}",
        bound::RTT_FLASH_BYTES
    );
    assert!(
        sections.contains_key(".defmt"),
        "the rtt build has no .defmt section: {sections:?}"
    );
}

#[test]
fn board_binary_figures_in_budgets_md_are_current() {
    if !ready("board_binary_figures_in_budgets_md_are_current", false) {
        return;
    }
    if std::env::var("SSRL_WRITE_BUDGETS").is_ok_and(|v| v == "1") {
        // The QEMU test is rewriting BUDGETS.md with this very section.
        return;
    }
    let qemu = std::fs::read(build_firmware("qemu", &[])).expect("read the QEMU ELF");
    let board_elf = build_board_firmware();
    let board = std::fs::read(&board_elf).expect("read the board ELF");
    let (board_flash, board_ram) = flash_and_ram(&board_elf);
    assert!(
        board_flash <= BOARD_FLASH_BOUND_BYTES && board_ram <= BOARD_STATIC_RAM_BOUND_BYTES,
        "board binary over its bounds: flash {board_flash}, static RAM {board_ram}"
    );
    let checkout = std::fs::canonicalize(Path::new(env!("CARGO_MANIFEST_DIR")).join(".."))
        .expect("the checkout's folder");
    // The build remaps the checkout's folder (`build_board_firmware`): a path that
    // escaped the remap would make the figures depend on the folder again.
    let named = flash_strings_naming(&board, checkout.to_string_lossy().as_bytes());
    assert!(
        named.is_empty(),
        "the board binary's flash names the checkout's folder, so its bytes differ from one \
         checkout to the next: a panic location in a path dependency (ssrl-nostd, ssrl-link, \
         epuck2) the optimiser could not remove. Make that code panic-free. Found: {named:?}"
    );
    let fresh = board_report(&qemu, &board);
    let committed = std::fs::read_to_string(firmware_dir().join("BUDGETS.md"))
        .expect("read firmware-example/BUDGETS.md");
    let prefix = registry_prefix(&board);
    if !committed.contains(&format!("(measured with `{prefix}`)")) {
        // Another cargo home: other path lengths in .rodata, other bytes. Not stale.
        let _ = writeln!(
            std::io::stderr(),
            "board_binary_figures_in_budgets_md_are_current: skipped: BUDGETS.md was \
             measured with another cargo registry path than `{prefix}`"
        );
        return;
    }
    // The board's column only: the QEMU build's `.rodata` also holds the panic
    // locations of the path dependencies (ssrl-nostd, …), whose absolute paths name
    // the checkout's folder, so its bytes differ between checkouts; the board
    // binary's hold no such path (asserted above). Its functions' order still varies
    // with the folder (cargo's crate hashes include path dependencies' absolute paths);
    // firmware-epuck2/.cargo/config.toml aligns every function alike so that the
    // padding between them, and so `.text`'s size, does not.
    let committed_section = committed
        .split("\n## ")
        .find(|s| s.starts_with("The e-puck2 board binary"))
        .expect("BUDGETS.md has a section on the e-puck2 board binary");
    assert_eq!(
        board_column(committed_section),
        board_column(&fresh),
        "firmware-example/BUDGETS.md's board figures are stale; regenerate the file with \
         `SSRL_WRITE_BUDGETS=1 SSRL_REQUIRE_QEMU=1 cargo test -p ssrl-tests --test \
         firmware_qemu`. Fresh:\n{fresh}"
    );
}

/// What the board build records instead of the checkout's folder.
const BOARD_REMAPPED_CHECKOUT: &str = "/ssrl";

/// The printable strings of the ELF's flash sections (vectors, code, constants,
/// initialised data) that contain `needle`.
fn flash_strings_naming(elf: &[u8], needle: &[u8]) -> Vec<String> {
    let file = object::File::parse(elf).expect("the firmware is an ELF");
    let flash = [".vector_table", ".text", ".rodata", ".data"];
    let mut found = Vec::new();
    for section in file
        .sections()
        .filter(|s| s.name().is_ok_and(|n| flash.contains(&n)))
    {
        let data = section.data().expect("the section's bytes");
        for string in data.split(|b| !(0x20..0x7f).contains(b)) {
            if string.windows(needle.len()).any(|w| w == needle) {
                found.push(String::from_utf8_lossy(string).into_owned());
            }
        }
    }
    found
}

/// The (figure, board binary) cells of the board section's table rows.
fn board_column(section: &str) -> Vec<(String, String)> {
    section
        .lines()
        .filter(|l| l.starts_with("| ") && !l.starts_with("| figure"))
        .map(|l| {
            let cells: Vec<&str> = l.split('|').map(str::trim).collect();
            (
                cells.get(1).unwrap_or(&"").to_string(),
                cells.get(3).unwrap_or(&"").to_string(),
            )
        })
        .collect()
}

/// Every `key=value` of every line starting with `prefix`, line by line.
fn lines_of(out: &str, prefix: &str) -> Vec<BTreeMap<String, String>> {
    out.lines()
        .filter(|l| l.starts_with(prefix))
        .map(|l| {
            l.split_whitespace()
                .filter_map(|t| t.split_once('='))
                .map(|(k, v)| (k.to_string(), v.to_string()))
                .collect()
        })
        .collect()
}

#[test]
fn learned_state_survives_a_reset_through_the_store() {
    if !ready("learned_state_survives_a_reset_through_the_store", true) {
        return;
    }
    let elf = build_firmware("persist", &["--features", "persist"]);
    let (code, out) = run_qemu(&elf);
    assert_eq!(
        code,
        Some(0),
        "the persistence run failed (exit {code:?}):\n{out}"
    );
    assert!(
        out.lines().any(|l| l == "boot=fresh seed=1436622886"),
        "{out}"
    );
    let boots = lines_of(&out, "boot=flash");
    assert_eq!(
        boots.len(),
        1,
        "one simulated reset, restored from the store:\n{out}"
    );
    assert_eq!(num(&boots[0], "trials"), 100);
    let saves = lines_of(&out, "save ");
    assert_eq!(saves.len(), 20, "a save every 10 of 200 trials");
    assert!(saves.iter().all(|s| s["ok"] == "true"));
    // Saved, lost, restored, continued: the uninterrupted run's μ/σ, bit for bit.
    let (host, _) = host_run();
    let done = values(&out, "persist_done");
    assert_eq!(num(&done, "trials"), 200);
    assert_eq!(
        num(&done, "digest"),
        host.digest,
        "the resumed lifetime differs"
    );
}

#[test]
fn a_policy_trained_on_the_host_continues_in_the_firmware_exactly() {
    if !ready(
        "a_policy_trained_on_the_host_continues_in_the_firmware_exactly",
        true,
    ) {
        return;
    }
    // The host trains 150 trials and exports the lifetime ...
    const TRAINED: u32 = 150;
    let learner = self_test::init(SELF_TEST_SEED).expect("paper config is valid");
    let mut lifetime = ssrl_nostd::snapshot::Lifetime::<19, 2, 800>::new(learner, SELF_TEST_SEED);
    let mut world = ScriptedWorld::new();
    self_test::run(
        &mut lifetime.learner,
        SELF_TEST_SEED,
        &mut world,
        TRAINED,
        &mut (),
    )
    .expect("the scripted world never fails");
    let mut bytes = vec![0u8; ssrl_nostd::snapshot::max_len::<19, 2, 800>()];
    let n = lifetime.save(&mut bytes).expect("a snapshot fits max_len");
    let dir = tempfile_dir("baked-snapshot");
    let file = dir.join("policy.ssrl");
    std::fs::write(&file, &bytes[..n]).expect("write the snapshot");
    // ... and continues it itself for the firmware's 200 trials.
    self_test::run(
        &mut lifetime.learner,
        SELF_TEST_SEED,
        &mut world,
        200,
        &mut (),
    )
    .expect("the scripted world never fails");
    let expected = self_test::digest(&lifetime.learner);

    // The firmware, built with the snapshot as its initial state, does the same.
    let elf = build_firmware_with(
        "persist-baked",
        &["--features", "persist"],
        &[("SSRL_INITIAL_SNAPSHOT", &file)],
    );
    let (code, out) = run_qemu(&elf);
    assert_eq!(
        code,
        Some(0),
        "the baked run failed (exit {code:?}):\n{out}"
    );
    let baked = values(&out, "boot=baked");
    assert_eq!(num(&baked, "trials"), u64::from(TRAINED), "{out}");
    assert_eq!(num(&baked, "bytes"), n as u64);
    let done = values(&out, "persist_done");
    assert_eq!(num(&done, "trials"), u64::from(TRAINED + 200));
    assert_eq!(
        num(&done, "digest"),
        expected,
        "host and firmware continuations differ"
    );
}

/// A fresh folder under the target directory (no temp-dir crate in this one).
fn tempfile_dir(name: &str) -> PathBuf {
    let dir = firmware_dir()
        .join("target")
        .join("test-files")
        .join(format!("{name}-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("create a test folder");
    dir
}

/// Flash + static RAM of an ELF: (vector table + text + rodata + data, data + bss + uninit).
fn flash_and_ram(elf: &Path) -> (u64, u64) {
    let sections = section_sizes(&std::fs::read(elf).expect("read the ELF"));
    let size = |name: &str| sections.get(name).copied().unwrap_or(0);
    (
        size(".vector_table") + size(".text") + size(".rodata") + size(".data"),
        size(".data") + size(".bss") + size(".uninit"),
    )
}

/// The persistence builds' section of BUDGETS.md: their flash and RAM beside the
/// default build's, and the snapshot's and the store's costs from a QEMU run.
fn persistence_report(flash: u64, static_ram: u64) -> String {
    let qemu = build_firmware("persist", &["--features", "persist"]);
    let (code, out) = run_qemu(&qemu);
    assert_eq!(code, Some(0), "the persistence run failed:\n{out}");
    let (p_flash, p_ram) = flash_and_ram(&qemu);
    let hw = build_firmware(
        "rtt-persist",
        &["--no-default-features", "--features", "rtt,persist"],
    );
    let (h_flash, h_ram) = flash_and_ram(&hw);
    let full = values(&out, "full_snapshot ");
    let boot = values(&out, "boot=flash");
    let saves = lines_of(&out, "save ");
    let mean_save = saves
        .iter()
        .map(|s| num(s, "store_instructions"))
        .sum::<u64>()
        / saves.len().max(1) as u64;
    let mut r = String::new();
    r += "\n## Persistence (the `persist` binary, `--features persist`)\n\n";
    r += "Snapshots (`ssrl_nostd::snapshot`) in the power-fail-safe store (`ssrl-store`), saved every 10 trials, loaded at boot ";
    r += "(`firmware-example/src/bin/persist/main.rs`). In QEMU the flash is a RAM-backed stand-in (two 8 KiB sectors); ";
    r += "the hardware build stores into the STM32F407's sectors 10-11 through stm32f4xx-hal (built, not run: no flash controller in QEMU).\n\n";
    r += "| figure | measured |\n|---|---:|\n";
    r += &format!(
        "| flash, QEMU persistence build | {p_flash} B (+{} B over the self-test build) |\n",
        p_flash.saturating_sub(flash)
    );
    r += &format!(
        "| static RAM, QEMU persistence build (incl. the 16 KiB flash stand-in and the store's 3.6 KiB buffer) | {p_ram} B (+{} B) |\n",
        p_ram.saturating_sub(static_ram)
    );
    r += &format!(
        "| flash, hardware persistence build (`rtt,persist`: defmt, the real flash driver) | {h_flash} B |\n"
    );
    r += &format!("| static RAM, hardware persistence build | {h_ram} B |\n");
    r += &format!(
        "| full snapshot (800-trial window), bytes | {} |\n",
        num(&full, "bytes")
    );
    r += &format!(
        "| instructions to encode a full snapshot | {} |\n",
        num(&full, "encode_instructions")
    );
    r += &format!(
        "| instructions to check and restore a full snapshot and derive the next trial's generator (the CRC, a checking pass that sums the window exactly, a writing pass; no generator to replay: a stream per trial; target ≤ {}: {}) | {} |\n",
        target::RESTORE_INSTRUCTIONS,
        verdict(
            num(&full, "restore_instructions"),
            target::RESTORE_INSTRUCTIONS
        ),
        num(&full, "restore_instructions")
    );
    r += &format!(
        "| instructions of a store save, full snapshot (RAM stand-in: flash programming time not included) | {} |\n",
        num(&full, "store_save_instructions")
    );
    r += &format!(
        "| instructions of a store load, full snapshot | {} |\n",
        num(&full, "store_load_instructions")
    );
    r += &format!(
        "| instructions of a store save in the run, mean of {} | {mean_save} |\n",
        saves.len()
    );
    r += &format!(
        "| instructions of the boot after the simulated reset: store load / restore | {} / {} |\n",
        num(&boot, "store_load_instructions"),
        num(&boot, "restore_instructions")
    );
    r += "\n```text\n";
    r += out.trim_end();
    r += "\n```\n";
    r
}

/// `rustc --version` of the firmware's toolchain, for the report.
fn toolchain_version() -> String {
    let out = clean_command("rustc")
        .current_dir(firmware_dir())
        .arg("--version")
        .output()
        .expect("run rustc");
    String::from_utf8_lossy(&out.stdout).trim().to_string()
}

/// The firmware's release `opt-level`, read from its Cargo.toml's `[profile.release]`.
fn release_opt_level() -> String {
    let manifest =
        std::fs::read_to_string(firmware_dir().join("Cargo.toml")).expect("read Cargo.toml");
    let mut in_release = false;
    for line in manifest.lines().map(str::trim) {
        if line.starts_with('[') {
            in_release = line == "[profile.release]";
        } else if in_release && let Some(v) = line.strip_prefix("opt-level") {
            return v
                .trim_start_matches([' ', '='])
                .trim_matches('"')
                .to_string();
        }
    }
    panic!("firmware-example/Cargo.toml has no [profile.release] opt-level")
}

/// The host = target digest of the self-test before the per-trial streams (BUDGETS.md
/// until then): the firmware's one-stream lifetime must give it again, since the
/// learner's arithmetic did not change.
const ONE_STREAM_DIGEST: u64 = 13_133_628_218_682_172_384;

/// Which random streams a replay of the self-test's lifetime draws from.
#[derive(Clone, Copy)]
enum Streams {
    /// One per trial (the self-test's).
    PerTrial,
    /// One for the whole lifetime, the initial μ first (the self-test before the
    /// per-trial streams; the firmware's `one_stream` run).
    One,
}

/// Active inputs per step in the self-test's lifetime drawn from `streams`, on average
/// (the bias and the lit camera regions), with the learner's digest at the end:
/// counted on the host, whose run is the firmware's bit for bit (the same digest), by
/// the same trials through the observed loop.
fn self_test_mean_active(streams: Streams) -> (f64, u64) {
    struct Active {
        inputs: u64,
        steps: u64,
    }
    impl StepObserver<19, 2> for Active {
        fn observe(&mut self, record: &StepRecord<'_, 19, 2>) {
            self.inputs += record.inputs.iter().filter(|x| **x != 0.0).count() as u64;
            self.steps += 1;
        }
    }
    let mut one = DefaultRng::seed_from_u64(SELF_TEST_SEED);
    let mut learner = match streams {
        Streams::PerTrial => self_test::init(SELF_TEST_SEED),
        Streams::One => PaperLearner::new(Config::PAPER, &mut one),
    }
    .expect("paper config is valid");
    let (mut world, mut task) = (ScriptedWorld::new(), PaperTask::PAPER);
    let mut seen = Active {
        inputs: 0,
        steps: 0,
    };
    for trial in 0..SELF_TEST_TRIALS {
        let mut per_trial = DefaultRng::for_trial(SELF_TEST_SEED, trial);
        let rng = match streams {
            Streams::PerTrial => &mut per_trial,
            Streams::One => &mut one,
        };
        run_trial_observed(
            &mut task,
            &TrialLimits::PAPER,
            &mut learner,
            &mut world,
            rng,
            &mut seen,
        )
        .expect("the scripted world never fails");
    }
    (
        seen.inputs as f64 / seen.steps.max(1) as f64,
        self_test::digest(&learner),
    )
}

/// The `key` of the profiled step with `k` active inputs.
fn profile_active(out: &str, k: u64, key: &str) -> u64 {
    let line = out
        .lines()
        .filter(|l| l.starts_with("profile_active "))
        .map(|l| values(l, "profile_active "))
        .find(|v| num(v, "k") == k);
    num(&line.expect("a profile_active line for k"), key)
}

/// "met" or "missed", and by how much, of a figure against its target.
fn verdict(measured: u64, target: u64) -> String {
    if measured <= target {
        format!("met ({} % of target)", measured * 100 / target)
    } else {
        format!(
            "**missed** by {} ({} % of target)",
            measured - target,
            measured * 100 / target
        )
    }
}

/// One `profile key=value …` figure.
fn profile(out: &str, prefix: &str, key: &str) -> u64 {
    num(&values(out, prefix), key)
}

/// One profiled input count: (k, forward pass, binary step, real-valued step,
/// real-valued forward pass, nalgebra's dense forward pass).
type Profiled = (u64, u64, u64, u64, u64, u64);

/// The least-squares line a + b·k through `y` of each profiled k: (a, b).
fn least_squares(sweep: &[Profiled], y: &dyn Fn(&Profiled) -> u64) -> (f64, f64) {
    let n = sweep.len() as f64;
    let (sx, sy) = sweep
        .iter()
        .fold((0.0, 0.0), |(a, b), r| (a + r.0 as f64, b + y(r) as f64));
    let (sxx, sxy) = sweep.iter().fold((0.0, 0.0), |(a, b), r| {
        (a + (r.0 * r.0) as f64, b + (r.0 * y(r)) as f64)
    });
    let slope = (n * sxy - sx * sy) / (n * sxx - sx * sx);
    ((sy - slope * sx) / n, slope)
}

/// The step's cost per phase, and per active input from a least-squares fit over the
/// profiled input counts. `real` is the output of the `real-inputs` build and the flash it adds.
fn step_profile(out: &str, (real_out, extra_flash): (&str, u64)) -> String {
    let p = |key: &str| profile(out, "profile ", key);
    let active = |out: &str| -> Vec<BTreeMap<String, String>> {
        out.lines()
            .filter(|l| l.starts_with("profile_active "))
            .map(|l| values(l, "profile_active "))
            .collect()
    };
    // (k, forward, step, real-valued step) for each profiled number of active inputs:
    // the budgeted build's, and the real-inputs build's real-valued step.
    let real = active(real_out);
    let sweep: Vec<Profiled> = active(out)
        .iter()
        .zip(&real)
        .map(|(v, r)| {
            assert_eq!(num(v, "k"), num(r, "k"), "both builds profile the same k");
            (
                num(v, "k"),
                num(v, "forward"),
                num(v, "step"),
                num(r, "real_step"),
                num(r, "real_forward"),
                num(r, "nalgebra_forward"),
            )
        })
        .collect();
    assert!(
        sweep.len() >= 2,
        "the firmware printed no profile_active sweep"
    );
    let fit = |y: &dyn Fn(&Profiled) -> u64| least_squares(&sweep, y);
    let (step_a, step_b) = fit(&|r| r.2);
    let (fwd_a, fwd_b) = fit(&|r| r.1);
    let (real_a, real_b) = fit(&|r| r.3);
    // The real-inputs build's own binary step, to compare the two paths in one build.
    let (_, same_build_b) = least_squares(&sweep, &|r| {
        let at = real.iter().find(|v| num(v, "k") == r.0);
        num(at.expect("profiled in both builds"), "step")
    });
    let at = |k: u64| sweep.iter().find(|r| r.0 == k).copied();
    let (_, fwd3, step3, ..) = at(3).expect("a profile for k = 3");
    let normal = p("normal");
    let tanh = p("tanh");
    let mut r = String::new();
    r += "## Where a loop iteration's instructions go\n\n";
    r += "Each part timed alone over 1000 calls on the trained learner; the forward pass and the\n";
    r += "step for k active inputs (the bias and k − 1 camera regions, always the same ones, so\n";
    r += "every trace decays by one step: the common case).\n\n";
    r += "| phase | instructions |\n|---|---:|\n";
    r += &format!(
        "| encode: `vision::encode` of one camera line (every loop iteration, not in the step) / `reached_light` of its inputs | {} / {} |\n",
        p("encode"),
        p("reached_light")
    );
    r += &format!(
        "| one weight drawn: `Xoshiro128PlusPlus::next_u32` ({}) + the ziggurat's fast path (98.8 % of draws) | {normal} |\n",
        p("next_u32")
    );
    r += &format!(
        "| … the same draw through the ziggurat's wedge (a uniform draw and an `expf`) / tail (two `logf` a turn) | {} / {} |\n",
        p("wedge"),
        p("tail")
    );
    r += &format!(
        "| draws at k = 3: 6 weights × one draw | {} |\n",
        6 * normal
    );
    r += &format!(
        "| sums, μ + σz and the loop over the active inputs at k = 3: forward − draws − tanh | {} |\n",
        fwd3.saturating_sub(6 * normal + 2 * tanh)
    );
    r += &format!(
        "| tanh: `ssrl_nostd::tanh::tanh`, x in (−1, 1) / beyond (was `libm::tanhf`, 102) | {tanh} / {} |\n",
        p("tanh_large")
    );
    r += &format!(
        "| traces at k = 3: the decayed traces of 3 inputs, both outputs, Ê_μ and Ê_σ (Eq. 4, 7): step − forward | {} |\n",
        step3.saturating_sub(fwd3)
    );
    r += &format!(
        "| scaling: activations → wheel speeds (`PaperTask::command`, not in the step) | {} |\n",
        p("command")
    );
    r += &format!(
        "| r̄: `RewardWindow::mean`, O(1) (part of every end-of-trial update) | {} |\n\n",
        p("window_mean")
    );
    r += "| active inputs k | forward pass (Eq. 1, 2) | whole step (and traces) | whole step, real-valued inputs (`RealInputs`, x = 0.75) | forward pass, real-valued | forward pass with nalgebra (`SMatrix`: every weight drawn, W = μ + σ∘Z, tanh(Wᵀx)) |\n|---:|---:|---:|---:|---:|---:|\n";
    for (k, fwd, step, real, real_fwd, nalgebra) in &sweep {
        r += &format!("| {k} | {fwd} | {step} | {real} | {real_fwd} | {nalgebra} |\n");
    }
    r += &format!(
        "\nLeast squares over k: forward ≈ {fwd_a:.0} + {fwd_b:.0}·k, step ≈ {step_a:.0} + {step_b:.0}·k instructions;\n"
    );
    r += &format!(
        "real-valued step ≈ {real_a:.0} + {real_b:.0}·k, timed in a build that carries both paths (`--features real-inputs`:\n"
    );
    r += &format!(
        "a second copy of the step and the nalgebra comparison, {extra_flash} B more flash, which a binary-input firmware does not pay); its binary step there is ≈ … + {same_build_b:.0}·k,\n"
    );
    r += &format!(
        "so a real-valued input costs {:.0} instructions more per active input than a binary one\n",
        real_b - same_build_b
    );
    r += "(the multiplications by x_i in the sums and the traces, and the walk over the inputs' values instead of a bit mask).\n";
    let dense = at(19).expect("a profile for k = 19");
    r += &format!(
        "nalgebra's forward pass draws every weight, so it costs the same whatever k; with all 19 inputs active, where both\n\
         draw all 38 weights, it costs {} instructions against the hand-written loop's {} (real-valued): the learner keeps\n\
         its hand-written loops, and `Synapses` converts to nalgebra's `SMatrix` (feature `nalgebra`) for work outside them.\n",
        dense.5, dense.4
    );
    r += "Each part is inlined differently when timed alone, so the parts add up to the step only roughly;\n";
    r += "the per-step figures in the first table, timed inside the real control loop, are the authoritative ones.\n";
    r += "\nThe floor for this algorithm, counted by hand from the instructions each phase needs on ARMv7E-M\n";
    r += "(no spills, no reloaded constants): per active input two draws (xoshiro ~9 + fast path ~10 each),\n";
    r += "μ + σz and the sum (~8), the deviations (~6), the decay factor (~5) and four trace updates with\n";
    r += "their one combined normal-range test (~4 × 4 + 6) — about 80; per step two tanh (~46), entry and\n";
    r += "exit (~15) — about 65, the inputs arriving as the encoder's bit set (no mask to gather). So about\n";
    r += "65 + 80·k: the fit above is that plus the register spills and reloads LLVM adds in the loop.\n";
    r
}

/// Writes firmware-example/BUDGETS.md from one run.
fn write_report(
    out: &str,
    real: (&str, u64),
    elf: &[u8],
    flash: u64,
    static_ram: u64,
    digest_match: bool,
) {
    let real_out = real.0;
    let sections = &section_sizes(elf);
    let learner_flash = flash_bytes_of(elf, &LEARNER_CRATES);
    let rtt = section_sizes(
        &std::fs::read(build_firmware(
            "rtt",
            &["--no-default-features", "--features", "rtt"],
        ))
        .expect("read the rtt ELF"),
    );
    let rtt_size = |name: &str| rtt.get(name).copied().unwrap_or(0);
    let rtt_flash =
        rtt_size(".vector_table") + rtt_size(".text") + rtt_size(".rodata") + rtt_size(".data");
    let b = values(out, "budget ");
    let size = |name: &str| sections.get(name).copied().unwrap_or(0);
    let step_max = num(&b, "step_instructions_max");
    let stack_loop = num(&b, "stack_loop_bytes");
    let mut r = String::new();
    r += "# Firmware budgets\n\n";
    r += "Generated by `SSRL_WRITE_BUDGETS=1 cargo test -p ssrl-tests --test firmware_qemu` (do not edit by hand):\n";
    r += &format!(
        "`firmware-example` built with `cargo build --release` ({}, fat LTO, opt-level {}),\n",
        toolchain_version(),
        release_opt_level()
    );
    r += "run in `qemu-system-arm -machine netduinoplus2 -icount shift=0`. Every figure is deterministic.\n\n";
    r += "| figure | measured | target | verdict |\n|---|---:|---:|---|\n";
    r += &format!("| `.text` | {} B | | |\n", size(".text"));
    r += &format!("| `.rodata` | {} B | | |\n", size(".rodata"));
    r += &format!("| `.vector_table` | {} B | | |\n", size(".vector_table"));
    r += &format!("| `.data` | {} B | | |\n", size(".data"));
    r += &format!("| `.bss` | {} B | | |\n", size(".bss"));
    r += &format!(
        "| flash (vectors + text + rodata + data) | {flash} B | {} B | {} |\n",
        target::FLASH_BYTES,
        verdict(flash, target::FLASH_BYTES)
    );
    r += &format!(
        "| flash of the hardware build (`--features rtt`: defmt, RTT, DWT) | {rtt_flash} B | {} B | {} |\n",
        target::FLASH_BYTES,
        verdict(rtt_flash, target::FLASH_BYTES)
    );
    r += &format!(
        "| flash in ssrl-nostd, libm, rand_xoshiro symbols (QEMU build) | {learner_flash} B | | |\n"
    );
    r += &format!(
        "| static RAM (data + bss + uninit) | {static_ram} B | {} B | {} |\n",
        target::STATIC_RAM_BYTES,
        verdict(static_ram, target::STATIC_RAM_BYTES)
    );
    r += &format!(
        "| learner RAM, `size_of::<PaperLearner>()` | {} B | 4096 B (the project's budget) | {} |\n",
        num(&b, "learner_bytes"),
        verdict(num(&b, "learner_bytes"), 4096)
    );
    r += &format!(
        "| stack, building the learner in place + 200 trials of `run_trial` (below the self-test's frame) | {stack_loop} B | {} B | {} |\n",
        target::STACK_BYTES,
        verdict(stack_loop, target::STACK_BYTES)
    );
    r += &format!(
        "| stack, whole firmware worst since reset (cortex-m-rt `paint-stack`: start-up, main, harness, the above) | {} B | {} B | {} |\n",
        num(&b, "stack_total_bytes"),
        target::STACK_BYTES,
        verdict(num(&b, "stack_total_bytes"), target::STACK_BYTES)
    );
    r += &format!(
        "| instructions per control step, worst | {step_max} | {} | {} |\n",
        target::STEP_INSTRUCTIONS_MAX,
        verdict(step_max, target::STEP_INSTRUCTIONS_MAX)
    );
    r += &format!(
        "| instructions per control step, mean (the self-test: {:.2} active inputs a step on average) | {} | {} | {} |\n",
        self_test_mean_active(Streams::PerTrial).0,
        num(&b, "step_instructions_mean"),
        target::STEP_INSTRUCTIONS_MEAN,
        verdict(
            num(&b, "step_instructions_mean"),
            target::STEP_INSTRUCTIONS_MEAN
        )
    );
    let one_stream = values(real_out, "one_stream ");
    let one_stream_mean = num(&one_stream, "step_instructions_mean");
    r += &format!(
        "| … the same on the self-test's lifetime of before the per-trial streams (one stream for the whole lifetime, {:.2} active inputs a step: the load the binary step's budget was set on, 416 then; the same learner bits, digest {}; timed in the measurement build, `--features real-inputs`) | {one_stream_mean} | {} | {} |\n",
        self_test_mean_active(Streams::One).0,
        num(&one_stream, "digest"),
        target::ONE_STREAM_STEP_INSTRUCTIONS_MEAN,
        verdict(one_stream_mean, target::ONE_STREAM_STEP_INSTRUCTIONS_MEAN)
    );
    let update_full = num(&values(out, "profile_update "), "update_full_window");
    let update_max = num(&b, "update_instructions_max");
    r += &format!(
        "| instructions per end-of-trial update, full 800-slot window, every synapse's traces in use | {update_full} | {} | {} |\n",
        target::UPDATE_INSTRUCTIONS,
        verdict(update_full, target::UPDATE_INSTRUCTIONS)
    );
    r += &format!(
        "| instructions per end-of-trial update in the self-test, worst (idle inputs' traces replayed) | {update_max} | {} | {} |\n",
        target::UPDATE_INSTRUCTIONS,
        verdict(update_max, target::UPDATE_INSTRUCTIONS)
    );
    r += &format!(
        "| instructions per end-of-trial update in the self-test, mean | {} | | |\n",
        num(&b, "update_instructions_mean")
    );
    r += &format!(
        "| host = target μ/σ digest ({SELF_TEST_TRIALS} trials, seed {SELF_TEST_SEED:#x}) | {} | bit-identical | {} |\n\n",
        values(out, "digest=")
            .get("digest")
            .cloned()
            .unwrap_or_default(),
        if digest_match { "met" } else { "**differs**" }
    );
    r += "Instructions are SysTick ticks × 200000 / (ticks of a 200000-instruction calibration loop);\n";
    r += &format!(
        "the calibration took {} ticks (0.168 ticks per instruction: SysTick runs at 168 MHz of virtual time, one instruction per ns).\n\n",
        values(out, "calibration ")
            .get("ticks")
            .cloned()
            .unwrap_or_default()
    );
    r += &step_profile(out, real);
    r += &persistence_report(flash, static_ram);
    r += &board_report(
        elf,
        &std::fs::read(build_board_firmware()).expect("read the board ELF"),
    );
    r += "\nWhat these figures mean, and why the missed targets are missed: firmware-example/README.md, \"Budgets\".\n\n";
    r += "## Raw output\n\n```text\n";
    r += out.trim_end();
    r += "\n```\n";
    std::fs::write(firmware_dir().join("BUDGETS.md"), r).expect("write BUDGETS.md");
}
