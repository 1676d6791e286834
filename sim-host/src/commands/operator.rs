//! `sim-host operator`: lifetimes on a real robot over its serial link.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use ssrl_lab::experiment_file::Experiment;
use ssrl_lab::reproduce::{EXPERIMENT_TOML, SUMMARY_JSON, TRIALS_CSV};
use ssrl_remote::operator::{PortOptions, run_on_port};

use super::experiment_args::ExperimentArgs;

#[derive(Args, Debug)]
pub(crate) struct OperatorArgs {
    /// The experiment (its file and overrides, as for `reproduce`).
    #[command(flatten)]
    pub(crate) experiment: ExperimentArgs,
    /// The robot's port and the output folder.
    #[command(flatten)]
    pub(crate) link: PortArgs,
}

/// `sim-host operator`'s own options (the experiment's come from its file and
/// overrides, as `reproduce`'s do).
#[derive(clap::Args, Debug)]
pub(crate) struct PortArgs {
    /// The robot's serial port (the e-puck2 programmer's second port, e.g.
    /// /dev/ttyACM1); opened raw, no echo, at the baud rate (`serialport`).
    #[arg(long, conflicts_with = "tcp", required_unless_present = "tcp")]
    serial: Option<PathBuf>,
    /// Baud rate of the serial port (the e-puck2's UART passthrough: 115200).
    #[arg(long, default_value_t = 115_200, value_parser = clap::value_parser!(u32).range(50..=12_000_000))]
    baud: u32,
    /// A TCP address instead of a serial port (a robot in software, a serial server).
    #[arg(long)]
    tcp: Option<String>,
    /// Output folder (created if missing); rewritten after every trial.
    #[arg(long, default_value = "out/operator")]
    out: PathBuf,
    /// How long one trial may take on the robot, s, before the link counts as failed.
    #[arg(long, default_value_t = 120)]
    trial_seconds: u64,
    /// Inject faults into the link at this byte error rate (both ways; 0.01 = 1 %),
    /// through the same relay FIL and the tests use: a rehearsal of a bad line.
    #[arg(long, default_value_t = 0.0, value_parser = ssrl_remote::fil::parse_fault_rate, allow_negative_numbers = true)]
    fault_rate: f64,
    /// The fault injector's seed.
    #[arg(long, default_value_t = 1)]
    fault_seed: u64,
}

/// `sim-host operator`: runs `experiment` on the robot, returns the exit status.
pub(crate) fn command(experiment: &Experiment, args: PortArgs) -> ExitCode {
    let options = PortOptions {
        serial: args.serial,
        baud: args.baud,
        tcp: args.tcp,
        out: args.out,
        trial_seconds: args.trial_seconds,
        faults: (args.fault_rate > 0.0).then_some(ssrl_remote::fil::Faults {
            rate: args.fault_rate,
            seed: args.fault_seed,
        }),
    };
    let args = &options;
    match run_on_port(experiment, args) {
        Ok(report) => {
            for warning in &report.warnings {
                eprintln!("warning: {warning}");
            }
            eprintln!(
                "done: {} lifetime(s), {} trials abandoned and run again; written {}",
                report.runs.len(),
                report.abandoned,
                [EXPERIMENT_TOML, TRIALS_CSV, SUMMARY_JSON]
                    .map(|f| args.out.join(f).display().to_string())
                    .join(", ")
            );
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("error: {e}");
            eprintln!(
                "{} holds every trial completed before it",
                args.out.display()
            );
            ExitCode::from(e.exit_code())
        }
    }
}
