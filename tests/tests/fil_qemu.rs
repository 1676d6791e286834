//! Firmware in the loop: the `fil` firmware (firmware-example's brain binary) in
//! QEMU learns in the simulated arena over its emulated UART (`ssrl_remote::fil`).
//!
//! - For the same experiment (the paper's file, 1 lifetime, few trials, its default
//!   20 % reward window), the firmware-in-the-loop run's `experiment.toml`,
//!   `trials.csv` and `summary.json` are byte-identical to `reproduce`'s, and the
//!   learner's μ and σ after the lifetime are bit-identical to the host-only
//!   learner's.
//! - On a line with 1 % byte errors (seeded), with two trials abandoned on purpose,
//!   the lifetime completes: exactly the frames the injector left intact are
//!   accepted each way (every other one is counted and refused), every trial is
//!   updated exactly once, an abandoned trial changes nothing the learner learned,
//!   and μ and σ stay finite and in bounds.
//!
//! - With replies lost on purpose (once; `tries` times, so the request is given up
//!   and the trial run again; the final `Stop`'s), `trials.csv` is still
//!   `reproduce`'s: a resend is answered from the firmware's cache, a trial run again
//!   starts from the world as it first began, and a lost `Stop` acknowledgement is a
//!   warning, the run complete. On the noisy line too, `trials.csv` is `reproduce`'s.
//!
//! Mandatory in CI like the firmware's own QEMU test: without the pinned toolchain's
//! target or `qemu-system-arm` these skip with a message, unless
//! `SSRL_REQUIRE_QEMU=1`, when they fail.

use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};
use std::time::Duration;

use ssrl_arena::SimWorld;
use ssrl_lab::conditions::{self, Build, Condition};
use ssrl_lab::experiment_file::{Experiment, ExperimentFile};
use ssrl_lab::output::Staging;
use ssrl_lab::reproduce::{Outputs, run_staged};
use ssrl_link::brain::digest;
use ssrl_link::fault::{Aimed, Way};
use ssrl_link::host::HostConfig;
use ssrl_nostd::rand_core::SeedableRng;
use ssrl_nostd::{DefaultRng, TrialRng, run_trial};
use ssrl_remote::fil::{self, Abandon, Faults, FilOptions, FilReport};
use ssrl_tests::qemu::ready;

/// The master seed of both runs.
const SEED: u64 = 1;

/// The firmware, built once for the tests of this binary; `None` when its
/// prerequisites are missing (the test then skips, or fails under CI).
fn firmware(test: &str) -> Option<PathBuf> {
    static ELF: OnceLock<PathBuf> = OnceLock::new();
    if !ready(test, true) {
        return None;
    }
    Some(
        ELF.get_or_init(|| {
            fil::build_firmware(Path::new(fil::FIRMWARE_TARGET_DIR))
                .unwrap_or_else(|e| panic!("{e}"))
        })
        .clone(),
    )
}

/// One QEMU at a time: two busy-polling emulators on a two-core machine slow both.
static QEMU: Mutex<()> = Mutex::new(());

fn run_fil(experiment: &Experiment, options: &FilOptions, out: &Path) -> FilReport {
    let _one = QEMU.lock().unwrap_or_else(|p| p.into_inner());
    fil::run(experiment, options, out).unwrap_or_else(|e| panic!("{e}"))
}

/// The paper's experiment file (built in) with one lifetime of `trials` trials of
/// `condition`, as `reproduce --lifetimes 1 --trials N --conditions NAME` resolves it.
fn experiment(condition: &str, trials: u32) -> Experiment {
    ExperimentFile {
        conditions: vec![condition.to_string()],
        lifetimes: 1,
        trials,
        seed: SEED,
        ..ExperimentFile::default()
    }
    .resolve()
    .unwrap_or_else(|e| panic!("{e:?}"))
}

fn print_figures(name: &str, r: &FilReport) {
    let steps = r.control_steps();
    let (mean, worst) = r
        .link_instructions_per_step()
        .expect("the firmware printed its costs");
    println!(
        "{name}: {:.1} s, {} round trips ({:.0}/s), {steps} control steps ({:.0}/s); link on the firmware: {mean:.0} instructions per control step (worst {worst})",
        r.seconds,
        r.host.replies,
        r.host.replies as f64 / r.seconds,
        steps as f64 / r.seconds,
    );
}

#[test]
fn the_firmware_in_the_loop_computes_the_host_only_bits() {
    let Some(elf) = firmware("the_firmware_in_the_loop_computes_the_host_only_bits") else {
        return;
    };
    for (condition, trials) in [
        (&conditions::LEARNER as &dyn Condition, 50),
        (&conditions::RANDOM as &dyn Condition, 10),
    ] {
        let experiment = experiment(condition.name(), trials);
        let spec = experiment.spec;
        assert_eq!(
            spec.window,
            (trials / 5) as usize,
            "the paper's 20 % window"
        );
        let dir = tempfile::tempdir().expect("a temporary folder");
        let options = FilOptions {
            elf: Some(elf.clone()),
            ..FilOptions::default()
        };
        let report = run_fil(&experiment, &options, &dir.path().join("fil"));
        print_figures(condition.name(), &report);

        // `reproduce`'s tables for the same experiment.
        let host = dir.path().join("host");
        reproduce_tables(&experiment, &host);
        assert_reproduces(&dir.path().join("fil"), &host, condition.name());
        let csv = std::fs::read_to_string(host.join("trials.csv")).unwrap();
        assert_eq!(csv.lines().count(), trials as usize + 1);

        // A clean link: nothing corrupted, nothing given up, nothing abandoned. (A
        // loaded machine may stall QEMU past a reply timeout: the request is then
        // resent and answered from the firmware's cache, so resends are not zero by
        // necessity; a give-up would take 40 tries of 250 ms.)
        let life = &report.lifetimes[0];
        assert_eq!(
            (
                life.status.trials,
                life.status.refused,
                life.status.abandoned
            ),
            (trials, 0, 0)
        );
        assert_eq!(life.failed_attempts, 0);
        assert!(life.status.healthy);
        assert_eq!(report.host.give_ups, 0);
        assert_eq!(report.final_status.link.frames_refused, 0);
        assert_eq!(report.final_status.link.garbled_sent, 0);
        assert_eq!(report.host.frame_errors.total(), 0);
        assert_eq!(
            u64::from(report.final_status.link.frames_ok),
            report.faults.0.clean
        );
        assert_ended_cleanly(&report);
        let steps: u64 = csv
            .lines()
            .skip(1)
            .map(|row| row.rsplit(',').next().unwrap().parse::<u64>().unwrap())
            .sum();
        assert_eq!(life.status.steps, steps, "one command per control step");

        // The learner's μ and σ at the end of the lifetime, bit for bit: the
        // host-only lifetime again, its learner kept.
        if condition.name() == conditions::LEARNER.name {
            let seeds = spec.seeds(0).condition(condition.seed_stream());
            let mut world = SimWorld::new(
                spec.world,
                spec.layout(0),
                DefaultRng::seed_from_u64(seeds.world),
            );
            let build = Build {
                config: spec.config,
                window: spec.window,
                start: spec.learner_start,
            };
            let mut start = DefaultRng::lifetime_start(seeds.controller);
            let mut learner = conditions::build_learner(&build, &mut start).unwrap();
            assert_eq!(
                learner.0.window().len() as u32,
                life.begun.window,
                "the firmware's reward window is the host-only learner's"
            );
            let mut task = spec.task;
            for t in 0..trials {
                let mut rng = DefaultRng::for_trial(seeds.controller, t);
                run_trial(&mut task, &spec.limits, &mut learner, &mut world, &mut rng).unwrap();
            }
            assert_eq!(
                life.status.digest,
                digest(learner.0.mu(), learner.0.sigma()),
                "μ/σ after {trials} trials: firmware {:#018x}",
                life.status.digest
            );
        }
    }
}

#[test]
fn the_firmware_in_the_loop_survives_a_noisy_line() {
    let Some(elf) = firmware("the_firmware_in_the_loop_survives_a_noisy_line") else {
        return;
    };
    const TRIALS: u32 = 15;
    let experiment = experiment("learner", TRIALS);
    let learner = &conditions::LEARNER;
    let abandon = |trial, step| Abandon {
        condition: learner.name,
        lifetime: 0,
        trial,
        step,
    };
    let options = FilOptions {
        elf: Some(elf),
        faults: Some(Faults {
            rate: 0.01,
            seed: 0x0F11,
        }),
        // A lost exchange is given up after 8 tries 20 ms apart; the trial is then
        // abandoned and run again.
        host: HostConfig {
            reply_timeout: Duration::from_millis(20),
            tries: 8,
        },
        abandon: vec![abandon(3, 10), abandon(9, 0)],
        ..FilOptions::default()
    };
    let dir = tempfile::tempdir().expect("a temporary folder");
    let report = run_fil(&experiment, &options, dir.path());
    print_figures("1 % byte errors", &report);
    let (to_firmware, to_host) = report.faults;
    println!(
        "to the firmware: {} frame copies, {} damaged, {} run into, {} refused; to the host: {} copies, {} damaged, {} run into, {} refused; {} resends ({} at once), {} timeouts, {} requests given up, {} attempts abandoned",
        to_firmware.delivered,
        to_firmware.damaged,
        to_firmware.run_into,
        report.final_status.link.frames_refused,
        to_host.delivered,
        to_host.damaged,
        to_host.run_into,
        report.host.frame_errors.total(),
        report.host.resends,
        report.host.early_resends,
        report.host.timeouts,
        report.host.give_ups,
        report.lifetimes[0].failed_attempts,
    );

    assert_exactly_the_intact_frames_accepted(&report, 100);
    assert_eq!(
        to_firmware.delivered,
        to_firmware.clean + to_firmware.damaged + to_firmware.run_into
    );

    // The lifetime completed, every trial updated exactly once, the abandoned
    // attempts (the two asked for and any the link gave up) learned nothing.
    let life = &report.lifetimes[0];
    assert_eq!(life.status.trials, TRIALS);
    assert_eq!(life.status.refused, 0);
    assert_eq!(life.forced.len(), 2);
    for forced in &life.forced {
        assert_eq!(
            forced.before.digest, forced.after.digest,
            "trial {}",
            forced.trial
        );
        assert_eq!(forced.before.trials, forced.after.trials);
        assert_eq!(forced.after.abandoned, forced.before.abandoned + 1);
    }
    assert!(
        life.status.abandoned >= 2 && life.status.abandoned <= 2 + life.failed_attempts,
        "abandoned {} (2 asked for, {} attempts given up)",
        life.status.abandoned,
        life.failed_attempts
    );
    assert!(life.status.healthy, "μ finite, σ within its bounds");
    let csv = std::fs::read_to_string(dir.path().join("trials.csv")).unwrap();
    assert_eq!(csv.lines().count(), TRIALS as usize + 1);
    // Every trial run again (abandoned on purpose, or given up by the link) started
    // from the world as it first began: the trials are the host-only run's.
    assert!(
        csv.as_bytes() == reproduce_csv(&experiment, &dir.path().join("host")),
        "trials.csv differs from reproduce's"
    );
    for row in csv.lines().skip(1) {
        let reward: f32 = row.split(',').nth(3).unwrap().parse().unwrap();
        assert!(
            reward.is_finite() && (-0.25..=0.9).contains(&reward),
            "{row}"
        );
    }
}

/// The firmware's last line says it stopped when told to (not a fault or a hang).
fn assert_ended_cleanly(report: &FilReport) {
    assert_eq!(
        report
            .firmware
            .get("end")
            .and_then(|e| e.get("result"))
            .and_then(|r| r.as_str()),
        Some("stopped"),
        "the firmware ended cleanly:\n{}",
        report.qemu_log
    );
}

/// `reproduce`'s tables for `experiment`, written into `dir`.
fn reproduce_tables(experiment: &Experiment, dir: &Path) {
    let staging = Staging::new(dir).unwrap();
    let (_, files) =
        run_staged(experiment, 1, Outputs::Tables, &staging, &|_| {}, &|_| {}).unwrap();
    staging.commit(&files).unwrap();
}

/// `reproduce`'s trials.csv for `experiment`, written into `dir`.
fn reproduce_csv(experiment: &Experiment, dir: &Path) -> Vec<u8> {
    reproduce_tables(experiment, dir);
    std::fs::read(dir.join("trials.csv")).unwrap()
}

/// The run in `fil` wrote `reproduce`'s tables, in `host`, byte for byte.
fn assert_reproduces(fil: &Path, host: &Path, name: &str) {
    for file in ["experiment.toml", "trials.csv", "summary.json"] {
        let fil_bytes = std::fs::read(fil.join(file)).unwrap();
        let host_bytes = std::fs::read(host.join(file)).unwrap();
        assert!(
            fil_bytes == host_bytes,
            "{name}: {file} differs from reproduce's"
        );
    }
}

/// Faults were injected both ways (more than `damaged` frame copies each), and
/// every frame they touched was refused: exactly the intact copies were accepted.
fn assert_exactly_the_intact_frames_accepted(report: &FilReport, damaged: u64) {
    let (to_firmware, to_host) = report.faults;
    assert!(to_firmware.damaged > damaged && to_host.damaged > damaged);
    assert!(report.final_status.link.frames_refused > 0);
    assert!(report.host.frame_errors.total() > 0);
    assert_eq!(
        u64::from(report.final_status.link.frames_ok),
        to_firmware.clean,
        "the firmware accepted exactly the intact frames"
    );
    assert_eq!(
        report.host_frames_ok, to_host.clean,
        "the host accepted exactly the intact frames"
    );
}

#[test]
fn the_firmware_in_the_loop_loses_replies_and_the_stop_acknowledgement() {
    let Some(elf) = firmware("the_firmware_in_the_loop_loses_replies_and_the_stop_acknowledgement")
    else {
        return;
    };
    let experiment = experiment("learner", 4);
    let dir = tempfile::tempdir().expect("a temporary folder");
    let reference = reproduce_csv(&experiment, &dir.path().join("host"));
    let options = |aimed: Vec<(Way, u64, Aimed)>| FilOptions {
        elf: Some(elf.clone()),
        host: HostConfig {
            reply_timeout: Duration::from_millis(250),
            tries: 3,
        },
        aimed,
        ..FilOptions::default()
    };
    let csv = |out: &Path| std::fs::read(out.join("trials.csv")).unwrap();

    let clean_out = dir.path().join("clean");
    let clean = run_fil(&experiment, &options(Vec::new()), &clean_out);
    assert!(csv(&clean_out) == reference);
    assert!(clean.warnings.is_empty(), "{:?}", clean.warnings);
    // The replies before the Stop's (nothing else comes from the firmware).
    let replies = clean.faults.1.frames;

    // One reply lost, and two runs of `tries` replies: two requests given up.
    let lossy_out = dir.path().join("lossy");
    let lossy = run_fil(
        &experiment,
        &options(vec![
            (Way::FromPeer, 10, Aimed::Drop),
            (Way::FromPeer, replies / 4, Aimed::Cut { frames: 3 }),
            (Way::FromPeer, replies / 2, Aimed::Cut { frames: 3 }),
        ]),
        &lossy_out,
    );
    let life = &lossy.lifetimes[0];
    println!(
        "{} replies; lost {} ({} bytes); {} attempts given up and run again",
        lossy.faults.1.frames,
        lossy.faults.1.frames_dropped,
        lossy.faults.1.frame_bytes_dropped,
        life.failed_attempts
    );
    assert_eq!(lossy.faults.1.frames_dropped, 7);
    assert!(life.failed_attempts >= 1, "a request was given up");
    assert_eq!(life.status.trials, 4);
    assert!(
        csv(&lossy_out) == reference,
        "trials.csv differs from reproduce's"
    );

    // The Stop's acknowledgement lost, and every resend's: a warning, not a failure.
    let stop_out = dir.path().join("stop");
    let stopped = run_fil(
        &experiment,
        &options(vec![(
            Way::FromPeer,
            replies,
            Aimed::Cut { frames: u64::MAX },
        )]),
        &stop_out,
    );
    assert!(
        stopped.warnings.iter().any(|w| w.contains("Stop")),
        "{:?}",
        stopped.warnings
    );
    assert!(csv(&stop_out) == reference);
    for file in fil::OUTPUT_FILES {
        assert!(stop_out.join(file).is_file(), "{file} written");
    }
}

/// The obstacle experiment (`experiments/obstacle.toml`: its arena, both layouts, the
/// change at the midpoint, 200-step trials) with one lifetime of `trials` trials of
/// the learner and the random control, the conditions the firmware runs.
fn obstacle_experiment(trials: u32) -> Experiment {
    let mut loaded = ssrl_lab::experiment_file::Loaded::from_str(
        "obstacle.toml",
        include_str!("../../experiments/obstacle.toml"),
    )
    .unwrap();
    loaded.file.conditions = vec!["learner".to_string(), "random".to_string()];
    loaded.file.lifetimes = 1;
    loaded.file.trials = trials;
    loaded.file.seed = SEED;
    loaded.resolve().unwrap_or_else(|e| panic!("{e}"))
}

/// The obstacle firmware, built beside the camera task's by [`firmware`].
fn obstacle_firmware(test: &str) -> Option<PathBuf> {
    firmware(test)?;
    Some(fil::firmware_elf(
        Path::new(fil::FIRMWARE_TARGET_DIR),
        <ssrl_link::obstacle::Obstacle as fil::FilTask>::BINARY,
    ))
}

#[test]
fn the_obstacle_task_in_the_loop_gives_the_host_only_trials() {
    let Some(elf) = obstacle_firmware("the_obstacle_task_in_the_loop_gives_the_host_only_trials")
    else {
        return;
    };
    // 40 trials: the layout changes at trial 20; the learner's and the random
    // control's trials both collide and time out.
    const TRIALS: u32 = 40;
    let experiment = obstacle_experiment(TRIALS);
    let dir = tempfile::tempdir().expect("a temporary folder");
    let options = FilOptions {
        elf: Some(elf),
        ..FilOptions::default()
    };
    let report = run_fil(&experiment, &options, &dir.path().join("fil"));
    print_figures("obstacle task", &report);
    let host = dir.path().join("host");
    reproduce_tables(&experiment, &host);
    assert_reproduces(&dir.path().join("fil"), &host, "obstacle task");
    let csv = std::fs::read_to_string(host.join("trials.csv")).unwrap();
    assert!(csv.starts_with("condition,lifetime,trial,reward,collision,steps\n"));
    assert_eq!(csv.lines().count(), 2 * TRIALS as usize + 1);
    assert!(csv.contains(",true,"), "no trial collided");
    assert!(csv.contains(",false,200\n"), "no trial timed out");
    for life in &report.lifetimes {
        assert_eq!(
            (
                life.status.trials,
                life.status.refused,
                life.status.abandoned
            ),
            (TRIALS, 0, 0),
            "{}",
            life.condition
        );
        assert_eq!(life.begun.max_steps, 200, "the experiment's t_m went over");
        assert!(life.status.healthy);
    }
    assert_eq!(report.host.give_ups, 0);
    assert_eq!(report.final_status.link.frames_refused, 0);
    let ready = report.firmware.get("ready").expect("the ready line");
    assert_eq!(
        ready.get("task").and_then(|t| t.as_str()),
        Some("obstacle"),
        "{}",
        report.qemu_log
    );
    assert_ended_cleanly(&report);
}

#[test]
fn a_firmware_of_the_other_task_is_refused_at_hello() {
    let Some(camera) = firmware("a_firmware_of_the_other_task_is_refused_at_hello") else {
        return;
    };
    // The camera task's firmware given the obstacle experiment: its first frame is
    // of another task, refused; nothing is written.
    let dir = tempfile::tempdir().expect("a temporary folder");
    let options = FilOptions {
        elf: Some(camera),
        ..FilOptions::default()
    };
    let _one = QEMU.lock().unwrap_or_else(|p| p.into_inner());
    let error = fil::run(&obstacle_experiment(2), &options, &dir.path().join("fil"))
        .expect_err("the camera firmware ran the obstacle task");
    assert!(
        error.to_string().contains("task"),
        "not a refusal of the task: {error}"
    );
    assert!(!dir.path().join("fil").join("trials.csv").exists());
}

#[test]
fn the_obstacle_task_in_the_loop_survives_a_noisy_line() {
    let Some(elf) = obstacle_firmware("the_obstacle_task_in_the_loop_survives_a_noisy_line") else {
        return;
    };
    // 1 % of the bytes damaged both ways (the obstacle task's observation frames are
    // 50 bytes: about two in five damaged), a trial of the learner abandoned on
    // purpose: the damaged frames are refused, the trials they break given up and
    // run again from the world as they began, and trials.csv is reproduce's.
    const TRIALS: u32 = 8;
    let experiment = obstacle_experiment(TRIALS);
    let options = FilOptions {
        elf: Some(elf),
        faults: Some(Faults {
            rate: 0.01,
            seed: 0x0B57,
        }),
        host: HostConfig {
            reply_timeout: Duration::from_millis(20),
            tries: 8,
        },
        abandon: vec![Abandon {
            condition: conditions::LEARNER.name,
            lifetime: 0,
            trial: 3,
            step: 40,
        }],
        ..FilOptions::default()
    };
    let dir = tempfile::tempdir().expect("a temporary folder");
    let report = run_fil(&experiment, &options, &dir.path().join("fil"));
    print_figures("obstacle task, 1 % byte errors", &report);
    assert_exactly_the_intact_frames_accepted(&report, 50);
    for life in &report.lifetimes {
        assert_eq!((life.status.trials, life.status.refused), (TRIALS, 0));
        assert!(life.status.healthy, "{}", life.condition);
    }
    let learner = &report.lifetimes[0];
    assert_eq!(learner.forced.len(), 1);
    assert_eq!(
        learner.forced[0].before.digest,
        learner.forced[0].after.digest
    );
    let csv = std::fs::read(dir.path().join("fil").join("trials.csv")).unwrap();
    assert!(
        csv == reproduce_csv(&experiment, &dir.path().join("host")),
        "trials.csv differs from reproduce's"
    );
}
