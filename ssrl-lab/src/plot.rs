//! What the figures share: text, axes with ticks, legends.
//!
//! Plotters draws the lines, points and areas; every piece of text is laid out and
//! rasterised here with `ab_glyph` from the Ubuntu Light font that the
//! `epaint_default_fonts` crate ships (no system font needed). Plotters 0.3.7's own
//! `ab_glyph` text drops each glyph's left side bearing, which spreads letters
//! apart ("lifet ime"); here every glyph sits at its advance-and-kerning position.
//! Axes are drawn here too, with ticks at round values that always fit the range,
//! so a one-trial run gets ticks 0 and 1, not 0.0, 0.2, …

use std::ops::Range;
use std::path::Path;
use std::sync::OnceLock;

use ab_glyph::{Font, FontRef, PxScale, ScaleFont, point};
use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use crate::error::SimError;
use crate::layout::{LegendLayout, PixelRect, place_legend};

/// Where a text's anchor sits in its box.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Anchor {
    /// Left edge (horizontal) or top edge (vertical).
    Start,
    /// The middle.
    Middle,
    /// Right edge (horizontal) or bottom edge (vertical).
    End,
}

/// How a text is drawn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TextStyle {
    /// Height in pixels.
    pub size: f32,
    /// Colour.
    pub colour: RGBColor,
    /// Horizontal anchor (along the text).
    pub along: Anchor,
    /// Vertical anchor (across the text).
    pub across: Anchor,
    /// Rotated a quarter turn counter-clockwise (reading upwards), as a y-axis title.
    pub upwards: bool,
}

impl TextStyle {
    /// Black text of `size` px, anchored at its top-left corner.
    pub const fn new(size: f32) -> TextStyle {
        TextStyle {
            size,
            colour: BLACK,
            along: Anchor::Start,
            across: Anchor::Start,
            upwards: false,
        }
    }
    /// With anchors.
    pub const fn anchored(self, along: Anchor, across: Anchor) -> TextStyle {
        TextStyle {
            along,
            across,
            ..self
        }
    }
    /// Reading upwards.
    pub const fn upwards(self) -> TextStyle {
        TextStyle {
            upwards: true,
            ..self
        }
    }
}

fn font() -> Option<&'static FontRef<'static>> {
    static FONT: OnceLock<Option<FontRef<'static>>> = OnceLock::new();
    FONT.get_or_init(|| FontRef::try_from_slice(epaint_default_fonts::UBUNTU_LIGHT).ok())
        .as_ref()
}

/// The combining macron (r̄, the paper's expected reward): the font has no glyph for
/// it, so it is drawn as a spacing macron centred over the letter before it.
const COMBINING_MACRON: char = '\u{304}';
const MACRON: char = '\u{af}';

/// The width of `text` at `size` px.
pub fn text_width(text: &str, size: f32) -> f32 {
    let Some(font) = font() else { return 0.0 };
    let scaled = font.as_scaled(PxScale::from(size));
    let mut caret = 0.0;
    let mut previous = None;
    for c in text.chars().filter(|&c| c != COMBINING_MACRON) {
        let id = scaled.glyph_id(c);
        if let Some(p) = previous {
            caret += scaled.kern(p, id);
        }
        caret += scaled.h_advance(id);
        previous = Some(id);
    }
    caret
}

fn offset(anchor: Anchor, extent: f32) -> f32 {
    match anchor {
        Anchor::Start => 0.0,
        Anchor::Middle => -0.5 * extent,
        Anchor::End => -extent,
    }
}

/// Draws `text` into `area` with its anchor at `at`, in the backend's pixel coordinates.
pub fn draw_text<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    text: &str,
    at: (i32, i32),
    style: TextStyle,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let Some(font) = font() else { return Ok(()) };
    let scale = PxScale::from(style.size);
    let scaled = font.as_scaled(scale);
    let (ascent, height) = (scaled.ascent(), scaled.ascent() - scaled.descent());
    let width = text_width(text, style.size);
    let (dx, dy) = (offset(style.along, width), offset(style.across, height));
    let base = area.get_base_pixel();
    let mut caret = 0.0;
    let mut previous = None;
    // Where the last letter started and its advance: a macron is centred on it.
    let mut last_letter = (0.0, 0.0);
    for c in text.chars() {
        let glyph = if c == COMBINING_MACRON {
            let id = scaled.glyph_id(MACRON);
            let x = last_letter.0 + 0.5 * (last_letter.1 - scaled.h_advance(id));
            id.with_scale_and_position(scale, point(x, ascent))
        } else {
            let id = scaled.glyph_id(c);
            if let Some(p) = previous {
                caret += scaled.kern(p, id);
            }
            previous = Some(id);
            last_letter = (caret, scaled.h_advance(id));
            caret += scaled.h_advance(id);
            id.with_scale_and_position(scale, point(last_letter.0, ascent))
        };
        let Some(outline) = font.outline_glyph(glyph) else {
            continue; // a space
        };
        let bounds = outline.px_bounds();
        let mut pixels = Vec::new();
        outline.draw(|x, y, coverage| {
            // Position in the text's own box: the glyph's bounds place it.
            let (tx, ty) = (bounds.min.x + x as f32 + dx, bounds.min.y + y as f32 + dy);
            let (px, py) = if style.upwards {
                (at.0 as f32 + ty, at.1 as f32 - tx)
            } else {
                (at.0 as f32 + tx, at.1 as f32 + ty)
            };
            pixels.push(((px as i32, py as i32), coverage));
        });
        for ((x, y), coverage) in pixels {
            if coverage > 0.0 {
                area.draw_pixel(
                    (x - base.0, y - base.1),
                    &style.colour.mix(f64::from(coverage.min(1.0))),
                )?;
            }
        }
    }
    Ok(())
}

/// Round tick values over [`lo`, `hi`]: steps of 1, 2 or 5 × 10ᵏ, about `count` of
/// them, never finer than `min_step` (1 for a count such as trials).
pub fn ticks(lo: f64, hi: f64, count: usize, min_step: f64) -> Vec<f64> {
    if !(lo.is_finite() && hi.is_finite() && hi > lo) {
        return vec![lo];
    }
    let rough = (hi - lo) / count.max(1) as f64;
    let magnitude = 10f64.powf(rough.log10().floor());
    // The round step nearest the rough one (by ratio), never below `min_step`.
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * magnitude)
        .filter(|s| *s >= min_step)
        .min_by(|a, b| (a / rough).ln().abs().total_cmp(&(b / rough).ln().abs()))
        .unwrap_or(min_step);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    (first..=last).map(|k| k as f64 * step).collect()
}

/// A tick's text: as many decimals as the step needs, and no "-0".
pub fn tick_label(value: f64, step: f64) -> String {
    let decimals = if step >= 1.0 {
        0
    } else {
        (-step.log10()).ceil().max(0.0) as usize
    };
    let value = if value.abs() < 1e-9 * step.max(1e-12) {
        0.0
    } else {
        value
    };
    format!("{value:.decimals$}")
}

/// A y range over `values` with a margin, at least `min_span` wide around them.
pub fn fit_range(values: impl Iterator<Item = f64>, min_span: f64) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in values.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !(lo.is_finite() && hi.is_finite()) {
        return (0.0, 1.0);
    }
    let margin = 0.06 * (hi - lo).max(min_span);
    let (lo, hi) = (lo - margin, hi + margin);
    if hi - lo < min_span {
        let centre = 0.5 * (lo + hi);
        (centre - 0.5 * min_span, centre + 0.5 * min_span)
    } else {
        (lo, hi)
    }
}

/// A cartesian chart over f64 × f64.
pub type Chart<'a, DB> = ChartContext<'a, DB, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// Turns a plotters error while drawing `path` into the [`SimError`] that names it.
pub fn plot_error(path: &Path) -> impl Fn(&dyn std::fmt::Display) -> SimError + '_ {
    move |e| SimError::Plot {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

/// Draws a centred title at the top of `root`.
pub fn title<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    text: &str,
    size: f32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (width, _) = root.dim_in_pixel();
    let base = root.get_base_pixel();
    draw_text(
        root,
        text,
        (base.0 + width as i32 / 2, base.1 + 8),
        TextStyle::new(size).anchored(Anchor::Middle, Anchor::Start),
    )
}

/// The chart of a whole-figure plot under a [`title`]: the margins every such figure
/// shares, `y_label_area` px for the y tick labels and title.
pub fn titled_chart<'a, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, Shift>,
    x: Range<f64>,
    y: Range<f64>,
    y_label_area: u32,
) -> Result<Chart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    chart_with_right_margin(root, x, y, y_label_area, 30)
}

/// A [`titled_chart`] with `right` px to the right of its plot area.
fn chart_with_right_margin<'a, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, Shift>,
    x: Range<f64>,
    y: Range<f64>,
    y_label_area: u32,
    right: u32,
) -> Result<Chart<'a, DB>, DrawingAreaErrorKind<DB::ErrorType>> {
    ChartBuilder::on(root)
        .margin_top(44)
        .margin_right(right)
        .margin_left(14)
        .margin_bottom(10)
        .x_label_area_size(52)
        .y_label_area_size(y_label_area)
        .build_cartesian_2d(x, y)
}

/// How the high/low swap is drawn in every figure (and its legend swatch): a grey
/// dashed vertical line; one style, so a reader learns it once.
pub const SWAP_LINE: Swatch = Swatch::Dashed {
    dash: 6,
    gap: 4,
    width: 2,
};
/// The swap line's colour.
pub const SWAP_RGB: RGBColor = RGBColor(110, 110, 110);

/// The high/low swap of a lifetime of `trials` trials as a [`SWAP_LINE`] from `lo` to
/// `hi`, with its `legend` entry (which names the trial); nothing when the swap is not
/// inside the plot.
pub fn draw_swap<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    swap_trial: u32,
    trials: usize,
    (lo, hi): (f64, f64),
    legend: &mut Vec<LegendEntry>,
    what: &str,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let Some(entry) = swap_entry(swap_trial, trials, what) else {
        return Ok(());
    };
    let swap = f64::from(swap_trial);
    let Swatch::Dashed { dash, gap, width } = SWAP_LINE else {
        unreachable!("the swap line is dashed")
    };
    chart.draw_series(DashedLineSeries::new(
        vec![(swap, lo), (swap, hi)],
        dash,
        gap,
        SWAP_RGB.stroke_width(width),
    ))?;
    legend.push(entry);
    Ok(())
}

/// What the line marks in the lights task: the highest and lowest light values swap.
pub const LIGHTS_SWAP: &str = "high/low swap";
/// What the line marks in the obstacle task: the second layout replaces the first.
pub const OBSTACLES_CHANGE: &str = "layout change";

/// The legend entry of [`draw_swap`]'s line, `what` it marks ([`LIGHTS_SWAP`],
/// [`OBSTACLES_CHANGE`]) and the first trial after it; `None` when that is not inside a
/// lifetime of `trials` trials.
pub fn swap_entry(swap_trial: u32, trials: usize, what: &str) -> Option<LegendEntry> {
    (swap_trial != 0 && (swap_trial as usize) < trials).then(|| {
        LegendEntry::new(
            format!("{what} (from trial {swap_trial})"),
            SWAP_RGB,
            SWAP_LINE,
        )
    })
}

/// The axes of a chart: grid, frame, tick labels and titles.
pub struct Axes<'a> {
    /// The x ticks.
    pub x_ticks: Vec<f64>,
    /// The y ticks.
    pub y_ticks: Vec<f64>,
    /// The x axis title.
    pub x_title: &'a str,
    /// The y axis title.
    pub y_title: &'a str,
    /// Tick label size, px.
    pub label_size: f32,
}

const GRID: RGBColor = RGBColor(222, 222, 222);

/// Draws `axes` on `chart`, whose drawing area is (a part of) `root`.
pub fn draw_axes<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    chart: &mut Chart<'_, DB>,
    axes: &Axes<'_>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (xr, yr) = (chart.x_range(), chart.y_range());
    for &x in &axes.x_ticks {
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(x, yr.start), (x, yr.end)],
            GRID,
        )))?;
    }
    for &y in &axes.y_ticks {
        chart.draw_series(std::iter::once(PathElement::new(
            vec![(xr.start, y), (xr.end, y)],
            GRID,
        )))?;
    }
    chart.draw_series(std::iter::once(Rectangle::new(
        [(xr.start, yr.start), (xr.end, yr.end)],
        BLACK.stroke_width(1),
    )))?;
    let step = |t: &[f64]| if t.len() > 1 { t[1] - t[0] } else { 1.0 };
    let label = TextStyle::new(axes.label_size);
    let (x_step, y_step) = (step(&axes.x_ticks), step(&axes.y_ticks));
    for &x in &axes.x_ticks {
        let (px, py) = chart.backend_coord(&(x, yr.start));
        draw_text(
            root,
            &tick_label(x, x_step),
            (px, py + 5),
            label.anchored(Anchor::Middle, Anchor::Start),
        )?;
    }
    let mut widest = 0.0f32;
    for &y in &axes.y_ticks {
        let (px, py) = chart.backend_coord(&(xr.start, y));
        let text = tick_label(y, y_step);
        widest = widest.max(text_width(&text, axes.label_size));
        draw_text(
            root,
            &text,
            (px - 6, py),
            label.anchored(Anchor::End, Anchor::Middle),
        )?;
    }
    let (left, bottom) = chart.backend_coord(&(xr.start, yr.start));
    let (right, top) = chart.backend_coord(&(xr.end, yr.end));
    let title = TextStyle::new(axes.label_size + 1.0);
    draw_text(
        root,
        axes.x_title,
        (
            (left + right) / 2,
            bottom + 5 + (1.4 * axes.label_size) as i32,
        ),
        title.anchored(Anchor::Middle, Anchor::Start),
    )?;
    draw_text(
        root,
        axes.y_title,
        (left - 12 - widest as i32, (top + bottom) / 2),
        title.anchored(Anchor::Middle, Anchor::End).upwards(),
    )?;
    Ok(())
}

/// What a legend entry's swatch looks like: as the data it names is drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Swatch {
    /// A solid line.
    Line,
    /// A dashed line: `dash` px drawn, `gap` px left, `width` px thick.
    Dashed {
        /// Drawn length of each dash.
        dash: u32,
        /// Length between dashes.
        gap: u32,
        /// Thickness.
        width: u32,
    },
    /// A filled box (an area).
    Area,
    /// A filled dot (a marker).
    Dot,
    /// No swatch: the entry is text only.
    Text,
}

/// One legend entry: a swatch and its text.
pub struct LegendEntry {
    /// The text.
    pub text: String,
    /// The swatch colour.
    pub colour: RGBAColor,
    /// The swatch's kind.
    pub swatch: Swatch,
}

impl LegendEntry {
    /// An entry with a `swatch` of `colour`.
    pub fn new(text: impl Into<String>, colour: impl Color, swatch: Swatch) -> LegendEntry {
        LegendEntry {
            text: text.into(),
            colour: colour.to_rgba(),
            swatch,
        }
    }
}

/// The width of [`draw_legend`]'s box, px: the widest text, the swatch and the padding.
pub fn legend_width(entries: &[LegendEntry], size: f32) -> i32 {
    entries
        .iter()
        .map(|e| text_width(&e.text, size))
        .fold(0.0f32, f32::max) as i32
        + 48
}

/// The size of [`draw_legend`]'s box, px.
pub fn legend_size(entries: &[LegendEntry], size: f32) -> (i32, i32) {
    let row = (1.5 * size) as i32;
    (legend_width(entries, size), row * entries.len() as i32 + 10)
}

/// Draws a legend box with its top-left corner at `at` (pixels), one entry a row, and
/// says where.
pub fn draw_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    at: (i32, i32),
    size: f32,
) -> Result<LegendLayout, DrawingAreaErrorKind<DB::ErrorType>> {
    let row = (1.5 * size) as i32;
    let places: Vec<(i32, i32)> = (0..entries.len()).map(|i| (0, row * i as i32)).collect();
    draw_legend_at(root, entries, at, size, legend_size(entries, size), &places)
}

/// Draws a legend box with its top-left corner at `at` whose entries run left to
/// right, a new row whenever the next would pass `max_width` px: a caption-wide legend
/// under a title or a figure.
pub fn draw_legend_rows<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    at: (i32, i32),
    size: f32,
    max_width: i32,
) -> Result<LegendLayout, DrawingAreaErrorKind<DB::ErrorType>> {
    let (places, box_size) = legend_rows(entries, size, max_width);
    draw_legend_at(root, entries, at, size, box_size, &places)
}

/// The size of [`draw_legend_rows`]'s box, px.
pub fn legend_rows_size(entries: &[LegendEntry], size: f32, max_width: i32) -> (i32, i32) {
    legend_rows(entries, size, max_width).1
}

/// Where each entry of [`draw_legend_rows`] sits in its box, and the box's size.
fn legend_rows(
    entries: &[LegendEntry],
    size: f32,
    max_width: i32,
) -> (Vec<(i32, i32)>, (i32, i32)) {
    let row = (1.5 * size) as i32;
    let (mut x, mut y, mut widest) = (0, 0, 0);
    let mut places = Vec::new();
    for entry in entries {
        // Swatch and padding, as in `legend_width`, then room before the next entry.
        let width = text_width(&entry.text, size) as i32 + 48;
        if x > 0 && x + width > max_width {
            (x, y) = (0, y + row);
        }
        places.push((x, y));
        x += width + 8;
        widest = widest.max(x - 8);
    }
    let rows = if entries.is_empty() { 0 } else { y + row };
    (places, (widest, rows + 10))
}

/// Draws the box, then each entry at its place (relative to the box's top left).
fn draw_legend_at<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    at: (i32, i32),
    size: f32,
    (width, height): (i32, i32),
    places: &[(i32, i32)],
) -> Result<LegendLayout, DrawingAreaErrorKind<DB::ErrorType>> {
    let row = (1.5 * size) as i32;
    let base = root.get_base_pixel();
    let drawn = LegendLayout {
        entries: entries.iter().map(|e| e.text.clone()).collect(),
        rect: PixelRect::at(at, (width, height)),
    };
    let at = (at.0 - base.0, at.1 - base.1);
    root.draw(&Rectangle::new(
        [at, (at.0 + width, at.1 + height)],
        WHITE.mix(0.9).filled(),
    ))?;
    root.draw(&Rectangle::new(
        [at, (at.0 + width, at.1 + height)],
        BLACK.stroke_width(1),
    ))?;
    for (entry, &(dx, dy)) in entries.iter().zip(places) {
        let y = at.1 + 5 + dy + row / 2;
        let (from, to) = (at.0 + dx + 8, at.0 + dx + 32);
        match entry.swatch {
            Swatch::Area => {
                root.draw(&Rectangle::new(
                    [(from, y - 5), (to, y + 5)],
                    entry.colour.filled(),
                ))?;
            }
            Swatch::Line => root.draw(&PathElement::new(
                vec![(from, y), (to, y)],
                entry.colour.stroke_width(3),
            ))?,
            Swatch::Dashed { dash, gap, width } => {
                let mut x = from;
                while x < to {
                    let end = (x + dash as i32).min(to);
                    root.draw(&PathElement::new(
                        vec![(x, y), (end, y)],
                        entry.colour.stroke_width(width),
                    ))?;
                    x = end + gap as i32;
                }
            }
            Swatch::Dot => {
                root.draw(&Circle::new(((from + to) / 2, y), 4, entry.colour.filled()))?
            }
            Swatch::Text => {}
        }
        draw_text(
            root,
            &entry.text,
            (at.0 + dx + 40 + base.0, y + base.1),
            TextStyle::new(size).anchored(Anchor::Start, Anchor::Middle),
        )?;
    }
    Ok(drawn)
}

/// The pixel rectangle of `chart`'s plot area (inside its frame).
pub fn plot_area<DB: DrawingBackend>(chart: &Chart<'_, DB>) -> PixelRect {
    let (x, y) = (chart.x_range(), chart.y_range());
    let (left, top) = chart.backend_coord(&(x.start, y.end));
    let (right, bottom) = chart.backend_coord(&(x.end, y.start));
    PixelRect {
        left,
        top,
        right,
        bottom,
    }
}

/// Pixels between a legend and the plot's frame.
pub const LEGEND_GAP: i32 = 8;

/// A [`titled_chart`] and where its legend of `legend_size` px goes so that it covers
/// no data: the first plot corner clear of every box `marks` gives for the chart
/// ([`place_legend`]), else to the right of the plot area, the chart narrowed to make
/// room. Either way no data mark is under it, whatever the data.
pub fn titled_chart_with_legend<'a, DB: DrawingBackend>(
    root: &'a DrawingArea<DB, Shift>,
    x: Range<f64>,
    y: Range<f64>,
    y_label_area: u32,
    legend_size: (i32, i32),
    marks: impl Fn(&Chart<'_, DB>) -> Vec<PixelRect>,
) -> Result<(Chart<'a, DB>, PixelRect), DrawingAreaErrorKind<DB::ErrorType>> {
    let chart = titled_chart(root, x.clone(), y.clone(), y_label_area)?;
    let inside = place_legend(plot_area(&chart), legend_size, LEGEND_GAP, &marks(&chart));
    if let Some(rect) = inside {
        return Ok((chart, rect));
    }
    let right = 30 + legend_size.0.max(0) as u32 + LEGEND_GAP as u32;
    let chart = chart_with_right_margin(root, x, y, y_label_area, right)?;
    let plot = plot_area(&chart);
    let rect = PixelRect::at((plot.right + 2 * LEGEND_GAP, plot.top), legend_size);
    Ok((chart, rect))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_inside_the_range() {
        let labels = |t: Vec<f64>| {
            let step = if t.len() > 1 { t[1] - t[0] } else { 1.0 };
            t.iter().map(|&v| tick_label(v, step)).collect::<Vec<_>>()
        };
        assert_eq!(
            labels(ticks(0.0, 4000.0, 8, 1.0)),
            [
                "0", "500", "1000", "1500", "2000", "2500", "3000", "3500", "4000"
            ]
        );
        assert_eq!(
            labels(ticks(0.0, 1.0, 8, 1.0)),
            ["0", "1"],
            "a 1-trial run: whole trials only"
        );
        assert_eq!(
            labels(ticks(-0.3, 1.0, 6, 0.0)),
            ["-0.2", "0.0", "0.2", "0.4", "0.6", "0.8", "1.0"]
        );
        assert_eq!(tick_label(-0.0000000001, 0.2), "0.0");
        assert_eq!(tick_label(3500.0, 500.0), "3500");
    }

    #[test]
    fn kerned_text_is_about_as_wide_as_its_letters() {
        let w = text_width("lifetimes", 16.0);
        assert!(w > 40.0 && w < 90.0, "{w}");
        assert!(text_width("ab", 16.0) < text_width("a b", 16.0));
    }

    #[test]
    fn r_bar_is_drawn_with_the_font_s_own_macron() {
        let font = font().expect("the font loads");
        assert_eq!(
            font.glyph_id(COMBINING_MACRON).0,
            0,
            "the font has no combining macron: if it gains one, draw it"
        );
        assert_ne!(font.glyph_id(MACRON).0, 0);
        // The macron sits on the r and takes no room of its own.
        assert_eq!(text_width("r̄ = 1", 16.0), text_width("r = 1", 16.0));
    }

    #[test]
    fn a_fitted_range_covers_the_data_with_a_margin() {
        let (lo, hi) = fit_range([-0.25, 0.9].into_iter(), 0.5);
        assert!(lo < -0.25 && hi > 0.9 && hi - lo < 1.4, "{lo} {hi}");
        let (lo, hi) = fit_range([0.3, 0.3].into_iter(), 0.5);
        assert!((hi - lo - 0.5).abs() < 1e-12 && lo < 0.3 && hi > 0.3);
    }
}
