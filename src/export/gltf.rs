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

use super::atomic::Staging;
use super::frames::{Metadata, Source};
use super::images::Image;
use super::memory::{Needs, Plan};
use super::{Control, Interpolation, Summary, file_stem, frame_label, io_error, stream, write_vec3s};
use crate::mesh::{MeshSize, Part};
use crate::sample::{Animation, FrameBuf, FrameMetrics};
use crate::{Error, Format, Options, Result, limits};
use glam::Vec3;
use gltf_json as json;
use json::validation::Checked::Valid;
use json::validation::USize64;
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::{self, Write};
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::AtomicU64;

/// GLB header (magic, version, length) plus a chunk header, in bytes.
const GLB_HEADER: u64 = 12;
const CHUNK_HEADER: u64 = 8;

/// Vertices, triangles or floats written as one piece between checks for cancellation.
const PIECE: usize = 1 << 16;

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

fn pad4(n: u64) -> u64 {
    (n + 3) & !3
}

/// Whether vertex indices need 32 bits (16-bit indices may not use 65535, the restart value).
fn wide_indices(vertices: usize) -> bool {
    vertices > usize::from(u16::MAX)
}

/// Bytes of one part's index data, before padding.
fn index_bytes(vertices: usize, triangles: usize) -> u64 {
    3 * triangles as u64 * if wide_indices(vertices) { 4 } else { 2 }
}

/// The binary buffer's exact length without images, as [`prepare`] lays it out.
fn bin_len(size: &MeshSize, frames: usize) -> u64 {
    let (verts, frames) = (size.vertices as u64, frames as u64);
    let indices: u64 = size
        .present_parts()
        .map(|(_, n)| pad4(index_bytes(size.vertices, n)))
        .sum();
    let vec3_bytes = 12 * verts;
    let (positions_normals, uvs) = (2 * vec3_bytes, 8 * verts);
    let (times, weights) = (4 * frames, 4 * frames * frames);
    indices + positions_normals + uvs + times + weights + 2 * frames * vec3_bytes
}

/// Each frame adds two accessors, two buffer views, a name and a row of extras to the JSON.
const JSON_PER_FRAME: u64 = 2048;

/// An upper bound on the size of the whole asset (JSON and binary, images aside), cheap
/// enough to check before any work is done.
pub(crate) fn estimated_bytes(size: &MeshSize, frames: usize) -> u64 {
    GLB_HEADER + 2 * CHUNK_HEADER + (64 << 10) + JSON_PER_FRAME * frames as u64 + bin_len(size, frames)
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

#[derive(Serialize)]
struct MeshExtras {
    #[serde(rename = "targetNames")]
    target_names: Vec<String>,
    pagecurl: Metadata,
}

/// Hands out consecutive, 4-byte aligned buffer views.
struct Views {
    buffer: json::Index<json::Buffer>,
    offset: u64,
}

impl Views {
    fn view(
        &mut self,
        root: &mut json::Root,
        bytes: u64,
        target: Option<json::buffer::Target>,
    ) -> json::Index<json::buffer::View> {
        let view = root.push(json::buffer::View {
            buffer: self.buffer,
            byte_length: USize64(bytes),
            byte_offset: Some(USize64(self.offset)),
            byte_stride: None,
            name: None,
            target: target.map(Valid),
            extensions: None,
            extras: None,
        });
        self.offset += pad4(bytes);
        view
    }
}

/// Per-component minimum and maximum of an accessor.
type Bounds = (Vec<f32>, Vec<f32>);

fn bounds_of(values: &[Vec3]) -> Bounds {
    let lo = values.iter().fold(Vec3::splat(f32::INFINITY), |a, v| a.min(*v));
    let hi = values
        .iter()
        .fold(Vec3::splat(f32::NEG_INFINITY), |a, v| a.max(*v));
    (lo.to_array().to_vec(), hi.to_array().to_vec())
}

fn accessor(
    root: &mut json::Root,
    view: json::Index<json::buffer::View>,
    count: usize,
    component: json::accessor::ComponentType,
    type_: json::accessor::Type,
    bounds: Option<Bounds>,
) -> json::Index<json::Accessor> {
    let (min, max) = match bounds {
        Some((lo, hi)) => (Some(json::Value::from(lo)), Some(json::Value::from(hi))),
        None => (None, None),
    };
    root.push(json::Accessor {
        buffer_view: Some(view),
        byte_offset: None,
        count: USize64::from(count),
        component_type: Valid(json::accessor::GenericComponentType(component)),
        type_: Valid(type_),
        min,
        max,
        name: None,
        normalized: false,
        sparse: None,
        extensions: None,
        extras: None,
    })
}

/// Where a `.gltf`'s companion files go, or `None` for a self-contained `.glb`.
struct Companions {
    /// The `.bin` file's name (relative URI and file name).
    bin: String,
    /// The output's file stem, for image copies.
    stem: String,
}

/// The asset planned: JSON and binary layout, ready to write.
pub(crate) struct Prepared<'a> {
    source: Source<'a>,
    images: Vec<Image>,
    embed_images: bool,
    json: Vec<u8>,
    bin_len: u64,
    /// Frame 0: the base shape, positions then normals.
    base: (Vec<Vec3>, Vec<Vec3>),
    /// Every frame's metrics.
    metrics: Vec<FrameMetrics>,
    /// How frames are batched.
    plan: Plan,
}

/// Plans the asset: runs the first pass over the frames and builds the JSON.
fn prepare<'a>(
    animation: &'a Animation,
    options: &'a Options,
    images: Vec<Image>,
    companions: Option<&Companions>,
    plan: Plan,
    control: &Control,
) -> Result<Prepared<'a>> {
    use json::accessor::{ComponentType as C, Type as T};
    use json::buffer::Target;
    let source = Source::new(animation, options);
    let embed_images = companions.is_none();
    let layout = &source.layout;
    let frames = source.frames();
    let verts = layout.vertex_count();
    let vec3_bytes = 12 * verts as u64;

    // First pass: the base shape, exact bounds of every target's POSITION deltas, and the
    // metrics.
    let base = {
        let mut s = source.scratch();
        source.frame(0, &mut s);
        (s.positions, s.normals)
    };
    let (work, done) = (2 * frames as u64, AtomicU64::new(0));
    let (mut metrics, mut target_bounds) = (Vec::with_capacity(frames), Vec::with_capacity(frames));
    stream::ordered(
        frames,
        plan,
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
    .map_err(|e: io::Error| io_error(Path::new("<export>"), e))?;

    let mut root = json::Root {
        asset: json::Asset {
            version: "2.0".into(),
            generator: Some(format!("pagecurl {}", env!("CARGO_PKG_VERSION"))),
            ..Default::default()
        },
        ..Default::default()
    };
    let image_bytes: u64 = if embed_images {
        images.iter().map(|i| pad4(i.bytes.len() as u64)).sum()
    } else {
        0
    };
    let bin_len = bin_len(&layout.size(), frames) + image_bytes;
    let buffer = root.push(json::Buffer {
        byte_length: USize64(bin_len),
        name: None,
        uri: companions.map(|c| uri_escape(&c.bin)),
        extensions: None,
        extras: None,
    });
    let mut views = Views { buffer, offset: 0 };

    let index_type = if wide_indices(verts) { C::U32 } else { C::U16 };
    let mut part_indices = Vec::new();
    for part in layout.parts() {
        let count = layout.triangles(part).len();
        let view = views.view(
            &mut root,
            index_bytes(verts, count),
            Some(Target::ElementArrayBuffer),
        );
        part_indices.push((
            part,
            accessor(&mut root, view, 3 * count, index_type, T::Scalar, None),
        ));
    }
    let view = views.view(&mut root, vec3_bytes, Some(Target::ArrayBuffer));
    let base_positions = accessor(&mut root, view, verts, C::F32, T::Vec3, Some(bounds_of(&base.0)));
    let view = views.view(&mut root, vec3_bytes, Some(Target::ArrayBuffer));
    let base_normals = accessor(&mut root, view, verts, C::F32, T::Vec3, None);
    let view = views.view(&mut root, 8 * verts as u64, Some(Target::ArrayBuffer));
    let uvs = accessor(&mut root, view, verts, C::F32, T::Vec2, None);

    let sampler = (!images.is_empty()).then(|| {
        root.push(json::texture::Sampler {
            mag_filter: Some(Valid(json::texture::MagFilter::Linear)),
            min_filter: Some(Valid(json::texture::MinFilter::LinearMipmapLinear)),
            wrap_s: Valid(json::texture::WrappingMode::ClampToEdge),
            wrap_t: Valid(json::texture::WrappingMode::ClampToEdge),
            name: None,
            extensions: None,
            extras: None,
        })
    });
    let mut textures = BTreeMap::new();
    for image in &images {
        let (buffer_view, uri) = match companions {
            None => (Some(views.view(&mut root, image.bytes.len() as u64, None)), None),
            Some(c) => (None, Some(uri_escape(&image.file_name(&c.stem)))),
        };
        let source = root.push(json::Image {
            buffer_view,
            mime_type: buffer_view.map(|_| json::image::MimeType(image.mime.into())),
            name: Some(format!("page {}", image.part.name())),
            uri,
            extensions: None,
            extras: None,
        });
        let texture = root.push(json::Texture {
            name: Some(format!("page {}", image.part.name())),
            sampler,
            source,
            extensions: None,
            extras: None,
        });
        textures.insert(image.part.name(), texture);
    }

    let last_time = key_time(animation.frames().last().expect("frames").time);
    let view = views.view(&mut root, 4 * frames as u64, None);
    let times = accessor(
        &mut root,
        view,
        frames,
        C::F32,
        T::Scalar,
        Some((vec![0.0], vec![last_time])),
    );
    let view = views.view(&mut root, 4 * (frames * frames) as u64, None);
    let weights = accessor(&mut root, view, frames * frames, C::F32, T::Scalar, None);

    let mut targets = Vec::with_capacity(frames);
    for bounds in target_bounds {
        let view = views.view(&mut root, vec3_bytes, Some(Target::ArrayBuffer));
        let positions = accessor(&mut root, view, verts, C::F32, T::Vec3, Some(bounds));
        let view = views.view(&mut root, vec3_bytes, Some(Target::ArrayBuffer));
        let normals = accessor(&mut root, view, verts, C::F32, T::Vec3, None);
        targets.push(json::mesh::MorphTarget {
            positions: Some(positions),
            normals: Some(normals),
            tangents: None,
        });
    }
    debug_assert_eq!(views.offset, bin_len);

    let attributes = BTreeMap::from([
        (Valid(json::mesh::Semantic::Positions), base_positions),
        (Valid(json::mesh::Semantic::Normals), base_normals),
        (Valid(json::mesh::Semantic::TexCoords(0)), uvs),
    ]);
    let primitives = part_indices
        .into_iter()
        .map(|(part, indices)| {
            let texture = textures.get(part.name()).copied();
            let material = root.push(material(part, texture));
            json::mesh::Primitive {
                attributes: attributes.clone(),
                indices: Some(indices),
                material: Some(material),
                mode: Valid(json::mesh::Mode::Triangles),
                targets: Some(targets.clone()),
                extensions: None,
                extras: None,
            }
        })
        .collect();
    let extras = MeshExtras {
        target_names: (0..frames)
            .map(|k| format!("frame_{}", frame_label(k, frames)))
            .collect(),
        pagecurl: Metadata::new(&source, &metrics, None),
    };
    let mesh = root.push(json::Mesh {
        name: Some("page".into()),
        primitives,
        weights: Some(vec![0.0; frames]),
        extensions: None,
        extras: Some(serde_json::value::to_raw_value(&extras).expect("extras serialise")),
    });
    let node = root.push(json::Node {
        name: Some("page".into()),
        mesh: Some(mesh),
        ..Default::default()
    });
    let scene = root.push(json::Scene {
        name: Some("book".into()),
        nodes: vec![node],
        extensions: None,
        extras: None,
    });
    root.scene = Some(scene);
    let interpolation = match options.interpolation {
        Interpolation::Linear => json::animation::Interpolation::Linear,
        Interpolation::Step => json::animation::Interpolation::Step,
    };
    root.push(json::Animation {
        name: Some("turn".into()),
        samplers: vec![json::animation::Sampler {
            input: times,
            output: weights,
            interpolation: Valid(interpolation),
            extensions: None,
            extras: None,
        }],
        channels: vec![json::animation::Channel {
            sampler: json::Index::new(0),
            target: json::animation::Target {
                node,
                path: Valid(json::animation::Property::MorphTargetWeights),
                extensions: None,
                extras: None,
            },
            extensions: None,
            extras: None,
        }],
        extensions: None,
        extras: None,
    });
    let json = serde_json::to_vec(&root).expect("glTF JSON serialises");
    Ok(Prepared {
        source,
        images,
        embed_images,
        json,
        bin_len,
        base,
        metrics,
        plan,
    })
}

/// A part's material: plain paper, or white paper under a printed image.
fn material(part: Part, texture: Option<json::Index<json::Texture>>) -> json::Material {
    let color = crate::format::part_color(part, texture.is_some());
    json::Material {
        name: Some(format!("paper {}", part.name())),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor(color),
            base_color_texture: texture.map(|index| json::texture::Info {
                index,
                tex_coord: 0,
                extensions: None,
                extras: None,
            }),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(0.85),
            ..Default::default()
        },
        double_sided: false,
        ..Default::default()
    }
}

impl Prepared<'_> {
    fn glb_len(&self) -> u64 {
        GLB_HEADER + CHUNK_HEADER + pad4(self.json.len() as u64) + CHUNK_HEADER + self.bin_len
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

    /// Writes a whole `.glb`: header, JSON chunk, then the BIN chunk streamed frame by frame.
    /// (The GLB container is written here rather than through `gltf::binary::Glb`, which needs
    /// the whole BIN chunk in memory at once.)
    fn write_glb(&self, w: &mut (dyn Write + Send), control: &Control) -> io::Result<()> {
        let json_len = pad4(self.json.len() as u64);
        w.write_all(b"glTF")?;
        w.write_all(&2u32.to_le_bytes())?;
        w.write_all(&(self.glb_len() as u32).to_le_bytes())?;
        w.write_all(&(json_len as u32).to_le_bytes())?;
        w.write_all(b"JSON")?;
        w.write_all(&self.json)?;
        w.write_all(&b"   "[..(json_len as usize - self.json.len())])?;
        w.write_all(&(self.bin_len as u32).to_le_bytes())?;
        w.write_all(b"BIN\0")?;
        self.write_bin(w, control)
    }

    /// Writes the binary buffer, in the order [`prepare`] laid it out.
    fn write_bin(&self, w: &mut (dyn Write + Send), control: &Control) -> io::Result<()> {
        let source = &self.source;
        let layout = &source.layout;
        let frames = source.frames();
        let wide = wide_indices(layout.vertex_count());
        let mut bytes = Vec::new();
        let pad = |w: &mut (dyn Write + Send), len: usize| {
            w.write_all(&[0; 3][..(pad4(len as u64) as usize - len)])
        };

        for part in layout.parts() {
            let triangles = layout.triangles(part);
            for piece in triangles.chunks(PIECE) {
                control.check()?;
                bytes.clear();
                for &i in piece.iter().flatten() {
                    if wide {
                        bytes.extend_from_slice(&i.to_le_bytes());
                    } else {
                        bytes.extend_from_slice(&(i as u16).to_le_bytes());
                    }
                }
                w.write_all(&bytes)?;
            }
            pad(w, index_bytes(layout.vertex_count(), triangles.len()) as usize)?;
        }
        for values in [&self.base.0, &self.base.1] {
            for piece in values.chunks(PIECE) {
                control.check()?;
                write_vec3s(w, piece)?;
            }
        }
        let uvs = layout.uvs();
        for piece in uvs.chunks(PIECE) {
            control.check()?;
            bytes.clear();
            for uv in piece {
                bytes.extend_from_slice(&uv[0].to_le_bytes());
                bytes.extend_from_slice(&uv[1].to_le_bytes());
            }
            w.write_all(&bytes)?;
        }
        drop(uvs);
        if self.embed_images {
            for image in &self.images {
                control.check()?;
                w.write_all(&image.bytes)?;
                pad(w, image.bytes.len())?;
            }
        }

        bytes.clear();
        for f in source.animation.frames() {
            bytes.extend_from_slice(&key_time(f.time).to_le_bytes());
        }
        w.write_all(&bytes)?;
        for k in 0..frames {
            control.check()?;
            bytes.clear();
            for j in 0..frames {
                bytes.extend_from_slice(&(if j == k { 1.0f32 } else { 0.0 }).to_le_bytes());
            }
            w.write_all(&bytes)?;
        }

        let done = AtomicU64::new(frames as u64);
        let (base, verts) = (&self.base, layout.vertex_count());
        // Target buffers go back to a pool once written, so that each frame reuses memory
        // already mapped instead of faulting in a fresh allocation.
        let pool: Mutex<Vec<Vec<Vec3>>> = Mutex::new(Vec::new());
        stream::ordered(
            frames,
            self.plan,
            FrameBuf::default,
            |frame, k| {
                control.check()?;
                let mut target = pool
                    .lock()
                    .unwrap_or_else(|e| e.into_inner())
                    .pop()
                    .unwrap_or_default();
                target.resize(2 * verts, Vec3::ZERO);
                let (positions, normals) = target.split_at_mut(verts);
                source.geometry_with(k, frame, |i, p, n| {
                    positions[i] = p - base.0[i];
                    normals[i] = n - base.1[i];
                });
                Ok(target)
            },
            |_, target| {
                control.tick(&done, 2 * frames as u64)?;
                write_vec3s(w, &target)?;
                pool.lock().unwrap_or_else(|e| e.into_inner()).push(target);
                Ok(())
            },
        )
    }
}

/// Writes a `.glb` into `w`.
pub(crate) fn write_glb(
    w: &mut (impl Write + Send),
    animation: &Animation,
    options: &Options,
    images: Vec<Image>,
    plan: Plan,
) -> Result<Summary> {
    let control = Control::default();
    let prepared = prepare(animation, options, images, None, plan, &control)?;
    let total = prepared.glb_len();
    prepared.check_size(Format::Glb, total)?;
    prepared
        .write_glb(w, &control)
        .map_err(|e| io_error(Path::new("<writer>"), e))?;
    Ok(Summary::new(
        Format::Glb,
        &prepared.source,
        total,
        Vec::new(),
        &prepared.metrics,
    ))
}

/// Exports a `.glb` file to `path`.
pub(crate) fn export_glb(
    path: &Path,
    animation: &Animation,
    options: &Options,
    images: Vec<Image>,
    plan: Plan,
    control: &Control,
) -> Result<Summary> {
    super::check_destinations([path])?;
    let prepared = prepare(animation, options, images, None, plan, control)?;
    prepared.check_size(Format::Glb, prepared.glb_len())?;
    let mut staging = Staging::default();
    let bytes = staging.write(path, |w| prepared.write_glb(w, control))?;
    control.check().map_err(|e| io_error(path, e))?;
    let files = staging.commit()?;
    Ok(Summary::new(
        Format::Glb,
        &prepared.source,
        bytes,
        files,
        &prepared.metrics,
    ))
}

/// Exports a `.gltf` file to `path`, its buffer to `STEM.bin` beside it, and any printed
/// images as `STEM_front.png` (or `.jpg`) and `STEM_back.png`.
pub(crate) fn export_gltf(
    path: &Path,
    animation: &Animation,
    options: &Options,
    images: Vec<Image>,
    plan: Plan,
    control: &Control,
) -> Result<Summary> {
    let stem = file_stem(path);
    let companions = Companions {
        bin: format!("{stem}.bin"),
        stem,
    };
    let bin_path = path.with_file_name(&companions.bin);
    let image_paths: Vec<_> = images
        .iter()
        .map(|i| path.with_file_name(i.file_name(&companions.stem)))
        .collect();
    super::check_destinations(
        [bin_path.as_path()]
            .into_iter()
            .chain(image_paths.iter().map(|p| p.as_path()))
            .chain([path]),
    )?;
    let prepared = prepare(animation, options, images, Some(&companions), plan, control)?;
    let image_bytes: u64 = prepared.images.iter().map(|i| i.bytes.len() as u64).sum();
    prepared.check_size(
        Format::Gltf,
        prepared.json.len() as u64 + prepared.bin_len + image_bytes,
    )?;
    let mut staging = Staging::default();
    let mut bytes = staging.write(&bin_path, |w| prepared.write_bin(w, control))?;
    for (image, image_path) in prepared.images.iter().zip(&image_paths) {
        bytes += staging.write(image_path, |w| w.write_all(&image.bytes))?;
    }
    bytes += staging.write(path, |w| w.write_all(&prepared.json))?;
    control.check().map_err(|e| io_error(path, e))?;
    let files = staging.commit()?;
    Ok(Summary::new(
        Format::Gltf,
        &prepared.source,
        bytes,
        files,
        &prepared.metrics,
    ))
}

/// Percent-encodes a file name for use as a relative URI.
fn uri_escape(name: &str) -> String {
    let mut out = String::with_capacity(name.len());
    for b in name.bytes() {
        if b.is_ascii_alphanumeric() || b"-._~".contains(&b) {
            out.push(b as char);
        } else {
            out.push_str(&format!("%{b:02X}"));
        }
    }
    out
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
    fn uri_escape_keeps_plain_names_and_escapes_the_rest() {
        assert_eq!(uri_escape("page.bin"), "page.bin");
        assert_eq!(uri_escape("my page#1.bin"), "my%20page%231.bin");
        assert_eq!(uri_escape("é.bin"), "%C3%A9.bin");
    }
}
