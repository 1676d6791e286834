//! What the paper's figures must show a reader (issue 25), checked on the layout each
//! drawing function returns: the caption's light values come from the run, every
//! legend says what each mark is (the swap line included) and covers no data point,
//! and the reward-per-trial figures share one reward axis.

use std::path::{Path, PathBuf};

use ssrl_arena::geometry::{Point, Pose};
use ssrl_arena::lifetime::LightLayout;
use ssrl_lab::experiment::{LifetimeArena, LifetimeRun, RecordedTrial, TrialRecord};
use ssrl_lab::experiment_file::Experiment;
use ssrl_lab::figures::{self, LifetimePanel, TrajectoryPanel};
use ssrl_lab::ideal::IdealHalves;
use ssrl_lab::layout::{FigureLayout, PixelRect};
use ssrl_nostd::paper::vision::LightColour::{Blue, Green, Red};

/// Where a test's PNGs go: kept, so a failing figure can be looked at.
fn out(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR")).join("figures");
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Red, green and blue worth `values` (high, middle, low) before `swap`.
fn layout(values: [f32; 3], swap: u32) -> LightLayout {
    LightLayout::new(
        &[Red, Green, Blue],
        [Some(values[0]), Some(values[1]), Some(values[2])],
        swap,
    )
    .unwrap()
}

/// A lifetime whose trial `t` has `reward(t)` and reached the light of `reached(t)`.
fn run(
    condition: &'static str,
    lifetime: u32,
    layout: LightLayout,
    rewards: &[f32],
    reached: impl Fn(usize) -> Option<f32>,
) -> LifetimeRun {
    let trials = rewards
        .iter()
        .enumerate()
        .map(|(t, &reward)| TrialRecord {
            reward,
            reached: reached(t).map(|v| (Red, v)),
            collision: false,
            steps: 10,
        })
        .collect();
    LifetimeRun {
        condition,
        lifetime,
        arena: LifetimeArena::Lights(layout),
        trials,
        recorded: Vec::new(),
    }
}

fn entries(figure: &FigureLayout) -> Vec<String> {
    let own = || figure.panels.first().and_then(|p| p.legend.as_ref());
    let legend = figure.legend.as_ref().or_else(own);
    legend.expect("a legend").entries.clone()
}

fn fig4(values: [f32; 3], swap: u32) -> FigureLayout {
    let lights = layout(values, swap);
    let rewards: Vec<f32> = (0..20).map(|t| 0.04 * t as f32).collect();
    let lifetime = run("random", 0, lights, &rewards, |t| {
        [Some(values[0]), Some(values[1]), Some(values[2]), None][t % 4]
    });
    let ideal = IdealHalves {
        first: 0.3,
        second: 0.3,
        overall: 0.3,
    };
    let panels = [LifetimePanel {
        title: "one".into(),
        run: Some(&lifetime),
        ideal: Some(ideal),
    }];
    let range = figures::shared_reward_range(std::slice::from_ref(&lifetime), &[ideal]);
    figures::lifetimes(&out("fig4.png"), &panels, &values, range).unwrap()
}

#[test]
fn fig4_s_caption_gives_the_run_s_light_values_not_the_paper_s() {
    let legend = entries(&fig4([0.8, 0.4, 0.2], 10));
    let text = legend.join(" | ");
    for said in [
        "reached the light then worth 0.8",
        "reached the light worth 0.4",
        "reached the light then worth 0.2",
        "no light (timeout)",
        "ideal non-learner",
    ] {
        assert!(legend.iter().any(|e| e.contains(said)), "{said}: {text}");
    }
    for paper in ["0.9", "0.5", "0.1"] {
        assert!(!text.contains(paper), "{paper} in {text}");
    }
    // The paper's values, when the run has them.
    let text = entries(&fig4([0.9, 0.5, 0.1], 10)).join(" | ");
    assert!(
        text.contains("then worth 0.9") && text.contains("then worth 0.1"),
        "{text}"
    );
}

#[test]
fn fig4_s_caption_has_one_colour_per_distinct_value_of_two_lights_or_one() {
    let caption = |values: &[f32]| {
        let path = out("fig4_values.png");
        entries(&figures::lifetimes(&path, &[], values, (0.0, 1.0)).unwrap())
    };
    assert_eq!(
        caption(&[0.3, 0.7]),
        [
            "reached the light then worth 0.7",
            "reached the light then worth 0.3",
            "no light (timeout)"
        ],
        "two lights: the high and the low, no middle one"
    );
    assert_eq!(
        caption(&[0.6]),
        ["reached the light (worth 0.6)", "no light (timeout)"]
    );
    assert_eq!(caption(&[0.9, 0.5, 0.5]).len(), 3, "0.5 named once");
}

#[test]
fn fig4_names_the_swap_only_when_the_lifetime_has_one() {
    let legend = entries(&fig4([0.9, 0.5, 0.1], 10));
    assert!(
        legend.contains(&"high/low swap (from trial 10)".to_string()),
        "{legend:?}"
    );
    let never = entries(&fig4([0.9, 0.5, 0.1], u32::MAX));
    assert!(!never.iter().any(|e| e.contains("swap")), "{never:?}");
}

#[test]
fn fig4_s_legend_is_outside_every_panel() {
    let figure = fig4([0.8, 0.4, 0.2], 10);
    let legend = figure.legend.as_ref().unwrap().rect;
    assert!(legend.right <= figure.size.0 as i32, "{legend:?}");
    for panel in &figure.panels {
        assert!(!panel.plot_area.intersects(&legend), "{legend:?} {panel:?}");
        assert_eq!(panel.marks.len(), 20);
        assert_data_inside_the_axes(panel);
    }
}

/// Fig. 3a of the learner's `means` and a flat random control at 0.2.
fn fig3a(name: &str, means: &[f64]) -> FigureLayout {
    let random = vec![0.2; means.len()];
    let series = [("learner", means), ("random", &random[..])];
    figures::lifetime_means(&out(name), &series).unwrap()
}

/// The centre of every mark is inside the plot area: the y range holds the data.
fn assert_data_inside_the_axes(panel: &ssrl_lab::layout::PanelLayout) {
    let area = panel.plot_area;
    for m in &panel.marks {
        let centre = PixelRect::around(((m.left + m.right) / 2, (m.top + m.bottom) / 2), 0);
        assert!(area.contains(&centre), "{m:?} outside {area:?}");
    }
}

fn assert_legend_covers_no_mark(figure: &FigureLayout) {
    let panel = &figure.panels[0];
    let legend = panel.legend.as_ref().unwrap().rect;
    assert!(!panel.marks.is_empty());
    assert_data_inside_the_axes(panel);
    let covered: Vec<&PixelRect> = panel
        .marks
        .iter()
        .filter(|m| m.intersects(&legend))
        .collect();
    assert!(covered.is_empty(), "legend {legend:?} covers {covered:?}");
    let (width, height) = figure.size;
    assert!(legend.left >= 0 && legend.right < width as i32 && legend.bottom < height as i32);
}

#[test]
fn fig3a_s_legend_avoids_a_point_in_the_top_right_corner() {
    // The default run's shape: a high mean near the right end (lifetime 26 was hidden).
    let means = [0.2, 0.3, 0.25, 0.3, 0.28, 0.3, 0.7, 0.3];
    let figure = fig3a("fig3a_top_right.png", &means);
    assert_legend_covers_no_mark(&figure);
    let panel = &figure.panels[0];
    let legend = panel.legend.as_ref().unwrap();
    assert!(
        panel.plot_area.contains(&legend.rect),
        "a free corner is used"
    );
    assert_eq!(legend.entries.len(), 2);
    assert!(legend.entries[0].starts_with("learner (mean "));
}

#[test]
fn fig3a_s_legend_leaves_the_plot_when_every_corner_has_data() {
    // High at both ends, low at both ends: a point under every corner candidate.
    let means = [0.9, 0.1, 0.5, 0.5, 0.5, 0.5, 0.1, 0.9];
    let figure = fig3a("fig3a_corners.png", &means);
    assert_legend_covers_no_mark(&figure);
    let panel = &figure.panels[0];
    let legend = panel.legend.as_ref().unwrap().rect;
    assert!(
        legend.left > panel.plot_area.right,
        "{legend:?} {:?}",
        panel.plot_area
    );
}

#[test]
fn fig3a_s_legend_covers_no_point_whatever_the_data() {
    // Many shapes, deterministic: lines across every corner in turn.
    for seed in 0u32..12 {
        let means: Vec<f64> = (0..30)
            .map(|i| {
                let x = (i as u32)
                    .wrapping_mul(2_654_435_761)
                    .wrapping_add(seed * 40_503);
                f64::from(x % 1000) / 1000.0
            })
            .collect();
        assert_legend_covers_no_mark(&fig3a("fig3a_any.png", &means));
    }
}

/// Two conditions far apart: the learner high with a wide band, the random control low.
fn two_conditions() -> Vec<LifetimeRun> {
    let lights = layout([0.9, 0.5, 0.1], 30);
    let mut runs = Vec::new();
    for lifetime in 0..2 {
        // One lifetime at 0, the other at 1: mean 0.5 ± 0.71, beyond every reward.
        let rewards = vec![lifetime as f32; 60];
        runs.push(run("learner", lifetime, lights, &rewards, |_| Some(0.9)));
    }
    for lifetime in 0..2 {
        let rewards = vec![-0.25 + 0.1 * lifetime as f32; 60];
        runs.push(run("random", lifetime, lights, &rewards, |_| None));
    }
    runs
}

#[test]
fn the_reward_per_trial_figures_share_one_reward_axis_covering_every_band() {
    let runs = two_conditions();
    let ideal = [IdealHalves {
        first: 0.45,
        second: 0.45,
        overall: 0.45,
    }; 2];
    let range = figures::shared_reward_range(&runs, &ideal);
    let (lo, hi) = range;
    let band_top = 0.5 + 0.5f64.sqrt();
    assert!(
        hi > band_top && lo < -0.25,
        "{range:?} must hold 0.5 + 0.71 and -0.25"
    );
    let mut ranges = Vec::new();
    for (name, learner) in [("learner", true), ("random", false)] {
        let of: Vec<&LifetimeRun> = runs.iter().filter(|r| r.condition == name).collect();
        let path = out(&format!("fig3_{name}.png"));
        let figure = figures::reward_per_trial(&path, name, &of, 30, learner, range).unwrap();
        ranges.push(figure.panels[0].y_range);
        assert_legend_covers_no_mark(&figure);
        assert_eq!(
            entries(&figure),
            ["mean", "± sd", "high/low swap (from trial 30)"]
        );
    }
    let panels = [LifetimePanel {
        title: "learner".into(),
        run: Some(&runs[0]),
        ideal: Some(ideal[0]),
    }];
    let fig4 = figures::lifetimes(&out("fig4_shared.png"), &panels, &[0.9, 0.5, 0.1], range);
    ranges.push(fig4.unwrap().panels[0].y_range);
    assert!(
        ranges.iter().all(|&r| r == range),
        "{ranges:?} vs {range:?}"
    );
}

/// Fig. 2 of a lifetime whose lights swap at trial 5: its trial 0 and trial 9.
fn fig2(expected_reward: Option<f32>) -> FigureLayout {
    let experiment = Experiment::paper(1);
    let lights = layout([0.9, 0.5, 0.1], 5);
    let poses: Vec<Pose> = (0..40)
        .map(|i| Pose {
            position: Point::new(37.0, 10.0 + i as f32),
            heading: 1.5,
        })
        .collect();
    let recorded = |trial: u32| RecordedTrial {
        trial,
        poses: poses.clone(),
        outcome: TrialRecord {
            reward: 0.7,
            reached: Some((Red, lights.value(Red, trial))),
            collision: false,
            steps: 40,
        },
        expected_reward,
    };
    let (early, late) = (recorded(0), recorded(9));
    let panels = [
        TrajectoryPanel {
            title: "trial 0".into(),
            trial: &early,
        },
        TrajectoryPanel {
            title: "trial 9".into(),
            trial: &late,
        },
    ];
    let world = &experiment.spec.world;
    figures::trajectories(&out("fig2.png"), &world.arena, &lights, 3.7, &panels).unwrap()
}

#[test]
fn fig2_s_legend_says_what_the_dots_greys_and_r_bar_are() {
    let figure = fig2(Some(0.5));
    let legend = entries(&figure);
    let text = legend.join(" | ");
    for said in [
        "start",
        "end",
        "light grey early to dark grey late",
        "r̄: the expected reward",
        "high and low swap from trial 5",
    ] {
        assert!(text.contains(said), "{said}: {text}");
    }
    assert!(!text.contains(" R "), "{text}");
    assert_eq!((legend[0].as_str(), legend[1].as_str()), ("start", "end"));
    let footer = figure.panels[0].texts.join(" | ");
    assert!(footer.contains("r − r̄ = 0.200"), "{footer}");
    // Every panel's marks are above the legend.
    let rect = figure.legend.unwrap().rect;
    for panel in &figure.panels {
        assert!(panel.marks.iter().all(|m| !m.intersects(&rect)));
        assert!(!panel.plot_area.intersects(&rect));
    }
}

#[test]
fn fig2_gives_each_light_s_value_at_the_panel_s_trial_so_the_swap_shows() {
    let figure = fig2(Some(0.5));
    let before = &figure.panels[0].texts;
    let after = &figure.panels[1].texts;
    for light in ["red light: 0.9", "green light: 0.5", "blue light: 0.1"] {
        assert!(before.contains(&light.to_string()), "{before:?}");
    }
    for light in ["red light: 0.1", "green light: 0.5", "blue light: 0.9"] {
        assert!(after.contains(&light.to_string()), "{after:?}");
    }
    assert!(
        after
            .iter()
            .any(|t| t.contains("reached the red light, worth 0.1")),
        "{after:?}"
    );
}

#[test]
fn fig2_of_the_random_control_says_nothing_of_an_expected_reward() {
    let figure = fig2(None);
    let text = entries(&figure).join(" | ") + &figure.panels[0].texts.join(" | ");
    assert!(!text.contains("r̄"), "{text}");
}

/// Along a row (`horizontal`) or a column of `png` from `from` to `to` (exclusive) at
/// `at`: how many pixels are the swap line's grey, and how many are not.
fn swap_grey(png: &Path, horizontal: bool, at: i32, (from, to): (i32, i32)) -> (usize, usize) {
    let image = image::open(png).unwrap().to_rgb8();
    let grey = ssrl_lab::plot::SWAP_RGB;
    let mut counts = (0, 0);
    for k in from..to {
        let (x, y) = if horizontal { (k, at) } else { (at, k) };
        let p = image.get_pixel(x as u32, y as u32).0;
        if p == [grey.0, grey.1, grey.2] {
            counts.0 += 1;
        } else {
            counts.1 += 1;
        }
    }
    counts
}

/// The pixel column of trial `x` in `panel`.
fn column(panel: &ssrl_lab::layout::PanelLayout, x: f64) -> i32 {
    let area = panel.plot_area;
    let (x0, x1) = panel.x_range;
    area.left + ((x - x0) / (x1 - x0) * f64::from(area.width())).round() as i32
}

#[test]
fn the_swap_line_is_dashed_in_fig3_and_fig4_and_in_its_legend_swatch() {
    let runs = two_conditions();
    let of: Vec<&LifetimeRun> = runs.iter().filter(|r| r.condition == "random").collect();
    let range = figures::shared_reward_range(&runs, &[]);
    let fig3_png = out("fig3_swap.png");
    let fig3 = figures::reward_per_trial(&fig3_png, "random", &of, 30, false, range).unwrap();
    let panels = [LifetimePanel {
        title: "random".into(),
        run: Some(&runs[2]),
        ideal: None,
    }];
    let fig4_png = out("fig4_swap.png");
    let fig4 = figures::lifetimes(&fig4_png, &panels, &[0.9, 0.5, 0.1], range).unwrap();
    for (png, figure) in [(&fig3_png, &fig3), (&fig4_png, &fig4)] {
        let panel = &figure.panels[0];
        let area = panel.plot_area;
        let (line, gaps) = swap_grey(
            png,
            false,
            column(panel, 30.0),
            (area.top + 2, area.bottom - 2),
        );
        let length = (area.height() - 4) as usize;
        assert!(
            line > length / 3 && gaps > length / 5,
            "{}: {line} grey, {gaps} not",
            png.display()
        );
        // Its swatch: the legend's row that names it, dashed too.
        let legend = figure.legend.as_ref().or(panel.legend.as_ref()).unwrap();
        assert!(
            legend
                .entries
                .iter()
                .any(|e| e.starts_with("high/low swap"))
        );
    }
    // Fig. 3's legend is one entry a row: the swap's swatch is on its third.
    let legend = fig3.panels[0].legend.as_ref().unwrap();
    let (row, rect) = (24, legend.rect);
    let y = rect.top + 5 + 2 * row + row / 2;
    let (dashes, gaps) = swap_grey(&fig3_png, true, y, (rect.left + 8, rect.left + 33));
    assert!(
        dashes >= 12 && gaps >= 6,
        "swatch: {dashes} grey, {gaps} not"
    );
}
