//! Writing the files of one export so that they replace the earlier ones as a set.
//!
//! Each file is written to a hidden temporary file in its destination folder (the same file
//! system, so that renaming it is atomic), flushed and synced. Temporary names are short and
//! fixed in length (`.pagecurl-XXXXXX.tmp`), so they work whenever the destination's own name
//! does. Nothing visible changes until [`Staging::commit`], which puts the whole set in place
//! in three steps:
//!
//! 1. **Keep**: every file about to be replaced or removed gets a second name, a hidden hard
//!    link `.pagecurl-XXXXXX.bak` beside it (or, on a file system without hard links, it is
//!    renamed to that name). A failure here changes nothing visible.
//! 2. **Install**: each new file is renamed over its destination, then the stale files of the
//!    earlier export are removed. If any step fails, everything done so far is undone: each
//!    backup is renamed back over its file and new files that had no earlier version are
//!    removed, so the folder holds the whole earlier set again.
//! 3. **Clean up**: once every file is in place, the folder is synced and the backups are
//!    deleted. The export has succeeded by then; a backup that cannot be deleted stays behind.
//!
//! A failure the program sees leaves no temporary file or backup behind. A process killed
//! outright (SIGKILL, power loss) cannot clean up: killed while writing or keeping, it leaves
//! the earlier files untouched beside hidden `.pagecurl-*.tmp` and `.pagecurl-*.bak` files;
//! killed during the install step, which is a handful of renames, it can leave some files new
//! and some old, with the old version of every replaced file still there as a `.bak` backup.
//! Hidden `.pagecurl-*` files are never read by pagecurl and can be deleted.

use super::io_error;
use crate::{Error, Result};
use std::ffi::OsString;
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use tempfile::TempPath;

/// Output buffer size: large enough that writes reach the disk in big blocks.
const BUF_BYTES: usize = 1 << 20;

/// The start of every hidden file pagecurl makes beside its outputs.
pub(crate) const HIDDEN_PREFIX: &str = ".pagecurl-";

/// Files of one export, written but not yet in place, and files of an earlier export to
/// remove with them.
#[derive(Default)]
pub(crate) struct Staging {
    files: Vec<(TempPath, PathBuf)>,
    stale: Vec<PathBuf>,
}

/// The folder `path` is in.
fn folder_of(path: &Path) -> &Path {
    match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    }
}

/// A hidden name in `dir` ending in `suffix`, made by `make` (which fails with
/// `AlreadyExists` when the name is taken, to be retried with another).
fn hidden_in<R>(
    dir: &Path,
    suffix: &str,
    make: impl FnMut(&Path) -> io::Result<R>,
) -> io::Result<tempfile::NamedTempFile<R>> {
    tempfile::Builder::new()
        .prefix(HIDDEN_PREFIX)
        .suffix(suffix)
        .rand_bytes(6)
        .make_in(dir, make)
}

impl Staging {
    /// Writes one file's contents through `fill` into a temporary file beside `dest`.
    /// Returns the number of bytes written.
    pub(crate) fn write(
        &mut self,
        dest: &Path,
        fill: impl FnOnce(&mut dyn Write) -> io::Result<()>,
    ) -> Result<u64> {
        super::names::check_destination(dest)?;
        let tmp = hidden_in(folder_of(dest), ".tmp", |path| {
            let mut options = std::fs::OpenOptions::new();
            options.write(true).create_new(true);
            #[cfg(unix)]
            {
                use std::os::unix::fs::OpenOptionsExt;
                // As `File::create` would: 0666 less the umask.
                options.mode(0o666);
            }
            options.open(path)
        })
        .map_err(|e| {
            Error::io(
                dest,
                io::Error::new(e.kind(), format!("cannot create a temporary file beside it: {e}")),
            )
        })?;
        let (file, path) = tmp.into_parts();
        // Registered before writing, so the temporary file is removed on every error below.
        self.files.push((path, dest.to_owned()));
        let written = write_synced(file, dest, fill).map_err(|e| io_error(dest, e))?;
        Ok(written)
    }

    /// Removes `path`, a file an earlier export wrote, when the set is committed (and only
    /// then).
    pub(crate) fn remove(&mut self, path: PathBuf) {
        self.stale.push(path);
    }

    /// Puts every staged file in place, in the order they were written, and removes the
    /// stale files, as one set: on failure the earlier files are all restored. Returns the
    /// files written.
    pub(crate) fn commit(self) -> Result<Vec<PathBuf>> {
        let _faults = FaultsEnd;
        let Staging { files, stale } = self;
        let written: Vec<PathBuf> = files.iter().map(|(_, d)| d.clone()).collect();
        let mut entries: Vec<Entry> = written
            .iter()
            .map(|d| (d, true))
            .chain(stale.iter().map(|d| (d, false)))
            .map(|(path, new)| Entry {
                path: path.clone(),
                new,
                backup: None,
                done: false,
            })
            .collect();

        // 1. Keep a second name for every file that is about to be replaced or removed.
        for k in 0..entries.len() {
            match Backup::keep(&entries[k].path) {
                Ok(backup) => entries[k].backup = backup,
                Err(e) => {
                    let path = entries[k].path.clone();
                    let what = if entries[k].new {
                        "cannot replace it"
                    } else {
                        "cannot remove this stale frame of the earlier export"
                    };
                    return Err(failed(path, &e, what, undo(&mut entries)));
                }
            }
        }

        // 2. Put the new files in place, then remove the stale ones; undo all on failure.
        for (k, (tmp, dest)) in files.into_iter().enumerate() {
            let result =
                fault(CommitStep::Install, &dest).and_then(|()| tmp.persist(&dest).map_err(|e| e.error));
            if let Err(e) = result {
                return Err(failed(
                    dest,
                    &e,
                    "cannot put the new file in place",
                    undo(&mut entries),
                ));
            }
            note(|| Durable::Renamed(name_of(&dest)));
            entries[k].done = true;
        }
        for entry in entries.iter_mut().filter(|e| !e.new) {
            let result = match &entry.backup {
                // Moved aside: already gone from its name.
                Some(b) if b.moved => Ok(()),
                _ => fault(CommitStep::Install, &entry.path).and_then(|()| {
                    match std::fs::remove_file(&entry.path) {
                        Err(e) if e.kind() == io::ErrorKind::NotFound => Ok(()),
                        other => other,
                    }
                }),
            };
            if let Err(e) = result {
                let path = entry.path.clone();
                return Err(failed(
                    path,
                    &e,
                    "cannot remove this stale frame of the earlier export",
                    undo(&mut entries),
                ));
            }
            entry.done = true;
        }

        // 3. The set is in place: make that durable, then drop the backups.
        if let Some(first) = written.first() {
            sync_folder(folder_of(first));
        }
        for entry in entries {
            if let Some(backup) = entry.backup {
                backup.discard(&entry.path);
            }
        }
        Ok(written)
    }
}

/// One file a commit replaces, adds or removes.
struct Entry {
    path: PathBuf,
    /// A file of this export (not a stale one to remove).
    new: bool,
    /// The earlier file at `path`, if there was one.
    backup: Option<Backup>,
    /// Installed (a new file) or removed (a stale one).
    done: bool,
}

/// The error of a commit that failed at `path` with `e` while doing `what`, after the
/// earlier files were (or could not all be) restored.
fn failed(path: PathBuf, e: &io::Error, what: &str, restored: std::result::Result<(), String>) -> Error {
    let message = match restored {
        Ok(()) => format!("{what}: {e}; the earlier files are as they were"),
        Err(trouble) => format!("{what}: {e}; and restoring the earlier files failed: {trouble}"),
    };
    Error::io(path, io::Error::new(e.kind(), message))
}

/// Puts the earlier files back after a failed commit. Backups that cannot be put back are
/// kept, and named in the error.
fn undo(entries: &mut [Entry]) -> std::result::Result<(), String> {
    let mut trouble = Vec::new();
    for entry in entries.iter_mut() {
        let result = match entry.backup.take() {
            // An earlier file replaced, removed or moved aside: rename it back.
            Some(b) if entry.done || b.moved => b.restore(&entry.path),
            // Still in place under its own name.
            Some(b) => {
                b.discard(&entry.path);
                Ok(())
            }
            // A file new in this export, already in place: remove it.
            None if entry.done && entry.new => std::fs::remove_file(&entry.path).map_err(|e| (e, None)),
            None => Ok(()),
        };
        entry.done = false;
        if let Err((e, kept)) = result {
            trouble.push(match kept {
                Some(b) => format!(
                    "{}: {e} (its earlier version is kept as {})",
                    entry.path.display(),
                    b.display()
                ),
                None => format!("{}: {e}", entry.path.display()),
            });
        }
    }
    if trouble.is_empty() {
        Ok(())
    } else {
        Err(trouble.join("; "))
    }
}

/// A second, hidden name for an earlier file while the new set goes in.
struct Backup {
    path: TempPath,
    /// The file was renamed to the backup name (no hard links here), so it is missing from
    /// its own name until restored or replaced.
    moved: bool,
}

impl Backup {
    /// Keeps `dest` under a hidden name beside it, if it exists.
    fn keep(dest: &Path) -> io::Result<Option<Backup>> {
        // Checked before any work, and again here, the instant before the set goes in: a
        // FIFO or a device that took the name meanwhile is not replaced.
        match std::fs::symlink_metadata(dest) {
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(e),
            Ok(_) => {}
        }
        if let Some(what) = super::names::unfit(dest)? {
            return Err(io::Error::new(io::ErrorKind::InvalidInput, format!("it {what}")));
        }
        fault(CommitStep::Backup, dest)?;
        let dir = folder_of(dest);
        let link = |path: &Path| fault(CommitStep::Link, dest).and_then(|()| std::fs::hard_link(dest, path));
        match hidden_in(dir, ".bak", link) {
            Ok(link) => {
                return Ok(Some(Backup {
                    path: link.into_temp_path(),
                    moved: false,
                }));
            }
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(None),
            Err(_) => {}
        }
        // No hard links (or not for this file): move it aside instead, over a placeholder
        // created for the purpose so that nothing else can be overwritten.
        let placeholder = hidden_in(dir, ".bak", |path| {
            std::fs::OpenOptions::new()
                .write(true)
                .create_new(true)
                .open(path)
        })?
        .into_temp_path();
        std::fs::rename(dest, &placeholder)?;
        Ok(Some(Backup {
            path: placeholder,
            moved: true,
        }))
    }

    /// Renames the backup back to `dest`. On failure, keeps the backup and says where.
    fn restore(self, dest: &Path) -> std::result::Result<(), (io::Error, Option<PathBuf>)> {
        self.path.persist(dest).map_err(|e| {
            let kept = e.path.keep().ok();
            (e.error, kept)
        })
    }

    /// Deletes the backup of `dest` (the earlier file is no longer needed).
    fn discard(self, dest: &Path) {
        if fault(CommitStep::Cleanup, dest).is_err() {
            // As if the deletion had failed: the backup stays.
            let _ = self.path.keep();
            return;
        }
        let _ = self.path.close();
    }
}

/// Makes the renames in `dir` durable (best effort: not every file system syncs folders).
fn sync_folder(dir: &Path) {
    #[cfg(unix)]
    if let Ok(d) = File::open(dir)
        && d.sync_all().is_ok()
    {
        note(|| Durable::FolderSynced);
    }
    #[cfg(not(unix))]
    let _ = dir;
}

fn write_synced(
    file: File,
    dest: &Path,
    fill: impl FnOnce(&mut dyn Write) -> io::Result<()>,
) -> io::Result<u64> {
    let mut out = CountingWriter {
        inner: BufWriter::with_capacity(BUF_BYTES, file),
        count: 0,
    };
    fill(&mut out)?;
    let file = out.inner.into_inner().map_err(|e| e.into_error())?;
    sync_file(&file, dest)?;
    Ok(out.count)
}

/// Syncs the temporary file of `dest`, so that its contents are on disk before its name is.
fn sync_file(file: &File, dest: &Path) -> io::Result<()> {
    file.sync_all()?;
    note(|| Durable::Synced(name_of(dest)));
    Ok(())
}

/// A writer that counts the bytes passing through it.
pub(crate) struct CountingWriter<W> {
    pub(crate) inner: W,
    pub(crate) count: u64,
}

impl<W: Write> Write for CountingWriter<W> {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        let n = self.inner.write(buf)?;
        self.count += n as u64;
        Ok(n)
    }

    fn flush(&mut self) -> io::Result<()> {
        self.inner.flush()
    }
}

// The test suite's hooks into a commit: failures injected at a step, and a trace of the steps
// that make an export durable. They are compiled with the `test-hooks` feature alone (the
// integration tests turn it on); without it `fault` and `note` do nothing.

/// A step of [`Staging::commit`] at which the test suite can make it fail.
#[doc(hidden)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum CommitStep {
    /// Keeping the earlier file under a backup name.
    Backup,
    /// Making that backup a hard link (the file is then moved aside instead, as on a file
    /// system without hard links).
    Link,
    /// Putting the new file in place, or removing a stale one.
    Install,
    /// Deleting the backup of the file once everything is in place.
    Cleanup,
}

#[cfg(feature = "test-hooks")]
thread_local! {
    static FAULTS: std::cell::RefCell<Vec<(CommitStep, OsString)>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Makes the next commit on this thread fail at `step` for the file named `name`, as if the
/// operating system had refused it (several faults can be set; the commit drops those it did
/// not meet). For the test suite's rollback tests; not part of the library's interface.
#[cfg(feature = "test-hooks")]
#[doc(hidden)]
pub fn inject_commit_fault(step: CommitStep, name: &str) {
    FAULTS.with(|f| f.borrow_mut().push((step, name.into())));
}

/// Drops the injected faults a commit did not use, when it ends.
struct FaultsEnd;

impl Drop for FaultsEnd {
    fn drop(&mut self) {
        #[cfg(feature = "test-hooks")]
        FAULTS.with(|f| f.borrow_mut().clear());
    }
}

/// The injected failure for `step` on the file at `path`, if there is one (then it is used
/// up).
#[cfg(feature = "test-hooks")]
fn fault(step: CommitStep, path: &Path) -> io::Result<()> {
    let hit = FAULTS.with(|f| {
        let mut f = f.borrow_mut();
        let found = f
            .iter()
            .position(|(s, name)| *s == step && path.file_name() == Some(name.as_os_str()));
        found.map(|k| f.remove(k)).is_some()
    });
    if hit {
        return Err(io::Error::new(
            io::ErrorKind::PermissionDenied,
            "injected failure",
        ));
    }
    Ok(())
}

#[cfg(not(feature = "test-hooks"))]
#[inline(always)]
fn fault(_step: CommitStep, _path: &Path) -> io::Result<()> {
    Ok(())
}

/// A step that makes an export durable, in the order [`trace_durability`] sees them.
#[doc(hidden)]
#[derive(Clone, Debug, PartialEq, Eq)]
#[cfg_attr(not(feature = "test-hooks"), allow(dead_code))]
pub enum Durable {
    /// The temporary file of the named destination was synced.
    Synced(OsString),
    /// A new file was renamed over the named destination.
    Renamed(OsString),
    /// The destination folder was synced.
    FolderSynced,
}

#[cfg(feature = "test-hooks")]
thread_local! {
    static TRACE: std::cell::RefCell<Option<Vec<Durable>>> = const { std::cell::RefCell::new(None) };
}

/// Runs `f` and returns what it returns with the syncs and renames of the exports it made on
/// this thread, in order. For the test suite's durability test; not part of the library's
/// interface.
#[cfg(feature = "test-hooks")]
#[doc(hidden)]
pub fn trace_durability<R>(f: impl FnOnce() -> R) -> (R, Vec<Durable>) {
    TRACE.with(|t| *t.borrow_mut() = Some(Vec::new()));
    let result = f();
    let steps = TRACE.with(|t| t.borrow_mut().take()).unwrap_or_default();
    (result, steps)
}

/// Records a step while [`trace_durability`] is watching.
#[cfg(feature = "test-hooks")]
fn note(step: impl FnOnce() -> Durable) {
    TRACE.with(|t| {
        if let Some(steps) = t.borrow_mut().as_mut() {
            steps.push(step());
        }
    });
}

#[cfg(not(feature = "test-hooks"))]
#[inline(always)]
fn note(_step: impl FnOnce() -> Durable) {}

#[cfg_attr(not(feature = "test-hooks"), allow(dead_code))]
fn name_of(path: &Path) -> OsString {
    path.file_name().unwrap_or_default().to_owned()
}
