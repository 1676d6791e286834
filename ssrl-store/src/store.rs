//! [`SnapshotStore`]: the latest snapshot in two flash sectors, safe against power cuts.

use core::ops::Range;

use embassy_futures::block_on;
use embedded_storage_async::nor_flash::NorFlash;
use sequential_storage::Error as SsError;
use sequential_storage::cache::Cache;
use sequential_storage::queue::{QueueConfig, QueueStorage};

use crate::blocking::BlockingAsync;

pub use crate::layout::{FRAME_HEADER_LEN, ITEM_HEADER_LEN};

/// Marks a sequential-storage item as one of this store's frames, format 1.
const MAGIC: [u8; 4] = *b"SST1";

/// The largest word sequential-storage supports (its `MAX_WORD_SIZE`).
const MAX_WORD_SIZE: usize = 32;

/// The scratch buffer [`SnapshotStore::new`] needs for blobs up to `max_blob` bytes.
///
/// ```
/// assert_eq!(ssrl_store::scratch_len(8192), 8200);
/// ```
pub const fn scratch_len(max_blob: usize) -> usize {
    max_blob + FRAME_HEADER_LEN
}

/// Why a [`SnapshotStore`] could not be set up. Nothing touched the flash.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ConfigError {
    /// The region does not start on a sector (erase-size) boundary.
    RegionNotAligned,
    /// The region is not exactly two sectors long: the store keeps one
    /// sequential-storage queue in each.
    RegionNotTwoSectors,
    /// The region ends past the flash's capacity (or within 128 KiB of the top of
    /// the 32-bit address space, where sequential-storage's address sums overflow).
    RegionOutOfFlash,
    /// The flash's word or sector size is one sequential-storage cannot use (words
    /// over 32 bytes, sectors too small for an item, read and write sizes that are
    /// not multiples of each other).
    UnsupportedGeometry,
    /// The scratch buffer cannot hold even an empty frame
    /// ([`FRAME_HEADER_LEN`] bytes).
    ScratchTooSmall,
}

impl core::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            ConfigError::RegionNotAligned => "region does not start on a sector boundary",
            ConfigError::RegionNotTwoSectors => "region is not exactly two sectors",
            ConfigError::RegionOutOfFlash => "region ends past the flash",
            ConfigError::UnsupportedGeometry => "flash geometry unsupported by sequential-storage",
            ConfigError::ScratchTooSmall => "scratch buffer smaller than a frame header",
        })
    }
}

impl core::error::Error for ConfigError {}

/// Why a save, load or erase failed. A failed save never touches the sector holding
/// the latest complete snapshot, so that snapshot still loads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StoreError<E> {
    /// The flash driver reported an error (for the simulated flash, also "the power
    /// is off").
    Flash(E),
    /// The blob is longer than [`SnapshotStore::max_blob_len`].
    BlobTooLarge {
        /// Length of the blob given.
        len: usize,
        /// The largest blob this store saves.
        max: usize,
    },
    /// The caller's buffer cannot hold the stored blob.
    BufferTooSmall {
        /// Length of the stored blob.
        needed: usize,
    },
    /// The region holds something that is not this store's data, or data too
    /// damaged to read, and no snapshot could be found in it. The next save erases
    /// what it needs; [`SnapshotStore::erase_all`] clears the region now.
    Unrecognized,
    /// The region holds an item longer than the scratch buffer (e.g. saved by a
    /// firmware with a larger scratch buffer) and no snapshot could be found.
    ScratchTooSmall {
        /// The scratch length the item needs.
        needed: usize,
    },
    /// The snapshot just written did not read back identically, twice; the previous
    /// snapshot is untouched and still loads.
    VerifyFailed,
    /// [`SnapshotStore::save_in_place`] before the store has read the region (a
    /// load, a save or `erase_all`): reading it would overwrite the blob in the
    /// scratch buffer. Nothing was written.
    NotMounted,
    /// The save counter (a `u32`, one step per save) is exhausted: 4 billion saves,
    /// far past the flash's endurance.
    SequenceExhausted,
    /// sequential-storage reported an internal inconsistency (its `LogicBug`, a
    /// serialisation error, or an error kind added after version 8).
    Internal,
}

impl<E: core::fmt::Debug> core::fmt::Display for StoreError<E> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            StoreError::Flash(e) => write!(f, "flash error: {e:?}"),
            StoreError::BlobTooLarge { len, max } => {
                write!(f, "blob of {len} bytes exceeds the maximum of {max}")
            }
            StoreError::BufferTooSmall { needed } => {
                write!(f, "buffer too small: the stored blob has {needed} bytes")
            }
            StoreError::Unrecognized => f.write_str("region holds no recognisable snapshot store"),
            StoreError::ScratchTooSmall { needed } => {
                write!(
                    f,
                    "scratch buffer too small: a stored item needs {needed} bytes"
                )
            }
            StoreError::VerifyFailed => f.write_str("written snapshot did not read back"),
            StoreError::NotMounted => f.write_str("in-place save before the region was read"),
            StoreError::SequenceExhausted => f.write_str("save counter exhausted"),
            StoreError::Internal => f.write_str("sequential-storage internal error"),
        }
    }
}

impl<E: core::fmt::Debug> core::error::Error for StoreError<E> {}

fn map_error<E>(error: SsError<E>) -> StoreError<E> {
    match error {
        SsError::Storage { value, .. } => StoreError::Flash(value),
        SsError::Corrupted { .. } => StoreError::Unrecognized,
        SsError::BufferTooSmall(needed) => StoreError::ScratchTooSmall { needed },
        // FullStorage cannot happen with overwriting allowed, ItemTooBig is checked
        // before pushing; the rest are sequential-storage's own inconsistencies.
        _ => StoreError::Internal,
    }
}

/// The snapshot the store knows as the latest: which half holds it, its number.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
struct Head {
    half: usize,
    seq: u32,
}

/// What one read-through of a half found.
#[derive(Debug)]
struct HalfScan<E> {
    /// Highest sequence number among this store's intact frames.
    best: Option<u32>,
    /// The half could not be read to its end (sequential-storage error), or held
    /// intact items that are not this store's frames.
    unrecognized: bool,
    /// An item needed a scratch buffer this long.
    scratch_needed: Option<usize>,
    /// The flash failed (the power is off, a driver error): the scan is unusable.
    flash_error: Option<E>,
}

impl<E> Default for HalfScan<E> {
    fn default() -> Self {
        Self {
            best: None,
            unrecognized: false,
            scratch_needed: None,
            flash_error: None,
        }
    }
}

impl<E> HalfScan<E> {
    fn note(&mut self, error: SsError<E>) {
        match error {
            SsError::Storage { value, .. } => self.flash_error = Some(value),
            SsError::BufferTooSmall(needed) => {
                self.scratch_needed = self.scratch_needed.max(Some(needed));
                self.unrecognized = true;
            }
            _ => self.unrecognized = true,
        }
    }
}

/// Where [`SnapshotStore::load`] wants the newest blob: the caller's buffer, and
/// which frame it holds.
struct Copy<'b> {
    buf: &'b mut [u8],
    /// Sequence number of the frame last taken.
    seq: Option<u32>,
    /// Its blob's length.
    len: usize,
    /// Whether that blob fitted (and so is in `buf`).
    fits: bool,
}

impl Copy<'_> {
    fn take(&mut self, seq: u32, blob: &[u8]) {
        self.seq = Some(seq);
        self.len = blob.len();
        match self.buf.get_mut(..blob.len()) {
            Some(out) => {
                out.copy_from_slice(blob);
                self.fits = true;
            }
            None => self.fits = false,
        }
    }
}

/// What the store knows about the flash, in RAM.
#[derive(Debug, Clone, Copy)]
struct State {
    /// Whether both halves have been read since the store was made.
    mounted: bool,
    head: Option<Head>,
    /// Number for the next save; every attempt takes a fresh one.
    next_seq: u32,
    /// Per half: erased by this store instance and holding only frames it wrote
    /// and read back. A half that is not fresh is erased before it is written.
    fresh: [bool; 2],
}

/// The save, written once for the blocking and the async methods. `$wait` turns a
/// future into its output — `.await` in the async methods, `block_on` in the
/// blocking ones — so a blocking save drives one step's future at a time (mount,
/// erase, push, read-back) instead of one future nesting them all: less stack.
macro_rules! save_frame {
    ($store:expr, $blob:expr, $wait:ident) => {{
        let store = $store;
        let blob: Blob<'_> = $blob;
        if blob.len() > store.max_blob {
            return Err(StoreError::BlobTooLarge {
                len: blob.len(),
                max: store.max_blob,
            });
        }
        if !store.state.mounted {
            if let Blob::InPlace { .. } = blob {
                // Mounting reads frames through the scratch buffer, which holds the blob.
                return Err(StoreError::NotMounted);
            }
            $wait!(store.mount(None))?;
        }
        let seq = store.state.next_seq;
        store.state.next_seq = seq.checked_add(1).ok_or(StoreError::SequenceExhausted)?;
        let target = match store.state.head {
            Some(head) => 1 - head.half,
            None => 0,
        };
        for attempt in 0..2 {
            if attempt > 0 {
                // A retry needs the blob: given, or still intact in the scratch buffer.
                if let Blob::InPlace {
                    len,
                    digest: expected,
                } = blob
                {
                    let held = store.scratch.get(FRAME_HEADER_LEN..FRAME_HEADER_LEN + len);
                    if digest(held.unwrap_or_default()) != expected {
                        return Err(StoreError::VerifyFailed);
                    }
                }
            }
            if attempt > 0 || !store.state.fresh[target] {
                $wait!(store.erase_half(target))?;
            }
            match $wait!(store.push_frame(target, seq, blob)) {
                Ok(()) => {}
                Err(StoreError::Flash(e)) => {
                    store.state.fresh[target] = false;
                    return Err(StoreError::Flash(e));
                }
                Err(other) => {
                    store.state.fresh[target] = false;
                    if attempt == 0 {
                        continue;
                    }
                    return Err(other);
                }
            }
            match $wait!(store.verify(target, seq, blob)) {
                Ok(true) => {
                    store.state.head = Some(Head { half: target, seq });
                    return Ok(());
                }
                Ok(false) => store.state.fresh[target] = false,
                Err(e) => {
                    store.state.fresh[target] = false;
                    return Err(e);
                }
            }
        }
        Err(StoreError::VerifyFailed)
    }};
}

/// `.await`, for [`save_frame!`].
macro_rules! wait_async {
    ($future:expr) => {
        $future.await
    };
}

/// `block_on`, for [`save_frame!`].
macro_rules! wait_blocking {
    ($future:expr) => {
        block_on($future)
    };
}

/// The latest snapshot in a two-sector flash region, kept across power cuts.
///
/// The region is split into two halves of one sector each; each half is a
/// sequential-storage queue that holds frames (`"SST1"`, a sequence number, the blob)
/// and appends until full, then erases itself. Saves alternate between the halves,
/// so **a save only ever writes or erases the half that does not hold the latest
/// snapshot**; a power cut at any point of it leaves that snapshot untouched, whatever
/// the cut leaves in the other half. Loading reads both halves and returns the
/// intact frame with the highest sequence number. Before its first write into a half,
/// a store instance erases that half (at most two erases per boot), so it never
/// programs over what an earlier, cut, save may have left half-written; after every
/// write it reads the frame back and, if it does not match, erases and writes once
/// more.
///
/// `F` is an async `embedded-storage-async` NOR flash; a blocking one goes through
/// [`SnapshotStore::new_blocking`]. Every method has a blocking form (the firmware
/// has no executor) and an `_async` form. Besides [`save`](Self::save) and
/// [`load`](Self::load), which take the caller's buffers,
/// [`save_in_place`](Self::save_in_place) and [`load_in_place`](Self::load_in_place)
/// work in the store's own scratch buffer ([`blob_buffer`](Self::blob_buffer)), so
/// that one snapshot-sized buffer serves both.
///
/// ```
/// use ssrl_store::{SnapshotStore, ram::RamFlash, scratch_len};
///
/// let mut memory = [0u8; 2 * 4096];
/// let mut scratch = [0u8; scratch_len(1000)];
/// let flash = RamFlash::<4, 4096>::new_erased(&mut memory)?;
/// let mut store = SnapshotStore::new_blocking(flash, 0..8192, &mut scratch)?;
/// store.save(b"learner state, version 1")?;
/// store.save(b"learner state, version 2")?;
///
/// // A reset: a new store over the same flash finds the latest snapshot.
/// let flash = store.into_flash().into_inner();
/// let mut scratch = [0u8; scratch_len(1000)];
/// let mut store = SnapshotStore::new_blocking(flash, 0..8192, &mut scratch)?;
/// let mut buf = [0u8; 1000];
/// assert_eq!(store.load(&mut buf)?, Some(&b"learner state, version 2"[..]));
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct SnapshotStore<'s, F> {
    flash: F,
    start: u32,
    sector: u32,
    scratch: &'s mut [u8],
    max_blob: usize,
    state: State,
}

impl<'s, B: embedded_storage::nor_flash::NorFlash> SnapshotStore<'s, BlockingAsync<B>> {
    /// A store over a blocking flash (stm32f4xx-hal's, [`RamFlash`](crate::ram::RamFlash),
    /// the fault-injecting [`PowerCutFlash`](crate::fault::PowerCutFlash)), wrapped in
    /// [`BlockingAsync`]. Arguments and errors as [`new`](SnapshotStore::new).
    ///
    /// # Errors
    /// As [`new`](SnapshotStore::new).
    pub fn new_blocking(
        flash: B,
        region: Range<u32>,
        scratch: &'s mut [u8],
    ) -> Result<Self, ConfigError> {
        SnapshotStore::new(BlockingAsync::new(flash), region, scratch)
    }
}

impl<'s, F: NorFlash> SnapshotStore<'s, F> {
    /// A store over `region` (flash offsets, exactly two sectors, sector-aligned),
    /// using `scratch` to assemble and read frames: its length bounds the blob size
    /// ([`scratch_len`]). Reads nothing yet: the first load or save reads the region.
    ///
    /// # Errors
    /// A [`ConfigError`] for a region or scratch buffer the store cannot use.
    pub fn new(flash: F, region: Range<u32>, scratch: &'s mut [u8]) -> Result<Self, ConfigError> {
        let sector = u32::try_from(F::ERASE_SIZE).map_err(|_| ConfigError::UnsupportedGeometry)?;
        let word = Self::word_size();
        if sector == 0 || word == 0 || word > MAX_WORD_SIZE {
            return Err(ConfigError::UnsupportedGeometry);
        }
        if !F::WRITE_SIZE.is_multiple_of(F::READ_SIZE)
            && !F::READ_SIZE.is_multiple_of(F::WRITE_SIZE)
        {
            return Err(ConfigError::UnsupportedGeometry);
        }
        if !region.start.is_multiple_of(sector) {
            return Err(ConfigError::RegionNotAligned);
        }
        let two = sector
            .checked_mul(2)
            .ok_or(ConfigError::UnsupportedGeometry)?;
        if region.end.checked_sub(region.start) != Some(two) {
            return Err(ConfigError::RegionNotTwoSectors);
        }
        if usize::try_from(region.end).map_or(true, |end| end > flash.capacity()) {
            return Err(ConfigError::RegionOutOfFlash);
        }
        // sequential-storage adds item lengths (up to u16::MAX) to addresses in u32:
        // keep that sum from overflowing at the top of the address space.
        if region.end.checked_add(2 * u32::from(u16::MAX)).is_none() {
            return Err(ConfigError::RegionOutOfFlash);
        }
        for half in 0..2 {
            let start = region.start + half * sector;
            if QueueConfig::<F>::try_new(start..start + sector).is_err() {
                return Err(ConfigError::UnsupportedGeometry);
            }
        }
        let frame_max = Self::max_frame_len();
        if frame_max < FRAME_HEADER_LEN {
            return Err(ConfigError::UnsupportedGeometry);
        }
        if scratch.len() < FRAME_HEADER_LEN {
            return Err(ConfigError::ScratchTooSmall);
        }
        let max_blob = scratch.len().min(frame_max) - FRAME_HEADER_LEN;
        Ok(Self {
            flash,
            start: region.start,
            sector,
            scratch,
            max_blob,
            state: State {
                mounted: false,
                head: None,
                next_seq: 1,
                fresh: [false; 2],
            },
        })
    }

    /// sequential-storage's word: the larger of the read and write sizes.
    const fn word_size() -> usize {
        if F::WRITE_SIZE > F::READ_SIZE {
            F::WRITE_SIZE
        } else {
            F::READ_SIZE
        }
    }

    /// The longest item data (frame) one sector holds: the sector minus its two
    /// page-state words and one item header, and at most `u16::MAX`.
    const fn max_frame_len() -> usize {
        let word = Self::word_size();
        let header = ITEM_HEADER_LEN.next_multiple_of(word);
        let room = F::ERASE_SIZE
            .saturating_sub(2 * word)
            .saturating_sub(header);
        if room > u16::MAX as usize {
            u16::MAX as usize
        } else {
            room
        }
    }

    /// The largest blob [`save`](Self::save) accepts: bounded by the scratch buffer
    /// and by what one sector holds.
    pub fn max_blob_len(&self) -> usize {
        self.max_blob
    }

    /// The flash region (offsets) the store uses.
    pub fn region(&self) -> Range<u32> {
        self.start..self.start + 2 * self.sector
    }

    /// How many saves of a `blob_len`-byte blob one half holds before it erases
    /// itself (0 if the blob is too large). Saves alternate between the two halves,
    /// so the region takes `2 ×` this many saves per erase of each sector; see
    /// [`endurance`](crate::endurance).
    pub fn saves_per_half(&self, blob_len: usize) -> usize {
        if blob_len > self.max_blob {
            return 0;
        }
        crate::layout::frames_per_sector(F::ERASE_SIZE, Self::word_size(), blob_len)
    }

    /// Takes the flash back (for a simulated reset: build a new store over it).
    pub fn into_flash(self) -> F {
        self.flash
    }

    /// Takes the flash and the scratch buffer back, e.g. to build the next store
    /// over both after a simulated reset.
    pub fn into_parts(self) -> (F, &'s mut [u8]) {
        (self.flash, self.scratch)
    }

    /// The flash, e.g. to inspect a simulated flash in a test. Writing through it
    /// behind the store's back is at the caller's risk.
    pub fn flash_mut(&mut self) -> &mut F {
        &mut self.flash
    }

    fn half_range(&self, half: usize) -> Range<u32> {
        let start = if half == 0 {
            self.start
        } else {
            self.start + self.sector
        };
        start..start + self.sector
    }

    /// Saves `blob` as the latest snapshot (blocking).
    ///
    /// When it returns `Ok`, the blob is in flash and was read back identically; a
    /// power cut during it leaves the previous snapshot loadable, or the new one.
    ///
    /// # Errors
    /// [`StoreError::BlobTooLarge`] before touching the flash; flash and
    /// verification failures after, with the previous snapshot intact.
    pub fn save(&mut self, blob: &[u8]) -> Result<(), StoreError<F::Error>> {
        save_frame!(self, Blob::Given(blob), wait_blocking)
    }

    /// Loads the latest complete snapshot into `buf` (blocking): `Ok(None)` when the
    /// region holds none (e.g. new, erased flash).
    ///
    /// # Errors
    /// [`StoreError::BufferTooSmall`] if `buf` cannot hold the blob (nothing is
    /// lost: call again with a larger one); [`StoreError::Unrecognized`] or
    /// [`StoreError::ScratchTooSmall`] when the region holds data but no snapshot
    /// could be found; [`StoreError::Flash`] on a driver error.
    pub fn load<'b>(
        &mut self,
        buf: &'b mut [u8],
    ) -> Result<Option<&'b [u8]>, StoreError<F::Error>> {
        block_on(self.load_async(buf))
    }

    /// Erases the whole region (blocking): afterwards [`load`](Self::load) finds
    /// nothing.
    ///
    /// # Errors
    /// [`StoreError::Flash`] on a driver error (the region is then partly erased).
    pub fn erase_all(&mut self) -> Result<(), StoreError<F::Error>> {
        block_on(self.erase_all_async())
    }

    /// [`save`](Self::save), for callers with an executor.
    ///
    /// # Errors
    /// As [`save`](Self::save).
    pub async fn save_async(&mut self, blob: &[u8]) -> Result<(), StoreError<F::Error>> {
        save_frame!(self, Blob::Given(blob), wait_async)
    }

    /// The scratch buffer's blob area ([`max_blob_len`](Self::max_blob_len) bytes):
    /// serialise the snapshot straight into it and call
    /// [`save_in_place`](Self::save_in_place), so that the firmware needs one
    /// snapshot-sized buffer instead of two. Loads and saves overwrite it.
    pub fn blob_buffer(&mut self) -> &mut [u8] {
        let end = FRAME_HEADER_LEN + self.max_blob;
        self.scratch
            .get_mut(FRAME_HEADER_LEN..end)
            .unwrap_or_default()
    }

    /// Saves the first `len` bytes of [`blob_buffer`](Self::blob_buffer) as the
    /// latest snapshot (blocking); as [`save`](Self::save) otherwise, except that a
    /// frame that does not read back cannot be written again from a buffer the
    /// read-back overwrote: the save then ends in [`StoreError::VerifyFailed`] (the
    /// previous snapshot intact) instead of retrying.
    ///
    /// ```
    /// use ssrl_store::{SnapshotStore, ram::RamFlash, scratch_len};
    ///
    /// let mut memory = [0u8; 2 * 4096];
    /// let mut scratch = [0u8; scratch_len(512)];
    /// let flash = RamFlash::<4, 4096>::new_erased(&mut memory)?;
    /// let mut store = SnapshotStore::new_blocking(flash, 0..8192, &mut scratch)?;
    /// assert_eq!(store.load_in_place()?, None); // reads the region (required first)
    /// let snapshot = b"serialised learner";
    /// store.blob_buffer()[..snapshot.len()].copy_from_slice(snapshot);
    /// store.save_in_place(snapshot.len())?;
    /// assert_eq!(store.load_in_place()?, Some(&snapshot[..]));
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    ///
    /// # Errors
    /// As [`save`](Self::save), and [`StoreError::NotMounted`] before the store has
    /// read the region.
    pub fn save_in_place(&mut self, len: usize) -> Result<(), StoreError<F::Error>> {
        let blob = self.in_place(len)?;
        save_frame!(self, blob, wait_blocking)
    }

    /// [`save_in_place`](Self::save_in_place), for callers with an executor.
    ///
    /// # Errors
    /// As [`save`](Self::save).
    pub async fn save_in_place_async(&mut self, len: usize) -> Result<(), StoreError<F::Error>> {
        let blob = self.in_place(len)?;
        save_frame!(self, blob, wait_async)
    }

    /// The in-place blob of `len` bytes, with its digest before the save.
    fn in_place(&self, len: usize) -> Result<Blob<'static>, StoreError<F::Error>> {
        let too_large = StoreError::BlobTooLarge {
            len,
            max: self.max_blob,
        };
        if len > self.max_blob {
            return Err(too_large);
        }
        let blob = self
            .scratch
            .get(FRAME_HEADER_LEN..FRAME_HEADER_LEN + len)
            .ok_or(too_large)?;
        Ok(Blob::InPlace {
            len,
            digest: digest(blob),
        })
    }

    /// Loads the latest complete snapshot into the scratch buffer and returns it
    /// there (blocking): the in-place counterpart of [`load`](Self::load), for a
    /// firmware that deserialises straight from [`blob_buffer`](Self::blob_buffer).
    ///
    /// It reads the latest frame a second time after finding it (`load` copies it
    /// out as it finds it); if that second reading fails — only weak cells left by a
    /// cut do that — it gives [`StoreError::Unrecognized`] where `load` would have
    /// returned the frame.
    ///
    /// # Errors
    /// As [`load`](Self::load), without `BufferTooSmall`.
    pub fn load_in_place(&mut self) -> Result<Option<&[u8]>, StoreError<F::Error>> {
        block_on(self.load_in_place_async())
    }

    /// [`load_in_place`](Self::load_in_place), for callers with an executor.
    ///
    /// # Errors
    /// As [`load_in_place`](Self::load_in_place).
    pub async fn load_in_place_async(&mut self) -> Result<Option<&[u8]>, StoreError<F::Error>> {
        let summary = self.mount(None).await?;
        let Some(head) = self.state.head else {
            return summary.nothing_found();
        };
        match self.fetch(head).await? {
            Some(len) => self
                .scratch
                .get(FRAME_HEADER_LEN..FRAME_HEADER_LEN + len)
                .map(Some)
                .ok_or(StoreError::Internal),
            None => Err(StoreError::Unrecognized),
        }
    }

    /// [`load`](Self::load), for callers with an executor.
    ///
    /// # Errors
    /// As [`load`](Self::load).
    pub async fn load_async<'b>(
        &mut self,
        buf: &'b mut [u8],
    ) -> Result<Option<&'b [u8]>, StoreError<F::Error>> {
        let mut copy = Copy {
            buf,
            seq: None,
            len: 0,
            fits: false,
        };
        let summary = self.mount(Some(&mut copy)).await?;
        let Some(head) = self.state.head else {
            return summary.nothing_found();
        };
        // The scan copied each newer frame's blob out as it read (and checked) it, so
        // the buffer holds the head's blob exactly as its CRC passed: no re-read.
        let Copy {
            buf,
            seq,
            len,
            fits,
        } = copy;
        if seq != Some(head.seq) {
            return Err(StoreError::Internal);
        }
        if !fits {
            return Err(StoreError::BufferTooSmall { needed: len });
        }
        buf.get(..len).map(Some).ok_or(StoreError::Internal)
    }

    /// [`erase_all`](Self::erase_all), for callers with an executor.
    ///
    /// # Errors
    /// As [`erase_all`](Self::erase_all).
    pub async fn erase_all_async(&mut self) -> Result<(), StoreError<F::Error>> {
        self.state.head = None;
        self.state.mounted = false;
        for half in 0..2 {
            self.erase_half(half).await?;
        }
        self.state.mounted = true;
        Ok(())
    }

    async fn erase_half(&mut self, half: usize) -> Result<(), StoreError<F::Error>> {
        self.state.fresh[half] = false;
        let range = self.half_range(half);
        self.flash
            .erase(range.start, range.end)
            .await
            .map_err(StoreError::Flash)?;
        self.state.fresh[half] = true;
        Ok(())
    }

    /// Reads both halves, sets the head and the next sequence number; with `copy`,
    /// leaves the newest frame's blob in it.
    async fn mount(
        &mut self,
        mut copy: Option<&mut Copy<'_>>,
    ) -> Result<MountSummary, StoreError<F::Error>> {
        let mut summary = MountSummary::default();
        let mut head: Option<Head> = None;
        for half in 0..2 {
            let scan = self.scan(half, copy.as_deref_mut()).await;
            if let Some(e) = scan.flash_error {
                self.state.mounted = false;
                return Err(StoreError::Flash(e));
            }
            summary.unrecognized |= scan.unrecognized;
            summary.scratch_needed = summary.scratch_needed.max(scan.scratch_needed);
            if let Some(seq) = scan.best
                && head.is_none_or(|h| seq > h.seq)
            {
                head = Some(Head { half, seq });
            }
        }
        self.state.head = head;
        let highest = head.map_or(0, |h| h.seq);
        let next = highest
            .checked_add(1)
            .ok_or(StoreError::SequenceExhausted)?;
        self.state.next_seq = self.state.next_seq.max(next);
        self.state.mounted = true;
        Ok(summary)
    }

    /// Reads every item of a half and notes the newest intact frame of this store;
    /// with `copy`, copies out each frame newer than what it holds.
    async fn scan(&mut self, half: usize, mut copy: Option<&mut Copy<'_>>) -> HalfScan<F::Error> {
        let mut out = HalfScan::default();
        let range = self.half_range(half);
        let Ok(config) = QueueConfig::<&mut F>::try_new(range) else {
            out.unrecognized = true;
            return out;
        };
        let mut queue = QueueStorage::new(&mut self.flash, config, Cache::new_uncached());
        let mut iter = match queue.iter().await {
            Ok(iter) => iter,
            Err(e) => {
                out.note(e);
                return out;
            }
        };
        loop {
            match iter.next(self.scratch).await {
                Ok(Some(entry)) => {
                    let Some((seq, len)) = parse_frame(&entry) else {
                        out.unrecognized = true;
                        continue;
                    };
                    out.best = out.best.max(Some(seq));
                    if let Some(copy) = copy.as_deref_mut()
                        && copy.seq.is_none_or(|held| seq > held)
                    {
                        copy.take(
                            seq,
                            entry
                                .get(FRAME_HEADER_LEN..FRAME_HEADER_LEN + len)
                                .unwrap_or_default(),
                        );
                    }
                }
                Ok(None) => break,
                Err(e) => {
                    out.note(e);
                    break;
                }
            }
        }
        out
    }

    /// Reads the frame `head` names into the scratch buffer; its blob length, or
    /// `None` if no intact frame with that number is there now.
    async fn fetch(&mut self, head: Head) -> Result<Option<usize>, StoreError<F::Error>> {
        let range = self.half_range(head.half);
        let config = QueueConfig::<&mut F>::try_new(range).map_err(|_| StoreError::Internal)?;
        let mut queue = QueueStorage::new(&mut self.flash, config, Cache::new_uncached());
        let mut iter = queue.iter().await.map_err(map_error)?;
        loop {
            match iter.next(self.scratch).await {
                Ok(Some(entry)) => {
                    if let Some((seq, len)) = parse_frame(&entry)
                        && seq == head.seq
                    {
                        return Ok(Some(len));
                    }
                }
                Ok(None) => return Ok(None),
                Err(e) => return Err(map_error(e)),
            }
        }
    }

    /// Appends one frame to a half.
    async fn push_frame(
        &mut self,
        half: usize,
        seq: u32,
        blob: Blob<'_>,
    ) -> Result<(), StoreError<F::Error>> {
        let len = FRAME_HEADER_LEN + blob.len();
        let frame = self.scratch.get_mut(..len).ok_or(StoreError::Internal)?;
        let (header, body) = frame.split_at_mut(FRAME_HEADER_LEN);
        let (magic, number) = header.split_at_mut(4);
        magic.copy_from_slice(&MAGIC);
        number.copy_from_slice(&seq.to_le_bytes());
        if let Blob::Given(given) = blob {
            body.copy_from_slice(given);
        }
        let range = self.half_range(half);
        let config = QueueConfig::<&mut F>::try_new(range).map_err(|_| StoreError::Internal)?;
        let mut queue = QueueStorage::new(&mut self.flash, config, Cache::new_uncached());
        let frame = self.scratch.get(..len).ok_or(StoreError::Internal)?;
        queue.push(frame, true).await.map_err(map_error)
    }

    /// Whether the frame numbered `seq` in `half` reads back as `blob`.
    async fn verify(
        &mut self,
        half: usize,
        seq: u32,
        blob: Blob<'_>,
    ) -> Result<bool, StoreError<F::Error>> {
        match self.fetch(Head { half, seq }).await {
            Ok(Some(len)) => {
                let stored = self.scratch.get(FRAME_HEADER_LEN..FRAME_HEADER_LEN + len);
                Ok(len == blob.len()
                    && stored.is_some_and(|stored| match blob {
                        Blob::Given(given) => stored == given,
                        Blob::InPlace { digest: d, .. } => digest(stored) == d,
                    }))
            }
            Ok(None) | Err(StoreError::Unrecognized | StoreError::Internal) => Ok(false),
            Err(e) => Err(e),
        }
    }
}

/// The blob a save writes: the caller's, or already in the scratch buffer (with
/// the digest it had before the save, to check the read-back against).
#[derive(Clone, Copy)]
enum Blob<'b> {
    Given(&'b [u8]),
    InPlace { len: usize, digest: u32 },
}

impl Blob<'_> {
    fn len(&self) -> usize {
        match self {
            Blob::Given(given) => given.len(),
            Blob::InPlace { len, .. } => *len,
        }
    }
}

/// FNV-1a, 32-bit: compares an in-place blob's read-back with what was in the
/// buffer before the save (sequential-storage's CRC-32 already guards the flash).
fn digest(bytes: &[u8]) -> u32 {
    bytes.iter().fold(0x811C_9DC5, |hash, &byte| {
        (hash ^ u32::from(byte)).wrapping_mul(0x0100_0193)
    })
}

/// What mounting found beyond the head, for [`SnapshotStore::load`]'s answer when
/// there is no snapshot.
#[derive(Debug, Clone, Copy, Default)]
struct MountSummary {
    unrecognized: bool,
    scratch_needed: Option<usize>,
}

impl MountSummary {
    /// A load's answer when no snapshot was found.
    fn nothing_found<T, E>(self) -> Result<Option<T>, StoreError<E>> {
        match self {
            MountSummary {
                scratch_needed: Some(needed),
                ..
            } => Err(StoreError::ScratchTooSmall { needed }),
            MountSummary {
                unrecognized: true, ..
            } => Err(StoreError::Unrecognized),
            _ => Ok(None),
        }
    }
}

/// A frame's sequence number and blob length, if `item` is one of this store's frames.
fn parse_frame(item: &[u8]) -> Option<(u32, usize)> {
    let magic = item.get(..4)?;
    if magic != MAGIC {
        return None;
    }
    let number: [u8; 4] = item.get(4..FRAME_HEADER_LEN)?.try_into().ok()?;
    Some((u32::from_le_bytes(number), item.len() - FRAME_HEADER_LEN))
}
