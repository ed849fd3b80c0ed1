//! Writing files so that a failure never leaves a half-written one in place.
//!
//! Each file goes to a hidden temporary name in its destination folder (same file system, so
//! the final rename is atomic), is flushed and synced, and is renamed over the destination only
//! when every file of the export is complete. Temporary files that are dropped uncommitted are
//! deleted.

use super::{io_error, refuse_folder};
use crate::{Error, Result};
use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use tempfile::TempPath;

/// Output buffer size: large enough that writes reach the disk in big blocks.
const BUF_BYTES: usize = 1 << 20;

/// Files of one export, written but not yet in place.
#[derive(Default)]
pub(crate) struct Staging {
    files: Vec<(TempPath, PathBuf)>,
}

impl Staging {
    /// Writes one file's contents through `fill` into a temporary file beside `dest`.
    /// Returns the number of bytes written.
    pub(crate) fn write(
        &mut self,
        dest: &Path,
        fill: impl FnOnce(&mut (dyn Write + Send)) -> io::Result<()>,
    ) -> Result<u64> {
        refuse_folder(dest)?;
        let dir = match dest.parent() {
            Some(p) if !p.as_os_str().is_empty() => p,
            _ => Path::new("."),
        };
        let name = dest
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        let prefix = format!(".{name}.");
        let mut builder = tempfile::Builder::new();
        builder.prefix(&prefix).suffix(".tmp");
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            // As `File::create` would: 0666 less the umask, not tempfile's private 0600.
            builder.permissions(std::fs::Permissions::from_mode(0o666));
        }
        let tmp = builder.tempfile_in(dir).map_err(|e| Error::io(dir, e))?;
        let (file, path) = tmp.into_parts();
        // Registered before writing, so the temporary file is removed on every error below.
        self.files.push((path, dest.to_owned()));
        let written = write_synced(file, fill).map_err(|e| io_error(dest, e))?;
        Ok(written)
    }

    /// Renames every staged file into place, in the order they were written.
    pub(crate) fn commit(self) -> Result<Vec<PathBuf>> {
        let mut done = Vec::with_capacity(self.files.len());
        for (tmp, dest) in self.files {
            tmp.persist(&dest).map_err(|e| Error::io(&dest, e.error))?;
            done.push(dest);
        }
        Ok(done)
    }
}

fn write_synced(file: File, fill: impl FnOnce(&mut (dyn Write + Send)) -> io::Result<()>) -> io::Result<u64> {
    let mut out = CountingWriter {
        inner: BufWriter::with_capacity(BUF_BYTES, file),
        count: 0,
    };
    fill(&mut out)?;
    let file = out.inner.into_inner().map_err(|e| e.into_error())?;
    file.sync_all()?;
    Ok(out.count)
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
