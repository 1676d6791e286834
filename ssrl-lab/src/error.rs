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
    /// `--jobs` beyond what the machine can use.
    #[error("--jobs {asked} is more than this machine can use (at most {max}: 4 per core)")]
    TooManyJobs {
        /// The number asked for.
        asked: u32,
        /// The most accepted.
        max: u32,
    },
    /// A run too large to hold its results in memory.
    #[error(
        "lifetimes x trials x conditions = {records} trial records exceeds {max} (about 1 GB in memory); run fewer lifetimes or trials, or split the run into a sweep"
    )]
    TooLarge {
        /// The trial records the run would keep.
        records: u64,
        /// The most accepted.
        max: u64,
    },
    /// A lifetime index beyond what a run can have.
    #[error("lifetime {lifetime} does not exist: lifetimes are 0..={max}")]
    LifetimeOutOfRange {
        /// The index asked for.
        lifetime: u32,
        /// The largest there can be.
        max: u32,
    },
    /// `trajectory --out` that is not a PNG file.
    #[error("{0} is not a PNG file path: give --out a file name ending in .png")]
    NotAPng(PathBuf),
    /// A trial index outside the lifetime.
    #[error("trial {trial} does not exist: a lifetime of {trials} trials has trials 0..={last}", last = trials - 1)]
    TrialOutOfRange {
        /// The index asked for.
        trial: u32,
        /// The lifetime's length.
        trials: u32,
    },
    /// An experiment or sweep file (or an override of one of its keys) refused: the
    /// message names the key and where its value came from.
    #[error("{0}")]
    Experiment(String),
    /// A file that could not be read.
    #[error("cannot read {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// An input file larger than its kind's limit, or one that never ends (the
    /// bounded reader of the `input` module, which is above this one, refuses it).
    #[error(
        "{path} is larger than {limit} bytes, the most this kind of file may have (or it never ends, like /dev/zero): refused without reading the rest"
    )]
    InputTooLarge {
        /// The file.
        path: PathBuf,
        /// Its kind's limit, bytes.
        limit: u64,
    },
    /// A reward window the host's learner cannot hold.
    #[error(
        "a reward window of {window} trials is outside 1..={max} (the host learner's capacity)"
    )]
    WindowLength {
        /// The length asked for.
        window: usize,
        /// The most accepted.
        max: usize,
    },
    /// A bad arena, body or light values (the arena's own checks).
    #[error(transparent)]
    Arena(#[from] ssrl_arena::ArenaError),
    /// A condition name no registry entry has.
    #[error("unknown condition `{name}` (known: {known})")]
    UnknownCondition {
        /// The name asked for.
        name: String,
        /// The names there are.
        known: String,
    },
    /// A condition asked to run a task its conditions-table entry has no controller
    /// for (e.g. the Braitenberg avoider in the lights task).
    #[error(
        "the condition `{condition}` has no controller for the {task} task (its entry in the conditions table, ssrl-lab's conditions::ALL, does not build one): leave it out of this experiment's conditions"
    )]
    WrongTask {
        /// The condition.
        condition: &'static str,
        /// The experiment's task: "lights" or "obstacle" (the task kind's name).
        task: &'static str,
    },
    /// Trajectories asked of the obstacle task, which records none.
    #[error(
        "the obstacle task records no trajectories: Fig. 2, `trajectory`, `diagnose`, `--watch` and learner snapshots are the lights task's"
    )]
    NoTrajectories,
    /// A bad calibration grid.
    #[error("invalid calibration grid: {0}")]
    InvalidGrid(String),
    /// A calibration that ran but cannot conclude (its range does not bracket the
    /// target): the message says which end to move.
    #[error("calibration failed: {0}")]
    Calibration(String),
    /// The controller refused a parameter or a reward.
    #[error("the controller refused: {0}")]
    Controller(ssrl_nostd::Error),
    /// The control loop stopped on something other than the controller (the task
    /// refused an observation, a part of the robot failed).
    #[error("the control loop failed: {0}")]
    Loop(String),
    /// The worker threads could not start.
    #[error("could not start the worker threads: {0}")]
    ThreadPool(String),
    /// `--out` names a file, not a folder.
    #[error("{0} is a file, not a folder: give --out a folder (it is created if missing)")]
    NotAFolder(PathBuf),
    /// The output folder cannot be made or written.
    #[error("cannot use {path} as the output folder: {source}")]
    OutputFolder {
        /// The folder.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// The run was stopped by SIGINT or SIGTERM; nothing it would have written was.
    #[error("interrupted: no results were written")]
    Interrupted,
    /// A snapshot could not be written (a save into a buffer too small).
    #[error("the snapshot is refused: {0}")]
    Snapshot(ssrl_nostd::snapshot::SnapshotError),
    /// A file given as a snapshot is not one (or is damaged).
    #[error("{path}: not a usable SSRL snapshot: {source}")]
    SnapshotFile {
        /// The file.
        path: PathBuf,
        /// Why it was refused.
        source: ssrl_nostd::snapshot::SnapshotError,
    },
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

impl SimError {
    /// The process exit status this error stands for: 2 for input refused before
    /// anything ran, 130 for an interrupt, 1 for a run that failed.
    pub fn exit_code(&self) -> u8 {
        match self {
            SimError::Interrupted => 130,
            SimError::Write { .. }
            | SimError::Snapshot(_)
            | SimError::Csv { .. }
            | SimError::Plot { .. }
            | SimError::ThreadPool(_)
            | SimError::Calibration(_) => 1,
            _ => 2,
        }
    }
}
