//! A finished cell's record (`cell.json`): its conditions' numbers, its comparison
//! with the baseline, its timing.

use serde::{Deserialize, Serialize};

use crate::stats::{self, Welch};
use crate::summary::Summary;

use super::{Cell, Sweep};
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
    /// Fraction of trials that reached a light (the lights task only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reached_fraction: Option<f64>,
    /// Fraction of trials a collision ended (the obstacle task only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub collision_fraction: Option<f64>,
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
    /// The machine: [`hostname`].
    pub host: String,
    /// When it started, seconds since the Unix epoch.
    pub started_unix: f64,
    /// When it finished.
    pub finished_unix: f64,
    /// CPU time the process used for the cell (user + system, all threads), s: the
    /// difference of [`process_cpu_seconds`] after and before it (none where the
    /// system does not tell).
    pub cpu_seconds: Option<f64>,
}

/// One of a finished cell's output files, as it was written: a resumed sweep reruns
/// a cell whose file is not this any more (truncated, edited, replaced).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct CellFile {
    /// Its name in the cell's folder.
    pub name: String,
    /// Its length, bytes.
    pub bytes: u64,
    /// Its SHA-256, hex ([`sha256_hex`](crate::input::sha256_hex)).
    pub sha256: String,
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
    /// Every other file of the cell (`cell.json` aside), checked on resume.
    pub files: Vec<CellFile>,
}

impl CellRecord {
    pub(super) fn new(
        sweep: &Sweep,
        cell: &Cell,
        summary: &Summary,
        timing: CellTiming,
        files: Vec<CellFile>,
    ) -> CellRecord {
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
                    first_half_mean: c
                        .first_half_means
                        .as_ref()
                        .and_then(|m| finite(stats::mean(m))),
                    second_half_mean: c
                        .second_half_means
                        .as_ref()
                        .and_then(|m| finite(stats::mean(m))),
                    reached_fraction: c.reached_fraction,
                    collision_fraction: c.collision_fraction,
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
            files,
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

/// User + system CPU time this process has used so far, over all its threads, in
/// seconds (from the `cpu-time` crate: `clock_gettime(CLOCK_PROCESS_CPUTIME_ID)` on
/// Unix, nanosecond resolution; `GetProcessTimes` on Windows); none where the system
/// does not tell. Only differences of it mean anything.
pub fn process_cpu_seconds() -> Option<f64> {
    cpu_time::ProcessTime::try_now()
        .ok()
        .map(|t| t.as_duration().as_secs_f64())
}

/// This machine's name (from the `gethostname` crate: `gethostname(2)`, the kernel's
/// node name that `/proc/sys/kernel/hostname` shows), or `unknown` when it has none.
pub fn hostname() -> String {
    let name = gethostname::gethostname();
    let name = name.to_string_lossy();
    let name = name.trim();
    if name.is_empty() {
        "unknown".into()
    } else {
        name.to_string()
    }
}
