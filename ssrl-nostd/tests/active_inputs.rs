//! The active inputs of binary inputs, from their bit masks: the same indices, in the
//! same order, as a plain filter over the bools (the order fixes the random stream),
//! for `[bool; I]` and for [`InputBits`].

use ssrl_nostd::network::ActiveInputs;
use ssrl_nostd::{Error, InputBits, Inputs};

fn plain<const I: usize>(x: &[bool; I]) -> Vec<usize> {
    (0..I).filter(|&i| x[i]).collect()
}

/// The indices an active-input walk yields, each checked to have x_i = 1.
fn indices(active: impl Iterator<Item = (usize, f32)>) -> Vec<usize> {
    active
        .map(|(i, x_i)| {
            assert_eq!(x_i, 1.0);
            i
        })
        .collect()
}

fn masked<const I: usize>(x: &[bool; I]) -> Vec<usize> {
    indices(ActiveInputs::new(x))
}

/// The same inputs as a bit set (I ≤ 32): the same indices, and the bools kept.
fn as_bit_set<const I: usize>(x: &[bool; I]) -> Vec<usize> {
    let bits = InputBits::from_bools(x);
    assert_eq!(bits.to_bools(), *x);
    assert_eq!(bits.values(), x.map(f32::from));
    assert!((0..I + 40).all(|i| bits.is_active(i) == (i < I && x[i])));
    assert_eq!(InputBits::from_bits(bits.bits()), Ok(bits));
    indices(bits.active())
}

#[test]
fn every_pattern_of_the_paper_s_19_inputs() {
    for bits in 0u32..1 << 19 {
        let x: [bool; 19] = core::array::from_fn(|i| bits >> i & 1 == 1);
        assert_eq!(masked(&x), plain(&x), "{bits:#x}");
        assert_eq!(as_bit_set(&x), plain(&x), "{bits:#x}");
    }
}

/// 2000 random patterns of I inputs (from `seed`), all on and all off: `walk` gives
/// the plain filter's indices.
fn random_patterns<const I: usize>(walk: fn(&[bool; I]) -> Vec<usize>, seed: u64) {
    use ssrl_nostd::rand_core::{Rng, SeedableRng};
    let mut rng = ssrl_nostd::DefaultRng::seed_from_u64(seed);
    for _ in 0..2000 {
        let x: [bool; I] = core::array::from_fn(|_| rng.next_u32() % 3 == 0);
        assert_eq!(walk(&x), plain(&x), "I = {I}");
    }
    assert_eq!(walk(&[true; I]), (0..I).collect::<Vec<_>>());
    assert!(walk(&[false; I]).is_empty());
}

/// [`as_bit_set`] over [`random_patterns`] (bit sets hold at most 32 inputs).
fn random_bit_sets<const I: usize>() {
    random_patterns::<I>(as_bit_set, I as u64 ^ 0xB175);
}

#[test]
fn random_bit_sets_of_every_size_they_hold() {
    random_bit_sets::<1>();
    random_bit_sets::<4>();
    random_bit_sets::<7>();
    random_bit_sets::<9>();
    random_bit_sets::<16>();
    random_bit_sets::<31>();
    random_bit_sets::<32>();
}

#[test]
fn random_patterns_of_other_sizes_across_the_32_input_chunks() {
    random_patterns::<1>(masked, 1);
    random_patterns::<4>(masked, 4);
    random_patterns::<7>(masked, 7);
    random_patterns::<8>(masked, 8);
    random_patterns::<9>(masked, 9);
    random_patterns::<12>(masked, 12);
    random_patterns::<16>(masked, 16);
    random_patterns::<31>(masked, 31);
    random_patterns::<32>(masked, 32);
    random_patterns::<33>(masked, 33);
    random_patterns::<41>(masked, 41);
    random_patterns::<70>(masked, 70);
}

/// A bit set is built of the inputs it has: a bit at or past I is refused, naming the
/// lowest, whatever else is set; every bit of 32 inputs is an input.
#[test]
fn input_bits_refuse_a_bit_past_the_last_input() {
    for bits in [
        1u32 << 19,
        1 << 31,
        0xFFFF_FFFF,
        (1 << 18) | (1 << 25) | (1 << 20),
    ] {
        let lowest = (bits >> 19).trailing_zeros() as usize + 19;
        assert_eq!(
            InputBits::<19>::from_bits(bits),
            Err(Error::InputOutOfRange { index: lowest }),
            "{bits:#x}"
        );
    }
    assert_eq!(
        InputBits::<1>::from_bits(2),
        Err(Error::InputOutOfRange { index: 1 })
    );
    assert_eq!(
        InputBits::<0>::from_bits(1),
        Err(Error::InputOutOfRange { index: 0 })
    );
    assert_eq!(
        InputBits::<0>::from_bits(0).map(|b| b.active().count()),
        Ok(0)
    );
    let all = InputBits::<32>::from_bits(u32::MAX).unwrap();
    assert_eq!(
        all.active().map(|(i, _)| i).collect::<Vec<_>>(),
        (0..32).collect::<Vec<_>>()
    );
    assert!(!all.contains(32) && !all.contains(usize::MAX));
    let top = InputBits::<32>::from_bits(1 << 31).unwrap();
    assert_eq!(top.active().collect::<Vec<_>>(), [(31, 1.0)]);
    assert_eq!(
        InputBits::<19>::from_bits((1 << 19) - 1).map(|b| b.active().count()),
        Ok(19)
    );
}
