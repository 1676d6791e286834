//! Flash endurance: how often the store erases a sector, and the save period it
//! recommends.
//!
//! The STM32F407 guarantees 10,000 program/erase cycles per sector (datasheet, at
//! its full temperature range). The store erases a sector in two cases:
//!
//! 1. a half is full: it holds [`frames_per_sector`] frames, and the next save into it
//!    erases it (sequential-storage's queue, overwriting);
//! 2. a store instance writes a half for the first time since it was made — at most
//!    once per half per boot (so that it never programs over a cut save's remains).
//!
//! Saves alternate between the two halves, so over one boot with `S` saves each
//! sector takes `ceil((S / 2) / frames_per_sector)` erases ([`erases_per_sector`]).
//!
//! ## The recommended layout and save period
//!
//! The region is the STM32F407's last two 128 KiB sectors
//! ([`STORE_REGION`](crate::stm32f407::STORE_REGION)), programmed a byte at a time as
//! stm32f4xx-hal does. A snapshot of the paper's learner is ~3.7 KB
//! ([`PAPER_SNAPSHOT_LEN`], 3,700 bytes assumed here): a frame is the blob, the store's
//! 8-byte header and sequential-storage's 8-byte item header, so a 128 KiB sector holds
//! **35 snapshots** and the region takes **70 saves per erase of each sector**.
//!
//! Erases per sector over one lifetime of 4,000 trials, saving every N trials, one
//! boot per lifetime (a reboot costs each sector at most one more erase):
//!
//! | N (trials per save) | saves per lifetime | erases per sector per lifetime | lifetimes in 10,000 cycles |
//! |---:|---:|---:|---:|
//! | 1 | 4,000 | 58 | 172 |
//! | 10 | 400 | 6 | 1,666 |
//! | 50 | 80 | 2 | 5,000 |
//! | 100 | 40 | 1 | 10,000 |
//!
//! (`erases = ceil(ceil(4000 / N) / 2 / 35)`; the test `endurance_table` recomputes
//! every row.) Endurance does not bind even at N = 1: 172 lifetimes is 688,000 trials.
//! What N trades is the learning a power cut can lose (at most N trials) against time
//! spent on flash, during which the CPU stalls (it executes from the same flash
//! bank): a save programs ~3.7 KB at 16 µs typical per byte (~60 ms; 100 µs worst
//! per byte, ~0.37 s), and every 35 saves one of the two sectors is erased, 2 s
//! typical at byte parallelism (4 s worst) — datasheet figures, not measured here.
//!
//! **Recommended default: N = [`DEFAULT_SAVE_PERIOD`] = 10.** A cut loses at most 10
//! trials (0.25 % of a lifetime); 6 erases per sector per lifetime (0.06 % of the
//! endurance; >1,600 lifetimes); 400 saves of ~60 ms each; one 2–4 s erase stall every
//! 350 trials. Save between trials, when the robot is being reset anyway, never
//! inside one (a stall would stop the motors' step interrupts, which also run from
//! flash).

pub use crate::layout::frames_per_sector;

/// The save period the crate recommends: one save every 10 trials (module docs).
pub const DEFAULT_SAVE_PERIOD: u32 = 10;

/// Trials in one of the paper's lifetimes.
pub const LIFETIME_TRIALS: u32 = 4000;

/// Program/erase cycles the STM32F407 guarantees per sector.
pub const F407_ENDURANCE_CYCLES: u32 = 10_000;

/// Snapshot length assumed for the paper's 19 × 2 learner with its 800-slot window.
pub const PAPER_SNAPSHOT_LEN: usize = 3700;

/// Erases each sector of the region takes over `saves` saves in one boot, given
/// `frames` frames per sector: `ceil(ceil(saves / 2) / frames)` (the first save into
/// each half erases it, then every `frames` more saves into it). 0 if `frames` is 0.
pub const fn erases_per_sector(saves: u32, frames: usize) -> u32 {
    if frames == 0 {
        return 0;
    }
    let per_half = saves.div_ceil(2) as usize;
    per_half.div_ceil(frames) as u32
}

/// Saves in a lifetime of `trials` trials saving every `period` trials (and at the
/// end): `ceil(trials / period)`; 0 for a period of 0.
pub const fn saves_per_lifetime(trials: u32, period: u32) -> u32 {
    if period == 0 {
        return 0;
    }
    trials.div_ceil(period)
}
