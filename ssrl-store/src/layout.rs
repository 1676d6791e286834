//! How the store lays a snapshot out in flash: its own header before the blob,
//! sequential-storage's item header before that, and how many such frames one sector
//! holds. The store (the `store` module) writes this layout; the `endurance` module
//! counts the erases it costs. Both are above this module.

/// Bytes the store puts in front of each blob in flash: a 4-byte format magic and
/// the save's 4-byte sequence number.
pub const FRAME_HEADER_LEN: usize = 8;

/// Bytes sequential-storage 8 adds to every item (its header: data CRC, length,
/// length CRC), before rounding to the flash's word size.
pub const ITEM_HEADER_LEN: usize = 8;

/// How many frames holding a `blob_len`-byte blob fit in one sector of `erase_size`
/// bytes when sequential-storage works in `word_size`-byte words (the larger of the
/// flash's read and write sizes): the sector loses a word at each end to its
/// page-state markers, each item is its header (8 bytes) plus the frame (store header
/// plus blob), each rounded up to a word, and an item is placed only where header and
/// frame fit. 0 if none fits, or for a word size sequential-storage does not take
/// (0 or over 32 bytes).
pub const fn frames_per_sector(erase_size: usize, word_size: usize, blob_len: usize) -> usize {
    // sequential-storage takes words of 1 to 32 bytes and items of up to u16::MAX.
    if word_size == 0 || word_size > 32 || blob_len > u16::MAX as usize {
        return 0;
    }
    let frame = FRAME_HEADER_LEN + blob_len;
    let header = ITEM_HEADER_LEN.next_multiple_of(word_size);
    let item = header + frame.next_multiple_of(word_size);
    let room = erase_size.saturating_sub(2 * word_size);
    if frame > u16::MAX as usize || room < header + frame {
        return 0;
    }
    (room - header - frame) / item + 1
}
