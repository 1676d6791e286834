//! The robot's end of the link as a firmware would use it, over a USART's data
//! register, with a panic handler that cannot link. Building it proves that no
//! panicking path (and so no panic formatting) is reachable from `Link::recv`,
//! `Link::reply`, the frame decoder and encoder, and either task's observation
//! check (`LinkTask::sense`: the paper's `PackedLine::unpack`, the obstacle task's
//! range check), for both tasks' links.
#![no_std]
#![no_main]

use core::convert::Infallible;
use core::panic::PanicInfo;

use cortex_m_rt::entry;
use ssrl_link::obstacle::Obstacle;
use ssrl_link::paper::Paper;
use ssrl_link::{
    LifetimeAck, Link, LinkTask, Refusal, Reply, Request, Status, StepAction, TrialEndAck,
    TrialReport, Update, WheelSpeeds,
};

/// STM32F4 USART2 status and data registers.
const USART2_SR: usize = 0x4000_4400;
const USART2_DR: usize = 0x4000_4404;

/// A blocking byte transport over USART2's data register.
struct Usart;

impl embedded_io::ErrorType for Usart {
    type Error = Infallible;
}

impl embedded_io::Read for Usart {
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Infallible> {
        let Some(first) = buf.first_mut() else {
            return Ok(0);
        };
        // SAFETY: USART2_SR and USART2_DR are the STM32F4's memory-mapped USART2
        // registers; 32-bit volatile reads of them have no effect beyond the
        // peripheral's own (reading DR takes the received byte).
        unsafe {
            while core::ptr::read_volatile(USART2_SR as *const u32) & (1 << 5) == 0 {}
            *first = core::ptr::read_volatile(USART2_DR as *const u32) as u8;
        }
        Ok(1)
    }
}

impl embedded_io::Write for Usart {
    fn write(&mut self, buf: &[u8]) -> Result<usize, Infallible> {
        for &byte in buf {
            // SAFETY: as above; writing DR when TXE (bit 7) is set sends the byte.
            unsafe {
                while core::ptr::read_volatile(USART2_SR as *const u32) & (1 << 7) == 0 {}
                core::ptr::write_volatile(USART2_DR as *mut u32, u32::from(byte));
            }
        }
        Ok(buf.len())
    }

    fn flush(&mut self) -> Result<(), Infallible> {
        Ok(())
    }
}

/// What the probe counts across requests.
struct Counts {
    trials: u32,
    steps: u64,
}

/// Answers one request of task `K`'s link.
fn serve<K: LinkTask<Command = WheelSpeeds>>(link: &mut Link<K, Usart>, counts: &mut Counts) {
    let Ok(request) = link.recv() else { return };
    let reply = match request {
        Request::Hello { .. } => return,
        Request::BeginTrial { trial } => Reply::TrialBegun { trial },
        Request::Observe { step, observation } => match K::sense(&observation) {
            Ok(_) => {
                counts.steps += 1;
                let speed = step as f32 * 0.2;
                Reply::Step {
                    step,
                    action: StepAction::Drive(WheelSpeeds {
                        left_cm_s: speed,
                        right_cm_s: -speed,
                    }),
                }
            }
            Err(err) => Reply::Refused(err.into()),
        },
        Request::EndTrial { trial, .. } => {
            counts.trials += 1;
            Reply::TrialEnded(TrialEndAck {
                trial,
                reward: 0.5,
                expected_reward: Some(0.25),
                update: Update::Applied,
            })
        }
        Request::Status => Reply::Status(Status {
            version: ssrl_link::PROTOCOL_VERSION,
            controller: None,
            in_trial: None,
            trials: counts.trials,
            refused: 0,
            abandoned: 0,
            steps: counts.steps,
            digest: counts.steps,
            healthy: true,
            last_end: None,
            link: link.stats().counters(),
        }),
        Request::BeginLifetime {
            controller,
            seed,
            window,
            max_steps,
        } => Reply::LifetimeBegun(LifetimeAck {
            controller,
            seed,
            window,
            max_steps,
            digest: seed,
        }),
        Request::AbandonTrial { trial } => Reply::TrialAbandoned { trial },
        Request::Stop => Reply::Stopped,
        Request::Outcome { trial } => Reply::Outcome {
            trial,
            report: TrialReport::TimedOut {
                steps: 1000,
                ack: TrialEndAck {
                    trial,
                    reward: -0.25,
                    expected_reward: None,
                    update: Update::Applied,
                },
            },
        },
    };
    if link.reply(&reply).is_err() {
        let _ = link.reply(&Reply::Refused(Refusal::Hardware));
    }
}

#[entry]
fn main() -> ! {
    let mut paper = Link::<Paper, _>::new(Usart);
    let mut obstacle = Link::<Obstacle, _>::new(Usart);
    let mut counts = Counts {
        trials: 0,
        steps: 0,
    };
    loop {
        serve(&mut paper, &mut counts);
        serve(&mut obstacle, &mut counts);
    }
}

#[panic_handler]
fn panic(_: &PanicInfo) -> ! {
    unsafe extern "C" {
        /// Defined nowhere: referencing it makes any reachable panic a link error.
        fn ssrl_link_probe_can_panic() -> !;
    }
    // SAFETY: never executed — the binary links only if no panic is reachable.
    unsafe { ssrl_link_probe_can_panic() }
}
