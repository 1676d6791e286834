//! `sim-host`: the paper's experiment in the simulated e-puck arena.
//!
//! ```text
//! sim-host reproduce [--config experiments/paper.toml] [--out out/reproduce] [--jobs N] [--watch | --quiet] [--verbose] [overrides: --lifetimes N --trials N --seed S --conditions a,b --side CM --light-width CM --time-step S --set KEY=VALUE]
//! sim-host trajectory --lifetime L --trial T [--config FILE] [--seed S] [--trials N] [--condition learner] [--out out/trajectory.png]
//! sim-host calibrate [--lifetimes 30] [--trials 1000] [--seed 1] [--sides ..] [--widths ..] [--time-steps ..]
//! sim-host calibrate --bisect-side LO,HI [--target 0.23] [--resolution 0.5] [--check-trials 4000] [--widths W] [--time-steps S]
//! sim-host diagnose [--config FILE] [overrides as for reproduce] [--out out/diagnose]
//! sim-host sweep --config sweep.toml [--out DIR] [--shard I/N | slurm | all] [--jobs N] [--watch | --quiet]
//! sim-host sweep plan|merge|slurm --config sweep.toml [--out DIR]
//! sim-host fil [--config FILE] [overrides as for reproduce] [--out out/fil] [--elf ELF] [--fault-rate 0.01] [--watch | --quiet]
//! sim-host operator (--serial PATH [--baud 115200] | --tcp ADDRESS) [--config FILE] [overrides as for reproduce] [--out out/operator]
//! ```
//!
//! Exit status: 0 done; 1 the run failed (a file could not be written, …); 2 bad
//! arguments, refused before anything runs; 130 interrupted (SIGINT/SIGTERM): nothing
//! was written, the output folder keeps what it held.
//!
//! This crate is the command line only: each subcommand parses its options and calls
//! the libraries (`ssrl-arena`, `ssrl-lab`, `ssrl-remote`) in its own module of
//! [`commands`]; `--watch`'s live view of a run is [`watch`], below them. Nothing else may depend on it; what it does for a user of the
//! libraries belongs in them.

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use ssrl_lab::error::SimError;
use ssrl_lab::interrupt;

use commands::calibrate::{CalibrateArgs, run_calibrate};
use commands::diagnose::{DiagnoseArgs, run_diagnose};
use commands::fil::FilArgs;
use commands::operator::OperatorArgs;
use commands::reproduce::{ReproduceArgs, run_reproduce};
use commands::snapshot::{ExportArgs, InspectArgs, run_export, run_inspect};
use commands::sweep::{SweepArgs, run_sweep};
use commands::trajectory::{TrajectoryArgs, run_trajectory};

/// `println!` that ends the process quietly, status 0, when stdout is closed (a pipe
/// into `head`): everything it prints comes after the run's files were written.
macro_rules! say {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let mut out = std::io::stdout().lock();
        if let Err(e) = writeln!(out, $($arg)*) {
            if e.kind() == std::io::ErrorKind::BrokenPipe {
                std::process::exit(0);
            }
        }
    }};
}

mod commands;
mod watch;

#[derive(Parser, Debug)]
#[command(
    name = "sim-host",
    version,
    about = "SSRL in a simulated e-puck arena: the paper's experiment, its statistics and figures",
    after_help = "Exit status: 0 done, 1 the run failed, 2 bad arguments (nothing ran), 130 interrupted (nothing written)."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Run an experiment file (default: the paper's, experiments/paper.toml) and write experiment.toml, trials.csv, summary.json and the figures.
    Reproduce(ReproduceArgs),
    /// Render one trial of one lifetime (paper Fig. 2) as a PNG.
    Trajectory(TrajectoryArgs),
    /// Write a learner lifetime's snapshot after a number of trials (for `learner.start`, or to bake into the firmware).
    Export(ExportArgs),
    /// Check a snapshot file and describe it (exit 1 when it is refused).
    Inspect(InspectArgs),
    /// The calibration, on the random control only: bisect the arena side for a target mean (--bisect-side LO,HI), or sweep side, light width and time step on a grid.
    Calibrate(CalibrateArgs),
    /// The learner's dynamics: run an experiment's learner lifetimes watched, write dynamics.csv (one row per trial: r, r̄, r − r̄, σ statistics, the bias synapses, where the update's μ change went, the light, steps) and dynamics.json (absorbing state, lock-in, σ collapse per lifetime), and three figures of them (dynamics_sigma_collapse.png, dynamics_timeline.png, dynamics_credit.png).
    Diagnose(DiagnoseArgs),
    /// Firmware in the loop: the real firmware in QEMU learns in this arena over its UART (about 1,000 control steps a second: give --lifetimes and --trials); writes experiment.toml, trials.csv, summary.json, fil.json.
    Fil(FilArgs),
    /// Run lifetimes on a real robot (e-puck2, selector 2) over its serial link: you place it and confirm the light it reached; writes experiment.toml, trials.csv, summary.json after every trial.
    Operator(OperatorArgs),
    /// Run a sweep file's cells (all of them, or one shard's) and, when all ran here, merge them; or plan, merge, or write a Slurm array script.
    #[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
    Sweep(SweepArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let handler = ctrlc::set_handler(|| {
        if interrupt::requested() {
            // A second signal: stop at once (the staging folder may stay behind),
            // leaving the live view's terminal as it was found.
            watch::terminal::leave();
            eprintln!("\ninterrupted again: exiting now");
            std::process::exit(130);
        }
        eprintln!("\ninterrupt: stopping (press Ctrl-C again to exit at once)");
        interrupt::request();
    });
    if let Err(e) = handler {
        eprintln!("warning: cannot catch Ctrl-C ({e}); an interrupted run writes nothing anyway");
    }
    let result = match cli.command {
        Command::Reproduce(args) => run_reproduce(args),
        Command::Trajectory(args) => run_trajectory(args),
        Command::Export(args) => run_export(args),
        Command::Inspect(args) => run_inspect(args),
        Command::Calibrate(args) => run_calibrate(args),
        Command::Diagnose(args) => run_diagnose(args),
        Command::Sweep(args) => run_sweep(args),
        Command::Fil(args) => match args.experiment.load() {
            Ok(experiment) => return commands::fil::command(&experiment, args.link),
            Err(e) => Err(e),
        },
        Command::Operator(args) => match args.experiment.load() {
            Ok(experiment) => return commands::operator::command(&experiment, args.link),
            Err(e) => Err(e),
        },
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            if matches!(e, SimError::Interrupted) {
                eprintln!("the output folder keeps what it held before this run");
            }
            ExitCode::from(e.exit_code())
        }
    }
}
