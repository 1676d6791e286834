//! `sim-host diagnose`: the learner's dynamics, trial by trial, and their figures.

use std::path::PathBuf;

use clap::Args;
use ssrl_lab::error::SimError;
use ssrl_lab::output::{Staging, prepare_output_dir};

use super::experiment_args::ExperimentArgs;
use super::workers::check_size;

const DYNAMICS_CSV: &str = "dynamics.csv";
const DYNAMICS_JSON: &str = "dynamics.json";

#[derive(Args, Debug)]
pub(crate) struct DiagnoseArgs {
    #[command(flatten)]
    experiment: ExperimentArgs,
    /// Output folder (created if missing).
    #[arg(long, default_value = "out/diagnose")]
    out: PathBuf,
}

pub(crate) fn run_diagnose(args: DiagnoseArgs) -> Result<(), SimError> {
    use ssrl_lab::dynamics;
    let experiment = args.experiment.load()?;
    let spec = &experiment.spec;
    check_size(spec.lifetimes, spec.trials, 1)?;
    prepare_output_dir(&args.out)?;
    say!(
        "diagnose: {} learner lifetimes x {} trials, master seed {}, arena {} cm, time step {} s (one thread)",
        spec.lifetimes,
        spec.trials,
        spec.master_seed,
        spec.world.arena.side,
        spec.world.body.time_step
    );
    let mut lifetimes = Vec::new();
    for lifetime in 0..spec.lifetimes {
        let l = dynamics::diagnose_lifetime(spec, lifetime)?;
        let s = &l.summary;
        let lock = |h: usize| {
            s.lock_in[h].as_ref().map_or("-".to_string(), |k| {
                format!("{} {} from {}", k.colour, k.value, k.from)
            })
        };
        say!(
            "lifetime {:>2}: mean {:.3}, sigma collapse {}, absorbed from {}, locked in: 1st half {}, 2nd half {}, r-bar at swap {}",
            lifetime,
            s.mean_reward,
            s.sigma_collapse.map_or("-".into(), |t| t.to_string()),
            s.absorbed_from.map_or("-".into(), |t| t.to_string()),
            lock(0),
            lock(1),
            s.expected_at_swap.map_or("-".into(), |r| format!("{r:.3}"))
        );
        lifetimes.push(l);
    }
    let summary = dynamics::summary(spec.master_seed, &lifetimes);
    say!(
        "absorbed {} of {}; sigma collapsed in {} (median trial {}); locked in 1st / 2nd half {} / {} (on the 0.9 light {} / {}); r-bar at swap of the high-locked {}; share of |dmu| on bias {:.3}; mean last-2-steps share of the trace {:.3}",
        summary.absorbed,
        summary.lifetimes,
        summary.sigma_collapsed,
        summary
            .median_sigma_collapse
            .map_or("-".into(), |m| m.to_string()),
        summary.locked_in[0],
        summary.locked_in[1],
        summary.locked_on_high[0],
        summary.locked_on_high[1],
        summary
            .expected_at_swap_high_locked
            .map_or("-".into(), |r| format!("{r:.3}")),
        summary.dmu_bias_share,
        summary.mean_last2_share
    );
    let json =
        serde_json::to_string_pretty(&summary).map_err(|e| SimError::Experiment(e.to_string()))?;
    // All the files or none, and no other run's beside them (see ssrl_lab::output).
    let staging = Staging::new(&args.out)?;
    let table = dynamics::csv(&lifetimes).map_err(|source| SimError::Csv {
        path: args.out.join(DYNAMICS_CSV),
        source,
    })?;
    staging.write(DYNAMICS_CSV, table.as_bytes())?;
    staging.write(DYNAMICS_JSON, json.as_bytes())?;
    ssrl_lab::dynamics_figures::write_all(staging.dir(), &lifetimes, &summary)?;
    ssrl_lab::interrupt::check()?;
    let mut files = vec![DYNAMICS_CSV, DYNAMICS_JSON];
    files.extend(ssrl_lab::dynamics_figures::FILES);
    staging.commit(&files)?;
    say!(
        "written to {}: dynamics.csv, dynamics.json, {}",
        args.out.display(),
        ssrl_lab::dynamics_figures::FILES.join(", ")
    );
    Ok(())
}
