//! Sweeps: planning (order, names, errors with the sweep file's line), shards that
//! partition the cells, byte-identical aggregates however the cells are split, reruns
//! that skip finished cells and redo partial or stale ones, merges that name the
//! missing cells, and the CLI's plan, Slurm script, progress, bad input and Ctrl-C.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

use sim_host::experiment_file::Source;
use sim_host::sweep::{AGGREGATE_FILES, CELL_JSON, CellStatus, Shard, Sweep};

fn plan(text: &str) -> Result<Sweep, String> {
    let source = Source {
        name: "test-sweep.toml".into(),
        text: text.into(),
    };
    Sweep::plan(source, Path::new(".")).map_err(|e| e.to_string())
}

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

#[test]
fn a_grid_is_planned_in_order_with_every_cell_resolved() {
    let sweep = plan(SMALL).unwrap();
    assert_eq!(sweep.cells.len(), 8);
    assert_eq!(sweep.tasks, 8);
    let names: Vec<&str> = sweep.cells.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(names[0], "0000-eta=0.25,sigma=0.05-1,seed=3");
    assert_eq!(names[1], "0001-eta=0.25,sigma=0.05-1,seed=4");
    assert_eq!(names[2], "0002-eta=0.25,sigma=0.1-0.9,seed=3");
    assert_eq!(names[7], "0007-eta=0.5,sigma=0.1-0.9,seed=4");
    let c = &sweep.cells[6].experiment.spec;
    assert_eq!((c.config.eta_mu, c.config.eta_sigma), (0.5, 0.5));
    assert_eq!((c.config.sigma_min, c.config.sigma_max), (0.1, 0.9));
    assert_eq!((c.lifetimes, c.trials, c.master_seed), (2, 40, 3));
    assert_eq!(c.window, 8, "20 % of the cell's 40 trials");
    assert_eq!(sweep.dimensions[1].labels, ["paper", "narrow"]);
    assert_eq!(sweep.cells[3].point, [0, 1]);
}

#[test]
fn lists_of_cells_and_the_base_seed_work_too() {
    let sweep = plan(
        "tasks = 2\n[set]\ntrials = 20\n[[cell]]\nname = \"paper\"\n[[cell]]\nname = \"fast\"\nlearner.eta_mu = 1.0\n[[cell]]\narena = { side = 150.0 }\n",
    )
    .unwrap();
    let names: Vec<&str> = sweep.cells.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "0000-cell=paper,seed=1",
            "0001-cell=fast,seed=1",
            "0002-cell=cell2,seed=1"
        ]
    );
    assert_eq!(sweep.cells[1].experiment.spec.config.eta_mu, 1.0);
    assert_eq!(sweep.cells[2].experiment.spec.world.arena.side, 150.0);
    assert_eq!(sweep.tasks, 2);
}

#[test]
fn bad_sweep_files_are_refused_with_the_line_before_anything_runs() {
    for (text, expected) in [
        (
            "seed = [1]\n",
            "test-sweep.toml line 1, column 1: seed: unknown field `seed`",
        ),
        (
            "[[axis]]\nkey = \"learner.eta_mu\"\nvalues = [0.5, -1.0]\n",
            "test-sweep.toml line 3 (axis `eta_mu`, value 2): learner.eta_mu = -1.0: must be finite and >= 0",
        ),
        (
            "[[axis]]\nkey = \"learner.etamu\"\nvalues = [0.5]\n",
            "line 3 (axis `etamu`, value 1): unknown key `learner.etamu`",
        ),
        (
            "[set]\nlifetimes = 0\n",
            "test-sweep.toml line 2 (set.lifetimes): lifetimes = 0: must be in 1..=10000",
        ),
        (
            "[[axis]]\nvalues = [1]\n",
            "needs `key = \"...\"` or `keys = [...]`",
        ),
        (
            "[[axis]]\nkey = \"trials\"\nvalues = [10, 20]\nlabels = [\"a\"]\n",
            "has 2 values and 1 labels",
        ),
        ("tasks = 0\n", "tasks must be at least 1"),
        ("seeds = [-1]\n", "line 1"),
        (
            "[[axis]]\nkey = \"arena.lights\"\nvalues = [[0.3, 0.7]]\n",
            "rewards.values",
        ),
    ] {
        let message = plan(text).expect_err(text);
        assert!(message.contains(expected), "{text:?}: {message}");
    }
}

#[test]
fn shards_partition_the_cells() {
    for count in 1..=5 {
        for cell in 0..12 {
            let owners = (0..count)
                .filter(|&index| Shard { index, count }.owns(cell))
                .count();
            assert_eq!(owners, 1, "cell {cell} of {count} shards");
        }
    }
    assert_eq!("2/8".parse::<Shard>(), Ok(Shard { index: 2, count: 8 }));
    for bad in ["8/8", "1/0", "x/2", "3", "-1/2"] {
        assert!(bad.parse::<Shard>().is_err(), "{bad}");
    }
}

#[test]
fn a_slurm_array_task_finds_its_shard() {
    let env = |pairs: &'static [(&'static str, &'static str)]| {
        move |name: &str| {
            pairs
                .iter()
                .find(|(k, _)| *k == name)
                .map(|(_, v)| v.to_string())
        }
    };
    assert_eq!(Shard::from_slurm_env(env(&[])).unwrap(), None);
    let shard = Shard::from_slurm_env(env(&[
        ("SLURM_ARRAY_TASK_ID", "5"),
        ("SLURM_ARRAY_TASK_MIN", "4"),
        ("SLURM_ARRAY_TASK_COUNT", "3"),
        ("SLURM_ARRAY_TASK_STEP", "1"),
    ]))
    .unwrap();
    assert_eq!(shard, Some(Shard { index: 1, count: 3 }));
    for bad in [
        &[("SLURM_ARRAY_TASK_ID", "2")][..],
        &[
            ("SLURM_ARRAY_TASK_ID", "x"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ],
        &[
            ("SLURM_ARRAY_TASK_ID", "4"),
            ("SLURM_ARRAY_TASK_COUNT", "4"),
        ],
        &[
            ("SLURM_ARRAY_TASK_ID", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
            ("SLURM_ARRAY_TASK_STEP", "2"),
        ],
    ] {
        let pairs: &'static [(&'static str, &'static str)] = bad;
        assert!(Shard::from_slurm_env(env(pairs)).is_err(), "{bad:?}");
    }
}

fn run_all(sweep: &Sweep, out: &Path, shard: Option<Shard>, jobs: usize) -> usize {
    let mut ran = 0;
    for cell in sweep
        .cells
        .iter()
        .filter(|c| shard.is_none_or(|s| s.owns(c.index)))
    {
        if matches!(sweep.status(out, cell), CellStatus::Done(_)) {
            continue;
        }
        sweep.run_cell(out, cell, jobs, &|_| {}, &|_| {}).unwrap();
        ran += 1;
    }
    ran
}

#[test]
fn the_aggregate_is_byte_identical_however_the_cells_are_split() {
    let sweep = plan(SMALL).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let (one, split) = (dir.path().join("one"), dir.path().join("split"));
    assert_eq!(run_all(&sweep, &one, None, 2), 8);
    let merged = sweep.merge(&one).unwrap();
    assert!(merged.aggregate.complete && merged.missing.is_empty());
    // Three shards, in an odd order, one thread each, each merged along the way.
    for index in [2, 0, 1] {
        run_all(&sweep, &split, Some(Shard { index, count: 3 }), 1);
        sweep.merge(&split).unwrap();
    }
    assert_eq!(read_aggregate(&one), read_aggregate(&split));
    let csv = std::fs::read_to_string(one.join("aggregate.csv")).unwrap();
    assert!(
        csv.starts_with("eta,sigma,seeds_done,learner_mean,random_mean,difference,ahead,lifetimes,t,df,p,good,moderate,poor\n"),
        "{csv}"
    );
    assert_eq!(csv.lines().count(), 1 + 4, "one row per grid point");
    assert_eq!(
        std::fs::read_to_string(one.join("cells.csv"))
            .unwrap()
            .lines()
            .count(),
        1 + 8
    );
    // Pooled over its two seeds: 2 × 2 lifetimes per point.
    assert!(
        merged
            .aggregate
            .points
            .iter()
            .all(|p| p.lifetimes == 4 && p.seeds_done == 2)
    );
    let md = std::fs::read_to_string(one.join("aggregate.md")).unwrap();
    assert!(md.contains("| 0.5 | narrow |"), "{md}");
    // Two seeds: a per-seed table per point, each cell a row, then mean ± sd.
    assert!(md.contains("Per master seed"), "{md}");
    assert_eq!(md.matches("| mean ± sd (2 seeds) |").count(), 4, "{md}");
    for cell in &merged.aggregate.cells {
        let learner = cell.means.iter().find(|m| m.0 == "learner").unwrap().1;
        let row = format!("| {} | {learner:.3} |", cell.seed);
        assert!(md.contains(&row), "{row} in {md}");
    }
    assert!(one.join("timing.json").is_file());
}

#[test]
fn a_rerun_skips_finished_cells_and_redoes_partial_and_stale_ones() {
    let sweep = plan(SMALL).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    assert_eq!(run_all(&sweep, out, None, 2), 8);
    sweep.merge(out).unwrap();
    let before = read_aggregate(out);
    assert_eq!(run_all(&sweep, out, None, 2), 0, "everything was finished");

    // A cell killed before its record was written, with a staging folder left behind.
    let partial = sweep.cell_dir(out, &sweep.cells[1]);
    std::fs::remove_file(partial.join(CELL_JSON)).unwrap();
    std::fs::create_dir(partial.join(".sim-host-staging-999999")).unwrap();
    assert_eq!(sweep.status(out, &sweep.cells[1]), CellStatus::Partial);
    // A cell made by another sweep file (its experiment differs).
    let stale = sweep.cell_dir(out, &sweep.cells[5]);
    let toml = std::fs::read_to_string(stale.join("experiment.toml")).unwrap();
    std::fs::write(
        stale.join("experiment.toml"),
        toml.replace("trials = 40", "trials = 41"),
    )
    .unwrap();
    assert_eq!(sweep.status(out, &sweep.cells[5]), CellStatus::Stale);

    let merged = sweep.merge(out).unwrap();
    let missing: Vec<(&str, &str)> = merged
        .missing
        .iter()
        .map(|m| (m.cell.as_str(), m.status))
        .collect();
    assert_eq!(
        missing,
        [
            ("0001-eta=0.25,sigma=0.05-1,seed=4", "partial"),
            ("0005-eta=0.5,sigma=0.05-1,seed=4", "stale")
        ]
    );
    assert!(!merged.aggregate.complete);
    let md = std::fs::read_to_string(out.join("aggregate.md")).unwrap();
    assert!(
        md.contains("2 of 8 cells missing: 0001-eta=0.25,sigma=0.05-1,seed=4 (partial)"),
        "{md}"
    );

    assert_eq!(
        run_all(&sweep, out, None, 1),
        2,
        "only the two unfinished cells"
    );
    assert!(!partial.join(".sim-host-staging-999999").exists());
    sweep.merge(out).unwrap();
    assert_eq!(read_aggregate(out), before);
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
        "--shard slurm --jobs \"${SLURM_CPUS_PER_TASK:-1}\"\n",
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
    for (args, expected) in [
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
    assert!(!dir.path().join("sweeps").exists(), "nothing was written");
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
