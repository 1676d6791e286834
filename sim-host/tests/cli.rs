//! The command line: a tiny `reproduce` writes every file, figures decode, the JSON
//! parses; bad arguments are refused with a clear message and no panic.

use std::path::Path;
use std::process::{Command, Output};

use sim_host::reproduce::OUTPUT_FILES;

fn sim_host(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sim-host"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn assert_png_has_content(path: &Path) {
    let image =
        image::open(path).unwrap_or_else(|e| panic!("{} does not decode: {e}", path.display()));
    let rgb = image.to_rgb8();
    assert!(
        rgb.width() >= 400 && rgb.height() >= 300,
        "{}",
        path.display()
    );
    let first = *rgb.get_pixel(0, 0);
    let differing = rgb.pixels().filter(|&&p| p != first).count();
    assert!(differing > 1000, "{} is nearly blank", path.display());
}

#[test]
fn a_tiny_reproduce_writes_every_output() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("nested/results");
    let out_str = out.to_str().unwrap();
    let output = sim_host(&[
        "reproduce",
        "--lifetimes",
        "2",
        "--trials",
        "30",
        "--seed",
        "3",
        "--out",
        out_str,
        "--jobs",
        "2",
        "--quiet",
    ]);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert!(
        output.status.success(),
        "stdout: {stdout}\nstderr: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(
        stdout.contains("learner") && stdout.contains("random") && stdout.contains("Welch"),
        "{stdout}"
    );
    for file in OUTPUT_FILES {
        let path = out.join(file);
        assert!(
            path.metadata().map(|m| m.len() > 0).unwrap_or(false),
            "{file} missing or empty"
        );
        if file.ends_with(".png") {
            assert_png_has_content(&path);
        }
    }
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(json["parameters"]["trials_per_lifetime"], 30);
    assert_eq!(json["parameters"]["master_seed"], 3);
    assert_eq!(
        json["learner"]["lifetime_means"].as_array().unwrap().len(),
        2
    );
    assert!(json["comparison"]["welch_t_test"]["p"].is_number());
    assert_eq!(json["lifetimes"].as_array().unwrap().len(), 2);
    let csv = std::fs::read_to_string(out.join("trials.csv")).unwrap();
    assert!(csv.starts_with("condition,lifetime,trial,reward,light_colour,light_value,steps\n"));
    assert_eq!(csv.lines().count(), 1 + 2 * 2 * 30);
}

#[test]
fn trajectory_renders_one_trial() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("t.png");
    let output = sim_host(&[
        "trajectory",
        "--lifetime",
        "1",
        "--trial",
        "5",
        "--trials",
        "20",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    assert!(String::from_utf8_lossy(&output.stdout).contains("trial 5"));
    assert_png_has_content(&png);
}

fn assert_refused(args: &[&str], expected: &str) {
    let output = sim_host(args);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(!output.status.success(), "{args:?} was accepted");
    assert!(stderr.contains(expected), "{args:?}: {stderr}");
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
}

#[test]
fn bad_arguments_are_refused_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    assert_refused(
        &["reproduce", "--trials", "0", "--out", out],
        "trials per lifetime must be at least 1",
    );
    assert_refused(
        &["reproduce", "--lifetimes", "0", "--out", out],
        "lifetimes per condition must be at least 1",
    );
    assert_refused(
        &["reproduce", "--jobs", "0", "--trials", "2", "--out", out],
        "--jobs",
    );
    assert_refused(&["reproduce", "--trials", "-3"], "error");
    assert_refused(
        &[
            "trajectory",
            "--trial",
            "20",
            "--trials",
            "20",
            "--out",
            out,
        ],
        "trial 20 does not exist",
    );
    assert_refused(
        &["calibrate", "--trials", "0"],
        "trials per lifetime must be at least 1",
    );
    // A regular file where a folder should be: unwritable --out.
    let file = dir.path().join("a-file");
    std::fs::write(&file, b"x").unwrap();
    let under_file = file.join("results");
    assert_refused(
        &[
            "reproduce",
            "--trials",
            "2",
            "--lifetimes",
            "1",
            "--out",
            under_file.to_str().unwrap(),
        ],
        "cannot write",
    );
}

#[test]
fn an_impossible_arena_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    assert_refused(
        &["reproduce", "--side", "10", "--trials", "2", "--out", out],
        "invalid arena geometry",
    );
    assert_refused(
        &[
            "reproduce",
            "--light-width",
            "40",
            "--trials",
            "2",
            "--out",
            out,
        ],
        "light width",
    );
    assert_refused(
        &[
            "reproduce",
            "--time-step",
            "0",
            "--trials",
            "2",
            "--out",
            out,
        ],
        "time step must be positive",
    );
}
