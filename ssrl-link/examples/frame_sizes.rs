//! Prints the encoded size of every message (a markdown table for the report).
//!
//! `cargo run -p ssrl-link --example frame_sizes`

use ssrl_link::frame::{self, CRC_BYTES, HEADER_BYTES, REPLY_MAX_FRAME};
use ssrl_link::obstacle::{self, Collided, Readings};
use ssrl_link::paper::{
    Light, PACKED_LINE_BYTES, PackedLine, Reply, Request, StepAction, TrialReport, TrialResult,
};
use ssrl_link::*;
use ssrl_nostd::paper::vision::LightColour;

fn row<M: Message>(name: &str, note: &str, message: &M) {
    let mut out = [0u8; REPLY_MAX_FRAME];
    let n = frame::encode(0x1234, message, &mut out).expect("every message fits");
    let body = postcard::to_slice(message, &mut [0u8; 256])
        .map(|b| b.len())
        .unwrap_or(0);
    let payload = HEADER_BYTES + body + CRC_BYTES;
    println!("| {name} | {note} | {body} | {payload} | {n} |");
}

fn main() {
    println!("| message | values | body B | payload B | frame B (on the wire) |");
    println!("|---|---|---:|---:|---:|");
    let line = PackedLine([0xA5; PACKED_LINE_BYTES]);
    row(
        "Hello",
        "",
        &Request::Hello {
            version: PROTOCOL_VERSION,
        },
    );
    row("BeginTrial", "trial 0", &Request::BeginTrial { trial: 0 });
    row(
        "BeginTrial",
        "trial 3999",
        &Request::BeginTrial { trial: 3999 },
    );
    row(
        "Observe (paper)",
        "step 0",
        &Request::Observe {
            step: 0,
            observation: line,
        },
    );
    row(
        "Observe (paper)",
        "step 999",
        &Request::Observe {
            step: 999,
            observation: line,
        },
    );
    row(
        "Observe (paper)",
        "step u32::MAX (the paper's largest request)",
        &Request::Observe {
            step: u32::MAX,
            observation: line,
        },
    );
    let readings = Readings {
        readings: [0.03; 8],
        contact: false,
    };
    row(
        "Observe (obstacle)",
        "step 999",
        &obstacle::Request::Observe {
            step: 999,
            observation: readings,
        },
    );
    row(
        "Observe (obstacle)",
        "step u32::MAX (largest request)",
        &obstacle::Request::Observe {
            step: u32::MAX,
            observation: readings,
        },
    );
    row(
        "EndTrial (obstacle)",
        "trial 3999, 512 steps, collision",
        &obstacle::Request::EndTrial {
            trial: 3999,
            steps: 512,
            result: obstacle::TrialResult::Ended {
                event: Collided,
                value: (),
            },
        },
    );
    let reached = TrialResult::Ended {
        event: Light(LightColour::Green),
        value: 0.9,
    };
    row(
        "EndTrial",
        "trial 3999, 512 steps, reached",
        &Request::EndTrial {
            trial: 3999,
            steps: 512,
            result: reached,
        },
    );
    row(
        "EndTrial",
        "trial 3999, 1000 steps, timeout",
        &Request::EndTrial {
            trial: 3999,
            steps: 1000,
            result: TrialResult::TimedOut,
        },
    );
    row("Status", "", &Request::Status);
    row("Stop", "", &Request::Stop);
    row(
        "BeginLifetime",
        "learner, window 800, t_m 1000",
        &Request::BeginLifetime {
            controller: ControllerKind::Learner,
            seed: 0x0123_4567_89AB_CDEF,
            window: 800,
            max_steps: 1000,
        },
    );
    row(
        "AbandonTrial",
        "trial 3999",
        &Request::AbandonTrial { trial: 3999 },
    );
    row("Outcome", "trial 3999", &Request::Outcome { trial: 3999 });
    row(
        "HelloAck",
        "",
        &Reply::HelloAck(HelloAck {
            version: PROTOCOL_VERSION,
            task: 1,
        }),
    );
    row(
        "TrialBegun",
        "trial 3999",
        &Reply::TrialBegun { trial: 3999 },
    );
    let drive = StepAction::Drive(WheelSpeeds {
        left_cm_s: 12.8,
        right_cm_s: -3.5,
    });
    row(
        "Step",
        "step 999, drive",
        &Reply::Step {
            step: 999,
            action: drive,
        },
    );
    row(
        "Step",
        "step 512, reached",
        &Reply::Step {
            step: 512,
            action: StepAction::Ended(Light(LightColour::Red)),
        },
    );
    row(
        "Step",
        "step 1000, out of steps",
        &Reply::Step {
            step: 1000,
            action: StepAction::OutOfSteps,
        },
    );
    let ack = TrialEndAck {
        trial: 3999,
        reward: 0.4392,
        expected_reward: Some(0.31),
        update: Update::Applied,
    };
    row("TrialEnded", "applied", &Reply::TrialEnded(ack));
    row(
        "TrialEnded",
        "refused",
        &Reply::TrialEnded(TrialEndAck {
            expected_reward: None,
            update: Update::Refused(Refusal::NonFiniteReward),
            ..ack
        }),
    );
    row(
        "Status",
        "every counter at its largest (largest reply)",
        &Reply::Status(Status {
            version: u8::MAX,
            controller: Some(ControllerKind::RandomControl),
            in_trial: Some(u32::MAX),
            trials: u32::MAX,
            refused: u32::MAX,
            abandoned: u32::MAX,
            steps: u64::MAX,
            digest: u64::MAX,
            healthy: false,
            last_end: Some(TrialEndAck {
                trial: u32::MAX,
                reward: f32::MIN,
                expected_reward: Some(f32::MAX),
                update: Update::Refused(Refusal::ObservationOutOfRange),
            }),
            link: LinkCounters {
                frames_ok: u32::MAX,
                frames_refused: u32::MAX,
                duplicates: u32::MAX,
                garbled_sent: u32::MAX,
            },
        }),
    );
    row(
        "Status",
        "4000 trials, 2.4 M steps",
        &Reply::Status(Status {
            version: PROTOCOL_VERSION,
            controller: Some(ControllerKind::Learner),
            in_trial: Some(3999),
            trials: 3990,
            refused: 0,
            abandoned: 9,
            steps: 2_400_000,
            digest: 0xDEAD_BEEF_0123_4567,
            healthy: true,
            last_end: Some(ack),
            link: LinkCounters {
                frames_ok: 2_500_000,
                frames_refused: 30_000,
                duplicates: 10_000,
                garbled_sent: 20_000,
            },
        }),
    );
    row(
        "LifetimeBegun",
        "",
        &Reply::LifetimeBegun(LifetimeAck {
            controller: ControllerKind::Learner,
            seed: 0x0123_4567_89AB_CDEF,
            window: 800,
            max_steps: 1000,
            digest: 0xDEAD_BEEF_0123_4567,
        }),
    );
    row(
        "TrialAbandoned",
        "trial 3999",
        &Reply::TrialAbandoned { trial: 3999 },
    );
    row("Garbled", "", &Reply::Garbled);
    row(
        "Outcome",
        "trial 3999, reached at step 999",
        &Reply::Outcome {
            trial: 3999,
            report: TrialReport::Ended {
                event: Light(LightColour::Green),
                steps: 999,
            },
        },
    );
    row(
        "Outcome",
        "trial 3999, timed out, the update",
        &Reply::Outcome {
            trial: 3999,
            report: TrialReport::TimedOut {
                steps: 1000,
                ack: TrialEndAck {
                    trial: 3999,
                    reward: -0.25,
                    expected_reward: Some(0.1),
                    update: Update::Applied,
                },
            },
        },
    );
    row(
        "Step (obstacle)",
        "step 512, collision",
        &obstacle::Reply::Step {
            step: 512,
            action: obstacle::StepAction::Ended(Collided),
        },
    );
    row("Stopped", "", &Reply::Stopped);
    row("Refused", "", &Reply::Refused(Refusal::NoSession));
}
