//! The paper's figures as PNG, drawn with plotters' bitmap backend; text, axes and
//! legends come from [`crate::plot`]. Each returns a [`FigureLayout`]: what it drew and
//! where, for the tests. Fig. 2 is drawn by [`crate::trajectory_figure`].

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::SimError;
use crate::experiment::{LifetimeArena, LifetimeRun, TrialRecord};
use crate::ideal::IdealHalves;
use crate::layout::{FigureLayout, PanelLayout, PixelRect, polyline_marks};
use crate::plot::{
    Axes, Chart, LIGHTS_SWAP, LegendEntry, OBSTACLES_CHANGE, Swatch, draw_axes, draw_legend,
    draw_legend_rows, draw_swap, fit_range, legend_rows_size, legend_size, plot_area, plot_error,
    swap_entry, ticks, title, titled_chart_with_legend,
};
pub use crate::trajectory_figure::{TrajectoryPanel, trajectories};

/// What the dashed line of a lifetime in `arena` marks: the lights' swap or the
/// obstacles' new layout.
fn change_name(arena: Option<&LifetimeArena>) -> &'static str {
    match arena {
        Some(LifetimeArena::Obstacles { .. }) => OBSTACLES_CHANGE,
        _ => LIGHTS_SWAP,
    }
}

/// Trials per smoothing block in Fig. 3b/3c.
pub const SMOOTHING_BLOCK: usize = 20;

const HIGH_RGB: RGBColor = RGBColor(220, 30, 30);
const MIDDLE_RGB: RGBColor = RGBColor(30, 160, 30);
const LOW_RGB: RGBColor = RGBColor(30, 60, 220);
const NO_LIGHT_RGB: RGBColor = RGBColor(0, 0, 0);

/// The paper's Fig. 4 convention for a light's raw value: red = the highest (the light
/// then worth the most), blue = the lowest, green = any other — not the light's real
/// colour. One rule for the dots and for the caption that explains them.
pub fn rank_rgb(value: f32, (high, low): (f32, f32)) -> RGBColor {
    if value == high {
        HIGH_RGB
    } else if value == low {
        LOW_RGB
    } else {
        MIDDLE_RGB
    }
}

/// A trial's dot colour in Fig. 4: [`rank_rgb`] of the value reached; black = no light.
fn trial_rgb(record: &TrialRecord, ranks: Option<(f32, f32)>) -> RGBColor {
    match (record.reached, ranks) {
        (Some((_, v)), Some(ranks)) => rank_rgb(v, ranks),
        _ => NO_LIGHT_RGB,
    }
}

const LEARNER_RGB: RGBColor = RGBColor(20, 90, 200);
const RANDOM_RGB: RGBColor = RGBColor(200, 60, 40);
/// One colour per condition in Fig. 3a; the baseline has its own.
const SERIES_RGB: [RGBColor; 6] = [
    LEARNER_RGB,
    RGBColor(30, 150, 60),
    RGBColor(150, 60, 180),
    RGBColor(230, 150, 20),
    RGBColor(20, 160, 170),
    RGBColor(90, 90, 90),
];

/// Radius of Fig. 3a's markers, px.
const MEAN_MARKER: i32 = 4;
/// Radius of Fig. 4's dots, px.
const TRIAL_DOT: i32 = 2;

/// The trial axis of a lifetime of `trials` trials: 0 … `trials`, whole trials.
fn trial_axis(trials: usize) -> (f64, Vec<f64>) {
    let end = trials.max(1) as f64;
    (end, ticks(0.0, end, 8, 1.0))
}

/// Fig. 3a: each lifetime's mean reward, one series per condition (`(name, means)`);
/// the baseline (the random control) is drawn in its own colour. Its y range is its
/// own (means spread far less than single trials); the legend covers no point and no
/// line ([`titled_chart_with_legend`]).
pub fn lifetime_means(path: &Path, series: &[(&str, &[f64])]) -> Result<FigureLayout, SimError> {
    let err = plot_error(path);
    let size = (900, 520);
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let caption = "Fig. 3a: mean reward per lifetime";
    title(&root, caption, 24.0).map_err(|e| err(&e))?;
    let n = series.iter().map(|s| s.1.len()).max().unwrap_or(0).max(1);
    let (lo, hi) = fit_range(series.iter().flat_map(|s| s.1.iter()).copied(), 0.5);
    let mut palette = SERIES_RGB.iter().cycle();
    let coloured: Vec<(RGBColor, Vec<(f64, f64)>)> = series
        .iter()
        .map(|&(name, values)| {
            let rgb = if name == crate::conditions::BASELINE {
                RANDOM_RGB
            } else {
                *palette.next().unwrap_or(&LEARNER_RGB)
            };
            let points = values
                .iter()
                .enumerate()
                .map(|(i, &v)| (i as f64, v))
                .collect();
            (rgb, points)
        })
        .collect();
    let legend: Vec<LegendEntry> = series
        .iter()
        .zip(&coloured)
        .map(|(&(name, values), (rgb, _))| {
            let text = format!("{name} (mean {:.3})", crate::stats::mean(values));
            LegendEntry::new(text, *rgb, Swatch::Line)
        })
        .collect();
    let marks_of = |chart: &Chart<'_, _>| {
        let mut marks = Vec::new();
        for (_, points) in &coloured {
            let pixels: Vec<(i32, i32)> = points.iter().map(|p| chart.backend_coord(p)).collect();
            marks.extend(polyline_marks(&pixels, MEAN_MARKER));
        }
        marks
    };
    let (mut chart, legend_rect) = titled_chart_with_legend(
        &root,
        -0.5f64..n as f64 - 0.5,
        lo..hi,
        70,
        legend_size(&legend, 16.0),
        marks_of,
    )
    .map_err(|e| err(&e))?;
    let axes = Axes {
        x_ticks: ticks(0.0, (n - 1) as f64, 10, 1.0),
        y_ticks: ticks(lo, hi, 6, 0.0),
        x_title: "lifetime (0-based, as in trials.csv)",
        y_title: "mean reward per trial",
        label_size: 16.0,
    };
    draw_axes(&root, &mut chart, &axes).map_err(|e| err(&e))?;
    for (rgb, points) in &coloured {
        chart
            .draw_series(LineSeries::new(points.clone(), rgb.stroke_width(2)))
            .map_err(|e| err(&e))?;
        chart
            .draw_series(
                points
                    .iter()
                    .map(|&p| Circle::new(p, MEAN_MARKER as u32, rgb.filled())),
            )
            .map_err(|e| err(&e))?;
    }
    let marks = marks_of(&chart);
    let at = (legend_rect.left, legend_rect.top);
    let drawn = draw_legend(&root, &legend, at, 16.0).map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(FigureLayout::one_panel(
        size,
        caption,
        plot_area(&chart),
        (-0.5, n as f64 - 0.5),
        (lo, hi),
        marks,
        drawn,
    ))
}

/// Per-trial mean and sd over lifetimes, then averaged over blocks of
/// [`SMOOTHING_BLOCK`] trials: (block centre trial, 0-based; mean; sd).
pub fn per_trial_bands(runs: &[&LifetimeRun]) -> Vec<(f64, f64, f64)> {
    let trials = runs.iter().map(|r| r.trials.len()).min().unwrap_or(0);
    let n = runs.len() as f64;
    let per_trial: Vec<(f64, f64)> = (0..trials)
        .map(|t| {
            let values: Vec<f64> = runs.iter().map(|r| f64::from(r.trials[t].reward)).collect();
            let mean = values.iter().sum::<f64>() / n;
            let sd = if runs.len() > 1 {
                (values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt()
            } else {
                0.0
            };
            (mean, sd)
        })
        .collect();
    per_trial
        .chunks(SMOOTHING_BLOCK)
        .enumerate()
        .map(|(b, chunk)| {
            let k = chunk.len() as f64;
            let centre = (b * SMOOTHING_BLOCK) as f64 + 0.5 * (k - 1.0);
            let mean = chunk.iter().map(|c| c.0).sum::<f64>() / k;
            let sd = chunk.iter().map(|c| c.1).sum::<f64>() / k;
            (centre, mean, sd)
        })
        .collect()
}

/// The reward axis every reward-per-trial figure of a run shares (Fig. 3b, 3c and 4),
/// so that one reward sits at one height in each: fitted over every trial's reward of
/// every lifetime, every condition's mean ± sd band (a band can pass the rewards: two
/// lifetimes at 0 and 1 give 0.5 ± 0.71) and the ideal non-learner's half means.
pub fn shared_reward_range(runs: &[LifetimeRun], ideal: &[IdealHalves]) -> (f64, f64) {
    let mut names: Vec<&str> = runs.iter().map(|r| r.condition).collect();
    names.dedup();
    let bands: Vec<(f64, f64, f64)> = names
        .iter()
        .flat_map(|&name| {
            let of: Vec<&LifetimeRun> = runs.iter().filter(|r| r.condition == name).collect();
            per_trial_bands(&of)
        })
        .collect();
    let rewards = runs
        .iter()
        .flat_map(|r| r.trials.iter().map(|t| f64::from(t.reward)));
    let band_edges = bands.iter().flat_map(|&(_, m, s)| [m - s, m + s]);
    let halves = ideal.iter().flat_map(|i| [i.first, i.second]);
    fit_range(rewards.chain(band_edges).chain(halves), 0.5)
}

/// Fig. 3b / 3c: reward per trial, mean ± sd over the lifetimes of one condition, on
/// the run's shared `y_range` ([`shared_reward_range`]).
pub fn reward_per_trial(
    path: &Path,
    caption: &str,
    runs: &[&LifetimeRun],
    swap_trial: u32,
    learner_colour: bool,
    y_range: (f64, f64),
) -> Result<FigureLayout, SimError> {
    let err = plot_error(path);
    let bands = per_trial_bands(runs);
    let trials = runs.iter().map(|r| r.trials.len()).min().unwrap_or(1);
    let rgb = if learner_colour {
        LEARNER_RGB
    } else {
        RANDOM_RGB
    };
    let size = (1000, 520);
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    title(&root, caption, 22.0).map_err(|e| err(&e))?;
    let (end, x_ticks) = trial_axis(trials);
    let (lo, hi) = y_range;
    let mut legend = vec![
        LegendEntry::new("mean", rgb, Swatch::Line),
        LegendEntry::new("± sd", rgb.mix(0.3), Swatch::Area),
    ];
    // The swap's entry is known before its line is drawn (with the data, below): the
    // legend's place depends on its size.
    let what = change_name(runs.first().map(|r| &r.arena));
    legend.extend(swap_entry(swap_trial, trials, what));
    let marks_of = |chart: &Chart<'_, _>| {
        // The band between two block centres lies in the box of its four corners.
        let mut marks = Vec::new();
        let first = bands.first().map(|&b| (b, b));
        let pairs = bands.windows(2).map(|w| (w[0], w[1]));
        for ((x0, m0, s0), (x1, m1, s1)) in first.into_iter().chain(pairs) {
            let top = (m0 + s0).max(m1 + s1);
            let bottom = (m0 - s0).min(m1 - s1);
            let (left, top) = chart.backend_coord(&(x0, top));
            let (right, bottom) = chart.backend_coord(&(x1, bottom));
            marks.push(PixelRect {
                left,
                top,
                right,
                bottom,
            });
        }
        let means: Vec<(i32, i32)> = bands
            .iter()
            .map(|&(x, m, _)| chart.backend_coord(&(x, m)))
            .collect();
        marks.extend(polyline_marks(&means, MEAN_MARKER));
        marks
    };
    let (mut chart, legend_rect) = titled_chart_with_legend(
        &root,
        0f64..end,
        lo..hi,
        70,
        legend_size(&legend, 16.0),
        marks_of,
    )
    .map_err(|e| err(&e))?;
    let x_title = format!(
        "trial, 0-based (mean and sd over {} lifetimes, averaged per {SMOOTHING_BLOCK}-trial block)",
        runs.len()
    );
    let axes = Axes {
        x_ticks,
        y_ticks: ticks(lo, hi, 6, 0.0),
        x_title: &x_title,
        y_title: "reward",
        label_size: 16.0,
    };
    draw_axes(&root, &mut chart, &axes).map_err(|e| err(&e))?;
    let mut band: Vec<(f64, f64)> = bands.iter().map(|&(x, m, s)| (x, m + s)).collect();
    band.extend(bands.iter().rev().map(|&(x, m, s)| (x, m - s)));
    chart
        .draw_series(std::iter::once(Polygon::new(band, rgb.mix(0.22))))
        .map_err(|e| err(&e))?;
    chart
        .draw_series(LineSeries::new(
            bands.iter().map(|&(x, m, _)| (x, m)),
            rgb.stroke_width(2),
        ))
        .map_err(|e| err(&e))?;
    if bands.len() < 3 {
        // Too few blocks for a line: mark each mean.
        chart
            .draw_series(
                bands
                    .iter()
                    .map(|&(x, m, _)| Circle::new((x, m), MEAN_MARKER as u32, rgb.filled())),
            )
            .map_err(|e| err(&e))?;
    }
    draw_swap(
        &mut chart,
        swap_trial,
        trials,
        (lo, hi),
        &mut Vec::new(),
        what,
    )
    .map_err(|e| err(&e))?;
    let marks = marks_of(&chart);
    let at = (legend_rect.left, legend_rect.top);
    let drawn = draw_legend(&root, &legend, at, 16.0).map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(FigureLayout::one_panel(
        size,
        caption,
        plot_area(&chart),
        (0.0, end),
        (lo, hi),
        marks,
        drawn,
    ))
}

/// One panel of Fig. 4.
pub struct LifetimePanel<'a> {
    /// The panel's title.
    pub title: String,
    /// The lifetime, or None for an empty panel.
    pub run: Option<&'a LifetimeRun>,
    /// The ideal non-learner's half means, drawn as dashed lines.
    pub ideal: Option<IdealHalves>,
}

/// How Fig. 4 draws the ideal non-learner's half means: black, dashed longer and
/// thicker than the grey swap line, and horizontal where that is vertical.
const IDEAL_LINE: Swatch = Swatch::Dashed {
    dash: 10,
    gap: 5,
    width: 2,
};

/// A legend entry per distinct light value of the run (`light_values`, the raw values
/// as the run's parameters give them), each `"{what} then worth {v}"` in the colour
/// [`rank_rgb`] gives it: red the highest, blue the lowest, green each other. Fig. 4
/// names its dots with it, the dynamics timeline its lock-in bars.
pub fn light_value_entries(light_values: &[f32], what: &str, swatch: Swatch) -> Vec<LegendEntry> {
    let high = light_values
        .iter()
        .copied()
        .fold(f32::NEG_INFINITY, f32::max);
    let low = light_values.iter().copied().fold(f32::INFINITY, f32::min);
    let mut values: Vec<f32> = light_values.to_vec();
    values.sort_by(|a, b| b.total_cmp(a));
    values.dedup();
    values
        .iter()
        .map(|&v| {
            let text = if high == low {
                format!("{what} (worth {v})")
            } else if v == high || v == low {
                format!("{what} then worth {v}")
            } else {
                format!("{what} worth {v}")
            };
            LegendEntry::new(text, rank_rgb(v, (high, low)), swatch)
        })
        .collect()
}

/// Fig. 4: one lifetime per panel, reward per trial coloured by the light reached, on
/// the run's shared `y_range` ([`shared_reward_range`]). The legend, under the title
/// and outside every panel, names each colour by the run's `light_values`.
pub fn lifetimes(
    path: &Path,
    panels: &[LifetimePanel<'_>],
    light_values: &[f32],
    y_range: (f64, f64),
) -> Result<FigureLayout, SimError> {
    let err = plot_error(path);
    let rows = panels.len().max(1);
    let mut legend = light_value_entries(light_values, "reached the light", Swatch::Dot);
    legend.push(LegendEntry::new(
        "no light (timeout)",
        NO_LIGHT_RGB,
        Swatch::Dot,
    ));
    if panels.iter().any(|p| p.ideal.is_some()) {
        legend.push(LegendEntry::new(
            "ideal non-learner, mean per half",
            BLACK,
            IDEAL_LINE,
        ));
    }
    let trials = panels
        .iter()
        .filter_map(|p| p.run)
        .map(|r| r.trials.len())
        .max()
        .unwrap_or(1);
    if let Some(run) = panels.iter().find_map(|p| p.run) {
        legend.extend(swap_entry(
            run.arena.change_trial(),
            trials,
            change_name(Some(&run.arena)),
        ));
    }
    let width = 1000;
    let legend_width = width as i32 - 40;
    let legend_height = legend_rows_size(&legend, 15.0, legend_width).1.max(0) as u32;
    // The title, the legend rows and 8 px under them.
    let header_height = 36 + legend_height + 8;
    let size = (width, 310 * rows as u32 + header_height);
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (header, body) = root.split_vertically(header_height);
    let caption = "Fig. 4: reward per trial of typical lifetimes, each dot a trial coloured by the light it reached";
    title(&header, caption, 17.0).map_err(|e| err(&e))?;
    let drawn =
        draw_legend_rows(&header, &legend, (20, 36), 15.0, legend_width).map_err(|e| err(&e))?;
    let mut layouts = Vec::new();
    for (area, panel) in body.split_evenly((rows, 1)).iter().zip(panels) {
        layouts.push(draw_lifetime_panel(area, panel, trials, y_range).map_err(|e| err(&e))?);
    }
    root.present().map_err(|e| err(&e))?;
    Ok(FigureLayout {
        size,
        title: caption.into(),
        legend: Some(drawn),
        panels: layouts,
    })
}

fn draw_lifetime_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &LifetimePanel<'_>,
    trials: usize,
    (lo, hi): (f64, f64),
) -> Result<PanelLayout, DrawingAreaErrorKind<DB::ErrorType>> {
    title(area, &panel.title, 17.0)?;
    let (end, x_ticks) = trial_axis(trials);
    let mut chart = ChartBuilder::on(area)
        .margin_top(34)
        .margin_right(30)
        .margin_left(10)
        .margin_bottom(4)
        .x_label_area_size(48)
        .y_label_area_size(64)
        .build_cartesian_2d(0f64..end, lo..hi)?;
    let axes = Axes {
        x_ticks,
        y_ticks: ticks(lo, hi, 5, 0.0),
        x_title: "trial (0-based)",
        y_title: "reward",
        label_size: 14.0,
    };
    draw_axes(area, &mut chart, &axes)?;
    let mut drawn = PanelLayout {
        title: panel.title.clone(),
        plot_area: plot_area(&chart),
        x_range: (0.0, end),
        y_range: (lo, hi),
        marks: Vec::new(),
        legend: None,
        texts: Vec::new(),
    };
    let Some(run) = panel.run else {
        return Ok(drawn);
    };
    let ranks = run.arena.lights().map(|l| l.high_and_low);
    let points: Vec<((f64, f64), RGBColor)> = run
        .trials
        .iter()
        .enumerate()
        .map(|(t, r)| ((t as f64, f64::from(r.reward)), trial_rgb(r, ranks)))
        .collect();
    chart.draw_series(
        points
            .iter()
            .map(|&(p, rgb)| Circle::new(p, TRIAL_DOT as u32, rgb.filled())),
    )?;
    drawn.marks = points
        .iter()
        .map(|(p, _)| PixelRect::around(chart.backend_coord(p), TRIAL_DOT))
        .collect();
    if let Some(ideal) = panel.ideal {
        let swap = f64::from(run.arena.change_trial().min(run.trials.len() as u32));
        let Swatch::Dashed { dash, gap, width } = IDEAL_LINE else {
            unreachable!("the ideal line is dashed")
        };
        for (from, to, y) in [(0.0, swap, ideal.first), (swap, end, ideal.second)] {
            if to > from {
                chart.draw_series(DashedLineSeries::new(
                    vec![(from, y), (to, y)],
                    dash,
                    gap,
                    BLACK.stroke_width(width),
                ))?;
            }
        }
    }
    draw_swap(
        &mut chart,
        run.arena.change_trial(),
        trials,
        (lo, hi),
        &mut Vec::new(),
        change_name(Some(&run.arena)),
    )?;
    Ok(drawn)
}
