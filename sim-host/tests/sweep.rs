//! The sweep CLI: plan, Slurm script, progress, bad input and Ctrl-C (the library's
//! sweeps are tested in `ssrl-lab/tests/sweep.rs`).

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use ssrl_lab::sweep::{AGGREGATE_FILES, CELL_JSON, Sweep};

/// 2 η × 2 σ bounds × 2 seeds on tiny lifetimes: 8 cells in well under a second.
const SMALL: &str = r#"
seeds = [3, 4]
[set]
lifetimes = 2
trials = 40
[[axis]]
name = "eta"
keys = ["learner.eta_mu", "learner.eta_sigma"]
values = [0.25, 0.5]
[[axis]]
name = "sigma"
keys = ["learner.sigma_min", "learner.sigma_max"]
values = [[0.05, 1.0], [0.1, 0.9]]
labels = ["paper", "narrow"]
"#;

fn read_aggregate(out: &Path) -> Vec<(String, Vec<u8>)> {
    AGGREGATE_FILES
        .iter()
        .map(|f| (f.to_string(), std::fs::read(out.join(f)).unwrap()))
        .collect()
}

fn sim_host(args: &[&str], dir: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sim-host"))
        .args(args)
        .current_dir(dir)
        .env("SIM_HOST_LOG_EVERY_SECS", "0")
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .expect("the binary runs")
}

fn write_sweep(dir: &Path, text: &str) -> PathBuf {
    let path = dir.join("small.toml");
    std::fs::write(&path, text).unwrap();
    path
}

#[test]
fn the_cli_plans_runs_merges_and_writes_a_slurm_script() {
    let dir = tempfile::tempdir().unwrap();
    let config = write_sweep(dir.path(), SMALL);
    let config = config.to_str().unwrap();
    let out = dir.path().join("out");
    let out = out.to_str().unwrap();

    let count = sim_host(
        &["sweep", "plan", "--config", config, "--count"],
        dir.path(),
    );
    assert_eq!(String::from_utf8_lossy(&count.stdout), "8\n");
    let planned = sim_host(
        &["sweep", "plan", "--config", config, "--out", out],
        dir.path(),
    );
    let text = String::from_utf8_lossy(&planned.stdout);
    assert!(
        text.contains("8 cells = 2 (eta) x 2 (sigma) x 2 seeds; 8 tasks"),
        "{text}"
    );
    assert!(text.contains("8 cells: 8 missing"), "{text}");

    // Shard 1 of 2, in a log: progress lines, one line per cell, no aggregate yet.
    let shard = sim_host(
        &[
            "sweep", "--config", config, "--out", out, "--shard", "1/2", "--jobs", "1",
        ],
        dir.path(),
    );
    let log = String::from_utf8_lossy(&shard.stderr);
    assert!(shard.status.success(), "{log}");
    assert!(log.contains("shard 1/2 runs 4 of 8 cells"), "{log}");
    assert!(
        log.contains("progress: ") && log.contains(" / 160 trials"),
        "{log}"
    );
    assert!(
        log.contains("cell 0001-eta=0.25,sigma=0.05-1,seed=4 (1 of 4): done in"),
        "{log}"
    );
    assert!(!Path::new(out).join("aggregate.json").exists());
    let planned = sim_host(
        &["sweep", "plan", "--config", config, "--out", out],
        dir.path(),
    );
    assert!(String::from_utf8_lossy(&planned.stdout).contains("8 cells: 4 done, 4 missing"));

    // Merge names the missing cells and still writes the aggregate.
    let merge = sim_host(
        &["sweep", "merge", "--config", config, "--out", out],
        dir.path(),
    );
    assert!(merge.status.success());
    let err = String::from_utf8_lossy(&merge.stderr);
    assert!(
        err.contains(
            "incomplete: 4 of 8 cells missing: 0000-eta=0.25,sigma=0.05-1,seed=3 (missing)"
        ),
        "{err}"
    );
    let json: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(Path::new(out).join("aggregate.json")).unwrap(),
    )
    .unwrap();
    assert_eq!(json["complete"], false);
    assert_eq!(json["missing"].as_array().unwrap().len(), 4);

    // The rest, all in one go: the finished shard is skipped, the aggregate is complete.
    let rest = sim_host(&["sweep", "--config", config, "--out", out], dir.path());
    let log = String::from_utf8_lossy(&rest.stderr);
    assert!(rest.status.success(), "{log}");
    assert_eq!(log.matches("finished before, skipped").count(), 4, "{log}");
    assert!(String::from_utf8_lossy(&rest.stdout).contains("8 of 8 cells in the aggregate"));

    // A finished cell's summary cut short: the next run says so and runs it again.
    let cut = Path::new(out).join("cells/0000-eta=0.25,sigma=0.05-1,seed=3/summary.json");
    let bytes = std::fs::read(&cut).unwrap();
    std::fs::write(&cut, &bytes[..10]).unwrap();
    let again = sim_host(&["sweep", "--config", config, "--out", out], dir.path());
    let log = String::from_utf8_lossy(&again.stderr);
    assert!(again.status.success(), "{log}");
    assert!(
        log.contains(&format!(
            "cell 0000-eta=0.25,sigma=0.05-1,seed=3 (1 of 8): damaged (summary.json has 10 bytes, {} were written), redoing it",
            bytes.len()
        )),
        "{log}"
    );
    assert_eq!(log.matches("finished before, skipped").count(), 7, "{log}");
    assert_eq!(std::fs::read(&cut).unwrap(), bytes);

    let slurm = sim_host(
        &[
            "sweep", "slurm", "--config", config, "--out", out, "--tasks", "3",
        ],
        dir.path(),
    );
    assert!(
        slurm.status.success(),
        "{}",
        String::from_utf8_lossy(&slurm.stderr)
    );
    let script = std::fs::read_to_string(Path::new(out).join("slurm/sweep.sbatch")).unwrap();
    for line in [
        "#SBATCH --array=0-2\n",
        "#SBATCH --cpus-per-task=1\n",
        "--shard \"${SLURM_ARRAY_TASK_ID}/3\" --jobs \"${SLURM_CPUS_PER_TASK:-1}\"\n",
    ] {
        assert!(script.contains(line), "{line}: {script}");
    }
    assert!(
        script.contains(&format!("--config {config} --out {out}")),
        "{script}"
    );
    assert!(Path::new(out).join("slurm/logs").is_dir());
    let merge = std::fs::read_to_string(Path::new(out).join("slurm/merge.sbatch")).unwrap();
    assert!(
        merge.contains(&format!("sweep merge --config {config} --out {out}")),
        "{merge}"
    );
}

#[test]
fn bad_sweep_arguments_are_refused_with_status_2() {
    let dir = tempfile::tempdir().unwrap();
    let config = write_sweep(dir.path(), SMALL);
    let config = config.to_str().unwrap();
    let duplicate = dir.path().join("duplicate.toml");
    std::fs::write(&duplicate, "seeds = [1, 2, 1]\n[set]\ntrials = 20\n").unwrap();
    let duplicate = duplicate.to_str().unwrap();
    let no_seeds = dir.path().join("no-seeds.toml");
    std::fs::write(&no_seeds, "seeds = []\n").unwrap();
    let no_seeds = no_seeds.to_str().unwrap();
    for (args, expected) in [
        (
            vec!["sweep", "plan", "--config", no_seeds],
            "no-seeds.toml line 1, column 9: seeds = [] runs nothing",
        ),
        (
            vec!["sweep", "plan", "--config", duplicate],
            "duplicate.toml line 1 (seeds): seed 1 is given twice",
        ),
        (
            vec!["sweep", "plan", "--config", "/dev/zero"],
            "/dev/zero is larger than 1048576 bytes",
        ),
        (
            vec!["sweep", "--config", config, "--shard", "2/2"],
            "is not a shard",
        ),
        (
            vec!["sweep", "--config", config, "--shard", "slurm"],
            "SLURM_ARRAY_TASK_ID is not set",
        ),
        (vec!["sweep"], "--config"),
        (
            vec!["sweep", "plan", "--config", "missing.toml"],
            "cannot read missing.toml",
        ),
    ] {
        let output = sim_host(&args, dir.path());
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(2), "{args:?}: {stderr}");
        assert!(stderr.contains(expected), "{args:?}: {stderr}");
        assert!(!stderr.contains("panicked"), "{args:?}: {stderr}");
    }
    assert!(!dir.path().join("out").exists(), "nothing was written");
}

#[test]
fn an_interrupted_sweep_leaves_no_cell_that_looks_finished_and_a_rerun_completes_it() {
    // A quick cell, then one long enough to be caught mid-run (2 × 30 × 600 trials).
    let text = "seeds = [1]\n[[cell]]\nname = \"quick\"\ntrials = 20\nlifetimes = 2\n[[cell]]\nname = \"long\"\ntrials = 600\n";
    for signal in ["-INT", "-TERM"] {
        let dir = tempfile::tempdir().unwrap();
        let config = write_sweep(dir.path(), text);
        let out = dir.path().join("out");
        let sweep = Sweep::load(&config).unwrap();
        let child = Command::new(env!("CARGO_BIN_EXE_sim-host"))
            .args(["sweep", "--quiet", "--config"])
            .arg(&config)
            .arg("--out")
            .arg(&out)
            .current_dir(dir.path())
            .env_remove("SLURM_ARRAY_TASK_ID")
            .stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let (quick, long) = (
            sweep.cell_dir(&out, &sweep.cells[0]),
            sweep.cell_dir(&out, &sweep.cells[1]),
        );
        let staging = long.join(format!(".sim-host-staging-{}", child.id()));
        let deadline = std::time::Instant::now() + std::time::Duration::from_secs(60);
        while !staging.exists() {
            assert!(
                std::time::Instant::now() < deadline,
                "the long cell never started"
            );
            std::thread::sleep(std::time::Duration::from_millis(10));
        }
        let sent = Command::new("kill")
            .args([signal, &child.id().to_string()])
            .status()
            .unwrap();
        assert!(sent.success());
        let output = child.wait_with_output().unwrap();
        let stderr = String::from_utf8_lossy(&output.stderr);
        assert_eq!(output.status.code(), Some(130), "{signal}: {stderr}");
        assert!(stderr.contains("interrupted"), "{signal}: {stderr}");
        assert_eq!(
            sweep.status(&out, &sweep.cells[0]).word(),
            "done",
            "{signal}"
        );
        assert!(quick.join(CELL_JSON).is_file());
        assert_ne!(
            sweep.status(&out, &sweep.cells[1]).word(),
            "done",
            "{signal}"
        );
        assert!(
            !long.join(CELL_JSON).exists() && !staging.exists(),
            "{signal}"
        );
        let hidden: Vec<_> = std::fs::read_dir(&long)
            .map(|d| d.flatten().map(|e| e.file_name()).collect())
            .unwrap_or_default();
        assert!(
            hidden.is_empty(),
            "{signal}: left in the long cell: {hidden:?}"
        );
        assert!(
            !out.join("aggregate.json").exists(),
            "{signal}: no aggregate"
        );
        if signal == "-INT" {
            let rerun = sim_host(
                &[
                    "sweep",
                    "--quiet",
                    "--config",
                    config.to_str().unwrap(),
                    "--out",
                    out.to_str().unwrap(),
                ],
                dir.path(),
            );
            let log = String::from_utf8_lossy(&rerun.stderr);
            assert!(rerun.status.success(), "{log}");
            assert_eq!(log.matches("finished before, skipped").count(), 1, "{log}");
            let clean = dir.path().join("clean");
            let fresh = sim_host(
                &[
                    "sweep",
                    "--quiet",
                    "--config",
                    config.to_str().unwrap(),
                    "--out",
                    clean.to_str().unwrap(),
                ],
                dir.path(),
            );
            assert!(fresh.status.success());
            assert_eq!(read_aggregate(&out), read_aggregate(&clean));
        }
    }
}
