//! The infrared sensor's response to one ray: Enki's `IRSensor::responseFunction`.
//!
//! All numbers are the e-puck's, from `enki/robots/e-puck/EPuck.cpp` lines 84–91
//! (every one of the eight sensors is built with the same
//! `2.5, …, 12, 3731, 0.3, 0.7, 10`: height, orientation, range, m, x0, c, noise sd),
//! and the ray layout from `enki/interactions/IRSensor.cpp` lines 54–56 and 74–75.
//! Line numbers refer to enki-community/enki at commit
//! `bb486bfb1ea6c038b3eaad847dda91abe363cc5d`.

/// Maximum response `m` (Enki units): the reading at and below [`X0`], and the top of
/// the clamp. `EPuck.cpp:84–91`, sixth constructor argument.
pub const M: f32 = 3731.0;

/// Distance of the response's maximum `x0`, cm. `EPuck.cpp:84–91`, seventh argument.
pub const X0: f32 = 0.3;

/// Third parameter `c` of the response, cm². `EPuck.cpp:84–91`, eighth argument.
/// Enki asserts `c − x0² > 0` (`IRSensor.cpp:65`): here 0.61.
pub const C: f32 = 0.7;

/// Detection range, cm: a ray sees nothing farther. `EPuck.cpp:84–91`, fifth
/// argument.
pub const RANGE: f32 = 12.0;

/// The sensors' height above the ground, cm: an obstacle lower than this is not seen
/// (`IRSensor.cpp:110`, `if (height > po->getHeight()) return;` — an obstacle exactly
/// this high is seen). `EPuck.cpp:84–91`, third argument.
pub const HEIGHT: f32 = 2.5;

/// Standard deviation of the Gaussian noise added to each reading, Enki units.
/// `EPuck.cpp:84–91`, ninth argument; applied in `IRSensor.cpp:264`.
pub const NOISE_SD: f32 = 10.0;

/// Half-aperture of the three rays, rad: the side rays are at ∓15° of the sensor's
/// axis (`IRSensor.cpp:54`, `aperture(15.*M_PI/180.)`; `IRSensor.cpp:74–75`, ray `i`
/// at `−aperture + i·aperture`, so ray 0 is the right one, ray 1 the centre, ray 2
/// the left one).
pub const APERTURE: f32 = 15.0 * core::f32::consts::PI / 180.0;

/// `1 / cos 15°` ≈ 1.0353: the centre ray's correction factor (`IRSensor.cpp:55`,
/// `alpha(1/cos(aperture))`; used in `IRSensor.cpp:276`).
pub const ALPHA: f32 = 1.035_276_2;

/// The response `F(x)` of one ray that meets an obstacle at `x` cm from the sensor,
/// Enki units (`IRSensor.cpp:280–290`):
///
/// * `m` for `x < x0`;
/// * 0 for `x > range`;
/// * `m·(c − x0²) / (x² − 2·x0·x + c)` between (≈ 2069 at 1 cm, 650 at 2, 159 at 4,
///   38.0 at 8, 16.6 at 12).
///
/// The formula equals `m` at `x0`, so the response is continuous there; at `range` it
/// drops from ≈ 16.6 to 0.
pub fn response(x: f32) -> f32 {
    if x < X0 {
        M
    } else if x > RANGE {
        0.0
    } else {
        M * (C - X0 * X0) / (x * x - 2.0 * X0 * x + C)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn alpha_is_the_inverse_cosine_of_the_aperture() {
        assert!((ALPHA - 1.0 / libm::cosf(APERTURE)).abs() < 1e-6);
        assert!((APERTURE.to_degrees() - 15.0).abs() < 1e-5);
    }

    #[test]
    fn response_is_continuous_at_x0() {
        assert!((response(X0) - M).abs() < 0.01);
        assert_eq!(response(X0 - 1e-3), M);
    }
}
