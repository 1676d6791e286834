//! The proof that a sweep outgrows one machine with identical results: the smoke
//! sweep (experiments/smoke-sweep.toml, 4 cells) submitted to a real Slurm as a job
//! array of 4 tasks, merged, and compared byte for byte with the same sweep run
//! locally in one process.
//!
//! Needs a running Slurm (`sudo sim-host/slurm/up.sh` starts a single-node one;
//! `export SLURM_CONF=/tmp/ssrl-slurm/slurm.conf`). Without one the test skips,
//! saying so, unless `SSRL_REQUIRE_SLURM=1` (set by `.ci/run`), when it fails.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use ssrl_lab::sweep::AGGREGATE_FILES;

const START: &str = "start a single-node Slurm with `sudo sim-host/slurm/up.sh`, then `export SLURM_CONF=/tmp/ssrl-slurm/slurm.conf`";

/// Why Slurm cannot run a job here, if it cannot.
fn slurm_unavailable() -> Option<String> {
    let sinfo = match Command::new("sinfo").args(["-h", "-o", "%T"]).output() {
        Ok(o) => o,
        Err(e) => {
            return Some(format!(
                "`sinfo` does not run ({e}): Slurm's client is not installed"
            ));
        }
    };
    let states = String::from_utf8_lossy(&sinfo.stdout);
    if !sinfo.status.success() {
        return Some(format!(
            "`sinfo` fails (no slurmctld?): {}",
            String::from_utf8_lossy(&sinfo.stderr).trim()
        ));
    }
    let usable = ["idle", "mixed", "allocated", "completing"];
    if !states
        .lines()
        .any(|s| usable.iter().any(|u| s.trim().starts_with(u)))
    {
        return Some(format!(
            "no Slurm node is up (sinfo says: {})",
            states.trim()
        ));
    }
    None
}

fn sim_host(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_sim-host"))
        .args(args)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .output()
        .expect("the binary runs")
}

fn assert_ok(output: &Output, what: &str) {
    assert!(
        output.status.success(),
        "{what}: {:?}\nstdout: {}\nstderr: {}",
        output.status,
        String::from_utf8_lossy(&output.stdout),
        String::from_utf8_lossy(&output.stderr)
    );
}

fn smoke_sweep() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments/smoke-sweep.toml")
}

#[test]
fn a_slurm_job_array_gives_the_aggregate_of_a_local_run_byte_for_byte() {
    let required = std::env::var("SSRL_REQUIRE_SLURM").is_ok_and(|v| v == "1");
    if let Some(why) = slurm_unavailable() {
        assert!(!required, "SSRL_REQUIRE_SLURM=1 but {why}; {START}");
        // Straight to stderr, past libtest's capture, so the skip shows in a normal run.
        let _ = writeln!(
            std::io::stderr(),
            "a_slurm_job_array_gives_the_aggregate_of_a_local_run_byte_for_byte: skipped: {why}. To run it, {START} (SSRL_REQUIRE_SLURM=1 makes it fail instead of skipping)"
        );
        return;
    }
    let dir = tempfile::tempdir().unwrap();
    let config = smoke_sweep();
    let config = config.to_str().unwrap();
    let local = dir.path().join("local");
    // A space and a percent sign in the output folder: quoted in the script's #SBATCH
    // lines and its commands, the percent sign not taken for Slurm's %a.
    let batch = dir.path().join("slurm out 100%");

    assert_ok(
        &sim_host(&[
            "sweep",
            "--quiet",
            "--config",
            config,
            "--out",
            local.to_str().unwrap(),
        ]),
        "the local run",
    );
    assert_ok(
        &sim_host(&[
            "sweep",
            "slurm",
            "--config",
            config,
            "--out",
            batch.to_str().unwrap(),
        ]),
        "sweep slurm",
    );
    let script = batch.join("slurm/sweep.sbatch");
    assert!(
        std::fs::read_to_string(&script)
            .unwrap()
            .contains("#SBATCH --array=0-3\n")
    );
    // Blocks until every array task ended; its status is the worst of theirs. A Slurm
    // that accepts the job but never runs it is cut off after 10 minutes.
    let submit = |options: &[&str]| {
        let submitted = Command::new("timeout")
            .args(["600", "sbatch", "--wait", "--quiet"])
            .args(options)
            .arg(&script)
            .output()
            .expect("sbatch runs");
        assert_ok(&submitted, &format!("sbatch --wait {options:?}"));
    };
    let task_log = |task: usize| {
        std::fs::read_to_string(batch.join(format!("slurm/logs/task-{task}.log")))
            .unwrap_or_else(|e| panic!("task {task} wrote no log: {e}"))
    };
    let merge = |what: &str| {
        assert_ok(
            &sim_host(&[
                "sweep",
                "merge",
                "--config",
                config,
                "--out",
                batch.to_str().unwrap(),
            ]),
            what,
        )
    };
    submit(&[]);
    for task in 0..4 {
        let log = task_log(task);
        assert!(
            log.contains(&format!("shard {task}/4 runs 1 of 4 cells")) && log.contains("done in"),
            "task {task}: {log}"
        );
    }
    merge("sweep merge");
    let same_as_local = |what: &str| {
        for file in AGGREGATE_FILES {
            assert_eq!(
                std::fs::read(local.join(file)).unwrap(),
                std::fs::read(batch.join(file)).unwrap(),
                "{file} differs between the local run and the Slurm array ({what})"
            );
        }
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(batch.join("aggregate.json")).unwrap())
                .unwrap();
        assert_eq!(json["complete"], true, "{what}");
        assert_eq!(json["cells_done"], 4, "{what}");
    };
    same_as_local("the whole array");

    // Two tasks' cells lost, the two tasks resubmitted as a user would: task IDs 1
    // and 3 of the same script run cells 1 and 3, nothing else.
    let cells = batch.join("cells");
    let mut lost = Vec::new();
    for entry in std::fs::read_dir(&cells).unwrap() {
        let name = entry.unwrap().file_name().to_string_lossy().into_owned();
        if name.starts_with("0001-") || name.starts_with("0003-") {
            std::fs::remove_dir_all(cells.join(&name)).unwrap();
            lost.push(name);
        }
    }
    assert_eq!(lost.len(), 2, "{lost:?}");
    submit(&["--array=1,3"]);
    for task in [1, 3] {
        let log = task_log(task);
        assert!(
            log.contains(&format!("shard {task}/4 runs 1 of 4 cells"))
                && log.contains(&format!("cell 000{task}-"))
                && log.contains("running"),
            "task {task}: {log}"
        );
    }
    assert!(
        lost.iter()
            .all(|name| cells.join(name).join("cell.json").is_file())
    );
    merge("sweep merge after the resubmission");
    same_as_local("tasks 1 and 3 resubmitted");
}
