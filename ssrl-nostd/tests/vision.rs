//! Camera preprocessing: thresholds, region order, the reached predicate, wheel scaling.

use ssrl_nostd::drive::WheelSpeeds;
use ssrl_nostd::paper::PaperTask;
use ssrl_nostd::paper::vision::{
    BIAS_INPUT, CAMERA_PIXELS, CameraLine, LightColour, PIXELS_PER_REGION, Pixel, REGIONS, encode,
    input_index, reached_light, region_pixels,
};
use ssrl_nostd::{ConfigField, Error, Task};

fn blank() -> CameraLine {
    [Pixel::Background; CAMERA_PIXELS]
}

#[test]
fn four_pixels_of_ten_are_not_enough_five_are() {
    for region in 0..REGIONS {
        for colour in LightColour::ALL {
            let pixels = region_pixels(region);
            let mut line = blank();
            line[pixels.start..pixels.start + 4].fill(Pixel::Light(colour));
            assert!(
                !encode(&line).contains(input_index(colour, region)),
                "4 px, region {region}"
            );
            // Five pixels, even scattered across the region, register.
            for p in pixels.clone().step_by(2) {
                line[p] = Pixel::Light(colour);
            }
            let inputs = encode(&line);
            assert!(
                inputs.contains(input_index(colour, region)),
                "5 px, region {region}"
            );
            assert_eq!(inputs.bits().count_ones(), 2, "only this bit and the bias");
        }
    }
}

#[test]
fn regions_run_from_far_left_to_far_right_and_pixel_zero_is_right() {
    assert_eq!(region_pixels(0), 50..60); // far left: the leftmost pixels
    assert_eq!(region_pixels(5), 0..10); // far right: pixel 0 looks 30° right
    let mut line = blank();
    line[0..10].fill(Pixel::BLUE);
    let inputs = encode(&line);
    assert!(inputs.contains(input_index(LightColour::Blue, 5)));
    assert!(!inputs.contains(input_index(LightColour::Blue, 0)));
    // Input layout: colour-major, then region, then the bias at 18.
    assert_eq!(input_index(LightColour::Red, 0), 0);
    assert_eq!(input_index(LightColour::Green, 2), 8);
    assert_eq!(input_index(LightColour::Blue, 5), 17);
    assert_eq!(BIAS_INPUT, 18);
}

#[test]
fn the_bias_is_always_on() {
    assert!(encode(&blank()).contains(BIAS_INPUT));
    assert_eq!(encode(&blank()).bits().count_ones(), 1);
}

#[test]
fn reached_only_when_all_six_regions_show_the_same_light() {
    let mut line = [Pixel::GREEN; CAMERA_PIXELS];
    assert_eq!(reached_light(encode(&line)), Some(LightColour::Green));
    // One region drops to 4 green pixels: not reached.
    line[50..56].fill(Pixel::Background);
    assert_eq!(reached_light(encode(&line)), None);
    // Every region registers a light, but not all the same one.
    let mut mixed = [Pixel::RED; CAMERA_PIXELS];
    mixed[0..10].fill(Pixel::BLUE);
    assert_eq!(reached_light(encode(&mixed)), None);
    // 5 of 10 in every region suffices.
    let mut sparse = blank();
    for p in (0..CAMERA_PIXELS).step_by(2) {
        sparse[p] = Pixel::RED;
    }
    assert_eq!(reached_light(encode(&sparse)), Some(LightColour::Red));
}

#[test]
fn rgb_classification() {
    assert_eq!(Pixel::from_rgb(255, 0, 0), Pixel::RED);
    assert_eq!(Pixel::from_rgb(10, 200, 60), Pixel::GREEN);
    assert_eq!(Pixel::from_rgb(0, 0, 128), Pixel::BLUE);
    assert_eq!(Pixel::from_rgb(127, 0, 0), Pixel::Background); // too dark
    assert_eq!(Pixel::from_rgb(200, 150, 0), Pixel::Background); // not dominant enough
    assert_eq!(Pixel::from_rgb(255, 255, 255), Pixel::Background);
}

#[test]
fn the_paper_task_scales_activations_linearly_to_wheel_speeds() {
    let mut task = PaperTask::PAPER;
    assert_eq!(task.command(&[0.0, 0.0]), WheelSpeeds::STOP);
    assert_eq!(
        task.command(&[-1.0, 0.2]),
        WheelSpeeds {
            left: -15.0,
            right: 0.2 * 15.0
        }
    );
    // Out-of-range or non-finite activations cannot command more than full speed.
    assert_eq!(
        task.command(&[7.0, f32::NAN]),
        WheelSpeeds {
            left: 15.0,
            right: 0.0
        }
    );
    // Another robot's full speed is one constructor away; nonsense is refused.
    let mut slow = PaperTask::new(5.0, -0.25).unwrap();
    assert_eq!(
        slow.command(&[1.0, -1.0]),
        WheelSpeeds {
            left: 5.0,
            right: -5.0
        }
    );
    for bad in [0.0, -1.0, f32::NAN, f32::INFINITY] {
        assert_eq!(
            PaperTask::new(bad, -0.25),
            Err(Error::InvalidConfig(ConfigField::WheelScale))
        );
    }
    // The timeout penalty is the task's too, and a reward like any other.
    for bad in [f32::NAN, f32::NEG_INFINITY, -1.0e7] {
        assert_eq!(
            PaperTask::new(15.0, bad),
            Err(Error::InvalidConfig(ConfigField::TimeoutPenalty))
        );
    }
    assert_eq!(
        PaperTask::new(15.0, -1.0e6).unwrap().timeout_penalty(),
        -1.0e6
    );
}

#[test]
fn the_paper_task_encodes_and_ends_as_vision_says() {
    let mut task = PaperTask::PAPER;
    let mut line = [Pixel::Background; CAMERA_PIXELS];
    let inputs = task.encode(&line).unwrap();
    assert_eq!(task.terminal(&line, &inputs), None);
    line.fill(Pixel::BLUE);
    let inputs = task.encode(&line).unwrap();
    assert_eq!(inputs, encode(&line));
    assert_eq!(task.terminal(&line, &inputs), Some(LightColour::Blue));
}

/// The inputs counted pixel by pixel, as the paper says them: for the word-wise encode.
fn encode_by_pixels(line: &CameraLine) -> [bool; BIAS_INPUT + 1] {
    let mut inputs = [false; BIAS_INPUT + 1];
    for region in 0..REGIONS {
        for colour in LightColour::ALL {
            let n = line[region_pixels(region)]
                .iter()
                .filter(|&&p| p == Pixel::Light(colour))
                .count();
            inputs[input_index(colour, region)] = n >= 5;
        }
    }
    inputs[BIAS_INPUT] = true;
    inputs
}

proptest::proptest! {
    /// Any line, whatever its mix of colours: the word-wise counts are the pixels'.
    #[test]
    fn encode_counts_as_pixel_by_pixel(codes in proptest::collection::vec(0u8..4, CAMERA_PIXELS)) {
        let line: CameraLine = core::array::from_fn(|p| match codes[p] {
            0 => Pixel::RED,
            1 => Pixel::GREEN,
            2 => Pixel::BLUE,
            _ => Pixel::Background,
        });
        proptest::prop_assert_eq!(encode(&line).to_bools(), encode_by_pixels(&line));
    }
}

#[test]
fn every_count_of_every_colour_in_every_region_is_thresholded_at_five() {
    // n pixels of one colour and 10 − n of another (or background), in each region.
    for region in 0..REGIONS {
        for colour in LightColour::ALL {
            for other in [Pixel::Background, Pixel::RED, Pixel::GREEN, Pixel::BLUE] {
                for n in 0..=10 {
                    let mut line = blank();
                    let pixels = region_pixels(region);
                    line[pixels.clone()].fill(other);
                    line[pixels.start..pixels.start + n].fill(Pixel::Light(colour));
                    assert_eq!(
                        encode(&line).to_bools(),
                        encode_by_pixels(&line),
                        "{n} {colour:?} {other:?}"
                    );
                }
            }
        }
    }
}

/// The light reached, said plainly: the first colour whose six inputs are all on.
fn reached_by_inputs(inputs: &[bool; BIAS_INPUT + 1]) -> Option<LightColour> {
    LightColour::ALL
        .into_iter()
        .find(|&colour| (0..REGIONS).all(|region| inputs[input_index(colour, region)]))
}

const PIXELS: [Pixel; 4] = [Pixel::RED, Pixel::GREEN, Pixel::BLUE, Pixel::Background];

#[test]
fn encode_and_reached_light_match_pixel_counts_on_many_random_lines() {
    use rand_core::{Rng, SeedableRng};
    let mut rng = ssrl_nostd::DefaultRng::seed_from_u64(0x5EED_2026);
    for n in 0..200_000 {
        // Every fourth line one colour per region is likely (counts near 5 often),
        // the others uniform over the four kinds of pixel.
        let favoured: [u32; REGIONS] = core::array::from_fn(|_| rng.next_u32() % 4);
        let line: CameraLine = core::array::from_fn(|p| {
            let draw = rng.next_u32();
            let kind = if n % 4 == 0 && draw % 2 == 0 {
                favoured[(CAMERA_PIXELS - 1 - p) / 10]
            } else {
                (draw >> 8) % 4
            };
            PIXELS[kind as usize]
        });
        let bits = encode(&line);
        let inputs = bits.to_bools();
        assert_eq!(inputs, encode_by_pixels(&line), "line {n}: {line:?}");
        assert_eq!(reached_light(bits), reached_by_inputs(&inputs), "line {n}");
    }
}

#[test]
fn four_five_and_six_pixels_of_a_colour_beside_any_other_two_in_any_order() {
    use rand_core::{Rng, SeedableRng};
    let mut rng = ssrl_nostd::DefaultRng::seed_from_u64(456);
    for region in 0..REGIONS {
        for (a, b, c) in
            (0..4).flat_map(|a| (0..4).flat_map(move |b| (0..4).map(move |c| (a, b, c))))
        {
            for n_a in [4, 5, 6] {
                for n_b in 0..=PIXELS_PER_REGION - n_a {
                    // n_a of kind a, n_b of kind b, the rest kind c, shuffled; the other
                    // regions random.
                    let mut line: CameraLine =
                        core::array::from_fn(|_| PIXELS[(rng.next_u32() % 4) as usize]);
                    let mut kinds = [PIXELS[c]; PIXELS_PER_REGION];
                    kinds[..n_a].fill(PIXELS[a]);
                    kinds[n_a..n_a + n_b].fill(PIXELS[b]);
                    for i in (1..PIXELS_PER_REGION).rev() {
                        kinds.swap(i, rng.next_u32() as usize % (i + 1));
                    }
                    line[region_pixels(region)].copy_from_slice(&kinds);
                    let bits = encode(&line);
                    let inputs = bits.to_bools();
                    assert_eq!(
                        inputs,
                        encode_by_pixels(&line),
                        "{region} {a} {b} {c} {n_a} {n_b}"
                    );
                    assert_eq!(reached_light(bits), reached_by_inputs(&inputs));
                }
            }
        }
    }
}
