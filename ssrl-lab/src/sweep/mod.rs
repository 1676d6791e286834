//! Sweeps: one experiment run over a grid (or a list) of values of any of its keys,
//! times seeds, on one machine or as a batch scheduler's job array, with identical
//! results.
//!
//! Design goals:
//! - **Declarative.** A sweep is a TOML file: a base experiment (an experiment file,
//!   or the built-in paper's), overrides for every cell (`[set]`), axes
//!   (`[[axis]]`, their product is the grid) and/or a list (`[[cell]]`), and seeds.
//!   Every cell's experiment is resolved and checked before anything runs; a bad
//!   value is refused naming the sweep file's line.
//! - **Cells are independent.** Each cell is one experiment with its own results
//!   folder (`cells/NNNN-…/`: `experiment.toml`, `summary.json`, and `cell.json`, the
//!   record the aggregate is built from, written last). A cell's numbers depend on its
//!   experiment alone, so any split of the cells over processes, threads or machines
//!   gives the same bytes.
//! - **Sharded for a scheduler.** Shard `I/N` owns the cells whose index is `I` modulo
//!   `N` (round robin, so neighbouring, similarly expensive cells spread over tasks);
//!   the scripts `sweep slurm` writes give each array task `--shard ID/N` (so any
//!   part of the array, resubmitted, runs its own tasks' cells), and `--shard slurm`
//!   finds the shard of a task of a whole array in `SLURM_ARRAY_TASK_ID` −
//!   `SLURM_ARRAY_TASK_MIN` and `SLURM_ARRAY_TASK_COUNT`. Two shards never write the
//!   same file; only `merge` writes the aggregate.
//! - **Safe to kill and rerun.** A cell's files are staged and moved into place with
//!   `cell.json` last ([`crate::output::Staging`]); a cell is finished only when its
//!   `cell.json` is there, its `experiment.toml` is the one the sweep asks for, and
//!   its other files have the lengths and SHA-256s `cell.json` records. A rerun skips
//!   finished cells and redoes the others (partial, interrupted, made by a different
//!   sweep file, or damaged since); Ctrl-C removes the cell being written.
//! - **Aggregate from whatever exists.** [`Sweep::merge`] reads every finished cell,
//!   names the missing ones, and writes `aggregate.csv` (one row per grid point,
//!   pooled over seeds), `cells.csv` (one row per cell), `aggregate.json`,
//!   `aggregate.md` (the table for a README) and the heat maps of learner − random and
//!   of lifetimes won; `timing.json` (wall time and core-hours, which differ from run
//!   to run) is kept apart, so the aggregate itself is byte-identical however the cells
//!   were run.
//!
//! Its pieces, lowest first: `plan` (the file's text, axes and lists, every cell
//! resolved), `slurm` (the job array's scripts), `record` (a finished cell's
//! `cell.json`), `aggregate` (the merged tables and `timing.json`), `heatmaps` (the
//! two figures); this module holds the sweep, its cells and shards, and runs and
//! merges them.

use std::fmt;
use std::fs;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::experiment_file::{Experiment, Source};
use crate::input::{CELL_JSON_LIMIT, EXPERIMENT_FILE_LIMIT, read_text_limited, sha256_hex};
use crate::interrupt;
use crate::observe::Observer;
use crate::output::{Staging, prepare_output_dir, write_atomically};
use crate::reproduce::{EXPERIMENT_TOML, Outputs, Phase, run_staged};

mod aggregate;
mod heatmaps;
mod plan;
mod record;
mod slurm;

pub use aggregate::{Aggregate, CellRow, Merged, PointRow, Timing};
pub use heatmaps::sweep_heatmaps;
pub use plan::value_label;
pub use record::{
    CellComparison, CellFile, CellRecord, CellTiming, ConditionNumbers, MissingCell, hostname,
    process_cpu_seconds,
};
pub use slurm::SlurmPaths;

/// A cell's record, written last: its presence marks the cell finished.
pub const CELL_JSON: &str = "cell.json";
/// The folder of the cells, inside the sweep's output folder.
pub const CELLS_DIR: &str = "cells";
/// The aggregate's files, written by [`Sweep::merge`], in the order they are moved
/// into place.
pub const AGGREGATE_FILES: [&str; 7] = [
    "sweep.toml",
    "cells.csv",
    "aggregate.csv",
    "aggregate.md",
    HEATMAP_DIFFERENCE,
    HEATMAP_WINS,
    "aggregate.json",
];
/// Heat map of the mean reward difference, compared condition − baseline.
pub const HEATMAP_DIFFERENCE: &str = "heatmap_difference.png";
/// Heat map of the fraction of lifetimes the compared condition won.
pub const HEATMAP_WINS: &str = "heatmap_wins.png";
/// Wall time and core-hours of the cells (not part of the aggregate).
pub const TIMING_JSON: &str = "timing.json";
/// The most cells a sweep may have.
pub const MAX_CELLS: usize = 100_000;

/// `[slurm]`: what `sweep slurm` writes into the batch script.
#[derive(Clone, Debug, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SlurmSection {
    /// CPUs per array task (`--cpus-per-task`; the task runs that many threads).
    pub cpus_per_task: Option<u32>,
    /// `--time` per task (e.g. "02:00:00").
    pub time: Option<String>,
    /// `--partition`.
    pub partition: Option<String>,
    /// Run the tasks under `nice -n` this (a shared machine).
    pub nice: Option<i32>,
    /// Extra `#SBATCH` options, one per entry (e.g. "--mem=2G").
    pub options: Vec<String>,
}

/// A dimension of the sweep: the list of cells, or an axis.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct Dimension {
    /// Its name.
    pub name: String,
    /// The label of each of its values, for tables and figures.
    pub labels: Vec<String>,
    /// Each value as short text (`0.05-1`), for the cells' folder names.
    pub values: Vec<String>,
}

/// One cell: one experiment, one results folder.
#[derive(Clone, Debug)]
pub struct Cell {
    /// 0-based, in plan order (list cell, then axes in file order, then seeds, the
    /// last varying fastest).
    pub index: usize,
    /// Its folder's name under `cells/`.
    pub name: String,
    /// Its value's index in each dimension.
    pub point: Vec<usize>,
    /// Its master seed.
    pub seed: u64,
    /// Its experiment, resolved.
    pub experiment: Experiment,
    /// [`Experiment::to_toml`]: what its `experiment.toml` must hold.
    pub experiment_toml: String,
}

/// A sweep file, planned: every cell resolved and checked.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// The file.
    pub source: Source,
    /// Its name (the file's stem), for job names and figure titles.
    pub name: String,
    /// The dimensions (the list first when there is one, then the axes).
    pub dimensions: Vec<Dimension>,
    /// The master seeds.
    pub seeds: Vec<u64>,
    /// What each cell writes.
    pub outputs: Outputs,
    /// Array tasks for `sweep slurm` (default: one per cell).
    pub tasks: usize,
    /// The batch script's settings.
    pub slurm: SlurmSection,
    /// Every cell, in index order.
    pub cells: Vec<Cell>,
}

/// A shard: the cells whose index is `index` modulo `count`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Shard {
    /// 0-based.
    pub index: usize,
    /// How many shards there are.
    pub count: usize,
}

impl Shard {
    /// Whether cell `cell` is this shard's.
    pub fn owns(&self, cell: usize) -> bool {
        cell % self.count == self.index
    }

    /// The shard of a Slurm array task, from `SLURM_ARRAY_TASK_ID`,
    /// `SLURM_ARRAY_TASK_MIN`, `SLURM_ARRAY_TASK_COUNT` and `SLURM_ARRAY_TASK_STEP`
    /// (`None` outside an array job). Only for a whole array (`--array=M-N`): a
    /// resubmitted part of one (`--array=3,6`) does not say how many tasks the whole
    /// had, and is refused (`SLURM_ARRAY_TASK_MAX` tells); the scripts `sweep slurm`
    /// writes give `--shard ID/N` themselves, so any part of their array runs the
    /// cells of its task IDs.
    pub fn from_slurm_env(var: impl Fn(&str) -> Option<String>) -> Result<Option<Shard>, SimError> {
        let Some(id) = var("SLURM_ARRAY_TASK_ID") else {
            return Ok(None);
        };
        let number = |name: &str, default: Option<usize>| -> Result<usize, SimError> {
            match var(name) {
                Some(v) => v
                    .trim()
                    .parse::<usize>()
                    .map_err(|_| SimError::Experiment(format!("{name}={v} is not a task number"))),
                None => default.ok_or_else(|| {
                    SimError::Experiment(format!(
                        "SLURM_ARRAY_TASK_ID is set but {name} is not: not a Slurm array task?"
                    ))
                }),
            }
        };
        let id = id.trim().parse::<usize>().map_err(|_| {
            SimError::Experiment(format!("SLURM_ARRAY_TASK_ID={id} is not a task number"))
        })?;
        let min = number("SLURM_ARRAY_TASK_MIN", Some(0))?;
        let count = number("SLURM_ARRAY_TASK_COUNT", None)?;
        let step = number("SLURM_ARRAY_TASK_STEP", Some(1))?;
        if step != 1 {
            return Err(SimError::Experiment(format!(
                "SLURM_ARRAY_TASK_STEP={step}: submit the array with step 1 (--array=0-N), as `sweep slurm` writes it"
            )));
        }
        let max = number(
            "SLURM_ARRAY_TASK_MAX",
            Some((min + count).saturating_sub(1)),
        )?;
        if max.checked_sub(min).map(|span| span + 1) != Some(count) {
            return Err(SimError::Experiment(format!(
                "array tasks {min}..={max} are {count} tasks, not a whole array M-N: a part of an array cannot say which shard task {id} is; give --shard {id}/N, N the whole array's tasks (the scripts `sweep slurm` writes do)"
            )));
        }
        let index = id.checked_sub(min).filter(|i| *i < count).ok_or_else(|| {
            SimError::Experiment(format!(
                "array task {id} is outside {min}..{}: submit the array as 0-N with step 1",
                min + count
            ))
        })?;
        Ok(Some(Shard { index, count }))
    }
}

impl FromStr for Shard {
    type Err = String;
    fn from_str(s: &str) -> Result<Shard, String> {
        let bad = || format!("`{s}` is not a shard: give I/N with 0 <= I < N (e.g. 2/8)");
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let index: usize = i.trim().parse().map_err(|_| bad())?;
        let count: usize = n.trim().parse().map_err(|_| bad())?;
        if count == 0 || index >= count {
            return Err(bad());
        }
        Ok(Shard { index, count })
    }
}

impl fmt::Display for Shard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}/{}", self.index, self.count)
    }
}

impl Sweep {
    /// Reads and plans the sweep file at `path`: every cell's experiment is resolved
    /// and checked here, before anything runs.
    pub fn load(path: &Path) -> Result<Sweep, SimError> {
        let source = Source::read(path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Sweep::plan(source, dir)
    }

    /// The folder of cell `cell` under the sweep's output folder `out`.
    pub fn cell_dir(&self, out: &Path, cell: &Cell) -> PathBuf {
        out.join(CELLS_DIR).join(&cell.name)
    }

    /// Whether `cell` is finished in `out`, and its record if so.
    pub fn status(&self, out: &Path, cell: &Cell) -> CellStatus {
        let dir = self.cell_dir(out, cell);
        if !dir.exists() {
            return CellStatus::Missing;
        }
        // Bounded reads: a cell file too large (or endless) is no finished cell's.
        let Ok(record) = read_text_limited(&dir.join(CELL_JSON), CELL_JSON_LIMIT) else {
            return CellStatus::Partial;
        };
        match read_text_limited(&dir.join(EXPERIMENT_TOML), EXPERIMENT_FILE_LIMIT) {
            Ok(text) if text == cell.experiment_toml => {}
            _ => return CellStatus::Stale,
        }
        let files = crate::reproduce::output_files(&cell.experiment, self.outputs);
        if !files.iter().all(|f| dir.join(f).is_file()) {
            return CellStatus::Partial;
        }
        let record = match serde_json::from_str::<CellRecord>(&record) {
            Ok(r) if r.cell == cell.name => r,
            _ => return CellStatus::Partial,
        };
        match damage(&dir, &files, &record.files) {
            Some(why) => CellStatus::Damaged(why),
            None => CellStatus::Done(Box::new(record)),
        }
    }

    /// Runs `cell` into its folder under `out` on `jobs` threads: its files are staged
    /// and moved into place with `cell.json` last. Whatever the folder held of an
    /// unfinished run is removed first.
    pub fn run_cell(
        &self,
        out: &Path,
        cell: &Cell,
        jobs: usize,
        observer: &dyn Observer,
        phase: &dyn Fn(Phase),
    ) -> Result<CellRecord, SimError> {
        let dir = self.cell_dir(out, cell);
        clear_unfinished(&dir)?;
        let started_unix = unix_seconds();
        let started = Instant::now();
        let cpu_before = process_cpu_seconds();
        let staging = Staging::new(&dir)?;
        let (summary, mut files) = run_staged(
            &cell.experiment,
            jobs,
            self.outputs,
            &staging,
            observer,
            phase,
        )?;
        let mut written = Vec::with_capacity(files.len());
        for name in &files {
            let path = staging.path(name);
            let bytes = fs::read(&path).map_err(|source| SimError::Read { path, source })?;
            written.push(CellFile {
                name: name.to_string(),
                bytes: bytes.len() as u64,
                sha256: sha256_hex(&bytes),
            });
        }
        let record = CellRecord::new(
            self,
            cell,
            &summary,
            CellTiming {
                wall_seconds: started.elapsed().as_secs_f64(),
                threads: jobs,
                host: hostname(),
                started_unix,
                finished_unix: unix_seconds(),
                cpu_seconds: process_cpu_seconds()
                    .zip(cpu_before)
                    .map(|(after, before)| after - before),
            },
            written,
        );
        let json = serde_json::to_string_pretty(&record).map_err(|e| SimError::Write {
            path: staging.path(CELL_JSON),
            source: e.into(),
        })?;
        staging.write(CELL_JSON, (json + "\n").as_bytes())?;
        interrupt::check()?;
        phase(Phase::Commit);
        files.push(CELL_JSON);
        staging.commit(&files)?;
        Ok(record)
    }

    /// Builds the aggregate from the finished cells in `out` and writes it there
    /// (all of its files or none), with `timing.json` beside it.
    pub fn merge(&self, out: &Path) -> Result<Merged, SimError> {
        prepare_output_dir(out)?;
        let mut records = Vec::new();
        let mut missing = Vec::new();
        for cell in &self.cells {
            interrupt::check()?;
            match self.status(out, cell) {
                CellStatus::Done(r) => records.push(*r),
                other => missing.push(MissingCell {
                    cell: cell.name.clone(),
                    status: other.word(),
                }),
            }
        }
        let aggregate = Aggregate::new(self, &records, &missing);
        let staging = Staging::new(out)?;
        staging.write("sweep.toml", self.source.text.as_bytes())?;
        for (name, table) in [
            ("cells.csv", aggregate.cells_csv()),
            ("aggregate.csv", aggregate.points_csv()),
        ] {
            let text = table.map_err(|source| SimError::Csv {
                path: staging.path(name),
                source,
            })?;
            staging.write(name, text.as_bytes())?;
        }
        staging.write("aggregate.md", aggregate.markdown().as_bytes())?;
        interrupt::check()?;
        heatmaps::sweep_heatmaps(
            &staging.path(HEATMAP_DIFFERENCE),
            &staging.path(HEATMAP_WINS),
            &self.name,
            &aggregate,
        )?;
        let json = serde_json::to_string_pretty(&aggregate).map_err(|e| SimError::Write {
            path: staging.path("aggregate.json"),
            source: e.into(),
        })?;
        staging.write("aggregate.json", (json + "\n").as_bytes())?;
        interrupt::check()?;
        staging.commit(&AGGREGATE_FILES)?;
        let timing = Timing::of(&records);
        let json = serde_json::to_string_pretty(&timing).map_err(|e| SimError::Write {
            path: out.join(TIMING_JSON),
            source: e.into(),
        })?;
        write_atomically(&out.join(TIMING_JSON), (json + "\n").as_bytes())?;
        Ok(Merged {
            aggregate,
            timing,
            missing,
        })
    }
}

/// Removes what an unfinished run of a cell left in `dir`: its record first (so no
/// mix of old and new files ever looks finished), then staging folders of killed
/// runs. Only the one shard that owns the cell ever calls this on its folder.
fn clear_unfinished(dir: &Path) -> Result<(), SimError> {
    let record = dir.join(CELL_JSON);
    if record.exists() {
        fs::remove_file(&record).map_err(|source| SimError::Write {
            path: record.clone(),
            source,
        })?;
    }
    if let Ok(entries) = fs::read_dir(dir) {
        for entry in entries.flatten() {
            let name = entry.file_name();
            if name.to_string_lossy().starts_with(".sim-host-staging-") {
                let path = entry.path();
                fs::remove_dir_all(&path).map_err(|source| SimError::Write { path, source })?;
            }
        }
    }
    Ok(())
}

fn unix_seconds() -> f64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// What is wrong with a finished cell's files in `dir`, if anything: its record must
/// list exactly the files its run writes (`expected`), each with the length and the
/// SHA-256 it was written with.
fn damage(dir: &Path, expected: &[&str], recorded: &[CellFile]) -> Option<String> {
    let names: Vec<&str> = recorded.iter().map(|f| f.name.as_str()).collect();
    if names != expected {
        return Some(format!(
            "its record lists the files {names:?}, its run writes {expected:?}"
        ));
    }
    for file in recorded {
        let path = dir.join(&file.name);
        let len = fs::metadata(&path).map(|m| m.len()).unwrap_or(u64::MAX);
        if len != file.bytes {
            return Some(format!(
                "{} has {len} bytes, {} were written",
                file.name, file.bytes
            ));
        }
        match fs::read(&path) {
            Ok(bytes) if sha256_hex(&bytes) == file.sha256 => {}
            Ok(_) => {
                return Some(format!(
                    "{} is not the file written (SHA-256 differs)",
                    file.name
                ));
            }
            Err(e) => return Some(format!("{} cannot be read: {e}", file.name)),
        }
    }
    None
}

/// Where a cell stands in an output folder.
#[derive(Clone, Debug, PartialEq)]
pub enum CellStatus {
    /// Finished: its record.
    Done(Box<CellRecord>),
    /// No folder yet.
    Missing,
    /// Started but not finished (interrupted, killed, or failed).
    Partial,
    /// Finished for a different experiment (the sweep file or its base changed).
    Stale,
    /// Finished, but a file is not as it was written (why): it is run again.
    Damaged(String),
}

impl CellStatus {
    /// One word for tables: done, missing, partial, stale, damaged.
    pub fn word(&self) -> &'static str {
        match self {
            CellStatus::Done(_) => "done",
            CellStatus::Missing => "missing",
            CellStatus::Partial => "partial",
            CellStatus::Stale => "stale",
            CellStatus::Damaged(_) => "damaged",
        }
    }
}
