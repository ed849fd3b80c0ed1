//! Point caches for DCC tools: `.pc2` and `.mdd`, each with a base `STEM.obj` (frame 0, with
//! its `STEM.mtl`) whose vertex order the cache follows, and the `STEM.json` sidecar.
//!
//! - PC2 (3ds Max's Point Cache, Blender's Mesh Cache modifier), little-endian: the 12 bytes
//!   `POINTCACHE2\0`, `i32` version (1), `i32` point count, `f32` start frame (0), `f32`
//!   sample rate (1: a sample every frame), `i32` sample count, then every sample's points as
//!   `f32` x, y, z, frame after frame.
//! - MDD (LightWave's format, read by Blender, Maya plug-ins and 3ds Max), big-endian: `i32`
//!   frame count, `i32` point count, one `f32` time in seconds per frame (k / fps), then every
//!   frame's points as `f32` x, y, z.
//!
//! Positions are in the same output coordinates as the OBJ and glTF exports (Y up, metres).

use super::atomic::Staging;
use super::frames::Source;
use super::images::Image;
use super::memory::{Needs, Plan};
use super::obj::{ObjText, TextPlan, companion_paths, stage_companions};
use super::{Control, Format, Summary, file_stem, io_error, stream};
use crate::mesh::MeshSize;
use crate::sample::Animation;
use crate::{Options, Result};
use std::io;
use std::path::Path;
use std::sync::atomic::AtomicU64;

/// The exact size of a cache file.
pub(crate) fn cache_bytes(format: Format, size: &MeshSize, frames: usize) -> u64 {
    let body = 12 * size.vertices as u64 * frames as u64;
    match format {
        Format::Mdd => 8 + 4 * frames as u64 + body,
        _ => 32 + body,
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
    let mut out = Vec::new();
    match format {
        Format::Mdd => {
            out.extend_from_slice(&frames.to_be_bytes());
            out.extend_from_slice(&points.to_be_bytes());
            for f in source.animation.frames() {
                out.extend_from_slice(&(f.time as f32).to_be_bytes());
            }
        }
        _ => {
            out.extend_from_slice(b"POINTCACHE2\0");
            out.extend_from_slice(&1i32.to_le_bytes());
            out.extend_from_slice(&points.to_le_bytes());
            out.extend_from_slice(&0f32.to_le_bytes());
            out.extend_from_slice(&1f32.to_le_bytes());
            out.extend_from_slice(&frames.to_le_bytes());
        }
    }
    out
}

/// Exports a `.pc2` or `.mdd` cache to `path`, with its base OBJ, material and sidecar.
pub(crate) fn export(
    format: Format,
    path: &Path,
    animation: &Animation,
    options: &Options,
    images: &[Image],
    plan: Plan,
    control: &Control,
) -> Result<Summary> {
    let source = Source::new(animation, options);
    let frames = source.frames();
    let stem = file_stem(path);
    let base_name = format!("{stem}.obj");
    let base_path = path.with_file_name(&base_name);
    super::check_destinations(
        [path, base_path.as_path()]
            .into_iter()
            .chain(companion_paths(path, images).iter().map(|p| p.as_path())),
    )?;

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
