//! The arena's layout: the square `[0, side]²` and its obstacles, validated; the
//! robot's collisions with them and a random free start pose.
//!
//! # What "touching" and "overlapping" mean
//!
//! Two obstacles *overlap* when one reaches more than [`TOUCH`] (1 µm) into the other;
//! obstacles that share only an edge, a corner or a wall's end *touch*, which is
//! accepted (walls may meet at corners and T-junctions, boxes may stand side by side).
//! An obstacle is *out of the arena* when any part of it lies more than [`TOUCH`]
//! past the arena's boundary: one lying along the boundary is accepted. The
//! tolerance only absorbs `f32` rounding of rotated corners.
//!
//! # The robot
//!
//! The robot is a disc of radius [`BODY_RADIUS`]. It *collides* at a position where
//! its disc reaches into an obstacle or past the boundary (its [`clearance`] is
//! negative) and is *free* where it touches nothing (clearance positive); obstacles
//! of every height stop it — height matters to the sensors only, as in Enki, whose
//! physics ignores heights (`World::collideObjects` and `collideWithSquareWalls`,
//! `PhysicalEngine.cpp:796–1040`, never read one).
//!
//! [`clearance`]: Layout::clearance

use core::fmt;

use rand_core::Rng;

use crate::obstacle::{Obstacle, Ray, Segment};
use crate::random::uniform;
use crate::{BODY_RADIUS, Point, Pose, Vector};

/// How far, cm, one shape may reach into another (or past the boundary) and still be
/// taken as touching it: rounding, not geometry.
pub const TOUCH: f32 = 1e-4;

/// The free-start search of [`Layout::new`] tries the centres of a
/// `START_GRID × START_GRID` grid over the positions the robot's disc fits in.
pub const START_GRID: usize = 256;

/// Why a layout was refused, or why no free pose was found. Each message names the
/// obstacle (its index in the list given to [`Layout::new`], and its kind) and the
/// offending values.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum LayoutError {
    /// The arena's side is not a finite positive number.
    InvalidSide {
        /// The side given, cm.
        side: f32,
    },
    /// A coordinate, angle or size of an obstacle is not finite.
    NonFinite {
        /// The obstacle's index.
        index: usize,
        /// "wall", "box" or "cylinder".
        kind: &'static str,
        /// Which value.
        field: &'static str,
        /// The value.
        value: f32,
    },
    /// A size of an obstacle (a wall's length, a half-extent, a radius, a height) is
    /// zero or negative.
    NonPositive {
        /// The obstacle's index.
        index: usize,
        /// "wall", "box" or "cylinder".
        kind: &'static str,
        /// Which value.
        field: &'static str,
        /// The value.
        value: f32,
    },
    /// An obstacle lies partly or wholly outside the arena.
    OutOfArena {
        /// The obstacle's index.
        index: usize,
        /// "wall", "box" or "cylinder".
        kind: &'static str,
        /// The south-west corner of its bounding rectangle, cm.
        min: Point,
        /// The north-east corner of its bounding rectangle, cm.
        max: Point,
        /// The arena's side, cm.
        side: f32,
        /// Whether none of it is inside.
        wholly: bool,
    },
    /// Two obstacles overlap.
    Overlap {
        /// The first one's index (the smaller).
        first: usize,
        /// Its kind.
        first_kind: &'static str,
        /// The second one's index.
        second: usize,
        /// Its kind.
        second_kind: &'static str,
        /// How far they reach into each other, cm: for two boxes or a box and a
        /// wall, the smallest push that would separate them; for a cylinder, its
        /// radius less the distance from its centre to the other shape; for two
        /// walls, how far the shorter end reaches past the other's line (or, along
        /// one line, the length they share).
        depth: f32,
    },
    /// [`Layout::new`]'s grid search found no position where the robot touches
    /// nothing.
    NoFreeStart {
        /// The grid's spacing, cm.
        grid_step: f32,
        /// The positions tried.
        candidates: usize,
    },
    /// [`Layout::sample_free_pose`] found no free position in its tries.
    NoFreePose {
        /// The positions tried.
        tries: u32,
    },
}

impl fmt::Display for LayoutError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            LayoutError::InvalidSide { side } => {
                write!(
                    f,
                    "the arena's side must be a finite positive length, not {side} cm"
                )
            }
            LayoutError::NonFinite {
                index,
                kind,
                field,
                value,
            } => write!(
                f,
                "obstacle {index} ({kind}): {field} is {value}, not a finite number"
            ),
            LayoutError::NonPositive {
                index,
                kind,
                field,
                value,
            } => write!(
                f,
                "obstacle {index} ({kind}): {field} is {value} cm, it must be positive"
            ),
            LayoutError::OutOfArena {
                index,
                kind,
                min,
                max,
                side,
                wholly,
            } => write!(
                f,
                "obstacle {index} ({kind}) spans x {}..{}, y {}..{} cm: {} outside the arena [0, {side}]²",
                min.x,
                max.x,
                min.y,
                max.y,
                if wholly { "wholly" } else { "partly" }
            ),
            LayoutError::Overlap {
                first,
                first_kind,
                second,
                second_kind,
                depth,
            } => write!(
                f,
                "obstacles {first} ({first_kind}) and {second} ({second_kind}) overlap by {depth} cm \
                 (touching is accepted, overlapping is not)"
            ),
            LayoutError::NoFreeStart {
                grid_step,
                candidates,
            } => write!(
                f,
                "no free start pose: none of {candidates} positions on a {grid_step} cm grid leaves \
                 the robot's {BODY_RADIUS} cm disc touching nothing"
            ),
            LayoutError::NoFreePose { tries } => write!(
                f,
                "no free pose found in {tries} random tries: the robot's {BODY_RADIUS} cm disc \
                 touched an obstacle or a wall every time"
            ),
        }
    }
}

impl std::error::Error for LayoutError {}

/// A validated arena: the square `[0, side]²`, bounded by four walls
/// ([`Segment::square_boundary`]), and its obstacles.
#[derive(Clone, Debug, PartialEq)]
pub struct Layout {
    side: f32,
    boundary: [Segment; 4],
    obstacles: Vec<Obstacle>,
}

impl Layout {
    /// Checks and builds a layout: the side finite and positive; every obstacle's
    /// numbers finite, its sizes positive, all of it inside the arena; no two
    /// obstacles overlapping; and at least one position where the robot touches
    /// nothing (a grid search of [`START_GRID`]² positions, the arena's centre
    /// first). The first problem found is returned; obstacles are checked in order,
    /// each on its own before any pair.
    pub fn new(side: f32, obstacles: Vec<Obstacle>) -> Result<Layout, LayoutError> {
        if !(side.is_finite() && side > 0.0) {
            return Err(LayoutError::InvalidSide { side });
        }
        for (index, obstacle) in obstacles.iter().enumerate() {
            check_numbers(index, obstacle)?;
            check_inside(index, obstacle, side)?;
        }
        for (i, a) in obstacles.iter().enumerate() {
            for (j, b) in obstacles.iter().enumerate().skip(i + 1) {
                if let Some(depth) = overlap(a, b) {
                    return Err(LayoutError::Overlap {
                        first: i,
                        first_kind: a.kind(),
                        second: j,
                        second_kind: b.kind(),
                        depth,
                    });
                }
            }
        }
        let layout = Layout {
            side,
            boundary: Segment::square_boundary(side),
            obstacles,
        };
        layout.find_free_position()?;
        Ok(layout)
    }

    /// An arena with no obstacles but its walls.
    pub fn empty(side: f32) -> Result<Layout, LayoutError> {
        Layout::new(side, Vec::new())
    }

    /// The arena's side, cm.
    pub fn side(&self) -> f32 {
        self.side
    }

    /// The obstacles, in the order given.
    pub fn obstacles(&self) -> &[Obstacle] {
        &self.obstacles
    }

    /// The four boundary walls.
    pub fn boundary(&self) -> &[Segment; 4] {
        &self.boundary
    }

    /// Whether `p` is inside the arena or on its boundary. A sensor outside reads
    /// nothing (`IRSensor.cpp:190–196`); Enki's test for outside is strict
    /// (`absPos.x < 0 || absPos.x > w || …`, line 191), so a sensor on the boundary is
    /// inside, here too.
    pub fn contains(&self, p: Point) -> bool {
        (0.0..=self.side).contains(&p.x) && (0.0..=self.side).contains(&p.y)
    }

    /// Distance along `ray` to the nearest thing a sensor at `sensor_height` sees:
    /// the boundary walls, the walls, and the boxes and cylinders at least that high.
    /// `None` if the ray meets nothing. The ray's length is not limited here.
    pub fn ray_distance(&self, ray: &Ray, sensor_height: f32) -> Option<f32> {
        let walls = self.boundary.iter().filter_map(|s| s.ray_distance(ray));
        let obstacles = self
            .obstacles
            .iter()
            .filter(|o| o.seen_from(sensor_height))
            .filter_map(|o| o.ray_distance(ray));
        walls.chain(obstacles).reduce(f32::min)
    }

    /// The distance from `p` to the nearest obstacle or boundary wall, cm — negative
    /// past the boundary (by how far) — so a disc of radius `r` at `p` collides when
    /// `clearance(p) < r` and touches nothing when `clearance(p) > r`. Inside a box or
    /// a cylinder it is 0.
    pub fn clearance(&self, p: Point) -> f32 {
        let walls = p.x.min(p.y).min(self.side - p.x).min(self.side - p.y);
        self.obstacles
            .iter()
            .map(|o| o.distance_to(p))
            .fold(walls, f32::min)
    }

    /// Whether the robot's disc (of [`BODY_RADIUS`]) at `position` reaches into an
    /// obstacle or past the boundary. Touching is not colliding.
    pub fn collides(&self, position: Point) -> bool {
        self.clearance(position) < BODY_RADIUS
    }

    /// Whether the robot's disc at `position` touches nothing.
    pub fn is_free(&self, position: Point) -> bool {
        self.clearance(position) > BODY_RADIUS
    }

    /// How far along the straight move from `from` to `to`, as a fraction in
    /// `[0, 1]`, the robot's disc first touches an obstacle or the boundary; `None`
    /// if the whole move is clear. `Some(0.0)` if it already collides at `from`.
    ///
    /// Exact: the move is a ray against each obstacle grown by the body's radius
    /// ([`Obstacle::swept_contact`]) and against the square `[r, side − r]²` the
    /// centre must stay in. A body touching an obstacle (within [`TOUCH`]) and moving
    /// away from it or along it is free to go; one moving into it gets `Some(0.0)`.
    ///
    /// This is what the arena needs to stop the body at an obstacle: `ssrl-arena`'s
    /// obstacle world moves the body to `from + t·(to − from)` and ends the trial
    /// there (the camera world's `Body::integrate` instead clamps the centre into
    /// `[r, side − r]` on each axis, sliding along a wall).
    pub fn first_contact(&self, from: Point, to: Point) -> Option<f32> {
        let r = BODY_RADIUS;
        if self.clearance(from) < r - TOUCH {
            return Some(0.0);
        }
        let length = (to - from).norm();
        if length == 0.0 {
            return None;
        }
        let direction = (to - from) / length;
        // The arena's walls: the centre stays in [r, side − r]² (a square, so each
        // axis on its own is exact).
        let walls = [(from.x, direction.x), (from.y, direction.y)]
            .into_iter()
            .filter(|&(_, d)| d != 0.0)
            .map(|(o, d)| {
                let limit = if d > 0.0 { self.side - r } else { r };
                ((limit - o) / d).max(0.0)
            });
        let obstacles = self
            .obstacles
            .iter()
            .filter_map(|o| o.swept_contact(from, direction, r, TOUCH));
        walls
            .chain(obstacles)
            .reduce(f32::min)
            .filter(|&t| t <= length)
            .map(|t| t / length)
    }

    /// Where the body stops on the straight move from `from` to `to`, and whether it
    /// touched something: at the first contact ([`first_contact`](Self::first_contact)),
    /// or at `to` if the move is clear. The distance it was pushed back along the move
    /// is `(to − stop).norm()`.
    pub fn move_until_contact(&self, from: Point, to: Point) -> (Point, bool) {
        match self.first_contact(from, to) {
            Some(t) => (from + (to - from) * t, true),
            None => (to, false),
        }
    }

    /// A position where the robot touches nothing, found deterministically: the
    /// arena's centre if free, else the first free centre of a [`START_GRID`]² grid
    /// over `[r, side − r]²`, row by row from the south-west.
    pub fn find_free_position(&self) -> Result<Point, LayoutError> {
        let centre = Point::new(0.5 * self.side, 0.5 * self.side);
        if self.is_free(centre) {
            return Ok(centre);
        }
        let span = self.side - 2.0 * BODY_RADIUS;
        let grid_step = span / START_GRID as f32;
        let no_start = LayoutError::NoFreeStart {
            grid_step: grid_step.max(0.0),
            candidates: START_GRID * START_GRID + 1,
        };
        if span <= 0.0 {
            return Err(no_start);
        }
        for j in 0..START_GRID {
            let y = BODY_RADIUS + (j as f32 + 0.5) * grid_step;
            for i in 0..START_GRID {
                let p = Point::new(BODY_RADIUS + (i as f32 + 0.5) * grid_step, y);
                if self.is_free(p) {
                    return Ok(p);
                }
            }
        }
        Err(no_start)
    }

    /// A random pose where the robot touches nothing: position uniform over the free
    /// part of the arena (rejection sampling over `[r, side − r]²`), heading uniform
    /// in `(−π, π]`. Each try draws x then y (one [`uniform`] each); the heading is
    /// drawn once, after the successful try. After `max_tries` rejected positions it
    /// gives [`LayoutError::NoFreePose`].
    pub fn sample_free_pose<R: Rng + ?Sized>(
        &self,
        rng: &mut R,
        max_tries: u32,
    ) -> Result<Pose, LayoutError> {
        let span = (self.side - 2.0 * BODY_RADIUS).max(0.0);
        for _ in 0..max_tries {
            let x = BODY_RADIUS + span * uniform(rng);
            let y = BODY_RADIUS + span * uniform(rng);
            let position = Point::new(x, y);
            if self.is_free(position) {
                let heading = core::f32::consts::PI * (1.0 - 2.0 * uniform(rng));
                return Ok(Pose { position, heading });
            }
        }
        Err(LayoutError::NoFreePose { tries: max_tries })
    }
}

fn check_numbers(index: usize, obstacle: &Obstacle) -> Result<(), LayoutError> {
    let kind = obstacle.kind();
    let finite = |field, value: f32| {
        if value.is_finite() {
            Ok(())
        } else {
            Err(LayoutError::NonFinite {
                index,
                kind,
                field,
                value,
            })
        }
    };
    let positive = |field, value: f32| {
        finite(field, value)?;
        if value > 0.0 {
            Ok(())
        } else {
            Err(LayoutError::NonPositive {
                index,
                kind,
                field,
                value,
            })
        }
    };
    match obstacle {
        Obstacle::Wall(s) => {
            finite("first end's x", s.a.x)?;
            finite("first end's y", s.a.y)?;
            finite("second end's x", s.b.x)?;
            finite("second end's y", s.b.y)?;
            positive("length", s.length())
        }
        Obstacle::Box(b) => {
            finite("centre's x", b.centre.x)?;
            finite("centre's y", b.centre.y)?;
            finite("angle", b.angle)?;
            positive("half-extent along its x axis", b.half_extents.x)?;
            positive("half-extent along its y axis", b.half_extents.y)?;
            positive("height", b.height)
        }
        Obstacle::Cylinder(c) => {
            finite("centre's x", c.centre.x)?;
            finite("centre's y", c.centre.y)?;
            positive("radius", c.radius)?;
            positive("height", c.height)
        }
    }
}

fn check_inside(index: usize, obstacle: &Obstacle, side: f32) -> Result<(), LayoutError> {
    let (min, max) = obstacle.bounds();
    let out = min.x < -TOUCH || min.y < -TOUCH || max.x > side + TOUCH || max.y > side + TOUCH;
    if !out {
        return Ok(());
    }
    let wholly = max.x <= 0.0 || max.y <= 0.0 || min.x >= side || min.y >= side;
    Err(LayoutError::OutOfArena {
        index,
        kind: obstacle.kind(),
        min,
        max,
        side,
        wholly,
    })
}

/// A convex polygon's vertices: a box's corners, or a wall's two ends.
fn vertices(o: &Obstacle) -> Option<Vec<Point>> {
    match o {
        Obstacle::Wall(s) => Some(vec![s.a, s.b]),
        Obstacle::Box(b) => Some(b.corners().to_vec()),
        Obstacle::Cylinder(_) => None,
    }
}

/// The separating-axis candidates of a convex polygon: its edges' unit normals.
fn normals(o: &Obstacle) -> Vec<Vector> {
    match o {
        Obstacle::Wall(s) => {
            let d = (s.b - s.a).normalize();
            vec![Vector::new(-d.y, d.x)]
        }
        Obstacle::Box(b) => b.axes().to_vec(),
        Obstacle::Cylinder(_) => Vec::new(),
    }
}

fn project(points: &[Point], axis: Vector) -> (f32, f32) {
    points
        .iter()
        .map(|p| p.coords.dot(&axis))
        .fold((f32::INFINITY, f32::NEG_INFINITY), |(lo, hi), v| {
            (lo.min(v), hi.max(v))
        })
}

/// How deep two obstacles reach into each other, if more than [`TOUCH`].
fn overlap(a: &Obstacle, b: &Obstacle) -> Option<f32> {
    let depth = match (a, b) {
        (Obstacle::Cylinder(p), Obstacle::Cylinder(q)) => {
            p.radius + q.radius - (p.centre - q.centre).norm()
        }
        (Obstacle::Cylinder(c), other) | (other, Obstacle::Cylinder(c)) => {
            c.radius - other.distance_to(c.centre)
        }
        (Obstacle::Wall(s), Obstacle::Wall(t)) => walls_overlap(s, t),
        _ => {
            // Two convex polygons (boxes, or a box and a wall): the separating axis
            // theorem over both shapes' edge normals.
            let (pa, pb) = (vertices(a)?, vertices(b)?);
            normals(a)
                .into_iter()
                .chain(normals(b))
                .map(|axis| {
                    let (a0, a1) = project(&pa, axis);
                    let (b0, b1) = project(&pb, axis);
                    (a1 - b0).min(b1 - a0)
                })
                .fold(f32::INFINITY, f32::min)
        }
    };
    (depth > TOUCH).then_some(depth)
}

/// Two walls overlap when they cross (each one's interior strictly on both sides of
/// the other's line) or lie along one line sharing more than a point. The depth is
/// the shorter of the four ends' reaches past the other's line, or the shared length.
fn walls_overlap(s: &Segment, t: &Segment) -> f32 {
    let (ds, dt) = ((s.b - s.a).normalize(), (t.b - t.a).normalize());
    let side_of =
        |p: Point, seg: &Segment, d: Vector| d.x * (p.y - seg.a.y) - d.y * (p.x - seg.a.x);
    let (t_a, t_b) = (side_of(t.a, s, ds), side_of(t.b, s, ds));
    let (s_a, s_b) = (side_of(s.a, t, dt), side_of(s.b, t, dt));
    let parallel = (ds.x * dt.y - ds.y * dt.x).abs() < 1e-6;
    if parallel {
        if t_a.abs() > TOUCH || t_b.abs() > TOUCH {
            return 0.0;
        }
        // Collinear: the length they share along the line.
        let (s0, s1) = project(&[s.a, s.b], ds);
        let (t0, t1) = project(&[t.a, t.b], ds);
        return s1.min(t1) - s0.max(t0);
    }
    let reach = |u: f32, v: f32| {
        if u * v < 0.0 {
            u.abs().min(v.abs())
        } else {
            0.0
        }
    };
    reach(t_a, t_b).min(reach(s_a, s_b))
}
