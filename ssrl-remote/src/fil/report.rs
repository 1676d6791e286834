//! What a firmware-in-the-loop run measured ([`FilReport`]: per lifetime, the link's
//! and the fault injector's counters, the firmware's own log) and `fil.json`.

use std::path::{Path, PathBuf};

use serde_json::json;
use ssrl_link::remote::ForcedAbandon;
use ssrl_link::{LifetimeAck, Status};

use ssrl_lab::conditions::Condition;
use ssrl_lab::error::SimError;
use ssrl_lab::experiment::{ExperimentSpec, LifetimeRun};

use super::{FilError, FilOptions, reward_window};

/// One lifetime as the firmware ran it.
#[derive(Clone, Debug, PartialEq)]
pub struct FilLifetime {
    /// The condition.
    pub condition: &'static str,
    /// The lifetime.
    pub lifetime: u32,
    /// What the firmware built.
    pub begun: LifetimeAck,
    /// Attempts of its trials that failed and were retried.
    pub failed_attempts: u32,
    /// Trials abandoned on purpose, with the firmware's status around each.
    pub forced: Vec<ForcedAbandon>,
    /// The firmware's status at the lifetime's end.
    pub status: Status,
}

/// What a run did, besides its trials.
#[derive(Clone, Debug)]
pub struct FilReport {
    /// The firmware's lifetimes, in run order.
    pub lifetimes: Vec<FilLifetime>,
    /// The runs, as `reproduce` would have them (for `trials.csv`).
    pub runs: Vec<LifetimeRun>,
    /// The host's link counters.
    pub host: ssrl_link::host::HostStats,
    /// What the fault injector did: towards the firmware, and back.
    pub faults: (ssrl_link::fault::FaultStats, ssrl_link::fault::FaultStats),
    /// The firmware's status after the last lifetime, taken over a clean line (its
    /// link counters are exact).
    pub final_status: Status,
    /// The host's frames accepted, counted after that final exchange.
    pub host_frames_ok: u64,
    /// Seconds from the first request to the last.
    pub seconds: f64,
    /// The firmware's `fil …` log lines as `key=value` pairs, by line prefix.
    pub firmware: serde_json::Map<String, serde_json::Value>,
    /// QEMU's command line.
    pub qemu_command: String,
    /// QEMU's whole output.
    pub qemu_log: String,
    /// The ELF run.
    pub elf: PathBuf,
    /// What went wrong after every trial had arrived (a lost acknowledgement of the
    /// final `Stop`, a firmware that did not exit cleanly): the run is complete.
    pub warnings: Vec<String>,
}

impl FilReport {
    /// Control steps driven (all lifetimes, retried attempts included).
    pub fn control_steps(&self) -> u64 {
        self.lifetimes.iter().map(|l| l.status.steps).sum()
    }

    /// Instructions per control step the firmware spent on the link — receiving,
    /// checking, decoding and unpacking the camera frame, encoding and sending the
    /// command, the UART's transmit register writes included, the gathering of
    /// received bytes and the measurement's own cost excluded — from its SysTick
    /// counts and calibration: the mean, and the worst step's.
    pub fn link_instructions_per_step(&self) -> Option<(f64, u64)> {
        let num =
            |line: &str, key: &str| -> Option<f64> { self.firmware.get(line)?.get(key)?.as_f64() };
        let per_tick =
            num("ready", "calibration_instructions")? / num("ready", "calibration_ticks")?;
        let overhead = num("meter", "overhead_ticks")?;
        let count = num("cost", "observation_count")?;
        let spans = count + num("cost", "command_count")?;
        let sum = num("cost", "observation_ticks_sum")? + num("cost", "command_ticks_sum")?;
        let worst = num("cost", "observation_ticks_max")? + num("cost", "command_ticks_max")?;
        (count > 0.0).then(|| {
            (
                (sum - spans * overhead) * per_tick / count,
                ((worst - 2.0 * overhead) * per_tick).round() as u64,
            )
        })
    }
}

/// The firmware's `fil <line> key=value …` lines, by `<line>`.
pub(super) fn parse_firmware_log(log: &str) -> serde_json::Map<String, serde_json::Value> {
    let mut out = serde_json::Map::new();
    for line in log.lines() {
        let Some(rest) = line.strip_prefix("fil ") else {
            continue;
        };
        let mut words = rest.split_whitespace();
        let Some(name) = words.next() else { continue };
        let mut fields = serde_json::Map::new();
        for word in words {
            if let Some((k, v)) = word.split_once('=') {
                let value = v
                    .parse::<u64>()
                    .map(serde_json::Value::from)
                    .unwrap_or_else(|_| serde_json::Value::from(v));
                fields.insert(k.to_string(), value);
            }
        }
        out.insert(name.to_string(), serde_json::Value::Object(fields));
    }
    out
}

/// Writes `fil.json`: the run's parameters, the link's and the injector's counters,
/// the firmware's figures and the speed.
pub(super) fn write_report(
    path: &Path,
    spec: &ExperimentSpec,
    conditions: &[&dyn Condition],
    options: &FilOptions,
    r: &FilReport,
) -> Result<(), FilError> {
    let h = &r.host;
    let fault_json = |f: &ssrl_link::fault::FaultStats| {
        json!({
            "frames": f.frames, "delivered": f.delivered, "clean": f.clean,
            "damaged": f.damaged, "run_into": f.run_into, "bytes_dropped": f.bytes_dropped,
            "bits_flipped": f.bits_flipped, "frames_duplicated": f.frames_duplicated,
            "frames_truncated": f.frames_truncated, "frames_dropped": f.frames_dropped,
            "frame_bytes_dropped": f.frame_bytes_dropped, "frames_reordered": f.frames_reordered,
            "frames_delayed": f.frames_delayed, "aimed": f.aimed,
        })
    };
    let status_json = |s: &Status| {
        json!({
            "trials": s.trials, "refused": s.refused, "abandoned": s.abandoned,
            "steps": s.steps, "digest": format!("{:#018x}", s.digest), "healthy": s.healthy,
            "link": {
                "frames_ok": s.link.frames_ok, "frames_refused": s.link.frames_refused,
                "duplicates": s.link.duplicates, "garbled_sent": s.link.garbled_sent,
            },
        })
    };
    let steps = r.control_steps();
    let link_cost = r.link_instructions_per_step();
    let report = json!({
        "elf": r.elf.display().to_string(),
        "qemu_command": r.qemu_command,
        "warnings": r.warnings,
        "experiment": spec.file,
        "conditions": conditions.iter().map(|c| c.name()).collect::<Vec<_>>(),
        "reward_window": reward_window(spec),
        "faults": options.faults.map(|f| json!({
            "byte_error_rate": f.rate, "seed": f.seed,
            "to_firmware": fault_json(&r.faults.0), "to_host": fault_json(&r.faults.1),
        })),
        "host_link": {
            "reply_timeout_ms": options.host.reply_timeout.as_secs_f64() * 1e3,
            "tries": options.host.tries,
            "requests": h.requests, "frames_sent": h.frames_sent, "resends": h.resends,
            "early_resends": h.early_resends, "timeouts": h.timeouts, "give_ups": h.give_ups,
            "frames_ok": h.frames_ok, "replies": h.replies, "stale": h.stale,
            "garbled_received": h.garbled, "frames_refused": h.frame_errors.total(),
        },
        "accounting": {
            "firmware_frames_ok": r.final_status.link.frames_ok,
            "injector_clean_to_firmware": r.faults.0.clean,
            "host_frames_ok": r.host_frames_ok,
            "injector_clean_to_host": r.faults.1.clean,
            "exact": u64::from(r.final_status.link.frames_ok) == r.faults.0.clean
                && r.host_frames_ok == r.faults.1.clean,
        },
        "lifetimes": r.lifetimes.iter().map(|l| json!({
            "condition": l.condition, "lifetime": l.lifetime,
            "seed": l.begun.seed, "window": l.begun.window,
            "initial_digest": format!("{:#018x}", l.begun.digest),
            "failed_attempts": l.failed_attempts,
            "forced_abandons": l.forced.iter().map(|f| json!({
                "trial": f.trial, "step": f.step,
                "before": status_json(&f.before), "after": status_json(&f.after),
            })).collect::<Vec<_>>(),
            "status": status_json(&l.status),
        })).collect::<Vec<_>>(),
        "speed": {
            "seconds": r.seconds,
            "round_trips": h.replies,
            "round_trips_per_second": h.replies as f64 / r.seconds.max(1e-9),
            "control_steps": steps,
            "control_steps_per_second": steps as f64 / r.seconds.max(1e-9),
        },
        "firmware": r.firmware,
        "link_instructions_per_step": link_cost.map(|(mean, worst)| json!({
            "mean": mean, "worst": worst,
        })),
    });
    let text = serde_json::to_string_pretty(&report).map_err(|e| {
        FilError::Sim(SimError::Write {
            path: path.to_path_buf(),
            source: e.into(),
        })
    })?;
    std::fs::write(path, text + "\n").map_err(|source| {
        FilError::Sim(SimError::Write {
            path: path.to_path_buf(),
            source,
        })
    })
}
