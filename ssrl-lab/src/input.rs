//! Every file the host reads from a path it was given, read through one bounded
//! reader ([`read_limited`]): a file larger than its kind's limit, or one that never
//! ends (`/dev/zero`, a FIFO), is refused with [`SimError::InputTooLarge`] after reading at most `limit + 1`
//! bytes.
//!
//! The limits, one per kind of file:
//! - [`EXPERIMENT_FILE_LIMIT`]: an experiment or sweep file (TOML), and a sweep cell's
//!   `experiment.toml`;
//! - [`CELL_JSON_LIMIT`]: a sweep cell's `cell.json`;
//! - [`SNAPSHOT_LIMIT`]: a snapshot file (`sim-host inspect`, `learner.start`).

use std::io::Read;
use std::path::Path;

use crate::controller::HOST_WINDOW_CAPACITY;
use crate::error::SimError;

/// The most bytes an experiment or sweep file may have: 1 MiB. The largest file in
/// `experiments/` is a few kilobytes; a large sweep is written as axes, not cell by
/// cell.
pub const EXPERIMENT_FILE_LIMIT: u64 = 1 << 20;
/// The most bytes a sweep cell's `cell.json` may have: 1 MiB (a record is a few
/// kilobytes: one entry per condition).
pub const CELL_JSON_LIMIT: u64 = 1 << 20;
/// The most bytes a snapshot file may have: the largest snapshot the host can read,
/// `ssrl_nostd::snapshot::max_len` of the paper's network (19 inputs, 2 outputs) with
/// the host's window capacity ([`HOST_WINDOW_CAPACITY`] rewards). No longer file can
/// be a snapshot the host restores.
pub const SNAPSHOT_LIMIT: u64 =
    ssrl_nostd::snapshot::max_len::<19, 2, HOST_WINDOW_CAPACITY>() as u64;

/// The bytes of the file at `path`, if it has at most `limit` of them. Reads at most
/// `limit + 1` bytes, so an endless file (`/dev/zero`) is refused, not read forever.
pub fn read_limited(path: &Path, limit: u64) -> Result<Vec<u8>, SimError> {
    let read_error = |source| SimError::Read {
        path: path.to_path_buf(),
        source,
    };
    let file = std::fs::File::open(path).map_err(read_error)?;
    let mut bytes = Vec::new();
    file.take(limit.saturating_add(1))
        .read_to_end(&mut bytes)
        .map_err(read_error)?;
    if bytes.len() as u64 > limit {
        return Err(SimError::InputTooLarge {
            path: path.to_path_buf(),
            limit,
        });
    }
    Ok(bytes)
}

/// The SHA-256 of `bytes` in lower-case hex, as `sha256sum` prints it: how the host
/// names a file's content (a start snapshot, a sweep cell's outputs).
pub fn sha256_hex(bytes: &[u8]) -> String {
    use sha2::{Digest, Sha256};
    Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

/// [`read_limited`], as UTF-8 text.
pub fn read_text_limited(path: &Path, limit: u64) -> Result<String, SimError> {
    let bytes = read_limited(path, limit)?;
    String::from_utf8(bytes).map_err(|e| SimError::Read {
        path: path.to_path_buf(),
        source: std::io::Error::new(std::io::ErrorKind::InvalidData, e),
    })
}
