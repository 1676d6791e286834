//! Obstacles and exact, `f32` ray casting against them.
//!
//! Three shapes: a wall segment ([`Segment`], seen at any height, as Enki's walls
//! are), a box ([`BoxObstacle`], rotated by any angle) and a cylinder
//! ([`Cylinder`]). Boxes and cylinders have a height; an IR sensor sees them only if
//! they are at least as high as it is ([`crate::response::HEIGHT`]).
//!
//! Rays are cast forward only, from the sensor's own position, and a ray that starts
//! inside (or on the edge of) a box or a cylinder meets it at distance 0, as Enki's
//! do: its Cyrus–Beck polygon test returns the entering parameter `tE = 0` for a ray
//! starting inside (`IRSensor.cpp:330, 380`) and its cylinder test clamps a negative
//! distance to 0 (`IRSensor.cpp:144–145`).

use crate::{Point, Vector};

/// Below this, a ray and an edge are taken as parallel (Enki's Cyrus–Beck test uses
/// `1e-8` in double, `IRSensor.cpp:342`; `f32` needs a coarser bound).
const PARALLEL: f32 = 1e-7;

/// A wall: a segment from `a` to `b`, zero thickness, seen from both sides and at any
/// height (Enki's walls are seen whatever their colour or height,
/// `IRSensor.cpp:180–258`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// One end, cm.
    pub a: Point,
    /// The other end, cm.
    pub b: Point,
}

/// A box: a rectangle of half-extents `half_extents` (along its own x and y axes)
/// centred at `centre`, its x axis at `angle` rad from the world's x axis
/// (counter-clockwise), `height` cm high. Enki's `setRectangular(l1, l2, height, …)`
/// (`PhysicalEngine.cpp:281–285`, the part built at lines 94–103) at the object's
/// position and angle, with `half_extents = (l1/2, l2/2)`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoxObstacle {
    /// The centre, cm.
    pub centre: Point,
    /// Half the box's length and width along its own axes, cm.
    pub half_extents: Vector,
    /// The box's rotation, rad, counter-clockwise.
    pub angle: f32,
    /// Height, cm.
    pub height: f32,
}

/// A cylinder of `radius` standing at `centre`, `height` cm high: Enki's
/// `setCylindric(radius, height, …)` (`PhysicalEngine.cpp:263–267`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cylinder {
    /// The centre, cm.
    pub centre: Point,
    /// Radius, cm.
    pub radius: f32,
    /// Height, cm.
    pub height: f32,
}

/// One obstacle of the arena.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Obstacle {
    /// A wall segment (always seen).
    Wall(Segment),
    /// A box.
    Box(BoxObstacle),
    /// A cylinder.
    Cylinder(Cylinder),
}

/// A ray: an origin and a unit direction.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Ray {
    /// Where the ray starts, cm.
    pub origin: Point,
    /// Its direction, a unit vector.
    pub direction: Vector,
}

impl Ray {
    /// A ray from `origin` at `angle` rad (world frame, 0 = east, counter-clockwise).
    pub fn at_angle(origin: Point, angle: f32) -> Ray {
        let (sin, cos) = libm::sincosf(angle);
        Ray {
            origin,
            direction: Vector::new(cos, sin),
        }
    }
}

fn cross(a: Vector, b: Vector) -> f32 {
    a.x * b.y - a.y * b.x
}

/// Rotates `v` by `-angle` given the angle's `(sin, cos)`.
fn unrotate(v: Vector, (sin, cos): (f32, f32)) -> Vector {
    Vector::new(cos * v.x + sin * v.y, -sin * v.x + cos * v.y)
}

impl Segment {
    /// A segment from `(ax, ay)` to `(bx, by)`.
    pub fn new(ax: f32, ay: f32, bx: f32, by: f32) -> Segment {
        Segment {
            a: Point::new(ax, ay),
            b: Point::new(bx, by),
        }
    }

    /// The four walls of the square arena `[0, side]²`: south, east, north, west,
    /// each from one corner to the next counter-clockwise.
    pub fn square_boundary(side: f32) -> [Segment; 4] {
        [
            Segment::new(0.0, 0.0, side, 0.0),
            Segment::new(side, 0.0, side, side),
            Segment::new(side, side, 0.0, side),
            Segment::new(0.0, side, 0.0, 0.0),
        ]
    }

    /// Its length, cm.
    pub fn length(&self) -> f32 {
        (self.b - self.a).norm()
    }

    /// Distance along `ray` to the segment, if the ray meets it. A ray parallel to
    /// the segment (collinear included) does not meet it, as a ray running along
    /// Enki's square wall does not (`IRSensor.cpp:208–218` only count a ray whose end
    /// point is past the wall).
    pub fn ray_distance(&self, ray: &Ray) -> Option<f32> {
        let e = self.b - self.a;
        let denominator = cross(ray.direction, e);
        if denominator.abs() <= PARALLEL * e.norm() {
            return None;
        }
        let w = self.a - ray.origin;
        let t = cross(w, e) / denominator;
        let s = cross(w, ray.direction) / denominator;
        (t >= 0.0 && (0.0..=1.0).contains(&s)).then_some(t)
    }

    /// The point of the segment nearest to `p`.
    pub fn nearest_point(&self, p: Point) -> Point {
        let e = self.b - self.a;
        let length2 = e.norm_squared();
        if length2 == 0.0 {
            return self.a;
        }
        let s = ((p - self.a).dot(&e) / length2).clamp(0.0, 1.0);
        self.a + e * s
    }

    /// Distance from `p` to the segment, cm.
    pub fn distance_to(&self, p: Point) -> f32 {
        (p - self.nearest_point(p)).norm()
    }
}

impl BoxObstacle {
    /// A box of half-extents `(hx, hy)` at `(x, y)`, rotated by `angle`, `height`
    /// high.
    pub fn new(x: f32, y: f32, hx: f32, hy: f32, angle: f32, height: f32) -> BoxObstacle {
        BoxObstacle {
            centre: Point::new(x, y),
            half_extents: Vector::new(hx, hy),
            angle,
            height,
        }
    }

    fn sin_cos(&self) -> (f32, f32) {
        libm::sincosf(self.angle)
    }

    /// `p` in the box's own frame (origin at the centre, axes along its sides).
    fn local(&self, p: Point) -> Vector {
        unrotate(p - self.centre, self.sin_cos())
    }

    /// Its four corners, counter-clockwise.
    pub fn corners(&self) -> [Point; 4] {
        let (sin, cos) = self.sin_cos();
        let u = Vector::new(cos, sin) * self.half_extents.x;
        let v = Vector::new(-sin, cos) * self.half_extents.y;
        let c = self.centre;
        [c - u - v, c + u - v, c + u + v, c - u + v]
    }

    /// Its two unit axes (its x and its y axis) in the world frame.
    pub fn axes(&self) -> [Vector; 2] {
        let (sin, cos) = self.sin_cos();
        [Vector::new(cos, sin), Vector::new(-sin, cos)]
    }

    /// Whether `p` is inside the box or on its edge.
    pub fn contains(&self, p: Point) -> bool {
        let q = self.local(p);
        q.x.abs() <= self.half_extents.x && q.y.abs() <= self.half_extents.y
    }

    /// Distance along `ray` to the box, 0 if the ray starts inside it or on its edge
    /// (Enki's Cyrus–Beck test, `IRSensor.cpp:323–381`; the slab method here).
    pub fn ray_distance(&self, ray: &Ray) -> Option<f32> {
        let sc = self.sin_cos();
        let o = unrotate(ray.origin - self.centre, sc);
        let d = unrotate(ray.direction, sc);
        let h = self.half_extents;
        if o.x.abs() <= h.x && o.y.abs() <= h.y {
            return Some(0.0);
        }
        let mut enter = 0.0_f32;
        let mut leave = f32::INFINITY;
        for (o, d, h) in [(o.x, d.x, h.x), (o.y, d.y, h.y)] {
            if d.abs() <= PARALLEL {
                if o.abs() > h {
                    return None;
                }
                continue;
            }
            let (t1, t2) = ((-h - o) / d, (h - o) / d);
            let (near, far) = if t1 <= t2 { (t1, t2) } else { (t2, t1) };
            enter = enter.max(near);
            leave = leave.min(far);
            if enter > leave {
                return None;
            }
        }
        Some(enter)
    }

    /// Distance from `p` to the box (0 inside), cm.
    pub fn distance_to(&self, p: Point) -> f32 {
        let q = self.local(p);
        let outside = Vector::new(
            (q.x.abs() - self.half_extents.x).max(0.0),
            (q.y.abs() - self.half_extents.y).max(0.0),
        );
        outside.norm()
    }
}

impl Cylinder {
    /// A cylinder of `radius` at `(x, y)`, `height` high.
    pub fn new(x: f32, y: f32, radius: f32, height: f32) -> Cylinder {
        Cylinder {
            centre: Point::new(x, y),
            radius,
            height,
        }
    }

    /// Distance along `ray` to the cylinder, 0 if the ray starts inside it or on its
    /// edge (`IRSensor.cpp:144–145`). Unlike Enki's test, which uses only `sin²` of
    /// the angle between the ray and the centre (`IRSensor.cpp:135–144`) and so also
    /// sees a cylinder just behind the sensor, this one looks forward only.
    pub fn ray_distance(&self, ray: &Ray) -> Option<f32> {
        ray_circle(ray, self.centre, self.radius)
    }

    /// Distance from `p` to the cylinder (0 inside), cm.
    pub fn distance_to(&self, p: Point) -> f32 {
        ((p - self.centre).norm() - self.radius).max(0.0)
    }
}

/// Distance along `ray` to the disc of `radius` at `centre`, 0 from inside or on it.
fn ray_circle(ray: &Ray, centre: Point, radius: f32) -> Option<f32> {
    let v = centre - ray.origin;
    let v2 = v.norm_squared();
    let r2 = radius * radius;
    if v2 <= r2 {
        return Some(0.0);
    }
    let along = v.dot(&ray.direction);
    if along < 0.0 {
        return None;
    }
    let off2 = (v2 - along * along).max(0.0);
    if off2 > r2 {
        return None;
    }
    Some((along - libm::sqrtf(r2 - off2)).max(0.0))
}

impl Obstacle {
    /// A wall from `(ax, ay)` to `(bx, by)`.
    pub fn wall(ax: f32, ay: f32, bx: f32, by: f32) -> Obstacle {
        Obstacle::Wall(Segment::new(ax, ay, bx, by))
    }

    /// A box of half-extents `(hx, hy)` at `(x, y)`, rotated by `angle` rad,
    /// `height` high.
    pub fn boxed(x: f32, y: f32, hx: f32, hy: f32, angle: f32, height: f32) -> Obstacle {
        Obstacle::Box(BoxObstacle::new(x, y, hx, hy, angle, height))
    }

    /// A cylinder of `radius` at `(x, y)`, `height` high.
    pub fn cylinder(x: f32, y: f32, radius: f32, height: f32) -> Obstacle {
        Obstacle::Cylinder(Cylinder::new(x, y, radius, height))
    }

    /// Its height, cm; `None` for a wall, which is seen at any height.
    pub fn height(&self) -> Option<f32> {
        match self {
            Obstacle::Wall(_) => None,
            Obstacle::Box(b) => Some(b.height),
            Obstacle::Cylinder(c) => Some(c.height),
        }
    }

    /// Whether a sensor at `sensor_height` sees it: walls always, a box or a cylinder
    /// if it is at least as high (`IRSensor.cpp:110` and `168`).
    pub fn seen_from(&self, sensor_height: f32) -> bool {
        self.height().is_none_or(|h| sensor_height <= h)
    }

    /// Distance along `ray` to the obstacle, if the ray meets it.
    pub fn ray_distance(&self, ray: &Ray) -> Option<f32> {
        match self {
            Obstacle::Wall(s) => s.ray_distance(ray),
            Obstacle::Box(b) => b.ray_distance(ray),
            Obstacle::Cylinder(c) => c.ray_distance(ray),
        }
    }

    /// Distance from `p` to the obstacle (0 inside a box or a cylinder), cm.
    pub fn distance_to(&self, p: Point) -> f32 {
        match self {
            Obstacle::Wall(s) => s.distance_to(p),
            Obstacle::Box(b) => b.distance_to(p),
            Obstacle::Cylinder(c) => c.distance_to(p),
        }
    }

    /// A short name for messages: "wall", "box" or "cylinder".
    pub fn kind(&self) -> &'static str {
        match self {
            Obstacle::Wall(_) => "wall",
            Obstacle::Box(_) => "box",
            Obstacle::Cylinder(_) => "cylinder",
        }
    }

    /// The smallest axis-aligned rectangle holding it: `(min, max)` corners.
    pub fn bounds(&self) -> (Point, Point) {
        match self {
            Obstacle::Wall(s) => (s.a.inf(&s.b), s.a.sup(&s.b)),
            Obstacle::Box(b) => {
                let c = b.corners();
                let min = c[1..].iter().fold(c[0], |m, p| m.inf(p));
                let max = c[1..].iter().fold(c[0], |m, p| m.sup(p));
                (min, max)
            }
            Obstacle::Cylinder(c) => {
                let r = Vector::new(c.radius, c.radius);
                (c.centre - r, c.centre + r)
            }
        }
    }
}

/// Distance along `ray` at which it enters the disc of `radius` at `centre`, for an
/// origin outside the disc.
fn entry_circle(ray: &Ray, centre: Point, radius: f32) -> Option<f32> {
    ray_circle(ray, centre, radius).filter(|_| (ray.origin - centre).norm() > radius)
}

impl Obstacle {
    /// The point of the obstacle nearest to `p` (`p` itself inside a box or a
    /// cylinder).
    pub fn nearest_point(&self, p: Point) -> Point {
        match self {
            Obstacle::Wall(s) => s.nearest_point(p),
            Obstacle::Box(b) => {
                let q = b.local(p);
                let h = b.half_extents;
                let clamped = Vector::new(q.x.clamp(-h.x, h.x), q.y.clamp(-h.y, h.y));
                let [u, v] = b.axes();
                b.centre + u * clamped.x + v * clamped.y
            }
            Obstacle::Cylinder(c) => {
                let v = p - c.centre;
                let n = v.norm();
                if n <= c.radius {
                    p
                } else {
                    c.centre + v * (c.radius / n)
                }
            }
        }
    }

    /// How far a disc of `radius` centred at `from` can move along the unit vector
    /// `direction` before it touches the obstacle: the ray's entry into the obstacle
    /// grown by `radius` (a capsule for a wall, a rounded box, a larger disc), exact.
    /// `None` if it never does.
    ///
    /// A disc already within `touch` of touching (its centre at `radius ± touch` from
    /// the obstacle) gives `Some(0.0)` if it moves towards the obstacle and `None`
    /// if it moves away or along it, so that a body stopped against an obstacle can
    /// leave it. The caller checks beforehand that the disc is not deeper.
    pub fn swept_contact(
        &self,
        from: Point,
        direction: Vector,
        radius: f32,
        touch: f32,
    ) -> Option<f32> {
        let nearest = self.nearest_point(from);
        let offset = from - nearest;
        let gap = offset.norm();
        if gap <= radius + touch {
            // Touching: contact now if moving towards the obstacle (for a convex
            // obstacle, the disc leaves it or slides along it otherwise).
            return (offset.dot(&direction) < 0.0 || gap == 0.0).then_some(0.0);
        }
        let ray = Ray {
            origin: from,
            direction,
        };
        let pieces: [Option<f32>; 6] = match self {
            Obstacle::Cylinder(c) => [
                entry_circle(&ray, c.centre, c.radius + radius),
                None,
                None,
                None,
                None,
                None,
            ],
            Obstacle::Wall(s) => {
                let along = s.b - s.a;
                let core = BoxObstacle {
                    centre: s.a + along * 0.5,
                    half_extents: Vector::new(0.5 * along.norm(), radius),
                    angle: libm::atan2f(along.y, along.x),
                    height: 0.0,
                };
                [
                    core.ray_distance(&ray),
                    entry_circle(&ray, s.a, radius),
                    entry_circle(&ray, s.b, radius),
                    None,
                    None,
                    None,
                ]
            }
            Obstacle::Box(b) => {
                let wide = BoxObstacle {
                    half_extents: b.half_extents + Vector::new(radius, 0.0),
                    ..*b
                };
                let tall = BoxObstacle {
                    half_extents: b.half_extents + Vector::new(0.0, radius),
                    ..*b
                };
                let [c0, c1, c2, c3] = b.corners();
                [
                    wide.ray_distance(&ray),
                    tall.ray_distance(&ray),
                    entry_circle(&ray, c0, radius),
                    entry_circle(&ray, c1, radius),
                    entry_circle(&ray, c2, radius),
                    entry_circle(&ray, c3, radius),
                ]
            }
        };
        pieces.into_iter().flatten().reduce(f32::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};

    fn east(x: f32, y: f32) -> Ray {
        Ray::at_angle(Point::new(x, y), 0.0)
    }

    #[test]
    fn segment_ray_distances() {
        let wall = Segment::new(10.0, -5.0, 10.0, 5.0);
        assert!((wall.ray_distance(&east(0.0, 0.0)).unwrap() - 10.0).abs() < 1e-5);
        assert!((wall.ray_distance(&east(0.0, 5.0)).unwrap() - 10.0).abs() < 1e-5);
        assert_eq!(wall.ray_distance(&east(0.0, 5.01)), None);
        assert_eq!(wall.ray_distance(&east(10.5, 0.0)), None, "behind");
        // At 45° from (5, 0) the ray meets the wall at its end (10, 5), 5·√2 away.
        let d = wall
            .ray_distance(&Ray::at_angle(Point::new(5.0, 0.0), FRAC_PI_4))
            .unwrap();
        assert!((d - 5.0 * 2f32.sqrt()).abs() < 1e-4);
        // Along the wall: no hit.
        assert_eq!(
            wall.ray_distance(&Ray::at_angle(Point::new(10.0, -8.0), FRAC_PI_2)),
            None
        );
    }

    #[test]
    fn box_ray_distances() {
        let b = BoxObstacle::new(10.0, 0.0, 2.0, 1.0, 0.0, 5.0);
        assert!((b.ray_distance(&east(0.0, 0.0)).unwrap() - 8.0).abs() < 1e-5);
        assert_eq!(b.ray_distance(&east(0.0, 1.5)), None);
        assert_eq!(b.ray_distance(&east(10.0, 0.5)), Some(0.0), "inside");
        assert_eq!(b.ray_distance(&east(13.0, 0.0)), None, "behind");
        // Rotated 45°: a square of half side 1 at (10, 0) has a corner at 10 − √2.
        let diamond = BoxObstacle::new(10.0, 0.0, 1.0, 1.0, FRAC_PI_4, 5.0);
        let d = diamond.ray_distance(&east(0.0, 0.0)).unwrap();
        assert!((d - (10.0 - 2f32.sqrt())).abs() < 1e-4, "{d}");
        // From the west, heading east at y = 0.5: the edge x + y = 10 − √2 (local).
        let d = diamond.ray_distance(&east(0.0, 0.5)).unwrap();
        assert!((d - (10.0 - 2f32.sqrt() + 0.5)).abs() < 1e-4, "{d}");
        // Straight down onto the top edge.
        let d = b
            .ray_distance(&Ray::at_angle(Point::new(9.0, 4.0), -FRAC_PI_2))
            .unwrap();
        assert!((d - 3.0).abs() < 1e-5);
    }

    #[test]
    fn cylinder_ray_distances() {
        let c = Cylinder::new(10.0, 0.0, 2.0, 5.0);
        assert!((c.ray_distance(&east(0.0, 0.0)).unwrap() - 8.0).abs() < 1e-5);
        // Off-centre by 1: the chord's near end at 10 − √3.
        let d = c.ray_distance(&east(0.0, 1.0)).unwrap();
        assert!((d - (10.0 - 3f32.sqrt())).abs() < 1e-4);
        assert_eq!(c.ray_distance(&east(0.0, 2.01)), None);
        assert_eq!(c.ray_distance(&east(11.0, 0.0)), Some(0.0), "inside");
        assert_eq!(
            c.ray_distance(&Ray::at_angle(Point::new(12.5, 0.0), 0.0)),
            None,
            "behind"
        );
        assert_eq!(
            c.ray_distance(&Ray::at_angle(Point::new(12.5, 0.0), PI))
                .map(|d| (d * 1e4).round()),
            Some(5000.0)
        );
    }

    #[test]
    fn distances_to_points() {
        let b = BoxObstacle::new(0.0, 0.0, 2.0, 1.0, FRAC_PI_2, 1.0);
        // Rotated 90°: it spans x ∈ [−1, 1], y ∈ [−2, 2].
        assert!((b.distance_to(Point::new(3.0, 0.0)) - 2.0).abs() < 1e-5);
        assert!((b.distance_to(Point::new(0.0, 5.0)) - 3.0).abs() < 1e-5);
        assert!((b.distance_to(Point::new(4.0, 6.0)) - 5.0).abs() < 1e-4);
        assert_eq!(b.distance_to(Point::new(0.5, 1.5)), 0.0);
        let s = Segment::new(0.0, 0.0, 10.0, 0.0);
        assert_eq!(s.distance_to(Point::new(5.0, 3.0)), 3.0);
        assert_eq!(s.distance_to(Point::new(13.0, 4.0)), 5.0);
        let c = Cylinder::new(0.0, 0.0, 1.0, 1.0);
        assert_eq!(c.distance_to(Point::new(0.0, 3.0)), 2.0);
    }

    #[test]
    fn heights() {
        let low = Obstacle::Cylinder(Cylinder::new(0.0, 0.0, 1.0, 2.0));
        let exact = Obstacle::Cylinder(Cylinder::new(0.0, 0.0, 1.0, 2.5));
        let wall = Obstacle::Wall(Segment::new(0.0, 0.0, 1.0, 0.0));
        assert!(!low.seen_from(2.5));
        assert!(exact.seen_from(2.5));
        assert!(wall.seen_from(2.5));
    }
}
