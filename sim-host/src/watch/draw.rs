//! Drawing the [`Model`] on a ratatui frame: a header with the run's state, a panel
//! of the conditions (lifetimes finished, running mean reward), the reward curve so
//! far (a `Chart`), and the arena with the latest recorded trial (a `Canvas`).

use ratatui::Frame;
use ratatui::layout::{Constraint, Layout, Rect};
use ratatui::style::{Color, Style, Stylize};
use ratatui::symbols::Marker;
use ratatui::text::{Line, Span};
use ratatui::widgets::canvas::{self, Canvas, Points};
use ratatui::widgets::{Axis, Block, Chart, Dataset, GraphType, LegendPosition, Paragraph};
use ssrl_lab::reproduce::Phase;
use ssrl_nostd::paper::vision::LightColour;

use super::model::{Model, RunState};

/// The title every frame starts with (the pseudo-terminal test waits for it).
pub(crate) const TITLE: &str = "sim-host --watch";

/// Each condition's colour, in the experiment's order (then round again).
const PALETTE: [Color; 6] = [
    Color::Cyan,
    Color::Yellow,
    Color::Magenta,
    Color::Green,
    Color::LightRed,
    Color::LightBlue,
];

fn colour_of(index: usize) -> Color {
    PALETTE[index % PALETTE.len()]
}

/// Draws the whole view on `frame`.
pub(crate) fn draw(frame: &mut Frame<'_>, model: &Model) {
    let rows = model.conditions.len() as u16;
    let [header, body] =
        Layout::vertical([Constraint::Length(3), Constraint::Min(0)]).areas(frame.area());
    let [left, right] =
        Layout::horizontal([Constraint::Percentage(60), Constraint::Percentage(40)]).areas(body);
    let [panel, chart] =
        Layout::vertical([Constraint::Length(rows + 3), Constraint::Min(0)]).areas(left);
    draw_header(frame, header, model);
    draw_conditions(frame, panel, model);
    draw_curve(frame, chart, model);
    draw_arena(frame, right, model);
}

fn state_line(model: &Model) -> Span<'static> {
    match &model.state {
        RunState::Running => "running; q or Ctrl-C stops the run (nothing is written)".into(),
        RunState::Writing(phase) => match phase {
            Phase::Tables => "writing the tables".into(),
            Phase::Figures => "drawing the figures".into(),
            Phase::Commit => "moving the results into place".into(),
        },
        RunState::Stopping => "stopping: nothing is written".yellow(),
        RunState::Finished => "finished, results written; q closes the view".green(),
    }
}

fn draw_header(frame: &mut Frame<'_>, area: Rect, model: &Model) {
    let percent = 100.0 * model.trials_done as f64 / model.trials_total.max(1) as f64;
    let lines = vec![
        Line::from(vec![
            Span::from(format!(
                "trials {} / {} ({percent:.1} %)  ",
                model.trials_done, model.trials_total
            )),
            state_line(model),
        ]),
        Line::from(model.note.clone()),
    ];
    let block = Block::bordered().title(format!("{TITLE}: {}", model.title).bold());
    frame.render_widget(Paragraph::new(lines).block(block), area);
}

fn draw_conditions(frame: &mut Frame<'_>, area: Rect, model: &Model) {
    let mut lines = vec![Line::from(format!(
        "{:<12} {:>21} {:>12}",
        "condition", "lifetimes finished", "mean reward"
    ))];
    for (i, c) in model.conditions.iter().enumerate() {
        let mean = c.mean().map_or("-".to_string(), |m| format!("{m:.3}"));
        lines.push(Line::styled(
            format!(
                "{:<12} {:>21} {:>12}",
                c.name,
                format!("{} / {}", c.finished, c.lifetimes),
                mean
            ),
            Style::new().fg(colour_of(i)),
        ));
    }
    let block = Block::bordered().title("lifetimes finished, running mean reward");
    frame.render_widget(Paragraph::new(lines).block(block), area);
}

fn draw_curve(frame: &mut Frame<'_>, area: Rect, model: &Model) {
    let curves: Vec<Vec<(f64, f64)>> = (0..model.conditions.len())
        .map(|i| model.curve(i))
        .collect();
    let (mut low, mut high) = (f64::INFINITY, f64::NEG_INFINITY);
    for &(_, y) in curves.iter().flatten() {
        low = low.min(y);
        high = high.max(y);
    }
    if !low.is_finite() {
        (low, high) = (0.0, 1.0);
    }
    // A little room above and below, and never an empty range.
    let pad = ((high - low) * 0.1).max(0.01);
    let (low, high) = (low - pad, high + pad);
    let datasets = curves
        .iter()
        .zip(&model.conditions)
        .enumerate()
        .map(|(i, (curve, c))| {
            Dataset::default()
                .name(c.name)
                .marker(Marker::Braille)
                .graph_type(GraphType::Line)
                .style(Style::new().fg(colour_of(i)))
                .data(curve)
        })
        .collect();
    let trials = f64::from(model.trials_per_lifetime);
    // Top left: a learning curve starts low, so that corner is the emptiest.
    let chart = Chart::new(datasets)
        .legend_position(Some(LegendPosition::TopLeft))
        .block(Block::bordered().title(format!(
            "reward per trial, mean over finished lifetimes, blocks of {}",
            model.block
        )))
        .x_axis(
            Axis::default()
                .title("trial")
                .bounds([0.0, trials])
                .labels(["0".to_string(), format!("{}", model.trials_per_lifetime)]),
        )
        .y_axis(
            Axis::default()
                .bounds([low, high])
                .labels([format!("{low:.2}"), format!("{high:.2}")]),
        );
    frame.render_widget(chart, area);
}

fn light_colour(colour: LightColour) -> Color {
    match colour {
        LightColour::Red => Color::Red,
        LightColour::Green => Color::Green,
        LightColour::Blue => Color::Blue,
    }
}

/// The largest part of `area` that shows a square as a square: a terminal's cells are
/// about twice as high as wide.
fn square(area: Rect) -> Rect {
    let inner = (area.width.saturating_sub(2), area.height.saturating_sub(2));
    if inner.0 > 2 * inner.1 {
        let width = (2 * inner.1 + 2).min(area.width);
        Rect {
            x: area.x + (area.width - width) / 2,
            width,
            ..area
        }
    } else {
        Rect {
            height: (inner.0 / 2 + 2).min(area.height),
            ..area
        }
    }
}

fn draw_arena(frame: &mut Frame<'_>, area: Rect, model: &Model) {
    let area = square(area);
    let side = f64::from(model.arena.side);
    let title = match &model.trajectory {
        Some(t) => format!(
            "{} lifetime {}, trial {}: r = {:.3}{}",
            t.condition,
            t.lifetime,
            t.trial,
            t.reward,
            if t.reached { "" } else { " (no light)" }
        ),
        None => "arena: no trial recorded yet".to_string(),
    };
    let trajectory = model.trajectory.as_ref();
    let canvas = Canvas::default()
        .block(Block::bordered().title(title))
        .marker(Marker::Braille)
        .x_bounds([-2.0, side + 2.0])
        .y_bounds([-2.0, side + 2.0])
        .paint(move |ctx| {
            ctx.draw(&canvas::Rectangle {
                x: 0.0,
                y: 0.0,
                width: side,
                height: side,
                color: Color::Gray,
            });
            let Some(t) = trajectory else { return };
            for light in &t.lights {
                ctx.draw(&canvas::Line {
                    x1: light.from.0,
                    y1: light.from.1,
                    x2: light.to.0,
                    y2: light.to.1,
                    color: light_colour(light.colour),
                });
            }
            ctx.draw(&Points {
                coords: &t.path,
                color: Color::White,
            });
            if let (Some(&first), Some(&last)) = (t.path.first(), t.path.last()) {
                ctx.draw(&Points {
                    coords: &[first],
                    color: Color::LightRed,
                });
                ctx.draw(&Points {
                    coords: &[last],
                    color: Color::LightGreen,
                });
            }
        });
    frame.render_widget(canvas, area);
}

#[cfg(test)]
mod tests {
    use ratatui::Terminal;
    use ratatui::backend::TestBackend;
    use ssrl_lab::experiment::{ExperimentSpec, LifetimeArena, LifetimeRun, TrialRecord};

    use super::*;

    fn screen(model: &Model) -> String {
        screen_of(model, 120, 36)
    }

    fn screen_of(model: &Model, width: u16, height: u16) -> String {
        let mut terminal = Terminal::new(TestBackend::new(width, height)).unwrap();
        terminal.draw(|f| draw(f, model)).unwrap();
        let buffer = terminal.backend().buffer();
        let width = buffer.area.width as usize;
        let symbols: Vec<&str> = buffer.content.iter().map(|c| c.symbol()).collect();
        symbols
            .chunks(width)
            .map(|row| row.concat())
            .collect::<Vec<_>>()
            .join("\n")
    }

    fn lifetime(spec: &ExperimentSpec, condition: &'static str, reward: f32) -> LifetimeRun {
        LifetimeRun {
            condition,
            lifetime: 0,
            arena: LifetimeArena::Lights(spec.layout(0)),
            trials: vec![
                TrialRecord {
                    reward,
                    reached: None,
                    collision: false,
                    steps: 1,
                };
                spec.trials as usize
            ],
            recorded: Vec::new(),
        }
    }

    #[test]
    fn the_panel_shows_each_conditions_lifetimes_finished_and_running_mean() {
        let mut spec = ExperimentSpec::paper(1);
        spec.lifetimes = 3;
        spec.trials = 100;
        let mut model = Model::new("reproduce".into(), &spec, &["learner", "random"]);
        let empty = screen(&model);
        assert!(empty.contains(TITLE), "{empty}");
        assert!(
            empty.contains("learner") && empty.contains("random"),
            "{empty}"
        );
        assert!(empty.contains("0 / 3"), "{empty}");
        assert!(empty.contains("trials 0 / 600"), "{empty}");
        assert!(!empty.contains("0.250"), "{empty}");

        model.lifetime_done(&lifetime(&spec, "learner", 0.5));
        model.lifetime_done(&lifetime(&spec, "learner", 0.0));
        model.lifetime_done(&lifetime(&spec, "random", 0.125));
        model.trials_done = 300;
        let shown = screen(&model);
        let row = |name: &str| {
            shown
                .lines()
                .find(|l| l.contains(name) && l.contains(" / 3"))
                .unwrap_or_else(|| panic!("no row for {name}:\n{shown}"))
                .to_string()
        };
        assert!(row("learner").contains("2 / 3"), "{shown}");
        assert!(row("learner").contains("0.250"), "{shown}");
        assert!(row("random").contains("1 / 3"), "{shown}");
        assert!(row("random").contains("0.125"), "{shown}");
        assert!(shown.contains("trials 300 / 600 (50.0 %)"), "{shown}");
        assert!(shown.contains("no trial recorded yet"), "{shown}");
    }

    #[test]
    fn a_tiny_terminal_is_drawn_on_without_a_panic() {
        let mut spec = ExperimentSpec::paper(1);
        spec.trials = 100;
        let mut model = Model::new("reproduce".into(), &spec, &["learner", "random"]);
        model.lifetime_done(&lifetime(&spec, "learner", 0.5));
        for (width, height) in [(1, 1), (2, 1), (10, 4), (30, 8), (200, 3), (3, 60)] {
            let shown = screen_of(&model, width, height);
            assert_eq!(shown.lines().count(), usize::from(height));
        }
    }

    #[test]
    fn the_curve_is_the_mean_over_finished_lifetimes_per_block() {
        let mut spec = ExperimentSpec::paper(1);
        spec.lifetimes = 2;
        spec.trials = 120;
        let mut model = Model::new("reproduce".into(), &spec, &["learner"]);
        assert!(model.curve(0).is_empty());
        let mut run = lifetime(&spec, "learner", 0.0);
        for (t, trial) in run.trials.iter_mut().enumerate() {
            trial.reward = if t < 60 { 0.2 } else { 0.6 };
        }
        model.lifetime_done(&run);
        model.lifetime_done(&lifetime(&spec, "learner", 0.4));
        let curve = model.curve(0);
        // 120 trials in blocks of 3 (120 / 50, rounded up): 40 points.
        assert_eq!(model.block, 3);
        assert_eq!(curve.len(), 40);
        assert!((curve[0].0 - 1.5).abs() < 1e-9, "{curve:?}");
        assert!((curve[0].1 - 0.3).abs() < 1e-6, "{curve:?}");
        assert!((curve[39].1 - 0.5).abs() < 1e-6, "{curve:?}");
    }
}
