//! The two draws the crate needs: a uniform `f32` and a standard normal by the polar
//! method, Enki's own (`enki/Random.h:103–123`, `gaussianRand`).
//!
//! Both take any `rand_core::Rng` (rand_core 0.10's name for the generator trait) and
//! read it only through `next_u32`, so a seeded generator gives the same numbers on
//! every platform (the transcendental functions are `libm`'s).

use rand_core::Rng;

/// A uniform draw in `[0, 1)`: the top 24 bits of one `next_u32`, so every value is
/// an exact `f32` multiple of 2⁻²⁴.
pub fn uniform<R: Rng + ?Sized>(rng: &mut R) -> f32 {
    (rng.next_u32() >> 8) as f32 * (1.0 / 16_777_216.0)
}

/// A standard normal draw (mean 0, sd 1) by Marsaglia's polar method, as Enki's
/// `gaussianRand` (`Random.h:110–122`): draw `(x, y)` uniform in `[−1, 1)²` until
/// `0 < r = x² + y² ≤ 1`, return `y·√(−2 ln r / r)` (Enki keeps `y` and drops `x`; so
/// does this). It consumes two `next_u32` per try, on average 2·4/π ≈ 2.55 a draw.
pub fn standard_normal<R: Rng + ?Sized>(rng: &mut R) -> f32 {
    loop {
        let x = 2.0 * uniform(rng) - 1.0;
        let y = 2.0 * uniform(rng) - 1.0;
        let r = x * x + y * y;
        if r > 1.0 || r == 0.0 {
            continue;
        }
        return y * libm::sqrtf(-2.0 * libm::logf(r) / r);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_core::SeedableRng;
    use rand_xoshiro::Xoshiro256PlusPlus;

    #[test]
    fn uniform_is_in_the_unit_interval_with_mean_one_half() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(7);
        let n = 100_000;
        let mut sum = 0.0_f64;
        for _ in 0..n {
            let u = uniform(&mut rng);
            assert!((0.0..1.0).contains(&u));
            sum += f64::from(u);
        }
        // sd of the mean: 1/√(12 n) ≈ 0.0009.
        assert!((sum / f64::from(n) - 0.5).abs() < 0.004);
    }

    #[test]
    fn standard_normal_moments() {
        let mut rng = Xoshiro256PlusPlus::seed_from_u64(11);
        let n = 200_000;
        let (mut sum, mut sum2, mut sum4) = (0.0_f64, 0.0_f64, 0.0_f64);
        let mut beyond_two = 0;
        for _ in 0..n {
            let z = f64::from(standard_normal(&mut rng));
            assert!(z.is_finite());
            sum += z;
            sum2 += z * z;
            sum4 += z * z * z * z;
            if z.abs() > 2.0 {
                beyond_two += 1;
            }
        }
        let n = f64::from(n);
        let mean = sum / n;
        let var = sum2 / n - mean * mean;
        // sd of the mean 0.0022, of the variance 0.0032, of the 4th moment ≈ 0.022.
        assert!(mean.abs() < 0.01, "mean {mean}");
        assert!((var - 1.0).abs() < 0.015, "variance {var}");
        assert!((sum4 / n - 3.0).abs() < 0.1, "fourth moment {}", sum4 / n);
        // P(|Z| > 2) = 0.0455; sd of the fraction 0.00047.
        assert!((beyond_two as f64 / n - 0.0455).abs() < 0.0025);
    }
}
