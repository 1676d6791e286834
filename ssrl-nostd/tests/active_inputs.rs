//! The active inputs of binary inputs, from their bit masks: the same indices, in the
//! same order, as a plain filter over the bools (the order fixes the random stream).

use ssrl_nostd::network::ActiveInputs;

fn plain<const I: usize>(x: &[bool; I]) -> Vec<usize> {
    (0..I).filter(|&i| x[i]).collect()
}

fn masked<const I: usize>(x: &[bool; I]) -> Vec<usize> {
    ActiveInputs::new(x)
        .map(|(i, x_i)| {
            assert_eq!(x_i, 1.0);
            i
        })
        .collect()
}

#[test]
fn every_pattern_of_the_paper_s_19_inputs() {
    for bits in 0u32..1 << 19 {
        let x: [bool; 19] = core::array::from_fn(|i| bits >> i & 1 == 1);
        assert_eq!(masked(&x), plain(&x), "{bits:#x}");
    }
}

fn random_patterns<const I: usize>() {
    use ssrl_nostd::rand_core::{Rng, SeedableRng};
    let mut rng = ssrl_nostd::DefaultRng::seed_from_u64(I as u64);
    for _ in 0..2000 {
        let x: [bool; I] = core::array::from_fn(|_| rng.next_u32() % 3 == 0);
        assert_eq!(masked(&x), plain(&x), "I = {I}");
    }
    assert_eq!(masked(&[true; I]), (0..I).collect::<Vec<_>>());
    assert!(masked(&[false; I]).is_empty());
}

#[test]
fn random_patterns_of_other_sizes_across_the_32_input_chunks() {
    random_patterns::<1>();
    random_patterns::<4>();
    random_patterns::<7>();
    random_patterns::<8>();
    random_patterns::<9>();
    random_patterns::<12>();
    random_patterns::<16>();
    random_patterns::<31>();
    random_patterns::<32>();
    random_patterns::<33>();
    random_patterns::<41>();
    random_patterns::<70>();
}
