//! The errors of the simulator and the experiment runner.

use std::path::PathBuf;

/// Why a simulation, an experiment or a command could not run.
#[derive(Debug, thiserror::Error)]
pub enum SimError {
    /// `--trials 0`.
    #[error("the number of trials per lifetime must be at least 1")]
    ZeroTrials,
    /// `--lifetimes 0`.
    #[error("the number of lifetimes per condition must be at least 1")]
    ZeroLifetimes,
    /// `--jobs 0`.
    #[error("the number of worker threads (--jobs) must be at least 1")]
    ZeroJobs,
    /// A trial index outside the lifetime.
    #[error("trial {trial} does not exist: a lifetime of {trials} trials has trials 0..={last}", last = trials - 1)]
    TrialOutOfRange {
        /// The index asked for.
        trial: u32,
        /// The lifetime's length.
        trials: u32,
    },
    /// A bad arena.
    #[error("invalid arena geometry: {0}")]
    InvalidGeometry(&'static str),
    /// A bad body.
    #[error("invalid robot body: {0}")]
    InvalidBody(&'static str),
    /// A bad calibration grid.
    #[error("invalid calibration grid: {0}")]
    InvalidGrid(String),
    /// The controller refused a parameter or a reward.
    #[error("the controller refused: {0:?}")]
    Controller(ssrl_nostd::Error),
    /// The worker threads could not start.
    #[error("could not start the worker threads: {0}")]
    ThreadPool(String),
    /// A file or folder could not be written.
    #[error("cannot write {path}: {source}")]
    Write {
        /// What was being written.
        path: PathBuf,
        /// Why it failed.
        source: std::io::Error,
    },
    /// A CSV record could not be written.
    #[error("cannot write {path}: {source}")]
    Csv {
        /// The CSV file.
        path: PathBuf,
        /// Why it failed.
        source: csv::Error,
    },
    /// A figure could not be drawn.
    #[error("cannot draw {path}: {message}")]
    Plot {
        /// The PNG file.
        path: PathBuf,
        /// What plotters said.
        message: String,
    },
}
