//! Buffers and buffer views: the GLB `BIN` chunk, `data:` URIs and files beside the asset
//! (only in its folder or below, unless allowed), each loaded once, on first use.

use super::*;
use crate::options::opt::message;

/// Decodes `%XX` escapes in a relative URI.
fn percent_decode(uri: &str) -> Option<String> {
    let mut out = Vec::with_capacity(uri.len());
    let mut bytes = uri.bytes();
    while let Some(b) = bytes.next() {
        if b == b'%' {
            let hex = [bytes.next()?, bytes.next()?];
            out.push(u8::from_str_radix(std::str::from_utf8(&hex).ok()?, 16).ok()?);
        } else {
            out.push(b);
        }
    }
    String::from_utf8(out).ok()
}

impl Asset<'_> {
    /// Buffer `i`'s bytes, exactly `byteLength` of them.
    pub(super) fn buffer(&self, i: usize) -> Fallible<&[u8]> {
        let b = self.root.buffers.get(i).ok_or_else(|| {
            format!(
                "buffer {i} does not exist (the file has {})",
                self.root.buffers.len()
            )
        })?;
        let len = size(b.byte_length.0, || format!("buffer {i}: byteLength"))?;
        let data: &[u8] = match (&b.uri, self.buffers.get(i)) {
            (None, _) if self.glb && i == 0 => self
                .bin
                .ok_or("buffer 0 refers to the GLB's BIN chunk, but the file has none")?,
            (None, _) => return Err(format!("buffer {i} has no uri").into()),
            (Some(uri), Some(cell)) => {
                if cell.get().is_none() {
                    let loaded = self.load(i, uri, len)?;
                    let _ = cell.set(loaded);
                }
                cell.get().map(Vec::as_slice).unwrap_or_default()
            }
            (Some(_), None) => return Err(format!("buffer {i} does not exist").into()),
        };
        data.get(..len).ok_or_else(|| {
            format!(
                "buffer {i}: byteLength is {len} but the data has only {} bytes",
                data.len()
            )
            .into()
        })
    }

    /// Loads a buffer's URI: a base64 `data:` URI or a relative file path.
    pub(super) fn load(&self, i: usize, uri: &str, len: usize) -> Fallible<Vec<u8>> {
        let limit = crate::limits::INSPECT_BUFFERS_MAX_BYTES;
        let total = self.loaded.get().saturating_add(len as u64);
        if total > limit {
            return Err(format!(
                "buffer {i}: byteLength {len} brings the asset's buffers to {total} bytes, over the {} limit",
                crate::limits::human_bytes(limit)
            )
            .into());
        }
        self.loaded.set(total);
        if let Some(rest) = uri.strip_prefix("data:") {
            let Some((meta, payload)) = rest.split_once(',') else {
                return Err(format!("buffer {i}: malformed data URI (no ',')").into());
            };
            if !meta.ends_with(";base64") {
                return Err(format!("buffer {i}: the data URI is not base64").into());
            }
            let engine = base64::engine::GeneralPurpose::new(
                &base64::alphabet::STANDARD,
                base64::engine::GeneralPurposeConfig::new()
                    .with_decode_padding_mode(base64::engine::DecodePaddingMode::Indifferent),
            );
            return engine
                .decode(payload.trim_end())
                .map_err(|e| format!("buffer {i}: the data URI is not valid base64: {e}").into());
        }
        let scheme = uri.split_once(':').is_some_and(|(s, _)| !s.contains('/'));
        if scheme {
            return Err(format!(
                "buffer {i}: URI {uri:?} is not a relative path; inspect reads data: URIs and files beside the glTF"
            ).into());
        }
        let name =
            percent_decode(uri).ok_or_else(|| format!("buffer {i}: URI {uri:?} has a malformed %-escape"))?;
        let file = self.dir.join(&name);
        if !self.allow_outside {
            self.check_inside(&name, &file)
                .map_err(|why| {
                    InspectError::Invalid(message![
                        "buffer {i}: URI {uri:?} {why}; inspect reads only files in the asset's folder or below (",
                        AllowOutside,
                        " reads it)"
                    ])
                })?;
        }
        let opened = input::open(&file, &name, Kind::Buffer).map_err(|e| self.read_error(i, e))?;
        // Only what byteLength asks for, and no more than the file has.
        let mut data = Vec::with_capacity(len.min(usize::try_from(opened.len()).unwrap_or(usize::MAX)));
        opened
            .into_file()
            .take(len as u64)
            .read_to_end(&mut data)
            .map_err(|e| self.read_error(i, Error::io(&file, e)))?;
        Ok(data)
    }

    /// Why a buffer file `name` (as the URI gives it, decoded), at `file`, is not in the
    /// asset's folder or below, if it is not: an absolute path, `..` leading out of the
    /// folder, or a symbolic link on the way that leads out of it.
    pub(super) fn check_inside(&self, name: &str, file: &Path) -> std::result::Result<(), &'static str> {
        use crate::files::input::Outside;
        match crate::files::input::outside(self.dir, Path::new(name), file) {
            None => Ok(()),
            Some(Outside::Absolute) => Err("is an absolute path"),
            Some(Outside::Up) => Err("leads out of the asset's folder"),
            Some(Outside::Link) => Err("leads out of the asset's folder through a symbolic link"),
        }
    }

    /// A buffer file that cannot be read, as a message; an I/O error is also kept, to be
    /// reported as such.
    pub(super) fn read_error(&self, i: usize, e: Error) -> String {
        let message = match &e {
            Error::InvalidInput { message, .. } => format!("buffer {i}: {message}"),
            other => format!("buffer {i}: {other}"),
        };
        if matches!(e, Error::Io { .. }) {
            self.io_error.replace(Some(e));
        }
        message
    }

    /// Buffer view `i`'s bytes and its byte stride.
    pub(super) fn view(&self, i: usize) -> Fallible<(&[u8], Option<usize>)> {
        let v = self.root.buffer_views.get(i).ok_or_else(|| {
            format!(
                "buffer view {i} does not exist (the file has {})",
                self.root.buffer_views.len()
            )
        })?;
        let data = self.buffer(v.buffer.value())?;
        let offset = size(v.byte_offset.map_or(0, |o| o.0), || {
            format!("buffer view {i}: byteOffset")
        })?;
        let len = size(v.byte_length.0, || format!("buffer view {i}: byteLength"))?;
        let bytes = offset
            .checked_add(len)
            .and_then(|end| data.get(offset..end))
            .ok_or_else(|| {
                format!(
                    "buffer view {i}: {len} bytes at offset {offset} reach past the end of buffer {} ({} bytes)",
                    v.buffer.value(),
                    data.len()
                )
            })?;
        Ok((bytes, v.byte_stride.map(|s| s.0)))
    }
}
