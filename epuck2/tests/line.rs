//! The band → line reduction on synthetic RGB565 frames: seeded sensor noise, colour
//! casts, dim exposure, and the controller's own encoding of the result.

use core::ops::Range;

use epuck2::camera::line::{
    Band, BandError, Classifier, LineReducer, Orientation, Rgb8, WhiteBalance, WhiteBalanceError,
    rgb565, rgb565_to_rgb8,
};
use rand_core::SeedableRng;
use rand_xoshiro::Xoshiro256PlusPlus;
use ssrl_nostd::gaussian::standard_normal;
use ssrl_nostd::paper::vision::{self, CAMERA_PIXELS, CameraLine, LightColour, Pixel};

const WIDTH: usize = 160;
const ROWS: usize = 8;

/// A wall and some lights, each over a range of image columns.
struct Scene {
    wall: [f32; 3],
    lights: Vec<(Range<usize>, [f32; 3])>,
}

const RED: [f32; 3] = [230.0, 45.0, 35.0];
const GREEN: [f32; 3] = [40.0, 215.0, 70.0];
const BLUE: [f32; 3] = [35.0, 70.0, 225.0];
const WALL: [f32; 3] = [115.0, 112.0, 108.0];

impl Scene {
    fn three_lights() -> Scene {
        Scene {
            wall: WALL,
            lights: vec![(10..40, RED), (65..95, GREEN), (120..150, BLUE)],
        }
    }

    fn colour_at(&self, col: usize) -> [f32; 3] {
        self.lights
            .iter()
            .find(|(cols, _)| cols.contains(&col))
            .map_or(self.wall, |(_, c)| *c)
    }

    /// The band as the DMA leaves it: each channel × `cast` + N(0, `noise`), clamped,
    /// packed to RGB565 big-endian pixels in little-endian words.
    fn render(&self, cast: [f32; 3], noise: f32, seed: u64) -> Vec<u32> {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(seed);
        let mut bytes = Vec::with_capacity(WIDTH * ROWS * 2);
        for _row in 0..ROWS {
            for col in 0..WIDTH {
                let c = self.colour_at(col);
                let mut ch = [0u8; 3];
                for i in 0..3 {
                    let v = c[i] * cast[i] + noise * standard_normal(&mut rng);
                    ch[i] = v.round().clamp(0.0, 255.0) as u8;
                }
                bytes.extend_from_slice(&rgb565(ch[0], ch[1], ch[2]).to_be_bytes());
            }
        }
        words(&bytes)
    }
}

fn words(bytes: &[u8]) -> Vec<u32> {
    bytes
        .chunks(4)
        .map(|c| u32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

/// Image columns of line pixel `p` (pixel 0 is the robot's right = the last columns).
fn columns_of(p: usize) -> Range<usize> {
    let bin = CAMERA_PIXELS - 1 - p;
    bin * WIDTH / CAMERA_PIXELS..(bin + 1) * WIDTH / CAMERA_PIXELS
}

/// What a line pixel must be when its columns are wholly inside a light or wholly on
/// the wall; `None` for a bin that straddles an edge (either answer is right).
fn expected(scene: &Scene, p: usize) -> Option<Pixel> {
    let cols = columns_of(p);
    let colours = [LightColour::Red, LightColour::Green, LightColour::Blue];
    for ((range, _), colour) in scene.lights.iter().zip(colours) {
        if cols.start >= range.start && cols.end <= range.end {
            return Some(Pixel::Light(colour));
        }
        if cols.start < range.end && cols.end > range.start {
            return None;
        }
    }
    Some(Pixel::Background)
}

fn reduce(reducer: &LineReducer, data: &[u32]) -> CameraLine {
    let band = Band::new(data, WIDTH, ROWS).unwrap();
    let mut line = [Pixel::Background; CAMERA_PIXELS];
    reducer.reduce(&band, &mut line);
    line
}

fn mismatches(scene: &Scene, line: &CameraLine) -> Vec<(usize, Pixel, Pixel)> {
    (0..CAMERA_PIXELS)
        .filter_map(|p| match expected(scene, p) {
            Some(want) if want != line[p] => Some((p, want, line[p])),
            _ => None,
        })
        .collect()
}

#[test]
fn rgb565_packs_and_expands_with_full_scale_ends() {
    assert_eq!(rgb565(255, 0, 0), 0xF800);
    assert_eq!(rgb565(0, 255, 0), 0x07E0);
    assert_eq!(rgb565(0, 0, 255), 0x001F);
    assert_eq!(
        rgb565_to_rgb8(0xFFFF),
        Rgb8 {
            r: 255,
            g: 255,
            b: 255
        }
    );
    assert_eq!(rgb565_to_rgb8(0), Rgb8::default());
    for v in (0..=255u8).step_by(5) {
        let back = rgb565_to_rgb8(rgb565(v, v, v));
        assert!(back.r.abs_diff(v) <= 7 && back.g.abs_diff(v) <= 3 && back.b.abs_diff(v) <= 7);
    }
}

#[test]
fn pixels_are_read_high_byte_first_in_the_order_the_dcmi_received_them() {
    // Received bytes F8 00 07 E0: pixel 0 = 0xF800 (red), pixel 1 = 0x07E0 (green);
    // the DCMI packs them into one word, first byte in bits 7–0.
    let mut data = vec![0u32; WIDTH / 2];
    data[0] = u32::from_le_bytes([0xF8, 0x00, 0x07, 0xE0]);
    let band = Band::new(&data, WIDTH, 1).unwrap();
    assert_eq!(band.pixel(0, 0), Some(0xF800));
    assert_eq!(band.pixel(0, 1), Some(0x07E0));
    assert_eq!(band.pixel(0, 2), Some(0));
    assert_eq!(band.pixel(0, WIDTH), None);
    assert_eq!(band.pixel(1, 0), None);
}

#[test]
fn a_band_must_match_its_buffer_and_hold_60_columns() {
    let data = vec![0u32; WIDTH * ROWS / 2];
    assert!(Band::new(&data, WIDTH, ROWS).is_ok());
    assert_eq!(Band::new(&data, 59, 1).unwrap_err(), BandError::TooSmall);
    assert_eq!(Band::new(&data, WIDTH, 0).unwrap_err(), BandError::TooSmall);
    assert_eq!(
        Band::new(&data[1..], WIDTH, ROWS).unwrap_err(),
        BandError::Length {
            expected: 2560,
            found: 2556
        }
    );
}

#[test]
fn the_160_columns_split_into_40_bins_of_three_and_20_of_two() {
    let sizes: Vec<usize> = (0..CAMERA_PIXELS).map(|p| columns_of(p).len()).collect();
    assert_eq!(sizes.iter().sum::<usize>(), WIDTH);
    assert_eq!(sizes.iter().filter(|&&s| s == 3).count(), 40);
    assert_eq!(sizes.iter().filter(|&&s| s == 2).count(), 20);
    // One lit column lands in exactly one line pixel: column 0 → pixel 59.
    for col in [0, 1, 2, 3, 80, 157, 159] {
        let scene = Scene {
            wall: [20.0; 3],
            lights: vec![(col..col + 1, RED)],
        };
        // A single column among 2–3 is a third to a half of its bin: classify
        // anything red-tinted as red to find it.
        let reducer = LineReducer {
            classifier: Classifier {
                min_level: 1,
                min_margin: 1,
                relative_margin_percent: 0,
            },
            ..LineReducer::default()
        };
        let line = reduce(&reducer, &scene.render([1.0; 3], 0.0, 0));
        let lit: Vec<usize> = (0..CAMERA_PIXELS)
            .filter(|&p| line[p] == Pixel::RED)
            .collect();
        assert_eq!(lit.len(), 1, "column {col}");
        assert!(
            columns_of(lit[0]).contains(&col),
            "column {col} → pixel {}",
            lit[0]
        );
    }
}

#[test]
fn column_zero_is_the_robot_s_left_unless_the_image_is_mirrored() {
    let scene = Scene {
        wall: WALL,
        lights: vec![(0..27, RED)],
    }; // 10 line pixels
    let data = scene.render([1.0; 3], 0.0, 0);
    let line = reduce(&LineReducer::default(), &data);
    assert!(line[50..].iter().all(|&p| p == Pixel::RED), "{line:?}");
    assert!(line[..49].iter().all(|&p| p == Pixel::Background));
    let inputs = vision::encode(&line);
    assert!(
        inputs.contains(vision::input_index(LightColour::Red, 0)),
        "far-left region"
    );
    let mirrored = LineReducer {
        orientation: Orientation::Column0Right,
        ..LineReducer::default()
    };
    let line = reduce(&mirrored, &data);
    assert!(line[..10].iter().all(|&p| p == Pixel::RED));
    assert!(line[11..].iter().all(|&p| p == Pixel::Background));
}

#[test]
fn three_lights_survive_sensor_noise_and_25_percent_colour_casts() {
    let scene = Scene::three_lights();
    let casts = [
        [1.0, 1.0, 1.0],
        [1.25, 1.0, 1.0],
        [1.0, 1.25, 1.0],
        [1.0, 1.0, 1.25],
        [0.75, 1.0, 1.0],
        [1.0, 0.75, 0.75],
        [1.2, 1.0, 0.8], // warm light
        [0.8, 1.0, 1.2], // cold light
    ];
    for cast in casts {
        for seed in 1..=5 {
            // σ = 12 levels per sample: a noisy sensor (its bins average 16–24 samples).
            let line = reduce(&LineReducer::default(), &scene.render(cast, 12.0, seed));
            let wrong = mismatches(&scene, &line);
            assert!(wrong.is_empty(), "cast {cast:?}, seed {seed}: {wrong:?}");
        }
    }
}

#[test]
fn a_strong_cast_needs_the_white_balance_measured_on_the_wall() {
    let scene = Scene::three_lights();
    let cast = [1.6, 1.0, 0.6]; // tungsten-like
    let data = scene.render(cast, 12.0, 7);
    // Without correction the reddened wall reads as a red light.
    let plain = reduce(&LineReducer::default(), &data);
    assert!(
        plain.iter().filter(|&&p| p == Pixel::RED).count() > 30,
        "{plain:?}"
    );
    // Measure the wall alone under the same light, as an operator would once.
    let wall = Scene {
        wall: WALL,
        lights: vec![],
    };
    let means =
        LineReducer::default().means(&Band::new(&wall.render(cast, 12.0, 8), WIDTH, ROWS).unwrap());
    let n = means.len() as u32;
    let avg = |f: fn(&Rgb8) -> u8| (means.iter().map(|m| u32::from(f(m))).sum::<u32>() / n) as u8;
    let neutral = Rgb8 {
        r: avg(|m| m.r),
        g: avg(|m| m.g),
        b: avg(|m| m.b),
    };
    let balanced = LineReducer {
        white_balance: WhiteBalance::from_neutral(neutral).unwrap(),
        ..LineReducer::default()
    };
    let line = reduce(&balanced, &data);
    let wrong = mismatches(&scene, &line);
    assert!(wrong.is_empty(), "{wrong:?}");
}

#[test]
fn dim_lights_that_from_rgb_misses_are_still_lights() {
    // Exposure at 45 %: red (230, 45, 35) reads about (103, 20, 16).
    let scene = Scene::three_lights();
    let data = scene.render([0.45; 3], 6.0, 3);
    let line = reduce(&LineReducer::default(), &data);
    assert!(mismatches(&scene, &line).is_empty());
    // ssrl-nostd's simulator-side thresholds (≥ 128, lead ≥ 64) call them background.
    let means = LineReducer::default().means(&Band::new(&data, WIDTH, ROWS).unwrap());
    let from_rgb = means
        .iter()
        .filter(|m| Pixel::from_rgb(m.r, m.g, m.b) != Pixel::Background)
        .count();
    assert_eq!(from_rgb, 0);
}

#[test]
fn tinted_bright_walls_and_greys_are_background() {
    let c = Classifier::DEFAULT;
    for (r, g, b) in [
        (250, 200, 200),
        (200, 250, 200),
        (128, 128, 128),
        (255, 255, 255),
        (160, 128, 128),
        (79, 10, 10),
    ] {
        assert_eq!(
            c.classify(Rgb8 { r, g, b }),
            Pixel::Background,
            "({r}, {g}, {b})"
        );
    }
    for ((r, g, b), want) in [
        ((100, 30, 25), Pixel::RED),
        ((40, 200, 150), Pixel::GREEN),
        ((90, 60, 220), Pixel::BLUE),
    ] {
        assert_eq!(c.classify(Rgb8 { r, g, b }), want, "({r}, {g}, {b})");
    }
}

#[test]
fn a_light_that_saturates_to_white_reads_as_background() {
    // The documented limit: no threshold recovers a colour the sensor clipped away.
    let scene = Scene {
        wall: WALL,
        lights: vec![(40..120, [255.0, 250.0, 245.0])],
    };
    let line = reduce(&LineReducer::default(), &scene.render([1.0; 3], 4.0, 11));
    assert!(line.iter().all(|&p| p == Pixel::Background));
}

#[test]
fn a_light_filling_the_band_is_reached_and_a_centred_one_sets_the_middle_regions() {
    let full = Scene {
        wall: WALL,
        lights: vec![(0..WIDTH, GREEN)],
    };
    let line = reduce(
        &LineReducer::default(),
        &full.render([1.1, 1.0, 0.9], 12.0, 21),
    );
    assert_eq!(
        vision::reached_light(vision::encode(&line)),
        Some(LightColour::Green)
    );
    // Columns 54–106 are line pixels 20–39: regions 3 and 2 (the centre).
    let centre = Scene {
        wall: WALL,
        lights: vec![(54..107, BLUE)],
    };
    let line = reduce(&LineReducer::default(), &centre.render([1.0; 3], 12.0, 22));
    let inputs = vision::encode(&line);
    let set: Vec<usize> = (0..vision::BIAS_INPUT)
        .filter(|&i| inputs.contains(i))
        .collect();
    assert_eq!(
        set,
        [
            vision::input_index(LightColour::Blue, 2),
            vision::input_index(LightColour::Blue, 3)
        ]
    );
    assert_eq!(vision::reached_light(inputs), None);
}

#[test]
fn white_balance_gains_map_the_reference_to_grey_and_refuse_a_dark_one() {
    let wb = WhiteBalance::from_neutral(Rgb8 {
        r: 160,
        g: 100,
        b: 60,
    })
    .unwrap();
    // Mean 106.67: gains 0.667, 1.067, 1.778 in Q8 = 171, 273, 455.
    assert_eq!(wb.gains_q8(), [171, 273, 455]);
    let grey = wb.apply(Rgb8 {
        r: 160,
        g: 100,
        b: 60,
    });
    assert!(grey.r.abs_diff(107) <= 1 && grey.g.abs_diff(107) <= 1 && grey.b.abs_diff(107) <= 1);
    assert_eq!(
        wb.apply(Rgb8 {
            r: 255,
            g: 255,
            b: 255
        })
        .b,
        255,
        "saturates"
    );
    assert_eq!(
        WhiteBalance::from_neutral(Rgb8 {
            r: 100,
            g: 15,
            b: 100
        }),
        Err(WhiteBalanceError::TooDark)
    );
    // Mean 95.67: R gain 0.375 (96), G and B 5.98, clamped to ×4 (1024).
    let extreme = WhiteBalance::from_neutral(Rgb8 {
        r: 255,
        g: 16,
        b: 16,
    })
    .unwrap();
    assert_eq!(extreme.gains_q8(), [96, 1024, 1024]);
}
