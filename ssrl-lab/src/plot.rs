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

/// The width of `text` at `size` px.
pub fn text_width(text: &str, size: f32) -> f32 {
    let Some(font) = font() else { return 0.0 };
    let scaled = font.as_scaled(PxScale::from(size));
    let mut caret = 0.0;
    let mut previous = None;
    for c in text.chars() {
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
    for c in text.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = previous {
            caret += scaled.kern(p, id);
        }
        previous = Some(id);
        let glyph = id.with_scale_and_position(scale, point(caret, ascent));
        caret += scaled.h_advance(id);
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
pub fn plot_error(path: &Path) -> impl Fn(&dyn std::fmt::Debug) -> SimError + '_ {
    move |e| SimError::Plot {
        path: path.to_path_buf(),
        message: format!("{e:?}"),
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
    ChartBuilder::on(root)
        .margin_top(44)
        .margin_right(30)
        .margin_left(14)
        .margin_bottom(10)
        .x_label_area_size(52)
        .y_label_area_size(y_label_area)
        .build_cartesian_2d(x, y)
}

/// The high/low swap of a lifetime of `trials` trials as a dashed vertical line from
/// `lo` to `hi`, with its `legend` entry; nothing when the swap is not inside the plot.
pub fn draw_swap<DB: DrawingBackend>(
    chart: &mut Chart<'_, DB>,
    swap_trial: u32,
    trials: usize,
    (lo, hi): (f64, f64),
    legend: &mut Vec<LegendEntry>,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    if swap_trial == 0 || swap_trial as usize >= trials {
        return Ok(());
    }
    let swap = f64::from(swap_trial);
    chart.draw_series(DashedLineSeries::new(
        vec![(swap, lo), (swap, hi)],
        6,
        4,
        BLACK.mix(0.6).stroke_width(1),
    ))?;
    legend.push(LegendEntry {
        text: "high/low swap".into(),
        colour: BLACK.mix(0.6),
        filled: false,
    });
    Ok(())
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

/// One legend entry: a swatch and its text.
pub struct LegendEntry {
    /// The text.
    pub text: String,
    /// The swatch colour.
    pub colour: RGBAColor,
    /// A filled box (an area) rather than a line.
    pub filled: bool,
}

/// The width of [`draw_legend`]'s box, px: the widest text, the swatch and the padding.
pub fn legend_width(entries: &[LegendEntry], size: f32) -> i32 {
    entries
        .iter()
        .map(|e| text_width(&e.text, size))
        .fold(0.0f32, f32::max) as i32
        + 48
}

/// Draws a legend box with its top-left corner at `at` (pixels).
pub fn draw_legend<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    entries: &[LegendEntry],
    at: (i32, i32),
    size: f32,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let row = (1.5 * size) as i32;
    let width = legend_width(entries, size);
    let height = row * entries.len() as i32 + 10;
    let base = root.get_base_pixel();
    let at = (at.0 - base.0, at.1 - base.1);
    root.draw(&Rectangle::new(
        [at, (at.0 + width, at.1 + height)],
        WHITE.mix(0.9).filled(),
    ))?;
    root.draw(&Rectangle::new(
        [at, (at.0 + width, at.1 + height)],
        BLACK.stroke_width(1),
    ))?;
    for (i, entry) in entries.iter().enumerate() {
        let y = at.1 + 5 + row * i as i32 + row / 2;
        let swatch = [(at.0 + 8, y - 5), (at.0 + 32, y + 5)];
        if entry.filled {
            root.draw(&Rectangle::new(swatch, entry.colour.filled()))?;
        } else {
            root.draw(&PathElement::new(
                vec![(at.0 + 8, y), (at.0 + 32, y)],
                entry.colour.stroke_width(3),
            ))?;
        }
        draw_text(
            root,
            &entry.text,
            (at.0 + 40 + base.0, y + base.1),
            TextStyle::new(size).anchored(Anchor::Start, Anchor::Middle),
        )?;
    }
    Ok(())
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
    fn a_fitted_range_covers_the_data_with_a_margin() {
        let (lo, hi) = fit_range([-0.25, 0.9].into_iter(), 0.5);
        assert!(lo < -0.25 && hi > 0.9 && hi - lo < 1.4, "{lo} {hi}");
        let (lo, hi) = fit_range([0.3, 0.3].into_iter(), 0.5);
        assert!((hi - lo - 0.5).abs() < 1e-12 && lo < 0.3 && hi > 0.3);
    }
}
