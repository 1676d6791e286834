//! How a run uses the machine: its worker threads, the most it may hold in memory,
//! and its progress on the terminal or in a log, or its live view (`--watch`).

use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

use indicatif::{ProgressBar, ProgressStyle};
use ssrl_lab::error::SimError;
use ssrl_lab::experiment_file::Experiment;
use ssrl_lab::observe::Observer;
use ssrl_lab::reproduce::Phase;

use crate::watch::{self, Watcher, terminal};

/// The most trial records one run keeps in memory (≈ 20 B each: ~1 GB).
pub(crate) const MAX_TRIAL_RECORDS: u64 = 50_000_000;
/// How often a progress line is printed when stderr is not a terminal (the
/// environment variable `SIM_HOST_LOG_EVERY_SECS` overrides it).
pub(crate) const LOG_EVERY: Duration = Duration::from_secs(5);

pub(crate) fn log_every() -> Duration {
    std::env::var("SIM_HOST_LOG_EVERY_SECS")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
        .filter(|s| s.is_finite() && *s >= 0.0)
        .map_or(LOG_EVERY, Duration::from_secs_f64)
}

pub(crate) fn cores() -> u32 {
    std::thread::available_parallelism().map_or(1, |n| n.get() as u32)
}

/// The worker threads: `--jobs`, or all cores; at most 4 per core.
pub(crate) fn jobs(asked: Option<u32>) -> Result<usize, SimError> {
    let max = 4 * cores();
    match asked {
        Some(jobs) if jobs > max => Err(SimError::TooManyJobs { asked: jobs, max }),
        Some(jobs) => Ok(jobs as usize),
        None => Ok(cores() as usize),
    }
}

/// Refuses a run too large to hold in memory, before anything is allocated.
pub(crate) fn check_size(lifetimes: u32, trials: u32, conditions: usize) -> Result<(), SimError> {
    let records = u64::from(lifetimes) * u64::from(trials) * conditions as u64;
    if records > MAX_TRIAL_RECORDS {
        return Err(SimError::TooLarge {
            records,
            max: MAX_TRIAL_RECORDS,
        });
    }
    Ok(())
}

/// Trials done, shown as a bar on a terminal and as a line every few seconds in a log.
pub(crate) struct Progress {
    total: u64,
    every: Duration,
    bar: Option<ProgressBar>,
    log: Option<Mutex<LogState>>,
}

pub(crate) struct LogState {
    started: Instant,
    last: Instant,
    done: u64,
}

impl Progress {
    pub(crate) fn new(total: u64, quiet: bool) -> Progress {
        if quiet {
            return Progress {
                total,
                every: log_every(),
                bar: None,
                log: None,
            };
        }
        if std::io::stderr().is_terminal() {
            let bar = ProgressBar::new(total);
            if let Ok(style) = ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40.cyan/blue}] {pos}/{len} trials ({eta} left) {msg}",
            ) {
                bar.set_style(style.progress_chars("=> "));
            }
            Progress {
                total,
                every: log_every(),
                bar: Some(bar),
                log: None,
            }
        } else {
            let now = Instant::now();
            Progress {
                total,
                every: log_every(),
                bar: None,
                log: Some(Mutex::new(LogState {
                    started: now,
                    last: now,
                    done: 0,
                })),
            }
        }
    }

    pub(crate) fn add(&self, n: u64) {
        if let Some(bar) = &self.bar {
            bar.inc(n);
        }
        if let Some(log) = &self.log {
            let Ok(mut s) = log.lock() else { return };
            s.done += n;
            if s.last.elapsed() >= self.every {
                s.last = Instant::now();
                let seconds = s.started.elapsed().as_secs_f64();
                let rate = s.done as f64 / seconds.max(1e-9);
                let eta = (self.total.saturating_sub(s.done)) as f64 / rate.max(1e-9);
                eprintln!(
                    "progress: {} / {} trials ({:.1} %), {:.0} trials/s, about {:.0} s left",
                    s.done,
                    self.total,
                    100.0 * s.done as f64 / self.total.max(1) as f64,
                    rate,
                    eta
                );
            }
        }
    }

    pub(crate) fn phase(&self, phase: Phase) {
        let what = match phase {
            Phase::Tables => "writing the tables (experiment.toml, summary.json, trials.csv)",
            Phase::Figures => "drawing the figures",
            Phase::Commit => "moving the results into place",
        };
        match &self.bar {
            Some(bar) => bar.set_message(what),
            None if self.log.is_some() => eprintln!("{what}"),
            None => {}
        }
    }

    pub(crate) fn finish(&self) {
        if let Some(bar) = &self.bar {
            bar.finish_and_clear();
        }
    }
}

impl Observer for Progress {
    fn trials_done(&self, n: u64) {
        self.add(n);
    }
}

/// Runs `work` shown live (`watch` on a terminal: [`crate::watch`], titled `title`)
/// or with the plain progress (the bar, the log's lines, nothing when `quiet`);
/// `work` is handed the observer and the phase callback to run with.
pub(crate) fn displayed<T: Send, E: Send>(
    watch: bool,
    quiet: bool,
    title: String,
    experiment: &Experiment,
    work: impl FnOnce(&dyn Observer, &dyn Fn(Phase)) -> Result<T, E> + Send,
) -> Result<T, E> {
    if let Some(screen) = watch::screen(watch) {
        let watcher = Watcher::new(title, experiment);
        return terminal::show(screen, &watcher, || work(&watcher, &|p| watcher.phase(p)));
    }
    let spec = &experiment.spec;
    let total =
        experiment.conditions.len() as u64 * u64::from(spec.lifetimes) * u64::from(spec.trials);
    let progress = Progress::new(total, quiet);
    let result = work(&progress, &|p| progress.phase(p));
    progress.finish();
    result
}
