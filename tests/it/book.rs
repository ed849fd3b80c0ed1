//! The whole book, re-imported with the `gltf` crate (not with pagecurl's own code): every
//! clip is played at many instants as the glTF specification defines its samplers, with the
//! other leaves posed as the clips before it leave them, and the scene checked at each
//! instant: the turning leaf's paper unstretched, nothing of it inside any leaf at rest, a
//! board, the spine or the surface below; every leaf at rest lying flat on the one below it;
//! the turning leaf where the exact turn has it; the prints on the right leaves and sides.

use crate::common;

use common::temp_dir;
use glam::{DMat4, DQuat, DVec3};
use pagecurl::book::Flaw;
use pagecurl::{Book, Cover, Direction, Grid, Opt, Orientation, Pages, Turn};
use std::collections::BTreeMap;
use std::path::Path;

/// Penetration allowed for touching surfaces, metres: `f32` rounding of positions.
const TOUCH: f64 = 2e-6;

/// One channel of a clip: a node's rotation or weights, and its LINEAR or CUBICSPLINE keys.
#[derive(Clone, Debug)]
struct Channel {
    node: usize,
    rotation: bool,
    /// CUBICSPLINE (else LINEAR).
    cubic: bool,
    times: Vec<f64>,
    /// Per key, `width` floats each: CUBICSPLINE's in-tangent, value, out-tangent; LINEAR's
    /// value.
    values: Vec<f64>,
    width: usize,
}

impl Channel {
    /// The value at `time`, as glTF's sampler gives it: LINEAR, a straight blend of the keys
    /// either side (rotations: their slerp); CUBICSPLINE, the Hermite blend (rotations
    /// normalised).
    fn at(&self, time: f64) -> Vec<f64> {
        let (n, w) = (self.times.len(), self.width);
        let per = if self.cubic { 3 } else { 1 };
        let value = |k: usize, part: usize| &self.values[(per * k + part) * w..(per * k + part + 1) * w];
        let mid = per / 2;
        let out: Vec<f64> = if time <= self.times[0] {
            value(0, mid).to_vec()
        } else if time >= self.times[n - 1] {
            value(n - 1, mid).to_vec()
        } else if !self.cubic {
            let k = self.times.partition_point(|&t| t <= time) - 1;
            let s = (time - self.times[k]) / (self.times[k + 1] - self.times[k]);
            if self.rotation {
                let q = |k: usize| {
                    let v = value(k, 0);
                    DQuat::from_xyzw(v[0], v[1], v[2], v[3]).normalize()
                };
                return q(k).slerp(q(k + 1), s).to_array().to_vec();
            }
            (0..w)
                .map(|j| (1.0 - s) * value(k, 0)[j] + s * value(k + 1, 0)[j])
                .collect()
        } else {
            let k = self.times.partition_point(|&t| t <= time) - 1;
            let dt = self.times[k + 1] - self.times[k];
            let s = (time - self.times[k]) / dt;
            let (s2, s3) = (s * s, s * s * s);
            (0..w)
                .map(|j| {
                    (2.0 * s3 - 3.0 * s2 + 1.0) * value(k, 1)[j]
                        + dt * (s3 - 2.0 * s2 + s) * value(k, 2)[j]
                        + (-2.0 * s3 + 3.0 * s2) * value(k + 1, 1)[j]
                        + dt * (s3 - s2) * value(k + 1, 0)[j]
                })
                .collect()
        };
        if self.rotation {
            let norm = out.iter().map(|v| v * v).sum::<f64>().sqrt();
            out.iter().map(|v| v / norm).collect()
        } else {
            out
        }
    }

    fn end(&self) -> f64 {
        *self.times.last().unwrap()
    }
}

struct Node {
    name: String,
    parent: Option<usize>,
    translation: DVec3,
    rotation: DQuat,
    mesh: Option<usize>,
}

/// One primitive of a mesh: its material's name, its image's bytes, its triangles.
type Part = (String, Option<Vec<u8>>, Vec<[usize; 3]>);

/// A mesh: its vertices (every primitive shares them), targets, and its parts.
struct Mesh {
    positions: Vec<DVec3>,
    uvs: Vec<[f32; 2]>,
    targets: Vec<Vec<DVec3>>,
    /// Material name, its image's bytes, and the part's triangles.
    parts: Vec<Part>,
    /// The accessors of its attributes and targets, to see what is shared.
    accessors: Vec<usize>,
}

struct Scene {
    nodes: Vec<Node>,
    meshes: Vec<Mesh>,
    clips: BTreeMap<String, Vec<Channel>>,
    clip_order: Vec<String>,
    extras: serde_json::Value,
    /// Whether the book lies upright (its page frame is the output's) rather than flat.
    upright: bool,
}

/// A point of the output's coordinates in the book's page frame (x across, y along the
/// spine, z up), undoing the orientation the README gives.
fn unmap(p: DVec3, upright: bool) -> DVec3 {
    if upright { p } else { DVec3::new(p.x, -p.z, p.y) }
}

fn load(path: &Path) -> Scene {
    let (doc, buffers, _) = gltf::import(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let mut parent = vec![None; doc.nodes().count()];
    for n in doc.nodes() {
        for c in n.children() {
            parent[c.index()] = Some(n.index());
        }
    }
    let nodes: Vec<Node> = doc
        .nodes()
        .map(|n| {
            let (t, r, s) = n.transform().decomposed();
            assert_eq!(s, [1.0; 3], "no scale");
            Node {
                name: n.name().unwrap_or("").to_owned(),
                parent: parent[n.index()],
                translation: glam::Vec3::from_array(t).as_dvec3(),
                rotation: glam::Quat::from_array(r).as_dquat(),
                mesh: n.mesh().map(|m| m.index()),
            }
        })
        .collect();
    let image_bytes = |tex: gltf::Texture| -> Vec<u8> {
        match tex.source().source() {
            gltf::image::Source::View { view, .. } => {
                let buf = &buffers[view.buffer().index()];
                buf[view.offset()..view.offset() + view.length()].to_vec()
            }
            gltf::image::Source::Uri { uri, .. } => {
                std::fs::read(path.with_file_name(uri)).expect("image beside the .gltf")
            }
        }
    };
    let meshes: Vec<Mesh> = doc
        .meshes()
        .map(|m| {
            let prims: Vec<_> = m.primitives().collect();
            let first = &prims[0];
            let ids = |p: &gltf::Primitive| {
                let mut ids: Vec<usize> = p.attributes().map(|(_, a)| a.index()).collect();
                for t in p.morph_targets() {
                    ids.extend(t.positions().map(|a| a.index()));
                    ids.extend(t.normals().map(|a| a.index()));
                }
                ids
            };
            for p in &prims {
                assert_eq!(ids(p), ids(first), "primitives of a mesh share its vertices");
            }
            let r = first.reader(|b| Some(&buffers[b.index()]));
            let v = |a: [f32; 3]| glam::Vec3::from_array(a).as_dvec3();
            let positions = r.read_positions().unwrap().map(v).collect();
            let uvs = r
                .read_tex_coords(0)
                .map(|t| t.into_f32().collect())
                .unwrap_or_default();
            let targets = r
                .read_morph_targets()
                .map(|(dp, _, _)| dp.unwrap().map(v).collect())
                .collect();
            let parts = prims
                .iter()
                .map(|p| {
                    let r = p.reader(|b| Some(&buffers[b.index()]));
                    let idx: Vec<usize> = r.read_indices().unwrap().into_u32().map(|i| i as usize).collect();
                    let material = p.material();
                    let image = material
                        .pbr_metallic_roughness()
                        .base_color_texture()
                        .map(|info| image_bytes(info.texture()));
                    (
                        material.name().unwrap_or("").to_owned(),
                        image,
                        idx.chunks_exact(3).map(|c| [c[0], c[1], c[2]]).collect(),
                    )
                })
                .collect();
            Mesh {
                positions,
                uvs,
                targets,
                parts,
                accessors: ids(first),
            }
        })
        .collect();
    let mut clips = BTreeMap::new();
    let mut clip_order = Vec::new();
    for a in doc.animations() {
        let name = a.name().unwrap().to_owned();
        let channels = a
            .channels()
            .map(|c| {
                let cubic = match c.sampler().interpolation() {
                    gltf::animation::Interpolation::CubicSpline => true,
                    gltf::animation::Interpolation::Linear => false,
                    other => panic!("{name}: a {other:?} sampler"),
                };
                let per = if cubic { 3 } else { 1 };
                let r = c.reader(|b| Some(&buffers[b.index()]));
                let times: Vec<f64> = r.read_inputs().unwrap().map(f64::from).collect();
                let (values, width, rotation) = match r.read_outputs().unwrap() {
                    gltf::animation::util::ReadOutputs::Rotations(q) => {
                        (q.into_f32().flatten().map(f64::from).collect::<Vec<_>>(), 4, true)
                    }
                    gltf::animation::util::ReadOutputs::MorphTargetWeights(w) => {
                        let v: Vec<f64> = w.into_f32().map(f64::from).collect();
                        let width = v.len() / (per * times.len());
                        (v, width, false)
                    }
                    _ => panic!("{name}: only rotations and weights are animated"),
                };
                assert_eq!(values.len(), per * times.len() * width);
                Channel {
                    node: c.target().node().index(),
                    rotation,
                    cubic,
                    times,
                    values,
                    width,
                }
            })
            .collect();
        clip_order.push(name.clone());
        clips.insert(name, channels);
    }
    let (mut nodes, mut meshes) = (nodes, meshes);
    leaves_as_one_mesh(&mut nodes, &mut meshes, &mut clips);
    let scene = doc.default_scene().unwrap();
    let extras: serde_json::Value = serde_json::from_str(scene.extras().as_ref().unwrap().get()).unwrap();
    let upright = extras["pagecurl"]["orientation"] == "upright";
    Scene {
        nodes,
        meshes,
        clips,
        clip_order,
        extras,
        upright,
    }
}

/// A leaf's sheet node shows its parts (front, back, rim) through child nodes, a mesh of one
/// primitive each: they must read the same vertices and targets and be driven by the same
/// weights. Here each sheet gets one mesh of those parts, and the weights drive the sheet, so
/// that the checks see a leaf as one mesh.
fn leaves_as_one_mesh(
    nodes: &mut [Node],
    meshes: &mut Vec<Mesh>,
    clips: &mut BTreeMap<String, Vec<Channel>>,
) {
    let mut part_of = BTreeMap::new();
    for sheet in 0..nodes.len() {
        if !is_sheet(&nodes[sheet].name) {
            continue;
        }
        let parts: Vec<usize> = (0..nodes.len())
            .filter(|&c| nodes[c].parent == Some(sheet))
            .collect();
        let names: Vec<&str> = parts
            .iter()
            .map(|&c| nodes[c].name.rsplit(' ').next().unwrap())
            .collect();
        assert_eq!(names, ["front", "back", "rim"], "{}'s parts", nodes[sheet].name);
        assert!(
            nodes[sheet].mesh.is_none(),
            "{} shows its parts, not a mesh",
            nodes[sheet].name
        );
        let first = &meshes[nodes[parts[0]].mesh.unwrap()];
        let mut one = Mesh {
            positions: first.positions.clone(),
            uvs: first.uvs.clone(),
            targets: first.targets.clone(),
            parts: Vec::new(),
            accessors: first.accessors.clone(),
        };
        for &c in &parts {
            assert_eq!(nodes[c].translation, DVec3::ZERO);
            assert_eq!(nodes[c].rotation, DQuat::IDENTITY);
            let m = &meshes[nodes[c].mesh.unwrap()];
            assert_eq!(
                m.accessors, one.accessors,
                "the parts of a leaf share its vertices"
            );
            assert_eq!(m.parts.len(), 1, "one primitive a part");
            one.parts.push(m.parts[0].clone());
            part_of.insert(c, sheet);
        }
        meshes.push(one);
        nodes[sheet].mesh = Some(meshes.len() - 1);
    }
    for (name, channels) in clips.iter_mut() {
        let mut weights: BTreeMap<usize, Vec<&Channel>> = BTreeMap::new();
        for c in channels.iter().filter(|c| !c.rotation) {
            let sheet = *part_of
                .get(&c.node)
                .unwrap_or_else(|| panic!("{name}: weights on a leaf's part"));
            weights.entry(sheet).or_default().push(c);
        }
        let mut merged: Vec<Channel> = channels.iter().filter(|c| c.rotation).cloned().collect();
        for (sheet, parts) in weights {
            assert_eq!(parts.len(), 3, "{name}: every part of the leaf curls");
            assert!(
                parts
                    .iter()
                    .all(|c| c.times == parts[0].times && c.values == parts[0].values),
                "{name}: the parts of a leaf curl alike"
            );
            merged.push(Channel {
                node: sheet,
                ..parts[0].clone()
            });
        }
        *channels = merged;
    }
}

/// Whether a node is a leaf's sheet (`sheet_0001`), not one of its parts (`sheet_0001 rim`).
fn is_sheet(name: &str) -> bool {
    name.starts_with("sheet_") && !name.contains(' ')
}

/// Overrides of node rotations and weights: what the clips played so far hold.
#[derive(Clone, Default)]
struct Pose {
    rotations: BTreeMap<usize, DQuat>,
    weights: BTreeMap<usize, Vec<f64>>,
}

impl Pose {
    fn apply(&mut self, channels: &[Channel], time: f64) {
        for c in channels {
            let v = c.at(time);
            if c.rotation {
                self.rotations
                    .insert(c.node, DQuat::from_xyzw(v[0], v[1], v[2], v[3]));
            } else {
                self.weights.insert(c.node, v);
            }
        }
    }
}

impl Scene {
    fn world(&self, node: usize, pose: &Pose) -> DMat4 {
        let n = &self.nodes[node];
        let r = pose.rotations.get(&node).copied().unwrap_or(n.rotation);
        let local = DMat4::from_rotation_translation(r, n.translation);
        match n.parent {
            Some(p) => self.world(p, pose) * local,
            None => local,
        }
    }

    /// The world positions of `node`'s mesh in `pose`, in the book's page frame.
    fn vertices(&self, node: usize, pose: &Pose) -> Vec<DVec3> {
        let mesh = &self.meshes[self.nodes[node].mesh.unwrap()];
        let m = self.world(node, pose);
        let mut p = mesh.positions.clone();
        if let Some(w) = pose.weights.get(&node) {
            for (w, d) in w.iter().zip(&mesh.targets) {
                for (a, b) in p.iter_mut().zip(d) {
                    *a += *w * *b;
                }
            }
        }
        p.iter()
            .map(|v| unmap(m.transform_point3(*v), self.upright))
            .collect()
    }

    fn triangles(&self, node: usize) -> Vec<[usize; 3]> {
        let mesh = &self.meshes[self.nodes[node].mesh.unwrap()];
        mesh.parts.iter().flat_map(|p| p.2.iter().copied()).collect()
    }

    /// The leaves' sheet nodes (holding their meshes), leaf 1 first.
    fn sheets(&self) -> Vec<usize> {
        let mut sheets: Vec<(String, usize)> = self
            .nodes
            .iter()
            .enumerate()
            .filter(|(_, n)| is_sheet(&n.name))
            .map(|(i, n)| (n.name.clone(), i))
            .collect();
        sheets.sort();
        sheets.into_iter().map(|s| s.1).collect()
    }

    /// The sheets the riffle clip turns (their pivots are its channels' nodes), in order.
    fn riffled(&self) -> Vec<usize> {
        let driven: Vec<usize> = self.clips["riffle"].iter().map(|c| c.node).collect();
        (self.sheets().into_iter())
            .filter(|&s| self.nodes[s].parent.is_some_and(|p| driven.contains(&p)))
            .collect()
    }

    fn boards(&self) -> Vec<usize> {
        ["back cover", "spine", "front cover"]
            .iter()
            .filter_map(|n| self.nodes.iter().position(|x| x.name == *n))
            .collect()
    }

    /// The pose in which `clip` starts: every leaf before it turned (as its `turn_` clip
    /// ends), every leaf after it where its `turn_` clip starts, the covers open.
    fn before(&self, clip: &str) -> Pose {
        let leaves = self.sheets().len();
        // A riffle starts where its first leaf's turn does.
        let own = match clip {
            "riffle" => self
                .riffled()
                .first()
                .map(|&s| self.sheets().iter().position(|&x| x == s).unwrap() + 1),
            _ => clip.split('_').nth(1).map(|n| n.parse::<usize>().unwrap()),
        };
        let mut pose = Pose::default();
        for i in 1..=leaves {
            let channels = &self.clips[&format!("turn_{}", label(i, leaves))];
            let end = channels[0].end();
            let turned = own.is_some_and(|k| i < k || (i == k && clip.starts_with("back")));
            pose.apply(channels, if turned { end } else { 0.0 });
        }
        pose
    }
}

fn label(i: usize, n: usize) -> String {
    format!("{i:0width$}", width = n.to_string().len().max(4))
}

/// An axis-aligned box.
#[derive(Clone, Copy, Debug)]
struct Aabb {
    lo: DVec3,
    hi: DVec3,
}

impl Aabb {
    fn of(points: &[DVec3]) -> Aabb {
        Aabb {
            lo: points.iter().fold(DVec3::INFINITY, |a, p| a.min(*p)),
            hi: points.iter().fold(DVec3::NEG_INFINITY, |a, p| a.max(*p)),
        }
    }

    fn shrunk(self, by: f64) -> Aabb {
        Aabb {
            lo: self.lo + by,
            hi: self.hi - by,
        }
    }
}

/// Whether triangle `t` and box `b` overlap (their interiors, closed sets): the separating
/// axis test of Akenine-Möller, exact up to rounding.
fn triangle_overlaps(t: [DVec3; 3], b: Aabb) -> bool {
    let c = 0.5 * (b.lo + b.hi);
    let h = 0.5 * (b.hi - b.lo);
    if h.min_element() <= 0.0 {
        return false;
    }
    let v = t.map(|p| p - c);
    let e = [v[1] - v[0], v[2] - v[1], v[0] - v[2]];
    let separated = |axis: DVec3| -> bool {
        if axis.length_squared() < 1e-30 {
            return false;
        }
        let p = v.map(|x| x.dot(axis));
        let r = h.x * axis.x.abs() + h.y * axis.y.abs() + h.z * axis.z.abs();
        p.iter().copied().fold(f64::INFINITY, f64::min) > r
            || p.iter().copied().fold(f64::NEG_INFINITY, f64::max) < -r
    };
    for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
        if separated(axis) {
            return false;
        }
    }
    if separated(e[0].cross(e[1])) {
        return false;
    }
    for edge in e {
        for axis in [DVec3::X, DVec3::Y, DVec3::Z] {
            if separated(axis.cross(edge)) {
                return false;
            }
        }
    }
    true
}

/// What is wrong with the scene in `pose` while `moving` (mesh nodes) move: the resting
/// leaves must lie flat, each on the one below, in two stacks; the moving objects must stay
/// out of those stacks and the resting boards, and above the surface.
fn problems(scene: &Scene, pose: &Pose, moving: &[usize], paper: f64, what: &str) -> Vec<String> {
    let (blocks, mut out) = resting(scene, pose, moving, paper, what);
    out.extend(crossings(scene, pose, moving, &blocks, what));
    out
}

/// The leaves at rest (all but `moving`) as two stacks of boxes, and the boards, with what is
/// wrong with them: a leaf not flat, or not lying on the leaf or board below it.
fn resting(scene: &Scene, pose: &Pose, moving: &[usize], paper: f64, what: &str) -> (Vec<Aabb>, Vec<String>) {
    let mut out = Vec::new();
    let sheets = scene.sheets();
    let boards = scene.boards();
    // The resting leaves, as boxes (a flat leaf fills its box), in two stacks.
    let mut stacks: [Vec<(usize, Aabb)>; 2] = [Vec::new(), Vec::new()];
    for (i, &s) in sheets.iter().enumerate() {
        if moving.contains(&s) {
            continue;
        }
        let b = Aabb::of(&scene.vertices(s, pose));
        let centre = 0.5 * (b.lo + b.hi);
        if (b.hi.z - b.lo.z - paper).abs() > TOUCH {
            out.push(format!(
                "{what}: leaf {} at rest is not flat ({:e} m thick)",
                i + 1,
                b.hi.z - b.lo.z
            ));
        }
        stacks[usize::from(centre.x > 0.0)].push((i + 1, b));
    }
    let mut blocks: Vec<Aabb> = boards
        .iter()
        .filter(|b| !moving.contains(b))
        .map(|&b| Aabb::of(&scene.vertices(b, pose)))
        .collect();
    let surface = blocks.iter().map(|b| b.hi.z).fold(0.0, f64::max);
    for stack in &mut stacks {
        stack.sort_by(|a, b| a.1.lo.z.total_cmp(&b.1.lo.z));
        let mut top = surface;
        for (leaf, b) in stack.iter() {
            if (b.lo.z - top).abs() > TOUCH {
                out.push(format!(
                    "{what}: leaf {leaf} lies {:e} m off the leaf or board below it",
                    b.lo.z - top
                ));
            }
            top = b.hi.z;
        }
        if let (Some(first), Some(last)) = (stack.first(), stack.last()) {
            blocks.push(Aabb {
                lo: first.1.lo.min(last.1.lo),
                hi: first.1.hi.max(last.1.hi),
            });
        }
    }
    (blocks, out)
}

/// What of `moving` in `pose` goes below the surface or into any of `blocks`.
fn crossings(scene: &Scene, pose: &Pose, moving: &[usize], blocks: &[Aabb], what: &str) -> Vec<String> {
    let mut out = Vec::new();
    for &m in moving {
        let v = scene.vertices(m, pose);
        let low = v.iter().map(|p| p.z).fold(f64::INFINITY, f64::min);
        if low < -TOUCH {
            out.push(format!(
                "{what}: {} goes {:e} m below the surface",
                scene.nodes[m].name, -low
            ));
        }
        for (k, b) in blocks.iter().enumerate() {
            let b = b.shrunk(TOUCH);
            if let Some(t) = scene
                .triangles(m)
                .iter()
                .find(|t| triangle_overlaps(t.map(|i| v[i]), b))
            {
                out.push(format!(
                    "{what}: {} crosses block {k} ({:?}..{:?}) at triangle {t:?}",
                    scene.nodes[m].name, b.lo, b.hi
                ));
            }
        }
    }
    out
}

/// Plays every clip of the book at `path` at `rate` instants a second and halfway between
/// keys, and returns what is wrong (at most a few per clip), with the largest paper stretch
/// of a turning leaf.
fn play_all(path: &Path, book: &Book, rate: f64) -> (Vec<String>, f64) {
    play(path, book, rate, |_| true)
}

/// [`play_all`] for the clips `which` picks.
fn play(path: &Path, book: &Book, rate: f64, which: impl Fn(&str) -> bool) -> (Vec<String>, f64) {
    let scene = load(path);
    let g = ((book.grid.cols + 1) * (book.grid.rows + 1)) as usize;
    let mut out = Vec::new();
    let mut stretch = 0.0f64;
    let sheets = scene.sheets();
    for name in scene.clip_order.iter().filter(|n| which(n)) {
        let channels = &scene.clips[name];
        let moving: Vec<usize> = if name.starts_with("turn") || name.starts_with("back") {
            let i: usize = name[5..].parse().unwrap();
            vec![sheets[i - 1]]
        } else if name == "riffle" {
            scene.riffled()
        } else {
            scene
                .boards()
                .into_iter()
                .filter(|&b| scene.nodes[b].name != "back cover")
                .collect()
        };
        let end = channels.iter().map(Channel::end).fold(0.0, f64::max);
        let n = (rate * end).ceil() as usize;
        let mut instants: Vec<f64> = (0..=n).map(|k| end * k as f64 / n as f64).collect();
        instants.extend(channels[0].times.windows(2).map(|w| 0.5 * (w[0] + w[1])));
        // What does not move in the clip is checked once; what moves at every instant.
        let before = scene.before(name);
        let (blocks, mut found) = resting(&scene, &before, &moving, book.thickness, name);
        for &time in &instants {
            let mut pose = before.clone();
            pose.apply(channels, time);
            found.extend(crossings(
                &scene,
                &pose,
                &moving,
                &blocks,
                &format!("{name} at {time:.4}"),
            ));
            if name.starts_with("turn") || name.starts_with("back") || name == "riffle" {
                for &m in &moving {
                    stretch = stretch.max(paper_stretch(&scene, m, &pose, g));
                }
            }
        }
        found.truncate(3);
        out.extend(found);
    }
    (out, stretch)
}

/// The largest relative change of a mid-surface edge's length (halfway between the faces)
/// of leaf `sheet` in `pose`, against the flat leaf.
fn paper_stretch(scene: &Scene, sheet: usize, pose: &Pose, g: usize) -> f64 {
    let mesh = &scene.meshes[scene.nodes[sheet].mesh.unwrap()];
    let v = scene.vertices(sheet, pose);
    let mid = |i: usize| 0.5 * (v[i] + v[g + i]);
    let rest = |i: usize| 0.5 * (mesh.positions[i] + mesh.positions[g + i]);
    let mut worst = 0.0f64;
    for t in &mesh.parts[0].2 {
        for (a, b) in [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])] {
            let r = rest(a).distance(rest(b));
            worst = worst.max((mid(a).distance(mid(b)) - r).abs() / r);
        }
    }
    worst
}

fn small(leaves: usize) -> Book {
    Book {
        pages: Pages::Plain(leaves),
        grid: Grid { cols: 8, rows: 12 },
        ..Book::default()
    }
}

fn write(book: &Book, name: &str) -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = temp_dir();
    let path = dir.path().join(name);
    pagecurl::export_book(&path, book).unwrap_or_else(|e| panic!("{name}: {e}"));
    (dir, path)
}

#[test]
fn every_clip_of_a_hard_cover_book_is_valid_at_every_instant() {
    for book in [
        small(6),
        Book {
            direction: Direction::Rtl,
            open_at: 5,
            ..small(5)
        },
        Book {
            cover: Cover::Soft,
            orientation: Orientation::Upright,
            turn: Turn::Flick,
            ..small(4)
        },
        Book {
            cover: Cover::None,
            thickness: 1e-3,
            ..small(3)
        },
    ] {
        let (_dir, path) = write(&book, "book.glb");
        let (problems, stretch) = play_all(&path, &book, 120.0);
        assert!(problems.is_empty(), "{book:?}:\n{}", problems.join("\n"));
        assert!(stretch < 1e-2, "{stretch}");
    }
}

#[test]
fn a_wrong_stack_height_or_gutter_is_caught_crossing() {
    for flaw in [Flaw::AxleDrop(1e-4), Flaw::Gutter(-1.0)] {
        let book = Book {
            flaw: Some(flaw),
            open_at: 3,
            ..small(4)
        };
        let (_dir, path) = write(&book, "wrong.glb");
        let (problems, _) = play_all(&path, &book, 30.0);
        eprintln!("{flaw:?}:\n{}", problems.join("\n"));
        assert!(
            problems.iter().any(|p| p.contains("crosses")),
            "{flaw:?}: {problems:?}"
        );
    }
}

#[test]
fn inspect_measures_how_close_the_leaves_come_and_sees_one_pass_through_another() {
    let gap = |book: &Book, name: &str| {
        let (_dir, path) = write(book, name);
        pagecurl::inspect::inspect(&path)
            .unwrap()
            .leaf_gap
            .unwrap_or_else(|| panic!("{name}: no leaf gap"))
    };
    for book in [
        small(6),
        Book {
            direction: Direction::Rtl,
            orientation: Orientation::Upright,
            open_at: 5,
            ..small(5)
        },
    ] {
        let g = gap(&book, "right.glb");
        let h = book.thickness;
        // Every clip that moves a leaf, each closest where the leaves lie on each other.
        assert_eq!(g.moving_clips, 2 * book.pages.leaves());
        assert_eq!(g.measured_clips, g.moving_clips);
        assert_eq!(g.paper, Some(h));
        for c in &g.clips {
            assert!(
                (c.closest - h).abs() < 1e-3 * h,
                "{}: {} against {h}",
                c.name,
                c.closest
            );
        }
        assert!((g.closest - h).abs() < 1e-3 * h, "{}", g.closest);
    }
    // The stacks overlapping at the gutter: a landing leaf lies under the top of the stack it
    // left, through it.
    let g = gap(
        &Book {
            flaw: Some(Flaw::Gutter(-1.0)),
            open_at: 3,
            ..small(4)
        },
        "wrong.glb",
    );
    assert!(g.closest < -1e-4, "{g:?}");
    // A book of more clips than are measured: the first and the last among them.
    let g = gap(&small(14), "many.glb");
    assert_eq!((g.moving_clips, g.measured_clips), (28, 24));
    assert_eq!(g.clips.first().map(|c| c.name.as_str()), Some("turn_0001"));
    assert_eq!(g.clips.last().map(|c| c.name.as_str()), Some("back_0014"));
}

#[test]
fn a_riffle_flips_its_leaves_a_spacing_apart_from_the_open_spread_and_none_crosses() {
    let book = Book {
        riffle: 4,
        open_at: 5,
        ..small(9)
    };
    let (dir, path) = write(&book, "riffle.glb");
    let scene = load(&path);
    assert_eq!(scene.clip_order.last().map(String::as_str), Some("riffle"));
    // Leaves 3 to 6: the spread at page 5 has leaves 1 and 2 turned.
    let sheets = scene.sheets();
    assert_eq!(scene.riffled(), sheets[2..6].to_vec());
    // Each leaf's rotation is its turn's, a spacing later than the one before.
    let spacing = pagecurl::book::RIFFLE_SPACING * book.duration;
    let riffle = &scene.clips["riffle"];
    for (j, &s) in scene.riffled().iter().enumerate() {
        let pivot = scene.nodes[s].parent.unwrap();
        let turn = &scene.clips[&format!("turn_{}", label(j + 3, 9))];
        let (ours, theirs) = (
            riffle.iter().find(|c| c.node == pivot && c.rotation).unwrap(),
            turn.iter().find(|c| c.node == pivot && c.rotation).unwrap(),
        );
        for t in [0.1, 0.37, 0.5, 0.81] {
            let (a, b) = (ours.at(t + j as f64 * spacing), theirs.at(t));
            assert!(
                a.iter().zip(&b).all(|(x, y)| (x - y).abs() < 1e-6),
                "leaf {}: {a:?} {b:?}",
                j + 3
            );
        }
    }
    // Against the leaves at rest, the boards and the surface, at 240 Hz; and the paper.
    let (problems, stretch) = play(&path, &book, 240.0, |n| n == "riffle");
    assert!(problems.is_empty(), "{problems:?}");
    assert!(stretch > 1e-5 && stretch < 1e-2, "{stretch}");
    // Against each other: the leaves' mid-surfaces as inspect measures them.
    let gap = pagecurl::inspect::inspect(&path).unwrap().leaf_gap.unwrap();
    let ours = gap.clips.iter().find(|c| c.name == "riffle").unwrap();
    assert!(
        (ours.closest - book.thickness).abs() < 1e-3 * book.thickness,
        "{ours:?}"
    );
    // The summary says so, and a picture shows the riffle.
    let (status, stdout, stderr) = common::run(
        &[
            "book",
            "-o",
            "r.glb",
            "--pages",
            "9",
            "--grid",
            "8x12",
            "--open-at",
            "5",
            "--riffle",
            "4",
        ],
        dir.path(),
    );
    assert!(status.success(), "{stderr}");
    // In flight (before, the leaves lie on each other, a paper apart).
    let apart: f64 = (stdout
        .split("; riffle of 4 leaves, their mid-surfaces at least ")
        .nth(1))
    .and_then(|rest| rest.split(' ').next())
    .and_then(|n| n.parse().ok())
    .unwrap_or_else(|| panic!("{stdout}"));
    assert!(
        apart >= book.thickness && apart < 3.0 * book.thickness,
        "{stdout}"
    );
    let picture = pagecurl::book::picture_book(
        dir.path().join("r.png"),
        &book,
        &pagecurl::book::BookPicture {
            clip: Some("riffle".into()),
            time: Some(1.2),
            ..Default::default()
        },
    );
    assert!(picture.is_ok(), "{picture:?}");
}

#[test]
fn a_riffle_whose_leaves_turn_together_is_refused() {
    let book = Book {
        riffle: 3,
        flaw: Some(Flaw::RiffleTogether),
        ..small(5)
    };
    let e = pagecurl::export_book(temp_dir().path().join("together.glb"), &book).unwrap_err();
    let message = e.to_string();
    assert!(
        message.starts_with("riffle: leaf 2 would come within")
            && message.contains("closer than the paper's 0.1 mm"),
        "{message}"
    );
}

/// The exact turn of leaf `leaf` at playback time `time`: its mid-surface in the book's page
/// frame, placed as the README's model says.
fn exact_mid(book: &Book, leaf: usize, time: f64, back: bool) -> Vec<DVec3> {
    let page = pagecurl::Page::new(book.size, book.grid).unwrap();
    let n = book.pages.leaves() as f64;
    let h = book.thickness;
    let t = book.board_thickness.unwrap_or(match book.cover {
        Cover::Hard => 2e-3,
        Cover::Soft => 3e-4,
        _ => 0.0,
    });
    let axle = DVec3::new(0.0, 0.0, t + 0.5 * n * h);
    let offset = DVec3::new(0.5 * n * h, 0.0, ((n + 1.0) / 2.0 - leaf as f64) * h);
    let u = time / book.duration;
    let u = if back { 1.0 - u } else { u };
    let params = book.turn.params(u, book.size);
    let sign = if book.direction == Direction::Rtl {
        -1.0
    } else {
        1.0
    };
    page.rest_points()
        .iter()
        .map(|&p| {
            let q = pagecurl::curl::curl(p, params.theta, params.apex_y);
            let w = axle + pagecurl::curl::rotate(offset + q, params.rotation);
            DVec3::new(sign * w.x, w.y, w.z)
        })
        .collect()
}

/// Plays the turns of leaves 1 and 9 and the turn back of leaf 4 of a 9-leaf `book` by the
/// glTF specification's rules for its samplers (LINEAR: straight weights and slerped
/// rotations; CUBICSPLINE: Hermite), at 480 instants and halfway between every two keys of
/// every channel, against the exact turn: the largest distance of a leaf's mid-surface from
/// where the exact turn has it, in page heights. Every sampler must be `cubic`'s kind.
fn worst_playback(book: &Book, cubic: bool) -> f64 {
    let (_dir, path) = write(book, "book.glb");
    let scene = load(&path);
    let g = ((book.grid.cols + 1) * (book.grid.rows + 1)) as usize;
    let sheets = scene.sheets();
    let mut worst: f64 = 0.0;
    for (leaf, back) in [(1, false), (9, false), (4, true)] {
        let clip = format!("{}_{}", if back { "back" } else { "turn" }, label(leaf, 9));
        let channels = &scene.clips[&clip];
        assert!(channels.iter().all(|c| c.cubic == cubic), "{clip}: cubic {cubic}");
        let end = channels[0].end();
        let mut instants: Vec<f64> = (0..=480).map(|k| end * f64::from(k) / 480.0).collect();
        for c in channels {
            instants.extend(c.times.windows(2).map(|w| 0.5 * (w[0] + w[1])));
        }
        for time in instants {
            let mut pose = scene.before(&clip);
            pose.apply(channels, time);
            let v = scene.vertices(sheets[leaf - 1], &pose);
            let exact = exact_mid(book, leaf, time, back);
            for (i, e) in exact.iter().enumerate() {
                let mid = 0.5 * (v[i] + v[g + i]);
                worst = worst.max(mid.distance(*e) / book.size.height);
            }
        }
    }
    worst
}

#[test]
fn a_turn_plays_within_the_bound_of_the_exact_turn_and_its_back_too() {
    // The default, LINEAR, and the CUBICSPLINE a book may ask for.
    for (interpolation, cubic) in [
        (pagecurl::Interpolation::Linear, false),
        (pagecurl::Interpolation::Cubic, true),
    ] {
        let book = Book {
            pages: Pages::Plain(9),
            interpolation,
            ..Book::default()
        };
        let worst = worst_playback(&book, cubic);
        assert!(
            worst <= 1e-3,
            "{interpolation:?}: position error {worst:e} page heights"
        );
        assert!(worst > 1e-6, "{interpolation:?}: measured something: {worst:e}");
    }
}

#[test]
fn the_default_book_has_no_cubicspline_sampler_dense_weights_and_no_name_twice() {
    let (_dir, path) = write(&small(3), "book.glb");
    let (doc, _, _) = gltf::import(&path).unwrap();
    let mut weights = 0;
    for a in doc.animations() {
        for c in a.channels() {
            let sampler = c.sampler();
            assert_eq!(
                sampler.interpolation(),
                gltf::animation::Interpolation::Linear,
                "{}: every sampler LINEAR",
                a.name().unwrap()
            );
            let (input, output) = (sampler.input(), sampler.output());
            assert!(
                output.sparse().is_none() && output.view().is_some(),
                "dense outputs"
            );
            if c.target().property() == gltf::animation::Property::MorphTargetWeights {
                let targets = c
                    .target()
                    .node()
                    .mesh()
                    .unwrap()
                    .primitives()
                    .next()
                    .unwrap()
                    .morph_targets()
                    .len();
                assert_eq!(output.count(), input.count() * targets, "a weight a target a key");
                weights += 1;
            }
        }
    }
    assert!(weights > 0, "the leaves curl");
    // No node takes the scene's name (Godot would rename it).
    let scene = doc.default_scene().unwrap();
    let name = scene.name().unwrap();
    assert!(
        doc.nodes().all(|n| n.name() != Some(name)),
        "a node named {name:?}"
    );
}

#[test]
fn the_motion_is_stored_once_and_a_300_leaf_book_is_about_a_page() {
    let book = Book {
        pages: Pages::Plain(300),
        ..Book::default()
    };
    let (dir, path) = write(&book, "book.glb");
    let scene = load(&path);
    assert_eq!(scene.sheets().len(), 300);
    // Every leaf's mesh reads the same accessors.
    let first = &scene.meshes[scene.nodes[scene.sheets()[0]].mesh.unwrap()].accessors;
    for s in scene.sheets() {
        assert_eq!(&scene.meshes[scene.nodes[s].mesh.unwrap()].accessors, first);
    }
    assert_eq!(scene.clips.len(), 602);
    // Against a page's turn blended as the book's is (LINEAR): the whole motion as morph
    // targets, one a key.
    let page = dir.path().join("page.glb");
    let options = pagecurl::Options {
        interpolation: book.interpolation,
        targets: pagecurl::Targets::Keys,
        ..pagecurl::Options::default()
    };
    pagecurl::export(&page, &options).unwrap();
    let (b, p) = (
        std::fs::metadata(&path).unwrap().len(),
        std::fs::metadata(&page).unwrap().len(),
    );
    assert!(b as f64 <= 1.2 * p as f64, "book {b} bytes, page {p}");
    // The leaves farthest from the axle, the middle one, and the covers closing over all 300.
    let picked = [
        "turn_0001",
        "back_0001",
        "turn_0150",
        "turn_0300",
        "back_0300",
        "open",
        "close",
    ];
    let (problems, stretch) = play(&path, &book, 60.0, |n| picked.contains(&n));
    assert!(problems.is_empty(), "{}", problems.join("\n"));
    assert!(stretch <= 1e-3, "{stretch}");
}

#[test]
fn a_thousand_leaf_book_stays_within_the_size_limit() {
    let book = Book {
        pages: Pages::Plain(1000),
        ..Book::default()
    };
    let dir = temp_dir();
    let path = dir.path().join("book.glb");
    let summary = pagecurl::export_book(&path, &book).unwrap();
    assert_eq!(summary.clips.len(), 2002);
    let page = dir.path().join("page.glb");
    // A page stored as the book stores its leaves' motion: one target a key.
    let options = pagecurl::Options {
        interpolation: book.interpolation,
        targets: pagecurl::Targets::Keys,
        ..pagecurl::Options::default()
    };
    pagecurl::export(&page, &options).unwrap();
    let p = std::fs::metadata(&page).unwrap().len();
    // The JSON names five nodes and two clips a leaf (about 1 KB): 1000 leaves take less
    // than twice a page blended as the book is, far inside the 4 GiB a .glb can hold.
    assert!(
        summary.bytes as f64 <= 2.0 * p as f64,
        "book {}, page {p}",
        summary.bytes
    );
}

/// A folder of page images: a PNG a page, named so that only natural sorting puts them in
/// order, each a different solid colour (its bytes tell them apart).
fn pages_folder(dir: &Path, count: usize) -> Vec<Vec<u8>> {
    let names = |k: usize| format!("p{k}.png");
    (1..=count)
        .map(|k| {
            let img = image::RgbImage::from_pixel(4, 6, image::Rgb([k as u8 * 20, 255 - k as u8 * 20, 7]));
            let path = dir.join(names(k));
            img.save(&path).unwrap();
            std::fs::read(&path).unwrap()
        })
        .collect()
}

#[test]
fn page_images_go_on_the_right_leaves_and_sides_in_both_directions() {
    for direction in [Direction::Ltr, Direction::Rtl] {
        let dir = temp_dir();
        let folder = dir.path().join("scans");
        std::fs::create_dir(&folder).unwrap();
        let bytes = pages_folder(&folder, 11);
        let images = pagecurl::book::images_in(&folder).unwrap();
        let names: Vec<String> = images
            .iter()
            .map(|p| p.file_name().unwrap().to_string_lossy().into())
            .collect();
        assert_eq!(names[..3], ["p1.png", "p2.png", "p3.png"]);
        assert_eq!(names[9..], ["p10.png", "p11.png"]);
        let book = Book {
            pages: Pages::Images(images),
            direction,
            grid: Grid { cols: 4, rows: 6 },
            max_error: Some(1e-2),
            ..Book::default()
        };
        let path = dir.path().join("book.glb");
        let summary = pagecurl::export_book(&path, &book).unwrap();
        assert_eq!((summary.leaves, summary.pages), (6, 12));
        let scene = load(&path);
        let sheets = scene.sheets();
        let pose = Pose::default();
        for (i, &s) in sheets.iter().enumerate() {
            let mesh = &scene.meshes[scene.nodes[s].mesh.unwrap()];
            let front = &mesh.parts[0];
            let back = &mesh.parts[1];
            assert_eq!(
                front.1.as_deref(),
                bytes.get(2 * i).map(Vec::as_slice),
                "leaf {} front",
                i + 1
            );
            // Page 12 does not exist: the last leaf's back is plain paper.
            assert_eq!(
                back.1.as_deref(),
                bytes.get(2 * i + 1).map(Vec::as_slice),
                "leaf {} back",
                i + 1
            );
            // The front's image reads the right way round as the leaf lies at the start: its
            // top-left corner (UV 0, 0) at the top of the binding for ltr (the leaf on the
            // right), at the top of the outer edge for rtl (the leaf on the left): the leaf's
            // leftmost top corner either way.
            let v = scene.vertices(s, &pose);
            let corner = front
                .2
                .iter()
                .flatten()
                .find(|&&k| mesh.uvs[k] == [0.0, 0.0])
                .unwrap();
            let p = v[*corner];
            let b = Aabb::of(&v);
            assert!((p.y - b.hi.y).abs() < 1e-6, "{direction:?} leaf {}: top", i + 1);
            assert!(
                (p.x - b.lo.x).abs() < 2e-4,
                "{direction:?} leaf {}: {p} in {b:?}",
                i + 1
            );
            assert_eq!(b.hi.x > 0.0, direction == Direction::Ltr, "starts on its side");
        }
    }
}

#[test]
fn a_one_leaf_book_and_an_odd_count_of_pages_work() {
    let dir = temp_dir();
    let folder = dir.path().join("one");
    std::fs::create_dir(&folder).unwrap();
    pages_folder(&folder, 1);
    let book = Book {
        pages: Pages::Images(pagecurl::book::images_in(&folder).unwrap()),
        grid: Grid { cols: 4, rows: 6 },
        max_error: Some(1e-2),
        ..Book::default()
    };
    let path = dir.path().join("one.glb");
    let summary = pagecurl::export_book(&path, &book).unwrap();
    assert_eq!((summary.leaves, summary.pages), (1, 2));
    assert_eq!(summary.clips, ["turn_0001", "back_0001", "open", "close"]);
    let (problems, _) = play_all(&path, &book, 60.0);
    assert!(problems.is_empty(), "{problems:?}");
}

#[test]
fn rest_poses_follow_the_spread_it_lies_open_at() {
    for open_at in [1, 2, 3, 8] {
        let book = Book { open_at, ..small(4) };
        let (_dir, path) = write(&book, "open.glb");
        let scene = load(&path);
        let pose = Pose::default();
        let sheets = scene.sheets();
        for (i, &s) in sheets.iter().enumerate() {
            let b = Aabb::of(&scene.vertices(s, &pose));
            let left = b.hi.x <= 0.0;
            assert_eq!(left, i < open_at / 2, "open at {open_at}: leaf {}", i + 1);
        }
        assert!(problems(&scene, &pose, &[], book.thickness, "rest").is_empty());
    }
}

#[test]
fn the_json_names_every_clip_a_script_can_find() {
    let book = small(3);
    let (_dir, path) = write(&book, "names.glb");
    let scene = load(&path);
    assert_eq!(
        scene.clip_order,
        [
            "turn_0001",
            "back_0001",
            "turn_0002",
            "back_0002",
            "turn_0003",
            "back_0003",
            "open",
            "close"
        ]
    );
    assert_eq!(scene.extras["pagecurl"]["leaves"], 3);
}

#[test]
fn cover_prints_go_on_their_own_sides_and_a_gltf_copies_every_image_beside_it() {
    let dir = temp_dir();
    let folder = dir.path().join("pages");
    std::fs::create_dir(&folder).unwrap();
    let pages = pages_folder(&folder, 3);
    let covers = dir.path().join("covers");
    std::fs::create_dir(&covers).unwrap();
    let cover_bytes = pages_folder(&covers, 4);
    let cover = |k: usize| Some(covers.join(format!("p{k}.png")));
    let book = Book {
        pages: Pages::Images(pagecurl::book::images_in(&folder).unwrap()),
        cover_images: pagecurl::CoverImages {
            front: cover(1),
            inside_front: cover(2),
            inside_back: cover(3),
            back: cover(4),
        },
        grid: Grid { cols: 4, rows: 6 },
        max_error: Some(1e-2),
        ..Book::default()
    };
    let path = dir.path().join("printed.gltf");
    let summary = pagecurl::export_book(&path, &book).unwrap();
    let mut names: Vec<String> = summary
        .files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(
        names,
        [
            "printed.bin",
            "printed.gltf",
            "printed_back_cover.png",
            "printed_front_cover.png",
            "printed_inside_back_cover.png",
            "printed_inside_front_cover.png",
            "printed_page_0001.png",
            "printed_page_0002.png",
            "printed_page_0003.png",
        ]
    );
    let scene = load(&path);
    let board = |name: &str| {
        let node = scene.nodes.iter().position(|n| n.name == name).unwrap();
        &scene.meshes[scene.nodes[node].mesh.unwrap()]
    };
    // A board's first part faces up as the book lies open, its second down.
    let (front, back) = (board("front cover"), board("back cover"));
    assert_eq!(
        front.parts[0].1.as_deref(),
        Some(cover_bytes[1].as_slice()),
        "inside front, up"
    );
    assert_eq!(
        front.parts[1].1.as_deref(),
        Some(cover_bytes[0].as_slice()),
        "front, down"
    );
    assert_eq!(
        back.parts[0].1.as_deref(),
        Some(cover_bytes[2].as_slice()),
        "inside back, up"
    );
    assert_eq!(
        back.parts[1].1.as_deref(),
        Some(cover_bytes[3].as_slice()),
        "back, down"
    );
    let leaf = |i: usize| &scene.meshes[scene.nodes[scene.sheets()[i]].mesh.unwrap()];
    assert_eq!(leaf(0).parts[0].1.as_deref(), Some(pages[0].as_slice()));
    assert_eq!(leaf(1).parts[0].1.as_deref(), Some(pages[2].as_slice()));
    assert_eq!(leaf(1).parts[1].1, None, "page 4 is blank");
    // The closed book shows the front cover on top, reading the right way round: its
    // image's top-left corner (UV 0, 0) at the top of the spine's side.
    let mut pose = scene.before("close");
    pose.apply(&scene.clips["close"], scene.clips["close"][0].end());
    let node = scene.nodes.iter().position(|n| n.name == "front cover").unwrap();
    let v = scene.vertices(node, &pose);
    let down = &front.parts[1];
    let corner = down
        .2
        .iter()
        .flatten()
        .find(|&&k| front.uvs[k] == [0.0, 0.0])
        .unwrap();
    let b = Aabb::of(&v);
    assert!((v[*corner].x - b.lo.x).abs() < 1e-6 && (v[*corner].y - b.hi.y).abs() < 1e-6);
    assert!(b.lo.z > 0.0, "closed, the front cover lies on the block");
}

#[test]
fn a_picture_shows_the_turning_leaf_and_refuses_a_clip_the_book_lacks() {
    use pagecurl::book::{BookPicture, draw_book};
    let book = small(4);
    let turning = draw_book(
        &book,
        &BookPicture {
            clip: Some("turn_0002".into()),
            time: Some(0.5),
            cell: (160, 100),
            ..BookPicture::default()
        },
    )
    .unwrap();
    let rest = draw_book(
        &book,
        &BookPicture {
            clip: Some("turn_0002".into()),
            time: Some(0.0),
            cell: (160, 100),
            ..BookPicture::default()
        },
    )
    .unwrap();
    assert_eq!((turning.width, turning.height), (160, 100));
    let differ = turning
        .rgb
        .chunks(3)
        .zip(rest.rgb.chunks(3))
        .filter(|(a, b)| a != b)
        .count();
    assert!(differ > 500, "the leaf in mid-turn changes {differ} pixels");
    let wrong = draw_book(
        &book,
        &BookPicture {
            clip: Some("turn_0009".into()),
            ..BookPicture::default()
        },
    );
    assert!(matches!(
        wrong,
        Err(pagecurl::Error::InvalidOption {
            option: pagecurl::Opt::Show,
            ..
        })
    ));
}

#[test]
fn write_book_glb_writes_what_export_book_writes() {
    let book = small(2);
    let (_dir, path) = write(&book, "same.glb");
    let mut bytes = Vec::new();
    let summary = pagecurl::write_book_glb(&mut bytes, &book).unwrap();
    assert!(bytes == std::fs::read(&path).unwrap());
    assert_eq!(summary.bytes, bytes.len() as u64);
}

/// `book` written plain and compressed into one folder: the plain file, the compressed one,
/// and the compressed one decoded by meshoptimizer's own decoder into a plain `.glb`.
fn plain_and_packed(
    book: &Book,
) -> (
    tempfile::TempDir,
    [std::path::PathBuf; 3],
    [pagecurl::BookSummary; 2],
) {
    let dir = temp_dir();
    let [plain, packed, decoded] = ["plain.glb", "packed.glb", "decoded.glb"].map(|n| dir.path().join(n));
    let summaries = [(false, &plain), (true, &packed)].map(|(compress, path)| {
        let book = Book {
            compress,
            ..book.clone()
        };
        pagecurl::export_book(path, &book).unwrap_or_else(|e| panic!("{book:?}: {e}"))
    });
    let bytes = common::decompressed(&packed).expect("a compressed file");
    std::fs::write(&decoded, bytes).unwrap();
    (dir, [plain, packed, decoded], summaries)
}

/// Each vertex of `b`'s mesh `m` matched with the vertex of `a`'s that lies nearest at rest
/// and at the middle target (a compressed leaf stores its vertices in another order).
fn matching(a: &Mesh, b: &Mesh) -> Vec<usize> {
    let mid = a.targets.len() / 2;
    let at = |m: &Mesh, i: usize| {
        let d = m.targets.get(mid).map_or(DVec3::ZERO, |t| t[i]);
        (m.positions[i], m.positions[i] + d)
    };
    (0..b.positions.len())
        .map(|i| {
            let (p, q) = at(b, i);
            (0..a.positions.len())
                .min_by(|&r, &s| {
                    let score = |r: usize| {
                        let (pr, qr) = at(a, r);
                        pr.distance(p) + qr.distance(q)
                    };
                    score(r).total_cmp(&score(s))
                })
                .unwrap()
        })
        .collect()
}

#[test]
fn a_compressed_book_decodes_to_the_plain_books_keys_and_every_clip_plays_clear() {
    for book in [
        small(6),
        Book {
            direction: Direction::Rtl,
            open_at: 3,
            riffle: 3,
            ..small(6)
        },
        Book {
            cover: Cover::Soft,
            orientation: Orientation::Upright,
            turn: Turn::Flick,
            ..small(4)
        },
    ] {
        let (_dir, [plain, packed, decoded], [plain_summary, summary]) = plain_and_packed(&book);
        let json = common::gltf_json(&packed);
        assert_eq!(
            json["extensionsRequired"],
            serde_json::json!(["EXT_meshopt_compression"])
        );
        let (p, q) = (std::fs::metadata(&plain).unwrap().len(), summary.bytes);
        assert!(q < p / 2, "{book:?}: {q} bytes compressed, {p} plain");
        let (a, b) = (load(&plain), load(&decoded));
        // The same nodes and clips, the keys' times, rotations and weights stored exactly.
        let names = |s: &Scene| s.nodes.iter().map(|n| n.name.clone()).collect::<Vec<_>>();
        assert_eq!(names(&a), names(&b));
        assert_eq!(a.clip_order, b.clip_order);
        for (clip, channels) in &a.clips {
            for (x, y) in channels.iter().zip(&b.clips[clip]) {
                assert_eq!(
                    (x.node, &x.times, &x.values),
                    (y.node, &y.times, &y.values),
                    "{clip}"
                );
            }
        }
        // Every vertex of every key within the rounding: half a step of 2^-22 m in each
        // coordinate (a target's deltas are taken from the base as decoded).
        let step = 2f64.powi(-22);
        for (m, (x, y)) in a.meshes.iter().zip(&b.meshes).enumerate() {
            assert_eq!(x.targets.len(), y.targets.len(), "mesh {m}");
            let matched = matching(x, y);
            for (i, &r) in matched.iter().enumerate() {
                let near = |d: DVec3| d.abs().max_element() <= step / 2.0 + 1e-8;
                assert!(near(y.positions[i] - x.positions[r]), "mesh {m} vertex {i}");
                for (t, (dx, dy)) in x.targets.iter().zip(&y.targets).enumerate() {
                    let (p, q) = (y.positions[i] + dy[i], x.positions[r] + dx[r]);
                    assert!(near(p - q), "mesh {m} vertex {i} key {}: {p} against {q}", t + 1);
                }
            }
        }
        // As decoded, every clip plays with no leaf through another, and the summary states
        // the file's figures: within the bound, the rounding adding little.
        let (problems, stretch) = play_all(&decoded, &book, 120.0);
        assert!(problems.is_empty(), "{book:?}:\n{}", problems.join("\n"));
        assert!(stretch < 1e-2, "{stretch}");
        assert_eq!(summary.overlap, 0.0, "{book:?}");
        let (pb, pp) = (plain_summary.playback, summary.playback);
        // A step of 2^-22 m on edges of about 14 mm adds about 2e-5 of stretch.
        assert!(pp.position <= 1e-3, "{pp:?}");
        assert!((pp.stretch - pb.stretch).abs() <= 1e-4, "{pp:?} against {pb:?}");
        assert!((pp.position - pb.position).abs() <= 1e-4, "{pp:?} against {pb:?}");
        assert!(pp != pb, "the figures are the decoded file's");
        assert_eq!(
            json["scenes"][0]["extras"]["pagecurl"]["playback"]["position"],
            pp.position
        );
    }
}

#[test]
fn a_compressed_gltf_book_copies_its_images_and_reads_its_buffer_beside_it() {
    let dir = temp_dir();
    let page = dir.path().join("page.png");
    image::RgbImage::from_pixel(4, 6, image::Rgb([200, 10, 10]))
        .save(&page)
        .unwrap();
    let book = Book {
        pages: Pages::Images(vec![page.clone(), page.clone(), page]),
        cover_images: pagecurl::CoverImages {
            front: Some(common::fixture("front.png")),
            ..Default::default()
        },
        compress: true,
        ..small(2)
    };
    let path = dir.path().join("book.gltf");
    let summary = pagecurl::export_book(&path, &book).unwrap();
    let names: Vec<String> = (summary.files.iter())
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(
        names,
        [
            "book.bin",
            "book_page_0001.png",
            "book_page_0002.png",
            "book_page_0003.png",
            "book_front_cover.png",
            "book.gltf"
        ]
    );
    let json = common::read_json(&path);
    assert_eq!(json["buffers"][0]["uri"], "book.bin");
    assert_eq!(
        json["buffers"][1]["extensions"]["EXT_meshopt_compression"]["fallback"],
        true
    );
    let uris = json["images"].as_array().unwrap().iter().map(|i| &i["uri"]);
    assert!(uris.eq(&names[1..5]), "{}", json["images"]);
    let total: u64 = summary
        .files
        .iter()
        .map(|f| std::fs::metadata(f).unwrap().len())
        .sum();
    assert_eq!(summary.bytes, total);
}

#[test]
fn a_book_too_large_is_refused_before_its_images_are_read_or_its_keys_placed() {
    use pagecurl::Error;
    let dir = temp_dir();
    // On a 4096 × 4096 grid even a book of two keys holds more than the memory budget: it
    // is refused before the missing image would be read, and before one morph target would
    // fail to keep the playback within the bound.
    let huge = Book {
        pages: Pages::Images(vec![dir.path().join("missing.png")]),
        grid: Grid {
            cols: 4096,
            rows: 4096,
        },
        max_targets: 1,
        ..Book::default()
    };
    for compress in [false, true] {
        for name in ["book.glb", "book.gltf"] {
            let book = Book {
                compress,
                ..huge.clone()
            };
            match pagecurl::export_book(dir.path().join(name), &book) {
                Err(Error::MemoryBudget {
                    frames: 2,
                    needed,
                    budget,
                    ..
                }) => assert!(needed > budget),
                other => panic!("{name}, compress {compress}: {other:?}"),
            }
        }
    }
    // Images that together are more than a glTF asset may hold (17 of 256 MiB, sparse files
    // that take no disk), embedded or copied beside a .gltf: refused before one is read.
    let images: Vec<_> = (0..17)
        .map(|k| {
            let path = dir.path().join(format!("{k}.png"));
            std::fs::File::create(&path).unwrap().set_len(256 << 20).unwrap();
            path
        })
        .collect();
    for name in ["book.glb", "book.gltf"] {
        let book = Book {
            pages: Pages::Images(images.clone()),
            max_targets: 1,
            ..Book::default()
        };
        match pagecurl::export_book(dir.path().join(name), &book) {
            Err(Error::TooLarge { bytes, limit, .. }) => assert!(bytes > limit, "{bytes}"),
            other => panic!("{name}: {other:?}"),
        }
    }
    // Images a glTF may hold whose bytes with the book's meshes are more than the memory
    // budget (4 of 256 MiB): refused before one is read, naming the images, not the grid.
    for name in ["book.glb", "book.gltf"] {
        let book = Book {
            pages: Pages::Images(images[..4].to_vec()),
            ..Book::default()
        };
        match pagecurl::export_book(dir.path().join(name), &book) {
            Err(
                e @ Error::InvalidOption {
                    option: Opt::Pages, ..
                },
            ) => {
                let m = e.to_string();
                assert!(
                    m.contains("the book's images (1024.0 MiB in their files) with its meshes need"),
                    "{m}"
                );
            }
            other => panic!("{name}: {other:?}"),
        }
    }
    // Two keys fit, the keys placed do not: refused once they are placed, before the shapes.
    let fine = Book {
        grid: Grid {
            cols: 1024,
            rows: 1024,
        },
        ..Book::default()
    };
    match pagecurl::export_book(dir.path().join("book.glb"), &fine) {
        Err(Error::MemoryBudget { frames, .. }) => assert!(frames > 2, "{frames} keys"),
        other => panic!("{other:?}"),
    }
    assert!(common::listing(dir.path()).iter().all(|n| !n.starts_with("book")));
}

#[test]
fn the_inside_covers_read_the_right_way_round_as_the_book_lies_open() {
    let dir = temp_dir();
    let covers = dir.path().join("covers");
    std::fs::create_dir(&covers).unwrap();
    pages_folder(&covers, 2);
    for direction in [Direction::Ltr, Direction::Rtl] {
        let book = Book {
            cover_images: pagecurl::CoverImages {
                inside_front: Some(covers.join("p1.png")),
                inside_back: Some(covers.join("p2.png")),
                ..Default::default()
            },
            direction,
            ..small(2)
        };
        let path = dir.path().join("covers.glb");
        pagecurl::export_book(&path, &book).unwrap();
        let scene = load(&path);
        for name in ["front cover", "back cover"] {
            let node = scene.nodes.iter().position(|n| n.name == name).unwrap();
            let mesh = &scene.meshes[scene.nodes[node].mesh.unwrap()];
            let v = scene.vertices(node, &Pose::default());
            let up = &mesh.parts[0];
            let corner =
                up.2.iter()
                    .flatten()
                    .find(|&&k| mesh.uvs[k] == [0.0, 0.0])
                    .unwrap();
            // Seen from above as it lies open, an upright print's top-left is the board's
            // leftmost top corner.
            let b = Aabb::of(&v);
            let p = v[*corner];
            assert!(
                (p.x - b.lo.x).abs() < 1e-6 && (p.y - b.hi.y).abs() < 1e-6 && (p.z - b.hi.z).abs() < 1e-6,
                "{direction:?} {name}: {p} in {b:?}"
            );
        }
    }
}

#[test]
fn inspect_lists_a_books_clips() {
    let book = small(12);
    let (dir, path) = write(&book, "listed.glb");
    let (status, stdout, stderr) = common::run(&["inspect", path.to_str().unwrap()], dir.path());
    assert!(status.success(), "{stderr}");
    assert!(
        stdout.contains(
            "clips      26 in the file: turn_0001, back_0001, turn_0002, back_0002, …, back_0012, open, close"
        ),
        "{stdout}"
    );
    let (_, json, _) = common::run(&["inspect", "--json", path.to_str().unwrap()], dir.path());
    let report: serde_json::Value = serde_json::from_str(&json).unwrap();
    assert_eq!(report["animation"]["clips"].as_array().unwrap().len(), 26);
    // Every turn is played on the leaf's targets; the covers only turn.
    assert!(
        stdout.contains("clip play  24 of 26 clips curl this mesh's targets; worst edge stretch"),
        "{stdout}"
    );
    let curling = |report: &serde_json::Value| -> Vec<String> {
        (report["clips"].as_array().unwrap().iter())
            .filter(|c| !c["playback"].is_null())
            .map(|c| c["name"].as_str().unwrap().to_owned())
            .collect()
    };
    for c in report["clips"].as_array().unwrap() {
        let name = c["name"].as_str().unwrap();
        if name.starts_with("turn_") || name.starts_with("back_") {
            let stretch = c["playback"]["stretch"]
                .as_f64()
                .unwrap_or_else(|| panic!("{name}: {c}"));
            // Every turn shares the first's sampler, so its figure is the playback line's;
            // a turn back plays the same keys backwards.
            let first = report["playback"]["stretch"].as_f64().unwrap();
            if name.starts_with("turn_") {
                assert_eq!(stretch, first, "{name}");
            } else {
                assert!(
                    (stretch - first).abs() <= 0.05 * first,
                    "{name}: {stretch} against {first}"
                );
            }
            assert_eq!(c["rigid_channels"], 1, "{name}: its pivot");
        } else {
            assert!(c["playback"].is_null(), "{name}: {c}");
            assert_eq!(c["rigid_channels"], 2, "{name}: the board and the spine");
        }
    }
    assert_eq!(curling(&report).len(), 24);
    // A clip without weights on its leaf's parts curls nothing here.
    let gltf = dir.path().join("listed.gltf");
    pagecurl::export_book(&gltf, &book).unwrap();
    let root: serde_json::Value = serde_json::from_slice(&std::fs::read(&gltf).unwrap()).unwrap();
    let board = (root["nodes"].as_array().unwrap().iter())
        .position(|n| n["name"] == "back cover")
        .unwrap();
    let edited = |weights: &dyn Fn(&mut serde_json::Value, &mut Vec<serde_json::Value>)| {
        let mut root = root.clone();
        let clip = (root["animations"].as_array_mut().unwrap().iter_mut())
            .find(|a| a["name"] == "back_0005")
            .unwrap();
        let channels = clip["channels"].as_array_mut().unwrap();
        let mut kept = Vec::new();
        for mut c in channels.drain(..) {
            if c["target"]["path"] == "weights" {
                weights(&mut c, &mut kept);
            } else {
                kept.push(c);
            }
        }
        *channels = kept;
        std::fs::write(&gltf, serde_json::to_vec(&root).unwrap()).unwrap();
    };
    edited(&|_, _| {});
    let (status, json, stderr) = common::run(&["inspect", "--json", gltf.to_str().unwrap()], dir.path());
    assert!(status.success(), "{stderr}");
    let report: serde_json::Value = serde_json::from_str(&json).unwrap();
    let left = curling(&report);
    assert_eq!(left.len(), 23);
    assert!(!left.iter().any(|n| n == "back_0005"), "{left:?}");
    // Weights driving a board, whose mesh has no morph targets, are what the validator calls
    // an error: refused, not read as a clip that curls nothing.
    edited(&|c, kept| {
        c["target"]["node"] = board.into();
        kept.push(c.clone());
    });
    let (status, _, stderr) = common::run(&["inspect", gltf.to_str().unwrap()], dir.path());
    assert_eq!(status.code(), Some(3), "{stderr}");
    assert!(
        stderr.contains("\"back cover\", whose mesh") && stderr.contains("has no morph targets"),
        "{stderr}"
    );
}

#[test]
fn a_book_file_gives_the_pages_and_options_and_the_command_line_overrides_them() {
    let dir = temp_dir();
    let art = dir.path().join("art");
    std::fs::create_dir(&art).unwrap();
    for name in ["front.png", "back.jpg"] {
        std::fs::copy(common::fixture(name), art.join(name)).unwrap();
    }
    std::fs::write(
        dir.path().join("mine.toml"),
        "pages = [\"art/front.png\", \"art/back.jpg\", \"art/front.png\"]\ncover = \"soft\"\n\
         open-at = 3\ngrid = \"6x9\"\nthickness = 0.2\nturn = \"flick\"\n",
    )
    .unwrap();
    // Run from another folder: the file's paths are its own folder's.
    let elsewhere = temp_dir();
    let book = |extra: &[&str]| {
        let out = dir.path().join("out.glb");
        let (mine, out_arg) = (dir.path().join("mine.toml"), out.to_str().unwrap().to_owned());
        let mut args = vec!["book", "-q", "-o", &out_arg, mine.to_str().unwrap()];
        args.extend(extra);
        let (status, _, stderr) = common::run(&args, elsewhere.path());
        assert!(status.success(), "{stderr}");
        load(&out)
    };
    let scene = book(&[]);
    let figures = &scene.extras["pagecurl"];
    assert_eq!(
        (
            &figures["leaves"],
            &figures["cover"],
            &figures["open_at"],
            &figures["turn"]
        ),
        (&2.into(), &"soft".into(), &3.into(), &"flick".into()),
        "{figures}"
    );
    assert!(
        (figures["paper"].as_f64().unwrap() - 2e-4).abs() < 1e-12,
        "{figures}"
    );
    let vertices = scene.meshes[scene.nodes[scene.sheets()[0]].mesh.unwrap()]
        .positions
        .len();
    assert_eq!(
        vertices,
        2 * 7 * 10 + 4 * (6 + 9) * 2,
        "a 6×9 grid's faces and rim"
    );
    // The page images came from the file's folder, onto leaf 1's front and leaf 2's front.
    let printed = (scene.sheets().iter())
        .filter(|&&s| {
            scene.meshes[scene.nodes[s].mesh.unwrap()]
                .parts
                .iter()
                .any(|p| p.1.is_some())
        })
        .count();
    assert_eq!(printed, 2);
    // What the command line gives takes the file's place; the rest stays the file's.
    let scene = book(&["--cover", "none", "--open-at", "1"]);
    let figures = &scene.extras["pagecurl"];
    assert_eq!(
        (&figures["cover"], &figures["open_at"]),
        (&"none".into(), &1.into())
    );
    assert_eq!(figures["turn"], "flick");
    assert!(
        !scene.clip_order.iter().any(|c| c == "open"),
        "{:?}",
        scene.clip_order
    );
}

#[test]
fn no_key_time_is_negative_or_out_of_order_at_durations_that_round_badly() {
    // A back_ clip's keys mirror the turn's: at 0.1 s the turn's last key, stored as an f32, is
    // 0.1000000015 s, and a back_ clip that started at 0.1 − that began 1.5e-9 s before 0.
    let mut bad = Vec::new();
    for duration in [0.001, 0.002, 0.003, 0.01, 0.1, 0.2, 0.3, 0.7, 1.1, 3.3, 12.345] {
        let book = Book {
            duration,
            riffle: 2,
            ..small(3)
        };
        let (_dir, path) = write(&book, "book.glb");
        let scene = load(&path);
        for (clip, channels) in &scene.clips {
            for c in channels {
                let first = c.times[0];
                let unordered = c.times.windows(2).position(|w| w[1] <= w[0]);
                if first < 0.0 || unordered.is_some() {
                    bad.push(format!(
                        "--duration {duration}, {clip} (node {}): first key at {first:e} s, keys out of order at {unordered:?}",
                        c.node
                    ));
                }
            }
        }
    }
    assert!(bad.is_empty(), "{}", bad.join("\n"));
}
