//! The command line: a tiny `reproduce` writes every file, figures decode, the JSON
//! parses; bad arguments are refused with a clear message and no panic.

use std::path::Path;
use std::process::{Command, Output};

use ssrl_lab::experiment_file::Experiment;
use ssrl_lab::reproduce::{Outputs, output_files};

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
    for file in output_files(&Experiment::paper(1), Outputs::All) {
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
    assert_eq!(json["parameters"]["experiment"]["trials"], 30);
    assert_eq!(json["parameters"]["experiment"]["seed"], 3);
    assert_eq!(json["conditions"][0]["name"], "learner");
    assert_eq!(
        json["conditions"][0]["lifetime_means"]
            .as_array()
            .unwrap()
            .len(),
        2
    );
    assert_eq!(json["comparisons"][0]["baseline"], "random");
    assert!(json["comparisons"][0]["welch_t_test"]["p"].is_number());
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

/// `args` are refused with exit status 2 (bad arguments), `expected` in the message,
/// and no panic.
fn assert_refused(args: &[&str], expected: &str) {
    let output = sim_host(args);
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert_eq!(output.status.code(), Some(2), "{args:?}: {stderr}");
    assert!(stderr.contains(expected), "{args:?}: {stderr}");
    assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
}

#[test]
fn bad_numbers_are_refused_clearly() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    for (flag, value) in [
        ("--trials", "0"),
        ("--lifetimes", "0"),
        ("--jobs", "0"),
        ("--trials", "-1"),
        ("--lifetimes", "-3"),
        ("--jobs", "-2"),
        ("--seed", "-1"),
        ("--trials", "1000001"),
    ] {
        assert_refused(
            &["reproduce", flag, value, "--out", out],
            &format!("invalid value '{value}' for '{flag}"),
        );
    }
    assert_refused(
        &[
            "reproduce",
            "--jobs",
            "100000",
            "--trials",
            "2",
            "--out",
            out,
        ],
        "more than this machine can use",
    );
    // A baud rate no serial line runs at: refused by the parser, not by the port.
    for baud in ["0", "49", "12000001"] {
        assert_refused(
            &["operator", "--serial", "/dev/null", "--baud", baud],
            &format!("invalid value '{baud}' for '--baud <BAUD>': {baud} is not in 50..=12000000"),
        );
    }
    // Refused before a byte of the 10¹⁰ trial records is allocated.
    assert_refused(
        &[
            "reproduce",
            "--trials",
            "500000",
            "--lifetimes",
            "10000",
            "--out",
            out,
        ],
        "trial records exceeds",
    );
    // A fault rate that is no rate: refused before QEMU or the serial line is touched,
    // not taken for "no faults" (NaN and negative rates were).
    for command in ["fil", "operator"] {
        for (value, expected) in [
            ("nan", "NaN is not in [0, 0.5]"),
            ("-0.1", "-0.1 is not in [0, 0.5]"),
            ("0.6", "0.6 is not in [0, 0.5]"),
            ("inf", "inf is not in [0, 0.5]"),
            ("lots", "`lots` is not a number in [0, 0.5]"),
        ] {
            assert_refused(
                &[command, "--fault-rate", value, "--out", out],
                &format!("invalid value '{value}' for '--fault-rate <FAULT_RATE>': {expected}"),
            );
        }
    }
    // The default window (20 % of the lifetime) is more than the host learner holds.
    assert_refused(
        &["reproduce", "--trials", "1000000", "--out", out],
        "learner.window = \"20%\": a window of 200000 trials (20% of 1000000 trials) is more than the host learner holds",
    );
    assert_refused(
        &["reproduce", "--conditions", "learner,nobody", "--out", out],
        "unknown condition `nobody`",
    );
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
        "invalid value '0' for '--trials",
    );
}

#[test]
fn bad_output_paths_are_refused_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("a-file");
    std::fs::write(&file, b"x").unwrap();
    assert_refused(
        &[
            "reproduce",
            "--trials",
            "2",
            "--out",
            file.to_str().unwrap(),
        ],
        "is a file, not a folder",
    );
    assert_refused(
        &[
            "reproduce",
            "--trials",
            "2",
            "--out",
            file.join("results").to_str().unwrap(),
        ],
        "is a file, not a folder",
    );
    assert_eq!(std::fs::read(&file).unwrap(), b"x", "the file is untouched");
    for bad in [dir.path().to_path_buf(), dir.path().join("t.jpg")] {
        assert_refused(
            &["trajectory", "--out", bad.to_str().unwrap()],
            "is not a PNG file path",
        );
    }
}

#[test]
fn meaningless_worlds_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().to_str().unwrap();
    for (flag, value, expected) in [
        ("--side", "10", "arena side must exceed four body radii"),
        ("--side", "1e30", "arena side must be at most 1000 cm"),
        ("--side", "NaN", "arena side must exceed four body radii"),
        // Quarter points of the 74 cm wall are 18.5 cm apart: 20 cm lights overlap.
        ("--light-width", "20", "lights may not touch or overlap"),
        ("--light-width", "1e-6", "light width must be at least 1 cm"),
        ("--time-step", "0", "time step must lie in [0.001, 1] s"),
        ("--time-step", "100", "time step must lie in [0.001, 1] s"),
        ("--time-step", "-0.1", "time step must lie in [0.001, 1] s"),
    ] {
        assert_refused(
            &["reproduce", flag, value, "--trials", "2", "--out", out],
            expected,
        );
    }
}

#[test]
fn an_invalid_calibration_grid_is_refused_before_any_point_runs() {
    let output = sim_host(&["calibrate", "--sides", "100,5", "--trials", "2"]);
    let stderr = String::from_utf8_lossy(&output.stderr);
    let stdout = String::from_utf8_lossy(&output.stdout);
    assert_eq!(output.status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("invalid calibration grid: side 5 cm"),
        "{stderr}"
    );
    assert!(
        !stdout.contains("in target") && !stdout.contains("100 "),
        "no point ran: {stdout}"
    );
}

#[test]
fn a_bad_bisection_range_is_refused_before_any_side_runs() {
    for (range, expected) in [
        (
            "90,60",
            "must hold at least two sides 0.5 cm apart, the smaller first",
        ),
        ("60", "give --bisect-side LO,HI"),
        ("60,70,80", "give --bisect-side LO,HI"),
    ] {
        let output = sim_host(&["calibrate", "--bisect-side", range, "--trials", "2"]);
        let stderr = String::from_utf8_lossy(&output.stderr);
        let stdout = String::from_utf8_lossy(&output.stdout);
        assert_eq!(output.status.code(), Some(2), "{range}: {stderr}");
        assert!(stderr.contains(expected), "{range}: {stderr}");
        assert!(
            !stdout.contains("bracket"),
            "{range}: no side ran: {stdout}"
        );
    }
}

#[test]
fn a_run_in_a_log_shows_its_progress_and_its_phases() {
    let dir = tempfile::tempdir().unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_sim-host"))
        .args(["reproduce", "--lifetimes", "2", "--trials", "100", "--out"])
        .arg(dir.path())
        .env("SIM_HOST_LOG_EVERY_SECS", "0")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&output.stderr);
    assert!(output.status.success(), "{stderr}");
    assert!(
        stderr.contains("progress: ") && stderr.contains(" / 400 trials"),
        "{stderr}"
    );
    for phase in [
        "writing the tables (experiment.toml, summary.json, trials.csv)",
        "drawing the figures",
        "moving the results into place",
    ] {
        assert!(stderr.contains(phase), "{phase}: {stderr}");
    }
}

#[test]
fn a_window_longer_than_the_lifetime_runs_and_the_summary_says_it_never_fills() {
    let dir = tempfile::tempdir().unwrap();
    let config = dir.path().join("long_window.toml");
    std::fs::write(
        &config,
        "lifetimes = 2\ntrials = 10\n[learner]\nwindow = 11\n",
    )
    .unwrap();
    let out = dir.path().join("out");
    let run = |config: &Path| {
        let output = Command::new(env!("CARGO_BIN_EXE_sim-host"))
            .args(["reproduce", "--config"])
            .arg(config)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap();
        assert!(output.status.success(), "{output:?}");
        String::from_utf8_lossy(&output.stdout).into_owned()
    };
    let said = run(&config);
    assert!(
        said.contains("reward window 11 trials (longer than the lifetime: it never fills"),
        "{said}"
    );
    // A window of exactly the lifetime fills on its last trial: nothing to say.
    std::fs::write(
        &config,
        "lifetimes = 2\ntrials = 10\n[learner]\nwindow = 10\n",
    )
    .unwrap();
    let said = run(&config);
    assert!(said.contains("reward window 10 trials\n"), "{said}");
}

/// Starts a long run into `out`, waits until it is simulating (its staging folder
/// exists), sends `signal`, and returns its exit status and stderr.
fn interrupted_run(out: &Path, signal: &str) -> (Option<i32>, String) {
    let child = Command::new(env!("CARGO_BIN_EXE_sim-host"))
        .args([
            "reproduce",
            "--lifetimes",
            "30",
            "--trials",
            "4000",
            "--out",
        ])
        .arg(out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let staging = out.join(format!(".sim-host-staging-{}", child.id()));
    let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
    while !staging.exists() {
        assert!(
            std::time::Instant::now() < deadline,
            "the run never started"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let sent = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
    let output = child.wait_with_output().unwrap();
    (
        output.status.code(),
        String::from_utf8_lossy(&output.stderr).into_owned(),
    )
}

#[test]
fn an_interrupted_run_says_so_and_leaves_the_previous_results_as_they_were() {
    for signal in ["-INT", "-TERM"] {
        let dir = tempfile::tempdir().unwrap();
        let out = dir.path();
        // Results of an earlier run: they must survive the interrupted one whole.
        for file in output_files(&Experiment::paper(1), Outputs::All) {
            std::fs::write(out.join(file), format!("old {file}")).unwrap();
        }
        let (code, stderr) = interrupted_run(out, signal);
        assert_eq!(code, Some(130), "{signal}: {stderr}");
        assert!(stderr.contains("interrupted"), "{signal}: {stderr}");
        for file in output_files(&Experiment::paper(1), Outputs::All) {
            assert_eq!(
                std::fs::read_to_string(out.join(file)).unwrap(),
                format!("old {file}"),
                "{signal}: {file} was touched"
            );
        }
        let left: Vec<_> = std::fs::read_dir(out)
            .unwrap()
            .map(|e| e.unwrap().file_name())
            .filter(|n| n.to_string_lossy().starts_with('.'))
            .collect();
        assert!(left.is_empty(), "{signal}: left behind {left:?}");
    }
}

#[test]
fn a_run_repeats_byte_for_byte_from_its_own_experiment_toml() {
    let dir = tempfile::tempdir().unwrap();
    let (first, second) = (dir.path().join("first"), dir.path().join("second"));
    let output = sim_host(&[
        "reproduce",
        "--lifetimes",
        "2",
        "--trials",
        "40",
        "--seed",
        "5",
        "--set",
        "learner.eta_mu=0.3",
        "--set",
        "arena.lights=[0.3, 0.7]",
        "--set",
        "rewards.values=[0.9, 0.2]",
        "--quiet",
        "--out",
        first.to_str().unwrap(),
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    let resolved = std::fs::read_to_string(first.join("experiment.toml")).unwrap();
    for line in [
        "trials = 40",
        "eta_mu = 0.3",
        "window = 8",
        "lights = [0.3, 0.7]",
    ] {
        assert!(resolved.contains(line), "{line}: {resolved}");
    }
    let output = sim_host(&[
        "reproduce",
        "--config",
        first.join("experiment.toml").to_str().unwrap(),
        "--quiet",
        "--out",
        second.to_str().unwrap(),
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    for file in output_files(&Experiment::paper(1), Outputs::All) {
        assert_eq!(
            std::fs::read(first.join(file)).unwrap(),
            std::fs::read(second.join(file)).unwrap(),
            "{file} differs"
        );
    }
}

#[test]
fn bad_experiment_files_are_refused_with_the_key_and_line_before_anything_runs() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    for (text, expected) in [
        (
            "[learner]\neta_mu = -1.0\n",
            "line 2, column 10: learner.eta_mu = -1.0: must be finite and >= 0",
        ),
        (
            "trials = 10\n[robot]\nwheelbase = 5.1\n",
            "line 3, column 1: robot.wheelbase: unknown field `wheelbase`",
        ),
        (
            "[rewards]\nswap = \"later\"\n",
            "line 2, column 8: rewards.swap: unknown swap `later`",
        ),
        (
            "conditions = [\"reinforce\"]\n[condition.reinforce]\neta_mu = -1.0\n",
            "line 3, column 10: condition.reinforce.eta_mu = -1.0: must be finite and >= 0",
        ),
        (
            "[condition.srv]\neta = 0.1\n",
            "line 2, column 1: condition.srv.eta: unknown field `eta`",
        ),
        (
            "[rewards]\nswap = 0\n",
            "line 2, column 8: rewards.swap = 0: the first swapped trial (0-based) must be in 1..=3999 for a lifetime of 4000 trials",
        ),
    ] {
        let file = dir.path().join("bad.toml");
        std::fs::write(&file, text).unwrap();
        assert_refused(
            &[
                "reproduce",
                "--config",
                file.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ],
            expected,
        );
        assert!(!out.exists(), "nothing was written for {text:?}");
    }
    assert_refused(
        &[
            "reproduce",
            "--config",
            dir.path().join("missing.toml").to_str().unwrap(),
        ],
        "cannot read",
    );
    // An endless file is refused by its size, not read until memory runs out.
    assert_refused(
        &["reproduce", "--config", "/dev/zero"],
        "/dev/zero is larger than 1048576 bytes",
    );
    assert_refused(&["inspect", "/dev/zero"], "/dev/zero is larger than");
    assert_refused(
        &[
            "reproduce",
            "--set",
            "learner.eta=0.3",
            "--out",
            out.to_str().unwrap(),
        ],
        "--set learner.eta=0.3: unknown key `learner.eta`",
    );
    assert_refused(
        &[
            "reproduce",
            "--set",
            "condition.reinforce.eta_mu=-0.5",
            "--out",
            out.to_str().unwrap(),
        ],
        "--set condition.reinforce.eta_mu=-0.5: condition.reinforce.eta_mu = -0.5: must be finite and >= 0",
    );
    assert_refused(
        &[
            "reproduce",
            "--set",
            "condition.reinforce.eta=0.3",
            "--out",
            out.to_str().unwrap(),
        ],
        "--set condition.reinforce.eta=0.3: condition.reinforce.eta: unknown field `eta`, expected one of `eta_mu`",
    );
    assert_refused(
        &[
            "reproduce",
            "--set",
            "learner.eta_mu",
            "--out",
            out.to_str().unwrap(),
        ],
        "give KEY=VALUE",
    );
}

#[test]
fn a_tiny_diagnose_writes_its_data_and_three_figures() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("dynamics");
    let output = sim_host(&[
        "diagnose",
        "--lifetimes",
        "2",
        "--trials",
        "30",
        "--seed",
        "3",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(
        output.status.success(),
        "{}",
        String::from_utf8_lossy(&output.stderr)
    );
    for file in ssrl_lab::dynamics_figures::FILES {
        assert_png_has_content(&out.join(file));
    }
    let csv = std::fs::read_to_string(out.join("dynamics.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 2 * 30);
    // Only the outputs and their list: no temporary file is left beside them.
    let mut names: Vec<String> = std::fs::read_dir(&out)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    let mut expected = vec![
        ssrl_lab::output::MANIFEST.to_string(),
        "dynamics.csv".to_string(),
        "dynamics.json".to_string(),
    ];
    expected.extend(ssrl_lab::dynamics_figures::FILES.map(String::from));
    expected.sort();
    assert_eq!(names, expected);
}

#[test]
fn fil_refuses_a_missing_qemu_and_a_bad_elf_before_building_anything() {
    let dir = tempfile::tempdir().unwrap();
    let text = dir.path().join("notes.txt");
    std::fs::write(&text, "not firmware, but long enough for an ELF header\n").unwrap();
    let tiny = dir.path().join("tiny.bin");
    std::fs::write(&tiny, b"\x7fE").unwrap();
    let out = dir.path().join("fil");
    let out = out.to_str().unwrap();
    // `--qemu /bin/sh`: a program that exists, so the ELF is what is refused whether or
    // not this machine has QEMU.
    for (args, expected) in [
        (
            vec!["--qemu", "/bin/sh", "--elf", "/nonexistent/fil.elf"],
            "the firmware ELF /nonexistent/fil.elf does not exist",
        ),
        (
            vec!["--qemu", "/bin/sh", "--elf", text.to_str().unwrap()],
            "notes.txt is not an ELF file (it does not start with 0x7f 'E' 'L' 'F')",
        ),
        (
            vec!["--qemu", "/bin/sh", "--elf", tiny.to_str().unwrap()],
            "tiny.bin is not an ELF file (shorter than an ELF header)",
        ),
        (
            vec!["--qemu", "no-such-qemu-here"],
            "the QEMU program `no-such-qemu-here` is not found on PATH",
        ),
        (
            vec!["--qemu", "/nonexistent/qemu-system-arm"],
            "the QEMU program `/nonexistent/qemu-system-arm` is not found: install",
        ),
    ] {
        let args = [&["fil", "--trials", "2", "--out", out], &args[..]].concat();
        let output = sim_host(&args);
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        assert!(!stderr.contains("Compiling"), "nothing is built: {stderr}");
    }
    assert!(!Path::new(out).exists(), "nothing was written");
}

#[test]
fn verbose_says_where_the_time_went_phase_by_phase_and_nothing_else_changes() {
    let dir = tempfile::tempdir().unwrap();
    let run = |verbose: bool, out: &str| {
        let out = dir.path().join(out);
        let mut args = vec!["reproduce", "--lifetimes", "2", "--trials", "40", "--quiet"];
        args.extend(["--out", out.to_str().unwrap()]);
        if verbose {
            args.push("--verbose");
        }
        let output = sim_host(&args);
        assert!(output.status.success(), "{output:?}");
        (String::from_utf8_lossy(&output.stdout).into_owned(), out)
    };
    let (plain, plain_out) = run(false, "plain");
    let (verbose, verbose_out) = run(true, "verbose");
    assert!(!plain.contains("where the time went"), "{plain}");
    let table: Vec<&str> = verbose
        .lines()
        .skip_while(|l| !l.starts_with("where the time went"))
        .skip(1)
        .take_while(|l| !l.is_empty())
        .collect();
    let phases: Vec<&str> = table
        .iter()
        .map(|l| {
            l.split("  ")
                .map(str::trim)
                .find(|s| !s.is_empty())
                .unwrap()
        })
        .collect();
    assert_eq!(
        phases,
        [
            "simulate",
            "statistics and tables",
            "figures",
            "moving into place"
        ],
        "{verbose}"
    );
    for line in &table {
        // "  name   CPU / wall": two non-negative numbers (CPU may be "-" where the
        // system does not tell).
        let (cpu, wall) = line.rsplit_once(" / ").unwrap();
        let cpu = cpu.split_whitespace().last().unwrap();
        assert!(cpu == "-" || cpu.parse::<f64>().unwrap() >= 0.0, "{line}");
        assert!(wall.trim().parse::<f64>().unwrap() >= 0.0, "{line}");
    }
    for file in ["trials.csv", "summary.json", "experiment.toml"] {
        assert_eq!(
            std::fs::read(plain_out.join(file)).unwrap(),
            std::fs::read(verbose_out.join(file)).unwrap(),
            "{file}"
        );
    }
}
