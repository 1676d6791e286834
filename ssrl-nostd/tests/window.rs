//! The sliding reward window: zero start, FIFO order, mean over all slots, r̄ before push.

use rand_core::SeedableRng;
use ssrl_nostd::{Config, DefaultRng, Learner, LearnerOptions, RewardWindow, Synapses};

#[test]
fn starts_as_zeros_and_averages_over_every_slot() {
    let mut window = RewardWindow::<5>::new();
    assert!(window.oldest_first().all(|&r| r == 0.0));
    assert_eq!(window.len(), 5);
    window.push(1.0).unwrap();
    window.push(0.5).unwrap();
    // (1 + 0.5 + 0 + 0 + 0) / 5, not / 2.
    assert_eq!(window.mean(), 0.3);
}

#[test]
fn is_a_fifo_of_the_most_recent_rewards() {
    let mut window = RewardWindow::<3>::new();
    for r in [1.0, 2.0, 3.0, 4.0, 5.0] {
        window.push(r).unwrap();
    }
    let kept: Vec<f32> = window.oldest_first().copied().collect();
    assert_eq!(kept, [3.0, 4.0, 5.0]);
    assert_eq!(window.mean(), 4.0);
}

#[test]
fn expected_reward_is_taken_before_the_reward_is_pushed() {
    let mut learner =
        Learner::<1, 1, 2>::from_parts(Config::PAPER, Synapses::splat(0.5), Synapses::splat(0.5))
            .unwrap();
    let mut rng = DefaultRng::seed_from_u64(0);
    let rewards = [0.8f32, -0.25, 0.4, 0.1];
    let mut history = vec![0.0f32, 0.0];
    for &r in &rewards {
        learner.step(&[true], &mut rng, &mut ());
        let before = learner.expected_reward();
        let report = learner.end_trial(r).unwrap();
        let n = history.len();
        assert_eq!(
            report.expected_reward,
            Some((history[n - 2] + history[n - 1]) / 2.0)
        );
        assert_eq!(report.expected_reward, Some(before));
        history.push(r);
        assert_eq!(learner.expected_reward(), (history[n - 1] + r) / 2.0);
    }
}

#[test]
fn reset_returns_to_zeros_in_place() {
    let mut window = RewardWindow::<3>::new();
    for r in [1.0, 2.0, 3.0, 4.0] {
        window.push(r).unwrap();
    }
    window.reset();
    assert_eq!(window.mean(), 0.0);
    assert!(window.oldest_first().eq([0.0, 0.0, 0.0].iter()));
    window.push(0.6).unwrap();
    assert!(window.oldest_first().eq([0.0, 0.0, 0.6].iter()));
    assert_eq!(window.mean(), 0.2);
}

#[test]
fn a_shorter_window_behaves_as_a_window_of_that_capacity() {
    // The same rewards into a 5-slot window stored in room for 64 and into a 5-slot
    // type: the same means, bit for bit, so a host learner with a large window
    // capacity gives the numbers a firmware's small one gives.
    let mut roomy = RewardWindow::<64>::with_len(5).unwrap();
    let mut exact = RewardWindow::<5>::new();
    let mut rng = DefaultRng::seed_from_u64(3);
    for _ in 0..200 {
        let r = ssrl_nostd::gaussian::uniform_in(&mut rng, -0.25, 0.9);
        assert_eq!(roomy.mean().to_bits(), exact.mean().to_bits());
        roomy.push(r).unwrap();
        exact.push(r).unwrap();
        assert!(roomy.oldest_first().eq(exact.oldest_first()));
    }
    assert_eq!((roomy.len(), roomy.capacity()), (5, 64));
    for bad in [0, 65] {
        assert_eq!(
            RewardWindow::<64>::with_len(bad).err(),
            Some(ssrl_nostd::Error::InvalidConfig(
                ssrl_nostd::ConfigField::WindowLength
            ))
        );
    }
}

/// An independent exact sum of `f32` values: each value as an integer count of 2⁻¹⁴⁹,
/// split into 64-bit chunks accumulated in i128 (no carries needed on the way), then
/// returned as an `f64` (relative error ~2⁻⁵²) of Σ, and, when that `f64` is exact, as
/// exactly that.
fn reference_sum(values: impl Iterator<Item = f32>) -> f64 {
    let mut chunks = [0i128; 4];
    for v in values {
        let bits = v.to_bits();
        let (exponent, fraction) = ((bits >> 23) & 0xff, bits & 0x7f_ffff);
        let (m, shift) = if exponent == 0 {
            (fraction, 0)
        } else {
            (fraction | 1 << 23, exponent - 1)
        };
        let m = if bits >> 31 == 1 {
            -i128::from(m)
        } else {
            i128::from(m)
        };
        chunks[(shift / 64) as usize] += m << (shift % 64);
    }
    // Canonical limbs: every chunk but the top one in [0, 2^64).
    let normalise = |chunks: &mut [i128; 4]| {
        for c in 0..3 {
            let carry = chunks[c] >> 64;
            chunks[c] -= carry << 64;
            chunks[c + 1] += carry;
        }
    };
    normalise(&mut chunks);
    // Sign and magnitude, so that the f64 sum below adds non-negative limbs only.
    let negative = chunks[3] < 0;
    if negative {
        for c in &mut chunks {
            *c = -*c;
        }
        normalise(&mut chunks);
    }
    let mut sum = 0.0f64;
    for c in (0..4).rev() {
        sum += chunks[c] as f64 * 2f64.powi(64 * c as i32 - 149);
    }
    if negative { -sum } else { sum }
}

/// A random f32 of any magnitude up to the reward bound, subnormals included, each
/// exponent about equally likely.
fn any_reward(rng: &mut DefaultRng) -> f32 {
    use rand_core::Rng;
    let raw = rng.next_u32();
    let exponent = rng.next_u32() % 147; // 0 (subnormal) ..= 146 (2^19 ≤ |r| < 2^20)
    let r = f32::from_bits((raw & 0x807f_ffff) | (exponent << 23));
    if r.abs() > ssrl_nostd::MAX_ABS_REWARD {
        r.signum() * ssrl_nostd::MAX_ABS_REWARD
    } else {
        r
    }
}

#[test]
fn the_mean_is_within_its_stated_bound_of_the_exact_mean_over_long_sequences() {
    // 2⁻²³ relative (two roundings: the exact sum to f32, the division), plus 2⁻¹⁴⁹
    // absolute for a subnormal mean; the reference's own error is ~2⁻⁵².
    let mut rng = DefaultRng::seed_from_u64(0x5eed_2026);
    let mut checked = 0;
    for len in [1usize, 2, 3, 7, 64] {
        let mut window = RewardWindow::<64>::with_len(len).unwrap();
        for step in 0..5_000 {
            let r = match step % 4 {
                0 | 1 => any_reward(&mut rng),
                2 => ssrl_nostd::gaussian::uniform_in(&mut rng, -1.0, 1.0),
                _ => [1e6, -1e6, 1e-30, -0.25][step % 16 / 4],
            };
            window.push(r).unwrap();
            let exact = reference_sum(window.oldest_first().copied()) / len as f64;
            let mean = f64::from(window.mean());
            let bound = exact.abs() * (2f64.powi(-23) + 2f64.powi(-50)) + 2f64.powi(-149);
            assert!(
                (mean - exact).abs() <= bound,
                "len {len} step {step}: mean {mean:e}, exact {exact:e}"
            );
            checked += 1;
        }
        assert!(window.is_consistent());
    }
    assert_eq!(checked, 25_000);
}

#[test]
fn the_sum_is_the_exact_sum_rounded_once() {
    // On a 2⁻²⁰ grid with |r| < 64 and ≤ 800 slots the exact sum is an f64, so `as
    // f32` of it is the one correct rounding the window must give.
    let mut rng = DefaultRng::seed_from_u64(77);
    let mut window = RewardWindow::<800>::new();
    for step in 0..4_000 {
        use rand_core::Rng;
        let k = (rng.next_u32() >> 6) as i32 - (1 << 25); // |k| < 2^25
        window.push(k as f32 * 2f32.powi(-20)).unwrap();
        let exact = reference_sum(window.oldest_first().copied());
        assert_eq!(
            window.sum().to_bits(),
            (exact as f32).to_bits(),
            "step {step}"
        );
    }
    // Cancellation that a running f32 sum would get wrong: the tiny reward survives.
    let mut window = RewardWindow::<3>::new();
    for r in [1e6, 1e-30, -1e6] {
        window.push(r).unwrap();
    }
    assert_eq!(window.sum(), 1e-30);
    assert_eq!(window.mean(), 1e-30 / 3.0);
    window.push(0.0).unwrap(); // drops 1e6: 1e-30 − 1e6 + 0
    assert_eq!(window.sum(), -1e6);
}

#[test]
fn the_mean_depends_on_the_contents_only_not_on_the_history() {
    let mut rng = DefaultRng::seed_from_u64(4);
    let mut long = RewardWindow::<32>::with_len(20).unwrap();
    for _ in 0..3_000 {
        long.push(any_reward(&mut rng)).unwrap();
    }
    let mut fresh = RewardWindow::<20>::new();
    for &r in long.oldest_first() {
        fresh.push(r).unwrap();
    }
    assert!(long.oldest_first().eq(fresh.oldest_first()));
    assert_eq!(long.sum().to_bits(), fresh.sum().to_bits());
    assert_eq!(long.mean().to_bits(), fresh.mean().to_bits());
    assert!(long.is_consistent() && fresh.is_consistent());
}

#[test]
fn a_bad_reward_is_refused_and_changes_nothing() {
    let mut window = RewardWindow::<4>::new();
    window.push(0.5).unwrap();
    let before: Vec<u32> = window.oldest_first().map(|r| r.to_bits()).collect();
    for bad in [
        f32::NAN,
        f32::INFINITY,
        -f32::INFINITY,
        1.000_001e6,
        -2e6,
        f32::MAX,
    ] {
        assert!(window.push(bad).is_err(), "{bad}");
    }
    assert_eq!(
        window.push(f32::NAN),
        Err(ssrl_nostd::Error::NonFiniteReward)
    );
    assert_eq!(window.push(2e6), Err(ssrl_nostd::Error::RewardOutOfRange));
    let after: Vec<u32> = window.oldest_first().map(|r| r.to_bits()).collect();
    assert_eq!(before, after);
    assert_eq!(window.sum(), 0.5);
    // The bound itself is accepted, at both signs.
    window.push(ssrl_nostd::MAX_ABS_REWARD).unwrap();
    window.push(-ssrl_nostd::MAX_ABS_REWARD).unwrap();
    assert_eq!(window.sum(), 0.5);
    assert!(window.is_consistent());
}

#[test]
fn restarting_with_another_window_length_is_building_anew() {
    let mut rng = DefaultRng::seed_from_u64(11);
    let mut learner = Learner::<19, 2, 800>::new(
        LearnerOptions {
            window: Some(800),
            ..LearnerOptions::PAPER
        },
        &mut rng,
    )
    .unwrap();
    for _ in 0..3 {
        learner.end_trial(0.5).unwrap();
    }
    for window in [1, 40, 800, 7] {
        let mut a = DefaultRng::seed_from_u64(window as u64);
        let mut b = a.clone();
        learner
            .restart(
                LearnerOptions {
                    window: Some(window),
                    ..Config::PAPER.into()
                },
                &mut a,
            )
            .unwrap();
        let built = Learner::<19, 2, 800>::new(
            LearnerOptions {
                window: Some(window),
                ..LearnerOptions::PAPER
            },
            &mut b,
        )
        .unwrap();
        assert_eq!(learner.window().len(), window);
        assert_eq!(learner.window().mean(), 0.0);
        assert_eq!(learner.mu(), built.mu());
        assert_eq!(learner.sigma(), built.sigma());
        assert_eq!(learner.trials(), 0);
        assert_eq!(a, b);
    }
    // Refused: nothing drawn, nothing changed.
    let before = learner.clone();
    let mut rng = DefaultRng::seed_from_u64(3);
    for window in [0, 801] {
        assert!(
            learner
                .restart(
                    LearnerOptions {
                        window: Some(window),
                        ..Config::PAPER.into()
                    },
                    &mut rng
                )
                .is_err()
        );
    }
    assert_eq!(rng, DefaultRng::seed_from_u64(3));
    assert_eq!(learner.window().len(), before.window().len());
    assert_eq!(learner.mu(), before.mu());
    assert_eq!(learner.trials(), before.trials());
}
