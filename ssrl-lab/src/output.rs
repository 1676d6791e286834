//! Outputs that never lie: a run's files are written into a staging folder beside
//! their destination and moved into place (each by an atomic rename) only once all of
//! them are complete. A failed or interrupted run leaves the folder's previous
//! results as they were, and no half-written file.
//!
//! A folder holds one run's outputs, never two mixed: each run lists its files in the
//! folder's [`MANIFEST`], and publishing a run removes the files the previous
//! manifest listed that the new run does not write (a figure of a condition no longer
//! run, a start snapshot no longer used, another command's outputs). Files the
//! project did not write are left alone, and so are outputs of a run from before
//! manifests (this folder's files are then only replaced, name by name).
//!
//! ```
//! use ssrl_lab::output::Staging;
//!
//! let dir = tempfile::tempdir().unwrap();
//! let staging = Staging::new(dir.path()).unwrap();
//! std::fs::write(staging.path("a.txt"), "complete").unwrap();
//! assert!(!dir.path().join("a.txt").exists()); // not there until committed
//! staging.commit(&["a.txt"]).unwrap();
//! assert_eq!(std::fs::read_to_string(dir.path().join("a.txt")).unwrap(), "complete");
//! ```

use std::fs;
use std::path::{Path, PathBuf};

use crate::error::SimError;

/// A staging folder inside an output folder. Dropped without [`commit`](Self::commit),
/// it is removed with everything in it.
#[derive(Debug)]
pub struct Staging {
    dir: PathBuf,
    out: PathBuf,
    committed: bool,
}

impl Staging {
    /// Makes `out` (and its parents) if missing, and a fresh staging folder in it.
    /// Refuses an `out` that is a file, or a folder that cannot be written, before
    /// anything runs.
    pub fn new(out: &Path) -> Result<Staging, SimError> {
        prepare_output_dir(out)?;
        let dir = out.join(format!(".sim-host-staging-{}", std::process::id()));
        if dir.exists() {
            fs::remove_dir_all(&dir).map_err(write_error(&dir))?;
        }
        fs::create_dir(&dir).map_err(write_error(&dir))?;
        Ok(Staging {
            dir,
            out: out.to_path_buf(),
            committed: false,
        })
    }

    /// Where to write the staged file `name`.
    pub fn path(&self, name: &str) -> PathBuf {
        self.dir.join(name)
    }

    /// The final folder.
    pub fn out(&self) -> &Path {
        &self.out
    }

    /// Writes the staged file `name` (a failure names the staged path).
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<(), SimError> {
        let path = self.path(name);
        fs::write(&path, bytes).map_err(write_error(&path))
    }

    /// The staging folder itself, for a writer that takes a folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Moves every staged file of `names` into the output folder (each rename is
    /// atomic: a reader sees the old file or the new one), then removes the staging
    /// folder. Every file must have been written.
    pub fn commit(mut self, names: &[&str]) -> Result<(), SimError> {
        for name in names {
            let staged = self.path(name);
            if !staged.is_file() {
                return Err(SimError::Write {
                    path: staged,
                    source: std::io::Error::new(
                        std::io::ErrorKind::NotFound,
                        "a staged output is missing",
                    ),
                });
            }
        }
        for name in names {
            let target = self.out.join(name);
            fs::rename(self.path(name), &target).map_err(write_error(&target))?;
        }
        self.committed = true;
        publish(&self.out, names)?;
        fs::remove_dir_all(&self.dir).map_err(write_error(&self.dir))
    }
}

/// The file in an output folder that lists the run's outputs, one name per line.
pub const MANIFEST: &str = ".sim-host-outputs";

/// The most bytes [`MANIFEST`] is read to (a run writes a few dozen names).
const MANIFEST_LIMIT: u64 = 64 * 1024;

/// The outputs the folder's manifest lists: plain file names only (a line that
/// names a path, a hidden file or nothing is skipped: nothing outside the folder, and
/// no staging folder, is ever removed for it). None without a readable manifest.
pub fn manifest(out: &Path) -> Vec<String> {
    let Ok(text) = crate::input::read_text_limited(&out.join(MANIFEST), MANIFEST_LIMIT) else {
        return Vec::new();
    };
    text.lines()
        .filter(|n| !n.is_empty() && !n.starts_with('.') && !n.contains(['/', '\\']))
        .map(str::to_string)
        .collect()
}

/// Makes `names` the folder's outputs: removes what the previous manifest listed and
/// `names` does not, then writes the new manifest. A run whose files are published one
/// by one (the operator's) calls this before its first.
pub fn publish(out: &Path, names: &[&str]) -> Result<(), SimError> {
    for old in manifest(out) {
        if !names.contains(&old.as_str()) {
            let path = out.join(&old);
            match fs::remove_file(&path) {
                Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                    return Err(write_error(&path)(e));
                }
                _ => {}
            }
        }
    }
    let mut list = names.join("\n");
    list.push('\n');
    write_atomically(&out.join(MANIFEST), list.as_bytes())
}

impl Drop for Staging {
    fn drop(&mut self) {
        if !self.committed {
            // Best effort: nothing in it was ever a result.
            let _ = fs::remove_dir_all(&self.dir);
        }
    }
}

fn write_error(path: &Path) -> impl FnOnce(std::io::Error) -> SimError + '_ {
    move |source| SimError::Write {
        path: path.to_path_buf(),
        source,
    }
}

/// Makes `dir` (and its parents) and checks that a file can be written in it, so a
/// bad `--out` fails before the experiment runs rather than after.
pub fn prepare_output_dir(dir: &Path) -> Result<(), SimError> {
    // The nearest part of the path that exists must be a folder.
    if let Some(existing) = dir.ancestors().find(|a| a.exists())
        && !existing.is_dir()
    {
        return Err(SimError::NotAFolder(existing.to_path_buf()));
    }
    let unusable = |source| SimError::OutputFolder {
        path: dir.to_path_buf(),
        source,
    };
    fs::create_dir_all(dir).map_err(unusable)?;
    let probe = dir.join(format!(".sim-host-write-probe-{}", std::process::id()));
    fs::write(&probe, b"").map_err(unusable)?;
    fs::remove_file(&probe).map_err(unusable)?;
    Ok(())
}

/// Writes `bytes` to `path` through a temporary file beside it and a rename: `path`
/// holds its old content or the new, never part of it.
pub fn write_atomically(path: &Path, bytes: &[u8]) -> Result<(), SimError> {
    write_atomically_with(path, |temp| {
        fs::write(temp, bytes).map_err(write_error(temp))
    })
}

/// As [`write_atomically`], for a writer that needs a path (a PNG drawn by plotters):
/// `write` fills the temporary file it is given, which keeps `path`'s extension (the
/// bitmap encoder picks the format from it), then that file is renamed onto `path`.
/// If `write` fails, the temporary file is removed and `path` is left as it was.
pub fn write_atomically_with(
    path: &Path,
    write: impl FnOnce(&Path) -> Result<(), SimError>,
) -> Result<(), SimError> {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let temp = path.with_file_name(format!(".tmp-{}-{name}", std::process::id()));
    if let Err(e) = write(&temp) {
        let _ = fs::remove_file(&temp);
        return Err(e);
    }
    fs::rename(&temp, path).map_err(|source| {
        let _ = fs::remove_file(&temp);
        SimError::Write {
            path: path.to_path_buf(),
            source,
        }
    })
}
