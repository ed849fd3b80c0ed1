//! Writers: animated glTF 2.0 (`.glb`, `.gltf` + `.bin`), OBJ sequences and point caches.
//!
//! Every writer streams frames from an [`Animation`](crate::Animation) in batches sized to
//! fit [`crate::limits::MEMORY_BUDGET`], so memory grows neither with the number of frames
//! nor with the number of cores, and an export that cannot fit is refused before any work is
//! done. Each file is written under a temporary name in the destination folder, and the
//! files of an export are put in place as a set only once all are written: a failed export
//! leaves the earlier set whole, and removes only files an earlier export of its own listed.
//! Output names are checked first: UTF-8, nothing OBJ syntax cannot hold, no file name too
//! long for the file system.

mod cache;
mod frames;
pub(crate) mod gltf;
use crate::files::memory;
pub(crate) mod obj;
mod stream;

pub use crate::files::Control;
pub(crate) use crate::files::names::{
    check_destination_dir, check_output_name, check_outputs, file_stem, frame_label,
};
pub(crate) use crate::files::{images, io_error, io_error_at};
pub use crate::format::Format;
use crate::model::frame::FrameMetrics;
use crate::model::mesh::MeshSize;
use crate::options::Options;
use crate::{Error, Opt, Result};
use std::io::Write;
use std::path::{Path, PathBuf};

/// What an export wrote.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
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
    /// What glTF playback shows between keys, with the file's interpolation, against the
    /// exact turn (see [`Options::playback_error`]); none for formats without playback.
    pub playback: Option<crate::playback::PlaybackError>,
    /// The morph targets of a glTF export: one a key but the first, or fewer on a basis
    /// ([`Summary::basis`]); none for other formats.
    pub targets: Option<usize>,
    /// Whether the glTF export stores its keys on a basis of targets
    /// ([`crate::Targets::Basis`]), each key a mix of them, rather than one target a key.
    pub basis: bool,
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
            playback: None,
            targets: None,
            basis: false,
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
    check_output_name(path, format)?;
    let scene = start(format, options, Some(path), control)?;
    match format {
        Format::Glb | Format::Gltf => gltf::export(path, format, &scene, control),
        Format::Obj => obj::export(path, &scene, control),
        Format::Pc2 | Format::Mdd => cache::export(format, path, &scene, control),
    }
}

/// What an export writes, and the writers read: the turn sampled, the options that shape the
/// file, the printed images and how frames are batched. Built, checked, by [`start`].
pub(crate) struct Scene<'a> {
    /// The turn, sampled and validated.
    pub(crate) animation: crate::Animation,
    /// The options it was sampled from: placement, interpolation, the turn's label.
    pub(crate) options: &'a Options,
    /// The printed images, read and checked.
    pub(crate) images: Vec<images::Image>,
    /// How frames are batched within the memory budget.
    pub(crate) batches: memory::Plan,
    /// The keys' basis of morph targets, for a glTF export that stores them so.
    pub(crate) basis: Option<gltf::basis::Basis>,
}

impl Scene<'_> {
    /// The scene's frames as the exported mesh.
    pub(crate) fn source(&self) -> frames::Source<'_> {
        frames::Source::new(&self.animation, self.options)
    }
}

/// Checks `options` for an export in `format` (into the folder of `path`, for a file) and
/// builds its scene: what can be refused from the counts alone is refused before anything
/// is computed or read.
fn start<'a>(
    format: Format,
    options: &'a Options,
    path: Option<&Path>,
    control: &Control,
) -> Result<Scene<'a>> {
    if options.compress && !format.plays() {
        return Err(Error::option(
            Opt::Compress,
            format!(
                "applies to glTF output only (.glb, .gltf), whose buffer views EXT_meshopt_compression compresses; a .{} export has none",
                format.name()
            ),
        ));
    }
    let page = crate::Page::new(options.size, options.grid)?;
    crate::motion::sample::check_sampling(options.frames, options.fps)?;
    let size = MeshSize::of(&page, options.thickness);
    // Keys placed where the turn needs them are counted once placed; evenly spaced frames
    // before any work.
    let placed = format.plays() && options.places_keys();
    if !placed {
        check_size(format, &size, options.frames, options)?;
        plan_memory(format, &size, options.frames, options, 0)?;
    }
    let cancelled = |e| io_error_at(path, e);
    // The images decide their copies' names (`.png` or `.jpg`), so they are read first; then
    // every name the export writes is checked, before the turn is sampled.
    if let Some(path) = path {
        check_destination_dir(path)?;
    }
    let images = images::load(options.front_image.as_deref(), options.back_image.as_deref())?;
    if let Some(path) = path {
        let files = destinations(format, path, options.frames, &images);
        check_outputs(path, &files, &options.inputs())?;
        control.check().map_err(cancelled)?;
    }
    let mut basis = None;
    let animation = if placed && options.basis_applies() {
        match fit_basis(options, &size, control)? {
            Some((animation, fitted)) => {
                basis = Some(fitted);
                animation
            }
            None => options.keyed_animation_stopping(control.cancel)?,
        }
    } else if placed {
        options.keyed_animation_stopping(control.cancel)?
    } else {
        options.animation()?
    };
    let frames = animation.frames().len();
    if placed {
        check_size(format, &size, frames, options)?;
        plan_memory(format, &size, frames, options, 0)?;
    }
    let batches = plan_memory(format, &size, frames, options, images::bytes(&images))?;
    control.check().map_err(cancelled)?;
    Ok(Scene {
        animation,
        options,
        images,
        batches,
        basis,
    })
}

/// Keys placed closer than the bound and the basis of targets that carries them within it
/// ([`gltf::basis`]), or `None` where there are none (one target a key then).
fn fit_basis(
    options: &Options,
    size: &MeshSize,
    control: &Control,
) -> Result<Option<(crate::Animation, gltf::basis::Basis)>> {
    use gltf::basis::{KEY_SHARE, MOST_KEYS, MOST_VERTEX_KEYS, fit, fits};
    // No more keys than a basis is fitted to: a mesh too big for three of them takes one
    // target a key without placing any.
    let most_keys = MOST_KEYS.min(MOST_VERTEX_KEYS / size.vertices.max(1));
    if most_keys < 3 {
        return Ok(None);
    }
    let Some(animation) = options.basis_animation(control.cancel, KEY_SHARE, most_keys)? else {
        return Ok(None);
    };
    if !fits(animation.frames().len(), size.vertices) {
        return Ok(None);
    }
    let crate::Keys::Fit {
        max_error,
        max_targets,
    } = options.keys
    else {
        return Ok(None);
    };
    let stretch = animation.bound().expect("keys placed for a bound");
    let bound = crate::keying::Bound {
        stretch,
        position: max_error.unwrap_or(crate::keying::Bound::default().position),
    };
    let source = frames::Source::new(&animation, options);
    let fitted = fit(&source, bound, control)?;
    // A basis that needs more targets than allowed leaves the keys to one target each (and
    // so to the refusal that names what the most targets reach).
    Ok(fitted
        .filter(|b| b.targets.len() <= max_targets)
        .map(|b| (animation, b)))
}

/// Every file an export of `format` to `path` writes (`frames` evenly spaced frames, for an
/// OBJ sequence), companions and all.
fn destinations(format: Format, path: &Path, frames: usize, images: &[images::Image]) -> Vec<PathBuf> {
    match format {
        Format::Glb | Format::Gltf => gltf::destinations(path, format, images),
        Format::Obj => obj::destinations(path, frames, images),
        Format::Pc2 | Format::Mdd => cache::destinations(path, images),
    }
}

/// Refuses an output larger than its format (or this tool) allows, before any work is done.
fn check_size(format: Format, size: &MeshSize, frames: usize, options: &Options) -> Result<()> {
    let (bytes, limit) = match format {
        Format::Glb | Format::Gltf => (
            gltf::estimated_bytes(size, frames, options.compress),
            crate::limits::GLTF_MAX_BYTES,
        ),
        Format::Obj => (obj::estimated_bytes(size, frames), crate::limits::OBJ_MAX_BYTES),
        Format::Pc2 | Format::Mdd => (
            cache::cache_bytes(format, size, frames),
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
    Ok(())
}

/// How an export of `size` in `format` batches its frames within
/// [`crate::limits::MEMORY_BUDGET`], or its refusal when it cannot fit (see [`memory`]).
fn plan_memory(
    format: Format,
    size: &MeshSize,
    frames: usize,
    options: &Options,
    image_bytes: u64,
) -> Result<memory::Plan> {
    let common = memory::Needs::common(size, frames, image_bytes);
    let own = match format {
        Format::Glb | Format::Gltf => gltf::needs(size, frames, options.compress),
        Format::Obj => obj::needs(size),
        Format::Pc2 | Format::Mdd => cache::needs(size),
    };
    let needs = common.plus(own.fixed, own.per_frame);
    let budget = crate::limits::MEMORY_BUDGET;
    needs
        .plan(rayon::current_num_threads(), budget)
        .ok_or(Error::MemoryBudget {
            format: format.name(),
            grid: options.grid,
            frames,
            needed: needs.least(),
            budget,
        })
}

/// Writes the turn described by `options` as a `.glb` into `writer` (no files involved).
///
/// [`Summary::files`] is empty.
pub fn write_glb(writer: &mut impl Write, options: &Options) -> Result<Summary> {
    let scene = start(Format::Glb, options, None, &Control::default())?;
    gltf::write_glb(writer, &scene)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::io;

    /// A writer that cannot cross threads (it holds an `Rc`).
    struct Local(std::rc::Rc<std::cell::RefCell<Vec<u8>>>);

    impl Write for Local {
        fn write(&mut self, bytes: &[u8]) -> io::Result<usize> {
            self.0.borrow_mut().extend_from_slice(bytes);
            Ok(bytes.len())
        }

        fn flush(&mut self) -> io::Result<()> {
            Ok(())
        }
    }

    #[test]
    fn write_glb_takes_a_writer_that_stays_on_its_thread_and_writes_the_file_export() {
        let options = Options {
            grid: crate::Grid { cols: 3, rows: 4 },
            frames: 5,
            keys: crate::Keys::Even,
            ..Options::default()
        };
        let bytes = std::rc::Rc::new(std::cell::RefCell::new(Vec::new()));
        let summary = write_glb(&mut Local(bytes.clone()), &options).unwrap();
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("page.glb");
        export(&path, &options).unwrap();
        let file = std::fs::read(&path).unwrap();
        assert!(*bytes.borrow() == file, "write_glb and export differ");
        assert_eq!(summary.bytes, file.len() as u64);
    }
}
