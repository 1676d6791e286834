//! The paper's Fig. 2: recorded trials in the arena, with a legend that says what every
//! mark is; in the style of [`crate::plot`], returning a [`FigureLayout`].

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::error::SimError;
use crate::experiment::RecordedTrial;
use crate::layout::{FigureLayout, PanelLayout, PixelRect};
use crate::plot::{
    Anchor, LegendEntry, Swatch, TextStyle, draw_legend_rows, draw_text, legend_rows_size,
    plot_area, plot_error, title,
};
use ssrl_arena::geometry::{ArenaGeometry, Point};
use ssrl_arena::lifetime::{LightLayout, colour_name};
use ssrl_nostd::paper::vision::LightColour;

/// Colour of a light as drawn in the arena.
fn light_rgb(colour: LightColour) -> RGBColor {
    match colour {
        LightColour::Red => RGBColor(220, 30, 30),
        LightColour::Green => RGBColor(30, 160, 30),
        LightColour::Blue => RGBColor(30, 60, 220),
    }
}

const START_RGB: RGBColor = RGBColor(220, 20, 20);
const END_RGB: RGBColor = RGBColor(20, 170, 20);
/// The grey of a step, from light (early) to dark (late).
const STEP_GREY: (f64, f64) = (210.0, 40.0);
/// The arena's drawn side and the panel's size, px.
const PANEL: (u32, u32) = (560, 560);
/// The two text lines under each arena.
const FOOTER: u32 = 64;
const LEGEND_SIZE: f32 = 15.0;
/// Arena units of room around the walls: the lights' value labels sit there.
const PAD: f64 = 9.0;

/// One panel of Fig. 2.
pub struct TrajectoryPanel<'a> {
    /// The panel's title.
    pub title: String,
    /// The recorded trial.
    pub trial: &'a RecordedTrial,
}

/// What Fig. 2's marks mean: the start and end dots, the grey path and its ticks, the
/// numbers by the lights (each light's value at the panel's trial, which tells the
/// lights' worth after the swap), and r̄ when a panel shows r − r̄.
fn legend(layout: &LightLayout, panels: &[TrajectoryPanel<'_>]) -> Vec<LegendEntry> {
    let swap = match layout.swap_trial {
        u32::MAX => "they never swap".to_string(),
        t => format!("high and low swap from trial {t}"),
    };
    let mut entries = vec![
        LegendEntry::new("start", START_RGB, Swatch::Dot),
        LegendEntry::new("end", END_RGB, Swatch::Dot),
        LegendEntry::new(
            "the robot's centre each step, light grey early to dark grey late; ticks: heading",
            RGBColor(120, 120, 120),
            Swatch::Line,
        ),
        LegendEntry::new(
            format!("number by a light: its value at the panel's trial ({swap})"),
            BLACK,
            Swatch::Text,
        ),
    ];
    if panels.iter().any(|p| p.trial.expected_reward.is_some()) {
        entries.push(LegendEntry::new(
            "r: the trial's reward; r̄: the expected reward (the learner's sliding-window mean before the trial)",
            BLACK,
            Swatch::Text,
        ));
    }
    entries
}

/// Fig. 2: recorded trials in the arena: walls, lights with their values at the trial,
/// each step's position (light grey early, dark grey late) and heading, start in red,
/// end in green; a legend under the panels says so.
pub fn trajectories(
    path: &Path,
    arena: &ArenaGeometry,
    layout: &LightLayout,
    body_radius: f32,
    panels: &[TrajectoryPanel<'_>],
) -> Result<FigureLayout, SimError> {
    let err = plot_error(path);
    let cols = panels.len().max(1);
    let width = PANEL.0 * cols as u32;
    let entries = legend(layout, panels);
    let legend_width = width as i32 - 40;
    let legend_height = legend_rows_size(&entries, LEGEND_SIZE, legend_width).1 as u32;
    let panels_height = PANEL.1 + FOOTER;
    let size = (width, panels_height + legend_height + 16);
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let (top, bottom) = root.split_vertically(panels_height);
    let mut drawn = Vec::new();
    for (area, panel) in top.split_evenly((1, cols)).iter().zip(panels) {
        drawn.push(draw_trajectory(area, arena, layout, body_radius, panel).map_err(|e| err(&e))?);
    }
    let at = (20, bottom.get_base_pixel().1);
    let legend =
        draw_legend_rows(&bottom, &entries, at, LEGEND_SIZE, legend_width).map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(FigureLayout {
        size,
        title: String::new(),
        legend: Some(legend),
        panels: drawn,
    })
}

fn draw_trajectory<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    arena: &ArenaGeometry,
    layout: &LightLayout,
    body_radius: f32,
    panel: &TrajectoryPanel<'_>,
) -> Result<PanelLayout, DrawingAreaErrorKind<DB::ErrorType>> {
    let side = f64::from(arena.side);
    let (plot, footer) = area.split_vertically(PANEL.1);
    title(&plot, &panel.title, 18.0)?;
    let range = -PAD..side + PAD;
    let mut chart = ChartBuilder::on(&plot)
        .margin(12)
        .margin_top(30)
        .build_cartesian_2d(range.clone(), range)?;
    chart.draw_series(std::iter::once(Rectangle::new(
        [(0.0, 0.0), (side, side)],
        RGBColor(150, 150, 150).stroke_width(3),
    )))?;
    let trial = panel.trial.trial;
    let mut texts = Vec::new();
    let to_world = |x: f32, y: f32| {
        let p = arena
            .light_wall
            .to_world_frame(Point::new(x, y), arena.side);
        (f64::from(p.x), f64::from(p.y))
    };
    for (position, &colour) in layout.colours.as_slice().iter().enumerate() {
        // The light's segment, drawn 3 cm thick across its wall, and its value now
        // just outside the wall.
        let (left, right) = arena.light_span(position);
        chart.draw_series(std::iter::once(Rectangle::new(
            [
                to_world(left, arena.side - 1.5),
                to_world(right, arena.side + 1.5),
            ],
            light_rgb(colour).filled(),
        )))?;
        let value = layout.value_at_position(position, trial);
        let label = format!("{value}");
        let at = chart.backend_coord(&to_world(0.5 * (left + right), arena.side + 5.0));
        draw_text(
            &plot,
            &label,
            at,
            TextStyle::new(16.0).anchored(Anchor::Middle, Anchor::Middle),
        )?;
        texts.push(format!("{} light: {label}", colour_name(colour)));
    }
    let poses = &panel.trial.poses;
    let n = poses.len().max(2) as f64;
    let r = f64::from(body_radius);
    let mut marks = Vec::new();
    for (i, pose) in poses.iter().enumerate() {
        let (light, dark) = STEP_GREY;
        let shade = (light - (light - dark) * i as f64 / (n - 1.0)) as u8;
        let grey = RGBColor(shade, shade, shade);
        let (x, y) = (f64::from(pose.position.x), f64::from(pose.position.y));
        let (sin, cos) = f64::from(pose.heading).sin_cos();
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(x, y), (x + r * cos, y + r * sin)],
            grey.stroke_width(1),
        )))?;
        chart.draw_series(std::iter::once(Circle::new((x, y), 2, grey.filled())))?;
        marks.push(PixelRect::around(chart.backend_coord(&(x, y)), 2));
    }
    if let (Some(first), Some(last)) = (poses.first(), poses.last()) {
        for (pose, rgb) in [(last, END_RGB), (first, START_RGB)] {
            let (x, y) = (f64::from(pose.position.x), f64::from(pose.position.y));
            chart.draw_series(std::iter::once(Circle::new((x, y), 6, rgb.filled())))?;
            marks.push(PixelRect::around(chart.backend_coord(&(x, y)), 6));
        }
    }
    let outcome = &panel.trial.outcome;
    let reached = match outcome.reached {
        Some((c, v)) => format!(
            "reached the {} light, worth {v} at this trial",
            colour_name(c)
        ),
        None => "reached no light (timeout)".to_string(),
    };
    let reward = match panel.trial.expected_reward {
        Some(e) => format!(
            "r = {:.3}   r̄ = {e:.3}   r − r̄ = {:.3}",
            outcome.reward,
            outcome.reward - e
        ),
        None => format!("r = {:.3}", outcome.reward),
    };
    let lines = [format!("{} steps; {reached}", outcome.steps), reward];
    let base = footer.get_base_pixel();
    for (i, line) in lines.iter().enumerate() {
        draw_text(
            &footer,
            line,
            (base.0 + 20, base.1 + 4 + 26 * i as i32),
            TextStyle::new(17.0),
        )?;
    }
    texts.extend(lines);
    Ok(PanelLayout {
        title: panel.title.clone(),
        plot_area: plot_area(&chart),
        x_range: (-PAD, side + PAD),
        y_range: (-PAD, side + PAD),
        marks,
        legend: None,
        texts,
    })
}
