//! The reliability report: firmware-in-the-loop lifetimes against the host's emulated
//! robot (`ssrl_link::brain::Brain`, what the firmware runs, in a thread behind a
//! socket pair) through the one fault-injecting relay, every fault class on in both
//! directions at once, 8 seeds. For each it counts the faults injected, whether the
//! run completed, and how many bytes of its `trials.csv` differ from `reproduce`'s
//! (the goal: none).
//!
//! ```sh
//! cargo run --release -p ssrl-remote --example reliability
//! ```
//!
//! The README's reliability section quotes its table.

use std::os::unix::net::UnixStream;
use std::time::Duration;

use ssrl_lab::experiment_file::{Experiment, ExperimentFile};
use ssrl_lab::output::Staging;
use ssrl_lab::reproduce::{Outputs, run_staged};
use ssrl_lab::summary;
use ssrl_link::Link;
use ssrl_link::brain::Brain;
use ssrl_link::fault::{FaultRates, FaultStats, Faulty};
use ssrl_link::host::{Host, HostConfig};
use ssrl_link::paper::Paper;
use ssrl_link::stdio::FromStd;
use ssrl_remote::fil::{self, FilOptions};

const SEEDS: std::ops::RangeInclusive<u64> = 1..=8;
const TRIALS: u32 = 40;

/// Every fault class, per frame or per byte, in each direction.
const RATES: FaultRates = FaultRates {
    drop_byte: 0.000_5,
    flip_bit: 0.001_5,
    duplicate_frame: 0.01,
    truncate_frame: 0.002,
    drop_frame: 0.005,
    reorder_frame: 0.005,
    delay_frame: 0.002,
    delay: Duration::from_millis(30),
};

fn experiment(seed: u64) -> Experiment {
    ExperimentFile {
        conditions: vec!["learner".to_string(), "random".to_string()],
        lifetimes: 1,
        trials: TRIALS,
        seed,
        ..ExperimentFile::default()
    }
    .resolve()
    .expect("a valid experiment")
}

fn injected(s: &FaultStats) -> u64 {
    s.bytes_dropped
        + s.bits_flipped
        + s.frames_duplicated
        + s.frames_truncated
        + s.frames_dropped
        + s.frames_reordered
        + s.frames_delayed
}

fn main() {
    let dir = tempfile::tempdir().expect("a temporary folder");
    println!(
        "| seed | frames host→robot / robot→host | faults injected (bytes lost, bits flipped, frames duplicated, truncated, lost, reordered, delayed) | attempts given up and rerun | run completed | trials.csv bytes differing from reproduce's |"
    );
    println!("|---:|---:|---|---:|---|---:|");
    let (mut total_faults, mut completed, mut bytes_differing) = (0u64, 0, 0usize);
    for seed in SEEDS {
        let experiment = experiment(seed);
        let staging = Staging::new(&dir.path().join(format!("host-{seed}"))).unwrap();
        let (_, files) =
            run_staged(&experiment, 1, Outputs::Tables, &staging, &|_| {}, &|_| {}).unwrap();
        staging.commit(&files).unwrap();
        let reference = std::fs::read(dir.path().join(format!("host-{seed}/trials.csv"))).unwrap();

        let (host_end, robot_end) = UnixStream::pair().unwrap();
        let robot = std::thread::spawn(move || {
            let mut link = Link::<Paper, _>::new(FromStd(robot_end));
            let mut brain = Box::new(Brain::new());
            let _ = brain.serve(&mut link, &mut ());
        });
        host_end
            .set_read_timeout(Some(Duration::from_millis(1)))
            .unwrap();
        let options = FilOptions {
            host: HostConfig {
                reply_timeout: Duration::from_millis(50),
                tries: 8,
            },
            ..FilOptions::default()
        };
        let relay = Faulty::new(host_end, seed, RATES, RATES);
        let mut host = Host::<Paper, _>::new(relay, options.host);
        let result = fil::run_lifetimes(&experiment, &options, &mut host);
        let _ = host.stop();
        let (to, from) = (*host.transport().to_peer(), *host.transport().from_peer());
        drop(host);
        let _ = robot.join();
        let faults = injected(&to) + injected(&from);
        total_faults += faults;
        let kinds = |s: &FaultStats| {
            format!(
                "{} {} {} {} {} {} {}",
                s.bytes_dropped,
                s.bits_flipped,
                s.frames_duplicated,
                s.frames_truncated,
                s.frames_dropped,
                s.frames_reordered,
                s.frames_delayed
            )
        };
        let (done, given_up, differing) = match result {
            Ok((runs, lifetimes)) => {
                let path = dir.path().join(format!("fil-{seed}.csv"));
                summary::write_trials_csv(&path, &runs).unwrap();
                let csv = std::fs::read(&path).unwrap();
                let differing = csv.iter().zip(&reference).filter(|(a, b)| a != b).count()
                    + csv.len().abs_diff(reference.len());
                let given_up: u32 = lifetimes.iter().map(|l| l.failed_attempts).sum();
                (true, given_up.to_string(), differing.to_string())
            }
            Err(e) => {
                eprintln!("seed {seed}: the run failed: {e}");
                (false, "-".to_string(), "-".to_string())
            }
        };
        if done {
            completed += 1;
            bytes_differing += differing.parse::<usize>().unwrap_or(0);
        }
        println!(
            "| {seed} | {} / {} | {faults}: →robot {}; →host {} | {given_up} | {} | {differing} |",
            to.frames,
            from.frames,
            kinds(&to),
            kinds(&from),
            if done { "yes" } else { "no" },
        );
    }
    println!(
        "\n{} seeds × 2 lifetimes (learner, random) × {TRIALS} trials: {total_faults} faults injected, {completed} of {} runs completed, {bytes_differing} bytes of trials.csv differing from reproduce's",
        SEEDS.count(),
        SEEDS.count()
    );
}
