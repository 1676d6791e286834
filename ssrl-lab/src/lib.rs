//! # ssrl-lab
//!
//! The paper's experiment (Shah & Hougen, §III–IV) on the `ssrl-arena` simulator:
//! the conditions it compares, experiments and their TOML files, sweeps sharded for
//! Slurm, the statistics, `trials.csv` and `summary.json`, and the figures.
//!
//! Two tasks run through the same runner, statistics, tables and figures
//! ([`spec::TaskKind`]): the paper's lights, and obstacle avoidance by the IR
//! proximity sensors (an experiment file with an `[obstacles]` section,
//! `experiments/obstacle.toml`). A condition says which tasks it has a controller for
//! (the conditions table); what only the lights have — the ideal non-learner and its
//! classes, Fig. 2's trajectories and Fig. 4 — the obstacle task's outputs leave out.
//!
//! **May depend on:** `ssrl-nostd`, `ssrl-arena`, `ssrl-proximity` (the obstacle
//! layouts of the experiment files), and the libraries of its jobs
//! (`rayon`, `serde`, `serde_json`, `toml`, `csv`, `statrs`, `plotters`, `ab_glyph`,
//! `cpu-time` and `gethostname` for a sweep cell's timing).
//! **May not depend on** `ssrl-remote` (robots, real or emulated), `sim-host` (the
//! command line) nor on `clap`, terminal progress bars, signal handlers or serial I/O:
//! those belong to the crates above it.
//!
//! The modules, lowest first: a module imports (and doc-links) only modules above it
//! in this table, never one below (checked by `tests/tests/layering.rs`).
//!
//! | module | what |
//! |---|---|
//! | [`error`] | [`SimError`]: why a run could not run, and its exit status |
//! | [`stats`] | mean, sd, Welch's t-test |
//! | [`ideal`] | the ideal non-learner and the good / moderate / poor classes |
//! | [`controller`] | what a condition's controller is built from; the host's learner, boxed; it read from a snapshot |
//! | [`input`] | every input file read through one reader with a size limit per kind |
//! | [`baselines`] | other learners on the paper's network: Gullapalli's SRV, Williams' REINFORCE |
//! | [`exploration`] | exploration that comes back: σ re-expansion on a change detector, an adaptive σ floor |
//! | [`variants`] | SSRL variants beyond the paper: other expectations, zero-mean σ eligibility, bounded μ, the σ rules |
//! | [`spec`] | what an experiment is: sizes, seeds, world, learner and per-condition parameters; the records a run gives |
//! | [`observe`] | watching a run: the observer of trials done, lifetimes finished, a trial's poses |
//! | [`output`], [`interrupt`] | files written whole or not at all; a clean stop on Ctrl-C |
//! | [`layout`] | what a drawn figure shows, in pixels (for its tests); where a legend goes so it covers no data |
//! | [`plot`] | the figures' text, axes and legends |
//! | [`condition`] | the one trait every condition is behind; where a condition's parameters come from |
//! | [`experiment`] | the runner: lifetimes of any condition, in parallel, from one master seed |
//! | [`conditions`] | the conditions table: each condition's name, seed stream, parameters, controller |
//! | [`calibration`] | the sweep that chose the geometry the paper does not give |
//! | [`dynamics`] | `sim-host diagnose`: the learner's updates trial by trial, absorbing state and lock-in |
//! | [`trajectory_figure`] | the paper's Fig. 2 as PNG |
//! | [`figures`] | the paper's Fig. 3 and 4 as PNG (and Fig. 2's, from [`trajectory_figure`]) |
//! | [`snapshots`] | learners as files: export at any trial, inspect, start from one |
//! | [`summary`] | `trials.csv` and `summary.json` |
//! | [`dynamics_figures`] | the three figures `diagnose` draws for `docs/dynamics.md` |
//! | [`experiment_file`] | experiments as TOML files, overrides, errors with key and line |
//! | [`reproduce`] | the whole run: experiment, files, figures |
//! | [`sweep`] | grids and lists of experiments × seeds, sharded for Slurm, merged into an aggregate, its heat maps |
//! | [`compare`] | `sweep compare`: every condition against the random control, seed by seed, and issue 9's goal |

pub mod baselines;
pub mod calibration;
pub mod compare;
pub mod condition;
pub mod conditions;
pub mod controller;
pub mod dynamics;
pub mod dynamics_figures;
pub mod error;
pub mod experiment;
pub mod experiment_file;
pub mod exploration;
pub mod figures;
pub mod ideal;
pub mod input;
pub mod interrupt;
pub mod layout;
pub mod observe;
pub mod output;
pub mod plot;
pub mod reproduce;
pub mod snapshots;
pub mod spec;
pub mod stats;
pub mod summary;
pub mod sweep;
pub mod trajectory_figure;
pub mod variants;

pub use conditions::Condition;
pub use error::SimError;
pub use experiment::{ExperimentSpec, LifetimeRun, TrialRecord};
