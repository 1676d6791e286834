//! The serial link between an SSRL robot's brain and its body and arena.
//!
//! In *firmware in the loop* the real firmware runs (in QEMU, or on an e-puck2) as
//! the robot's brain, and a host program is its body and arena. They talk over a
//! UART: each control step the host sends the observation (the paper's camera line,
//! the obstacle task's proximity readings), the robot runs its control loop and
//! answers with the wheel command; at a trial's end the host tells what the ending
//! was worth and the robot updates its learner. This crate is that link: the
//! messages, their framing, and both ends.
//!
//! # Tasks
//!
//! The messages are generic over a [`LinkTask`]: the task's observation, command,
//! trial-ending event and the arena's value of it, each a [`Wire`] type with a
//! bounded encoding, and their mapping to the no_std core's types. Everything else —
//! framing, CRC, sequence numbers and resends, fault injection, both ends' state
//! machines, the brain's controllers ([`controllers::Controllers`]) — is one code
//! for every task.
//!
//! | task | module | observation | command | event | value | id |
//! |---|---|---|---|---|---|---:|
//! | the paper's light seeking | [`paper`] ([`paper::Paper`]) | [`paper::PackedLine`], 60 pixels at 2 bits, 15 bytes | [`WheelSpeeds`], 8 bytes | [`paper::Light`], 1 byte | r_v, `f32` | 1 |
//! | obstacle avoidance | [`obstacle`] ([`obstacle::Obstacle`]) | [`obstacle::Readings`], 8 × `f32` bit for bit + contact, 33 bytes | [`WheelSpeeds`] | [`obstacle::Collided`], 0 bytes | `()` (the robot computes its reward) | 2 |
//!
//! The task's id is a byte of every frame's header, so a frame of one task is never
//! decoded as another's ([`FrameError::WrongTask`](frame::FrameError::WrongTask)).
//!
//! # Design goals
//!
//! - **One protocol, both ends, one crate.** The robot's end is `#![no_std]` and
//!   allocation-free; the host's end (feature `std`) reuses the very same encoder and
//!   decoder, so the two cannot drift apart.
//! - **Never a wrong accept.** A frame is accepted only if its CRC-32C matches, its
//!   header is this version and direction, and its body decodes to a message that
//!   re-encodes to exactly the bytes received. Anything else is a typed
//!   [`FrameError`](frame::FrameError), never a panic, for *any* byte sequence.
//! - **Never applied twice.** Every request carries a sequence number; the host
//!   resends a request whose reply is lost, and the robot answers a repeat from its
//!   cached reply without handing it to the application again. A trial's update
//!   happens once however noisy the line.
//! - **Cheap on a Cortex-M4F.** Decoding is a byte-at-a-time state machine into a
//!   32-byte buffer, a table CRC and a postcard decode: no floats formatted, no
//!   allocation, and no reachable panic — checked at link time for
//!   `thumbv7em-none-eabihf` by `ssrl-link/probe` (its README has the figures).
//! - **Testable without hardware.** [`fault::Faulty`] injects seeded faults and
//!   counts what it did, so tests check that exactly the intact frames were accepted;
//!   [`stdio::FromStd`] runs the robot's [`brain`] in a thread.
//! - **Nothing learned from what did not happen.** A trial the link cannot complete
//!   is abandoned on both sides, and the robot's learner never sees it (the control
//!   loop's guarantee, kept across the link: [`brain`]).
//!
//! # Protocol
//!
//! Stop-and-wait: the host sends one [`Request`], the robot answers it with one
//! [`Reply`] carrying the request's sequence number, then the host sends the next.
//!
//! | request (host → robot) | fields | when | reply (robot → host) |
//! |---|---|---|---|
//! | [`Hello`](Request::Hello) | `version` | first, and after either side restarts; opens a session | [`HelloAck`](Reply::HelloAck) `{ version, task }` |
//! | [`BeginLifetime`](Request::BeginLifetime) | `controller` ([`ControllerKind`]), `seed`, `window`, `max_steps` | a lifetime begins: the robot builds a fresh controller from a generator seeded with `seed`, its trials at most `max_steps` steps | [`LifetimeBegun`](Reply::LifetimeBegun) ([`LifetimeAck`]: what was built, the digest of its μ and σ) |
//! | [`BeginTrial`](Request::BeginTrial) | `trial` | the robot is at its start pose | [`TrialBegun`](Reply::TrialBegun) `{ trial }` |
//! | [`Observe`](Request::Observe) | `step`, `observation` (the task's: the paper's [`PackedLine`](paper::PackedLine)) | each control step t = 0, 1, … | [`Step`](Reply::Step) `{ step, action }`: [`Drive`](StepAction::Drive) with the task's command ([`WheelSpeeds`], cm/s), or [`Ended`](StepAction::Ended) with the task's event (a light; a collision), or [`OutOfSteps`](StepAction::OutOfSteps) at t_m |
//! | [`EndTrial`](Request::EndTrial) | `trial`, `steps`, `result`: [`Ended`](TrialResult::Ended) `{ event, value }` (the paper: the light and its r_v; the obstacle task: the collision and `()`) or [`TimedOut`](TrialResult::TimedOut) | after the robot reported `Ended` or `OutOfSteps` | [`TrialEnded`](Reply::TrialEnded) ([`TrialEndAck`]: `trial`, `reward`, `expected_reward`, [`Update`] applied or refused with a [`Refusal`]) |
//! | [`AbandonTrial`](Request::AbandonTrial) | `trial` | the host cannot complete the trial | [`TrialAbandoned`](Reply::TrialAbandoned) `{ trial }`: ended, nothing learned |
//! | [`Status`](Request::Status) | — | any time, in a trial too | [`Status`](Reply::Status) ([`Status`]: the lifetime's trials updated / refused / abandoned, steps, μ/σ digest, health, the last trial end's acknowledgement, the link's counters) |
//! | [`Stop`](Request::Stop) | — | the session ends | [`Stopped`](Reply::Stopped) |
//! | [`Outcome`](Request::Outcome) | `trial` | a robot with its own body ([`operator`]) runs the trial; the host polls (resending one sequence number) until the robot, stopped at its event or out of steps, reads it | [`Outcome`](Reply::Outcome) `{ trial, report }` ([`TrialReport`]: `Ended { event, steps }`, then an `EndTrial` says its worth; or `TimedOut { steps, ack }`, already learned) |
//! | any | | the robot will not carry it out (state unchanged) | [`Refused`](Reply::Refused) ([`Refusal`]) |
//! | a damaged frame | | the robot's decoder refused it | [`Garbled`](Reply::Garbled), so the host resends at once |
//!
//! A lifetime, as the host drives it: `BeginLifetime`, then trial after trial.
//! A trial: `BeginTrial(τ)`, then `Observe(0)`, `Observe(1)`, …
//! each answered by a `Step`; when the robot answers `Ended(event)` at step t_c
//! (the paper: its own vision sees the light in all six regions; the obstacle task:
//! the reading says contact) the host sends
//! `EndTrial { steps: t_c, result: Ended { event, value } }` (the paper's value: the
//! light's r_v); when it answers `OutOfSteps` at t_m,
//! `EndTrial { steps: t_m, result: TimedOut }`. The robot computes its reward (the
//! paper: r = (t_m − t_c)/t_m · r_v or the timeout penalty, exactly as the host does,
//! so the host can check it bit for bit; the obstacle task: its fitness sum, which
//! only the robot has) and answers with it, the expected reward its update used, and
//! whether the update was applied. A
//! trial the host cannot complete it abandons; the robot then learns nothing from
//! it and accepts the same trial index again ([`brain`] has the details).
//!
//! **Sequence numbers** are `u16`, one per new request (a resend reuses it), compared
//! with serial-number arithmetic (RFC 1982), so they wrap safely. The robot answers a
//! repeat of the last request from its cache, drops older ones, and counts skips.
//! `Hello` resets the robot's numbering (a restarted host may begin anywhere); before
//! the first `Hello` every other request is refused with
//! [`Refusal::NoSession`], which is how a host notices a robot that restarted.
//! After a [`HostError::Timeout`](host::HostError::Timeout) the robot may or may not
//! have carried the request out: `Status` tells, and the trial and step indices in
//! every request let the robot refuse anything out of order
//! ([`remote::drive_trial_recovering`] does this recovery). How long a link loss is
//! survived, and what past that: [`host`]'s docs.
//!
//! # Frames
//!
//! ```text
//! payload = version:u8 | direction:u8 ('H' host→robot, 'R' robot→host) | task:u8
//!           | seq:u16 LE | postcard(message) | crc32c(all of the above):u32 LE
//! frame   = COBS(payload) | 0x00
//! ```
//!
//! The message is [postcard](https://docs.rs/postcard) (varint integers,
//! little-endian IEEE 754 floats, carried bit-exactly), its first byte the variant
//! tag. Payloads are at most [`REQUEST_MAX_PAYLOAD`] (48) and [`REPLY_MAX_PAYLOAD`]
//! (73) bytes for every task (each task's largest messages are checked against them
//! at compile time: [`frame::request_payload`]), so COBS adds exactly one byte; a
//! sender may put extra `0x00` bytes
//! between frames (the host puts one before each request, to end any noise left in
//! the robot's decoder) and receivers ignore empty frames. Frame sizes (run
//! `cargo run -p ssrl-link --example frame_sizes` for every message):
//!
//! | message | frame bytes |
//! |---|---:|
//! | `Observe` (paper), step 999 | 29 (+1 leading delimiter) |
//! | `Observe` (obstacle), step 999 | 47 (+1) |
//! | `Step` with `Drive` | 23 |
//! | `EndTrial`, paper reached / obstacle collision, trial 3999 | 22 / 17 (+1) |
//! | `TrialEnded`, applied | 24 |
//! | `BeginLifetime` / `LifetimeBegun` | 25 (+1) / 33 |
//! | `Status` reply (4000 trials, with its last trial end; every counter at its largest) | 60; 92 |
//! | `Hello`, `Status`, `Stop`, `Stopped`, `Garbled` | 12–13 |
//! | `Outcome` request / reply (ended; timed out with the update) | 14 (+1) / 18; 29 |
//!
//! A control step of the camera task costs 30 (with the leading delimiter) + 23 = 53
//! bytes on the wire: at 115 200 baud (10 bits a byte) 4.6 ms, well inside a 1/30 s
//! control period; the obstacle task's 48 + 23 = 71 bytes, 6.2 ms.
//!
//! # Integrity
//!
//! The check is **CRC-32C** (Castagnoli polynomial 0x1EDC6F41, reflected, as iSCSI,
//! SCTP and ext4 use). Why 32 bits: a paper-sized experiment is 60 lifetimes ×
//! 4000 trials × up to 1000 steps, some 10⁸ frames each way; on a line that corrupts
//! 5 % of frames a 16-bit check would let about 2⁻¹⁶ of the corrupted ones through —
//! a hundred or more wrong accepts per experiment — a 32-bit one about 2⁻³², a few
//! per thousand experiments. Why this polynomial: at this protocol's frame lengths it has the
//! larger Hamming distance. Measured by exhaustive search
//! (`cargo run --release -p ssrl-link --example crc_distance`):
//!
//! | check | largest request (44 checked bytes) | largest reply (69 checked bytes) |
//! |---|---:|---:|
//! | CRC-32C (this protocol) | ≥ 6 | ≥ 6 |
//! | CRC-32 (IEEE 802.3) | 5 | 5 |
//! | CRC-16/CCITT | 4 | 4 |
//!
//! What is guaranteed, then:
//! - every error of at most 5 flipped bits inside a frame's payload, and every error
//!   burst of at most 32 bits, is detected (CRC properties, the first measured);
//! - exhaustively tested on real frames of every message: every single-bit flip,
//!   every double-bit flip of a camera frame, every truncation is refused, by every
//!   decoder of either task;
//! - errors that change the COBS structure (a flipped code byte, a lost byte, a byte
//!   become `0x00`) shift bytes or change the length: those are caught by the COBS
//!   decoder, the length, the strict postcard decoding and canonical re-encoding, or
//!   else by the CRC with probability 1 − 2⁻³²;
//! - any other corruption passes with probability about 2⁻³² per corrupted frame.
//!   The frame layer does not check what values mean: the application refuses a
//!   non-finite speed or reward (the learner does so already).
//!
//! # Ends
//!
//! - The robot: [`Link`] over any `embedded-io` 0.7 `Read + Write` (embassy-stm32 0.6
//!   implements 0.7; [`Duplex`] joins a split UART's halves; feature `embedded-io-06`
//!   adds [`io06::Io06`] for HALs on 0.6 such as stm32f4xx-hal 0.23), and on it
//!   [`brain::Brain`]: the control loop's HAL over the link, lifetimes and trials
//!   served as the host asks (what `firmware-example`'s `fil` binary runs).
//! - The host (feature `std`): [`host::Host`] over any `std::io::Read + Write` with a
//!   read timeout (a `TcpStream` to QEMU's `-serial tcp:…`, a pty, a serial port):
//!   bounded retries, timeouts, an immediate resend on a damaged exchange, duplicate
//!   suppression, typed calls per request; and on it [`remote`]: a world (the four
//!   HAL traits) driven through the robot's answers, every answer checked, trials
//!   recovered or abandoned (what `sim-host fil` runs).
//! - A robot with its own body (a real e-puck2): [`brain::Brain::serve_operated`]
//!   ([`operator`]) runs `run_trial` on the local camera and wheels and serves only
//!   the arena over the link; `sim-host operator` is the operator's end, and
//!   [`textlog::LogLines`] (feature `std`) takes the robot's NUL-ended log lines out
//!   of the stream they share with the frames.
//! - [`fault::Faulty`] (feature `std`): the seeded fault-injecting relay (lost and
//!   flipped bytes; dropped, duplicated, truncated, reordered, delayed frames; faults
//!   aimed at one frame; cuts), each direction on its own, that FIL, the operator's
//!   link and the tests all put between the host and the robot;
//!   [`stdio::FromStd`]: the robot's end over `std::io`, for a robot in a thread.
//!
//! ```
//! use ssrl_link::frame::{self, FrameError, RequestDecoder, REQUEST_MAX_FRAME};
//! use ssrl_link::obstacle::Obstacle;
//! use ssrl_link::paper::{PackedLine, Paper, Request};
//! use ssrl_nostd::paper::vision::{Pixel, CAMERA_PIXELS};
//!
//! // The host's camera line for step 12, as the robot's decoder sees it.
//! let observation = PackedLine::pack(&[Pixel::GREEN; CAMERA_PIXELS]);
//! let mut wire = [0u8; REQUEST_MAX_FRAME];
//! let n = frame::encode(40, &Request::Observe { step: 12, observation }, &mut wire).unwrap();
//! assert_eq!(n, 28);
//!
//! let mut decoder = RequestDecoder::<Paper>::new();
//! let frame = decoder.frames(&wire[..n]).next().unwrap().unwrap();
//! assert_eq!(frame.seq, 40);
//! assert_eq!(frame.message, Request::Observe { step: 12, observation });
//!
//! // The same frame is never an obstacle-task request.
//! let mut other = RequestDecoder::<Obstacle>::new();
//! let refused = other.frames(&wire[..n]).next().unwrap();
//! assert_eq!(refused, Err(FrameError::WrongTask { got: 1, seq: 40 }));
//! ```
#![no_std]
#![forbid(unsafe_code)]
// The docs are written for `--all-features` (the README's command); without the
// features their links to the host's and the adapters' items have nothing to name.
#![cfg_attr(
    not(all(feature = "std", feature = "embedded-io-06")),
    allow(rustdoc::broken_intra_doc_links)
)]

#[cfg(feature = "std")]
extern crate std;

pub mod brain;
pub mod controllers;
#[cfg(feature = "std")]
pub mod fault;
pub mod frame;
#[cfg(feature = "std")]
pub mod host;
#[cfg(feature = "embedded-io-06")]
pub mod io06;
pub mod message;
pub mod obstacle;
pub mod operator;
pub mod paper;
#[cfg(feature = "std")]
pub mod remote;
pub mod robot;
pub mod stats;
#[cfg(feature = "std")]
pub mod stdio;
#[cfg(feature = "std")]
pub mod textlog;

pub use controllers::RobotTask;
pub use frame::{REPLY_MAX_PAYLOAD, REQUEST_MAX_PAYLOAD};
pub use message::*;
pub use robot::{Duplex, DuplexError, Link, LinkError, LinkStats};
pub use stats::FrameErrorCounts;
