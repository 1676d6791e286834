//! The figures of `docs/dynamics.md`, drawn by `sim-host diagnose` from its watched
//! lifetimes (the in-memory [`DiagnosedLifetime`]s, not `dynamics.csv`), in the style of
//! [`crate::figures`]: plotters' bitmap backend, text, axes and legends from
//! [`crate::plot`].

use std::path::Path;

use plotters::prelude::*;

use crate::dynamics::{COLLAPSED_SIGMA, DiagnosedLifetime, DynamicsSummary};
use crate::error::SimError;
use crate::figures::{light_value_entries, rank_rgb};
use crate::plot::{
    Axes, LIGHTS_SWAP, LegendEntry, Swatch, draw_axes, draw_legend, draw_swap, fit_range,
    legend_width, plot_error, ticks, title, titled_chart,
};

/// The σ-collapse figure's file.
pub const SIGMA_COLLAPSE: &str = "dynamics_sigma_collapse.png";
/// The per-lifetime timeline's file.
pub const TIMELINE: &str = "dynamics_timeline.png";
/// The credit figure's file.
pub const CREDIT: &str = "dynamics_credit.png";
/// The three figures, in the order [`write_all`] writes them.
pub const FILES: [&str; 3] = [SIGMA_COLLAPSE, TIMELINE, CREDIT];

/// Trials shown by the σ-collapse figure: the collapse happens in the first ~50.
pub const SIGMA_TRIALS: usize = 300;
/// Trials per block of the credit figure.
pub const CREDIT_BLOCK: usize = 100;

const SIGMA_RGB: RGBColor = RGBColor(20, 90, 200);
const BIAS_RGB: RGBColor = RGBColor(200, 60, 40);
const REACHED_RGB: RGBColor = RGBColor(30, 150, 60);
const TIMEOUT_RGB: RGBColor = RGBColor(90, 90, 90);
const ABSORBED_RGB: RGBColor = RGBColor(150, 60, 180);

/// Writes the three figures into `out`, each atomically (a temporary file beside it,
/// then a rename, as `diagnose` writes its CSV and JSON).
pub fn write_all(
    out: &Path,
    lifetimes: &[DiagnosedLifetime],
    summary: &DynamicsSummary,
) -> Result<(), SimError> {
    crate::output::write_atomically_with(&out.join(SIGMA_COLLAPSE), |p| {
        sigma_collapse(p, lifetimes, summary)
    })?;
    crate::output::write_atomically_with(&out.join(TIMELINE), |p| timeline(p, lifetimes))?;
    crate::output::write_atomically_with(&out.join(CREDIT), |p| credit(p, lifetimes))
}

/// Mean and sample sd of `values` (sd 0 for fewer than two).
fn mean_sd(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let sd = if values.len() > 1 {
        (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
    } else {
        0.0
    };
    (mean, sd)
}

/// σ over the first [`SIGMA_TRIALS`] trials: the mean σ of the 38 synapses (mean ± sd
/// across the lifetimes, a band), the mean of the two bias σ (mean across the
/// lifetimes, a line), and the median σ-collapse trial of `summary` as a dashed line.
pub fn sigma_collapse(
    path: &Path,
    lifetimes: &[DiagnosedLifetime],
    summary: &DynamicsSummary,
) -> Result<(), SimError> {
    let err = plot_error(path);
    let shown = lifetimes
        .iter()
        .map(|l| l.updates.len())
        .min()
        .unwrap_or(0)
        .min(SIGMA_TRIALS);
    // Per trial: (trial, mean σ: mean, sd; bias σ: mean).
    let series: Vec<(f64, f64, f64, f64)> = (0..shown)
        .map(|t| {
            let all: Vec<f64> = lifetimes
                .iter()
                .map(|l| f64::from(l.updates[t].sigma_mean))
                .collect();
            let bias: Vec<f64> = lifetimes
                .iter()
                .map(|l| 0.5 * f64::from(l.updates[t].bias_sigma[0] + l.updates[t].bias_sigma[1]))
                .collect();
            let (mean, sd) = mean_sd(&all);
            (t as f64, mean, sd, mean_sd(&bias).0)
        })
        .collect();
    let root = BitMapBackend::new(path, (1000, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    title(
        &root,
        &format!(
            "sigma over the first trials ({} lifetimes)",
            lifetimes.len()
        ),
        22.0,
    )
    .map_err(|e| err(&e))?;
    let end = shown.max(2) as f64 - 1.0;
    let (_, hi) = fit_range(
        series
            .iter()
            .flat_map(|&(_, m, s, b)| [m + s, b])
            .chain([0.0, 1.0]),
        0.5,
    );
    let mut chart = titled_chart(&root, 0f64..end, 0f64..hi, 70).map_err(|e| err(&e))?;
    let axes = Axes {
        x_ticks: ticks(0.0, end, 10, 1.0),
        y_ticks: ticks(0.0, hi, 6, 0.0),
        x_title: "trial, 0-based (after the trial's update)",
        y_title: "sigma",
        label_size: 16.0,
    };
    draw_axes(&root, &mut chart, &axes).map_err(|e| err(&e))?;
    let mut band: Vec<(f64, f64)> = series.iter().map(|&(x, m, s, _)| (x, m + s)).collect();
    band.extend(
        series
            .iter()
            .rev()
            .map(|&(x, m, s, _)| (x, (m - s).max(0.0))),
    );
    chart
        .draw_series(std::iter::once(Polygon::new(band, SIGMA_RGB.mix(0.22))))
        .map_err(|e| err(&e))?;
    chart
        .draw_series(LineSeries::new(
            series.iter().map(|&(x, m, _, _)| (x, m)),
            SIGMA_RGB.stroke_width(2),
        ))
        .map_err(|e| err(&e))?;
    chart
        .draw_series(LineSeries::new(
            series.iter().map(|&(x, _, _, b)| (x, b)),
            BIAS_RGB.stroke_width(2),
        ))
        .map_err(|e| err(&e))?;
    chart
        .draw_series(DashedLineSeries::new(
            vec![
                (0.0, f64::from(COLLAPSED_SIGMA)),
                (end, f64::from(COLLAPSED_SIGMA)),
            ],
            3,
            4,
            BIAS_RGB.mix(0.7).stroke_width(1),
        ))
        .map_err(|e| err(&e))?;
    let mut legend = vec![
        LegendEntry {
            text: "mean sigma of the 38 synapses: mean over lifetimes".into(),
            colour: SIGMA_RGB.to_rgba(),
            swatch: Swatch::Line,
        },
        LegendEntry {
            text: "± sd over lifetimes".into(),
            colour: SIGMA_RGB.mix(0.3),
            swatch: Swatch::Area,
        },
        LegendEntry {
            text: "mean of the two bias sigma: mean over lifetimes".into(),
            colour: BIAS_RGB.to_rgba(),
            swatch: Swatch::Line,
        },
        LegendEntry {
            text: format!("collapsed: both bias sigma <= {COLLAPSED_SIGMA}"),
            colour: BIAS_RGB.mix(0.7),
            swatch: Swatch::Dashed {
                dash: 3,
                gap: 4,
                width: 1,
            },
        },
    ];
    match summary.median_sigma_collapse {
        Some(median) if median <= end => {
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(median, 0.0), (median, hi)],
                    6,
                    4,
                    BLACK.mix(0.7).stroke_width(2),
                ))
                .map_err(|e| err(&e))?;
            legend.push(LegendEntry {
                text: format!(
                    "median sigma-collapse trial: {median} ({} of {} collapsed)",
                    summary.sigma_collapsed, summary.lifetimes
                ),
                colour: BLACK.mix(0.7),
                swatch: Swatch::Dashed {
                    dash: 6,
                    gap: 4,
                    width: 2,
                },
            });
        }
        Some(median) => legend.push(LegendEntry {
            text: format!("median sigma-collapse trial: {median} (beyond the plot)"),
            colour: BLACK.mix(0.0),
            swatch: Swatch::Text,
        }),
        None => legend.push(LegendEntry {
            text: "no lifetime's bias sigma collapsed".into(),
            colour: BLACK.mix(0.0),
            swatch: Swatch::Text,
        }),
    }
    let (right, top) = chart.backend_coord(&(end, hi));
    let width = legend_width(&legend, 16.0);
    draw_legend(&root, &legend, (right - width - 8, top + 8), 16.0).map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))
}

/// One row per lifetime over its whole length: a bar from the absorbing state's start
/// to the end, each half's lock-in span (coloured by the light's rank in that half), a
/// mark at the σ-collapse trial, and the high/low swap as a dashed vertical line.
pub fn timeline(path: &Path, lifetimes: &[DiagnosedLifetime]) -> Result<(), SimError> {
    let err = plot_error(path);
    let trials = lifetimes
        .iter()
        .map(|l| l.run.trials.len())
        .max()
        .unwrap_or(1)
        .max(1);
    let rows = lifetimes.len().max(1);
    // 20 px per lifetime, and 9 rows' room above them for the legend.
    let height = 106 + 20 * (rows as u32 + 9);
    let root = BitMapBackend::new(path, (1000, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    title(
        &root,
        "Per lifetime: sigma collapse, lock-in per half, absorbing state",
        22.0,
    )
    .map_err(|e| err(&e))?;
    let end = trials as f64;
    let (lo, hi) = (-0.5, rows as f64 + 8.5);
    let mut chart = titled_chart(&root, 0f64..end, lo..hi, 60).map_err(|e| err(&e))?;
    let axes = Axes {
        x_ticks: ticks(0.0, end, 8, 1.0),
        y_ticks: ticks(0.0, (rows - 1) as f64, 10, 1.0),
        x_title: "trial (0-based)",
        y_title: "lifetime (0-based)",
        label_size: 16.0,
    };
    draw_axes(&root, &mut chart, &axes).map_err(|e| err(&e))?;
    for l in lifetimes {
        let y = f64::from(l.summary.lifetime);
        let length = l.run.trials.len() as f64;
        if let Some(from) = l.summary.absorbed_from {
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(f64::from(from), y - 0.4), (length, y + 0.4)],
                    ABSORBED_RGB.mix(0.35).filled(),
                )))
                .map_err(|e| err(&e))?;
        }
        let half = f64::from(l.run.arena.change_trial().min(l.run.trials.len() as u32));
        // `diagnose` runs the lights task only: its lifetimes have lights.
        let ranks = l.run.arena.lights().map_or((0.0, 0.0), |l| l.high_and_low);
        for (h, lock) in l.summary.lock_in.iter().enumerate() {
            let Some(lock) = lock else { continue };
            let to = if h == 0 { half } else { length };
            chart
                .draw_series(std::iter::once(Rectangle::new(
                    [(f64::from(lock.from), y - 0.15), (to, y + 0.15)],
                    rank_rgb(lock.value, ranks).filled(),
                )))
                .map_err(|e| err(&e))?;
        }
        if let Some(t) = l.summary.sigma_collapse {
            chart
                .draw_series(std::iter::once(TriangleMarker::new(
                    (f64::from(t), y),
                    6,
                    BLACK.filled(),
                )))
                .map_err(|e| err(&e))?;
        }
    }
    let mut legend = timeline_legend(lifetimes);
    if let Some(first) = lifetimes.first() {
        let swap = first.run.arena.change_trial();
        draw_swap(&mut chart, swap, trials, (lo, hi), &mut legend, LIGHTS_SWAP)
            .map_err(|e| err(&e))?;
    }
    let (left, top) = chart.backend_coord(&(0.0, hi));
    draw_legend(&root, &legend, (left + 8, top + 6), 15.0).map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))
}

/// The timeline's legend before the swap entry: the σ collapse, the absorbing state and
/// a lock-in colour per light value of the run (its first lifetime's values, which
/// every lifetime of a run shares in another order).
pub fn timeline_legend(lifetimes: &[DiagnosedLifetime]) -> Vec<LegendEntry> {
    let mut legend = vec![
        LegendEntry {
            text: "sigma collapse (both bias sigma <= 0.1)".into(),
            colour: BLACK.to_rgba(),
            swatch: Swatch::Area,
        },
        LegendEntry {
            text: "absorbing state to the end".into(),
            colour: ABSORBED_RGB.mix(0.35),
            swatch: Swatch::Area,
        },
    ];
    if let Some(first) = lifetimes.first().and_then(|l| l.run.arena.lights()) {
        let values: Vec<f32> = first.first_half_values.iter().flatten().copied().collect();
        legend.extend(light_value_entries(
            &values,
            "locked in to the half's end on the light",
            Swatch::Area,
        ));
    }
    legend
}

/// Per block of [`CREDIT_BLOCK`] trials over every lifetime: the share of Σ|Δμ| on the
/// bias synapses (Σ dmu_bias / Σ (dmu_bias + dmu_light), a ratio of sums as in
/// `docs/dynamics/analyse.py`), for trials that reached a light and for trials that timed
/// out; `None` where the block had no μ change of that kind.
pub fn credit_shares(lifetimes: &[DiagnosedLifetime]) -> Vec<(f64, Option<f64>, Option<f64>)> {
    let trials = lifetimes.iter().map(|l| l.updates.len()).max().unwrap_or(0);
    let blocks = trials.div_ceil(CREDIT_BLOCK);
    let mut sums = vec![[(0.0f64, 0.0f64); 2]; blocks];
    for l in lifetimes {
        for (t, (u, trial)) in l.updates.iter().zip(&l.run.trials).enumerate() {
            let kind = usize::from(trial.reached.is_none());
            let (bias, total) = &mut sums[t / CREDIT_BLOCK][kind];
            *bias += f64::from(u.dmu_bias);
            *total += f64::from(u.dmu_bias + u.dmu_light);
        }
    }
    let share = |(bias, total): (f64, f64)| (total > 0.0).then(|| bias / total);
    sums.iter()
        .enumerate()
        .map(|(b, [reached, timeout])| {
            let first = b * CREDIT_BLOCK;
            let last = (first + CREDIT_BLOCK).min(trials) - 1;
            (
                0.5 * (first + last) as f64,
                share(*reached),
                share(*timeout),
            )
        })
        .collect()
}

/// Where the credit went: [`credit_shares`] as two lines over the lifetime.
pub fn credit(path: &Path, lifetimes: &[DiagnosedLifetime]) -> Result<(), SimError> {
    let err = plot_error(path);
    let shares = credit_shares(lifetimes);
    let trials = lifetimes
        .iter()
        .map(|l| l.updates.len())
        .max()
        .unwrap_or(1)
        .max(1);
    let root = BitMapBackend::new(path, (1000, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    title(
        &root,
        &format!(
            "Share of the update's |d mu| on the two bias synapses ({} lifetimes)",
            lifetimes.len()
        ),
        22.0,
    )
    .map_err(|e| err(&e))?;
    let end = trials as f64;
    // Room above 1 for the legend, clear of the lines.
    let mut chart = titled_chart(&root, 0f64..end, 0f64..1.25, 70).map_err(|e| err(&e))?;
    let x_title =
        format!("trial, 0-based (sum over the lifetimes and per {CREDIT_BLOCK}-trial block)");
    let axes = Axes {
        x_ticks: ticks(0.0, end, 8, 1.0),
        y_ticks: ticks(0.0, 1.0, 5, 0.0),
        x_title: &x_title,
        y_title: "bias share of sum |d mu|",
        label_size: 16.0,
    };
    draw_axes(&root, &mut chart, &axes).map_err(|e| err(&e))?;
    let mut legend = Vec::new();
    for (name, rgb, pick) in [
        (
            "trials that reached a light",
            REACHED_RGB,
            (|s: &(f64, Option<f64>, Option<f64>)| s.1) as fn(&_) -> Option<f64>,
        ),
        ("trials that timed out", TIMEOUT_RGB, |s| s.2),
    ] {
        let points: Vec<(f64, f64)> = shares
            .iter()
            .filter_map(|s| pick(s).map(|v| (s.0, v)))
            .collect();
        chart
            .draw_series(LineSeries::new(points.clone(), rgb.stroke_width(2)))
            .map_err(|e| err(&e))?;
        chart
            .draw_series(points.iter().map(|&p| Circle::new(p, 3, rgb.filled())))
            .map_err(|e| err(&e))?;
        legend.push(LegendEntry {
            text: name.into(),
            colour: rgb.to_rgba(),
            swatch: Swatch::Line,
        });
    }
    let (left, top) = chart.backend_coord(&(0.0, 1.25));
    draw_legend(&root, &legend, (left + 8, top + 6), 16.0).map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))
}
