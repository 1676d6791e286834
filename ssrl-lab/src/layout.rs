//! What a drawn figure shows, in pixels: its title, legends, data marks and axis
//! ranges. Every figure function returns one, built from the very values it drew, so a
//! test can check what a figure must say and where, without decoding its PNG; and
//! [`place_legend`], the rule that keeps a legend off the data.

/// A rectangle in the figure's pixels, edges included (y grows downwards).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct PixelRect {
    /// Left edge.
    pub left: i32,
    /// Top edge.
    pub top: i32,
    /// Right edge.
    pub right: i32,
    /// Bottom edge.
    pub bottom: i32,
}

impl PixelRect {
    /// The rectangle from its top-left corner and size.
    pub const fn at((left, top): (i32, i32), (width, height): (i32, i32)) -> PixelRect {
        PixelRect {
            left,
            top,
            right: left + width,
            bottom: top + height,
        }
    }
    /// The box of a mark of `radius` px centred on `(x, y)`.
    pub const fn around((x, y): (i32, i32), radius: i32) -> PixelRect {
        PixelRect {
            left: x - radius,
            top: y - radius,
            right: x + radius,
            bottom: y + radius,
        }
    }
    /// Width, px.
    pub const fn width(&self) -> i32 {
        self.right - self.left
    }
    /// Height, px.
    pub const fn height(&self) -> i32 {
        self.bottom - self.top
    }
    /// Whether the two share a pixel.
    pub const fn intersects(&self, other: &PixelRect) -> bool {
        self.left <= other.right
            && other.left <= self.right
            && self.top <= other.bottom
            && other.top <= self.bottom
    }
    /// Whether `other` lies wholly inside.
    pub const fn contains(&self, other: &PixelRect) -> bool {
        self.left <= other.left
            && other.right <= self.right
            && self.top <= other.top
            && other.bottom <= self.bottom
    }
}

/// The pixels a straight line from `a` to `b` covers, as 1-px boxes no more than 2 px
/// apart: a line of data is as much data as its markers.
pub fn segment_marks(a: (i32, i32), b: (i32, i32)) -> Vec<PixelRect> {
    let steps = (b.0 - a.0)
        .abs()
        .max((b.1 - a.1).abs())
        .div_euclid(2)
        .max(1);
    (0..=steps)
        .map(|k| {
            let t = f64::from(k) / f64::from(steps);
            let x = f64::from(a.0) + t * f64::from(b.0 - a.0);
            let y = f64::from(a.1) + t * f64::from(b.1 - a.1);
            PixelRect::around((x.round() as i32, y.round() as i32), 1)
        })
        .collect()
}

/// The marks of a line through `points` (pixels) with a marker of `radius` px at each:
/// every marker's box and every segment's pixels.
pub fn polyline_marks(points: &[(i32, i32)], radius: i32) -> Vec<PixelRect> {
    let mut marks: Vec<PixelRect> = points
        .iter()
        .map(|&p| PixelRect::around(p, radius))
        .collect();
    for pair in points.windows(2) {
        marks.extend(segment_marks(pair[0], pair[1]));
    }
    marks
}

impl FigureLayout {
    /// A figure of one chart whose title is the figure's and whose legend is its own.
    pub fn one_panel(
        size: (u32, u32),
        title: &str,
        plot_area: PixelRect,
        x_range: (f64, f64),
        y_range: (f64, f64),
        marks: Vec<PixelRect>,
        legend: LegendLayout,
    ) -> FigureLayout {
        FigureLayout {
            size,
            title: title.into(),
            legend: None,
            panels: vec![PanelLayout {
                title: String::new(),
                plot_area,
                x_range,
                y_range,
                marks,
                legend: Some(legend),
                texts: Vec::new(),
            }],
        }
    }
}

/// A legend as drawn: its entries' texts, in order, and its box.
#[derive(Clone, Debug, PartialEq)]
pub struct LegendLayout {
    /// Each entry's text.
    pub entries: Vec<String>,
    /// The box, frame included.
    pub rect: PixelRect,
}

/// One chart of a figure.
#[derive(Clone, Debug, PartialEq)]
pub struct PanelLayout {
    /// The panel's own title ("" when the figure's title is the only one).
    pub title: String,
    /// The plot area: inside the axes' frame.
    pub plot_area: PixelRect,
    /// The x axis' range, in data units.
    pub x_range: (f64, f64),
    /// The y axis' range, in data units.
    pub y_range: (f64, f64),
    /// The box of every data mark drawn, and of the pixels of every data line.
    pub marks: Vec<PixelRect>,
    /// Its legend, when it has one of its own.
    pub legend: Option<LegendLayout>,
    /// Other texts drawn in or under the panel (a trial's outcome, the lights' values).
    pub texts: Vec<String>,
}

/// A whole figure.
#[derive(Clone, Debug, PartialEq)]
pub struct FigureLayout {
    /// Width and height, px.
    pub size: (u32, u32),
    /// The figure's title or caption line.
    pub title: String,
    /// The legend that serves every panel, drawn outside them.
    pub legend: Option<LegendLayout>,
    /// The charts, top to bottom then left to right.
    pub panels: Vec<PanelLayout>,
}

/// Where a legend of `size` px goes in `plot` so that it covers none of `marks`: the
/// first corner (top right, top left, bottom right, bottom left), `gap` px in from the
/// frame, whose box meets no mark; `None` when every corner covers one, and the legend
/// must go outside the plot area.
pub fn place_legend(
    plot: PixelRect,
    (width, height): (i32, i32),
    gap: i32,
    marks: &[PixelRect],
) -> Option<PixelRect> {
    let (left, right) = (plot.left + gap, plot.right - gap - width);
    let (top, bottom) = (plot.top + gap, plot.bottom - gap - height);
    [(right, top), (left, top), (right, bottom), (left, bottom)]
        .into_iter()
        .map(|corner| PixelRect::at(corner, (width, height)))
        .filter(|candidate| plot.contains(candidate))
        .find(|candidate| !marks.iter().any(|m| m.intersects(candidate)))
}

#[cfg(test)]
mod tests {
    use super::*;

    const PLOT: PixelRect = PixelRect {
        left: 100,
        top: 50,
        right: 900,
        bottom: 450,
    };
    const SIZE: (i32, i32) = (200, 60);

    #[test]
    fn the_legend_takes_the_first_corner_clear_of_the_data() {
        assert_eq!(
            place_legend(PLOT, SIZE, 8, &[]),
            Some(PixelRect::at((692, 58), SIZE)),
            "top right when nothing is in the way"
        );
        // A mark one pixel inside the top-right candidate moves it to the top left.
        let in_top_right = PixelRect::around((692, 118), 0);
        assert_eq!(
            place_legend(PLOT, SIZE, 8, &[in_top_right]),
            Some(PixelRect::at((108, 58), SIZE))
        );
        // One pixel outside it, and the top right stays.
        let below_top_right = PixelRect::around((692, 119), 0);
        assert_eq!(
            place_legend(PLOT, SIZE, 8, &[below_top_right]),
            Some(PixelRect::at((692, 58), SIZE))
        );
    }

    #[test]
    fn data_under_every_corner_leaves_no_place_inside() {
        let corners = [(800, 80), (200, 80), (800, 420), (200, 420)];
        let marks: Vec<PixelRect> = corners.iter().map(|&c| PixelRect::around(c, 3)).collect();
        assert_eq!(place_legend(PLOT, SIZE, 8, &marks), None);
        // Each corner alone free: that corner is taken, and it covers no mark.
        for free in 0..4 {
            let others: Vec<PixelRect> = (0..4).filter(|&i| i != free).map(|i| marks[i]).collect();
            let rect = place_legend(PLOT, SIZE, 8, &others).expect("one corner is free");
            // The free corner's candidate: where the removed mark was.
            assert!(rect.intersects(&marks[free]), "corner {free}: {rect:?}");
            assert!(others.iter().all(|m| !m.intersects(&rect)));
        }
    }

    #[test]
    fn a_legend_larger_than_the_plot_has_no_corner() {
        assert_eq!(place_legend(PLOT, (900, 60), 8, &[]), None);
    }

    #[test]
    fn a_line_marks_every_pixel_it_crosses() {
        let marks = segment_marks((0, 0), (100, 40));
        assert_eq!(marks.first(), Some(&PixelRect::around((0, 0), 1)));
        assert_eq!(marks.last(), Some(&PixelRect::around((100, 40), 1)));
        // Any column the line crosses is covered: no gap a legend could slip into.
        for x in 0..=100 {
            let column = PixelRect {
                left: x,
                top: -100,
                right: x,
                bottom: 100,
            };
            assert!(marks.iter().any(|m| m.intersects(&column)), "x = {x}");
        }
    }
}
