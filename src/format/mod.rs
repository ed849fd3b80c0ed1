//! What the writers and the inspector agree on: the formats, the point caches' headers, the
//! sidecar's layout, the names of a glTF asset's objects ([`names`]) and the paper's colours
//! ([`palette`]).
//!
//! - PC2 (3ds Max's Point Cache, Blender's Mesh Cache modifier), little-endian: the 12 bytes
//!   [`PC2_MAGIC`], `i32` version (1), `i32` point count, `f32` start frame, `f32` sample
//!   rate (frames between samples), `i32` sample count, then every sample's points as `f32`
//!   x, y, z, frame after frame.
//! - MDD (LightWave's format, read by Blender, Maya plug-ins and 3ds Max), big-endian: `i32`
//!   frame count, `i32` point count, one `f32` time in seconds per frame, then every frame's
//!   points as `f32` x, y, z.

pub(crate) mod names;
pub(crate) mod palette;
pub(crate) mod sidecar;

pub(crate) use palette::part_color;

use crate::{Error, Result};
use serde::Serialize;
use std::path::Path;

/// A file format: what export writes and inspect reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
#[non_exhaustive]
pub enum Format {
    /// Binary glTF: one `.glb` file.
    Glb,
    /// glTF JSON: a `.gltf` file and a `.bin` file beside it.
    Gltf,
    /// An OBJ sequence: `NAME_0001.obj` … with one `NAME.mtl` and a `NAME.json` sidecar (or a
    /// single OBJ file, when inspected).
    Obj,
    /// A PC2 point cache (`NAME.pc2`) with its base `NAME.obj`.
    Pc2,
    /// An MDD point cache (`NAME.mdd`) with its base `NAME.obj`.
    Mdd,
}

impl Format {
    /// The format named by `path`'s extension (case-insensitive).
    pub fn from_path(path: &Path) -> Result<Format> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("glb") => Ok(Format::Glb),
            Some("gltf") => Ok(Format::Gltf),
            Some("obj") => Ok(Format::Obj),
            Some("pc2") => Ok(Format::Pc2),
            Some("mdd") => Ok(Format::Mdd),
            _ => Err(Error::UnknownFormat {
                path: path.to_owned(),
            }),
        }
    }

    /// The format's short name: `glb`, `gltf`, `obj`, `pc2` or `mdd`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Format::Glb => "glb",
            Format::Gltf => "gltf",
            Format::Obj => "obj",
            Format::Pc2 => "pc2",
            Format::Mdd => "mdd",
        }
    }

    /// What the format is, in a few words: `binary glTF`, `PC2 point cache`, ….
    #[must_use]
    pub fn describe(self) -> &'static str {
        match self {
            Format::Glb => "binary glTF",
            Format::Gltf => "glTF JSON",
            Format::Obj => "OBJ",
            Format::Pc2 => "PC2 point cache",
            Format::Mdd => "MDD point cache",
        }
    }

    /// Whether the format plays the frames itself (glTF's animation), so that interpolation
    /// applies.
    #[must_use]
    pub fn plays(self) -> bool {
        matches!(self, Format::Glb | Format::Gltf)
    }
}

/// The first 12 bytes of a PC2 file.
pub(crate) const PC2_MAGIC: &[u8; 12] = b"POINTCACHE2\0";
/// The PC2 version written and read.
pub(crate) const PC2_VERSION: i32 = 1;
/// PC2 header: magic, version, points, start frame, sample rate, samples.
pub(crate) const PC2_HEADER_BYTES: u64 = 32;
/// MDD header before the times: frames, points.
pub(crate) const MDD_HEADER_BYTES: u64 = 8;

/// A PC2 header for `samples` samples of `points` points, one sample every frame from frame 0.
pub(crate) fn pc2_header(points: i32, samples: i32) -> Vec<u8> {
    let mut out = Vec::with_capacity(PC2_HEADER_BYTES as usize);
    out.extend_from_slice(PC2_MAGIC);
    out.extend_from_slice(&PC2_VERSION.to_le_bytes());
    out.extend_from_slice(&points.to_le_bytes());
    out.extend_from_slice(&0f32.to_le_bytes());
    out.extend_from_slice(&1f32.to_le_bytes());
    out.extend_from_slice(&samples.to_le_bytes());
    out
}

/// An MDD header for frames at `times` (seconds) of `points` points.
pub(crate) fn mdd_header(points: i32, times: impl ExactSizeIterator<Item = f32>) -> Vec<u8> {
    let frames = times.len() as i32;
    let mut out = Vec::with_capacity(MDD_HEADER_BYTES as usize + 4 * times.len());
    out.extend_from_slice(&frames.to_be_bytes());
    out.extend_from_slice(&points.to_be_bytes());
    for t in times {
        out.extend_from_slice(&t.to_be_bytes());
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn format_comes_from_the_extension() {
        assert_eq!(Format::from_path(Path::new("a/b.GLB")).unwrap(), Format::Glb);
        assert_eq!(Format::from_path(Path::new("b.gltf")).unwrap(), Format::Gltf);
        assert_eq!(Format::from_path(Path::new("b.obj")).unwrap(), Format::Obj);
        assert_eq!(Format::from_path(Path::new("b.PC2")).unwrap(), Format::Pc2);
        assert_eq!(Format::from_path(Path::new("b.mdd")).unwrap(), Format::Mdd);
        assert!(Format::from_path(Path::new("b.fbx")).is_err());
        assert!(Format::from_path(Path::new("glb")).is_err());
    }

    #[test]
    fn headers_have_their_declared_lengths() {
        assert_eq!(pc2_header(3, 2).len() as u64, PC2_HEADER_BYTES);
        let times = [0.0f32, 0.5, 1.0];
        assert_eq!(
            mdd_header(3, times.into_iter()).len() as u64,
            MDD_HEADER_BYTES + 4 * times.len() as u64
        );
    }
}
