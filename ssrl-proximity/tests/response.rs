//! The response function against values computed here from Enki's formula
//! (`IRSensor.cpp:280–290`) with the e-puck's constants written out
//! (`EPuck.cpp:84`: m = 3731, x0 = 0.3, c = 0.7, range = 12), in f64.

use ssrl_proximity::response::{RANGE, response};

fn enki_f(x: f64) -> f64 {
    let (m, x0, c, range) = (3731.0, 0.3, 0.7, 12.0);
    if x < x0 {
        m
    } else if x > range {
        0.0
    } else {
        m * (c - x0 * x0) / (x * x - 2.0 * x0 * x + c)
    }
}

#[test]
fn response_at_the_notes_distances() {
    // (distance, value from the formula by hand: 2275.91 / denominator)
    let by_hand = [
        (1.0, 2275.91 / 1.1),
        (2.0, 2275.91 / 3.5),
        (4.0, 2275.91 / 14.3),
        (8.0, 2275.91 / 59.9),
        (12.0, 2275.91 / 137.5),
    ];
    for (x, expected) in by_hand {
        let got = f64::from(response(x as f32));
        assert!(
            (got - expected).abs() < 1e-3 * expected,
            "F({x}) = {got}, expected {expected}"
        );
        assert!((got - enki_f(x)).abs() < 1e-3 * expected);
    }
    // The notes' rounded figures.
    assert_eq!(response(1.0).round(), 2069.0);
    assert_eq!(response(2.0).round(), 650.0);
    assert_eq!(response(4.0).round(), 159.0);
    assert_eq!(response(8.0).round(), 38.0);
    assert_eq!((response(12.0) * 10.0).round(), 166.0);
}

#[test]
fn response_below_x0_is_m_and_beyond_range_is_zero() {
    for x in [-1.0, 0.0, 0.1, 0.29] {
        assert_eq!(response(x), 3731.0, "F({x})");
    }
    for x in [12.001, 13.0, 100.0, f32::INFINITY] {
        assert_eq!(response(x), 0.0, "F({x})");
    }
    assert!(response(RANGE) > 16.0);
}

#[test]
fn response_decreases_with_distance() {
    let mut previous = response(0.3);
    let mut x = 0.35_f32;
    while x <= 12.0 {
        let f = response(x);
        assert!(f < previous, "F({x}) = {f} >= {previous}");
        assert!((f64::from(f) - enki_f(f64::from(x))).abs() < 1e-3 * enki_f(f64::from(x)));
        previous = f;
        x += 0.05;
    }
}
