//! Calibration of what the paper leaves open: the arena's side, the lights' width and
//! the control period.
//!
//! The target is the paper's random control, which learns nothing and so measures
//! the task alone: its agents averaged 0.23 reward per trial, and we accept any world
//! whose random control averages within [0.18, 0.28] over 30 lifetimes. The learner
//! plays no part in the choice. Two tools:
//!
//! - [`sweep`] runs the random control on a grid and reports each point
//!   (`sim-host calibrate --sides .. --widths .. --time-steps ..`);
//! - [`bisect_side`] finds the arena side whose random-control mean crosses the
//!   target, for one light width and one control period
//!   (`sim-host calibrate --bisect-side LO,HI`): the default world's side was chosen
//!   by it (see [`ArenaGeometry::CALIBRATED`]).
//!
//! The random control's expected reward does not depend on the lifetime's length
//! (it never learns, and the halfway swap only permutes the values), so the
//! evaluations may use short lifetimes; the chosen point is then checked at full
//! length (30 × 4000).

use serde::Serialize;

use crate::conditions::RANDOM;
use crate::error::SimError;
use crate::experiment::{ExperimentSpec, run_conditions};
use crate::stats;
use ssrl_arena::body::Body;
use ssrl_arena::geometry::ArenaGeometry;
use ssrl_arena::world::WorldConfig;

/// The accepted range of the random control's mean reward (paper: 0.23).
pub const TARGET_RANGE: (f64, f64) = (0.18, 0.28);

/// The paper's random-control mean.
pub const PAPER_RANDOM_MEAN: f64 = 0.23;

/// One point of the sweep.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CalibrationPoint {
    /// Arena side, cm.
    pub side: f32,
    /// Light width, cm.
    pub light_width: f32,
    /// Control period, s.
    pub time_step: f32,
    /// Random control's mean reward per trial.
    pub mean_reward: f64,
    /// Standard deviation of its per-lifetime means.
    pub lifetime_sd: f64,
    /// Fraction of trials that reached a light.
    pub reached_fraction: f64,
    /// Mean steps of the trials that reached a light.
    pub mean_steps_reached: f64,
}

impl CalibrationPoint {
    /// Whether the point is within [`TARGET_RANGE`].
    pub fn in_target(&self) -> bool {
        (TARGET_RANGE.0..=TARGET_RANGE.1).contains(&self.mean_reward)
    }
}

/// The grid to sweep.
#[derive(Clone, Debug, PartialEq)]
pub struct Grid {
    /// Arena sides, cm.
    pub sides: Vec<f32>,
    /// Light widths, cm.
    pub light_widths: Vec<f32>,
    /// Control periods, s.
    pub time_steps: Vec<f32>,
}

impl Grid {
    /// The default sweep around the chosen point: sides around the calibrated 74 cm,
    /// the light widths of a sensitivity check, and two control periods, Enki's
    /// 1/30 s (the default world's) and the 0.1 s of the first calibration.
    pub fn default_sweep() -> Grid {
        Grid {
            sides: vec![60.0, 74.0, 90.0, 120.0],
            light_widths: vec![6.0, 8.0, 12.0],
            time_steps: vec![Body::CALIBRATED.time_step, 0.1],
        }
    }
}

/// The experiments of a sweep: the random control (`lifetimes` × `trials`, master seed
/// `seed`) at every grid point, in grid order. Every point is checked here, before
/// any runs: an invalid one is refused, naming its values and why.
pub fn plan(
    grid: &Grid,
    lifetimes: u32,
    trials: u32,
    seed: u64,
) -> Result<Vec<ExperimentSpec>, SimError> {
    if grid.sides.is_empty() || grid.light_widths.is_empty() || grid.time_steps.is_empty() {
        return Err(SimError::InvalidGrid(
            "every axis needs at least one value".into(),
        ));
    }
    let mut specs = Vec::new();
    for &side in &grid.sides {
        for &light_width in &grid.light_widths {
            for &time_step in &grid.time_steps {
                let world = WorldConfig {
                    arena: ArenaGeometry {
                        side,
                        light_width,
                        ..ArenaGeometry::CALIBRATED
                    },
                    body: Body {
                        time_step,
                        ..Body::CALIBRATED
                    },
                    ..WorldConfig::CALIBRATED
                };
                let spec = ExperimentSpec {
                    lifetimes,
                    trials,
                    world,
                    ..ExperimentSpec::paper(seed)
                };
                spec.validate().map_err(|e| {
                    SimError::InvalidGrid(format!(
                        "side {side} cm, light width {light_width} cm, time step {time_step} s: {e}"
                    ))
                })?;
                specs.push(spec);
            }
        }
    }
    Ok(specs)
}

/// Runs the random control of each planned experiment ([`plan`]), telling `on_point`
/// of each point as it is done.
pub fn sweep(
    specs: &[ExperimentSpec],
    jobs: usize,
    mut on_point: impl FnMut(&CalibrationPoint),
) -> Result<Vec<CalibrationPoint>, SimError> {
    let mut points = Vec::new();
    for spec in specs {
        let point = evaluate(spec, jobs)?;
        on_point(&point);
        points.push(point);
    }
    Ok(points)
}

/// The random control of one planned experiment, summarised.
fn evaluate(spec: &ExperimentSpec, jobs: usize) -> Result<CalibrationPoint, SimError> {
    let runs = run_conditions(spec, &[&RANDOM], jobs, &|_| {})?;
    let means: Vec<f64> = runs.iter().map(|r| r.mean_reward()).collect();
    let (mut reached, mut steps, mut total) = (0u64, 0u64, 0u64);
    for t in runs.iter().flat_map(|r| r.trials.iter()) {
        total += 1;
        if t.reached.is_some() {
            reached += 1;
            steps += u64::from(t.steps);
        }
    }
    Ok(CalibrationPoint {
        side: spec.world.arena.side,
        light_width: spec.world.arena.light_width,
        time_step: spec.world.body.time_step,
        mean_reward: stats::mean(&means),
        lifetime_sd: stats::sample_sd(&means),
        reached_fraction: reached as f64 / total as f64,
        mean_steps_reached: if reached == 0 {
            f64::NAN
        } else {
            steps as f64 / reached as f64
        },
    })
}

/// The resolution the bisection rounds the side to, cm: the default world's side is a
/// multiple of it. Half a centimetre moves the random control's mean by ≈ 0.002
/// (measured between 73 and 75 cm with 6 cm lights at 1/30 s, 30 × 4000 trials),
/// about twice the standard error of 30 lifetimes × 4000 trials; a finer side
/// would be noise.
pub const SIDE_RESOLUTION: f32 = 0.5;

/// What [`bisect_side`] searches: the arena side in `[low, high]` (cm, both rounded to
/// multiples of `resolution`) whose random-control mean crosses `target`, for one
/// light width and control period; each evaluation the random control over
/// `lifetimes` × `trials` (master seed `seed`), the chosen side then checked over
/// `lifetimes` × `check_trials`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SideBisection {
    /// The smallest side tried, cm: its mean must be at least `target`.
    pub low: f32,
    /// The largest side tried, cm: its mean must be below `target`.
    pub high: f32,
    /// The random-control mean sought (the paper's 0.23).
    pub target: f64,
    /// The grid the sides are rounded to, cm ([`SIDE_RESOLUTION`]).
    pub resolution: f32,
    /// Light width, cm.
    pub light_width: f32,
    /// Control period, s.
    pub time_step: f32,
    /// Lifetimes per evaluation.
    pub lifetimes: u32,
    /// Trials per lifetime of each bisection step.
    pub trials: u32,
    /// Trials per lifetime of the final check (0: no check).
    pub check_trials: u32,
    /// The master seed of every evaluation.
    pub seed: u64,
}

/// One evaluation of the bisection and the bracket after it.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct BisectionStep {
    /// The random control at this side.
    pub point: CalibrationPoint,
    /// The standard error of its mean: sd of the lifetime means / √lifetimes.
    pub standard_error: f64,
    /// The bracket `(low, high)` after this evaluation, cm.
    pub bracket: (f32, f32),
}

/// Two evaluated sides whose means rise with the side: the random control's mean is
/// not monotone (falling) on the evaluated points.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct NonMonotone {
    /// The smaller side, cm, and its mean.
    pub smaller: (f32, f64),
    /// The larger side, cm, and its (higher) mean.
    pub larger: (f32, f64),
}

/// What [`bisect_side`] found.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BisectionResult {
    /// Every evaluation, in order: the two ends, then the midpoints.
    pub steps: Vec<BisectionStep>,
    /// The final bracket: adjacent sides on the grid, the mean at `low` ≥ target >
    /// the mean at `high`.
    pub bracket: (f32, f32),
    /// The side of the final bracket whose mean is nearer the target (the smaller
    /// side on a tie), cm.
    pub chosen: f32,
    /// The chosen side checked over `lifetimes` × `check_trials` (none if 0).
    pub check: Option<CalibrationPoint>,
    /// Neighbouring evaluated sides (in side order) whose means rise with the side.
    /// Empty: monotone on the evaluated points. Otherwise the bisection's invariant
    /// still holds (the chosen bracket crosses the target) but the range may hold
    /// other crossings, and the reader is told.
    pub non_monotone: Vec<NonMonotone>,
}

impl SideBisection {
    /// The experiments of one evaluation at `side` (and of the final check).
    fn spec(&self, side: f32, trials: u32) -> Result<ExperimentSpec, SimError> {
        let grid = Grid {
            sides: vec![side],
            light_widths: vec![self.light_width],
            time_steps: vec![self.time_step],
        };
        let mut specs = plan(&grid, self.lifetimes, trials, self.seed)?;
        Ok(specs.remove(0))
    }

    /// Checks the range and the sizes without running anything: [`bisect_side`] does
    /// it first, a caller may do it before printing a header.
    pub fn validate(&self) -> Result<(), SimError> {
        self.grid_range().map(|_| ())
    }

    /// The range as grid indices, checked.
    fn grid_range(&self) -> Result<(i64, i64), SimError> {
        let bad = |why: String| Err(SimError::InvalidGrid(why));
        if !(self.resolution.is_finite() && self.resolution > 0.0) {
            return bad("the side resolution must be finite and > 0 cm".into());
        }
        if !(self.target.is_finite()) {
            return bad("the target mean must be finite".into());
        }
        if self.lifetimes < 2 {
            return bad(
                "a bisection needs at least 2 lifetimes per evaluation (its standard error)".into(),
            );
        }
        let (lo, hi) = (self.grid_index(self.low), self.grid_index(self.high));
        let (Some(lo), Some(hi)) = (lo, hi) else {
            return bad(format!(
                "the range {},{} cm must be finite",
                self.low, self.high
            ));
        };
        if hi <= lo {
            return bad(format!(
                "the range {},{} cm must hold at least two sides {} cm apart, the smaller first",
                self.low, self.high, self.resolution
            ));
        }
        // Both ends must make valid worlds (so every side between does).
        self.spec(self.side_of(lo), self.trials)?;
        self.spec(self.side_of(hi), self.trials)?;
        Ok((lo, hi))
    }

    /// `side` as a number of resolution steps, rounded to the nearest.
    fn grid_index(&self, side: f32) -> Option<i64> {
        let k = (f64::from(side) / f64::from(self.resolution)).round();
        (k.is_finite() && k.abs() < 1e9).then_some(k as i64)
    }

    /// The side of grid index `k`, cm.
    fn side_of(&self, k: i64) -> f32 {
        (k as f64 * f64::from(self.resolution)) as f32
    }
}

/// Finds the arena side where the random control's mean crosses `target`: evaluates
/// both ends (the mean falls with the side, so the low end must be at or above the
/// target and the high end below it; otherwise [`SimError::Calibration`] says which
/// end to move), then halves the bracket on the side grid until its ends are adjacent,
/// keeping `mean(low) ≥ target > mean(high)`. `on_step` hears of each evaluation as it
/// is done. The chosen side is the bracket's end nearer the target, then checked at
/// full length.
///
/// Each evaluation has noise (its standard error is reported), so the means need not
/// fall on the evaluated points; where they rise, [`BisectionResult::non_monotone`]
/// lists the pair, and the bisection's bracket is one crossing of the target, not
/// necessarily the only one.
pub fn bisect_side(
    b: &SideBisection,
    jobs: usize,
    mut on_step: impl FnMut(&BisectionStep),
) -> Result<BisectionResult, SimError> {
    let (mut lo, mut hi) = b.grid_range()?;
    let mut steps: Vec<BisectionStep> = Vec::new();
    let mut means: Vec<(i64, f64)> = Vec::new();
    // Evaluates grid side `k`, then records it with the bracket `after` it.
    let mut evaluate_at = |k: i64, after: &dyn Fn(f64) -> (i64, i64)| {
        let point = evaluate(&b.spec(b.side_of(k), b.trials)?, jobs)?;
        let bracket = after(point.mean_reward);
        let step = BisectionStep {
            point,
            standard_error: point.lifetime_sd / f64::from(b.lifetimes).sqrt(),
            bracket: (b.side_of(bracket.0), b.side_of(bracket.1)),
        };
        on_step(&step);
        steps.push(step);
        means.push((k, point.mean_reward));
        Ok::<f64, SimError>(point.mean_reward)
    };
    let mut mean_lo = evaluate_at(lo, &|_| (lo, hi))?;
    let mut mean_hi = evaluate_at(hi, &|_| (lo, hi))?;
    if mean_lo < b.target {
        return Err(SimError::Calibration(format!(
            "at the smallest side, {} cm, the random control's mean is {mean_lo:.4}, already below the target {}: give a smaller low end",
            b.side_of(lo),
            b.target
        )));
    }
    if mean_hi >= b.target {
        return Err(SimError::Calibration(format!(
            "at the largest side, {} cm, the random control's mean is {mean_hi:.4}, still at or above the target {}: give a larger high end",
            b.side_of(hi),
            b.target
        )));
    }
    while hi - lo > 1 {
        let mid = lo + (hi - lo) / 2;
        let target = b.target;
        let m = evaluate_at(mid, &|m| if m >= target { (mid, hi) } else { (lo, mid) })?;
        if m >= target {
            lo = mid;
            mean_lo = m;
        } else {
            hi = mid;
            mean_hi = m;
        }
    }
    means.sort_by_key(|&(k, _)| k);
    let non_monotone = means
        .windows(2)
        .filter(|w| w[1].1 > w[0].1)
        .map(|w| NonMonotone {
            smaller: (b.side_of(w[0].0), w[0].1),
            larger: (b.side_of(w[1].0), w[1].1),
        })
        .collect();
    let chosen = if (mean_lo - b.target).abs() <= (b.target - mean_hi).abs() {
        lo
    } else {
        hi
    };
    let check = if b.check_trials == 0 {
        None
    } else {
        Some(evaluate(&b.spec(b.side_of(chosen), b.check_trials)?, jobs)?)
    };
    Ok(BisectionResult {
        steps,
        bracket: (b.side_of(lo), b.side_of(hi)),
        chosen: b.side_of(chosen),
        check,
        non_monotone,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A coarse, short bisection: few evaluations, each 2 lifetimes × 30 trials.
    fn coarse(target: f64) -> SideBisection {
        SideBisection {
            low: 30.0,
            high: 330.0,
            target,
            resolution: 10.0,
            light_width: 6.0,
            time_step: Body::CALIBRATED.time_step,
            lifetimes: 2,
            trials: 30,
            check_trials: 0,
            seed: 1,
        }
    }

    #[test]
    fn the_bisection_ends_on_adjacent_sides_that_bracket_the_target() {
        let b = coarse(PAPER_RANDOM_MEAN);
        let mut heard = Vec::new();
        let result = bisect_side(&b, 2, |s| heard.push(s.point.side)).unwrap();
        let sides: Vec<f32> = result.steps.iter().map(|s| s.point.side).collect();
        assert_eq!(heard, sides, "every evaluation is reported, in order");
        assert_eq!(&sides[..2], &[30.0, 330.0], "the ends first");
        // Halving 30 grid steps takes five midpoints.
        assert_eq!(sides.len(), 2 + 5, "{sides:?}");
        let (low, high) = result.bracket;
        assert_eq!(high - low, b.resolution, "adjacent on the grid");
        let mean_at = |side: f32| {
            result
                .steps
                .iter()
                .find(|s| s.point.side == side)
                .map(|s| s.point.mean_reward)
                .unwrap()
        };
        assert!(mean_at(low) >= b.target && mean_at(high) < b.target);
        assert!(result.chosen == low || result.chosen == high);
        let nearer = if (mean_at(low) - b.target).abs() <= (b.target - mean_at(high)).abs() {
            low
        } else {
            high
        };
        assert_eq!(result.chosen, nearer);
        // Each step's bracket is the previous one halved, ending at the final one.
        assert_eq!(result.steps.last().unwrap().bracket, result.bracket);
        assert!(result.check.is_none(), "check_trials 0: no check");
    }

    #[test]
    fn a_range_that_does_not_bracket_the_target_says_which_end_to_move() {
        let err = bisect_side(&coarse(0.99), 2, |_| {}).unwrap_err();
        assert!(
            matches!(&err, SimError::Calibration(m) if m.contains("give a smaller low end")),
            "{err}"
        );
        let err = bisect_side(&coarse(-0.99), 2, |_| {}).unwrap_err();
        assert!(
            matches!(&err, SimError::Calibration(m) if m.contains("give a larger high end")),
            "{err}"
        );
    }

    #[test]
    fn a_bad_range_is_refused_before_anything_runs() {
        for (low, high, resolution) in [
            (90.0, 60.0, 0.5),
            (60.0, 60.2, 0.5),
            (60.0, f32::NAN, 0.5),
            (60.0, 90.0, 0.0),
            (60.0, 5000.0, 0.5),
        ] {
            let b = SideBisection {
                low,
                high,
                resolution,
                ..coarse(PAPER_RANDOM_MEAN)
            };
            let mut ran = false;
            let err = bisect_side(&b, 1, |_| ran = true).unwrap_err();
            assert!(
                matches!(err, SimError::InvalidGrid(_)),
                "{low},{high}: {err}"
            );
            assert!(!ran, "{low},{high}: nothing ran");
        }
    }
}
