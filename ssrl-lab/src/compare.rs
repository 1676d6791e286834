//! `sim-host sweep compare`: every condition of a sweep's cells against the baseline
//! (the random control), seed by seed, as one table (the README's "Beyond the paper"
//! table, `docs/variants.md`).
//!
//! Per condition and master seed (one cell) it takes what `reproduce` reports — the
//! mean reward, the lifetimes won against the paired random lifetime, Welch's p — and,
//! from the cell's `trials.csv`, two things `reproduce` does not:
//! - **halves rising**: the least-squares slope of the per-trial mean reward (mean
//!   over the cell's lifetimes) over each half of the lifetime, trials [0, T/2) and
//!   [T/2, T) (the swap is halfway by default); a half rises when its slope is > 0;
//! - **stuck lifetimes**: lifetimes whose last run of identical rewards is at least the
//!   reward window long and lasts to the end. For the paper's learner that is the
//!   absorbing state (the window all-equal, r − r̄ = 0 exactly, no update ever again);
//!   for another expectation it is the same behaviour, a constant reward over a
//!   window's length to the end.
//!
//! - **recovery**: the per-trial mean reward over the 100 trials before the swap
//!   (trials 1900–1999 of 4000) and over the 100 before three quarters of the lifetime
//!   (2900–2999): the curve is back when the second is at least the first.
//!
//! The goal (issues 9 and 24) is checked per condition, stated so it can fail: mean
//! over the seeds ≥ 0.465; ≥ 28 of 30 lifetimes won with p < 10⁻⁴ on every seed; both
//! halves rising on every seed; back to the pre-swap level by trial 3000 on every
//! seed; no stuck lifetime.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use crate::conditions::BASELINE;
use crate::error::SimError;
use crate::reproduce::TRIALS_CSV;
use crate::stats;
use crate::sweep::{CellStatus, Sweep};

/// The goal's mean reward over the seeds.
pub const GOAL_MEAN: f64 = 0.465;
/// The goal's lifetimes won out of 30, on every seed.
pub const GOAL_WINS_OF_30: usize = 28;
/// The goal's bound on Welch's p against the random control, on every seed.
pub const GOAL_P: f64 = 1e-4;
/// The trials each recovery block averages.
pub const RECOVERY_BLOCK: usize = 100;

/// The obstacle task's goal (issue 20): Welch's p against the random control on every
/// seed, at most.
pub const OBSTACLE_GOAL_P: f64 = 0.01;
/// The obstacle task's goal: the learner's last [`LATE_BLOCK`] trials' mean reward, as
/// a share of the Braitenberg avoider's mean, at least (over the seeds' means).
pub const OBSTACLE_GOAL_SHARE: f64 = 0.8;
/// The trials at the lifetime's end that the obstacle goal's share averages.
pub const LATE_BLOCK: usize = 500;
/// The obstacle task's hand-designed reference condition.
pub const REFERENCE: &str = "braitenberg";

/// One condition in one cell (one master seed).
#[derive(Clone, Debug, PartialEq)]
pub struct SeedResult {
    /// The master seed.
    pub seed: u64,
    /// Mean reward per trial over the lifetimes.
    pub mean: f64,
    /// Lifetimes that beat their paired baseline lifetime.
    pub wins: usize,
    /// Lifetimes.
    pub lifetimes: usize,
    /// Welch's two-sided p against the baseline's lifetime means.
    pub p: Option<f64>,
    /// Least-squares slope of the per-trial mean reward over each half, per trial.
    pub slopes: (f64, f64),
    /// Stuck lifetimes (see the module docs).
    pub stuck: usize,
    /// The mean reward of the block before the swap and of the block before three
    /// quarters of the lifetime (see the module docs).
    pub recovery: (f64, f64),
    /// The mean reward of the last [`LATE_BLOCK`] trials (all of them in a shorter
    /// lifetime).
    pub late: f64,
}

impl SeedResult {
    /// Whether the curve is back to its pre-swap level by three quarters of the
    /// lifetime.
    pub fn recovered(&self) -> bool {
        self.recovery.1 >= self.recovery.0
    }
}

/// One condition over every seed.
#[derive(Clone, Debug, PartialEq)]
pub struct ConditionResult {
    /// The condition.
    pub name: String,
    /// One per seed, in seed order.
    pub seeds: Vec<SeedResult>,
}

impl ConditionResult {
    /// The mean over seeds of the per-seed means.
    pub fn mean(&self) -> f64 {
        stats::mean(&self.means())
    }
    /// Their sample sd (NaN below two seeds).
    pub fn sd(&self) -> f64 {
        stats::sample_sd(&self.means())
    }
    fn means(&self) -> Vec<f64> {
        self.seeds.iter().map(|s| s.mean).collect()
    }
    /// The lifetimes won against the random control on each seed, space-separated.
    pub fn wins_per_seed(&self) -> String {
        let wins: Vec<String> = self.seeds.iter().map(|x| x.wins.to_string()).collect();
        wins.join(" ")
    }
    /// The largest Welch p over the seeds (a seed without one is passed over).
    pub fn max_p(&self) -> f64 {
        self.seeds
            .iter()
            .map(|x| x.p.unwrap_or(f64::NAN))
            .fold(f64::NEG_INFINITY, f64::max)
    }
    /// Whether each criterion of the goal holds: mean, wins with p < [`GOAL_P`] on
    /// every seed, halves rising on every seed, recovered on every seed, no stuck
    /// lifetime.
    pub fn goal(&self) -> [bool; 5] {
        let wins = self.seeds.iter().all(|s| {
            s.wins * 30 >= GOAL_WINS_OF_30 * s.lifetimes && s.p.is_some_and(|p| p < GOAL_P)
        });
        let rising = self
            .seeds
            .iter()
            .all(|s| s.slopes.0 > 0.0 && s.slopes.1 > 0.0);
        let recovered = self.seeds.iter().all(SeedResult::recovered);
        let stuck = self.seeds.iter().all(|s| s.stuck == 0);
        [self.mean() >= GOAL_MEAN, wins, rising, recovered, stuck]
    }
}

/// The least-squares slope of `values` against their index (0 below two values).
pub fn slope(values: &[f64]) -> f64 {
    let n = values.len() as f64;
    if values.len() < 2 {
        return 0.0;
    }
    let mean_x = (n - 1.0) / 2.0;
    let mean_y = stats::mean(values);
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for (i, y) in values.iter().enumerate() {
        let dx = i as f64 - mean_x;
        sxy += dx * (y - mean_y);
        sxx += dx * dx;
    }
    sxy / sxx
}

/// The mean of the [`RECOVERY_BLOCK`] values of `curve` before index `end` (fewer if
/// the curve is shorter; NaN for none).
fn block_before(curve: &[f64], end: usize) -> f64 {
    let end = end.min(curve.len());
    stats::mean(&curve[end.saturating_sub(RECOVERY_BLOCK)..end])
}

/// Whether a lifetime's rewards end in a run of at least `window` identical rewards.
pub fn is_stuck(rewards: &[f32], window: usize) -> bool {
    let Some(&last) = rewards.last() else {
        return false;
    };
    let run = rewards.iter().rev().take_while(|&&r| r == last).count();
    window > 0 && run >= window
}

/// The rewards of `trials.csv` in `path`: condition → lifetime → rewards in trial order.
fn read_rewards(path: &Path) -> Result<BTreeMap<String, Vec<Vec<f32>>>, SimError> {
    let bad = |message: String| SimError::Experiment(format!("{}: {message}", path.display()));
    let mut reader = csv::Reader::from_path(path).map_err(|e| bad(e.to_string()))?;
    let mut out: BTreeMap<String, Vec<Vec<f32>>> = BTreeMap::new();
    for record in reader.records() {
        let record = record.map_err(|e| bad(e.to_string()))?;
        let line = record.position().map_or(0, |p| p.line());
        let field = |k: usize| {
            record.get(k).ok_or_else(|| {
                bad(format!(
                    "line {line}: {} fields, a trials.csv row has 7",
                    record.len()
                ))
            })
        };
        let lifetime: usize = field(1)?
            .parse()
            .ok()
            .filter(|l| *l < crate::experiment::MAX_LIFETIMES as usize)
            .ok_or_else(|| {
                bad(format!(
                    "line {line}: lifetime `{}` is not a lifetime number (0..{})",
                    record.get(1).unwrap_or(""),
                    crate::experiment::MAX_LIFETIMES
                ))
            })?;
        let reward: f32 = field(3)?
            .parse()
            .ok()
            .filter(|r: &f32| r.is_finite())
            .ok_or_else(|| {
                bad(format!(
                    "line {line}: reward `{}` is not a finite number",
                    record.get(3).unwrap_or("")
                ))
            })?;
        let lifetimes = out.entry(field(0)?.to_string()).or_default();
        if lifetimes.len() <= lifetime {
            lifetimes.resize(lifetime + 1, Vec::new());
        }
        lifetimes[lifetime].push(reward);
    }
    Ok(out)
}

/// Every condition of `sweep`'s finished cells in `out` against the baseline, and the
/// cells that are not finished (by name). A sweep whose cells do not keep
/// `trials.csv` (`outputs = "tables"`) is refused.
pub fn compare(sweep: &Sweep, out: &Path) -> Result<(Vec<ConditionResult>, Vec<String>), SimError> {
    let mut results: Vec<ConditionResult> = Vec::new();
    let mut missing = Vec::new();
    for cell in &sweep.cells {
        let CellStatus::Done(record) = sweep.status(out, cell) else {
            missing.push(cell.name.clone());
            continue;
        };
        let trials_csv = sweep.cell_dir(out, cell).join(TRIALS_CSV);
        if !trials_csv.is_file() {
            return Err(SimError::Experiment(format!(
                "{} has no {TRIALS_CSV}: the sweep file needs outputs = \"tables\"",
                cell.name
            )));
        }
        let rewards = read_rewards(&trials_csv)?;
        let Some(baseline) = record.conditions.iter().find(|c| c.name == BASELINE) else {
            return Err(SimError::Experiment(format!(
                "{} has no {BASELINE} condition to compare with",
                cell.name
            )));
        };
        let window = cell.experiment.spec.window;
        // A grid point's conditions are told apart by its labels: `learner (window=10%)`.
        let point: Vec<String> = record
            .labels
            .iter()
            .map(|(d, l)| format!("{d}={l}"))
            .collect();
        for numbers in record.conditions.iter().filter(|c| c.name != BASELINE) {
            let name = if point.is_empty() {
                numbers.name.clone()
            } else {
                format!("{} ({})", numbers.name, point.join(", "))
            };
            let lifetimes = rewards.get(&numbers.name).map_or(&[][..], |v| v.as_slice());
            let trials = lifetimes.iter().map(Vec::len).min().unwrap_or(0);
            let curve: Vec<f64> = (0..trials)
                .map(|t| {
                    stats::mean(
                        &lifetimes
                            .iter()
                            .map(|l| f64::from(l[t]))
                            .collect::<Vec<_>>(),
                    )
                })
                .collect();
            let half = trials / 2;
            let wins = numbers
                .lifetime_means
                .iter()
                .zip(&baseline.lifetime_means)
                .filter(|(a, b)| a > b)
                .count();
            let seed = SeedResult {
                seed: cell.seed,
                mean: numbers.mean,
                wins,
                lifetimes: numbers.lifetime_means.len(),
                p: stats::welch(&numbers.lifetime_means, &baseline.lifetime_means).map(|w| w.p),
                slopes: (slope(&curve[..half]), slope(&curve[half..])),
                stuck: lifetimes.iter().filter(|l| is_stuck(l, window)).count(),
                recovery: (
                    block_before(&curve, half),
                    block_before(&curve, half + half / 2),
                ),
                late: stats::mean(&curve[trials.saturating_sub(LATE_BLOCK)..]),
            };
            match results.iter_mut().find(|r| r.name == name) {
                Some(r) => r.seeds.push(seed),
                None => results.push(ConditionResult {
                    name,
                    seeds: vec![seed],
                }),
            }
        }
    }
    Ok((results, missing))
}

/// The comparison as a Markdown table, then each condition's seeds.
pub fn markdown(results: &[ConditionResult], missing: &[String]) -> String {
    let mark = |ok: bool| if ok { "yes" } else { "no" };
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| condition | mean ± sd over seeds | wins vs random per seed | max p | halves rising (seeds) | recovered by 3/4 (seeds) | stuck lifetimes | goal: mean / wins, p / rising / recovered / none stuck |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
    for r in results {
        let rising = r
            .seeds
            .iter()
            .filter(|x| x.slopes.0 > 0.0 && x.slopes.1 > 0.0)
            .count();
        let recovered = r.seeds.iter().filter(|x| x.recovered()).count();
        let stuck: usize = r.seeds.iter().map(|x| x.stuck).sum();
        let lifetimes: usize = r.seeds.iter().map(|x| x.lifetimes).sum();
        let goal = r.goal().map(mark);
        let _ = writeln!(
            s,
            "| {} | {:.3} ± {:.3} | {} | {:.1e} | {}/{} | {}/{} | {}/{} | {} |",
            r.name,
            r.mean(),
            r.sd(),
            r.wins_per_seed(),
            r.max_p(),
            rising,
            r.seeds.len(),
            recovered,
            r.seeds.len(),
            stuck,
            lifetimes,
            goal.join(" / "),
        );
    }
    let _ = writeln!(
        s,
        "\nPer seed: mean reward, wins of 30, Welch p, slopes of the halves (per 1000 trials), the mean reward of trials 1900–1999 → 2900–2999 (the blocks before the swap and before three quarters), stuck lifetimes.\n"
    );
    let _ = writeln!(
        s,
        "| condition | seed | mean | wins | p | slopes | before swap → at 3/4 | stuck |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---|---|---:|");
    for r in results {
        for x in &r.seeds {
            let _ = writeln!(
                s,
                "| {} | {} | {:.3} | {}/{} | {:.1e} | {:+.4} / {:+.4} | {:.3} → {:.3} | {} |",
                r.name,
                x.seed,
                x.mean,
                x.wins,
                x.lifetimes,
                x.p.unwrap_or(f64::NAN),
                x.slopes.0 * 1000.0,
                x.slopes.1 * 1000.0,
                x.recovery.0,
                x.recovery.1,
                x.stuck,
            );
        }
    }
    not_finished(&mut s, missing);
    s
}

/// The cells a comparison left out, after its tables.
fn not_finished(s: &mut String, missing: &[String]) {
    if !missing.is_empty() {
        let _ = writeln!(s, "\nNot finished (left out): {}", missing.join(", "));
    }
}

/// The obstacle task's comparison: per seed, each condition's mean, its wins and
/// Welch's p against the random control, its last [`LATE_BLOCK`] trials' mean and
/// that as a share of the [`REFERENCE`] avoider's mean on the same seed; then issue
/// 20's goal per condition: p < [`OBSTACLE_GOAL_P`] and a majority of wins on every
/// seed, and the late share of the seeds' means ≥ [`OBSTACLE_GOAL_SHARE`].
pub fn obstacle_markdown(results: &[ConditionResult], missing: &[String]) -> String {
    let mark = |ok: bool| if ok { "yes" } else { "no" };
    let reference = results.iter().find(|r| r.name == REFERENCE);
    let reference_mean = |seed: u64| {
        reference
            .and_then(|r| r.seeds.iter().find(|x| x.seed == seed))
            .map_or(f64::NAN, |x| x.mean)
    };
    let mut s = String::new();
    let _ = writeln!(
        s,
        "| condition | mean ± sd over seeds | wins vs random per seed | max p | last {LATE_BLOCK} trials, mean over seeds | share of {REFERENCE}'s mean | goal: beats random, p < {OBSTACLE_GOAL_P} on every seed / share ≥ {OBSTACLE_GOAL_SHARE} |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for r in results {
        let beats = r
            .seeds
            .iter()
            .all(|x| x.p.is_some_and(|p| p < OBSTACLE_GOAL_P) && 2 * x.wins > x.lifetimes)
            && !r.seeds.is_empty();
        let late: Vec<f64> = r.seeds.iter().map(|x| x.late).collect();
        let reference: Vec<f64> = r.seeds.iter().map(|x| reference_mean(x.seed)).collect();
        let share = stats::mean(&late) / stats::mean(&reference);
        let _ = writeln!(
            s,
            "| {} | {:.3} ± {:.3} | {} | {:.1e} | {:.3} | {:.2} | {} / {} |",
            r.name,
            r.mean(),
            r.sd(),
            r.wins_per_seed(),
            r.max_p(),
            stats::mean(&late),
            share,
            mark(beats),
            mark(share >= OBSTACLE_GOAL_SHARE),
        );
    }
    let _ = writeln!(
        s,
        "\nPer seed: mean reward, wins of the lifetimes against the paired random lifetime, Welch p, the last {LATE_BLOCK} trials' mean and its share of {REFERENCE}'s mean on that seed.\n"
    );
    let _ = writeln!(
        s,
        "| condition | seed | mean | wins | p | last {LATE_BLOCK} | share |"
    );
    let _ = writeln!(s, "|---|---:|---:|---:|---:|---:|---:|");
    for r in results {
        for x in &r.seeds {
            let _ = writeln!(
                s,
                "| {} | {} | {:.3} | {}/{} | {:.1e} | {:.3} | {:.2} |",
                r.name,
                x.seed,
                x.mean,
                x.wins,
                x.lifetimes,
                x.p.unwrap_or(f64::NAN),
                x.late,
                x.late / reference_mean(x.seed),
            );
        }
    }
    not_finished(&mut s, missing);
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_slope_is_least_squares() {
        assert_eq!(slope(&[1.0, 3.0, 5.0]), 2.0);
        // y = 0, 1, 0, 1: x̄ = 1.5, Σdx·dy = (−1.5)(−.5) + (−.5)(.5) + (.5)(−.5) + (1.5)(.5) = 1,
        // Σdx² = 5.
        assert_eq!(slope(&[0.0, 1.0, 0.0, 1.0]), 0.2);
        assert_eq!(slope(&[7.0]), 0.0);
        assert!(slope(&[3.0, 2.0, 1.0]) < 0.0);
    }

    #[test]
    fn a_bad_trials_csv_row_is_refused_with_its_line_and_value() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("trials.csv");
        let header = "condition,lifetime,trial,reward,light_colour,light_value,steps\n";
        let good = "learner,0,0,0.5,red,0.9,100\n";
        for (row, expected) in [
            (
                "learner,x,1,0.5,red,0.9,100\n",
                "line 3: lifetime `x` is not a lifetime number (0..10000)",
            ),
            // A lifetime number that would make the table enormous.
            (
                "learner,99999999999,1,0.5,red,0.9,100\n",
                "line 3: lifetime `99999999999` is not",
            ),
            (
                "learner,0,1,NaN,red,0.9,100\n",
                "line 3: reward `NaN` is not a finite number",
            ),
            (
                "learner,0,1,oops,red,0.9,100\n",
                "line 3: reward `oops` is not a finite number",
            ),
        ] {
            std::fs::write(&path, format!("{header}{good}{row}")).unwrap();
            let message = read_rewards(&path).unwrap_err().to_string();
            assert!(message.contains(expected), "{row}: {message}");
            assert!(message.contains("trials.csv"), "{message}");
        }
        std::fs::write(&path, format!("{header}{good}")).unwrap();
        assert_eq!(read_rewards(&path).unwrap()["learner"], [vec![0.5]]);
    }

    #[test]
    fn a_lifetime_is_stuck_when_it_ends_in_a_window_of_equal_rewards() {
        let t = -0.25;
        assert!(is_stuck(&[0.4, t, t, t], 3));
        assert!(!is_stuck(&[0.4, t, t, t], 4));
        assert!(
            !is_stuck(&[t, t, t, 0.4], 3),
            "the run must last to the end"
        );
        assert!(!is_stuck(&[], 1));
        assert!(!is_stuck(&[t], 0));
    }

    #[test]
    fn the_goal_can_fail_on_each_criterion() {
        let seed = |mean, wins, slopes, stuck| SeedResult {
            seed: 1,
            mean,
            wins,
            lifetimes: 30,
            p: Some(1e-9),
            slopes,
            stuck,
            recovery: (0.4, 0.4),
            late: 0.4,
        };
        let good = seed(0.5, 28, (1e-5, 1e-5), 0);
        let of = |s: Vec<SeedResult>| ConditionResult {
            name: "x".into(),
            seeds: s,
        };
        assert_eq!(of(vec![good.clone(), good.clone()]).goal(), [true; 5]);
        assert_eq!(
            of(vec![good.clone(), seed(0.42, 28, (1e-5, 1e-5), 0)]).goal(),
            [false, true, true, true, true]
        );
        assert_eq!(
            of(vec![good.clone(), seed(0.5, 27, (1e-5, 1e-5), 0)]).goal(),
            [true, false, true, true, true]
        );
        // 28 wins, but p just at the bound.
        let weak = SeedResult {
            p: Some(GOAL_P),
            ..good.clone()
        };
        assert_eq!(
            of(vec![good.clone(), weak]).goal(),
            [true, false, true, true, true]
        );
        assert_eq!(
            of(vec![good.clone(), seed(0.5, 28, (1e-5, -1e-9), 0)]).goal(),
            [true, true, false, true, true]
        );
        // Back to just below the pre-swap level.
        let late = SeedResult {
            recovery: (0.4, 0.4f64.next_down()),
            ..good.clone()
        };
        assert_eq!(
            of(vec![good.clone(), late]).goal(),
            [true, true, true, false, true]
        );
        assert_eq!(
            of(vec![good, seed(0.5, 28, (1e-5, 1e-5), 1)]).goal(),
            [true, true, true, true, false]
        );
    }
}
