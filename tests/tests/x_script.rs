//! `./x setup` on a machine whose package manager fails: it stops with a message that
//! says what failed and what to do, instead of going on to the firmware tests' later,
//! vaguer error (issue 21, item 12).
//!
//! The script runs with a `PATH` of its own: the real `rustup`, `sed`, `id`, `env` and
//! `dirname`, no `qemu-system-arm`, a stand-in `apt-get` and a `sudo` that just runs
//! its arguments (so the same path is taken as root and not).

use std::os::unix::fs::{PermissionsExt, symlink};
use std::path::{Path, PathBuf};
use std::process::Command;

fn on_path(name: &str) -> PathBuf {
    std::env::split_paths(&std::env::var_os("PATH").expect("PATH is set"))
        .map(|dir| dir.join(name))
        .find(|p| p.is_file())
        .unwrap_or_else(|| panic!("{name} is not on PATH"))
}

fn script(path: &Path, body: &str) {
    std::fs::write(path, format!("#!/bin/sh\n{body}\n")).unwrap();
    std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o755)).unwrap();
}

/// Runs `./x setup` with `apt_get` as apt-get's body; returns (exit code, stderr).
fn setup_with_apt_get(apt_get: &str) -> (Option<i32>, String) {
    let bin = tempfile::tempdir().unwrap();
    for tool in ["rustup", "sed", "id", "env", "dirname"] {
        symlink(on_path(tool), bin.path().join(tool)).unwrap();
    }
    script(&bin.path().join("apt-get"), apt_get);
    script(
        &bin.path().join("sudo"),
        "[ \"$1\" = -n ] && shift\nexec \"$@\"",
    );
    let x = Path::new(env!("CARGO_MANIFEST_DIR")).join("../x");
    let out = Command::new(on_path("bash"))
        .arg(&x)
        .arg("setup")
        .env("PATH", bin.path())
        .output()
        .unwrap();
    (
        out.status.code(),
        String::from_utf8_lossy(&out.stderr).into(),
    )
}

#[test]
fn a_failing_apt_get_stops_setup_with_its_exit_code_and_what_to_do() {
    let (code, stderr) = setup_with_apt_get("echo 'E: no sources reachable' >&2\nexit 100");
    assert_eq!(code, Some(1), "{stderr}");
    assert!(stderr.contains("E: no sources reachable"), "{stderr}");
    assert!(
        stderr.contains("could not install qemu-system-arm: apt-get failed (exit 100"),
        "{stderr}"
    );
    assert!(
        stderr.contains("install qemu-system-arm by hand"),
        "{stderr}"
    );
    assert!(!stderr.contains("succeeded"), "{stderr}");
}

#[test]
fn an_apt_get_that_succeeds_without_installing_qemu_is_a_failure_too() {
    // apt-get exits 0 but no qemu-system-arm appears on PATH.
    let (code, stderr) = setup_with_apt_get("exit 0");
    assert_eq!(code, Some(1), "{stderr}");
    assert!(
        stderr.contains("apt-get succeeded but qemu-system-arm is not on PATH"),
        "{stderr}"
    );
}

/// A stand-in `rustup` for which the pinned toolchain is missing: it logs every call.
const MISSING_TOOLCHAIN_RUSTUP: &str = r#"echo "$*" >> "$RUSTUP_LOG"
[ "$1" = run ] && exit 1
[ "$1 $2" = "toolchain install" ] && exit 0
exit 1"#;

#[test]
fn installing_the_pinned_toolchain_never_updates_rustup_itself() {
    let bin = tempfile::tempdir().unwrap();
    for tool in ["sed", "id", "env", "dirname"] {
        symlink(on_path(tool), bin.path().join(tool)).unwrap();
    }
    script(&bin.path().join("rustup"), MISSING_TOOLCHAIN_RUSTUP);
    let log = bin.path().join("rustup.log");
    let x = Path::new(env!("CARGO_MANIFEST_DIR")).join("../x");
    // `setup` installs the toolchain, then QEMU; QEMU is none of this test's business
    // (a stand-in that is already there).
    script(&bin.path().join("qemu-system-arm"), "exit 0");
    let out = Command::new(on_path("bash"))
        .arg(&x)
        .arg("setup")
        .env("PATH", bin.path())
        .env("RUSTUP_LOG", &log)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    let calls = std::fs::read_to_string(&log).unwrap_or_default();
    let install: Vec<&str> = calls
        .lines()
        .filter(|c| c.starts_with("toolchain install"))
        .collect();
    assert_eq!(
        install,
        ["toolchain install --no-self-update"],
        "{calls}\n{stderr}"
    );
    assert!(
        stderr.contains("installing the pinned toolchain"),
        "{stderr}"
    );
    assert!(stderr.contains("MB on disk"), "{stderr}");
}
