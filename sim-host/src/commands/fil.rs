//! `sim-host fil`: firmware in the loop, the real firmware in QEMU as the brain.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Duration;

use clap::Args;
use ssrl_lab::error::SimError;
use ssrl_lab::experiment_file::Experiment;
use ssrl_remote::fil::{
    FIRMWARE_TARGET_DIR, Faults, FilError, FilOptions, OUTPUT_FILES, build_firmware_for, run,
    run_observed,
};

use super::experiment_args::ExperimentArgs;
use super::workers::displayed;
use crate::watch;

#[derive(Args, Debug)]
pub(crate) struct FilArgs {
    /// The experiment (its file and overrides, as for `reproduce`).
    #[command(flatten)]
    pub(crate) experiment: ExperimentArgs,
    /// The firmware, QEMU and the link.
    #[command(flatten)]
    pub(crate) link: LinkArgs,
}

/// `sim-host fil`'s own options (the experiment's come from its file and overrides,
/// as `reproduce`'s do).
#[derive(clap::Args, Debug)]
pub(crate) struct LinkArgs {
    /// Output folder (created if missing); files land there only when the whole run succeeded.
    #[arg(long, default_value = "out/fil")]
    out: PathBuf,
    /// The firmware ELF (default: build firmware-example's `fil` binary, or `fil-obstacle` for the obstacle task).
    #[arg(long)]
    elf: Option<PathBuf>,
    /// The QEMU program.
    #[arg(long, default_value = "qemu-system-arm")]
    qemu: String,
    /// Inject faults into the link at this byte error rate (both ways; 0.01 = 1 %).
    #[arg(long, default_value_t = 0.0, value_parser = ssrl_remote::fil::parse_fault_rate, allow_negative_numbers = true)]
    fault_rate: f64,
    /// The fault injector's seed.
    #[arg(long, default_value_t = 1)]
    fault_seed: u64,
    /// How long one try of a request waits for its reply, ms.
    #[arg(long, value_parser = clap::value_parser!(u64).range(1..=60_000))]
    reply_timeout_ms: Option<u64>,
    /// Tries per request before it is given up (the trial is then abandoned and retried).
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..=1000))]
    tries: Option<u32>,
    /// No progress lines.
    #[arg(long)]
    quiet: bool,
    /// Show the run live in the terminal, as `reproduce --watch` does (the firmware is built first, before the view). q or Ctrl-C stops the run and QEMU (status 130, nothing written). With stdout not a terminal: the progress lines.
    #[arg(long, conflicts_with = "quiet")]
    watch: bool,
}

/// `sim-host fil`: runs `experiment`, prints what it measured, returns the exit
/// status.
pub(crate) fn command(experiment: &Experiment, args: LinkArgs) -> ExitCode {
    match command_result(experiment, args) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            if matches!(e, FilError::Sim(SimError::Interrupted)) {
                eprintln!("QEMU was stopped; the output folder keeps what it held before this run");
            }
            ExitCode::from(e.exit_code())
        }
    }
}

fn command_result(experiment: &Experiment, args: LinkArgs) -> Result<(), FilError> {
    let spec = &experiment.spec;
    let faults = (args.fault_rate > 0.0).then_some(Faults {
        rate: args.fault_rate,
        seed: args.fault_seed,
    });
    let mut options = FilOptions {
        elf: args.elf,
        qemu: args.qemu,
        faults,
        progress: !args.quiet,
        ..FilOptions::default()
    };
    if faults.is_some() {
        // A noisy line loses exchanges: give a lost one up sooner (the firmware
        // answers within a millisecond) and abandon the trial after fewer tries.
        options.host.reply_timeout = Duration::from_millis(20);
        options.host.tries = 8;
    }
    if let Some(ms) = args.reply_timeout_ms {
        options.host.reply_timeout = Duration::from_millis(ms);
    }
    if let Some(tries) = args.tries {
        options.host.tries = tries;
    }
    let watching = watch::can_show(args.watch);
    if watching && options.elf.is_none() {
        // Cargo's lines would land on the view: the build goes first.
        options.elf = Some(build_firmware_for(spec, Path::new(FIRMWARE_TARGET_DIR))?);
    }
    let report = if watching {
        // The view replaces the progress lines (they would land on it).
        options.progress = false;
        let title = format!("fil into {}", args.out.display());
        displayed(true, false, title, experiment, |observer, _| {
            run_observed(experiment, &options, &args.out, observer)
        })?
    } else {
        // FIL's own progress lines, as before: no bar fed by an observer.
        run(experiment, &options, &args.out)?
    };
    for warning in &report.warnings {
        eprintln!("warning: {warning}");
    }
    let steps = report.control_steps();
    println!(
        "{} lifetime(s) x {} trials of {} through the firmware in QEMU, seed {}",
        spec.lifetimes,
        spec.trials,
        experiment
            .conditions
            .iter()
            .map(|c| c.name())
            .collect::<Vec<_>>()
            .join(", "),
        spec.master_seed
    );
    for l in &report.lifetimes {
        let mean = report
            .runs
            .iter()
            .find(|r| r.condition == l.condition && r.lifetime == l.lifetime)
            .map_or(f64::NAN, |r| r.mean_reward());
        println!(
            "  {} lifetime {}: mean reward {mean:.4}; firmware: {} trials updated, {} abandoned ({} attempts retried), μ/σ {}, digest {:#018x}",
            l.condition,
            l.lifetime,
            l.status.trials,
            l.status.abandoned,
            l.failed_attempts,
            if l.status.healthy {
                "healthy"
            } else {
                "NOT healthy"
            },
            l.status.digest
        );
    }
    println!(
        "  {:.1} s: {} round trips ({:.0}/s), {steps} control steps ({:.0}/s)",
        report.seconds,
        report.host.replies,
        report.host.replies as f64 / report.seconds.max(1e-9),
        steps as f64 / report.seconds.max(1e-9)
    );
    if let Some((mean, worst)) = report.link_instructions_per_step() {
        println!("  link on the firmware: {mean:.0} instructions per control step (worst {worst})");
    }
    if let Some(f) = options.faults {
        let (to, from) = report.faults;
        println!(
            "  faults at {} (seed {}): to the firmware {} of {} frame copies damaged, {} refused by it; to the host {} of {} damaged, {} refused; {} resends ({} at once), {} timeouts, {} requests given up",
            f.rate,
            f.seed,
            to.damaged + to.run_into,
            to.delivered,
            report.final_status.link.frames_refused,
            from.damaged + from.run_into,
            from.delivered,
            report.host.frame_errors.total(),
            report.host.resends,
            report.host.early_resends,
            report.host.timeouts,
            report.host.give_ups
        );
    }
    println!(
        "written {}",
        OUTPUT_FILES
            .map(|f| args.out.join(f).display().to_string())
            .join(", ")
    );
    Ok(())
}
