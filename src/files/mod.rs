//! The files layer, under every writer (export, book, preview, shader) and the inspector:
//! reading inputs safely ([`input`]), decoding the images printed on pages ([`images`]),
//! writing outputs under temporary names and putting them in place as a set ([`staging`]),
//! the names outputs take and the checks on their destinations ([`names`]), the memory an
//! export needs within the budget ([`memory`]), and the hooks a caller has into long work
//! ([`Control`]): progress and cancellation.

pub(crate) mod images;
pub mod input;
pub(crate) mod memory;
pub(crate) mod names;
pub(crate) mod staging;

use crate::Error;
use std::io;
use std::path::Path;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// Hooks into a running export: progress reports and cancellation.
#[derive(Clone, Copy, Default)]
pub struct Control<'a> {
    /// Called as the export goes, with (work done, total work), in frames. Default: none.
    pub progress: Option<&'a (dyn Fn(u64, u64) + Sync)>,
    /// Once this is true, the export stops before its next frame or piece of work (every
    /// long loop checks it, well within a second), removes its temporary files and returns
    /// [`Error::Cancelled`]; raised before the files are put in place, nothing changes.
    /// Default: none.
    pub cancel: Option<&'a AtomicBool>,
}

/// The payload of the `io::Error` that carries a cancellation out of a writer.
#[derive(Debug)]
struct CancelledMarker;

impl std::fmt::Display for CancelledMarker {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("export cancelled")
    }
}

impl std::error::Error for CancelledMarker {}

impl Control<'_> {
    /// Fails if the export has been cancelled.
    pub(crate) fn check(&self) -> io::Result<()> {
        if self.cancel.is_some_and(|c| c.load(Ordering::Relaxed)) {
            return Err(io::Error::new(io::ErrorKind::Interrupted, CancelledMarker));
        }
        Ok(())
    }

    /// Reports progress, or fails if the export has been cancelled.
    pub(crate) fn step(&self, done: u64, total: u64) -> io::Result<()> {
        self.check()?;
        if let Some(report) = self.progress {
            report(done, total);
        }
        Ok(())
    }

    /// [`Control::step`] for work done on several threads: counts one more unit in `done`.
    pub(crate) fn tick(&self, done: &AtomicU64, total: u64) -> io::Result<()> {
        let now = done.fetch_add(1, Ordering::Relaxed) + 1;
        self.step(now, total)
    }
}

/// Maps an I/O error from writing `path` to [`Error::Io`], or to [`Error::Cancelled`] if it is
/// a cancellation raised by [`Control::step`].
pub(crate) fn io_error(path: &Path, e: io::Error) -> Error {
    io_error_at(Some(path), e)
}

/// [`io_error`] where there may be no path: a writer the caller handed in, or work that
/// touches no file (which fails only when cancelled).
pub(crate) fn io_error_at(path: Option<&Path>, e: io::Error) -> Error {
    if e.get_ref().is_some_and(|inner| inner.is::<CancelledMarker>()) {
        Error::Cancelled
    } else {
        Error::Io {
            path: path.map(Path::to_owned),
            source: e,
        }
    }
}
