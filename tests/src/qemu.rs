//! What a firmware test needs from the machine, checked once and named: the pinned
//! toolchain with its `thumbv7em-none-eabihf` target, and `qemu-system-arm`. A test
//! whose prerequisites are missing skips with the command that provides them —
//! unless `SSRL_REQUIRE_QEMU=1` (set by CI), when it fails instead.

use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};

/// `firmware-example/`, and a command free of the outer cargo's variables: the
/// simulator's firmware-in-the-loop runner and these tests build the firmware alike.
pub use ssrl_remote::fil::{clean_command, firmware_dir};

/// What a firmware test needs that is missing on this machine, with the one command
/// that provides it; `None` when everything is there.
pub fn missing_prerequisite(needs_qemu: bool) -> Option<String> {
    const INSTALL: &str = "run `rustup toolchain install` in the repository root (or `./x test`, \
        which does it): it installs the toolchain rust-toolchain.toml pins, with its \
        thumbv7em-none-eabihf target, beside your default toolchain";
    match clean_command("rustc")
        .current_dir(firmware_dir())
        .args(["--print", "sysroot"])
        .output()
    {
        Err(e) => {
            return Some(format!(
                "cannot run rustc ({e}); install rustup, then {INSTALL}"
            ));
        }
        Ok(out) if !out.status.success() => {
            let why = String::from_utf8_lossy(&out.stderr);
            let why = why.lines().next().unwrap_or("rustc failed").trim();
            return Some(format!(
                "the pinned toolchain cannot run ({why}); {INSTALL}"
            ));
        }
        Ok(out) => {
            let sysroot = PathBuf::from(String::from_utf8_lossy(&out.stdout).trim());
            if !sysroot
                .join("lib/rustlib/thumbv7em-none-eabihf/lib")
                .is_dir()
            {
                return Some(format!(
                    "the thumbv7em-none-eabihf target is not installed in {}; {INSTALL}",
                    sysroot.display()
                ));
            }
        }
    }
    let qemu_found = Command::new("qemu-system-arm")
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|s| s.success());
    if needs_qemu && !qemu_found {
        return Some(
            "qemu-system-arm is not on PATH; install it with `sudo apt-get install \
             qemu-system-arm` (Debian/Ubuntu; `./x test` does it when run as root)"
                .into(),
        );
    }
    None
}

/// Whether `test` can run: true when its prerequisites are there; otherwise a
/// printed skip naming what is missing and how to get it, or a failure when
/// `SSRL_REQUIRE_QEMU=1`, where nothing may skip.
pub fn ready(test: &str, needs_qemu: bool) -> bool {
    let Some(missing) = missing_prerequisite(needs_qemu) else {
        return true;
    };
    let required = std::env::var("SSRL_REQUIRE_QEMU").is_ok_and(|v| v == "1");
    assert!(!required, "SSRL_REQUIRE_QEMU=1, but {missing}");
    // Straight to stderr, past libtest's capture, so the skip shows in a normal run.
    let _ = writeln!(
        std::io::stderr(),
        "{test}: skipped: {missing} (set SSRL_REQUIRE_QEMU=1 to fail instead)"
    );
    false
}
