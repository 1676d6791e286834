//! The paper's figures as PNG, drawn with plotters' bitmap backend; text, axes and
//! legends come from [`crate::plot`].

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::SimError;
use crate::experiment::{LifetimeRun, RecordedTrial, TrialRecord};
use crate::ideal::IdealHalves;
use crate::plot::{
    Axes, LegendEntry, TextStyle, draw_axes, draw_legend, draw_swap, draw_text, fit_range,
    plot_error, ticks, title, titled_chart,
};
use ssrl_arena::geometry::{ArenaGeometry, Point};
use ssrl_arena::lifetime::LightLayout;
use ssrl_nostd::paper::vision::LightColour;

/// Trials per smoothing block in Fig. 3b/3c.
pub const SMOOTHING_BLOCK: usize = 20;

/// Colour of a light as drawn in the arena.
fn light_rgb(colour: LightColour) -> RGBColor {
    match colour {
        LightColour::Red => RGBColor(220, 30, 30),
        LightColour::Green => RGBColor(30, 160, 30),
        LightColour::Blue => RGBColor(30, 60, 220),
    }
}

/// The paper's Fig. 4 convention: red = the light then worth the most (0.9), green =
/// the middle one (0.5), blue = the least (0.1) — not the light's real colour; black =
/// no light.
fn rank_rgb(record: &TrialRecord, (high, low): (f32, f32)) -> RGBColor {
    match record.reached {
        None => RGBColor(0, 0, 0),
        Some((_, v)) if v == high => RGBColor(220, 30, 30),
        Some((_, v)) if v == low => RGBColor(30, 60, 220),
        Some(_) => RGBColor(30, 160, 30),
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

/// The trial axis of a lifetime of `trials` trials: 0 … `trials`, whole trials.
fn trial_axis(trials: usize) -> (f64, Vec<f64>) {
    let end = trials.max(1) as f64;
    (end, ticks(0.0, end, 8, 1.0))
}

/// Fig. 3a: each lifetime's mean reward, one series per condition (`(name, means)`);
/// the baseline (the random control) is drawn in its own colour.
pub fn lifetime_means(path: &Path, series: &[(&str, &[f64])]) -> Result<(), SimError> {
    let err = plot_error(path);
    let root = BitMapBackend::new(path, (900, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    title(&root, "Fig. 3a: mean reward per lifetime", 24.0).map_err(|e| err(&e))?;
    let n = series.iter().map(|s| s.1.len()).max().unwrap_or(0).max(1);
    let (lo, hi) = fit_range(series.iter().flat_map(|s| s.1.iter()).copied(), 0.5);
    let mut chart = ChartBuilder::on(&root)
        .margin_top(46)
        .margin_right(24)
        .margin_left(14)
        .margin_bottom(10)
        .x_label_area_size(52)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.5f64..n as f64 - 0.5, lo..hi)
        .map_err(|e| err(&e))?;
    let axes = Axes {
        x_ticks: ticks(0.0, (n - 1) as f64, 10, 1.0),
        y_ticks: ticks(lo, hi, 6, 0.0),
        x_title: "lifetime (0-based, as in trials.csv)",
        y_title: "mean reward per trial",
        label_size: 16.0,
    };
    draw_axes(&root, &mut chart, &axes).map_err(|e| err(&e))?;
    let mut palette = SERIES_RGB.iter().cycle();
    let mut legend = Vec::new();
    for &(name, values) in series {
        let rgb = if name == crate::conditions::BASELINE {
            RANDOM_RGB
        } else {
            *palette.next().unwrap_or(&LEARNER_RGB)
        };
        let points: Vec<(f64, f64)> = values
            .iter()
            .enumerate()
            .map(|(i, &v)| (i as f64, v))
            .collect();
        chart
            .draw_series(LineSeries::new(points.clone(), rgb.stroke_width(2)))
            .map_err(|e| err(&e))?;
        chart
            .draw_series(points.iter().map(|&p| Circle::new(p, 4, rgb.filled())))
            .map_err(|e| err(&e))?;
        legend.push(LegendEntry {
            text: format!("{name} (mean {:.3})", crate::stats::mean(values)),
            colour: rgb.to_rgba(),
            filled: false,
        });
    }
    let (right, top) = chart.backend_coord(&(n as f64 - 0.5, hi));
    let width = legend
        .iter()
        .map(|e| crate::plot::text_width(&e.text, 16.0))
        .fold(0.0f32, f32::max) as i32
        + 48;
    draw_legend(&root, &legend, (right - width - 8, top + 8), 16.0).map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))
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

/// Fig. 3b / 3c: reward per trial, mean ± sd over the lifetimes of one condition.
pub fn reward_per_trial(
    path: &Path,
    caption: &str,
    runs: &[&LifetimeRun],
    swap_trial: u32,
    learner_colour: bool,
) -> Result<(), SimError> {
    let err = plot_error(path);
    let bands = per_trial_bands(runs);
    let trials = runs.iter().map(|r| r.trials.len()).min().unwrap_or(1);
    let rgb = if learner_colour {
        LEARNER_RGB
    } else {
        RANDOM_RGB
    };
    let root = BitMapBackend::new(path, (1000, 520)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    title(&root, caption, 22.0).map_err(|e| err(&e))?;
    let (end, x_ticks) = trial_axis(trials);
    let (lo, hi) = fit_range(
        bands
            .iter()
            .flat_map(|&(_, m, s)| [m - s, m + s])
            .chain([0.0]),
        0.5,
    );
    let mut chart = titled_chart(&root, 0f64..end, lo..hi, 70).map_err(|e| err(&e))?;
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
                    .map(|&(x, m, _)| Circle::new((x, m), 4, rgb.filled())),
            )
            .map_err(|e| err(&e))?;
    }
    let mut legend = vec![
        LegendEntry {
            text: "mean".into(),
            colour: rgb.to_rgba(),
            filled: false,
        },
        LegendEntry {
            text: "± sd".into(),
            colour: rgb.mix(0.3),
            filled: true,
        },
    ];
    draw_swap(&mut chart, swap_trial, trials, (lo, hi), &mut legend).map_err(|e| err(&e))?;
    let (left, top) = chart.backend_coord(&(0.0, hi));
    draw_legend(&root, &legend, (left + 8, top + 8), 16.0).map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))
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

/// Fig. 4: one lifetime per panel, reward per trial coloured by the light reached.
pub fn lifetimes(path: &Path, panels: &[LifetimePanel<'_>]) -> Result<(), SimError> {
    let err = plot_error(path);
    let rows = panels.len().max(1);
    let root = BitMapBackend::new(path, (1000, 310 * rows as u32 + 44)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (header, body) = root.split_vertically(44);
    title(
        &header,
        "Fig. 4: reward per trial (red: the light then worth 0.9, green: 0.5, blue: 0.1, black: none; dashed: ideal non-learner)",
        16.0,
    )
    .map_err(|e| err(&e))?;
    // One trial axis and one reward axis for every panel, an empty one (no lifetime
    // of its kind) included.
    let trials = panels
        .iter()
        .filter_map(|p| p.run)
        .map(|r| r.trials.len())
        .max()
        .unwrap_or(1);
    let rewards = panels
        .iter()
        .filter_map(|p| p.run)
        .flat_map(|r| r.trials.iter().map(|t| f64::from(t.reward)))
        .chain(
            panels
                .iter()
                .filter_map(|p| p.ideal)
                .flat_map(|i| [i.first, i.second]),
        );
    let (lo, hi) = fit_range(rewards, 0.5);
    for (area, panel) in body.split_evenly((rows, 1)).iter().zip(panels) {
        draw_lifetime_panel(area, panel, trials, (lo, hi)).map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))
}

fn draw_lifetime_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &LifetimePanel<'_>,
    trials: usize,
    (lo, hi): (f64, f64),
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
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
    let Some(run) = panel.run else {
        return Ok(());
    };
    let ranks = run.layout.high_and_low;
    chart.draw_series(run.trials.iter().enumerate().map(|(t, r)| {
        Circle::new(
            (t as f64, f64::from(r.reward)),
            2,
            rank_rgb(r, ranks).filled(),
        )
    }))?;
    if let Some(ideal) = panel.ideal {
        let swap = f64::from(run.layout.swap_trial.min(run.trials.len() as u32));
        for (from, to, y) in [(0.0, swap, ideal.first), (swap, end, ideal.second)] {
            if to > from {
                chart.draw_series(DashedLineSeries::new(
                    vec![(from, y), (to, y)],
                    8,
                    5,
                    BLACK.stroke_width(2),
                ))?;
            }
        }
    }
    Ok(())
}

/// One panel of Fig. 2.
pub struct TrajectoryPanel<'a> {
    /// The panel's title.
    pub title: String,
    /// The recorded trial.
    pub trial: &'a RecordedTrial,
}

/// Fig. 2: recorded trials in the arena: walls, lights, each step's position
/// (light grey early, dark grey late) and heading, start in red, end in green.
pub fn trajectories(
    path: &Path,
    arena: &ArenaGeometry,
    layout: &LightLayout,
    body_radius: f32,
    panels: &[TrajectoryPanel<'_>],
) -> Result<(), SimError> {
    let err = plot_error(path);
    let cols = panels.len().max(1);
    let root = BitMapBackend::new(path, (560 * cols as u32, 640)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    for (area, panel) in root.split_evenly((1, cols)).iter().zip(panels) {
        draw_trajectory(area, arena, layout, body_radius, panel).map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))
}

fn draw_trajectory<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    arena: &ArenaGeometry,
    layout: &LightLayout,
    body_radius: f32,
    panel: &TrajectoryPanel<'_>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let side = f64::from(arena.side);
    let (plot, footer) = area.split_vertically(560);
    title(&plot, &panel.title, 18.0)?;
    let mut chart = ChartBuilder::on(&plot)
        .margin(12)
        .margin_top(36)
        .build_cartesian_2d(-2.0..side + 2.0, -2.0..side + 2.0)?;
    chart.draw_series(std::iter::once(Rectangle::new(
        [(0.0, 0.0), (side, side)],
        RGBColor(150, 150, 150).stroke_width(3),
    )))?;
    for (position, &colour) in layout.colours.as_slice().iter().enumerate() {
        // The light's segment, drawn 3 cm thick across its wall.
        let (left, right) = arena.light_span(position);
        let corner = |x: f32, y: f32| {
            let p = arena
                .light_wall
                .to_world_frame(Point::new(x, y), arena.side);
            (f64::from(p.x), f64::from(p.y))
        };
        chart.draw_series(std::iter::once(Rectangle::new(
            [
                corner(left, arena.side - 1.5),
                corner(right, arena.side + 1.5),
            ],
            light_rgb(colour).filled(),
        )))?;
    }
    let poses = &panel.trial.poses;
    let n = poses.len().max(2) as f64;
    let r = f64::from(body_radius);
    for (i, pose) in poses.iter().enumerate() {
        let shade = (210.0 - 170.0 * i as f64 / (n - 1.0)) as u8;
        let grey = RGBColor(shade, shade, shade);
        let (x, y) = (f64::from(pose.position.x), f64::from(pose.position.y));
        let (sin, cos) = f64::from(pose.heading).sin_cos();
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(x, y), (x + r * cos, y + r * sin)],
            grey.stroke_width(1),
        )))?;
        chart.draw_series(std::iter::once(Circle::new((x, y), 2, grey.filled())))?;
    }
    if let (Some(first), Some(last)) = (poses.first(), poses.last()) {
        for (pose, rgb) in [
            (last, RGBColor(20, 170, 20)),
            (first, RGBColor(220, 20, 20)),
        ] {
            let (x, y) = (f64::from(pose.position.x), f64::from(pose.position.y));
            chart.draw_series(std::iter::once(Circle::new((x, y), 6, rgb.filled())))?;
        }
    }
    let outcome = &panel.trial.outcome;
    let reached = match outcome.reached {
        Some((_, v)) => format!("r = {:.3} ({v})", outcome.reward),
        None => format!("r = {:.2} (no light)", outcome.reward),
    };
    let surprise = panel
        .trial
        .expected_reward
        .map(|e| format!("   r − R = {:.3}", outcome.reward - e))
        .unwrap_or_default();
    let base = footer.get_base_pixel();
    draw_text(
        &footer,
        &format!("Timestep: {}   {reached}{surprise}", outcome.steps),
        (base.0 + 20, base.1 + 20),
        TextStyle::new(18.0),
    )?;
    Ok(())
}
