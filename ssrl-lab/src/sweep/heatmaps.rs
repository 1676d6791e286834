//! A sweep's two heat maps: the compared condition minus the baseline, and the
//! lifetimes it won.

use std::path::Path;

use plotters::prelude::*;

use crate::error::SimError;
use crate::plot::{Anchor, TextStyle, draw_text, plot_error};

use super::Dimension;
use super::aggregate::Aggregate;
/// A heat map's colour for `t` in [−1, 1] (diverging: blue, white, red) or [0, 1]
/// (white to green).
fn heat_rgb(t: f64, diverging: bool) -> RGBColor {
    let blend = |to: (f64, f64, f64), k: f64| {
        let k = k.clamp(0.0, 1.0);
        let c = |a: f64| (255.0 + (a - 255.0) * k).round() as u8;
        RGBColor(c(to.0), c(to.1), c(to.2))
    };
    if !diverging {
        blend((30.0, 140.0, 60.0), t)
    } else if t >= 0.0 {
        blend((200.0, 40.0, 40.0), t)
    } else {
        blend((40.0, 80.0, 200.0), -t)
    }
}

/// A point's colour parameter and text, `None` when it is missing.
type HeatCell<'a> = dyn Fn(&[usize]) -> Option<(f64, String)> + 'a;

/// One heat map figure of a sweep: panels (the points' values beyond the first two
/// dimensions), rows (the first dimension), columns (the second, or the only one).
/// `cell` gives a point's colour parameter and its text, `None` when it is missing.
fn draw_heatmap(
    path: &Path,
    title: &str,
    dimensions: &[Dimension],
    diverging: bool,
    cell: &HeatCell<'_>,
) -> Result<(), SimError> {
    let err = plot_error(path);
    let unit = Dimension {
        name: String::new(),
        labels: vec![String::new()],
        values: vec![String::new()],
    };
    let (rows, cols, rest): (&Dimension, &Dimension, &[_]) = match dimensions {
        [] => (&unit, &unit, &[]),
        [only] => (&unit, only, &[]),
        [r, c, rest @ ..] => (r, c, rest),
    };
    let panels: usize = rest.iter().map(|d| d.labels.len()).product();
    let per_row = panels.clamp(1, 3);
    let panel_rows = panels.div_ceil(per_row);
    let (cell_w, cell_h) = (104i32, 56i32);
    let (left, top, bottom) = (150i32, 44i32, 56i32);
    let panel_w = left + 24 + cell_w * cols.labels.len() as i32;
    let panel_h = top + bottom + cell_h * rows.labels.len() as i32;
    let caption = 48i32;
    let width = (panel_w * per_row as i32).max(640);
    let height = caption + panel_h * panel_rows as i32;
    let root = BitMapBackend::new(path, (width as u32, height as u32)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let centred = |size: f32| TextStyle::new(size).anchored(Anchor::Middle, Anchor::Middle);
    let text = |t: &str, at: (i32, i32), style: TextStyle| {
        draw_text(&root, t, at, style).map_err(|e| err(&e))
    };
    text(title, (width / 2, 22), centred(20.0))?;
    for panel in 0..panels {
        // The panel's values of the remaining dimensions, the last varying fastest.
        let mut fixed = vec![0; rest.len()];
        let mut k = panel;
        for (d, dim) in rest.iter().enumerate().rev() {
            fixed[d] = k % dim.labels.len();
            k /= dim.labels.len();
        }
        let x0 = (panel % per_row) as i32 * panel_w;
        let y0 = caption + (panel / per_row) as i32 * panel_h;
        let heading: Vec<String> = rest
            .iter()
            .zip(&fixed)
            .map(|(d, &i)| format!("{} = {}", d.name, d.labels[i]))
            .collect();
        let grid_centre = x0 + left + cell_w * cols.labels.len() as i32 / 2;
        if !heading.is_empty() {
            text(&heading.join(", "), (grid_centre, y0 + 18), centred(17.0))?;
        }
        text(
            &rows.name,
            (x0 + left / 2 + 10, y0 + top - 12),
            centred(16.0),
        )?;
        for (r, row_label) in rows.labels.iter().enumerate() {
            let y = y0 + top + r as i32 * cell_h;
            text(
                row_label,
                (x0 + left / 2 + 10, y + cell_h / 2),
                centred(15.0),
            )?;
            for c in 0..cols.labels.len() {
                let point: Vec<usize> = match dimensions.len() {
                    0 => Vec::new(),
                    1 => vec![c],
                    _ => [r, c].iter().chain(&fixed).copied().collect(),
                };
                let x = x0 + left + c as i32 * cell_w;
                let (fill, label, ink) = match cell(&point) {
                    // Dark squares get white text.
                    Some((t, label)) => (
                        heat_rgb(t, diverging),
                        label,
                        if t.abs() > 0.65 { WHITE } else { BLACK },
                    ),
                    None => (RGBColor(215, 215, 215), "missing".to_string(), BLACK),
                };
                root.draw(&Rectangle::new(
                    [(x, y), (x + cell_w - 2, y + cell_h - 2)],
                    fill.filled(),
                ))
                .map_err(|e| err(&e))?;
                let style = TextStyle {
                    colour: ink,
                    ..centred(16.0)
                };
                text(&label, (x + cell_w / 2, y + cell_h / 2), style)?;
            }
        }
        let below = y0 + top + rows.labels.len() as i32 * cell_h;
        for (c, col_label) in cols.labels.iter().enumerate() {
            let x = x0 + left + c as i32 * cell_w + cell_w / 2;
            text(col_label, (x, below + 14), centred(15.0))?;
        }
        text(&cols.name, (grid_centre, below + 38), centred(16.0))?;
    }
    root.present().map_err(|e| err(&e))
}

/// The sweep's two heat maps: the compared condition's mean reward minus the
/// baseline's (diverging colours, symmetric about 0), and the fraction of lifetimes
/// it won against its paired baseline lifetime. A sweep without a comparison gets its
/// first condition's mean in the first and the note that there is none in the second.
pub fn sweep_heatmaps(
    difference_path: &Path,
    wins_path: &Path,
    name: &str,
    aggregate: &Aggregate,
) -> Result<(), SimError> {
    let point = |p: &[usize]| aggregate.points.iter().find(|r| r.point == p);
    let dims = &aggregate.dimensions;
    match &aggregate.compared {
        Some((a, b)) => {
            let max = aggregate
                .points
                .iter()
                .filter_map(|r| r.difference)
                .fold(0.0f64, |m, d| m.max(d.abs()))
                .max(1e-9);
            draw_heatmap(
                difference_path,
                &format!("{name}: {a} − {b}, mean reward per trial (colour scale ±{max:.3})"),
                dims,
                true,
                &|p| {
                    let d = point(p)?.difference?;
                    Some((d / max, format!("{d:+.3}")))
                },
            )?;
            draw_heatmap(
                wins_path,
                &format!("{name}: lifetimes where {a} beat its paired {b} lifetime"),
                dims,
                false,
                &|p| {
                    let r = point(p)?;
                    (r.lifetimes > 0).then(|| {
                        (
                            r.ahead as f64 / r.lifetimes as f64,
                            format!("{} / {}", r.ahead, r.lifetimes),
                        )
                    })
                },
            )
        }
        None => {
            let first = aggregate
                .points
                .iter()
                .find_map(|r| r.means.first())
                .map(|m| m.0.clone());
            let label = first.unwrap_or_default();
            draw_heatmap(
                difference_path,
                &format!("{name}: {label} mean reward per trial (no baseline to compare with)"),
                dims,
                false,
                &|p| {
                    let m = point(p)?.means.first()?.1;
                    Some((m.clamp(0.0, 1.0), format!("{m:.3}")))
                },
            )?;
            draw_heatmap(
                wins_path,
                &format!(
                    "{name}: no lifetimes won: the sweep's experiments have no baseline (random) and another condition"
                ),
                dims,
                false,
                &|_| None,
            )
        }
    }
}
