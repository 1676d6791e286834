//! # sim-host
//!
//! An e-puck arena simulator that drives the `ssrl-nostd` controller through its HAL
//! traits, and the paper's experiment (Shah & Hougen, §III–IV) reproduced with its
//! statistics and figures.
//!
//! Enki-style, each piece is small and knows nothing of the others' insides:
//!
//! | module | what |
//! |---|---|
//! | [`geometry`] | the square arena, its light segments on one wall, poses |
//! | [`body`] | the e-puck: differential drive, motor noise, speed clamp, walls |
//! | [`camera`] | the 60-pixel, 60° linear camera on the front rim |
//! | [`lifetime`] | a lifetime's light layout, the values and their swap |
//! | [`world`] | [`SimWorld`]: all of the above behind `hal::{Camera, Wheels, Arena}` |
//! | [`conditions`] | the conditions by name: any `Controller` behind one trait |
//! | [`experiment`] | seeds, lifetimes, the parallel runner |
//! | [`dynamics`] | `sim-host diagnose`: the learner's updates trial by trial, absorbing state and lock-in |
//! | [`dynamics_figures`] | the three figures `diagnose` draws for `docs/dynamics.md` |
//! | [`experiment_file`] | experiments as TOML files, overrides, errors with key and line |
//! | [`ideal`] | the ideal non-learner and the good / moderate / poor classes |
//! | [`stats`] | mean, sd, Welch's t-test |
//! | [`summary`] | `trials.csv` and `summary.json` |
//! | [`figures`], [`plot`] | the paper's Fig. 2, 3 and 4 as PNG; their text and axes |
//! | [`calibration`] | the sweep that chose the geometry the paper does not give |
//! | [`reproduce`] | the whole run: experiment, files, figures |
//! | [`snapshots`] | learners as files: export at any trial, inspect, start from one |
//! | [`sweep`] | grids and lists of experiments × seeds, sharded for Slurm, merged into an aggregate |
//! | [`compare`] | `sweep compare`: every condition against the random control, seed by seed, and issue 9's goal |
//! | [`variants`] | SSRL variants beyond the paper: other expectations, zero-mean σ eligibility, bounded μ |
//! | [`output`], [`interrupt`] | files written whole or not at all; a clean stop on Ctrl-C |
//! | [`fil`] | firmware in the loop: the real firmware in QEMU as the brain, this arena as its body |

pub mod baselines;
pub mod body;
pub mod calibration;
pub mod camera;
pub mod compare;
pub mod conditions;
pub mod dynamics;
pub mod dynamics_figures;
pub mod error;
pub mod experiment;
pub mod experiment_file;
pub mod figures;
pub mod fil;
pub mod geometry;
pub mod ideal;
pub mod interrupt;
pub mod lifetime;
pub mod operator;
pub mod output;
pub mod plot;
pub mod reproduce;
pub mod snapshots;
pub mod stats;
pub mod summary;
pub mod sweep;
pub mod variants;
pub mod world;

pub use conditions::Condition;
pub use error::SimError;
pub use experiment::{ExperimentSpec, LifetimeRun, TrialRecord};
pub use world::{SimWorld, WorldConfig};
