//! The glTF JSON, built from the buffer plan with `gltf_json`'s typed objects: one buffer
//! view per planned view, an accessor on each, the images, materials, the mesh with its
//! morph targets, and the animation that plays them.

use super::meshopt;
use super::plan::{BufferPlan, Content};
use super::weights::SparseWeights;
use crate::files::images::Image;
use crate::format::sidecar::Sidecar;
use crate::model::mesh::Part;
use crate::options::Interpolation;
use gltf_json as json;
use json::accessor::{ComponentType as C, Type as T};
use json::buffer::Target;
use json::validation::Checked::Valid;
use json::validation::USize64;
use serde::Serialize;
use std::collections::BTreeMap;

/// The weights accessor: all zeros (no buffer view) but for its sparse entries.
fn sparse_weights(
    root: &mut json::Root,
    weights: &SparseWeights,
    indices: json::Index<json::buffer::View>,
    values: json::Index<json::buffer::View>,
) -> json::Index<json::Accessor> {
    use json::accessor::sparse;
    let index_type = if weights.wide() { C::U32 } else { C::U16 };
    root.push(json::Accessor {
        buffer_view: None,
        byte_offset: None,
        count: USize64::from(weights.count),
        component_type: Valid(json::accessor::GenericComponentType(C::F32)),
        type_: Valid(T::Scalar),
        min: None,
        max: None,
        name: None,
        normalized: false,
        sparse: Some(sparse::Sparse {
            count: USize64::from(weights.entries.len()),
            indices: sparse::Indices {
                buffer_view: indices,
                byte_offset: USize64(0),
                component_type: Valid(json::accessor::IndexComponentType(index_type)),
                extensions: None,
                extras: None,
            },
            values: sparse::Values {
                buffer_view: values,
                byte_offset: USize64(0),
                extensions: None,
                extras: None,
            },
            extensions: None,
            extras: None,
        }),
        extensions: None,
        extras: None,
    })
}

/// Per-component minimum and maximum of an accessor.
pub(crate) type Bounds = (Vec<f32>, Vec<f32>);

/// Where a `.gltf`'s companion files go (a `.glb` has none: everything is in its buffer).
pub(super) struct Companions {
    /// The `.bin` file's name (relative URI and file name).
    pub(super) bin: String,
    /// The output's file stem, for image copies.
    pub(super) stem: String,
}

/// `mesh.extras`: the targets' names and pagecurl's curl parameters.
#[derive(Serialize)]
pub(super) struct MeshExtras {
    #[serde(rename = "targetNames")]
    pub(super) target_names: Vec<String>,
    pub(super) pagecurl: Sidecar,
}

/// Everything the JSON says beyond the buffer's layout.
pub(super) struct Described<'a> {
    /// The exact bounds of the base shape's positions.
    pub(super) base_bounds: Bounds,
    /// The exact bounds of each target's POSITION deltas.
    pub(super) target_bounds: Vec<Bounds>,
    /// The printed images: embedded when the plan holds them, files beside otherwise.
    pub(super) images: &'a [Image],
    /// The `.gltf`'s companion files, or `None` for a `.glb`.
    pub(super) companions: Option<&'a Companions>,
    /// The last keyframe's time, seconds.
    pub(super) last_time: f32,
    /// How playback blends between keyframes.
    pub(super) interpolation: Interpolation,
    /// The animation's weights output, as its non-zero entries.
    pub(super) weights: &'a SparseWeights,
    /// The mesh's extras.
    pub(super) extras: MeshExtras,
}

/// The asset's JSON, as bytes.
pub(super) fn to_bytes(plan: &BufferPlan, described: Described) -> Vec<u8> {
    serde_json::to_vec(&root(plan, described)).expect("glTF JSON serialises")
}

/// The asset's JSON root.
fn root(plan: &BufferPlan, d: Described) -> json::Root {
    let mut root = json::Root {
        asset: json::Asset {
            version: "2.0".into(),
            generator: Some(format!("pagecurl {}", env!("CARGO_PKG_VERSION"))),
            ..Default::default()
        },
        ..Default::default()
    };
    let buffer = root.push(json::Buffer {
        byte_length: USize64(plan.len()),
        name: None,
        uri: d.companions.map(|c| uri_escape(&c.bin)),
        extensions: None,
        extras: None,
    });
    // Compressed: the views decompressed lie in a buffer that holds no data (a GLB's must
    // not be the first, which is its BIN chunk).
    let fallback = plan.fallback_len().map(|len| {
        root.extensions_used.push(meshopt::EXTENSION.into());
        root.extensions_required.push(meshopt::EXTENSION.into());
        root.push(json::Buffer {
            byte_length: USize64(len),
            name: None,
            uri: None,
            extensions: Some(json::extensions::buffer::Buffer {
                others: extension(serde_json::json!({ "fallback": true })),
            }),
            extras: None,
        })
    });
    let (verts, frames) = (plan.vertices, plan.frames);
    let index_type = if plan.wide_indices { C::U32 } else { C::U16 };
    // The vertex sets: one for every part, or for a bare sheet one a face (the back's
    // positions and position deltas are the front's accessors; its normals and UVs the
    // second half of those views).
    let sets: Vec<(u64, usize)> = match plan.shared_face {
        Some(g) => vec![(0, g), (g as u64, g)],
        None => vec![(0, verts)],
    };
    let mut parts = Vec::new();
    let mut attributes = vec![BTreeMap::new(); sets.len()];
    let mut targets: Vec<Vec<json::mesh::MorphTarget>> = vec![Vec::with_capacity(frames); sets.len()];
    let (mut times, mut weight_indices, mut weight_values) = (None, None, None);
    let mut embedded = BTreeMap::new();
    let mut target_bounds = d.target_bounds.into_iter();
    // Compressed, UVs are 16-bit normalized integers (which glTF allows for TEXCOORD_n).
    let (uv_size, uv_component, uv_normalized) = match plan.fallback_len() {
        Some(_) => (4, C::U16, true),
        None => (8, C::F32, false),
    };
    let mut base_bounds = Some(d.base_bounds);
    for planned in plan.views() {
        // Views that several accessors read (one a vertex set) state their elements' size.
        let stride = match planned.content {
            Content::Normals if sets.len() > 1 => Some(12),
            Content::Targets { .. } => Some(12),
            Content::Uvs if sets.len() > 1 => Some(uv_size as usize),
            _ => None,
        };
        let view = root.push(match (planned.compressed, fallback) {
            (Some(unpacked), Some(fallback)) => {
                let l = unpacked.layout;
                let mut compressed = serde_json::json!({
                    "buffer": buffer.value(),
                    "byteOffset": planned.offset,
                    "byteLength": planned.bytes,
                    "byteStride": l.stride,
                    "count": l.count,
                    "mode": l.mode.name(),
                });
                if l.filter != meshopt::Filter::None {
                    compressed["filter"] = l.filter.name().into();
                }
                json::buffer::View {
                    buffer: fallback,
                    byte_length: USize64(l.bytes()),
                    byte_offset: Some(USize64(unpacked.offset)),
                    byte_stride: stride.map(json::buffer::Stride),
                    name: None,
                    target: target(planned.content).map(Valid),
                    extensions: Some(json::extensions::buffer::View {
                        others: extension(compressed),
                    }),
                    extras: None,
                }
            }
            _ => json::buffer::View {
                buffer,
                byte_length: USize64(planned.bytes),
                byte_offset: Some(USize64(planned.offset)),
                byte_stride: stride.map(json::buffer::Stride),
                name: None,
                target: target(planned.content).map(Valid),
                extensions: None,
                extras: None,
            },
        });
        // One accessor per vertex set on a view of `size`-byte elements, each set's
        // elements from its first vertex on.
        let per_set_of =
            |root: &mut json::Root, size: u64, component, type_, bounds: Option<Bounds>| -> Vec<_> {
                sets.iter()
                    .map(|&(first, count)| {
                        accessor(root, view, first * size, count, component, type_, bounds.clone())
                    })
                    .collect::<Vec<_>>()
            };
        let per_set = |root: &mut json::Root, size: u64, type_, bounds: Option<Bounds>| {
            per_set_of(root, size, C::F32, type_, bounds)
        };
        // Positions: the sets' own, or for a bare sheet the front's for both.
        let positions = |root: &mut json::Root, bounds: Option<Bounds>| -> Vec<_> {
            match plan.shared_face {
                Some(g) => vec![accessor(root, view, 0, g, C::F32, T::Vec3, bounds); sets.len()],
                None => vec![accessor(root, view, 0, verts, C::F32, T::Vec3, bounds)],
            }
        };
        let semantic = |s| Valid(s);
        match planned.content {
            Content::Indices { part, triangles } => {
                let indices = accessor(&mut root, view, 0, 3 * triangles, index_type, T::Scalar, None);
                parts.push((part, indices));
            }
            Content::Positions => {
                for (set, a) in attributes
                    .iter_mut()
                    .zip(positions(&mut root, base_bounds.take()))
                {
                    set.insert(semantic(json::mesh::Semantic::Positions), a);
                }
            }
            Content::Normals => {
                for (set, a) in attributes.iter_mut().zip(per_set(&mut root, 12, T::Vec3, None)) {
                    set.insert(semantic(json::mesh::Semantic::Normals), a);
                }
            }
            Content::Uvs => {
                for (set, a) in
                    attributes
                        .iter_mut()
                        .zip(per_set_of(&mut root, uv_size, uv_component, T::Vec2, None))
                {
                    root.accessors[a.value()].normalized = uv_normalized;
                    set.insert(semantic(json::mesh::Semantic::TexCoords(0)), a);
                }
            }
            Content::Image(i) => {
                embedded.insert(i, view);
            }
            Content::Times => {
                let bounds = (vec![0.0], vec![d.last_time]);
                times = Some(accessor(
                    &mut root,
                    view,
                    0,
                    frames,
                    C::F32,
                    T::Scalar,
                    Some(bounds),
                ));
            }
            Content::WeightIndices => weight_indices = Some(view),
            Content::WeightValues => weight_values = Some(view),
            Content::Targets { count, .. } => {
                // Each target's POSITION deltas (the front face's alone for a bare sheet),
                // then its NORMAL deltas, a vertex set's from its first vertex on.
                let points = plan.shared_face.unwrap_or(verts) as u64;
                for k in 0..count as u64 {
                    let at = 12 * k * (points + verts as u64);
                    let bounds = target_bounds.next();
                    let position = accessor(&mut root, view, at, points as usize, C::F32, T::Vec3, bounds);
                    for (set, &(first, n)) in targets.iter_mut().zip(&sets) {
                        let at = at + 12 * (points + first);
                        let normal = accessor(&mut root, view, at, n, C::F32, T::Vec3, None);
                        set.push(json::mesh::MorphTarget {
                            positions: Some(position),
                            normals: Some(normal),
                            tangents: None,
                        });
                    }
                }
            }
        }
    }
    let textures = textures(&mut root, d.images, d.companions, &embedded);
    let primitives = parts
        .into_iter()
        .map(|(part, indices)| {
            let texture = textures.get(part.name()).copied();
            let material = root.push(material(part, texture));
            // A bare sheet's back face is the second vertex set.
            let set = usize::from(plan.shared_face.is_some() && part == Part::Back);
            json::mesh::Primitive {
                attributes: attributes[set].clone(),
                indices: Some(indices),
                material: Some(material),
                mode: Valid(json::mesh::Mode::Triangles),
                targets: Some(targets[set].clone()),
                extensions: None,
                extras: None,
            }
        })
        .collect();
    let mesh = root.push(json::Mesh {
        name: Some("page".into()),
        primitives,
        weights: Some(vec![0.0; frames - 1]),
        extensions: None,
        extras: Some(serde_json::value::to_raw_value(&d.extras).expect("extras serialise")),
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
    let weights = sparse_weights(
        &mut root,
        d.weights,
        weight_indices.expect("a weight indices view"),
        weight_values.expect("a weight values view"),
    );
    root.push(animation(
        node,
        times.expect("a times view"),
        weights,
        d.interpolation,
    ));
    root
}

/// `values` as JSON numbers, each written as the shortest decimal that reads back as the
/// same `f32` (`0.108`, not the `0.10800000280141830` of its exact `f64` value): a glTF
/// reader takes accessor bounds as `f32`. Where reading the short form as `f64` and rounding
/// that to `f32` would not give the value back, the exact value is written.
pub(super) fn numbers(values: &[f32]) -> json::Value {
    values
        .iter()
        .map(|&v| {
            let short: f64 = v.to_string().parse().expect("a float's own digits parse");
            json::Value::from(if short as f32 == v { short } else { f64::from(v) })
        })
        .collect()
}

/// An extension object named `EXT_meshopt_compression`, holding `value`.
fn extension(value: serde_json::Value) -> serde_json::Map<String, serde_json::Value> {
    serde_json::Map::from_iter([(meshopt::EXTENSION.to_owned(), value)])
}

/// The buffer-view target of a view's content: vertex attributes and indices have one,
/// images and animation data none.
fn target(content: Content) -> Option<Target> {
    match content {
        Content::Indices { .. } => Some(Target::ElementArrayBuffer),
        Content::Positions | Content::Normals | Content::Uvs | Content::Targets { .. } => {
            Some(Target::ArrayBuffer)
        }
        Content::Image(_) | Content::Times | Content::WeightIndices | Content::WeightValues => None,
    }
}

/// An accessor of `count` elements at `offset` in `view`, its bounds written as the
/// shortest decimals that read back as the same `f32`.
pub(crate) fn accessor(
    root: &mut json::Root,
    view: json::Index<json::buffer::View>,
    offset: u64,
    count: usize,
    component: C,
    type_: T,
    bounds: Option<Bounds>,
) -> json::Index<json::Accessor> {
    let (min, max) = match bounds {
        Some((lo, hi)) => (Some(numbers(&lo)), Some(numbers(&hi))),
        None => (None, None),
    };
    root.push(json::Accessor {
        buffer_view: Some(view),
        byte_offset: (offset > 0).then_some(USize64(offset)),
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

/// The images and their textures (one sampler for all), by the name of the part they are
/// printed on. An image is in the buffer view `embedded` names for it, or a file beside the
/// `.gltf`.
fn textures(
    root: &mut json::Root,
    images: &[Image],
    companions: Option<&Companions>,
    embedded: &BTreeMap<usize, json::Index<json::buffer::View>>,
) -> BTreeMap<&'static str, json::Index<json::Texture>> {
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
    for (i, image) in images.iter().enumerate() {
        let buffer_view = embedded.get(&i).copied();
        let uri = match (buffer_view, companions) {
            (None, Some(c)) => Some(uri_escape(&image.file_name(&c.stem))),
            _ => None,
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
    textures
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

/// The animation "turn": one sampler on the node's morph weights.
fn animation(
    node: json::Index<json::Node>,
    times: json::Index<json::Accessor>,
    weights: json::Index<json::Accessor>,
    interpolation: Interpolation,
) -> json::Animation {
    let interpolation = match interpolation {
        Interpolation::Cubic => json::animation::Interpolation::CubicSpline,
        Interpolation::Linear => json::animation::Interpolation::Linear,
        Interpolation::Step => json::animation::Interpolation::Step,
    };
    json::Animation {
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
    }
}

/// Percent-encodes a file name for use as a relative URI.
pub(crate) fn uri_escape(name: &str) -> String {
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
    fn bounds_are_the_shortest_decimals_that_read_back_as_the_same_f32() {
        let values = [
            0.108f32,
            -0.175,
            1e-7,
            3.4028235e38,
            f32::MIN_POSITIVE,
            0.0,
            -0.0,
            1.0 / 3.0,
        ];
        let json = numbers(&values);
        let text = serde_json::to_string(&json).unwrap();
        assert!(text.starts_with("[0.108,-0.175,"), "{text}");
        let back: Vec<f32> = serde_json::from_str::<Vec<f64>>(&text)
            .unwrap()
            .into_iter()
            .map(|v| v as f32)
            .collect();
        assert_eq!(back.len(), values.len());
        for (b, v) in back.iter().zip(values) {
            assert_eq!(b.to_bits(), v.to_bits(), "{text}");
        }
    }

    #[test]
    fn uri_escape_keeps_plain_names_and_escapes_the_rest() {
        for (name, uri) in [
            ("page.bin", "page.bin"),
            ("my page#1.bin", "my%20page%231.bin"),
            ("é.bin", "%C3%A9.bin"),
        ] {
            assert_eq!(uri_escape(name), uri);
        }
    }
}
