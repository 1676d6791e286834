//! The snapshot CLI: `sim-host export` and `inspect`, and a damaged file refused (the
//! library's snapshots are tested in `ssrl-lab/tests/snapshots.rs`).

use std::process::Command;

fn sim_host(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_sim-host"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn the_cli_exports_inspects_and_refuses_a_damaged_file() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("policy.ssrl");
    let path = file.to_str().unwrap();
    let out = sim_host(&[
        "export",
        "--lifetime",
        "1",
        "--trial",
        "120",
        "--trials",
        "400",
        "--set",
        "learner.window=800",
        "--out",
        path,
    ]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let out = sim_host(&["inspect", path]);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(out.status.success());
    assert!(text.contains("trials completed 120"), "{text}");
    assert!(text.contains("reward window 800 trials"), "{text}");
    // Damaged: one flipped bit.
    let mut bytes = std::fs::read(&file).unwrap();
    bytes[40] ^= 4;
    let damaged = dir.path().join("damaged.ssrl");
    std::fs::write(&damaged, &bytes).unwrap();
    let out = sim_host(&["inspect", damaged.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(
            "damaged.ssrl: not a usable SSRL snapshot: the snapshot is damaged (CRC mismatch)"
        ),
        "{err}"
    );
    // Not a snapshot at all: the file is named too.
    let text_file = dir.path().join("notes.txt");
    std::fs::write(&text_file, "not a snapshot\n").unwrap();
    let out = sim_host(&["inspect", text_file.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains("notes.txt: not a usable SSRL snapshot: "),
        "{err}"
    );
    // An experiment that starts from it must agree with its window.
    let out = sim_host(&[
        "reproduce",
        "--trials",
        "400",
        "--learner-start",
        path,
        "--out",
        dir.path().join("r").to_str().unwrap(),
    ]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("holds a reward window of 800 trials"), "{err}");
}
