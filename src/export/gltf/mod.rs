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
//! Under `--compress` ([`Options::compress`](crate::Options::compress)) the first pass also
//! packs every frame ([`pack`]): its target's views are compressed there and held until they
//! are written, so there is no second pass; the bounds, the metrics and the playback error
//! are then measured on the positions as decoded.
//!
//! The page is a scene on the glTF layer ([`crate::gltf`]): [`views`] describes its buffer
//! views to the layer's plan; [`json`] builds the JSON on that plan, [`bin`] gives the
//! layer's writer each view's bytes; [`weights`] is the animation's weights output; this file
//! runs the first pass, packs the views under `--compress` and puts the files in place
//! through the layer.

pub(crate) mod basis;
mod bin;
mod json;
mod views;
mod weights;

use super::frames::{Scratch, Source, sidecar};
use super::memory::{Needs, Plan};
use super::{Control, Scene, Summary, io_error_at, stream};
use crate::format::names;
use crate::gltf::json::{Bounds, bounds_of};
use crate::gltf::meshopt;
use crate::gltf::pack::{self, Packer};
use crate::gltf::write::{self as files, Companions};
use crate::model::frame::FrameMetrics;
use crate::model::mesh::{MeshSize, Part};
use crate::{Format, Result};
use glam::Vec3;
use json::{Described, MeshExtras};
use std::io::{self, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicU64;
use views::{Content, Packed, PagePlan};
use weights::{Stored, Weights};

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

/// Each frame adds two or three accessors, a target entry per primitive, a name and a row of
/// extras to the JSON (compressed, at most a buffer view with its extension object too).
const JSON_PER_FRAME: u64 = 2048;

/// An upper bound on the size of the whole asset (JSON and binary, images aside), cheap
/// enough to check before any work is done; compressed, with every view at the most its
/// codec can make of it.
pub(crate) fn estimated_bytes(size: &MeshSize, frames: usize, compress: bool) -> u64 {
    let weights = Stored::at_most(frames);
    let bound = |_, layout: meshopt::Layout| layout.bound();
    let compressed = compress.then_some(&bound as views::CompressedLen);
    let bin = PagePlan::new(size, frames, frames - 1, weights, &[], compressed).len();
    crate::gltf::glb::len((64 << 10) + JSON_PER_FRAME * frames as u64, bin)
}

/// The memory a glTF export of `size` needs, beyond [`Needs::common`]: the base frame (24
/// bytes a vertex), the UVs while they are written (12), the JSON (its objects and its text,
/// twice [`JSON_PER_FRAME`] a frame); and per frame in flight its sample (24 bytes a grid
/// vertex) and its target's deltas (24 bytes a vertex).
///
/// Compressed, also the vertex order and the base as decoded (32 bytes a vertex), the
/// triangles while they are sorted (12 bytes each) and every view's bitstream, held until it
/// is written (each at the most its codec makes of it); and per frame in flight its positions
/// and normals (24 bytes a vertex), their deltas and the words stored (48), the positions as
/// decoded, in the output and in the page frame (36), and the paper and its error (24 bytes a
/// grid vertex); and the targets of one view, gathered before they are packed.
pub(crate) fn needs(size: &MeshSize, frames: usize, compress: bool) -> Needs {
    let verts = size.vertices as u64;
    let json = 2 * JSON_PER_FRAME * frames as u64;
    if !compress {
        return Needs {
            fixed: 36 * verts + json,
            per_frame: 24 * size.grid_vertices as u64 + 24 * verts,
        };
    }
    let weights = Stored::at_most(frames);
    let bound = |_, layout: meshopt::Layout| layout.bound();
    let held = PagePlan::new(size, frames, frames - 1, weights, &[], Some(&bound)).len();
    // The targets of one view, gathered before they are packed.
    let points = views::shared_face(size).unwrap_or(size.vertices);
    let gathered = views::target_bytes(points, size.vertices).max(views::TARGET_VIEW_BYTES);
    Needs {
        fixed: 36 * verts + json + 32 * verts + 12 * size.triangles as u64 + held + gathered,
        per_frame: 48 * size.grid_vertices as u64 + 108 * verts,
    }
}

/// The asset planned: JSON and binary layout, ready to write.
pub(crate) struct Prepared<'a> {
    source: Source<'a>,
    images: &'a [crate::files::images::Image],
    json: Vec<u8>,
    /// The binary buffer's layout.
    plan: PagePlan,
    /// Frame 0: the base shape, positions then normals.
    base: (Vec<Vec3>, Vec<Vec3>),
    /// Every frame's metrics.
    metrics: Vec<FrameMetrics>,
    /// What playback shows, against the exact turn.
    playback: crate::playback::PlaybackError,
    /// The animation's weights.
    weights: Weights,
    /// How frames are batched.
    batches: Plan,
    /// Under `--compress`, every view's bitstream.
    packed: Option<Packed>,
    /// The targets, when the keys are stored on a basis of them (else one a key).
    basis: Option<&'a basis::Basis>,
}

/// What the first pass over the frames finds.
struct FirstPass {
    /// Every frame's metrics (compressed: of the frame as decoded).
    metrics: Vec<FrameMetrics>,
    /// The exact bounds of every target's POSITION deltas (compressed: as decoded); the
    /// first key, the base, has none.
    target_bounds: Vec<Bounds>,
    /// Compressed, each view of targets' first target and bitstream.
    targets: Vec<(usize, meshopt::Compressed)>,
}

/// What the first pass finds of one frame.
struct Pass1Frame {
    metrics: FrameMetrics,
    bounds: Bounds,
    /// Compressed: the target's words as stored (none for the base).
    target: Option<Vec<u8>>,
    /// Compressed: how far the paper as decoded lies from the exact key, at every grid vertex.
    paper_error: Option<Vec<Vec3>>,
}

/// The first pass: the exact bounds of every target's POSITION deltas from `base`, and the
/// metrics; with a packer, every target packed, and `keyed`'s keys moved to where the file
/// as decoded has them.
fn first_pass<F: Fn(f64) -> crate::curl::CurlParams>(
    source: &Source,
    base: &(Vec<Vec3>, Vec<Vec3>),
    batches: Plan,
    control: &Control,
    packer: Option<&Packer>,
    keyed: &mut crate::playback::Keyed<'_, F>,
) -> Result<FirstPass> {
    let frames = source.frames();
    let (work, done) = (2 * frames as u64, AtomicU64::new(0));
    let mut pass = FirstPass {
        metrics: Vec::with_capacity(frames),
        target_bounds: Vec::with_capacity(frames),
        targets: Vec::new(),
    };
    // Compressed, the targets of one view are gathered, then packed together.
    let per_view = packer.map(|p| views::targets_per_view(frames - 1, p.target_bytes(), true));
    let mut gathered: Vec<u8> = Vec::new();
    stream::ordered(
        frames,
        batches,
        || match packer {
            Some(_) => source.scratch(),
            None => Scratch::default(),
        },
        |s: &mut Scratch, k| {
            control.check()?;
            if let Some(packer) = packer {
                source.frame(k, s);
                let params = source.animation.frames()[k].params;
                let key = packer.key(&source.layout, &s.positions, &s.normals, params, k > 0);
                return Ok(Pass1Frame {
                    metrics: key.metrics,
                    bounds: key.bounds,
                    target: key.target,
                    paper_error: Some(key.paper_error),
                });
            }
            let (mut lo, mut hi) = (Vec3::splat(f32::INFINITY), Vec3::splat(f32::NEG_INFINITY));
            let metrics = source.frame_with(k, &mut s.frame, |i, p, _| {
                let d = p - base.0[i];
                lo = lo.min(d);
                hi = hi.max(d);
            });
            Ok(Pass1Frame {
                metrics,
                bounds: (lo.to_array().to_vec(), hi.to_array().to_vec()),
                target: None,
                paper_error: None,
            })
        },
        |k, frame: Pass1Frame| {
            control.tick(&done, work)?;
            pass.metrics.push(frame.metrics);
            if k > 0 {
                pass.target_bounds.push(frame.bounds);
            }
            if let Some(paper_error) = frame.paper_error {
                keyed.shift(k, &paper_error);
            }
            if let (Some(packer), Some(per_view), Some(words)) = (packer, per_view, frame.target) {
                gathered.extend_from_slice(&words);
                // Target k - 1 of the view from `first`.
                let first = (k - 1) / per_view * per_view;
                if k - first == per_view || k == frames - 1 {
                    pass.targets.push((first, packer.targets(&gathered)));
                    gathered.clear();
                }
            }
            Ok(())
        },
    )
    // Only a cancellation stops this pass: it computes frames and touches no file.
    .map_err(|e: io::Error| io_error_at(None, e))?;
    Ok(pass)
}

/// Plans the asset: runs the first pass over the frames, lays out the buffer and builds the
/// JSON.
fn prepare<'a>(scene: &'a Scene, companions: Option<&Companions>, control: &Control) -> Result<Prepared<'a>> {
    let (source, images, batches) = (scene.source(), &scene.images[..], scene.batches);
    let (animation, options) = (&scene.animation, scene.options);
    let frames = source.frames();
    let base = {
        let mut s = source.scratch();
        source.frame(0, &mut s);
        (s.positions, s.normals)
    };
    let embedded: Vec<u64> = match companions {
        None => images.iter().map(|i| i.bytes.len() as u64).collect(),
        Some(_) => Vec::new(),
    };
    let times: Vec<f64> = animation
        .frames()
        .iter()
        .map(|f| f64::from(key_time(f.time)))
        .collect();
    let weights = match &scene.basis {
        Some(b) => Weights::of_keys(&b.weights),
        None => Weights::new(&times, options.interpolation),
    };
    let targets = scene.basis.as_ref().map_or(frames - 1, |b| b.targets.len());
    let size = source.layout.size();
    let shared_face = views::shared_face(&size);
    let packer = options.compress.then(|| {
        let page = animation.page();
        let bound = animation
            .bound()
            .unwrap_or(crate::keying::Bound::default().stretch);
        // A basis's key adds the rounding of every target it weights: the step is finer by
        // the most weight a key puts on the targets (and by SHARE, for the keys' own error).
        let share = match &scene.basis {
            Some(b) => basis::ROUNDING_SHARE / b.most_weight(),
            None => 1.0,
        };
        let mut exponent = pack::position_exponent(page, options.thickness, share * bound);
        if let Some(b) = &scene.basis {
            // Where targets cancel (the page lying on the table), their roundings add up: at
            // most a micrometre in all, so nothing goes below the table.
            exponent = exponent.min(meshopt::step_exponent(1e-6 / b.most_weight()));
        }
        let (packer, packed_base) = Packer::new(&source.layout, shared_face, exponent, &base);
        // Its normals likewise: the sum of a key's target roundings within one step.
        let finer = scene
            .basis
            .as_ref()
            .map_or(0, |b| b.most_weight().log2().ceil() as i32);
        (packer.finer_target_normals(finer), packed_base)
    });
    let (pass, playback) = match (&scene.basis, &packer) {
        // Compressed, the basis's targets packed, and its keys measured as decoded.
        (Some(b), Some((packer, _))) => {
            let per_view = views::targets_per_view(b.targets.len(), packer.target_bytes(), true);
            basis::pack(&source, b, packer, per_view, control)?
        }
        // The basis measured its keys as stored, and their playback.
        (Some(b), None) => (
            FirstPass {
                metrics: b.metrics.clone(),
                target_bounds: b.bounds.clone(),
                targets: Vec::new(),
            },
            b.playback,
        ),
        (None, _) => {
            let mut keyed = options.keyed(animation).stopping_on(control.cancel);
            let pass = first_pass(
                &source,
                &base,
                batches,
                control,
                packer.as_ref().map(|p| &p.0),
                &mut keyed,
            )?;
            (pass, keyed.playback_error(options.interpolation.blend()))
        }
    };
    // Cut short by a cancellation, the figure is of no use.
    control.check().map_err(|e| io_error_at(None, e))?;
    let (packed, base_bounds) = match packer {
        Some((packer, packed_base)) => {
            let bounds = packed_base.bounds.clone();
            let packed = pack_views(&source, &packer, packed_base, &weights, pass.targets);
            (Some(packed), bounds)
        }
        None => (None, bounds_of(base.0.iter().copied())),
    };
    let stored = |content, layout| {
        let c = packed
            .as_ref()
            .and_then(|p| p.get(content))
            .expect("a packed view");
        debug_assert_eq!(c.layout, layout, "{content:?}");
        c.bytes.len() as u64
    };
    let compressed = packed.is_some().then_some(&stored as views::CompressedLen);
    let plan = PagePlan::new(&size, frames, targets, weights.stored(), &embedded, compressed);
    let target_names = match &scene.basis {
        Some(b) => b.names.clone(),
        None => names::target_names(frames - 1, frames),
    };
    let described = Described {
        base_bounds,
        target_bounds: pass.target_bounds,
        weights: &weights,
        images,
        companions,
        last_time: key_time(animation.frames().last().expect("frames").time),
        interpolation: options.interpolation,
        extras: MeshExtras {
            target_names,
            pagecurl: sidecar(&source, &pass.metrics, None, Some(&playback)),
        },
    };
    let json = json::to_bytes(&plan, described);
    Ok(Prepared {
        source,
        images,
        json,
        plan,
        base,
        metrics: pass.metrics,
        playback,
        weights,
        batches,
        packed,
        basis: scene.basis.as_ref(),
    })
}

/// Every view but the targets' (packed in the first pass) packed.
fn pack_views(
    source: &Source,
    packer: &Packer,
    base: pack::PackedBase,
    weights: &Weights,
    targets: Vec<(usize, meshopt::Compressed)>,
) -> Packed {
    let layout = &source.layout;
    let wide = crate::gltf::plan::wide_indices(layout.vertex_count());
    let shared_face = views::shared_face(&layout.size());
    let mut packed: Vec<(Content, meshopt::Compressed)> = (layout.parts().into_iter())
        .map(|part| {
            let first = match (shared_face, part) {
                (Some(g), Part::Back) => g as u32,
                _ => 0,
            };
            let triangles = layout.triangles(part).len();
            (
                Content::Indices { part, triangles },
                packer.triangles(layout, part, first, wide),
            )
        })
        .collect();
    let times: Vec<u8> = (source.animation.frames().iter())
        .flat_map(|f| key_time(f.time).to_le_bytes())
        .collect();
    let index_stride = if weights.wide() { 4 } else { 2 };
    packed.extend([
        (Content::Positions, base.positions),
        (Content::Normals, base.normals),
        (Content::Uvs, packer.uvs(&layout.uvs())),
        (Content::Times, pack::exact(&times, meshopt::Mode::Attributes, 4)),
    ]);
    match weights.stored() {
        Stored::Dense { .. } => packed.push((
            Content::Weights,
            pack::exact(&weights.dense_data(), meshopt::Mode::Attributes, 4),
        )),
        Stored::Sparse { .. } => packed.extend([
            (
                Content::WeightIndices,
                pack::exact(&weights.index_data(), meshopt::Mode::Indices, index_stride),
            ),
            (
                Content::WeightValues,
                pack::exact(&weights.value_data(), meshopt::Mode::Attributes, 4),
            ),
        ]),
    }
    // Each view of targets holds its deltas, POSITION and NORMAL, a target after another.
    let per_target = shared_face.unwrap_or(layout.vertex_count()) + layout.vertex_count();
    packed.extend(targets.into_iter().map(|(first, c)| {
        let count = c.layout.count / per_target;
        (Content::Targets { first, count }, c)
    }));
    Packed(packed)
}

impl Prepared<'_> {
    /// The summary of this asset written as `format`: `bytes` in `files`.
    fn summary(&self, format: Format, bytes: u64, files: Vec<std::path::PathBuf>) -> Summary {
        let mut summary = Summary::new(format, &self.source, bytes, files, &self.metrics);
        summary.playback = Some(self.playback);
        summary.targets = Some(self.plan.targets);
        summary.basis = self.basis.is_some();
        summary
    }

    /// The length of this asset as a `.glb`.
    #[cfg(test)]
    fn glb_len(&self) -> u64 {
        files::glb_len(&self.json, self)
    }

    /// Writes a whole `.glb`: header, JSON chunk, then the BIN chunk streamed frame by frame.
    #[cfg(test)]
    fn write_glb(&self, w: &mut dyn Write, control: &Control) -> io::Result<()> {
        crate::gltf::glb::write(&self.json, self, w, control)
    }
}

/// Writes a `.glb` into `w`.
pub(crate) fn write_glb(w: &mut impl Write, scene: &Scene) -> Result<Summary> {
    let control = Control::default();
    let prepared = prepare(scene, None, &control)?;
    let bytes = files::write_glb(w, &prepared.json, &prepared, &control)?;
    Ok(prepared.summary(Format::Glb, bytes, Vec::new()))
}

/// The files a page's asset at `path` writes as `format`, with `images` printed on it.
pub(crate) fn destinations(
    path: &Path,
    format: Format,
    images: &[crate::files::images::Image],
) -> Vec<PathBuf> {
    let names: Vec<String> = match Companions::of(path, format) {
        Some(c) => images.iter().map(|i| c.image(i.part.name(), i)).collect(),
        None => Vec::new(),
    };
    files::destinations(path, format, &names)
}

/// Exports the page to `path` as `format`: a `.glb`, or a `.gltf` with its buffer in
/// `STEM.bin` and any printed images as `STEM_front.png` (or `.jpg`) and `STEM_back.png`
/// beside it.
pub(crate) fn export(path: &Path, format: Format, scene: &Scene, control: &Control) -> Result<Summary> {
    let companions = Companions::of(path, format);
    let copies: Vec<files::ImageCopy> = match &companions {
        Some(c) => (scene.images.iter())
            .map(|i| (c.image(i.part.name(), i), i))
            .collect(),
        None => Vec::new(),
    };
    let prepared = prepare(scene, companions.as_ref(), control)?;
    let (bytes, written) = files::write_files(path, format, &prepared.json, &prepared, &copies, control)?;
    Ok(prepared.summary(format, bytes, written))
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

    #[test]
    fn the_size_estimate_and_the_memory_held_bound_what_is_written() {
        use crate::Options;
        let cases = [
            Options::default(),
            Options {
                thickness: 0.0,
                grid: crate::Grid { cols: 2, rows: 2 },
                keys: crate::Keys::Even,
                frames: 600,
                ..Options::default()
            },
            Options {
                grid: crate::Grid { cols: 200, rows: 200 },
                keys: crate::Keys::Even,
                frames: 3,
                ..Options::default()
            },
        ];
        for plain in cases {
            for compress in [false, true] {
                let options = Options {
                    compress,
                    ..plain.clone()
                };
                let scene = super::super::start(Format::Glb, &options, None, &Control::default()).unwrap();
                let prepared = prepare(&scene, None, &Control::default()).unwrap();
                let size = prepared.source.layout.size();
                let frames = prepared.source.frames();
                let mut written = Vec::new();
                prepared.write_glb(&mut written, &Control::default()).unwrap();
                let what = format!("{:?} × {frames}, compress {compress}", options.grid);
                assert_eq!(written.len() as u64, prepared.glb_len(), "{what}");
                assert!(
                    written.len() as u64 <= estimated_bytes(&size, frames, compress),
                    "{what}: {} bytes",
                    written.len()
                );
                assert!(
                    prepared.json.len() as u64 <= (64 << 10) + JSON_PER_FRAME * frames as u64,
                    "{what}: {} bytes of JSON",
                    prepared.json.len()
                );
                if compress {
                    // Every bitstream within the bound its memory is counted at.
                    for view in prepared.plan.views() {
                        let layout = view.compressed.expect("every view compressed").layout;
                        assert!(view.bytes <= layout.bound(), "{what}: {view:?}");
                    }
                }
            }
        }
    }
}
