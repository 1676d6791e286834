//! `sim-host export` and `sim-host inspect`: learners as snapshot files.

use std::path::PathBuf;

use clap::Args;
use ssrl_lab::error::SimError;
use ssrl_lab::output::prepare_output_dir;

use super::experiment_args::ExperimentArgs;

#[derive(Args, Debug)]
pub(crate) struct ExportArgs {
    /// Lifetime (0-based) of the learner condition.
    #[arg(long, default_value_t = 0, allow_negative_numbers = true)]
    lifetime: u32,
    /// Trials done before the snapshot: the learner as it stands before this 0-based trial (0..=trials).
    #[arg(long, allow_negative_numbers = true)]
    trial: u32,
    /// The experiment the lifetime belongs to, and overrides of its keys.
    #[command(flatten)]
    experiment: ExperimentArgs,
    /// The snapshot file to write.
    #[arg(long, default_value = "out/policy.ssrl")]
    out: PathBuf,
}

#[derive(Args, Debug)]
pub(crate) struct InspectArgs {
    /// The snapshot file.
    file: PathBuf,
}

pub(crate) fn run_export(args: ExportArgs) -> Result<(), SimError> {
    let experiment = args.experiment.load()?;
    if args.out.is_dir() {
        return Err(SimError::NotAFolder(args.out.clone()));
    }
    if let Some(parent) = args.out.parent().filter(|p| !p.as_os_str().is_empty()) {
        prepare_output_dir(parent)?;
    }
    let bytes = ssrl_lab::snapshots::export(&experiment.spec, args.lifetime, args.trial)?;
    ssrl_lab::output::write_atomically(&args.out, &bytes)?;
    println!(
        "learner lifetime {} after {} trials (seed {}): {} bytes written to {}",
        args.lifetime,
        args.trial,
        experiment.spec.master_seed,
        bytes.len(),
        args.out.display()
    );
    Ok(())
}

pub(crate) fn run_inspect(args: InspectArgs) -> Result<(), SimError> {
    let bytes = ssrl_lab::input::read_limited(&args.file, ssrl_lab::input::SNAPSHOT_LIMIT)?;
    let s = ssrl_lab::snapshots::summarise(&bytes).map_err(|source| SimError::SnapshotFile {
        path: args.file.clone(),
        source,
    })?;
    let c = s.config;
    println!(
        "{}: an SSRL snapshot, {} bytes",
        args.file.display(),
        bytes.len()
    );
    println!(
        "network {} inputs x {} outputs, reward window {} trials",
        s.sizes.0, s.sizes.1, s.sizes.2
    );
    println!("trials completed {}", s.trials);
    println!("expected reward (window mean) {:.4}", s.expected_reward);
    println!(
        "mu in [{:.4}, {:.4}], sigma in [{:.4}, {:.4}]",
        s.mu_range.0, s.mu_range.1, s.sigma_range.0, s.sigma_range.1
    );
    println!(
        "config: eta_mu {} eta_sigma {} discount_mu {} discount_sigma {} sigma in [{}, {}] sigma_init {} mu_init [{}, {}]",
        c.eta_mu,
        c.eta_sigma,
        c.discount_mu,
        c.discount_sigma,
        c.sigma_min,
        c.sigma_max,
        c.sigma_init,
        c.mu_init_min,
        c.mu_init_max
    );
    Ok(())
}
