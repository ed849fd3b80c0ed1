//! Writers: animated glTF 2.0 (`.glb`, `.gltf` + `.bin`) and OBJ sequences.
//!
//! Every writer streams frames from an [`Animation`](crate::Animation), so memory does not grow with the number
//! of frames, and writes each file under a temporary name in the destination folder, renaming
//! it into place only once everything is written: a failed export leaves whatever was there
//! before untouched.

mod atomic;
pub(crate) use atomic::Staging;
mod cache;
mod frames;
pub(crate) mod gltf;
pub(crate) mod images;
pub(crate) mod obj;
mod stream;

use crate::sample::FrameMetrics;
use crate::{Error, Options, Result};
use glam::Vec3;
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};

/// An output format.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Format {
    /// Binary glTF: one `.glb` file.
    Glb,
    /// glTF JSON: a `.gltf` file and a `.bin` file beside it.
    Gltf,
    /// An OBJ sequence: `NAME_0001.obj` … with one `NAME.mtl` and a `NAME.json` sidecar.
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

    /// Whether the format plays the frames itself (glTF's animation), so that interpolation
    /// applies.
    #[must_use]
    pub fn plays(self) -> bool {
        matches!(self, Format::Glb | Format::Gltf)
    }
}

/// How playback blends between sampled frames.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Interpolation {
    /// Blend linearly between neighbouring frames (glTF `LINEAR`).
    #[default]
    Linear,
    /// Hold each frame until the next (glTF `STEP`).
    Step,
}

/// Where the book lies in the output's coordinates (Y-up, right-handed, metres).
///
/// The page frame has x away from the binding, y along the binding, z out of the page.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Orientation {
    /// On the ground (the XZ plane), page facing +Y, binding along the Z axis, the page
    /// starting on +X and landing on −X: page (x, y, z) → (x, z, −y).
    #[default]
    Flat,
    /// On a reading stand: page in the XY plane facing +Z, binding along the Y axis:
    /// page (x, y, z) → (x, y, z).
    Upright,
}

impl Orientation {
    /// Maps a page-frame point or normal into output coordinates.
    #[inline]
    #[must_use]
    pub fn map(self, v: Vec3) -> Vec3 {
        match self {
            Orientation::Flat => Vec3::new(v.x, v.z, -v.y),
            Orientation::Upright => v,
        }
    }

    /// The short name: `flat` or `upright`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Orientation::Flat => "flat",
            Orientation::Upright => "upright",
        }
    }
}

/// What an export wrote.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// The format written.
    pub format: Format,
    /// Frames written.
    pub frames: usize,
    /// Vertices of the two-sided mesh (the same in every frame).
    pub vertices: usize,
    /// Triangles of the two-sided mesh.
    pub triangles: usize,
    /// Bytes written, all files together.
    pub bytes: u64,
    /// The files written, in the order they were put in place.
    pub files: Vec<PathBuf>,
    /// The worst metrics over all frames, measured on the positions as written.
    pub metrics: FrameMetrics,
}

/// Hooks into a running export: progress reports and cancellation.
#[derive(Clone, Copy, Default)]
pub struct Control<'a> {
    /// Called as the export goes, with (work done, total work), in frames. Default: none.
    pub progress: Option<&'a (dyn Fn(u64, u64) + Sync)>,
    /// Once this is true, the export stops before its next frame, removes its temporary files
    /// and returns [`Error::Cancelled`]. Default: none.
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
    if e.get_ref().is_some_and(|inner| inner.is::<CancelledMarker>()) {
        Error::Cancelled
    } else {
        Error::io(path, e)
    }
}

impl Summary {
    /// The summary of an export of `source`'s frames, with the worst of their metrics.
    pub(crate) fn new(
        format: Format,
        source: &frames::Source,
        bytes: u64,
        files: Vec<PathBuf>,
        metrics: &[FrameMetrics],
    ) -> Summary {
        Summary {
            format,
            frames: source.frames(),
            vertices: source.layout.vertex_count(),
            triangles: source.layout.triangle_count(),
            bytes,
            files,
            metrics: metrics
                .iter()
                .copied()
                .reduce(FrameMetrics::worst)
                .expect("at least two frames"),
        }
    }
}

/// Exports the turn described by `options` to `path`, in the format its extension names.
///
/// `.glb` and `.gltf` write one animated glTF asset; `.obj` writes `STEM_0001.obj` … beside
/// `path`, with `STEM.mtl` and `STEM.json`; `.pc2` and `.mdd` write a point cache with a base
/// `STEM.obj`, `STEM.mtl` and `STEM.json`. Nothing is written if the options are invalid, and
/// a failure part-way leaves any earlier file of the same name as it was.
pub fn export(path: impl AsRef<Path>, options: &Options) -> Result<Summary> {
    export_with(path, options, &Control::default())
}

/// [`export`] with progress reports and cancellation.
pub fn export_with(path: impl AsRef<Path>, options: &Options, control: &Control) -> Result<Summary> {
    let path = path.as_ref();
    let format = Format::from_path(path)?;
    let page = crate::Page::new(options.size, options.grid)?;
    crate::sample::check_sampling(options.frames, options.fps)?;
    let layout =
        crate::mesh::MeshLayout::new(page, options.orientation, options.direction, options.thickness);
    let (bytes, limit) = match format {
        Format::Glb | Format::Gltf => (
            gltf::estimated_bytes(&layout, options.frames),
            crate::limits::GLTF_MAX_BYTES,
        ),
        Format::Obj => (
            obj::estimated_bytes(&layout, options.frames),
            crate::limits::OBJ_MAX_BYTES,
        ),
        Format::Pc2 | Format::Mdd => (
            cache::cache_bytes(format, &layout, options.frames),
            crate::limits::OBJ_MAX_BYTES,
        ),
    };
    if bytes > limit {
        return Err(Error::TooLarge {
            format: format.name(),
            bytes,
            limit,
        });
    }
    let dir = destination_dir(path)?;
    let animation = options.animation()?;
    match format {
        Format::Glb => gltf::export_glb(path, &animation, options, control),
        Format::Gltf => gltf::export_gltf(path, &animation, options, control),
        Format::Obj => obj::export(path, &dir, &animation, options, control),
        Format::Pc2 | Format::Mdd => cache::export(format, path, &animation, options, control),
    }
}

/// Writes the turn described by `options` as a `.glb` into `writer` (no files involved).
///
/// [`Summary::files`] is empty.
pub fn write_glb(writer: &mut (impl Write + Send), options: &Options) -> Result<Summary> {
    let animation = options.animation()?;
    gltf::write_glb(writer, &animation, options)
}

/// The folder an output goes to, after checking that it exists, that a file can be created
/// in it, and that `path` is not itself a folder; before any work is done.
pub(crate) fn destination_dir(path: &Path) -> Result<PathBuf> {
    refuse_folder(path)?;
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_owned(),
        _ => PathBuf::from("."),
    };
    match std::fs::metadata(&dir) {
        Ok(m) if m.is_dir() => {}
        Ok(_) => {
            return Err(Error::OutputFolder {
                path: dir,
                reason: "is not a folder".into(),
            });
        }
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            return Err(Error::OutputFolder {
                path: dir,
                reason: "does not exist".into(),
            });
        }
        Err(e) => return Err(Error::io(&dir, e)),
    }
    // An unnamed file that vanishes on close: proves the folder is writable.
    if let Err(e) = tempfile::tempfile_in(&dir) {
        return Err(Error::OutputFolder {
            path: dir,
            reason: format!("is not writable: {e}"),
        });
    }
    Ok(dir)
}

/// Refuses an output file name that is an existing folder.
fn refuse_folder(path: &Path) -> Result<()> {
    if path.is_dir() {
        return Err(Error::InvalidOption {
            option: "output",
            message: format!("{} is a folder, not a file", path.display()),
        });
    }
    Ok(())
}

/// `stem` of an output path, as a UTF-8 string where possible.
fn file_stem(path: &Path) -> String {
    path.file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "page".into())
}

/// Zero-padded 1-based frame labels: at least four digits, more when there are more frames.
fn frame_label(index: usize, frames: usize) -> String {
    let width = frames.to_string().len().max(4);
    format!("{:0width$}", index + 1)
}

/// Little-endian bytes of `f32` triples, appended to `out`.
fn put_vec3s(out: &mut Vec<u8>, values: impl Iterator<Item = Vec3>) {
    for v in values {
        for c in v.to_array() {
            out.extend_from_slice(&c.to_le_bytes());
        }
    }
}

/// Writes `f32` triples as little-endian bytes, straight from memory where the machine is
/// little-endian.
fn write_vec3s(w: &mut (dyn Write + Send), values: &[Vec3]) -> io::Result<()> {
    if cfg!(target_endian = "little") {
        w.write_all(bytemuck::cast_slice(values))
    } else {
        let mut bytes = Vec::with_capacity(12 * values.len());
        put_vec3s(&mut bytes, values.iter().copied());
        w.write_all(&bytes)
    }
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
    fn frame_labels_pad_to_four_digits_or_more() {
        assert_eq!(frame_label(0, 31), "0001");
        assert_eq!(frame_label(9999, 10_000), "10000");
        assert_eq!(frame_label(41, 10_000), "00042");
    }

    #[test]
    fn flat_orientation_is_a_rotation() {
        let (x, y, z) = (Vec3::X, Vec3::Y, Vec3::Z);
        let m = |v| Orientation::Flat.map(v);
        assert_eq!(m(x).cross(m(y)), m(z)); // right-handed stays right-handed
        assert_eq!(m(z), Vec3::Y); // the page faces up
    }
}
