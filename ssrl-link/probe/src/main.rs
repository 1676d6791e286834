//! The robot's end of the link as a firmware would use it, over a USART's data
//! register, with a panic handler that cannot link. Building it proves that no
//! panicking path (and so no panic formatting) is reachable from `Link::recv`,
//! `Link::reply`, the frame decoder and encoder, and `PackedLine::unpack`.
#![no_std]
#![no_main]

use core::convert::Infallible;
use core::panic::PanicInfo;

use cortex_m_rt::entry;
use ssrl_link::{
    LifetimeAck, Link, Refusal, Reply, Request, SnapshotChunk, Status, StepAction, TrialEndAck,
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

/// A snapshot in RAM, as the firmware would serve it.
static mut SNAPSHOT: [u8; 4096] = [0; 4096];

#[entry]
fn main() -> ! {
    let mut link = Link::new(Usart);
    let mut trials = 0u32;
    let mut steps = 0u64;
    loop {
        let Ok(request) = link.recv() else { continue };
        let reply = match request {
            Request::Hello { .. } => continue,
            Request::BeginTrial { trial } => Reply::TrialBegun { trial },
            Request::Camera { step, line } => {
                steps += 1;
                let line = line.unpack();
                let lit = line.iter().filter(|p| **p != Default::default()).count() as f32;
                Reply::Step {
                    step,
                    action: StepAction::Drive(WheelSpeeds {
                        left_cm_s: lit * 0.2,
                        right_cm_s: -lit * 0.2,
                    }),
                }
            }
            Request::EndTrial { trial, .. } => {
                trials += 1;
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
                trials,
                refused: 0,
                abandoned: 0,
                steps,
                digest: steps,
                healthy: true,
                link: link.stats().counters(),
            }),
            Request::BeginLifetime {
                controller,
                seed,
                window,
            } => Reply::LifetimeBegun(LifetimeAck {
                controller,
                seed,
                window,
                digest: seed,
            }),
            Request::AbandonTrial { trial } => Reply::TrialAbandoned { trial },
            Request::Snapshot { offset, max_len } => {
                // SAFETY: single-threaded firmware without interrupts touching it:
                // this is the only access to SNAPSHOT.
                let snapshot = unsafe { &*core::ptr::addr_of!(SNAPSHOT) };
                match SnapshotChunk::of(snapshot, offset, usize::from(max_len)) {
                    Ok(chunk) => Reply::Snapshot(chunk),
                    Err(code) => Reply::Refused(code),
                }
            }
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
