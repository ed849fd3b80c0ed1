//! The page's JSON, on the glTF layer: the buffer views its plan lays out, an accessor on
//! each (one a vertex set), the images, materials, the mesh with its morph targets, and the
//! animation that plays them.

use super::views::{Content, PagePlan};
use super::weights::Weights;
use crate::files::images::Image;
use crate::format::names;
use crate::format::sidecar::Sidecar;
use crate::gltf::animation::Clip;
use crate::gltf::json::{Bounds, ZeroOffset, accessor, sparse_floats, uri_escape};
use crate::gltf::material::{ImageAt, PAPER_ROUGHNESS, Textures, material};
use crate::gltf::write::Companions;
use crate::model::mesh::Part;
use crate::options::Interpolation;
use gltf_json as json;
use json::accessor::{ComponentType as C, Type as T};
use json::validation::Checked::Valid;
use serde::Serialize;
use std::collections::BTreeMap;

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
    pub(super) weights: &'a Weights,
    /// The mesh's extras.
    pub(super) extras: MeshExtras,
}

/// The asset's JSON, as bytes.
pub(super) fn to_bytes(plan: &PagePlan, described: Described) -> Vec<u8> {
    crate::gltf::json::to_bytes(&root(plan, described))
}

/// The asset's JSON root.
fn root(plan: &PagePlan, d: Described) -> json::Root {
    let mut root = crate::gltf::json::root();
    let uri = d.companions.map(|c| uri_escape(&c.bin()));
    let views = crate::gltf::json::views(&mut root, &plan.buffer, uri, ZeroOffset::Stated);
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
    let mut dense_weights = None;
    let mut embedded = BTreeMap::new();
    let mut target_bounds = d.target_bounds.into_iter();
    // Compressed, UVs are 16-bit normalized integers (which glTF allows for TEXCOORD_n).
    let (uv_size, uv_component, uv_normalized) = match plan.buffer.fallback_len() {
        Some(_) => (4, C::U16, true),
        None => (8, C::F32, false),
    };
    let mut base_bounds = Some(d.base_bounds);
    for (planned, &view) in plan.views().iter().zip(&views) {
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
            Content::Weights => {
                let count = d.weights.count;
                dense_weights = Some(accessor(&mut root, view, 0, count, C::F32, T::Scalar, None));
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
    // The images and their textures, by the name of the part they are printed on: in the
    // buffer view the plan gives each, or a file beside the `.gltf`.
    let mut textures = Textures::default();
    let mut printed = BTreeMap::new();
    for (i, image) in d.images.iter().enumerate() {
        let at = match (embedded.get(&i), d.companions) {
            (Some(&view), _) => ImageAt::View(view),
            (None, Some(c)) => ImageAt::File(c.image(image.part.name(), image)),
            (None, None) => unreachable!("a .glb embeds its images"),
        };
        let texture = textures.add(&mut root, names::page_print(image.part), image, at);
        printed.insert(image.part.name(), (texture, image));
    }
    let primitives = parts
        .into_iter()
        .map(|(part, indices)| {
            let print = printed.get(part.name()).copied();
            let color = crate::format::part_color(part, false);
            let name = match print {
                Some((_, image)) => names::printed_material(&names::paper(part), &image.bytes),
                None => names::paper(part),
            };
            let material = root.push(material(name, color, print.map(|p| p.0), PAPER_ROUGHNESS));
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
        name: Some(names::PAGE.into()),
        primitives,
        weights: Some(vec![0.0; plan.targets]),
        extensions: None,
        extras: Some(crate::gltf::json::extras(&d.extras)),
    });
    let node = root.push(json::Node {
        name: Some(names::PAGE.into()),
        mesh: Some(mesh),
        ..Default::default()
    });
    let scene = root.push(json::Scene {
        name: Some(names::SCENE.into()),
        nodes: vec![node],
        extensions: None,
        extras: None,
    });
    root.scene = Some(scene);
    let weights = dense_weights.unwrap_or_else(|| {
        sparse_floats(
            &mut root,
            d.weights.count,
            d.weights.entries.len(),
            d.weights.wide(),
            weight_indices.expect("a weight indices view"),
            weight_values.expect("a weight values view"),
        )
    });
    let mut clip = Clip::new(names::PAGE_CLIP.into(), d.interpolation);
    clip.channel(
        node,
        json::animation::Property::MorphTargetWeights,
        times.expect("a times view"),
        weights,
    );
    root.push(clip.into_json());
    root
}
