//! Point caches for DCC tools: `.pc2` and `.mdd`, each with a base `STEM.obj` (frame 0, with
//! its `STEM.mtl`) whose vertex order the cache follows, and the `STEM.json` sidecar.
//! The headers are laid out in [`crate::format`].
//!
//! Positions are in the same output coordinates as the OBJ and glTF exports (Y up, metres).

use super::frames::Source;
use super::images::Image;
use super::memory::Needs;
use super::obj::{ObjText, TextPlan, companion_paths, stage_companions};
use super::{Control, Format, Scene, Summary, file_stem, io_error, stream};
use crate::Result;
use crate::files::staging::Staging;
use crate::format;
use crate::model::mesh::MeshSize;
use std::io;
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicU64;

/// The exact size of a cache file.
pub(crate) fn cache_bytes(format: Format, size: &MeshSize, frames: usize) -> u64 {
    let body = 12 * size.vertices as u64 * frames as u64;
    match format {
        Format::Mdd => format::MDD_HEADER_BYTES + 4 * frames as u64 + body,
        _ => format::PC2_HEADER_BYTES + body,
    }
}

/// The memory a point cache of `size` needs, beyond [`Needs::common`]: per frame its sample
/// (24 bytes a grid vertex), its positions and normals (24 bytes a vertex) and its points as
/// written (12 bytes a vertex); and the base OBJ, written as one frame of an OBJ sequence.
pub(crate) fn needs(size: &MeshSize) -> Needs {
    let base = TextPlan::of(size).needs(size);
    let frame = 24 * size.grid_vertices as u64 + 36 * size.vertices as u64;
    Needs {
        fixed: base.fixed + base.per_frame.saturating_sub(frame),
        per_frame: frame,
    }
}

fn header(format: Format, source: &Source) -> Vec<u8> {
    let (points, frames) = (source.layout.vertex_count() as i32, source.frames() as i32);
    match format {
        Format::Mdd => format::mdd_header(points, source.animation.frames().iter().map(|f| f.time as f32)),
        _ => format::pc2_header(points, frames),
    }
}

/// The files a cache at `path` writes: the cache, its base OBJ and [`companion_paths`].
pub(crate) fn destinations(path: &Path, images: &[Image]) -> Vec<PathBuf> {
    let base = path.with_file_name(format!("{}.obj", file_stem(path)));
    let mut files = vec![path.to_owned(), base];
    files.extend(companion_paths(path, images));
    files
}

/// Exports a `.pc2` or `.mdd` cache to `path`, with its base OBJ, material and sidecar.
pub(crate) fn export(format: Format, path: &Path, scene: &Scene, control: &Control) -> Result<Summary> {
    let (source, images, plan) = (scene.source(), &scene.images[..], scene.batches);
    let frames = source.frames();
    let stem = file_stem(path);
    let base_name = format!("{stem}.obj");
    let base_path = path.with_file_name(&base_name);

    let mut staging = Staging::default();
    let mut metrics = Vec::with_capacity(frames);
    let done = AtomicU64::new(0);
    let big_endian = format == Format::Mdd;
    let mut bytes = staging.write(path, |w| {
        w.write_all(&header(format, &source))?;
        stream::ordered(
            frames,
            plan,
            || source.scratch(),
            |s, k| {
                control.check()?;
                let m = source.frame(k, s);
                let mut out = Vec::with_capacity(12 * s.positions.len());
                for v in &s.positions {
                    for c in v.to_array() {
                        out.extend_from_slice(&if big_endian {
                            c.to_be_bytes()
                        } else {
                            c.to_le_bytes()
                        });
                    }
                }
                Ok::<_, io::Error>((m, out))
            },
            |_, (m, out)| {
                metrics.push(m);
                control.tick(&done, frames as u64)?;
                w.write_all(&out)
            },
        )
    })?;
    let text = ObjText::new(&source, format!("{stem}.mtl"), control).map_err(|e| io_error(path, e))?;
    bytes += staging.write(&base_path, |w| {
        let (_, base) = text.produce(0, &mut text.scratch());
        text.write(0, base, w, control)
    })?;
    let cache_name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    bytes += stage_companions(
        &mut staging,
        path,
        &source,
        images,
        &metrics,
        vec![cache_name, base_name],
    )?;
    control.check().map_err(|e| io_error(path, e))?;
    let files = staging.commit()?;
    Ok(Summary::new(format, &source, bytes, files, &metrics))
}
