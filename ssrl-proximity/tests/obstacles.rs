//! Ray casting checked against the shapes themselves: a hit lies on the obstacle's
//! edge and nothing before it is inside; a miss never passes through it.

use proptest::prelude::*;
use ssrl_proximity::{BoxObstacle, Cylinder, Obstacle, Point, Ray, Segment, Vector};

/// The obstacle shrunk by `by` cm: its interior, away from rounding at the edge.
fn shrunk(o: &Obstacle, by: f32) -> Option<Obstacle> {
    match *o {
        Obstacle::Box(b) => (b.half_extents.min() > by).then(|| {
            Obstacle::Box(BoxObstacle {
                half_extents: b.half_extents - Vector::new(by, by),
                ..b
            })
        }),
        Obstacle::Cylinder(c) => (c.radius > by).then_some(Obstacle::Cylinder(Cylinder {
            radius: c.radius - by,
            ..c
        })),
        Obstacle::Wall(_) => None,
    }
}

fn obstacle() -> impl Strategy<Value = Obstacle> {
    let at = -20.0_f32..20.0;
    prop_oneof![
        (at.clone(), at.clone(), at.clone(), at.clone())
            .prop_filter("a wall has a length", |(a, b, c, d)| (a - c).abs()
                + (b - d).abs()
                > 0.1)
            .prop_map(|(a, b, c, d)| Obstacle::wall(a, b, c, d)),
        (
            at.clone(),
            at.clone(),
            0.1_f32..8.0,
            0.1_f32..8.0,
            -4.0_f32..4.0
        )
            .prop_map(|(x, y, hx, hy, angle)| Obstacle::boxed(x, y, hx, hy, angle, 5.0)),
        (at.clone(), at, 0.1_f32..8.0).prop_map(|(x, y, r)| Obstacle::cylinder(x, y, r, 5.0)),
    ]
}

/// Whether the segment from `p` to `q` crosses the wall `s` away from its ends (by
/// 1e-3 of its length) and at an angle: an independent test by orientations.
fn crosses(s: &Segment, p: Point, q: Point) -> bool {
    let e = s.b - s.a;
    let side = |x: Point| e.x * (x.y - s.a.y) - e.y * (x.x - s.a.x);
    let (sp, sq) = (side(p), side(q));
    if sp * sq >= 0.0 {
        return false;
    }
    let t = sp / (sp - sq);
    let x = p + (q - p) * t;
    let along = (x - s.a).dot(&e) / e.norm_squared();
    let sine = (side(q) - side(p)).abs() / (e.norm() * (q - p).norm());
    (1e-3..=1.0 - 1e-3).contains(&along) && sine > 1e-2
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn ray_hits_are_on_the_edge_and_misses_miss(
        o in obstacle(),
        ox in -30.0_f32..30.0,
        oy in -30.0_f32..30.0,
        angle in -4.0_f32..4.0,
    ) {
        let ray = Ray::at_angle(Point::new(ox, oy), angle);
        let at = |t: f32| ray.origin + ray.direction * t;
        let interior = shrunk(&o, 1e-3);
        match o.ray_distance(&ray) {
            Some(t) => {
                prop_assert!(t >= 0.0 && t.is_finite());
                // The hit is on the obstacle (within rounding).
                prop_assert!(o.distance_to(at(t)) < 1e-3, "{:?} at {}: {}", o, t, o.distance_to(at(t)));
                if t > 0.0 {
                    // Nothing before it is inside.
                    if let Some(inner) = interior {
                        for k in 0..100 {
                            let p = at(t * k as f32 / 100.0);
                            prop_assert!(inner.distance_to(p) > 0.0, "{:?} before {} at {}", o, t, p);
                        }
                    }
                } else if !matches!(o, Obstacle::Wall(_)) {
                    // 0: the origin is inside or on the edge.
                    prop_assert!(o.distance_to(ray.origin) < 1e-3);
                }
            }
            None => {
                match (&o, interior) {
                    (Obstacle::Wall(s), _) => {
                        prop_assert!(!crosses(s, ray.origin, at(100.0)), "{:?} missed", s);
                    }
                    (_, Some(inner)) => {
                        for k in 0..=2000 {
                            let p = at(k as f32 * 0.05);
                            prop_assert!(inner.distance_to(p) > 0.0, "{:?} missed at {}", o, p);
                        }
                    }
                    _ => {}
                }
            }
        }
    }

    /// The disc's first contact along a move, against sampling the move.
    #[test]
    fn swept_contact_is_the_first_touch(
        o in obstacle(),
        ox in -30.0_f32..30.0,
        oy in -30.0_f32..30.0,
        angle in -4.0_f32..4.0,
        radius in 0.5_f32..5.0,
    ) {
        let from = Point::new(ox, oy);
        prop_assume!(o.distance_to(from) > radius + 1e-3);
        let direction = Vector::new(angle.cos(), angle.sin());
        let at = |t: f32| from + direction * t;
        match o.swept_contact(from, direction, radius, 1e-4) {
            Some(t) => {
                prop_assert!((o.distance_to(at(t)) - radius).abs() < 1e-3, "{:?} at {}", o, t);
                for k in 0..100 {
                    prop_assert!(o.distance_to(at(t * k as f32 / 100.0)) > radius - 1e-3);
                }
            }
            None => {
                for k in 0..=2000 {
                    prop_assert!(o.distance_to(at(k as f32 * 0.05)) > radius - 1e-3, "{:?}", o);
                }
            }
        }
    }
}
