//! A command run with its default output paths writes under `out/` of the working
//! directory and nowhere else: run in a checkout, nothing lands beside the sources.

use std::collections::BTreeSet;
use std::path::Path;
use std::process::{Command, Output};

/// Every subcommand that writes files, with the default `--help` must show for `--out`.
const DEFAULTS: [(&[&str], &str); 7] = [
    (&["reproduce"], "out/reproduce"),
    (&["diagnose"], "out/diagnose"),
    (&["trajectory"], "out/trajectory.png"),
    (&["export"], "out/policy.ssrl"),
    (&["fil"], "out/fil"),
    (&["operator"], "out/operator"),
    (&["sweep"], "out/sweeps/<the sweep file's stem>"),
];

fn sim_host(args: &[&str], dir: &Path) -> Output {
    let output = Command::new(env!("CARGO_BIN_EXE_sim-host"))
        .args(args)
        .current_dir(dir)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .expect("the binary runs");
    assert!(
        output.status.success(),
        "sim-host {args:?}: {}",
        String::from_utf8_lossy(&output.stderr)
    );
    output
}

fn entries(dir: &Path) -> BTreeSet<String> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect()
}

#[test]
fn every_output_option_defaults_to_a_path_under_out() {
    let dir = tempfile::tempdir().unwrap();
    for (command, default) in DEFAULTS {
        let help = sim_host(&[command, &["--help"]].concat(), dir.path());
        let help = String::from_utf8_lossy(&help.stdout);
        let start = help
            .find("--out <")
            .unwrap_or_else(|| panic!("sim-host {command:?} --help has no --out:\n{help}"));
        // The option's lines: up to the next line that starts another option.
        let mut lines = help[start..].lines();
        let first = lines.next().unwrap_or_default();
        let rest = lines.take_while(|l| !l.trim_start().starts_with('-'));
        let said = std::iter::once(first)
            .chain(rest)
            .flat_map(str::split_whitespace)
            .collect::<Vec<_>>()
            .join(" ");
        assert!(
            said.contains(&format!("[default: {default}]"))
                || said.contains(&format!("(default: {default})")),
            "sim-host {command:?}: --out should default to {default}: {said}"
        );
    }
}

#[test]
fn commands_run_with_their_defaults_write_only_into_out() {
    let dir = tempfile::tempdir().unwrap();
    let tiny = ["--lifetimes", "2", "--trials", "30", "--seed", "3"];
    sim_host(
        &[&["reproduce", "--quiet", "--jobs", "1"], &tiny[..]].concat(),
        dir.path(),
    );
    sim_host(&[&["diagnose"], &tiny[..]].concat(), dir.path());
    sim_host(
        &[
            "trajectory",
            "--lifetime",
            "0",
            "--trial",
            "5",
            "--trials",
            "30",
        ],
        dir.path(),
    );
    sim_host(
        &[
            "export",
            "--lifetime",
            "0",
            "--trial",
            "10",
            "--trials",
            "30",
        ],
        dir.path(),
    );
    let sweep_file = dir.path().join("tiny.toml");
    std::fs::write(
        &sweep_file,
        "seeds = [1]\n[set]\nlifetimes = 1\ntrials = 20\n",
    )
    .unwrap();
    sim_host(
        &["sweep", "--config", "tiny.toml", "--jobs", "1"],
        dir.path(),
    );

    let written: BTreeSet<String> = entries(dir.path())
        .into_iter()
        .filter(|e| e != "tiny.toml")
        .collect();
    assert_eq!(written, BTreeSet::from(["out".to_string()]));
    let out = dir.path().join("out");
    assert_eq!(
        entries(&out),
        [
            "diagnose",
            "policy.ssrl",
            "reproduce",
            "sweeps",
            "trajectory.png"
        ]
        .map(String::from)
        .into()
    );
    assert!(out.join("reproduce/summary.json").is_file());
    assert!(out.join("diagnose/dynamics.json").is_file());
    assert!(out.join("sweeps/tiny").is_dir());
}
