//! glTF 2.0 writer: one mesh with one morph target per frame, and an animation on the node's
//! `weights` that plays them.
//!
//! The mesh has one primitive per part of the page (front, back, and the rim of a thick page),
//! each with its own material, all sharing the same vertex attributes and morph targets. The
//! base shape is frame 0 (the flat page where the turn starts). Target k holds frame k's
//! POSITION and NORMAL deltas from that base, each in its own buffer view. The animation has
//! one keyframe per frame, at k / fps, whose weights are 1 for target k and 0 for the rest, so
//! playback at exactly that time shows frame k.
//!
//! The file is streamed in two passes over the frames: the first finds every POSITION
//! accessor's exact bounds (glTF requires them before the data, in the JSON) and the
//! metrics, the second writes the bytes. Frames are computed, not stored, so memory stays
//! flat however long the animation, and batched within the memory budget (see
//! [`super::memory`]). Every long loop checks for cancellation between frames or pieces.
//!
//! The rooms: [`plan`] lays out the binary buffer once; [`json`] builds the JSON from that
//! plan, [`bin`] writes the buffer by it, [`glb`] wraps both in a GLB container; this file
//! runs the first pass and puts the files in place.

mod bin;
mod glb;
mod json;
// Not yet wired into the writer: `--compress` will be.
#[allow(dead_code)]
mod meshopt;
mod plan;
mod weights;

use super::atomic::Staging;
use super::frames::{Source, sidecar};
use super::images::Image;
use super::memory::{Needs, Plan};
use super::{Control, Scene, Summary, file_stem, frame_label, io_error, io_error_at, stream};
use crate::mesh::MeshSize;
use crate::sample::{FrameBuf, FrameMetrics};
use crate::{Error, Format, Result, limits};
use glam::Vec3;
use json::{Bounds, Companions, Described, MeshExtras};
use plan::{BufferPlan, WeightBytes};
use std::io::{self, Write};
use std::path::Path;
use std::sync::atomic::AtomicU64;
use weights::SparseWeights;

/// The largest `f32` that is not later than `seconds` (≥ 0).
///
/// Keyframe times are stored as `f32`. Rounded to nearest, time k / fps often lands a hair
/// after the exact instant, and a player asked for exactly k / fps would then still show frame
/// k − 1 under STEP interpolation. Rounded down, the key is never late.
fn key_time(seconds: f64) -> f32 {
    let t = seconds as f32;
    if f64::from(t) > seconds {
        f32::from_bits(t.to_bits() - 1)
    } else {
        t
    }
}

/// Each frame adds two accessors, two buffer views, a name and a row of extras to the JSON.
const JSON_PER_FRAME: u64 = 2048;

/// An upper bound on the size of the whole asset (JSON and binary, images aside), cheap
/// enough to check before any work is done.
pub(crate) fn estimated_bytes(size: &MeshSize, frames: usize) -> u64 {
    // At most eleven non-zero weights a key (see `weights`), 32-bit indices.
    let entries = 11 * frames as u64;
    let weights = WeightBytes {
        indices: 4 * entries,
        values: 4 * entries,
    };
    let bin = BufferPlan::new(size, frames, weights, &[]).len();
    glb::len((64 << 10) + JSON_PER_FRAME * frames as u64, bin)
}

/// The memory a glTF export of `size` needs, beyond [`Needs::common`]: the base frame (24
/// bytes a vertex), the UVs while they are written (12), the JSON (its objects and its text,
/// twice [`JSON_PER_FRAME`] a frame); and per frame in flight its sample (24 bytes a grid
/// vertex) and its target's deltas (24 bytes a vertex).
pub(crate) fn needs(size: &MeshSize, frames: usize) -> Needs {
    let verts = size.vertices as u64;
    Needs {
        fixed: 36 * verts + 2 * JSON_PER_FRAME * frames as u64,
        per_frame: 24 * size.grid_vertices as u64 + 24 * verts,
    }
}

/// The asset planned: JSON and binary layout, ready to write.
pub(crate) struct Prepared<'a> {
    source: Source<'a>,
    images: &'a [Image],
    json: Vec<u8>,
    /// The binary buffer's layout.
    plan: BufferPlan,
    /// Frame 0: the base shape, positions then normals.
    base: (Vec<Vec3>, Vec<Vec3>),
    /// Every frame's metrics.
    metrics: Vec<FrameMetrics>,
    /// What playback shows, against the exact turn.
    playback: crate::playback::PlaybackError,
    /// The animation's weights.
    weights: SparseWeights,
    /// How frames are batched.
    batches: Plan,
}

/// What the first pass over the frames finds.
struct FirstPass {
    /// Frame 0: the base shape, positions then normals.
    base: (Vec<Vec3>, Vec<Vec3>),
    /// Every frame's metrics.
    metrics: Vec<FrameMetrics>,
    /// The exact bounds of every target's POSITION deltas.
    target_bounds: Vec<Bounds>,
}

/// The first pass: the base shape, exact bounds of every target's POSITION deltas, and the
/// metrics.
fn first_pass(source: &Source, batches: Plan, control: &Control) -> Result<FirstPass> {
    let frames = source.frames();
    let base = {
        let mut s = source.scratch();
        source.frame(0, &mut s);
        (s.positions, s.normals)
    };
    let (work, done) = (2 * frames as u64, AtomicU64::new(0));
    let (mut metrics, mut target_bounds) = (Vec::with_capacity(frames), Vec::with_capacity(frames));
    stream::ordered(
        frames,
        batches,
        FrameBuf::default,
        |frame, k| {
            control.check()?;
            let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
            let metrics = source.frame_with(k, frame, |i, p, _| {
                let d = p - base.0[i];
                lo = lo.min(d);
                hi = hi.max(d);
            });
            Ok((metrics, (lo.to_array().to_vec(), hi.to_array().to_vec())))
        },
        |_, (m, bounds): (FrameMetrics, Bounds)| {
            control.tick(&done, work)?;
            metrics.push(m);
            target_bounds.push(bounds);
            Ok(())
        },
    )
    // Only a cancellation stops this pass: it computes frames and touches no file.
    .map_err(|e: io::Error| io_error_at(None, e))?;
    Ok(FirstPass {
        base,
        metrics,
        target_bounds,
    })
}

/// Per-component bounds of `values`.
fn bounds_of(values: &[Vec3]) -> Bounds {
    let lo = values.iter().fold(Vec3::splat(f32::INFINITY), |a, v| a.min(*v));
    let hi = values
        .iter()
        .fold(Vec3::splat(f32::NEG_INFINITY), |a, v| a.max(*v));
    (lo.to_array().to_vec(), hi.to_array().to_vec())
}

/// Plans the asset: runs the first pass over the frames, lays out the buffer and builds the
/// JSON.
fn prepare<'a>(scene: &'a Scene, companions: Option<&Companions>, control: &Control) -> Result<Prepared<'a>> {
    let (source, images, batches) = (scene.source(), &scene.images[..], scene.batches);
    let (animation, options) = (&scene.animation, scene.options);
    let frames = source.frames();
    let pass = first_pass(&source, batches, control)?;
    let embedded: Vec<u64> = match companions {
        None => images.iter().map(|i| i.bytes.len() as u64).collect(),
        Some(_) => Vec::new(),
    };
    let times: Vec<f64> = animation
        .frames()
        .iter()
        .map(|f| f64::from(key_time(f.time)))
        .collect();
    let weights = SparseWeights::new(&times, options.interpolation);
    let weight_bytes = WeightBytes {
        indices: weights.index_bytes(),
        values: weights.value_bytes(),
    };
    let plan = BufferPlan::new(&source.layout.size(), frames, weight_bytes, &embedded);
    let playback = options.playback_error(animation);
    let described = Described {
        base_bounds: bounds_of(&pass.base.0),
        // The first key is the base shape: it has no target.
        target_bounds: pass.target_bounds.into_iter().skip(1).collect(),
        weights: &weights,
        images,
        companions,
        last_time: key_time(animation.frames().last().expect("frames").time),
        interpolation: options.interpolation,
        extras: MeshExtras {
            target_names: (1..frames)
                .map(|k| format!("key_{}", frame_label(k, frames)))
                .collect(),
            pagecurl: sidecar(&source, &pass.metrics, None, Some(&playback)),
        },
    };
    let json = json::to_bytes(&plan, described);
    Ok(Prepared {
        source,
        images,
        json,
        plan,
        base: pass.base,
        metrics: pass.metrics,
        playback,
        weights,
        batches,
    })
}

impl Prepared<'_> {
    /// The summary of this asset written as `format`: `bytes` in `files`.
    fn summary(&self, format: Format, bytes: u64, files: Vec<std::path::PathBuf>) -> Summary {
        let mut summary = Summary::new(format, &self.source, bytes, files, &self.metrics);
        summary.playback = Some(self.playback);
        summary
    }

    fn check_size(&self, format: Format, total: u64) -> Result<()> {
        if total > limits::GLTF_MAX_BYTES {
            return Err(Error::TooLarge {
                format: format.name(),
                bytes: total,
                limit: limits::GLTF_MAX_BYTES,
            });
        }
        Ok(())
    }
}

/// Writes a `.glb` into `w`.
pub(crate) fn write_glb(w: &mut impl Write, scene: &Scene) -> Result<Summary> {
    let control = Control::default();
    let prepared = prepare(scene, None, &control)?;
    let total = prepared.glb_len();
    prepared.check_size(Format::Glb, total)?;
    prepared
        .write_glb(w, &control)
        .map_err(|e| io_error_at(None, e))?;
    Ok(prepared.summary(Format::Glb, total, Vec::new()))
}

/// Exports a `.glb` file to `path`.
pub(crate) fn export_glb(path: &Path, scene: &Scene, control: &Control) -> Result<Summary> {
    super::check_destinations([path])?;
    let prepared = prepare(scene, None, control)?;
    prepared.check_size(Format::Glb, prepared.glb_len())?;
    let mut staging = Staging::default();
    let bytes = staging.write(path, |w| prepared.write_glb(w, control))?;
    control.check().map_err(|e| io_error(path, e))?;
    let files = staging.commit()?;
    Ok(prepared.summary(Format::Glb, bytes, files))
}

/// Exports a `.gltf` file to `path`, its buffer to `STEM.bin` beside it, and any printed
/// images as `STEM_front.png` (or `.jpg`) and `STEM_back.png`.
pub(crate) fn export_gltf(path: &Path, scene: &Scene, control: &Control) -> Result<Summary> {
    let stem = file_stem(path);
    let companions = Companions {
        bin: format!("{stem}.bin"),
        stem,
    };
    let bin_path = path.with_file_name(&companions.bin);
    let image_paths: Vec<_> = (scene.images.iter())
        .map(|i| path.with_file_name(i.file_name(&companions.stem)))
        .collect();
    super::check_destinations(
        [bin_path.as_path()]
            .into_iter()
            .chain(image_paths.iter().map(|p| p.as_path()))
            .chain([path]),
    )?;
    let prepared = prepare(scene, Some(&companions), control)?;
    let image_bytes: u64 = prepared.images.iter().map(|i| i.bytes.len() as u64).sum();
    prepared.check_size(
        Format::Gltf,
        prepared.json.len() as u64 + prepared.plan.len() + image_bytes,
    )?;
    let mut staging = Staging::default();
    let mut bytes = staging.write(&bin_path, |w| prepared.write_bin(w, control))?;
    for (image, image_path) in prepared.images.iter().zip(&image_paths) {
        bytes += staging.write(image_path, |w| w.write_all(&image.bytes))?;
    }
    bytes += staging.write(path, |w| w.write_all(&prepared.json))?;
    control.check().map_err(|e| io_error(path, e))?;
    let files = staging.commit()?;
    Ok(prepared.summary(Format::Gltf, bytes, files))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_times_are_never_late() {
        for fps in [24.0, 29.97, 30.0, 60.0, 1000.0] {
            for k in 0..400 {
                let exact = k as f64 / fps;
                let t = key_time(exact);
                assert!(f64::from(t) <= exact, "{k}/{fps}");
                assert!(
                    f64::from(f32::from_bits(t.to_bits() + 1)) > exact,
                    "{k}/{fps}: not the closest"
                );
            }
        }
        assert_eq!(key_time(0.0), 0.0);
    }
}
