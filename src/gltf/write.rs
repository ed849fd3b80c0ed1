//! Putting an asset's files in place: a `.glb`, or a `.gltf` with its companion files (the
//! `.bin` buffer and a copy of every printed image beside it), named here once for every
//! asset, checked against the size limit, staged and committed as one set.

use super::bin::{Buffer, write_bin};
use super::glb;
use crate::files::images::Image;
use crate::files::staging::Staging;
use crate::files::{Control, io_error, io_error_at};
use crate::format::Format;
use crate::{Error, Result, limits};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The names of a `.gltf`'s companion files (a `.glb` has none: everything is in it).
pub(crate) struct Companions {
    /// The output's file stem.
    pub(crate) stem: String,
}

impl Companions {
    /// The companions of the asset at `path` written as `format`: `None` for a `.glb`.
    pub(crate) fn of(path: &Path, format: Format) -> Option<Companions> {
        (format == Format::Gltf).then(|| Companions {
            stem: crate::files::names::file_stem(path),
        })
    }

    /// The buffer's file: `STEM.bin`.
    pub(crate) fn bin(&self) -> String {
        format!("{}.bin", self.stem)
    }

    /// The copy of image `name` (`front`, `page_0001`, `front_cover`): `STEM_name.png` (or
    /// `.jpg`).
    pub(crate) fn image(&self, name: &str, image: &Image) -> String {
        format!("{}_{name}.{}", self.stem, image.extension)
    }
}

/// An image copied beside a `.gltf`: its file name, and the image.
pub(crate) type ImageCopy<'a> = (String, &'a Image);

/// Refuses an asset of `bytes` (all its files together) over [`limits::GLTF_MAX_BYTES`].
pub(crate) fn check_size(format: Format, bytes: u64) -> Result<()> {
    if bytes > limits::GLTF_MAX_BYTES {
        return Err(Error::TooLarge {
            format: format.name(),
            bytes,
            limit: limits::GLTF_MAX_BYTES,
        });
    }
    Ok(())
}

/// The files an asset at `path` writes as `format`, in the order they are put in place:
/// a `.gltf`'s buffer and its image `copies` before it.
pub(crate) fn destinations(path: &Path, format: Format, copies: &[String]) -> Vec<PathBuf> {
    let mut files = Vec::new();
    if let Some(c) = Companions::of(path, format) {
        files.push(path.with_file_name(c.bin()));
        files.extend(copies.iter().map(|name| path.with_file_name(name)));
    }
    files.push(path.to_owned());
    files
}

/// The length of the asset of `json` and `buffer` as a `.glb`.
pub(crate) fn glb_len(json: &[u8], buffer: &impl Buffer) -> u64 {
    glb::len(json.len() as u64, buffer.plan().len())
}

/// Writes the asset as a `.glb` into `w`, refused over the size limit; returns its length.
pub(crate) fn write_glb(
    w: &mut impl Write,
    json: &[u8],
    buffer: &impl Buffer,
    control: &Control,
) -> Result<u64> {
    let len = glb_len(json, buffer);
    check_size(Format::Glb, len)?;
    glb::write(json, buffer, w, control).map_err(|e| io_error_at(None, e))?;
    Ok(len)
}

/// Writes the asset to `path` as `format`: a `.glb`, or the `.gltf` with its buffer in
/// `STEM.bin` and the images `copies` beside it, refused over the size limit (all files
/// together), every file put in place together. Returns the bytes written and the files.
pub(crate) fn write_files(
    path: &Path,
    format: Format,
    json: &[u8],
    buffer: &impl Buffer,
    copies: &[ImageCopy],
    control: &Control,
) -> Result<(u64, Vec<PathBuf>)> {
    let mut staging = Staging::default();
    let mut bytes = 0;
    match Companions::of(path, format) {
        Some(companions) => {
            let copied: u64 = copies.iter().map(|(_, i)| i.bytes.len() as u64).sum();
            check_size(format, json.len() as u64 + buffer.plan().len() + copied)?;
            bytes += staging.write(&path.with_file_name(companions.bin()), |w| {
                write_bin(buffer, w, control)
            })?;
            for (name, image) in copies {
                bytes += staging.write(&path.with_file_name(name), |w| w.write_all(&image.bytes))?;
            }
            bytes += staging.write(path, |w| w.write_all(json))?;
        }
        None => {
            check_size(format, glb_len(json, buffer))?;
            bytes += staging.write(path, |w| glb::write(json, buffer, w, control))?;
        }
    }
    control.check().map_err(|e| io_error(path, e))?;
    Ok((bytes, staging.commit()?))
}
