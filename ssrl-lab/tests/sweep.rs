//! Sweeps: planning (order, names, errors with the sweep file's line), shards that
//! partition the cells, byte-identical aggregates however the cells are split, reruns
//! that skip finished cells and redo partial or stale ones, merges that name the
//! missing cells. The CLI's plan, Slurm script, progress, bad input and Ctrl-C are
//! tested in `sim-host/tests/sweep.rs`.

use std::path::Path;

use ssrl_lab::experiment_file::Source;
use ssrl_lab::sweep::{AGGREGATE_FILES, CELL_JSON, CellStatus, Shard, Sweep};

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

/// Issue 21, item 5: what would make two cells the same run is refused, naming the
/// later value's line and the earlier one's.
#[test]
fn duplicate_seeds_values_cells_and_axis_names_are_refused_with_their_lines() {
    for (text, expected) in [
        (
            "seeds = [3,\n 4,\n 3]\n",
            "test-sweep.toml line 3 (seeds): seed 3 is given twice (also test-sweep.toml line 1 (seeds))",
        ),
        (
            "[[axis]]\nkey = \"learner.eta_mu\"\nvalues = [\n  0.25,\n  0.5,\n  0.50,\n]\n",
            "test-sweep.toml line 6 (axis `eta_mu`, value 3): `0.5` makes the same cells as test-sweep.toml line 5 (axis `eta_mu`, value 2) (`0.5`)",
        ),
        // Equal once resolved: an integer and a float of a float key.
        (
            "[[axis]]\nname = \"eta\"\nkey = \"learner.eta_mu\"\nvalues = [1, 1.0]\n",
            "(axis `eta`, value 2): `1` makes the same cells as",
        ),
        // Different labels do not make different experiments.
        (
            "[[axis]]\nkey = \"trials\"\nvalues = [20, 20]\nlabels = [\"a\", \"b\"]\n",
            "(axis `trials`, value 2): `20` makes the same cells",
        ),
        (
            "[[cell]]\nname = \"a\"\ntrials = 20\n[[cell]]\nname = \"b\"\ntrials = 20\n",
            "test-sweep.toml line 4 ([[cell]] b): `b` makes the same cells as test-sweep.toml line 1 ([[cell]] a)",
        ),
        (
            "[[axis]]\nkey = \"learner.eta_mu\"\nvalues = [0.2]\n[[axis]]\nkey = \"condition.reinforce.eta_mu\"\nvalues = [0.3]\n",
            "test-sweep.toml line 4, column 1: axis name `eta_mu` is already used",
        ),
        (
            "[[axis]]\nname = \"seed\"\nkey = \"trials\"\nvalues = [20]\n",
            "axis name `seed` is already used",
        ),
        (
            "[[axis]]\nkey = \"trials\"\nvalues = [20, 30]\nlabels = [\"x\", \"x\"]\n",
            "test-sweep.toml line 3 (axis `trials`, value 2): label `x` is also that of test-sweep.toml line 3 (axis `trials`, value 1)",
        ),
    ] {
        let message = plan(text).expect_err(text);
        assert!(message.contains(expected), "{text:?}: {message}");
    }
    // The repository's sweeps have no such collisions.
    for file in [
        "baselines-search.toml",
        "fn3-sensitivity.toml",
        "seeds.toml",
        "smoke-sweep.toml",
        "variants-window.toml",
    ] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../experiments")
            .join(file);
        if let Err(e) = Sweep::load(&path) {
            panic!("{file}: {e}");
        }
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
    // The same whole array 4-6, its end given too.
    let shard = Shard::from_slurm_env(env(&[
        ("SLURM_ARRAY_TASK_ID", "6"),
        ("SLURM_ARRAY_TASK_MIN", "4"),
        ("SLURM_ARRAY_TASK_MAX", "6"),
        ("SLURM_ARRAY_TASK_COUNT", "3"),
    ]))
    .unwrap();
    assert_eq!(shard, Some(Shard { index: 2, count: 3 }));
    let message = Shard::from_slurm_env(env(&[
        ("SLURM_ARRAY_TASK_ID", "3"),
        ("SLURM_ARRAY_TASK_MIN", "3"),
        ("SLURM_ARRAY_TASK_MAX", "6"),
        ("SLURM_ARRAY_TASK_COUNT", "2"),
    ]))
    .unwrap_err()
    .to_string();
    assert!(
        message.contains("array tasks 3..=6 are 2 tasks, not a whole array")
            && message.contains("give --shard 3/N"),
        "{message}"
    );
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
        // A part of an array resubmitted (--array=3,6): which shard of how many?
        &[
            ("SLURM_ARRAY_TASK_ID", "6"),
            ("SLURM_ARRAY_TASK_MIN", "3"),
            ("SLURM_ARRAY_TASK_MAX", "6"),
            ("SLURM_ARRAY_TASK_COUNT", "2"),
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

#[test]
fn a_finished_cell_whose_file_was_damaged_is_run_again_and_says_why() {
    let sweep = plan(SMALL).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    assert_eq!(run_all(&sweep, out, None, 2), 8);
    sweep.merge(out).unwrap();
    let before = read_aggregate(out);
    // The record lists every file but itself, with its length and digest.
    let CellStatus::Done(record) = sweep.status(out, &sweep.cells[0]) else {
        panic!("cell 0 is finished");
    };
    let names: Vec<&str> = record.files.iter().map(|f| f.name.as_str()).collect();
    assert_eq!(names, ["experiment.toml", "summary.json"]);
    assert!(
        record
            .files
            .iter()
            .all(|f| f.sha256.len() == 64 && f.bytes > 0)
    );

    let summary = |cell: usize| sweep.cell_dir(out, &sweep.cells[cell]).join("summary.json");
    // Truncated by one byte.
    let bytes = std::fs::read(summary(2)).unwrap();
    std::fs::write(summary(2), &bytes[..bytes.len() - 1]).unwrap();
    let truncated = format!(
        "summary.json has {} bytes, {} were written",
        bytes.len() - 1,
        bytes.len()
    );
    assert_eq!(
        sweep.status(out, &sweep.cells[2]),
        CellStatus::Damaged(truncated)
    );
    // Edited in place, the same length: one digit changed.
    let mut bytes = std::fs::read(summary(3)).unwrap();
    let digit = bytes.iter().position(|b| b.is_ascii_digit()).unwrap();
    bytes[digit] = if bytes[digit] == b'9' {
        b'8'
    } else {
        bytes[digit] + 1
    };
    std::fs::write(summary(3), &bytes).unwrap();
    assert_eq!(
        sweep.status(out, &sweep.cells[3]),
        CellStatus::Damaged("summary.json is not the file written (SHA-256 differs)".into())
    );
    // Removed: not finished at all.
    std::fs::remove_file(summary(4)).unwrap();
    assert_eq!(sweep.status(out, &sweep.cells[4]), CellStatus::Partial);
    // A record from before the digests (no `files`) is no finished cell's either.
    let json = sweep.cell_dir(out, &sweep.cells[6]).join("cell.json");
    let mut old: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&json).unwrap()).unwrap();
    old.as_object_mut().unwrap().remove("files");
    std::fs::write(&json, serde_json::to_string(&old).unwrap()).unwrap();
    assert_eq!(sweep.status(out, &sweep.cells[6]), CellStatus::Partial);

    assert_eq!(
        run_all(&sweep, out, None, 1),
        4,
        "only the four damaged cells"
    );
    assert!(
        sweep
            .cells
            .iter()
            .all(|c| matches!(sweep.status(out, c), CellStatus::Done(_)))
    );
    sweep.merge(out).unwrap();
    assert_eq!(read_aggregate(out), before);
}

/// Labels and names that CSV must quote: a comma, a quote, a line break, a carriage
/// return. 2 list cells × 2 axis values, one seed, tiny lifetimes.
const QUOTED: &str = r#"
[set]
lifetimes = 2
trials = 20
[[cell]]
name = "plain"
[[cell]]
name = "with,comma"
# A different experiment: two list cells alike are refused.
trials = 24
[[axis]]
name = "eta, both"
keys = ["learner.eta_mu", "learner.eta_sigma"]
values = [0.25, 0.5]
labels = ["say \"hi\"", "two\nlines\r"]
"#;

#[test]
fn tables_quote_commas_quotes_and_line_breaks_and_read_back_as_written() {
    let sweep = plan(QUOTED).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path();
    assert_eq!(run_all(&sweep, out, None, 2), 4);
    sweep.merge(out).unwrap();
    let cells = std::fs::read_to_string(out.join("cells.csv")).unwrap();
    assert!(
        cells.starts_with("cell,cell,\"eta, both\",seed,learner_mean,random_mean,")
            && cells.contains("\n\"0002-cell=with,comma,eta,_both=0.25,seed=1\",\"with,comma\",\"say \"\"hi\"\"\",1,")
            && cells.contains(",plain,\"two\nlines\r\",1,"),
        "{cells}"
    );
    let points = std::fs::read_to_string(out.join("aggregate.csv")).unwrap();
    assert!(
        points.starts_with("cell,\"eta, both\",seeds_done,")
            && points.contains("\n\"with,comma\",\"say \"\"hi\"\"\",1,"),
        "{points}"
    );
    // Read back by a CSV reader, every field is the one written.
    let read = |name: &str| -> (Vec<String>, Vec<Vec<String>>) {
        let mut reader = csv::Reader::from_path(out.join(name)).unwrap();
        let header = reader.headers().unwrap().iter().map(String::from).collect();
        let rows = reader
            .records()
            .map(|r| r.unwrap().iter().map(String::from).collect())
            .collect();
        (header, rows)
    };
    let (header, rows) = read("cells.csv");
    assert_eq!(header[..4], ["cell", "cell", "eta, both", "seed"]);
    let labels: Vec<[&str; 3]> = rows
        .iter()
        .map(|r| [r[0].as_str(), r[1].as_str(), r[2].as_str()])
        .collect();
    assert_eq!(
        labels,
        [
            [
                "0000-cell=plain,eta,_both=0.25,seed=1",
                "plain",
                "say \"hi\""
            ],
            [
                "0001-cell=plain,eta,_both=0.5,seed=1",
                "plain",
                "two\nlines\r"
            ],
            [
                "0002-cell=with,comma,eta,_both=0.25,seed=1",
                "with,comma",
                "say \"hi\""
            ],
            [
                "0003-cell=with,comma,eta,_both=0.5,seed=1",
                "with,comma",
                "two\nlines\r"
            ],
        ]
    );
    assert!(rows.iter().all(|r| r.len() == header.len()));
    let (header, rows) = read("aggregate.csv");
    assert_eq!(header[..3], ["cell", "eta, both", "seeds_done"]);
    assert_eq!(rows.len(), 4);
    assert_eq!(
        (rows[3][0].as_str(), rows[3][1].as_str()),
        ("with,comma", "two\nlines\r")
    );
}

#[test]
fn a_cell_records_its_cpu_time_and_host() {
    use ssrl_lab::sweep::{hostname, process_cpu_seconds};
    let before = process_cpu_seconds().expect("the process's CPU time");
    let sweep = plan(QUOTED).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let record = sweep
        .run_cell(dir.path(), &sweep.cells[0], 1, &|_| {}, &|_| {})
        .unwrap();
    let after = process_cpu_seconds().expect("the process's CPU time");
    assert!(after >= before && after > 0.0, "{before} then {after}");
    let cpu = record.timing.cpu_seconds.expect("measured on this system");
    assert!(cpu > 0.0, "a cell that simulated used CPU time: {cpu}");
    assert!(!hostname().is_empty());
    assert_eq!(record.timing.host, hostname());
}
