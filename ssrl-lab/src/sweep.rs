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
//!   a Slurm array task finds its shard in `SLURM_ARRAY_TASK_ID` − `SLURM_ARRAY_TASK_MIN`
//!   and `SLURM_ARRAY_TASK_COUNT`. Two shards never write the same file; only `merge`
//!   writes the aggregate.
//! - **Safe to kill and rerun.** A cell's files are staged and moved into place with
//!   `cell.json` last ([`crate::output::Staging`]); a cell is finished only when its
//!   `cell.json` is there and its `experiment.toml` is the one the sweep asks for. A
//!   rerun skips finished cells and redoes the others (partial, interrupted, or made
//!   by a different sweep file); Ctrl-C removes the cell being written.
//! - **Aggregate from whatever exists.** [`Sweep::merge`] reads every finished cell,
//!   names the missing ones, and writes `aggregate.csv` (one row per grid point,
//!   pooled over seeds), `cells.csv` (one row per cell), `aggregate.json`,
//!   `aggregate.md` (the table for a README) and the heat maps of learner − random and
//!   of lifetimes won; `timing.json` (wall time and core-hours, which differ from run
//!   to run) is kept apart, so the aggregate itself is byte-identical however the cells
//!   were run.

use std::collections::BTreeMap;
use std::fmt;
use std::fs;
use std::path::{Path, PathBuf};
use std::str::FromStr;
use std::time::{Instant, SystemTime, UNIX_EPOCH};

use serde::{Deserialize, Serialize};

use crate::error::SimError;
use crate::experiment_file::{Experiment, Loaded, Source};
use crate::figures;
use crate::interrupt;
use crate::output::{Staging, prepare_output_dir, write_atomically};
use crate::reproduce::{EXPERIMENT_TOML, Outputs, Phase, run_staged};
use crate::stats::{self, Welch};
use crate::summary::Summary;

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

/// `[[axis]]`: one dimension of the grid.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct AxisEntry {
    /// How the tables and figures call it (default: its keys' last parts).
    name: Option<String>,
    /// The key it sets.
    key: Option<String>,
    /// Or the keys it sets together.
    keys: Option<Vec<String>>,
    /// Its values: with one key, that key's value; with several, an array of one
    /// value per key, or one value set on every key.
    values: Vec<toml::Spanned<toml::Value>>,
    /// How the tables and figures call each value (default: the value).
    labels: Option<Vec<String>>,
}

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

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SweepFileText {
    experiment: Option<String>,
    #[serde(default)]
    seeds: Vec<toml::Spanned<u64>>,
    outputs: Option<Outputs>,
    tasks: Option<toml::Spanned<u32>>,
    #[serde(default)]
    set: toml::Table,
    #[serde(default)]
    axis: Vec<toml::Spanned<AxisEntry>>,
    #[serde(default)]
    cell: Vec<toml::Spanned<toml::Table>>,
    #[serde(default)]
    slurm: SlurmSection,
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
    /// (`None` outside an array job).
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

/// A TOML value as a short label: `0.25`, `1`, `east`, `0.05-1`.
pub fn value_label(value: &toml::Value) -> String {
    match value {
        toml::Value::String(s) => s.clone(),
        toml::Value::Integer(i) => i.to_string(),
        toml::Value::Float(f) => f.to_string(),
        toml::Value::Boolean(b) => b.to_string(),
        toml::Value::Array(a) => a.iter().map(value_label).collect::<Vec<_>>().join("-"),
        other => other.to_string(),
    }
}

/// `text` with every character that is not `[A-Za-z0-9._=,+-]` replaced by `_`.
fn file_safe(text: &str) -> String {
    text.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || "._=,+-".contains(c) {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// The dotted keys and values of a table of overrides (`learner.eta_mu = 0.3` and
/// `[x] learner = { eta_mu = 0.3 }` alike), in the table's order.
fn flatten(table: &toml::Table, prefix: &str, out: &mut Vec<(String, toml::Value)>) {
    for (key, value) in table {
        let path = if prefix.is_empty() {
            key.clone()
        } else {
            format!("{prefix}.{key}")
        };
        match value {
            toml::Value::Table(t) => flatten(t, &path, out),
            v => out.push((path, v.clone())),
        }
    }
}

/// One override of a cell: the key, its value, and where the sweep file gave it.
#[derive(Clone, Debug)]
struct Assignment {
    key: String,
    value: toml::Value,
    origin: String,
}

/// An axis's or list's values, each a set of assignments.
struct Choices {
    dimension: Dimension,
    options: Vec<Vec<Assignment>>,
}

impl Sweep {
    /// Reads and plans the sweep file at `path`: every cell's experiment is resolved
    /// and checked here, before anything runs.
    pub fn load(path: &Path) -> Result<Sweep, SimError> {
        let source = Source::read(path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        Sweep::plan(source, dir)
    }

    /// Plans the sweep in `source`; its `experiment` path is relative to `dir`.
    pub fn plan(source: Source, dir: &Path) -> Result<Sweep, SimError> {
        let text: SweepFileText = toml::from_str(&source.text)
            .map_err(|e| SimError::Experiment(source.toml_error(&e)))?;
        let at = |span: std::ops::Range<usize>| {
            let (line, _) = source.line_col(span.start);
            format!("{} line {line}", source.name)
        };
        let fail = |span: std::ops::Range<usize>, message: String| {
            SimError::Experiment(source.at(span, &message))
        };
        let base = match &text.experiment {
            Some(file) => Loaded::read(&dir.join(file))?,
            None => Loaded::builtin(),
        };

        let mut fixed = Vec::new();
        let mut set = Vec::new();
        flatten(&text.set, "", &mut set);
        for (key, value) in set {
            let origin = match source.span_of(&format!("set.{key}")) {
                Some(span) => format!("{} (set.{key})", at(span)),
                None => format!("{} [set] {key}", source.name),
            };
            fixed.push(Assignment { key, value, origin });
        }

        let mut dims: Vec<Choices> = Vec::new();
        if !text.cell.is_empty() {
            let mut labels = Vec::new();
            let mut values = Vec::new();
            let mut options = Vec::new();
            for (i, cell) in text.cell.iter().enumerate() {
                let mut table = cell.get_ref().clone();
                let label = match table.remove("name") {
                    Some(toml::Value::String(s)) => s,
                    Some(_) => {
                        return Err(fail(cell.span(), "[[cell]] name must be a string".into()));
                    }
                    None => format!("cell{i}"),
                };
                let mut pairs = Vec::new();
                flatten(&table, "", &mut pairs);
                let origin = format!("{} ([[cell]] {label})", at(cell.span()));
                options.push(
                    pairs
                        .into_iter()
                        .map(|(key, value)| Assignment {
                            key,
                            value,
                            origin: origin.clone(),
                        })
                        .collect(),
                );
                values.push(file_safe(&label));
                labels.push(label);
            }
            dims.push(Choices {
                dimension: Dimension {
                    name: "cell".into(),
                    labels,
                    values,
                },
                options,
            });
        }
        for axis in &text.axis {
            let span = axis.span();
            let axis = axis.get_ref();
            let keys: Vec<String> = match (&axis.key, &axis.keys) {
                (Some(k), None) => vec![k.clone()],
                (None, Some(ks)) if !ks.is_empty() => ks.clone(),
                _ => {
                    return Err(fail(
                        span,
                        "an [[axis]] needs `key = \"...\"` or `keys = [...]` (one of them, not empty)".into(),
                    ));
                }
            };
            if axis.values.is_empty() {
                return Err(fail(span, "an [[axis]] needs at least one value".into()));
            }
            let name = axis.name.clone().unwrap_or_else(|| {
                keys.iter()
                    .map(|k| k.rsplit('.').next().unwrap_or(k).to_string())
                    .collect::<Vec<_>>()
                    .join("+")
            });
            if let Some(labels) = &axis.labels
                && labels.len() != axis.values.len()
            {
                return Err(fail(
                    span,
                    format!(
                        "axis `{name}` has {} values and {} labels: give one label per value",
                        axis.values.len(),
                        labels.len()
                    ),
                ));
            }
            let mut labels = Vec::new();
            let mut values = Vec::new();
            let mut options = Vec::new();
            for (i, value) in axis.values.iter().enumerate() {
                let origin = format!("{} (axis `{name}`, value {})", at(value.span()), i + 1);
                let v = value.get_ref();
                let per_key: Vec<toml::Value> = match v {
                    toml::Value::Array(a) if keys.len() > 1 && a.len() == keys.len() => a.clone(),
                    _ => vec![v.clone(); keys.len()],
                };
                options.push(
                    keys.iter()
                        .zip(per_key)
                        .map(|(key, value)| Assignment {
                            key: key.clone(),
                            value,
                            origin: origin.clone(),
                        })
                        .collect(),
                );
                labels.push(match &axis.labels {
                    Some(l) => l[i].clone(),
                    None => value_label(v),
                });
                values.push(value_label(v));
            }
            dims.push(Choices {
                dimension: Dimension {
                    name,
                    labels,
                    values,
                },
                options,
            });
        }
        let seeds: Vec<(u64, String)> = if text.seeds.is_empty() {
            vec![(
                base.file.seed,
                format!("{} (the base experiment's seed)", source.name),
            )]
        } else {
            text.seeds
                .iter()
                .map(|s| (*s.get_ref(), format!("{} (seeds)", at(s.span()))))
                .collect()
        };

        let points: usize = dims.iter().map(|d| d.options.len()).product();
        let total = points.saturating_mul(seeds.len());
        if total > MAX_CELLS {
            return Err(SimError::Experiment(format!(
                "{}: {total} cells is more than {MAX_CELLS}: split the sweep",
                source.name
            )));
        }
        let name = Path::new(&source.name)
            .file_stem()
            .map_or("sweep".into(), |s| file_safe(&s.to_string_lossy()));
        let mut cells = Vec::with_capacity(total);
        for p in 0..points {
            // The last dimension varies fastest.
            let mut point = vec![0; dims.len()];
            let mut rest = p;
            for (d, dim) in dims.iter().enumerate().rev() {
                point[d] = rest % dim.options.len();
                rest /= dim.options.len();
            }
            for (seed, seed_origin) in &seeds {
                let index = cells.len();
                let mut loaded = base.clone();
                for a in fixed.iter().chain(
                    dims.iter()
                        .zip(&point)
                        .flat_map(|(d, &i)| d.options[i].iter()),
                ) {
                    loaded.set(&a.key, a.value.clone(), &a.origin)?;
                }
                let seed_value = i64::try_from(*seed).map_err(|_| {
                    SimError::Experiment(format!(
                        "{seed_origin}: seed {seed} is more than {}",
                        i64::MAX
                    ))
                })?;
                loaded.set("seed", toml::Value::Integer(seed_value), seed_origin)?;
                let experiment = loaded.resolve()?;
                let mut slug: Vec<String> = dims
                    .iter()
                    .zip(&point)
                    .map(|(d, &i)| format!("{}={}", d.dimension.name, d.dimension.values[i]))
                    .collect();
                slug.push(format!("seed={seed}"));
                let mut slug = file_safe(&slug.join(","));
                slug.truncate(120);
                cells.push(Cell {
                    index,
                    name: format!("{index:04}-{slug}"),
                    point: point.clone(),
                    seed: *seed,
                    experiment_toml: experiment.to_toml(),
                    experiment,
                });
            }
        }
        let tasks = match &text.tasks {
            Some(t) if *t.get_ref() == 0 => {
                return Err(fail(t.span(), "tasks must be at least 1".into()));
            }
            Some(t) => (*t.get_ref() as usize).min(cells.len().max(1)),
            None => cells.len().max(1),
        };
        if text.slurm.cpus_per_task == Some(0) {
            return Err(SimError::Experiment(format!(
                "{}: slurm.cpus_per_task must be at least 1",
                source.name
            )));
        }
        Ok(Sweep {
            name,
            dimensions: dims.into_iter().map(|d| d.dimension).collect(),
            seeds: seeds.into_iter().map(|s| s.0).collect(),
            outputs: text.outputs.unwrap_or(Outputs::Summary),
            tasks,
            slurm: text.slurm,
            cells,
            source,
        })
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
        let Ok(record) = fs::read_to_string(dir.join(CELL_JSON)) else {
            return CellStatus::Partial;
        };
        match fs::read_to_string(dir.join(EXPERIMENT_TOML)) {
            Ok(text) if text == cell.experiment_toml => {}
            _ => return CellStatus::Stale,
        }
        let files = crate::reproduce::output_files(&cell.experiment.conditions, self.outputs);
        if !files.iter().all(|f| dir.join(f).is_file()) {
            return CellStatus::Partial;
        }
        match serde_json::from_str::<CellRecord>(&record) {
            Ok(r) if r.cell == cell.name => CellStatus::Done(Box::new(r)),
            _ => CellStatus::Partial,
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
        progress: &(dyn Fn(u64) + Sync),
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
            progress,
            phase,
        )?;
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
        );
        let json = serde_json::to_string_pretty(&record).map_err(|e| SimError::Write {
            path: staging.path(CELL_JSON),
            source: e.into(),
        })?;
        fs::write(staging.path(CELL_JSON), json + "\n").map_err(|source| SimError::Write {
            path: staging.path(CELL_JSON),
            source,
        })?;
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
        let write = |name: &str, bytes: &[u8]| {
            fs::write(staging.path(name), bytes).map_err(|source| SimError::Write {
                path: staging.path(name),
                source,
            })
        };
        write("sweep.toml", self.source.text.as_bytes())?;
        write("cells.csv", aggregate.cells_csv().as_bytes())?;
        write("aggregate.csv", aggregate.points_csv().as_bytes())?;
        write("aggregate.md", aggregate.markdown().as_bytes())?;
        interrupt::check()?;
        figures::sweep_heatmaps(
            &staging.path(HEATMAP_DIFFERENCE),
            &staging.path(HEATMAP_WINS),
            &self.name,
            &aggregate,
        )?;
        let json = serde_json::to_string_pretty(&aggregate).map_err(|e| SimError::Write {
            path: staging.path("aggregate.json"),
            source: e.into(),
        })?;
        write("aggregate.json", (json + "\n").as_bytes())?;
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

    /// The Slurm batch script that runs this sweep as a job array of `tasks` tasks:
    /// task `i` runs shard `i/tasks` with `cpus_per_task` threads. `binary`, `config`
    /// and `out` are absolute paths; `cwd` is the job's working folder.
    pub fn slurm_script(&self, paths: &SlurmPaths, tasks: usize) -> String {
        let cpus = self.slurm.cpus_per_task.unwrap_or(1);
        let mut s = String::new();
        s.push_str("#!/bin/bash\n");
        s.push_str(&format!(
            "# Written by `sim-host sweep slurm`: the sweep {} ({} cells) as a Slurm job\n\
             # array of {tasks} tasks; task i runs the cells whose index is i modulo {tasks}.\n\
             # Submit with `sbatch {}`; when every task is done, `sim-host sweep merge` (or\n\
             # merge.sbatch) builds the aggregate. Rerunning a task skips its finished cells.\n",
            self.source.name,
            self.cells.len(),
            paths.script.display()
        ));
        s.push_str(&format!("#SBATCH --job-name=sweep-{}\n", self.name));
        s.push_str(&format!("#SBATCH --array=0-{}\n", tasks.saturating_sub(1)));
        s.push_str("#SBATCH --ntasks=1\n");
        s.push_str(&format!("#SBATCH --cpus-per-task={cpus}\n"));
        s.push_str(&format!(
            "#SBATCH --output={}/task-%a.log\n",
            paths.logs.display()
        ));
        s.push_str(&format!("#SBATCH --chdir={}\n", paths.cwd.display()));
        if let Some(t) = &self.slurm.time {
            s.push_str(&format!("#SBATCH --time={t}\n"));
        }
        if let Some(p) = &self.slurm.partition {
            s.push_str(&format!("#SBATCH --partition={p}\n"));
        }
        for o in &self.slurm.options {
            s.push_str(&format!("#SBATCH {o}\n"));
        }
        s.push_str("set -euo pipefail\n");
        let nice = match self.slurm.nice {
            Some(n) => format!("nice -n {n} "),
            None => String::new(),
        };
        s.push_str(&format!(
            "exec {nice}{} sweep --config {} --out {} --shard slurm --jobs \"${{SLURM_CPUS_PER_TASK:-{cpus}}}\"\n",
            shell_quote(&paths.binary),
            shell_quote(&paths.config),
            shell_quote(&paths.out),
        ));
        s
    }

    /// The script of the job that merges the cells once the array is done.
    pub fn merge_script(&self, paths: &SlurmPaths) -> String {
        format!(
            "#!/bin/bash\n\
             # Written by `sim-host sweep slurm`: builds the aggregate of the sweep {} from\n\
             # the cells that exist (submit it with --dependency=afterany:<array job id>).\n\
             #SBATCH --job-name=merge-{}\n\
             #SBATCH --ntasks=1\n\
             #SBATCH --cpus-per-task=1\n\
             #SBATCH --output={}/merge.log\n\
             #SBATCH --chdir={}\n\
             set -euo pipefail\n\
             exec {} sweep merge --config {} --out {}\n",
            self.source.name,
            self.name,
            paths.logs.display(),
            paths.cwd.display(),
            shell_quote(&paths.binary),
            shell_quote(&paths.config),
            shell_quote(&paths.out),
        )
    }
}

/// The absolute paths a batch script names.
#[derive(Clone, Debug)]
pub struct SlurmPaths {
    /// The `sim-host` binary.
    pub binary: PathBuf,
    /// The sweep file.
    pub config: PathBuf,
    /// The sweep's output folder.
    pub out: PathBuf,
    /// The job's working folder.
    pub cwd: PathBuf,
    /// Where the array script goes.
    pub script: PathBuf,
    /// Where the tasks' logs go (it must exist before the job starts).
    pub logs: PathBuf,
}

fn shell_quote(path: &Path) -> String {
    let s = path.display().to_string();
    if s.chars()
        .all(|c| c.is_ascii_alphanumeric() || "/._-+=:,".contains(c))
    {
        s
    } else {
        format!("'{}'", s.replace('\'', "'\\''"))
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

/// User + system CPU time of this process so far, s: fields 14 and 15 of Linux's
/// `/proc/self/stat`, in clock ticks of USER_HZ = 100 (fixed by the kernel's ABI).
fn process_cpu_seconds() -> Option<f64> {
    let stat = fs::read_to_string("/proc/self/stat").ok()?;
    // The command name (field 2) may hold spaces; the fields after it do not.
    let after = stat.rsplit_once(')')?.1;
    let fields: Vec<&str> = after.split_whitespace().collect();
    let utime: f64 = fields.get(11)?.parse().ok()?;
    let stime: f64 = fields.get(12)?.parse().ok()?;
    Some((utime + stime) / 100.0)
}

fn hostname() -> String {
    fs::read_to_string("/proc/sys/kernel/hostname")
        .or_else(|_| fs::read_to_string("/etc/hostname"))
        .map_or_else(|_| "unknown".into(), |h| h.trim().to_string())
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
}

impl CellStatus {
    /// One word for tables: done, missing, partial, stale.
    pub fn word(&self) -> &'static str {
        match self {
            CellStatus::Done(_) => "done",
            CellStatus::Missing => "missing",
            CellStatus::Partial => "partial",
            CellStatus::Stale => "stale",
        }
    }
}

/// A table cell: the mean of the condition `name` in `means` to 3 decimals, empty when
/// that condition has none.
fn mean_cell(means: &[(String, f64)], name: &str) -> String {
    means
        .iter()
        .find(|m| m.0 == name)
        .map_or(String::new(), |m| format!("{:.3}", m.1))
}

/// A value that is finite, or none (JSON has no NaN).
fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// One condition's numbers in one cell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ConditionNumbers {
    /// The condition.
    pub name: String,
    /// Mean reward per trial.
    pub mean: f64,
    /// Sample sd of the lifetime means (none below 2 lifetimes).
    pub sd_of_lifetime_means: Option<f64>,
    /// Each lifetime's mean.
    pub lifetime_means: Vec<f64>,
    /// Mean over the lifetimes of the trials before the swap.
    pub first_half_mean: Option<f64>,
    /// Mean over the lifetimes of the trials from the swap on.
    pub second_half_mean: Option<f64>,
    /// Fraction of trials that reached a light.
    pub reached_fraction: f64,
    /// Lifetimes that beat the ideal non-learner in both halves / one / neither.
    pub good: usize,
    /// See `good`.
    pub moderate: usize,
    /// See `good`.
    pub poor: usize,
}

/// A condition against the baseline in one cell.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CellComparison {
    /// The condition compared (the first that is not the baseline).
    pub condition: String,
    /// The baseline (the random control).
    pub baseline: String,
    /// Its mean minus the baseline's.
    pub difference: f64,
    /// Lifetimes where it beat its paired baseline lifetime.
    pub ahead: usize,
    /// Lifetimes compared.
    pub lifetimes: usize,
    /// Welch's t-test on the lifetime means.
    pub welch: Option<Welch>,
}

/// How long a cell took, where (not part of the aggregate).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CellTiming {
    /// Wall time of the cell, s.
    pub wall_seconds: f64,
    /// Worker threads it ran on.
    pub threads: usize,
    /// The machine.
    pub host: String,
    /// When it started, seconds since the Unix epoch.
    pub started_unix: f64,
    /// When it finished.
    pub finished_unix: f64,
    /// CPU time the process used for the cell (user + system, all threads), s, from
    /// Linux's `/proc/self/stat` (none elsewhere).
    pub cpu_seconds: Option<f64>,
}

/// A finished cell's `cell.json`: what the aggregate needs, and how long it took.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CellRecord {
    /// The cell's folder name.
    pub cell: String,
    /// Its index.
    pub index: usize,
    /// Its master seed.
    pub seed: u64,
    /// Its value in each dimension: `(dimension, label)`.
    pub labels: Vec<(String, String)>,
    /// Lifetimes per condition.
    pub lifetimes: u32,
    /// Trials per lifetime.
    pub trials: u32,
    /// Each condition's numbers.
    pub conditions: Vec<ConditionNumbers>,
    /// The first non-baseline condition against the baseline, when both ran.
    pub comparison: Option<CellComparison>,
    /// Timing.
    pub timing: CellTiming,
}

impl CellRecord {
    fn new(sweep: &Sweep, cell: &Cell, summary: &Summary, timing: CellTiming) -> CellRecord {
        let conditions = summary
            .conditions
            .iter()
            .map(|c| {
                let counts = summary
                    .classes(c.name)
                    .map(|k| k.counts)
                    .unwrap_or_default();
                ConditionNumbers {
                    name: c.name.to_string(),
                    mean: c.mean,
                    sd_of_lifetime_means: finite(c.sd_of_lifetime_means),
                    lifetime_means: c.lifetime_means.clone(),
                    first_half_mean: finite(stats::mean(&c.first_half_means)),
                    second_half_mean: finite(stats::mean(&c.second_half_means)),
                    reached_fraction: c.reached_fraction,
                    good: counts.good,
                    moderate: counts.moderate,
                    poor: counts.poor,
                }
            })
            .collect();
        let comparison = summary.comparisons.first().and_then(|cmp| {
            let a = summary.condition(cmp.condition)?;
            let b = summary.condition(cmp.baseline)?;
            Some(CellComparison {
                condition: cmp.condition.to_string(),
                baseline: cmp.baseline.to_string(),
                difference: a.mean - b.mean,
                ahead: cmp.ahead_count,
                lifetimes: a.lifetime_means.len(),
                welch: cmp.welch_t_test,
            })
        });
        CellRecord {
            cell: cell.name.clone(),
            index: cell.index,
            seed: cell.seed,
            labels: sweep
                .dimensions
                .iter()
                .zip(&cell.point)
                .map(|(d, &i)| (d.name.clone(), d.labels[i].clone()))
                .collect(),
            lifetimes: cell.experiment.spec.lifetimes,
            trials: cell.experiment.spec.trials,
            conditions,
            comparison,
            timing,
        }
    }
}

/// A planned cell the aggregate does not have.
#[derive(Clone, Debug, PartialEq, Eq, Serialize)]
pub struct MissingCell {
    /// Its folder name.
    pub cell: String,
    /// missing, partial or stale.
    pub status: &'static str,
}

/// One row of `cells.csv`: one finished cell.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CellRow {
    /// The cell's folder name.
    pub cell: String,
    /// Its index in each dimension.
    pub point: Vec<usize>,
    /// Its labels, one per dimension.
    pub labels: Vec<String>,
    /// Its master seed.
    pub seed: u64,
    /// Each condition's mean reward per trial, in the cell's order.
    pub means: Vec<(String, f64)>,
    /// Compared condition − baseline.
    pub comparison: Option<CellComparison>,
    /// Class counts of the compared condition (good, moderate, poor).
    pub classes: Option<(usize, usize, usize)>,
}

/// One row of `aggregate.csv`: one grid point, its finished seeds pooled.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PointRow {
    /// Its index in each dimension.
    pub point: Vec<usize>,
    /// Its labels, one per dimension.
    pub labels: Vec<String>,
    /// Seeds finished of those planned.
    pub seeds_done: usize,
    /// Each condition's mean over the pooled lifetimes.
    pub means: Vec<(String, f64)>,
    /// Compared − baseline, over the pooled lifetimes.
    pub difference: Option<f64>,
    /// Pooled lifetimes the compared condition won.
    pub ahead: usize,
    /// Pooled lifetimes compared.
    pub lifetimes: usize,
    /// Welch's t-test on the pooled lifetime means.
    pub welch: Option<Welch>,
    /// Pooled class counts of the compared condition (good, moderate, poor).
    pub classes: Option<(usize, usize, usize)>,
}

/// The sweep's aggregate: `aggregate.json`, and the rows of the CSV and Markdown
/// tables and of the heat maps. Nothing in it depends on how or where the cells ran.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Aggregate {
    /// The sweep's name.
    pub sweep: String,
    /// Its dimensions.
    pub dimensions: Vec<Dimension>,
    /// Its seeds.
    pub seeds: Vec<u64>,
    /// The compared condition and the baseline (`None` when no cell had both).
    pub compared: Option<(String, String)>,
    /// Cells planned.
    pub cells_planned: usize,
    /// Cells finished.
    pub cells_done: usize,
    /// Whether every cell is finished.
    pub complete: bool,
    /// The cells not finished.
    pub missing: Vec<MissingCell>,
    /// One row per finished cell.
    pub cells: Vec<CellRow>,
    /// One row per grid point with a finished cell.
    pub points: Vec<PointRow>,
}

impl Aggregate {
    /// The aggregate of `records` (finished cells) of `sweep`.
    pub fn new(sweep: &Sweep, records: &[CellRecord], missing: &[MissingCell]) -> Aggregate {
        let point_of: BTreeMap<usize, &Cell> = sweep.cells.iter().map(|c| (c.index, c)).collect();
        let compared = records
            .iter()
            .find_map(|r| r.comparison.as_ref())
            .map(|c| (c.condition.clone(), c.baseline.clone()));
        let classes_of = |r: &CellRecord| {
            let c = r.comparison.as_ref()?;
            let n = r.conditions.iter().find(|n| n.name == c.condition)?;
            Some((n.good, n.moderate, n.poor))
        };
        let mut cells = Vec::new();
        let mut by_point: BTreeMap<Vec<usize>, Vec<&CellRecord>> = BTreeMap::new();
        for r in records {
            let Some(cell) = point_of.get(&r.index) else {
                continue;
            };
            cells.push(CellRow {
                cell: r.cell.clone(),
                point: cell.point.clone(),
                labels: r.labels.iter().map(|l| l.1.clone()).collect(),
                seed: r.seed,
                means: r
                    .conditions
                    .iter()
                    .map(|c| (c.name.clone(), c.mean))
                    .collect(),
                comparison: r.comparison.clone(),
                classes: classes_of(r),
            });
            by_point.entry(cell.point.clone()).or_default().push(r);
        }
        let points = by_point
            .into_iter()
            .map(|(point, rs)| {
                let labels = rs[0].labels.iter().map(|l| l.1.clone()).collect();
                let names: Vec<String> = rs[0].conditions.iter().map(|c| c.name.clone()).collect();
                let pooled = |name: &str| -> Vec<f64> {
                    rs.iter()
                        .filter_map(|r| r.conditions.iter().find(|c| c.name == name))
                        .flat_map(|c| c.lifetime_means.iter().copied())
                        .collect()
                };
                let means: Vec<(String, f64)> = names
                    .iter()
                    .map(|n| (n.clone(), stats::mean(&pooled(n))))
                    .collect();
                let (mut difference, mut welch) = (None, None);
                let (mut ahead, mut lifetimes) = (0, 0);
                let mut classes = None;
                if let Some((a, b)) = &compared {
                    let (pa, pb) = (pooled(a), pooled(b));
                    if !pa.is_empty() && !pb.is_empty() {
                        difference = Some(stats::mean(&pa) - stats::mean(&pb));
                        welch = stats::welch(&pa, &pb);
                    }
                    for r in &rs {
                        if let Some(c) = &r.comparison {
                            ahead += c.ahead;
                            lifetimes += c.lifetimes;
                        }
                        if let Some((g, m, p)) = classes_of(r) {
                            let (g0, m0, p0) = classes.unwrap_or((0, 0, 0));
                            classes = Some((g0 + g, m0 + m, p0 + p));
                        }
                    }
                }
                PointRow {
                    point,
                    labels,
                    seeds_done: rs.len(),
                    means,
                    difference,
                    ahead,
                    lifetimes,
                    welch,
                    classes,
                }
            })
            .collect();
        Aggregate {
            sweep: sweep.name.clone(),
            dimensions: sweep.dimensions.clone(),
            seeds: sweep.seeds.clone(),
            compared,
            cells_planned: sweep.cells.len(),
            cells_done: cells.len(),
            complete: missing.is_empty(),
            missing: missing.to_vec(),
            cells,
            points,
        }
    }

    fn condition_names(&self) -> Vec<String> {
        let mut names: Vec<String> = Vec::new();
        for row in &self.cells {
            for (n, _) in &row.means {
                if !names.contains(n) {
                    names.push(n.clone());
                }
            }
        }
        names
    }

    fn csv_field(text: &str) -> String {
        if text.contains([',', '"', '\n']) {
            format!("\"{}\"", text.replace('"', "\"\""))
        } else {
            text.to_string()
        }
    }

    fn opt(x: Option<f64>) -> String {
        x.map_or(String::new(), |v| v.to_string())
    }

    /// `cells.csv`: `cell,<dimensions…>,seed,<condition>_mean…,difference,ahead,
    /// lifetimes,t,df,p,good,moderate,poor`.
    pub fn cells_csv(&self) -> String {
        let names = self.condition_names();
        let mut header: Vec<String> = vec!["cell".into()];
        header.extend(self.dimensions.iter().map(|d| d.name.clone()));
        header.push("seed".into());
        header.extend(names.iter().map(|n| format!("{n}_mean")));
        header.extend(
            [
                "difference",
                "ahead",
                "lifetimes",
                "t",
                "df",
                "p",
                "good",
                "moderate",
                "poor",
            ]
            .map(String::from),
        );
        let mut out = Self::csv_line(&header);
        for row in &self.cells {
            let mut f: Vec<String> = vec![row.cell.clone()];
            f.extend(row.labels.iter().cloned());
            f.push(row.seed.to_string());
            for n in &names {
                f.push(Self::opt(row.means.iter().find(|m| &m.0 == n).map(|m| m.1)));
            }
            let c = row.comparison.as_ref();
            f.push(Self::opt(c.map(|c| c.difference)));
            f.push(c.map_or(String::new(), |c| c.ahead.to_string()));
            f.push(c.map_or(String::new(), |c| c.lifetimes.to_string()));
            let w = c.and_then(|c| c.welch);
            f.push(Self::opt(w.map(|w| w.t)));
            f.push(Self::opt(w.map(|w| w.df)));
            f.push(Self::opt(w.map(|w| w.p)));
            Self::push_classes(&mut f, row.classes);
            out.push_str(&Self::csv_line(&f));
        }
        out
    }

    /// `aggregate.csv`: `<dimensions…>,seeds_done,<condition>_mean…,difference,ahead,
    /// lifetimes,t,df,p,good,moderate,poor`, the seeds of each point pooled.
    pub fn points_csv(&self) -> String {
        let names = self.condition_names();
        let mut header: Vec<String> = self.dimensions.iter().map(|d| d.name.clone()).collect();
        header.push("seeds_done".into());
        header.extend(names.iter().map(|n| format!("{n}_mean")));
        header.extend(
            [
                "difference",
                "ahead",
                "lifetimes",
                "t",
                "df",
                "p",
                "good",
                "moderate",
                "poor",
            ]
            .map(String::from),
        );
        let mut out = Self::csv_line(&header);
        for row in &self.points {
            let mut f: Vec<String> = row.labels.clone();
            f.push(row.seeds_done.to_string());
            for n in &names {
                f.push(Self::opt(row.means.iter().find(|m| &m.0 == n).map(|m| m.1)));
            }
            f.push(Self::opt(row.difference));
            let compared = self.compared.is_some();
            f.push(if compared {
                row.ahead.to_string()
            } else {
                String::new()
            });
            f.push(if compared {
                row.lifetimes.to_string()
            } else {
                String::new()
            });
            f.push(Self::opt(row.welch.map(|w| w.t)));
            f.push(Self::opt(row.welch.map(|w| w.df)));
            f.push(Self::opt(row.welch.map(|w| w.p)));
            Self::push_classes(&mut f, row.classes);
            out.push_str(&Self::csv_line(&f));
        }
        out
    }

    fn push_classes(f: &mut Vec<String>, classes: Option<(usize, usize, usize)>) {
        match classes {
            Some((g, m, p)) => f.extend([g.to_string(), m.to_string(), p.to_string()]),
            None => f.extend([String::new(), String::new(), String::new()]),
        }
    }

    fn csv_line(fields: &[String]) -> String {
        let mut line = fields
            .iter()
            .map(|f| Self::csv_field(f))
            .collect::<Vec<_>>()
            .join(",");
        line.push('\n');
        line
    }

    /// `aggregate.md`: the points as a Markdown table (3 decimals, p in scientific
    /// notation), then the missing cells.
    pub fn markdown(&self) -> String {
        let names = self.condition_names();
        let mut header: Vec<String> = self.dimensions.iter().map(|d| d.name.clone()).collect();
        header.extend(names.iter().cloned());
        if let Some((a, b)) = &self.compared {
            header.push(format!("{a} − {b}"));
            header.push("lifetimes won".into());
            header.push("Welch p".into());
            header.push("good / moderate / poor".into());
        }
        let mut out = format!("| {} |\n", header.join(" | "));
        let align: Vec<&str> = header
            .iter()
            .enumerate()
            .map(|(i, _)| {
                if i < self.dimensions.len() {
                    "---"
                } else {
                    "---:"
                }
            })
            .collect();
        out.push_str(&format!("|{}|\n", align.join("|")));
        for row in &self.points {
            let mut f: Vec<String> = row.labels.clone();
            for n in &names {
                f.push(mean_cell(&row.means, n));
            }
            if self.compared.is_some() {
                f.push(row.difference.map_or("".into(), |d| format!("{d:+.3}")));
                f.push(format!("{} / {}", row.ahead, row.lifetimes));
                f.push(row.welch.map_or("".into(), |w| format!("{:.1e}", w.p)));
                f.push(
                    row.classes
                        .map_or("".into(), |(g, m, p)| format!("{g} / {m} / {p}")),
                );
            }
            out.push_str(&format!("| {} |\n", f.join(" | ")));
        }
        if self.seeds.len() > 1 {
            out.push_str(&self.per_seed_markdown(&names));
        }
        if !self.missing.is_empty() {
            out.push_str(&format!(
                "\n{} of {} cells missing: {}\n",
                self.missing.len(),
                self.cells_planned,
                self.missing
                    .iter()
                    .map(|m| format!("{} ({})", m.cell, m.status))
                    .collect::<Vec<_>>()
                    .join(", ")
            ));
        }
        out
    }
}

impl Aggregate {
    /// The per-seed section of `aggregate.md` (sweeps of more than one seed): for each
    /// grid point, one row per finished seed (each condition's mean, the difference,
    /// lifetimes won, Welch p of that seed's 30 + 30 lifetimes), then the mean ± sample
    /// sd over those seeds of the per-seed figures. The pooled table above tests the
    /// pooled lifetimes; this one shows how much a single seed's run varies.
    fn per_seed_markdown(&self, names: &[String]) -> String {
        let mut out = String::from("\nPer master seed (mean ± sd: over the seeds' figures):\n");
        for point in &self.points {
            let rows: Vec<&CellRow> = self
                .cells
                .iter()
                .filter(|c| c.point == point.point)
                .collect();
            let mut header: Vec<String> = vec!["seed".into()];
            header.extend(names.iter().cloned());
            if let Some((a, b)) = &self.compared {
                header.push(format!("{a} − {b}"));
                header.push("lifetimes won".into());
                header.push("Welch p".into());
            }
            if !self.dimensions.is_empty() {
                out.push_str(&format!("\n{}:\n", point.labels.join(", ")));
            }
            out.push_str(&format!("\n| {} |\n", header.join(" | ")));
            out.push_str(&format!("|{}|\n", vec!["---:"; header.len()].join("|")));
            for row in &rows {
                let mut f = vec![row.seed.to_string()];
                for n in names {
                    f.push(mean_cell(&row.means, n));
                }
                if self.compared.is_some() {
                    let c = row.comparison.as_ref();
                    f.push(c.map_or("".into(), |c| format!("{:+.3}", c.difference)));
                    f.push(c.map_or("".into(), |c| format!("{} / {}", c.ahead, c.lifetimes)));
                    f.push(
                        c.and_then(|c| c.welch)
                            .map_or("".into(), |w| format!("{:.1e}", w.p)),
                    );
                }
                out.push_str(&format!("| {} |\n", f.join(" | ")));
            }
            let spread = |xs: Vec<f64>, decimals: usize| -> String {
                if xs.is_empty() {
                    return String::new();
                }
                let sd = stats::sample_sd(&xs);
                if sd.is_finite() {
                    format!("{:.*} ± {:.*}", decimals, stats::mean(&xs), decimals, sd)
                } else {
                    format!("{:.*}", decimals, stats::mean(&xs))
                }
            };
            let mut f = vec![format!("mean ± sd ({} seeds)", rows.len())];
            for n in names {
                let xs = rows
                    .iter()
                    .filter_map(|r| r.means.iter().find(|m| &m.0 == n).map(|m| m.1))
                    .collect();
                f.push(spread(xs, 3));
            }
            if self.compared.is_some() {
                let cs: Vec<&CellComparison> =
                    rows.iter().filter_map(|r| r.comparison.as_ref()).collect();
                f.push(spread(cs.iter().map(|c| c.difference).collect(), 3));
                f.push(spread(cs.iter().map(|c| c.ahead as f64).collect(), 1));
                f.push(String::new());
            }
            out.push_str(&format!("| {} |\n", f.join(" | ")));
        }
        out
    }
}

/// Wall time and core-hours of the finished cells (`timing.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Timing {
    /// Cells timed.
    pub cells: usize,
    /// Sum of the cells' wall times, s.
    pub cell_seconds: f64,
    /// Sum of wall time × threads over the cells: the CPU time they held, s.
    pub core_seconds: f64,
    /// `core_seconds` in hours.
    pub core_hours: f64,
    /// CPU time the cells used (user + system), s, where it was measured.
    pub cpu_seconds: f64,
    /// `cpu_seconds` in hours.
    pub cpu_hours: f64,
    /// From the first cell's start to the last one's end, s (the sweep's wall time
    /// when its cells ran in one go).
    pub span_seconds: f64,
    /// The machines the cells ran on, and how many each.
    pub hosts: BTreeMap<String, usize>,
}

impl Timing {
    fn of(records: &[CellRecord]) -> Timing {
        let t = records.iter().map(|r| &r.timing);
        let cell_seconds = t.clone().map(|t| t.wall_seconds).sum();
        let core_seconds: f64 = t.clone().map(|t| t.wall_seconds * t.threads as f64).sum();
        let cpu_seconds: f64 = t.clone().filter_map(|t| t.cpu_seconds).sum();
        let first = t
            .clone()
            .map(|t| t.started_unix)
            .fold(f64::INFINITY, f64::min);
        let last = t
            .clone()
            .map(|t| t.finished_unix)
            .fold(f64::NEG_INFINITY, f64::max);
        let mut hosts = BTreeMap::new();
        for t in t {
            *hosts.entry(t.host.clone()).or_insert(0) += 1;
        }
        Timing {
            cells: records.len(),
            cell_seconds,
            core_seconds,
            core_hours: core_seconds / 3600.0,
            cpu_seconds,
            cpu_hours: cpu_seconds / 3600.0,
            span_seconds: if records.is_empty() {
                0.0
            } else {
                last - first
            },
            hosts,
        }
    }
}

/// What [`Sweep::merge`] built.
#[derive(Clone, Debug)]
pub struct Merged {
    /// The aggregate written.
    pub aggregate: Aggregate,
    /// The cells' timing.
    pub timing: Timing,
    /// The cells not finished.
    pub missing: Vec<MissingCell>,
}
