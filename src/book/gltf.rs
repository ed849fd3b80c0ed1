//! The book as glTF: one buffer (the leaf's shape and morph targets once, the boards, the
//! clips' keys, the images), and the JSON that places a node pair on the axle for every leaf
//! and names a clip for every turn.
//!
//! The whole asset is built in memory: the leaf's data is a page's worth (about a megabyte on
//! the default grid) whatever the number of leaves, and the images, checked against the
//! memory budget when read, are the rest.

use super::Plan;
use super::motion::{self, SpinKeys};
use crate::gltf::glb;
use crate::gltf::json::{Bounds, accessor, uri_escape};
use crate::files::Control;
use crate::files::images::Image;
use crate::files::staging::Staging;
use crate::format::Format;
use crate::model::mesh::Part;
use crate::{Error, Result, limits};
use glam::{DVec3, DVec4, Vec3};
use gltf_json as json;
use json::accessor::{ComponentType as C, Type as T};
use json::buffer::Target;
use json::validation::Checked::Valid;
use json::validation::USize64;
use serde::Serialize;
use std::collections::BTreeMap;
use std::f64::consts::PI;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The asset: its JSON and its one buffer.
struct Asset {
    json: Vec<u8>,
    bin: Vec<u8>,
}

/// Where a `.gltf`'s buffer and image copies go (none for a `.glb`).
struct Companions {
    stem: String,
}

impl Companions {
    fn bin(&self) -> String {
        format!("{}.bin", self.stem)
    }

    /// The copy of image `name` (`page_0001`, `front_cover`) beside the `.gltf`.
    fn image(&self, name: &str, image: &Image) -> String {
        format!("{}_{name}.{}", self.stem, image.extension)
    }
}

/// Builds the JSON root and the buffer together.
struct Builder {
    root: json::Root,
    bin: Vec<u8>,
    buffer: json::Index<json::Buffer>,
}

/// Per-component minimum and maximum of `values`.
fn bounds(values: &[Vec3]) -> (Vec<f32>, Vec<f32>) {
    let lo = values.iter().fold(Vec3::splat(f32::INFINITY), |a, v| a.min(*v));
    let hi = values
        .iter()
        .fold(Vec3::splat(f32::NEG_INFINITY), |a, v| a.max(*v));
    (lo.to_array().to_vec(), hi.to_array().to_vec())
}

impl Builder {
    fn new(companions: Option<&Companions>) -> Builder {
        let mut root = json::Root {
            asset: json::Asset {
                version: "2.0".into(),
                generator: Some(format!("pagecurl {}", env!("CARGO_PKG_VERSION"))),
                ..Default::default()
            },
            ..Default::default()
        };
        let buffer = root.push(json::Buffer {
            byte_length: USize64(0),
            name: None,
            uri: companions.map(|c| uri_escape(&c.bin())),
            extensions: None,
            extras: None,
        });
        Builder {
            root,
            bin: Vec::new(),
            buffer,
        }
    }

    /// A buffer view of `bytes`, 4-byte aligned.
    fn view(&mut self, bytes: &[u8], target: Option<Target>) -> json::Index<json::buffer::View> {
        while !self.bin.len().is_multiple_of(4) {
            self.bin.push(0);
        }
        let offset = self.bin.len() as u64;
        self.bin.extend_from_slice(bytes);
        self.root.push(json::buffer::View {
            buffer: self.buffer,
            byte_length: USize64(bytes.len() as u64),
            byte_offset: (offset > 0).then_some(USize64(offset)),
            byte_stride: None,
            name: None,
            target: target.map(Valid),
            extensions: None,
            extras: None,
        })
    }

    /// An accessor of `count` elements on its own view of `bytes`.
    fn accessor(
        &mut self,
        bytes: &[u8],
        target: Option<Target>,
        count: usize,
        component: C,
        type_: T,
        minmax: Option<Bounds>,
    ) -> json::Index<json::Accessor> {
        let view = self.view(bytes, target);
        accessor(&mut self.root, view, 0, count, component, type_, minmax)
    }

    /// A VEC3 vertex attribute, with bounds when `bounded` (POSITION must have them).
    fn vec3s(&mut self, values: &[Vec3], bounded: bool) -> json::Index<json::Accessor> {
        let bytes: Vec<u8> = values
            .iter()
            .flat_map(|v| v.to_array())
            .flat_map(f32::to_le_bytes)
            .collect();
        let minmax = bounded.then(|| bounds(values));
        self.accessor(
            &bytes,
            Some(Target::ArrayBuffer),
            values.len(),
            C::F32,
            T::Vec3,
            minmax,
        )
    }

    fn uvs(&mut self, uvs: &[[f32; 2]]) -> json::Index<json::Accessor> {
        let bytes: Vec<u8> = uvs.iter().flatten().flat_map(|v| v.to_le_bytes()).collect();
        self.accessor(
            &bytes,
            Some(Target::ArrayBuffer),
            uvs.len(),
            C::F32,
            T::Vec2,
            None,
        )
    }

    fn indices(&mut self, triangles: &[[u32; 3]], vertices: usize) -> json::Index<json::Accessor> {
        let wide = vertices > usize::from(u16::MAX);
        let bytes: Vec<u8> = if wide {
            triangles.iter().flatten().flat_map(|i| i.to_le_bytes()).collect()
        } else {
            triangles
                .iter()
                .flatten()
                .flat_map(|&i| (i as u16).to_le_bytes())
                .collect()
        };
        let component = if wide { C::U32 } else { C::U16 };
        let count = 3 * triangles.len();
        self.accessor(
            &bytes,
            Some(Target::ElementArrayBuffer),
            count,
            component,
            T::Scalar,
            None,
        )
    }

    /// A float scalar or vector animation accessor (times carry their bounds).
    fn floats(&mut self, values: &[f32], type_: T, bounded: bool) -> json::Index<json::Accessor> {
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let per = match type_ {
            T::Vec4 => 4,
            _ => 1,
        };
        let minmax = bounded.then(|| {
            let lo = values.iter().copied().fold(f32::INFINITY, f32::min);
            let hi = values.iter().copied().fold(f32::NEG_INFINITY, f32::max);
            (vec![lo], vec![hi])
        });
        self.accessor(&bytes, None, values.len() / per, C::F32, type_, minmax)
    }
}

/// A mesh's shared vertex data: attributes and each part's indices.
#[derive(Clone)]
struct Shape {
    attributes: BTreeMap<json::validation::Checked<json::mesh::Semantic>, json::Index<json::Accessor>>,
    parts: Vec<(Part, json::Index<json::Accessor>)>,
    targets: Vec<json::mesh::MorphTarget>,
}

impl Shape {
    /// A mesh of one primitive: the leaf's `part`, in `material`.
    ///
    /// One primitive a mesh, so that the node showing it is itself the mesh in engines that
    /// make a group of a mesh's primitives: three.js names a shared mesh's primitives after
    /// the mesh, the same in every leaf, and binds a clip's weights by those names, so every
    /// clip would curl the first leaf that shows the mesh.
    fn part_mesh(
        &self,
        part: Part,
        name: String,
        material: json::Index<json::Material>,
        extras: Option<&serde_json::value::RawValue>,
    ) -> json::Mesh {
        let &(_, indices) = self
            .parts
            .iter()
            .find(|(p, _)| *p == part)
            .expect("a part of the leaf");
        json::Mesh {
            name: Some(name),
            primitives: vec![json::mesh::Primitive {
                attributes: self.attributes.clone(),
                indices: Some(indices),
                material: Some(material),
                mode: Valid(json::mesh::Mode::Triangles),
                targets: (!self.targets.is_empty()).then(|| self.targets.clone()),
                extensions: None,
                extras: None,
            }],
            weights: (!self.targets.is_empty()).then(|| vec![0.0; self.targets.len()]),
            extensions: None,
            extras: extras.map(|e| e.to_owned()),
        }
    }
}

fn part_slot(part: Part) -> usize {
    match part {
        Part::Front => 0,
        Part::Back => 1,
        Part::Rim => 2,
    }
}

/// A board: a box from its binding edge (x = 0) to `extends` × its width (x positive or
/// negative), y from 0 to its height, z from 0 to its thickness; its top face reads as a
/// page's front does, its bottom as a page's back. Vertices: top, bottom, then the four
/// sides; positions and normals in output coordinates.
pub(super) struct BoardMesh {
    pub(super) positions: Vec<Vec3>,
    pub(super) normals: Vec<Vec3>,
    pub(super) uvs: Vec<[f32; 2]>,
    pub(super) parts: [(Part, Vec<[u32; 3]>); 3],
}

pub(super) fn board_mesh(width: f64, height: f64, thickness: f64, extends: f64, plan: &Plan) -> BoardMesh {
    let map = |p: DVec3| plan.book.orientation.map(p.as_vec3());
    let (w, h, t) = (width * extends, height, thickness);
    let corner = |x: f64, y: f64, z: f64| DVec3::new(x, y, z);
    // Each face's corners counter-clockwise seen from outside (for `extends` 1), with its
    // outward normal.
    let faces: [([DVec3; 4], DVec3); 6] = [
        (
            [
                corner(0.0, 0.0, t),
                corner(w, 0.0, t),
                corner(w, h, t),
                corner(0.0, h, t),
            ],
            DVec3::Z,
        ),
        (
            [
                corner(0.0, 0.0, 0.0),
                corner(0.0, h, 0.0),
                corner(w, h, 0.0),
                corner(w, 0.0, 0.0),
            ],
            DVec3::NEG_Z,
        ),
        (
            [
                corner(0.0, 0.0, 0.0),
                corner(w, 0.0, 0.0),
                corner(w, 0.0, t),
                corner(0.0, 0.0, t),
            ],
            DVec3::NEG_Y,
        ),
        (
            [
                corner(w, 0.0, 0.0),
                corner(w, h, 0.0),
                corner(w, h, t),
                corner(w, 0.0, t),
            ],
            DVec3::X * extends,
        ),
        (
            [
                corner(w, h, 0.0),
                corner(0.0, h, 0.0),
                corner(0.0, h, t),
                corner(w, h, t),
            ],
            DVec3::Y,
        ),
        (
            [
                corner(0.0, h, 0.0),
                corner(0.0, 0.0, 0.0),
                corner(0.0, 0.0, t),
                corner(0.0, h, t),
            ],
            DVec3::NEG_X * extends,
        ),
    ];
    let mut mesh = BoardMesh {
        positions: Vec::new(),
        normals: Vec::new(),
        uvs: Vec::new(),
        parts: [
            (Part::Front, Vec::new()),
            (Part::Back, Vec::new()),
            (Part::Rim, Vec::new()),
        ],
    };
    for (f, (corners, normal)) in faces.iter().enumerate() {
        let first = mesh.positions.len() as u32;
        for c in corners {
            mesh.positions.push(map(*c));
            mesh.normals.push(map(*normal));
            // Distance from the binding edge as a fraction of the width, and up the board.
            let (across, up) = ((c.x / w) as f32, (c.y / h) as f32);
            // The top reads as a page's front, the bottom as its back once turned over; a
            // board reaching the other way (a mirror image) reads from its other edge.
            let from_binding = (f == 0) == (extends > 0.0);
            let u = match f {
                0 | 1 if from_binding => across,
                0 | 1 => 1.0 - across,
                _ => 0.0,
            };
            mesh.uvs.push([u, 1.0 - up]);
        }
        let (a, b, c, d) = (first, first + 1, first + 2, first + 3);
        let mut tris = [[a, b, c], [a, c, d]];
        if extends < 0.0 {
            // Mirrored: the same corners wind the other way.
            for t in &mut tris {
                t.swap(1, 2);
            }
        }
        mesh.parts[f.min(2)].1.extend(tris);
    }
    mesh
}

/// One image to write: its name in the asset, and the image.
struct Print<'a> {
    name: String,
    image: &'a Image,
}

/// A material: plain (a colour) or printed (white under an image).
fn material(
    name: String,
    color: [f32; 4],
    texture: Option<json::Index<json::Texture>>,
    roughness: f32,
) -> json::Material {
    json::Material {
        name: Some(name),
        pbr_metallic_roughness: json::material::PbrMetallicRoughness {
            base_color_factor: json::material::PbrBaseColorFactor(if texture.is_some() {
                [1.0; 4]
            } else {
                color
            }),
            base_color_texture: texture.map(|index| json::texture::Info {
                index,
                tex_coord: 0,
                extensions: None,
                extras: None,
            }),
            metallic_factor: json::material::StrengthFactor(0.0),
            roughness_factor: json::material::StrengthFactor(roughness),
            ..Default::default()
        },
        double_sided: false,
        ..Default::default()
    }
}

/// The linear colour of hard boards' cloth, and of soft card.
const CLOTH: [f32; 4] = [0.05, 0.09, 0.2, 1.0];
const CARD: [f32; 4] = [0.85, 0.82, 0.74, 1.0];

/// The covers' colour (linear RGB), as the asset's material has it.
pub(super) fn cover_colour(cover: super::Cover) -> Vec3 {
    let c = if cover == super::Cover::Hard { CLOTH } else { CARD };
    Vec3::new(c[0], c[1], c[2])
}

/// The book block of the scene's extras.
#[derive(Serialize)]
struct BookExtras {
    version: u32,
    leaves: usize,
    pages: usize,
    cover: &'static str,
    /// Metres.
    paper: f64,
    board: f64,
    margin: f64,
    spine: f64,
    axle: f64,
    direction: &'static str,
    orientation: &'static str,
    open_at: usize,
    turn: String,
    duration: f64,
    keys: usize,
    playback: PlaybackExtras,
    /// With a riffle clip: its first leaf, how many it turns, the seconds between their
    /// starts and the closest approach of two of them (metres).
    #[serde(skip_serializing_if = "Option::is_none")]
    riffle: Option<RiffleExtras>,
}

#[derive(Serialize)]
struct RiffleExtras {
    first: usize,
    leaves: usize,
    spacing: f64,
    closest: f64,
}

#[derive(Serialize)]
struct PlaybackExtras {
    interpolation: &'static str,
    rate_hz: f64,
    stretch: f64,
    position: f64,
    angle: f64,
}

#[derive(Serialize)]
struct SceneExtras {
    pagecurl: BookExtras,
}

#[derive(Serialize)]
struct MeshExtras {
    #[serde(rename = "targetNames")]
    target_names: Vec<String>,
}

/// The CUBICSPLINE output of one-hot weights for keys at `times` whose shapes are `shape[k]`
/// (`None`: the base shape, no weight), over `targets` targets.
fn weights_output(times: &[f64], shape: &[Option<usize>], targets: usize) -> Vec<f32> {
    let mut out = vec![0.0f32; 3 * times.len() * targets];
    for k in 0..times.len() {
        let block = |b: usize| 3 * k * targets + b * targets;
        let tangent = crate::playback::tangent(times, k);
        for b in [0, 2] {
            for &(i, c) in &tangent {
                if let Some(j) = shape[i] {
                    out[block(b) + j] += c as f32;
                }
            }
        }
        if let Some(j) = shape[k] {
            out[block(1) + j] = 1.0;
        }
    }
    out
}

/// The CUBICSPLINE output of rotation keys: in-tangent, value, out-tangent for each.
fn rotation_output(keys: &SpinKeys) -> Vec<f32> {
    let mut out = Vec::with_capacity(12 * keys.times.len());
    for (v, r) in keys.values.iter().zip(&keys.rates) {
        for q in [r, v, r] {
            out.extend(q.to_array().map(|c| c as f32));
        }
    }
    out
}

/// The node's rotation as glTF stores it, for a leaf at rest at `angle`.
fn rest_rotation(plan: &Plan, angle: f64) -> Option<json::scene::UnitQuaternion> {
    if angle == 0.0 {
        return None;
    }
    let q: DVec4 = plan.spin.quaternion(angle);
    // cos(π/2) is 6e-17: a half turn is exactly the axis.
    let q = if angle == PI {
        plan.spin.quaternion(PI).truncate().extend(0.0)
    } else {
        q
    };
    Some(json::scene::UnitQuaternion(q.as_vec4().to_array()))
}

fn translation(plan: &Plan, p: DVec3) -> Option<[f32; 3]> {
    let v = plan.place(p);
    (v != Vec3::ZERO).then(|| v.to_array())
}

/// One channel of a clip: the node, what of it moves, the sampler's input and output.
type Channel = (
    json::Index<json::Node>,
    json::animation::Property,
    json::Index<json::Accessor>,
    json::Index<json::Accessor>,
);

fn animation(name: String, channels: Vec<Channel>) -> json::Animation {
    let mut samplers: Vec<json::animation::Sampler> = Vec::new();
    let mut out = Vec::new();
    for (node, path, input, output) in channels {
        // Channels that play the same keys share a sampler.
        let i = match samplers
            .iter()
            .position(|s| s.input == input && s.output == output)
        {
            Some(i) => i,
            None => {
                samplers.push(json::animation::Sampler {
                    input,
                    output,
                    interpolation: Valid(json::animation::Interpolation::CubicSpline),
                    extensions: None,
                    extras: None,
                });
                samplers.len() - 1
            }
        };
        out.push(json::animation::Channel {
            sampler: json::Index::new(i as u32),
            target: json::animation::Target {
                node,
                path: Valid(path),
                extensions: None,
                extras: None,
            },
            extensions: None,
            extras: None,
        });
    }
    json::Animation {
        name: Some(name),
        channels: out,
        samplers,
        extensions: None,
        extras: None,
    }
}

/// Builds the asset: `companions` for a `.gltf` (images become files beside it, returned
/// with their names), none for a `.glb`.
fn build<'p>(plan: &'p Plan, companions: Option<&Companions>) -> (Asset, Vec<(String, &'p Image)>) {
    let book = plan.book;
    let layout = &plan.layout;
    let mut b = Builder::new(companions);
    let mut copies = Vec::new();

    // Images and their textures.
    let mut sampler = None;
    let mut texture = |b: &mut Builder, print: Print<'p>| -> json::Index<json::Texture> {
        let sampler = *sampler.get_or_insert_with(|| {
            b.root.push(json::texture::Sampler {
                mag_filter: Some(Valid(json::texture::MagFilter::Linear)),
                min_filter: Some(Valid(json::texture::MinFilter::LinearMipmapLinear)),
                wrap_s: Valid(json::texture::WrappingMode::ClampToEdge),
                wrap_t: Valid(json::texture::WrappingMode::ClampToEdge),
                name: None,
                extensions: None,
                extras: None,
            })
        });
        let (buffer_view, uri) = match companions {
            None => (Some(b.view(&print.image.bytes, None)), None),
            Some(c) => {
                let file = c.image(&print.name, print.image);
                let uri = uri_escape(&file);
                copies.push((file, print.image));
                (None, Some(uri))
            }
        };
        let source = b.root.push(json::Image {
            buffer_view,
            mime_type: buffer_view.map(|_| json::image::MimeType(print.image.mime.into())),
            name: Some(print.name.clone()),
            uri,
            extensions: None,
            extras: None,
        });
        b.root.push(json::Texture {
            name: Some(print.name),
            sampler: Some(sampler),
            source,
            extensions: None,
            extras: None,
        })
    };

    // The leaf's shape, once.
    let mesh = &plan.mesh;
    let vertices = mesh.vertex_count();
    let (base, base_normals) = &plan.shapes[0];
    let mut shape = Shape {
        attributes: BTreeMap::new(),
        parts: Vec::new(),
        targets: Vec::new(),
    };
    for part in mesh.parts() {
        let indices = b.indices(mesh.triangles(part), vertices);
        shape.parts.push((part, indices));
    }
    let positions = b.vec3s(base, true);
    let normals = b.vec3s(base_normals, false);
    let uvs = b.uvs(&mesh.uvs());
    shape
        .attributes
        .insert(Valid(json::mesh::Semantic::Positions), positions);
    shape
        .attributes
        .insert(Valid(json::mesh::Semantic::Normals), normals);
    shape
        .attributes
        .insert(Valid(json::mesh::Semantic::TexCoords(0)), uvs);
    let inner = &plan.shapes[1..plan.shapes.len() - 1];
    for (p, n) in inner {
        let dp: Vec<Vec3> = p.iter().zip(base).map(|(a, b)| *a - *b).collect();
        let dn: Vec<Vec3> = n.iter().zip(base_normals).map(|(a, b)| *a - *b).collect();
        let (pa, na) = (b.vec3s(&dp, true), b.vec3s(&dn, false));
        shape.targets.push(json::mesh::MorphTarget {
            positions: Some(pa),
            normals: Some(na),
            tangents: None,
        });
    }
    let targets = shape.targets.len();
    let target_names = MeshExtras {
        target_names: (1..=targets)
            .map(|k| format!("key_{}", crate::files::names::frame_label(k, plan.keys.len())))
            .collect(),
    };
    let mesh_extras = serde_json::value::to_raw_value(&target_names).expect("extras serialise");

    // Materials: plain paper shared, a printed page's its own.
    let paper: [json::Index<json::Material>; 3] = [Part::Front, Part::Back, Part::Rim].map(|part| {
        b.root.push(material(
            format!("paper {}", part.name()),
            crate::format::part_color(part, false),
            None,
            0.85,
        ))
    });
    let leaves = layout.leaves;
    let label = |i: usize| crate::files::names::frame_label(i - 1, leaves);
    let page_label = |p: usize| crate::files::names::frame_label(p - 1, 2 * leaves);
    let mut printed_material = |b: &mut Builder, p: usize| -> Option<json::Index<json::Material>> {
        let image = plan.page_images.get(p - 1)?.as_ref()?;
        let name = format!("page_{}", page_label(p));
        let t = texture(
            b,
            Print {
                name: name.clone(),
                image,
            },
        );
        Some(b.root.push(material(name, [1.0; 4], Some(t), 0.85)))
    };
    // Each leaf shows its parts (front, back, rim) as meshes of one primitive each: a plain
    // part's mesh is shared by every leaf, a printed side has one of its own.
    let mut plain_parts: [Option<json::Index<json::Mesh>>; 3] = [None; 3];
    let mut leaf_meshes: Vec<Vec<(Part, json::Index<json::Mesh>)>> = Vec::with_capacity(leaves);
    for i in 1..=leaves {
        let prints = [
            printed_material(&mut b, 2 * i - 1),
            printed_material(&mut b, 2 * i),
            None,
        ];
        let parts = mesh
            .parts()
            .into_iter()
            .map(|part| {
                let slot = part_slot(part);
                let mesh = match prints[slot] {
                    Some(material) => {
                        let name = format!("leaf_{} {}", label(i), part.name());
                        b.root
                            .push(shape.part_mesh(part, name, material, Some(&mesh_extras)))
                    }
                    None => *plain_parts[slot].get_or_insert_with(|| {
                        let name = format!("leaf {}", part.name());
                        b.root
                            .push(shape.part_mesh(part, name, paper[slot], Some(&mesh_extras)))
                    }),
                };
                (part, mesh)
            })
            .collect();
        leaf_meshes.push(parts);
    }

    // The clips' keys: a forward turn, and the same played backwards.
    let duration = book.duration;
    let n = plan.keys.len();
    let times: Vec<f64> = plan
        .keys
        .iter()
        .map(|&u| f64::from((u * duration) as f32))
        .collect();
    let back_times: Vec<f64> = (0..n)
        .map(|k| f64::from((duration - times[n - 1 - k]) as f32))
        .collect();
    let shape_of = |k: usize| (1..n - 1).contains(&k).then(|| k - 1);
    let turn_shapes: Vec<Option<usize>> = (0..n).map(shape_of).collect();
    let back_shapes: Vec<Option<usize>> = (0..n).map(|k| shape_of(n - 1 - k)).collect();
    let to_f32 = |v: &[f64]| v.iter().map(|&t| t as f32).collect::<Vec<f32>>();
    let turn_input = b.floats(&to_f32(&times), T::Scalar, true);
    let back_input = b.floats(&to_f32(&back_times), T::Scalar, true);
    let (turn_weights, back_weights) = if targets > 0 {
        (
            Some(b.floats(&weights_output(&times, &turn_shapes, targets), T::Scalar, false)),
            Some(b.floats(
                &weights_output(&back_times, &back_shapes, targets),
                T::Scalar,
                false,
            )),
        )
    } else {
        (None, None)
    };
    let (turn, size) = (&book.turn, book.size);
    // The rotation's keys are evenly spaced: backwards they fall at the same times.
    let spin_times: Vec<f32> = plan.spin_keys.times.iter().map(|&t| t as f32).collect();
    let spin_input = b.floats(&spin_times, T::Scalar, true);
    let spin_keys: Vec<f64> = plan.spin_keys.times.iter().map(|t| t / duration).collect();
    let back_spin = SpinKeys::new(
        &plan.spin,
        &spin_keys,
        duration,
        |u| motion::rotation_at(turn, size, 1.0 - u),
        |u| -motion::rotation_rate(turn, size, 1.0 - u),
    );
    let turn_rotation = b.floats(&rotation_output(&plan.spin_keys), T::Vec4, false);
    let back_rotation = b.floats(&rotation_output(&back_spin), T::Vec4, false);

    // The leaves' nodes: pivots on the axle, in a node placed there.
    let mut pivots = Vec::with_capacity(leaves);
    let mut leaf_parts = Vec::with_capacity(leaves);
    let mut scene_nodes = Vec::new();
    let mut clips = Vec::new();
    for i in 1..=leaves {
        let parts: Vec<json::Index<json::Node>> = (leaf_meshes[i - 1].iter())
            .map(|&(part, mesh)| {
                b.root.push(json::Node {
                    name: Some(format!("sheet_{} {}", label(i), part.name())),
                    mesh: Some(mesh),
                    ..Default::default()
                })
            })
            .collect();
        let sheet = b.root.push(json::Node {
            name: Some(format!("sheet_{}", label(i))),
            children: Some(parts.clone()),
            translation: translation(plan, layout.binding(i) - DVec3::new(0.0, 0.0, 0.5 * layout.paper)),
            ..Default::default()
        });
        let turned = i <= plan.turned;
        let pivot = b.root.push(json::Node {
            name: Some(format!("leaf_{}", label(i))),
            rotation: rest_rotation(plan, if turned { PI } else { 0.0 }),
            children: Some(vec![sheet]),
            ..Default::default()
        });
        pivots.push(pivot);
        use json::animation::Property::{MorphTargetWeights as Weights, Rotation};
        for (clip, input, rotation, weights) in [
            ("turn", turn_input, turn_rotation, turn_weights),
            ("back", back_input, back_rotation, back_weights),
        ] {
            let mut channels = vec![(pivot, Rotation, spin_input, rotation)];
            if let Some(w) = weights {
                channels.extend(parts.iter().map(|&part| (part, Weights, input, w)));
            }
            clips.push(animation(format!("{clip}_{}", label(i)), channels));
        }
        leaf_parts.push(parts);
    }

    let block = b.root.push(json::Node {
        name: Some("text block".into()),
        translation: translation(plan, layout.axle_point()),
        children: Some(pivots.clone()),
        ..Default::default()
    });
    scene_nodes.push(block);

    // The covers and the spine.
    if layout.covers {
        let (w, h) = layout.board_size();
        let t = layout.board;
        let cover_color = if book.cover == super::Cover::Hard {
            CLOTH
        } else {
            CARD
        };
        let cover_rim = if book.cover == super::Cover::Hard {
            CLOTH
        } else {
            crate::format::part_color(Part::Rim, false)
        };
        let plain_cover = b.root.push(material("cover".into(), cover_color, None, 0.7));
        let cover_edge = b.root.push(material("cover edge".into(), cover_rim, None, 0.7));
        let mut cover_material = |b: &mut Builder, slot: usize, name: &str| -> json::Index<json::Material> {
            match &plan.cover_images[slot] {
                Some(image) => {
                    let t = texture(
                        b,
                        Print {
                            name: name.replace(' ', "_"),
                            image,
                        },
                    );
                    b.root.push(material(name.into(), [1.0; 4], Some(t), 0.7))
                }
                None => plain_cover,
            }
        };
        // Slots: front, inside front, inside back, back (as CoverImages).
        let front_top = cover_material(&mut b, 1, "inside front cover");
        let front_bottom = cover_material(&mut b, 0, "front cover");
        let back_top = cover_material(&mut b, 2, "inside back cover");
        let back_bottom = cover_material(&mut b, 3, "back cover");
        let board = |b: &mut Builder, name: &str, width: f64, extends: f64, top, bottom| {
            let m = board_mesh(width, h, t, extends * plan.sign, plan);
            let positions = b.vec3s(&m.positions, true);
            let normals = b.vec3s(&m.normals, false);
            let uvs = b.uvs(&m.uvs);
            let mut attributes = BTreeMap::new();
            attributes.insert(Valid(json::mesh::Semantic::Positions), positions);
            attributes.insert(Valid(json::mesh::Semantic::Normals), normals);
            attributes.insert(Valid(json::mesh::Semantic::TexCoords(0)), uvs);
            let materials = [top, bottom, cover_edge];
            let primitives = m
                .parts
                .iter()
                .map(|(part, tris)| json::mesh::Primitive {
                    attributes: attributes.clone(),
                    indices: Some(b.indices(tris, m.positions.len())),
                    material: Some(materials[part_slot(*part)]),
                    mode: Valid(json::mesh::Mode::Triangles),
                    targets: None,
                    extensions: None,
                    extras: None,
                })
                .collect();
            b.root.push(json::Mesh {
                name: Some(name.into()),
                primitives,
                weights: None,
                extensions: None,
                extras: None,
            })
        };
        let back_mesh = board(&mut b, "back cover", w, 1.0, back_top, back_bottom);
        let spine_mesh = board(&mut b, "spine", layout.gap, -1.0, plain_cover, plain_cover);
        let front_mesh = board(&mut b, "front cover", w, -1.0, front_top, front_bottom);
        let m = layout.margin;
        let back = b.root.push(json::Node {
            name: Some("back cover".into()),
            mesh: Some(back_mesh),
            translation: translation(plan, DVec3::new(0.5 * layout.gap, -m, 0.0)),
            ..Default::default()
        });
        let board_offset = translation(plan, DVec3::new(0.0, -m, -t));
        let front = b.root.push(json::Node {
            name: Some("front cover".into()),
            mesh: Some(front_mesh),
            translation: board_offset,
            ..Default::default()
        });
        let front_hinge = b.root.push(json::Node {
            name: Some("front cover hinge".into()),
            translation: translation(plan, layout.cover_hinge()),
            children: Some(vec![front]),
            ..Default::default()
        });
        let spine = b.root.push(json::Node {
            name: Some("spine".into()),
            mesh: Some(spine_mesh),
            translation: board_offset,
            ..Default::default()
        });
        let spine_hinge = b.root.push(json::Node {
            name: Some("spine hinge".into()),
            translation: translation(plan, layout.spine_hinge()),
            children: Some(vec![spine, front_hinge]),
            ..Default::default()
        });
        scene_nodes.extend([back, spine_hinge]);
        // Closing: the board lifts, the spine follows; opening is closing backwards. Keys
        // evenly spaced, as many as keep the board's far edge within the bound's share.
        let reach = layout.gap + w;
        let bound = book.max_error.unwrap_or(crate::keying::Bound::default().position);
        let good = |e: f64| e * reach / book.size.height <= motion::ROTATION_SHARE * bound;
        let board_close = motion::even_keys(
            &plan.spin,
            duration,
            |u| motion::hinges(u).1,
            |u| motion::hinge_rates(u).1,
            good,
        );
        let keys: Vec<f64> = board_close.times.iter().map(|t| t / duration).collect();
        let cover_times: Vec<f32> = board_close.times.iter().map(|&t| t as f32).collect();
        let input = b.floats(&cover_times, T::Scalar, true);
        use json::animation::Property::Rotation;
        for (clip, closing) in [("open", false), ("close", true)] {
            let at = move |u: f64| if closing { u } else { 1.0 - u };
            let dir = if closing { 1.0 } else { -1.0 };
            let spine_keys = SpinKeys::new(
                &plan.spin,
                &keys,
                duration,
                |u| motion::hinges(at(u)).0,
                |u| dir * motion::hinge_rates(at(u)).0,
            );
            let board_keys = SpinKeys::new(
                &plan.spin,
                &keys,
                duration,
                |u| motion::hinges(at(u)).1,
                |u| dir * motion::hinge_rates(at(u)).1,
            );
            let spine_out = b.floats(&rotation_output(&spine_keys), T::Vec4, false);
            let board_out = b.floats(&rotation_output(&board_keys), T::Vec4, false);
            clips.push(animation(
                clip.into(),
                vec![
                    (spine_hinge, Rotation, input, spine_out),
                    (front_hinge, Rotation, input, board_out),
                ],
            ));
        }
    }

    // The riffle: its leaves turn as their turn_ clips do, each a spacing later than the
    // one before, on the turn's own outputs with its times shifted.
    if book.riffle > 0 {
        use json::animation::Property::{MorphTargetWeights as Weights, Rotation};
        let spacing = book.riffle_spacing();
        let mut channels = Vec::new();
        for (j, leaf) in book.riffle_leaves().enumerate() {
            let shift = j as f64 * spacing;
            let shifted = |times: &mut dyn Iterator<Item = f64>| -> Vec<f32> {
                times.map(|t| (t + shift) as f32).collect()
            };
            let spin = b.floats(
                &shifted(&mut plan.spin_keys.times.iter().copied()),
                T::Scalar,
                true,
            );
            channels.push((pivots[leaf - 1], Rotation, spin, turn_rotation));
            if let Some(w) = turn_weights {
                let curl = b.floats(&shifted(&mut times.iter().copied()), T::Scalar, true);
                channels.extend(leaf_parts[leaf - 1].iter().map(|&part| (part, Weights, curl, w)));
            }
        }
        clips.push(animation("riffle".into(), channels));
    }

    let extras = SceneExtras {
        pagecurl: BookExtras {
            version: 1,
            leaves,
            pages: 2 * leaves,
            cover: book.cover.name(),
            paper: layout.paper,
            board: layout.board,
            margin: layout.margin,
            spine: layout.gap,
            axle: layout.axle,
            direction: book.direction.name(),
            orientation: book.orientation.name(),
            open_at: book.open_at,
            turn: book.turn.label(),
            duration,
            keys: n,
            playback: PlaybackExtras {
                interpolation: "CUBICSPLINE",
                rate_hz: crate::playback::RATE_HZ,
                stretch: plan.playback.stretch,
                position: plan.playback.position,
                angle: plan.angle_error,
            },
            riffle: (book.riffle > 0).then(|| RiffleExtras {
                first: *book.riffle_leaves().start(),
                leaves: book.riffle,
                spacing: book.riffle_spacing(),
                closest: plan.riffle_gap.unwrap_or(f64::NAN),
            }),
        },
    };
    let root_node = b.root.push(json::Node {
        name: Some("book".into()),
        children: Some(scene_nodes),
        ..Default::default()
    });
    let scene = b.root.push(json::Scene {
        name: Some("book".into()),
        nodes: vec![root_node],
        extensions: None,
        extras: Some(serde_json::value::to_raw_value(&extras).expect("extras serialise")),
    });
    b.root.scene = Some(scene);
    for clip in clips {
        b.root.push(clip);
    }
    while !b.bin.len().is_multiple_of(4) {
        b.bin.push(0);
    }
    b.root.buffers[0].byte_length = USize64(b.bin.len() as u64);
    let json = serde_json::to_vec(&b.root).expect("glTF JSON serialises");
    (Asset { json, bin: b.bin }, copies)
}

impl Asset {
    fn glb_len(&self) -> u64 {
        glb::len(self.json.len() as u64, self.bin.len() as u64)
    }

    fn write_glb(&self, w: &mut dyn Write) -> std::io::Result<()> {
        glb::write_head(w, &self.json, self.bin.len() as u64)?;
        w.write_all(&self.bin)
    }
}

fn check_size(format: Format, bytes: u64) -> Result<()> {
    if bytes > limits::GLTF_MAX_BYTES {
        return Err(Error::TooLarge {
            format: format.name(),
            bytes,
            limit: limits::GLTF_MAX_BYTES,
        });
    }
    Ok(())
}

/// Writes the book as a `.glb` into `w`; returns its length.
pub(super) fn write_glb(w: &mut impl Write, plan: &Plan) -> Result<u64> {
    let (asset, _) = build(plan, None);
    let len = asset.glb_len();
    check_size(Format::Glb, len)?;
    asset
        .write_glb(w)
        .map_err(|e| crate::files::io_error_at(None, e))?;
    Ok(len)
}

/// Writes the book to `path` as `format` (`.glb`, or `.gltf` with `STEM.bin` and the images
/// beside it), all files put in place together.
pub(super) fn export(
    path: &Path,
    format: Format,
    plan: &Plan,
    control: &Control,
) -> Result<(u64, Vec<PathBuf>)> {
    let mut staging = Staging::default();
    let mut bytes = 0;
    match format {
        Format::Gltf => {
            let companions = Companions {
                stem: crate::files::names::file_stem(path),
            };
            let (asset, copies) = build(plan, Some(&companions));
            let total = asset.json.len() as u64
                + asset.bin.len() as u64
                + copies.iter().map(|c| c.1.bytes.len() as u64).sum::<u64>();
            check_size(format, total)?;
            bytes += staging.write(&path.with_file_name(companions.bin()), |w| {
                w.write_all(&asset.bin)
            })?;
            for (name, image) in copies {
                bytes += staging.write(&path.with_file_name(name), |w| w.write_all(&image.bytes))?;
            }
            bytes += staging.write(path, |w| w.write_all(&asset.json))?;
        }
        _ => {
            let (asset, _) = build(plan, None);
            check_size(format, asset.glb_len())?;
            bytes += staging.write(path, |w| asset.write_glb(w))?;
        }
    }
    control.check().map_err(|e| crate::files::io_error(path, e))?;
    let files = staging.commit()?;
    Ok((bytes, files))
}
