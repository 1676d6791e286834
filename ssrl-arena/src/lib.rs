//! # ssrl-arena
//!
//! The std e-puck arena simulator: a square arena with lights on one wall, the robot's
//! differential-drive body and its 60-pixel linear camera, behind `ssrl_nostd`'s HAL
//! traits (`hal::{Sensor, Actuator, Arena, ControlClock}`). It is what a controller of
//! your own needs to run in the paper's arena, and nothing else.
//!
//! **May depend on:** `ssrl-nostd`, `ssrl-proximity` (the IR sensors and obstacles),
//! `rand_core`, `nalgebra`, `libm`, `serde` (derives only). **May not depend on** the other host crates (`ssrl-lab`, `ssrl-remote`,
//! `sim-host`) nor on what they use for their jobs: no `clap`, `plotters`, `rayon`,
//! `toml`, `serde_json`, `csv`, `statrs`, serial or process I/O. The experiments,
//! statistics and figures built on this arena are `ssrl-lab`'s.
//!
//! Enki-style, each piece is small and knows nothing of the others' insides; the
//! modules, lowest first (a module imports, and doc-links, only modules above it in
//! this table; checked by `tests/tests/layering.rs`):
//!
//! | module | what |
//! |---|---|
//! | [`error`] | [`ArenaError`]: an arena, body or light values refused |
//! | [`geometry`] | the square arena, its light segments on one wall, poses |
//! | [`body`] | the e-puck: differential drive, motor noise, speed clamp, walls |
//! | [`camera`] | the 60-pixel, 60° linear camera on the front rim |
//! | [`lifetime`] | a lifetime's light layout, the values and their swap |
//! | [`world`] | [`SimWorld`]: all of the above behind `hal::{Camera, Wheels, Arena}` |
//! | [`obstacle_world`] | [`ObstacleWorld`]: the body among obstacles, its IR proximity sensors, for the obstacle-avoidance task |

pub mod body;
pub mod camera;
pub mod error;
pub mod geometry;
pub mod lifetime;
pub mod obstacle_world;
pub mod world;

pub use error::ArenaError;
pub use obstacle_world::{ObstacleWorld, ObstacleWorldConfig};
pub use world::{SimWorld, WorldConfig};
