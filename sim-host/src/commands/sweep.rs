//! `sim-host sweep` and its actions: run a sweep's cells (or a shard's), plan,
//! merge, compare, write a Slurm array script.

use std::path::{Path, PathBuf};
use std::time::Instant;

use clap::{Args, Subcommand};
use ssrl_lab::error::SimError;
use ssrl_lab::interrupt;
use ssrl_lab::output::prepare_output_dir;
use ssrl_lab::sweep::{Cell, CellStatus, Shard, SlurmPaths, Sweep};

use super::workers::{Progress, check_size, jobs};
use crate::watch::{self, Watcher, terminal};

/// Where a sweep's cells show their progress: the plain progress (`quiet`: none),
/// one line per cell on stderr; or a live view, each cell in turn, its lines under
/// the view's header (and on stderr once the view is gone).
enum Shown<'a> {
    Plain { quiet: bool },
    Live(&'a Watcher),
}

impl Shown<'_> {
    fn say(&self, line: String) {
        match self {
            Shown::Plain { .. } => eprintln!("{line}"),
            Shown::Live(watcher) => watcher.note(line),
        }
    }
}

/// The sweep file and its output folder.
#[derive(Args, Debug)]
pub(crate) struct SweepFiles {
    /// The sweep file (TOML).
    #[arg(long, value_name = "FILE", required = true)]
    config: Option<PathBuf>,
    /// The sweep's output folder (default: out/sweeps/<the sweep file's stem>).
    #[arg(long, value_name = "DIR")]
    out: Option<PathBuf>,
}

impl SweepFiles {
    pub(crate) fn load(&self) -> Result<(Sweep, PathBuf), SimError> {
        let config = self
            .config
            .as_deref()
            .ok_or_else(|| SimError::Experiment("give the sweep file: --config FILE".into()))?;
        let sweep = Sweep::load(config)?;
        let out = self
            .out
            .clone()
            .unwrap_or_else(|| Path::new("out/sweeps").join(&sweep.name));
        Ok((sweep, out))
    }
}

#[derive(Args, Debug)]
pub(crate) struct SweepArgs {
    #[command(subcommand)]
    action: Option<SweepAction>,
    #[command(flatten)]
    files: SweepFiles,
    /// Which cells to run: I/N (the cells whose index is I modulo N), `slurm` (the shard of this Slurm array task, from SLURM_ARRAY_TASK_ID and SLURM_ARRAY_TASK_COUNT), or `all`. Default: `slurm` inside a Slurm array job, else `all`.
    #[arg(long, value_parser = shard_arg)]
    shard: Option<ShardArg>,
    /// Worker threads per cell (default: all cores; at most 4 per core). Results do not depend on it.
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..), allow_negative_numbers = true)]
    jobs: Option<u32>,
    /// No progress display.
    #[arg(long)]
    quiet: bool,
    /// Show each cell's run live in the terminal (as `reproduce --watch`): q or Ctrl-C stops the sweep (status 130; finished cells stay, the cell under way writes nothing). With stdout not a terminal: the plain progress.
    #[arg(long, conflicts_with = "quiet")]
    watch: bool,
}

#[derive(Subcommand, Debug)]
pub(crate) enum SweepAction {
    /// Print the cells, their status in the output folder, and the task count.
    Plan(PlanArgs),
    /// Build the aggregate (CSV, JSON, Markdown, heat maps) from whatever cells exist, naming the missing ones.
    Merge(SweepFiles),
    /// Write a Slurm job-array script (and a merge job's) for the sweep.
    Slurm(SlurmArgs),
    // The help text as an attribute, not a doc comment: rustdoc would read `<out>` as
    // an HTML tag.
    #[command(
        about = "Compare every condition of the finished cells with the random control, seed by seed (the cells need outputs = \"tables\"); prints the table and writes it to <out>/compare.md"
    )]
    Compare(SweepFiles),
}

#[derive(Args, Debug)]
pub(crate) struct PlanArgs {
    #[command(flatten)]
    files: SweepFiles,
    /// Print only the task count (the Slurm array size).
    #[arg(long)]
    count: bool,
}

#[derive(Args, Debug)]
pub(crate) struct SlurmArgs {
    #[command(flatten)]
    files: SweepFiles,
    /// Array tasks (default: the sweep file's `tasks`, else one per cell).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..), allow_negative_numbers = true)]
    tasks: Option<u32>,
    /// The sim-host binary the tasks run (default: this one).
    #[arg(long, value_name = "PATH")]
    binary: Option<PathBuf>,
}

/// What `--shard` asks for.
#[derive(Clone, Copy, Debug)]
pub(crate) enum ShardArg {
    All,
    Slurm,
    Part(Shard),
}

pub(crate) fn shard_arg(text: &str) -> Result<ShardArg, String> {
    match text {
        "all" => Ok(ShardArg::All),
        "slurm" => Ok(ShardArg::Slurm),
        part => part.parse().map(ShardArg::Part),
    }
}

/// `sim-host sweep`: its cells, or one of its actions.
pub(crate) fn run_sweep(args: SweepArgs) -> Result<(), SimError> {
    match args.action {
        None => run_cells(args),
        Some(SweepAction::Plan(plan)) => run_sweep_plan(plan),
        Some(SweepAction::Merge(files)) => run_sweep_merge(&files),
        Some(SweepAction::Slurm(slurm)) => run_sweep_slurm(slurm),
        Some(SweepAction::Compare(files)) => run_sweep_compare(&files),
    }
}

fn run_cells(args: SweepArgs) -> Result<(), SimError> {
    let (sweep, out) = args.files.load()?;
    let env = |name: &str| std::env::var(name).ok();
    let shard = match args.shard {
        Some(ShardArg::All) => None,
        Some(ShardArg::Part(shard)) => Some(shard),
        Some(ShardArg::Slurm) => Some(Shard::from_slurm_env(env)?.ok_or_else(|| {
            SimError::Experiment(
                "--shard slurm: SLURM_ARRAY_TASK_ID is not set (not a Slurm array task): give --shard I/N or all".into(),
            )
        })?),
        None => Shard::from_slurm_env(env)?,
    };
    for cell in &sweep.cells {
        let spec = &cell.experiment.spec;
        check_size(
            spec.lifetimes,
            spec.trials,
            cell.experiment.conditions.len(),
        )?;
    }
    let jobs = jobs(args.jobs)?;
    prepare_output_dir(&out)?;
    let mine: Vec<_> = sweep
        .cells
        .iter()
        .filter(|c| shard.is_none_or(|s| s.owns(c.index)))
        .collect();
    match shard {
        Some(s) => eprintln!(
            "sweep {}: shard {s} runs {} of {} cells into {}, {jobs} threads",
            sweep.source.name,
            mine.len(),
            sweep.cells.len(),
            out.display()
        ),
        None => eprintln!(
            "sweep {}: {} cells into {}, {jobs} threads",
            sweep.source.name,
            sweep.cells.len(),
            out.display()
        ),
    }
    let started = Instant::now();
    let live = mine
        .first()
        .and_then(|first| watch::screen(args.watch).map(|screen| (screen, first)));
    match live {
        Some((screen, first)) => {
            let watcher = Watcher::new(format!("sweep {}", sweep.source.name), &first.experiment);
            let result = terminal::show(screen, &watcher, || {
                sweep_cells(&sweep, &out, &mine, jobs, &Shown::Live(&watcher))
            });
            // The cells' lines, for the log the view did not leave.
            for line in watcher.take_notes() {
                eprintln!("{line}");
            }
            result?;
        }
        None => sweep_cells(
            &sweep,
            &out,
            &mine,
            jobs,
            &Shown::Plain { quiet: args.quiet },
        )?,
    }
    eprintln!(
        "sweep: {} cells handled in {:.1} s",
        mine.len(),
        started.elapsed().as_secs_f64()
    );
    match shard {
        None => print_merge(&sweep, &out),
        Some(s) => {
            eprintln!(
                "shard {s} done; when every shard is: sim-host sweep merge --config {} --out {}",
                sweep.source.name,
                out.display()
            );
            Ok(())
        }
    }
}

/// Runs `mine`, the cells of `sweep` this process runs, into `out`, skipping those
/// finished before.
fn sweep_cells(
    sweep: &Sweep,
    out: &Path,
    mine: &[&Cell],
    jobs: usize,
    shown: &Shown<'_>,
) -> Result<(), SimError> {
    for (k, cell) in mine.iter().enumerate() {
        interrupt::check()?;
        let place = format!("cell {} ({} of {})", cell.name, k + 1, mine.len());
        match sweep.status(out, cell) {
            CellStatus::Done(_) => {
                shown.say(format!("{place}: finished before, skipped"));
                continue;
            }
            CellStatus::Missing => {}
            CellStatus::Damaged(why) => shown.say(format!("{place}: damaged ({why}), redoing it")),
            other => shown.say(format!("{place}: {}, redoing it", other.word())),
        }
        let spec = &cell.experiment.spec;
        let total = cell.experiment.conditions.len() as u64
            * u64::from(spec.lifetimes)
            * u64::from(spec.trials);
        shown.say(format!("{place}: running {total} trials"));
        let record = match shown {
            Shown::Plain { quiet } => {
                let progress = Progress::new(total, *quiet);
                let result = sweep.run_cell(out, cell, jobs, &progress, &|p| progress.phase(p));
                progress.finish();
                result?
            }
            Shown::Live(watcher) => {
                let title = format!("sweep {}, {place}", sweep.source.name);
                watcher.restart(title, &cell.experiment);
                sweep.run_cell(out, cell, jobs, *watcher, &|p| watcher.phase(p))?
            }
        };
        let outcome = match &record.comparison {
            Some(c) => format!(
                "{} - {} = {:+.3}, ahead in {} of {}",
                c.condition, c.baseline, c.difference, c.ahead, c.lifetimes
            ),
            None => record
                .conditions
                .iter()
                .map(|c| format!("{} {:.3}", c.name, c.mean))
                .collect::<Vec<_>>()
                .join(", "),
        };
        shown.say(format!(
            "{place}: done in {:.1} s: {outcome}",
            record.timing.wall_seconds
        ));
    }
    Ok(())
}

pub(crate) fn print_merge(sweep: &Sweep, out: &Path) -> Result<(), SimError> {
    let merged = sweep.merge(out)?;
    let a = &merged.aggregate;
    say!(
        "sweep {}: {} of {} cells in the aggregate",
        sweep.source.name,
        a.cells_done,
        a.cells_planned
    );
    say!("\n{}", a.markdown());
    let t = &merged.timing;
    say!(
        "timing: {} cells, {:.1} s of cell wall time, {:.3} core-hours held (wall x threads), {:.3} CPU-hours used, {:.1} s from the first cell's start to the last one's end",
        t.cells,
        t.cell_seconds,
        t.core_hours,
        t.cpu_hours,
        t.span_seconds
    );
    say!("\nwritten to {}:", out.display());
    for file in ssrl_lab::sweep::AGGREGATE_FILES
        .iter()
        .chain(&[ssrl_lab::sweep::TIMING_JSON])
    {
        say!("  {}", out.join(file).display());
    }
    if !merged.missing.is_empty() {
        eprintln!(
            "incomplete: {} of {} cells missing: {}",
            merged.missing.len(),
            a.cells_planned,
            merged
                .missing
                .iter()
                .map(|m| format!("{} ({})", m.cell, m.status))
                .collect::<Vec<_>>()
                .join(", ")
        );
    }
    Ok(())
}

pub(crate) fn run_sweep_compare(files: &SweepFiles) -> Result<(), SimError> {
    let (sweep, out) = files.load()?;
    let (results, missing) = ssrl_lab::compare::compare(&sweep, &out)?;
    // The obstacle task has its own goal (issue 20); the lights task's is issue 24's.
    let obstacles = sweep
        .cells
        .first()
        .is_some_and(|c| c.experiment.spec.kind != ssrl_lab::experiment::TaskKind::Lights);
    let table = if obstacles {
        ssrl_lab::compare::obstacle_markdown(&results, &missing)
    } else {
        ssrl_lab::compare::markdown(&results, &missing)
    };
    let path = out.join("compare.md");
    std::fs::write(&path, &table).map_err(|source| SimError::Write { path, source })?;
    say!("{table}");
    Ok(())
}

pub(crate) fn run_sweep_merge(files: &SweepFiles) -> Result<(), SimError> {
    let (sweep, out) = files.load()?;
    print_merge(&sweep, &out)
}

pub(crate) fn run_sweep_plan(args: PlanArgs) -> Result<(), SimError> {
    let (sweep, out) = args.files.load()?;
    if args.count {
        say!("{}", sweep.tasks);
        return Ok(());
    }
    let shape: Vec<String> = sweep
        .dimensions
        .iter()
        .map(|d| format!("{} ({})", d.labels.len(), d.name))
        .chain(std::iter::once(format!(
            "{} seed{}",
            sweep.seeds.len(),
            if sweep.seeds.len() == 1 { "" } else { "s" }
        )))
        .collect();
    say!(
        "sweep {}: {} cells = {}; {} tasks (--shard I/{}, or a Slurm array of {})",
        sweep.source.name,
        sweep.cells.len(),
        shape.join(" x "),
        sweep.tasks,
        sweep.tasks,
        sweep.tasks
    );
    say!("output folder: {}", out.display());
    let mut counts = std::collections::BTreeMap::new();
    for cell in &sweep.cells {
        let status = sweep.status(&out, cell);
        let spec = &cell.experiment.spec;
        *counts.entry(status.word()).or_insert(0usize) += 1;
        say!(
            "  {:<8} {} ({} x {} lifetimes x {} trials)",
            status.word(),
            cell.name,
            cell.experiment.conditions.len(),
            spec.lifetimes,
            spec.trials
        );
    }
    let parts: Vec<String> = counts.iter().map(|(w, n)| format!("{n} {w}")).collect();
    say!("{} cells: {}", sweep.cells.len(), parts.join(", "));
    Ok(())
}

pub(crate) fn absolute(path: &Path) -> Result<PathBuf, SimError> {
    std::path::absolute(path).map_err(|source| SimError::Read {
        path: path.to_path_buf(),
        source,
    })
}

pub(crate) fn run_sweep_slurm(args: SlurmArgs) -> Result<(), SimError> {
    let (sweep, out) = args.files.load()?;
    let tasks = args
        .tasks
        .map_or(sweep.tasks, |t| t as usize)
        .min(sweep.cells.len().max(1));
    prepare_output_dir(&out)?;
    let out = absolute(&out)?;
    let slurm_dir = out.join("slurm");
    let logs = slurm_dir.join("logs");
    prepare_output_dir(&logs)?;
    let binary = match args.binary {
        Some(b) => absolute(&b)?,
        None => std::env::current_exe().map_err(|source| SimError::Read {
            path: PathBuf::from("the running sim-host binary"),
            source,
        })?,
    };
    let config = args
        .files
        .config
        .as_deref()
        .ok_or_else(|| SimError::Experiment("give the sweep file: --config FILE".into()))?;
    let paths = SlurmPaths {
        binary,
        config: absolute(config)?,
        cwd: absolute(Path::new("."))?,
        script: slurm_dir.join("sweep.sbatch"),
        out: out.clone(),
        logs,
    };
    paths.check().map_err(SimError::Experiment)?;
    let script = sweep.slurm_script(&paths, tasks);
    ssrl_lab::output::write_atomically(&paths.script, script.as_bytes())?;
    let merge = slurm_dir.join("merge.sbatch");
    ssrl_lab::output::write_atomically(&merge, sweep.merge_script(&paths).as_bytes())?;
    say!(
        "wrote {} (an array of {tasks} tasks over {} cells, {} CPU(s) each) and {}",
        paths.script.display(),
        sweep.cells.len(),
        sweep.slurm.cpus_per_task.unwrap_or(1),
        merge.display()
    );
    say!("submit both, the merge after the array:");
    say!("  job=$(sbatch --parsable {})", paths.script.display());
    say!("  sbatch --dependency=afterany:$job {}", merge.display());
    Ok(())
}
