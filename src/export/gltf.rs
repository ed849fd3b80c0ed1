//! glTF 2.0 writer: one mesh with one morph target per frame, and an animation on the node's
//! `weights` that plays them.
//!
//! The base mesh is the flat page at rest. Target k holds frame k's POSITION and NORMAL
//! deltas from that base, each in its own buffer view. The animation has one keyframe per
//! frame, at k / fps, whose weights are 1 for target k and 0 for the rest, so playback at
//! exactly that time shows frame k.
//!
//! The file is streamed in two passes over the frames: the first finds every POSITION
//! accessor's exact bounds (glTF requires them before the data, in the JSON) and the
//! metrics, the second writes the bytes. Frames are computed, not stored, so memory stays
//! flat however long the animation.

use super::atomic::Staging;
use super::{
    Control, Interpolation, Summary, file_stem, frame_label, io_error, put_vec3s, stream, write_vec3s,
};
use crate::page::Page;
use crate::sample::{Animation, FrameBuf, FrameMetrics};
use crate::{Error, Format, Options, Result, limits};
use glam::Vec3;
use gltf_json as json;
use json::validation::Checked::Valid;
use json::validation::USize64;
use rayon::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::io::{self, Write};
use std::path::Path;
use std::sync::atomic::AtomicU64;

/// GLB header (magic, version, length) plus a chunk header, in bytes.
const GLB_HEADER: u64 = 12;
const CHUNK_HEADER: u64 = 8;

/// Off-white paper, as linear RGBA (sRGB about 245, 241, 232).
const PAPER_COLOR: [f32; 4] = [0.913, 0.879, 0.807, 1.0];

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

/// Frame k's POSITION and NORMAL deltas from the rest page, in output coordinates, for one
/// side; the back's position deltas are the same and its normal deltas the negatives.
struct Deltas {
    base: Vec<Vec3>,
    base_normal: Vec3,
    orientation: super::Orientation,
}

impl Deltas {
    fn new(animation: &Animation, orientation: super::Orientation) -> Deltas {
        let base = animation
            .rest_points()
            .iter()
            .map(|p| orientation.map(p.extend(0.0)))
            .collect();
        Deltas {
            base,
            base_normal: orientation.map(Vec3::Z),
            orientation,
        }
    }

    /// Frame k's target data for both sides, in the order written: POSITION deltas of the
    /// front and of the back (the same), then NORMAL deltas of the front and of the back
    /// (negated). `out` holds four times the grid's vertex count.
    fn fill(&self, frame: &FrameBuf, out: &mut [Vec3]) {
        let o = self.orientation;
        let g = self.base.len();
        let (positions, normals) = out.split_at_mut(2 * g);
        let (front, back) = positions.split_at_mut(g);
        for ((d, p), b) in front.iter_mut().zip(&frame.positions).zip(&self.base) {
            *d = o.map(*p) - *b;
        }
        back.copy_from_slice(front);
        let (front, back) = normals.split_at_mut(g);
        for (d, n) in front.iter_mut().zip(&frame.normals) {
            *d = o.map(*n) - self.base_normal;
        }
        for (b, f) in back.iter_mut().zip(front.iter()) {
            *b = -*f;
        }
    }
}

/// The JSON of an asset and the size of its binary buffer, ready to write.
pub(crate) struct Prepared<'a> {
    animation: &'a Animation,
    options: &'a Options,
    json: Vec<u8>,
    bin_len: u64,
    wide_indices: bool,
    metrics: FrameMetrics,
}

/// Per-frame curl parameters and metrics, as stored in `mesh.extras.pagecurl` (glTF) and in
/// the OBJ sequence's sidecar. Columns, one entry per frame.
#[derive(Serialize)]
pub(crate) struct CurlExtras {
    /// Layout version of this block.
    version: u32,
    page: PageExtras,
    orientation: &'static str,
    fps: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    files: Option<Vec<String>>,
    frames: FrameColumns,
}

#[derive(Serialize)]
struct PageExtras {
    width: f64,
    height: f64,
    cols: u32,
    rows: u32,
}

#[derive(Serialize, Default)]
struct FrameColumns {
    time: Vec<f64>,
    t: Vec<f64>,
    theta: Vec<f64>,
    apex_y: Vec<f64>,
    rotation: Vec<f64>,
    max_edge_error: Vec<f64>,
    min_height: Vec<f64>,
}

impl CurlExtras {
    pub(crate) fn new(
        animation: &Animation,
        options: &Options,
        metrics: &[FrameMetrics],
        files: Option<Vec<String>>,
    ) -> CurlExtras {
        let page = animation.page();
        let mut frames = FrameColumns::default();
        for (f, m) in animation.frames().iter().zip(metrics) {
            frames.time.push(f.time);
            frames.t.push(f.t);
            frames.theta.push(f.params.theta);
            frames.apex_y.push(f.params.apex_y);
            frames.rotation.push(f.params.rotation);
            frames.max_edge_error.push(m.max_edge_error);
            frames.min_height.push(m.min_height);
        }
        CurlExtras {
            version: 1,
            page: PageExtras {
                width: page.size().width,
                height: page.size().height,
                cols: page.grid().cols,
                rows: page.grid().rows,
            },
            orientation: options.orientation.name(),
            fps: animation.fps(),
            files,
            frames,
        }
    }
}

#[derive(Serialize)]
struct MeshExtras {
    #[serde(rename = "targetNames")]
    target_names: Vec<String>,
    pagecurl: CurlExtras,
}

/// Hands out consecutive, 4-byte aligned buffer views.
struct Layout {
    buffer: json::Index<json::Buffer>,
    offset: u64,
}

impl Layout {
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

/// Per-component minimum and maximum of an accessor.
type Bounds = (Vec<f32>, Vec<f32>);

fn bounds_of(values: &[Vec3]) -> Bounds {
    let lo = values.iter().fold(Vec3::splat(f32::INFINITY), |a, v| a.min(*v));
    let hi = values
        .iter()
        .fold(Vec3::splat(f32::NEG_INFINITY), |a, v| a.max(*v));
    (lo.to_array().to_vec(), hi.to_array().to_vec())
}

/// Whether vertex indices need 32 bits.
fn wide_indices(page: &Page) -> bool {
    page.vertex_count() > usize::from(u16::MAX)
}

/// The binary buffer's exact length, as [`prepare`] lays it out.
fn bin_len(page: &Page, frames: usize) -> u64 {
    let (verts, frames) = (page.vertex_count() as u64, frames as u64);
    let index_bytes = 3 * page.triangle_count() as u64 * if wide_indices(page) { 4 } else { 2 };
    let vec3_bytes = 12 * verts;
    let (positions_normals, uvs) = (2 * vec3_bytes, 8 * verts);
    let (times, weights) = (4 * frames, 4 * frames * frames);
    pad4(index_bytes) + positions_normals + uvs + times + weights + 2 * frames * vec3_bytes
}

/// An upper bound on the size of the whole asset (JSON and binary), cheap enough to check
/// before any work is done.
pub(crate) fn estimated_bytes(page: &Page, frames: usize) -> u64 {
    // Each frame adds two accessors, two buffer views, a name and a row of extras to the JSON.
    const JSON_PER_FRAME: u64 = 2048;
    GLB_HEADER + 2 * CHUNK_HEADER + (64 << 10) + JSON_PER_FRAME * frames as u64 + bin_len(page, frames)
}

/// Plans the asset: runs the first pass over the frames and builds the JSON.
pub(crate) fn prepare<'a>(
    animation: &'a Animation,
    options: &'a Options,
    bin_uri: Option<String>,
    control: &Control,
) -> Result<Prepared<'a>> {
    use json::accessor::{ComponentType as C, Type as T};
    use json::buffer::Target;
    let page = animation.page();
    let frames = animation.frames().len();
    let verts = page.vertex_count();
    let wide_indices = wide_indices(page);
    let index_bytes = 3 * page.triangle_count() as u64 * if wide_indices { 4 } else { 2 };
    let vec3_bytes = 12 * verts as u64;

    // First pass: exact bounds of every target's POSITION deltas, and the metrics.
    let deltas = Deltas::new(animation, options.orientation);
    let grid = page.grid_vertex_count();
    let (work, done) = (2 * frames as u64, AtomicU64::new(0));
    let first_pass: Vec<(FrameMetrics, Bounds)> = (0..frames)
        .into_par_iter()
        .map_init(
            || (FrameBuf::default(), vec![Vec3::ZERO; 4 * grid]),
            |(frame, target), k| {
                control.tick(&done, work)?;
                animation.sample_into(k, frame);
                deltas.fill(frame, target);
                Ok((animation.measure(k, frame), bounds_of(&target[..grid])))
            },
        )
        .collect::<io::Result<_>>()
        .map_err(|e| io_error(Path::new("<export>"), e))?;
    let (metrics, target_bounds): (Vec<_>, Vec<_>) = first_pass.into_iter().unzip();
    let worst = metrics
        .iter()
        .copied()
        .reduce(FrameMetrics::worst)
        .expect("at least two frames");

    let mut root = json::Root {
        asset: json::Asset {
            version: "2.0".into(),
            generator: Some(format!("pagecurl {}", env!("CARGO_PKG_VERSION"))),
            ..Default::default()
        },
        ..Default::default()
    };
    let bin_len = {
        let frames = frames as u64;
        let (positions_normals, uvs) = (2 * vec3_bytes, 8 * verts as u64);
        pad4(index_bytes)
            + positions_normals
            + uvs
            + 4 * frames
            + 4 * frames * frames
            + 2 * frames * vec3_bytes
    };
    let buffer = root.push(json::Buffer {
        byte_length: USize64(bin_len),
        name: None,
        uri: bin_uri,
        extensions: None,
        extras: None,
    });
    let mut layout = Layout { buffer, offset: 0 };

    let view = layout.view(&mut root, index_bytes, Some(Target::ElementArrayBuffer));
    let index_type = if wide_indices { C::U32 } else { C::U16 };
    let indices = accessor(
        &mut root,
        view,
        3 * page.triangle_count(),
        index_type,
        T::Scalar,
        None,
    );
    let view = layout.view(&mut root, vec3_bytes, Some(Target::ArrayBuffer));
    let base_bounds = bounds_of(&deltas.base);
    let base_positions = accessor(&mut root, view, verts, C::F32, T::Vec3, Some(base_bounds));
    let view = layout.view(&mut root, vec3_bytes, Some(Target::ArrayBuffer));
    let base_normals = accessor(&mut root, view, verts, C::F32, T::Vec3, None);
    let view = layout.view(&mut root, 8 * verts as u64, Some(Target::ArrayBuffer));
    let uvs = accessor(&mut root, view, verts, C::F32, T::Vec2, None);

    let last_time = key_time(animation.frames().last().expect("frames").time);
    let view = layout.view(&mut root, 4 * frames as u64, None);
    let times = accessor(
        &mut root,
        view,
        frames,
        C::F32,
        T::Scalar,
        Some((vec![0.0], vec![last_time])),
    );
    let view = layout.view(&mut root, 4 * (frames * frames) as u64, None);
    let weights = accessor(&mut root, view, frames * frames, C::F32, T::Scalar, None);

    let mut targets = Vec::with_capacity(frames);
    for bounds in target_bounds {
        let view = layout.view(&mut root, vec3_bytes, Some(Target::ArrayBuffer));
        let positions = accessor(&mut root, view, verts, C::F32, T::Vec3, Some(bounds));
        let view = layout.view(&mut root, vec3_bytes, Some(Target::ArrayBuffer));
        let normals = accessor(&mut root, view, verts, C::F32, T::Vec3, None);
        targets.push(json::mesh::MorphTarget {
            positions: Some(positions),
            normals: Some(normals),
            tangents: None,
        });
    }
    debug_assert_eq!(layout.offset, bin_len);

    let material = root.push(json::Material {
        name: Some("paper".into()),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor(PAPER_COLOR),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(0.85),
            ..Default::default()
        },
        double_sided: false,
        ..Default::default()
    });
    let attributes = BTreeMap::from([
        (Valid(json::mesh::Semantic::Positions), base_positions),
        (Valid(json::mesh::Semantic::Normals), base_normals),
        (Valid(json::mesh::Semantic::TexCoords(0)), uvs),
    ]);
    let extras = MeshExtras {
        target_names: (0..frames)
            .map(|k| format!("frame_{}", frame_label(k, frames)))
            .collect(),
        pagecurl: CurlExtras::new(animation, options, &metrics, None),
    };
    let mesh = root.push(json::Mesh {
        name: Some("page".into()),
        primitives: vec![json::mesh::Primitive {
            attributes,
            indices: Some(indices),
            material: Some(material),
            mode: Valid(json::mesh::Mode::Triangles),
            targets: Some(targets),
            extensions: None,
            extras: None,
        }],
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
        animation,
        options,
        json,
        bin_len,
        wide_indices,
        metrics: worst,
    })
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

    fn summary(&self, format: Format, bytes: u64, files: Vec<std::path::PathBuf>) -> Summary {
        let page = self.animation.page();
        Summary {
            format,
            frames: self.animation.frames().len(),
            vertices: page.vertex_count(),
            triangles: page.triangle_count(),
            bytes,
            files,
            metrics: self.metrics,
        }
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
        let animation = self.animation;
        let page = animation.page();
        let frames = animation.frames().len();
        let grid = page.grid_vertex_count();
        let mut bytes = Vec::with_capacity(24 * page.vertex_count());

        for tri in page.triangles() {
            for i in tri {
                if self.wide_indices {
                    bytes.extend_from_slice(&i.to_le_bytes());
                } else {
                    bytes.extend_from_slice(&(i as u16).to_le_bytes());
                }
            }
        }
        bytes.resize(pad4(bytes.len() as u64) as usize, 0);
        w.write_all(&bytes)?;

        let deltas = Deltas::new(animation, self.options.orientation);
        bytes.clear();
        put_vec3s(&mut bytes, deltas.base.iter().chain(&deltas.base).copied());
        let n = deltas.base_normal;
        put_vec3s(
            &mut bytes,
            std::iter::repeat_n(n, grid).chain(std::iter::repeat_n(-n, grid)),
        );
        for side in [crate::page::Side::Front, crate::page::Side::Back] {
            for uv in page.uvs(side) {
                bytes.extend_from_slice(&uv[0].to_le_bytes());
                bytes.extend_from_slice(&uv[1].to_le_bytes());
            }
        }
        w.write_all(&bytes)?;

        bytes.clear();
        for f in animation.frames() {
            bytes.extend_from_slice(&key_time(f.time).to_le_bytes());
        }
        w.write_all(&bytes)?;
        for k in 0..frames {
            bytes.clear();
            for j in 0..frames {
                bytes.extend_from_slice(&(if j == k { 1.0f32 } else { 0.0 }).to_le_bytes());
            }
            w.write_all(&bytes)?;
        }

        let target_len = 4 * grid;
        let done = AtomicU64::new(frames as u64);
        stream::ordered(
            frames,
            stream::batch_len(12 * target_len),
            FrameBuf::default,
            |frame, k| {
                animation.sample_into(k, frame);
                let mut target = vec![Vec3::ZERO; target_len];
                deltas.fill(frame, &mut target);
                Ok(target)
            },
            |_, target| {
                control.tick(&done, 2 * frames as u64)?;
                write_vec3s(w, &target)
            },
        )?;
        Ok(())
    }
}

/// Writes a `.glb` into `w`.
pub(crate) fn write_glb(
    w: &mut (impl Write + Send),
    animation: &Animation,
    options: &Options,
) -> Result<Summary> {
    let control = Control::default();
    let prepared = prepare(animation, options, None, &control)?;
    let total = prepared.glb_len();
    prepared.check_size(Format::Glb, total)?;
    prepared
        .write_glb(w, &control)
        .map_err(|e| io_error(Path::new("<writer>"), e))?;
    Ok(prepared.summary(Format::Glb, total, Vec::new()))
}

/// Exports a `.glb` file to `path`.
pub(crate) fn export_glb(
    path: &Path,
    animation: &Animation,
    options: &Options,
    control: &Control,
) -> Result<Summary> {
    let prepared = prepare(animation, options, None, control)?;
    prepared.check_size(Format::Glb, prepared.glb_len())?;
    let mut staging = Staging::default();
    let bytes = staging.write(path, |w| prepared.write_glb(w, control))?;
    let files = staging.commit()?;
    Ok(prepared.summary(Format::Glb, bytes, files))
}

/// Exports a `.gltf` file to `path` and its buffer to `STEM.bin` beside it.
pub(crate) fn export_gltf(
    path: &Path,
    animation: &Animation,
    options: &Options,
    control: &Control,
) -> Result<Summary> {
    let bin_name = format!("{}.bin", file_stem(path));
    let bin_path = path.with_file_name(&bin_name);
    super::refuse_folder(&bin_path)?;
    let prepared = prepare(animation, options, Some(uri_escape(&bin_name)), control)?;
    prepared.check_size(Format::Gltf, prepared.json.len() as u64 + prepared.bin_len)?;
    let mut staging = Staging::default();
    let mut bytes = staging.write(&bin_path, |w| prepared.write_bin(w, control))?;
    bytes += staging.write(path, |w| w.write_all(&prepared.json))?;
    let files = staging.commit()?;
    Ok(prepared.summary(Format::Gltf, bytes, files))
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
