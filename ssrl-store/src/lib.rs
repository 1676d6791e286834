//! # ssrl-store
//!
//! Keeps the SSRL learner's latest snapshot (its state as one versioned, CRC-checked
//! byte blob) in the robot's NOR flash, so that 4,000 trials of learning survive a
//! dead battery — including a battery that dies in the middle of a save.
//!
//! ## Design goals
//!
//! - **A power cut at any point of a save loses nothing old.** After any cut and a
//!   reboot, [`SnapshotStore::load`] returns the previous snapshot or the new one:
//!   never a corrupt one, never nothing when one existed. This holds whatever a cut
//!   operation leaves behind, because the only thing `embedded-storage` promises
//!   about a cut erase is that the sector's contents are *undefined*.
//! - **Made of maintained parts.** Item format, CRCs, append-position search and
//!   page handling are [sequential-storage](https://crates.io/crates/sequential-storage)
//!   8's queue. On top, this crate adds only what that guarantee needs and
//!   sequential-storage alone does not give (see below): two halves used in turn, a
//!   sequence number, an erase before the first write of a boot, read-back.
//! - **Fits the firmware.** `#![no_std]`, no allocation, no `unsafe`, no panic on any
//!   flash content: a foreign or damaged region gives a typed [`StoreError`] or
//!   "nothing stored". A blocking API (the firmware has no executor) over the async
//!   one, a [`BlockingAsync`] adapter for blocking drivers, and the store itself is a
//!   few dozen bytes: the frame buffer is the caller's (e.g. a `static`).
//! - **Tested to the standard of sequential-storage's own power-fail tests, and
//!   harder.** [`fault::PowerCutFlash`] cuts power at every word write and sector
//!   erase of a save and leaves garbage as three damage models; the tests run every
//!   cut point (`tests/power_cut.rs`).
//!
//! ## How it works
//!
//! The region is two flash sectors. Each holds a sequential-storage queue of
//! *frames*: `"SST1"`, a 32-bit sequence number, the blob. Saves alternate between
//! the halves, each appending to its queue (which erases itself when full), so a
//! save only ever changes the half *not* holding the latest snapshot. Loading reads
//! both halves and returns the intact frame with the highest number. A store instance
//! erases a half before writing it for the first time (so it never programs over the
//! remains of an earlier cut save) and reads every frame back after writing it.
//!
//! Why not sequential-storage's map alone: its recovery reads the state of a page
//! from its first and last words and assumes an interrupted erase leaves the first
//! word erased — true if a sector erases in address order, not promised by the
//! hardware or by `embedded-storage`. `cargo run -p ssrl-store --example
//! plain_map_cuts` cuts a one-key, two-page map at every operation: no failure when
//! erases are cut in address order ([`fault::Damage::Progressive`]); with garbage
//! spread over the sector ([`fault::Damage::Stable`]) a load returned nothing although a
//! snapshot existed, and after one such cut, hundreds of cuts in the next save lose
//! the snapshot.
//!
//! ## Layout
//!
//! | module | what |
//! |---|---|
//! | [`store`] | [`SnapshotStore`], [`StoreError`], [`ConfigError`] |
//! | [`blocking`] | [`BlockingAsync`]: a blocking `NorFlash` as an async one |
//! | [`ram`] | [`RamFlash`](ram::RamFlash): NOR flash in a borrowed buffer (QEMU's stand-in) |
//! | [`fault`] | [`PowerCutFlash`](fault::PowerCutFlash): NOR flash that loses power on cue |
//! | [`stm32f407`] | the F407's sector map, the store's region, its `memory.x` |
//! | `stm32f4` (feature `stm32f4`) | `Stm32f4Flash`: stm32f4xx-hal 0.23's flash under the store |
//! | [`layout`] | a frame in flash: the store's header, sequential-storage's, frames per sector |
//! | [`endurance`] | erases per sector and the recommended save period |
//!
//! ## Example
//!
//! ```
//! use ssrl_store::{SnapshotStore, ram::RamFlash, scratch_len};
//!
//! let mut memory = [0u8; 2 * 4096];
//! let mut scratch = [0u8; scratch_len(512)];
//! let flash = RamFlash::<4, 4096>::new_erased(&mut memory)?;
//! let mut store = SnapshotStore::new_blocking(flash, 0..8192, &mut scratch)?;
//!
//! let mut buf = [0u8; 512];
//! assert_eq!(store.load(&mut buf)?, None); // new flash: nothing stored
//! store.save(&[1, 2, 3])?;
//! store.save(&[4, 5, 6, 7])?;
//! assert_eq!(store.load(&mut buf)?, Some(&[4, 5, 6, 7][..]));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
#![no_std]
#![forbid(unsafe_code)]

pub mod blocking;
pub mod endurance;
pub mod fault;
pub mod layout;
pub mod ram;
#[cfg(feature = "stm32f4")]
pub mod stm32f4;
pub mod stm32f407;
pub mod store;

pub use blocking::BlockingAsync;
pub use store::{ConfigError, FRAME_HEADER_LEN, SnapshotStore, StoreError, scratch_len};
