//! A book's leaves, clip by clip: how close two consecutive leaves' mid-surfaces come.
//!
//! A leaf is a node named `sheet_N` (digits) with children `sheet_N front` and `sheet_N
//! back` that show meshes of equal vertex counts: pagecurl's book layout, whose names this
//! reader takes from the format ([`crate::format::names`]), as the writer does. The glTF it
//! reads them from is its own reading, not the writer's: what it measures is the file. Its mid-surface is
//! halfway between the two faces, vertex by vertex, on the front's triangles. For every clip
//! that moves a leaf (a channel on the leaf, one of its faces or a node above them), each
//! moving leaf is played against the leaves before and after it in order, at every key of
//! the clip and halfway between each two keys, as the glTF specification defines the
//! node transforms, morph weights and their interpolation.
//!
//! The gap is measured both ways, from each leaf's mid-surface vertices to the other's
//! mid-surface, and signed: a vertex whose nearest point lies inside the other surface (not
//! on its border) counts negative once it has passed to the side the leaf did not start on.
//! Leaves lying on each other are a paper's thickness apart; a gap below that is one leaf
//! pressing into the next, a negative one a leaf through it.
//!
//! A clip named `turn_K` or `back_K` starts from the spread it belongs to: leaves before K
//! as their `turn_` clips end (for `back_K`, leaf K too), the others as those clips start.
//! Other clips start from the nodes as the file leaves them. A book with more than
//! [`MAX_CLIPS`] clips that move leaves is measured on that many, evenly spread, the first and
//! last among them; a clip of more than [`MAX_INSTANTS`] instants is measured at that many.

use super::playback::{Bracket, blend, bracket};
use super::*;
use crate::format::names;
use crate::inspect::report::{ClipGap, LeafGap};
use crate::model::mesh::Part;
use crate::model::surface::{Placed, Surface, gap};
use glam::{DMat4, DQuat};
use std::collections::{BTreeMap, HashMap};
use std::sync::Arc;

/// Clips measured at most.
pub(super) const MAX_CLIPS: usize = 24;

/// Instants measured in one clip at most: a clip of more keys is measured at that many of
/// its instants, evenly spread.
const MAX_INSTANTS: usize = 2048;

/// Vertices a leaf's face may use for its gap to be measured.
const MAX_LEAF_VERTICES: usize = 1 << 18;

/// Instants measured between each two keys of a clip.
const BETWEEN: usize = 1;

#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Property {
    Translation,
    Rotation,
    Scale,
    Weights,
}

/// One channel as read.
struct Track {
    node: usize,
    property: Property,
    times: Vec<f64>,
    outputs: Vec<f64>,
    per_key: usize,
    width: usize,
    interpolation: &'static str,
}

impl Track {
    fn at(&self, time: f64) -> Vec<f64> {
        if self.property == Property::Rotation
            && self.interpolation == "LINEAR"
            && let Bracket::Between { k, s, .. } = bracket(&self.times, time)
        {
            let q = |k: usize| {
                let v = &self.outputs[4 * k..4 * k + 4];
                DQuat::from_xyzw(v[0], v[1], v[2], v[3]).normalize()
            };
            return q(k).slerp(q(k + 1), s).to_array().to_vec();
        }
        blend(
            &self.times,
            &self.outputs,
            self.per_key,
            self.width,
            self.interpolation,
            time,
        )
    }

    fn end(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }
}

/// A clip as read: its name and channels.
struct Clip {
    name: String,
    tracks: Vec<Track>,
}

/// A face's mesh: base positions, morph targets' POSITION deltas, triangles.
struct Shape {
    base: Vec<DVec3>,
    deltas: Vec<Vec<DVec3>>,
    triangles: Vec<[u32; 3]>,
}

impl Shape {
    /// The positions of vertices `used` with morph `weights`.
    fn at(&self, weights: &[f64], used: &[u32]) -> Vec<DVec3> {
        let mut out: Vec<DVec3> = used.iter().map(|&i| self.base[i as usize]).collect();
        for (w, d) in weights.iter().zip(&self.deltas) {
            if *w != 0.0 {
                for (o, &i) in out.iter_mut().zip(used) {
                    *o += *w * d[i as usize];
                }
            }
        }
        out
    }

    /// The vertices this shape's triangles use, in order.
    fn used(&self) -> Vec<u32> {
        let mut used: Vec<u32> = self.triangles.iter().flatten().copied().collect();
        used.sort_unstable();
        used.dedup();
        used
    }
}

/// A leaf: its node, its faces' nodes, shapes and vertices (the vertices a face's triangles
/// use, the front's paired in order with the back's), and its mid-surface's triangles (the
/// front's, on the pairs) with their border.
struct Leaf {
    name: String,
    number: u64,
    node: usize,
    faces: [(usize, Arc<Shape>, Arc<Vec<u32>>); 2],
    mid: Arc<Surface>,
}

/// The nodes of the scene, as the file leaves them.
struct Nodes {
    local: Vec<Local>,
    parent: Vec<Option<usize>>,
    /// Each node's morph weights when no clip drives them (the node's, else its mesh's).
    weights: Vec<Vec<f64>>,
}

#[derive(Clone, Copy)]
enum Local {
    Matrix(DMat4),
    Trs(DVec3, DQuat, DVec3),
}

/// Channel values that override the nodes': what the clips played so far hold.
#[derive(Clone, Default)]
struct Pose(BTreeMap<(usize, Property), Vec<f64>>);

impl Pose {
    fn apply(&mut self, clip: &Clip, time: f64) {
        for t in &clip.tracks {
            self.0.insert((t.node, t.property), t.at(time));
        }
    }
}

impl Nodes {
    fn world(&self, node: usize, pose: &Pose) -> DMat4 {
        let mut m = DMat4::IDENTITY;
        let mut at = Some(node);
        // A parent chain longer than the nodes is a cycle (refused by the validator).
        for _ in 0..self.local.len() {
            let Some(n) = at else { break };
            let local = match self.local[n] {
                Local::Matrix(m) => m,
                Local::Trs(t, r, s) => {
                    let get = |p: Property| pose.0.get(&(n, p));
                    let t = get(Property::Translation).map_or(t, |v| DVec3::new(v[0], v[1], v[2]));
                    let r = get(Property::Rotation)
                        .map_or(r, |v| DQuat::from_xyzw(v[0], v[1], v[2], v[3]).normalize());
                    let s = get(Property::Scale).map_or(s, |v| DVec3::new(v[0], v[1], v[2]));
                    DMat4::from_scale_rotation_translation(s, r, t)
                }
            };
            m = local * m;
            at = self.parent[n];
        }
        m
    }

    /// Leaf `leaf`'s mid-surface in `pose`, in the scene's frame.
    fn mid(&self, leaf: &Leaf, pose: &Pose) -> Vec<DVec3> {
        let face = |(node, shape, used): &(usize, Arc<Shape>, Arc<Vec<u32>>)| {
            let weights = pose
                .0
                .get(&(*node, Property::Weights))
                .unwrap_or(&self.weights[*node]);
            let m = self.world(*node, pose);
            shape
                .at(weights, used)
                .into_iter()
                .map(|p| m.transform_point3(p))
                .collect::<Vec<_>>()
        };
        let (front, back) = (face(&leaf.faces[0]), face(&leaf.faces[1]));
        front.iter().zip(&back).map(|(f, b)| 0.5 * (*f + *b)).collect()
    }
}

impl Asset<'_> {
    /// The closest approach of a book's consecutive leaves in its clips, if the file is a
    /// book in pagecurl's layout with clips that move its leaves.
    pub(super) fn leaf_gap(&self, notes: &mut Vec<String>) -> Fallible<Option<LeafGap>> {
        let root = &self.root;
        if root.animations.is_empty() {
            return Ok(None);
        }
        let named = |i: usize| root.nodes.get(i).and_then(|n| n.name.as_deref());
        let child = |i: usize, name: &str| {
            root.nodes[i]
                .children
                .iter()
                .flatten()
                .map(|c| c.value())
                .find(|&c| named(c) == Some(name) && root.nodes.get(c).is_some_and(|n| n.mesh.is_some()))
        };
        let mut shapes: HashMap<usize, (Arc<Shape>, Arc<Vec<u32>>)> = HashMap::new();
        let mut mids: HashMap<(usize, usize), Arc<Surface>> = HashMap::new();
        let mut leaves = Vec::new();
        for (i, node) in root.nodes.iter().enumerate() {
            let Some(name) = node.name.as_deref() else {
                continue;
            };
            let Some(number) = names::sheet_number(name) else {
                continue;
            };
            let (Some(front), Some(back)) = (
                child(i, &names::sheet_part(name, Part::Front)),
                child(i, &names::sheet_part(name, Part::Back)),
            ) else {
                continue;
            };
            let mut face = |n: usize| -> Fallible<(usize, Arc<Shape>, Arc<Vec<u32>>)> {
                let mesh = root.nodes[n].mesh.expect("a face with a mesh").value();
                if let Some((s, u)) = shapes.get(&mesh) {
                    return Ok((n, s.clone(), u.clone()));
                }
                let s = Arc::new(self.shape(mesh, notes)?);
                let u = Arc::new(s.used());
                shapes.insert(mesh, (s.clone(), u.clone()));
                Ok((n, s, u))
            };
            let faces = [face(front)?, face(back)?];
            if faces[0].2.len() > MAX_LEAF_VERTICES {
                notes.push(format!(
                    "leaf gap: {} uses {} vertices a face, over the {MAX_LEAF_VERTICES} measured; not measured",
                    crate::input::printable(name),
                    faces[0].2.len()
                ));
                return Ok(None);
            }
            if faces[0].2.len() != faces[1].2.len() {
                notes.push(format!(
                    "leaf gap: {} front and back use {} and {} vertices; the leaf is left out",
                    crate::input::printable(name),
                    faces[0].2.len(),
                    faces[1].2.len()
                ));
                continue;
            }
            let meshes = [front, back].map(|n| root.nodes[n].mesh.expect("a face with a mesh").value());
            let mid = mids
                .entry((meshes[0], meshes[1]))
                .or_insert_with(|| {
                    let (shape, used) = (&faces[0].1, &faces[0].2);
                    let mut at = vec![0u32; shape.base.len()];
                    for (k, &v) in used.iter().enumerate() {
                        at[v as usize] = k as u32;
                    }
                    let triangles: Vec<[u32; 3]> = shape
                        .triangles
                        .iter()
                        .map(|t| t.map(|v| at[v as usize]))
                        .collect();
                    Arc::new(Surface::new(triangles, used.len()))
                })
                .clone();
            leaves.push(Leaf {
                name: name.to_string(),
                number,
                node: i,
                faces,
                mid,
            });
        }
        if leaves.len() < 2 {
            return Ok(None);
        }
        leaves.sort_by_key(|l| l.number);
        let nodes = self.nodes();
        let clips = self.clips()?;
        Ok(measure_gaps(&leaves, &nodes, &clips, self.paper()))
    }

    /// Mesh `mesh`'s first primitive as a [`Shape`].
    fn shape(&self, mesh: usize, notes: &mut Vec<String>) -> Fallible<Shape> {
        let what = format!("leaf gap: mesh {mesh}");
        let p = self
            .root
            .meshes
            .get(mesh)
            .and_then(|m| m.primitives.first())
            .ok_or_else(|| format!("{what} has no primitive"))?;
        let position = p
            .attributes
            .get(&Valid(json::mesh::Semantic::Positions))
            .ok_or_else(|| format!("{what} has no POSITION"))?
            .value();
        let count = size(self.accessor(position, &what)?.count.0, || {
            format!("{what} POSITION")
        })?;
        let base = self.read_vec3(position, count, &format!("{what} POSITION"), false)?;
        let mut deltas = Vec::new();
        for (k, t) in p.targets.as_deref().unwrap_or_default().iter().enumerate() {
            deltas.push(match t.positions {
                Some(i) => self.read_vec3(i.value(), count, &format!("{what} target {k}"), true)?,
                None => vec![DVec3::ZERO; count],
            });
        }
        let triangles = self.triangles(p, count, &what, notes)?;
        Ok(Shape {
            base,
            deltas,
            triangles,
        })
    }

    fn nodes(&self) -> Nodes {
        let n = self.root.nodes.len();
        let mut parent = vec![None; n];
        for (i, node) in self.root.nodes.iter().enumerate() {
            for c in node.children.iter().flatten() {
                if let Some(slot) = parent.get_mut(c.value()) {
                    slot.get_or_insert(i);
                }
            }
        }
        let targets = |m: usize| {
            self.root
                .meshes
                .get(m)
                .and_then(|m| m.primitives.first())
                .map_or(0, |p| p.targets.as_ref().map_or(0, Vec::len))
        };
        let f = |v: [f32; 3]| DVec3::from_array(v.map(f64::from));
        Nodes {
            local: self
                .root
                .nodes
                .iter()
                .map(|node| match node.matrix {
                    Some(m) => Local::Matrix(DMat4::from_cols_array(&m.map(f64::from))),
                    None => Local::Trs(
                        node.translation.map_or(DVec3::ZERO, f),
                        node.rotation.map_or(DQuat::IDENTITY, |q| {
                            DQuat::from_array(q.0.map(f64::from)).normalize()
                        }),
                        node.scale.map_or(DVec3::ONE, f),
                    ),
                })
                .collect(),
            parent,
            weights: self
                .root
                .nodes
                .iter()
                .map(|node| {
                    let mesh = node.mesh.map(|m| m.value());
                    let count = mesh.map_or(0, targets);
                    let given = node.weights.clone().or_else(|| {
                        mesh.and_then(|m| self.root.meshes.get(m))
                            .and_then(|m| m.weights.clone())
                    });
                    match given {
                        Some(w) if w.len() == count => w.into_iter().map(f64::from).collect(),
                        _ => vec![0.0; count],
                    }
                })
                .collect(),
        }
    }

    /// Every animation's channels, read.
    fn clips(&self) -> Fallible<Vec<Clip>> {
        use json::animation::{Interpolation, Property as P};
        let mut out = Vec::new();
        for (ai, a) in self.root.animations.iter().enumerate() {
            let mut tracks = Vec::new();
            for (ci, c) in a.channels.iter().enumerate() {
                let what = format!("animation {ai} channel {ci}");
                let node = c.target.node.value();
                let (property, width, ty) = match c.target.path {
                    Valid(P::Translation) => (Property::Translation, 3, Type::Vec3),
                    Valid(P::Rotation) => (Property::Rotation, 4, Type::Vec4),
                    Valid(P::Scale) => (Property::Scale, 3, Type::Vec3),
                    Valid(P::MorphTargetWeights) => {
                        let targets = self
                            .root
                            .nodes
                            .get(node)
                            .and_then(|n| n.mesh)
                            .and_then(|m| self.root.meshes.get(m.value()))
                            .and_then(|m| m.primitives.first())
                            .map_or(0, |p| p.targets.as_ref().map_or(0, Vec::len));
                        (Property::Weights, targets, Type::Scalar)
                    }
                    Checked::Invalid => continue,
                };
                if node >= self.root.nodes.len() || width == 0 {
                    continue;
                }
                let s = a
                    .samplers
                    .get(c.sampler.value())
                    .ok_or_else(|| format!("{what}: sampler {} does not exist", c.sampler.value()))?;
                let (interpolation, per_key) = match s.interpolation {
                    Valid(Interpolation::Linear) => ("LINEAR", 1),
                    Valid(Interpolation::Step) => ("STEP", 1),
                    Valid(Interpolation::CubicSpline) => ("CUBICSPLINE", 3),
                    Checked::Invalid => return Err(format!("{what}: unknown interpolation").into()),
                };
                let times = self.read(s.input.value(), Type::Scalar, &format!("{what} input"), false)?;
                let outputs = self.read(s.output.value(), ty, &format!("{what} output"), false)?;
                if times.is_empty() || outputs.len() != times.len() * per_key * width {
                    return Err(format!(
                        "{what}: the output has {} values, expected {} keyframes × {width}{}",
                        outputs.len(),
                        times.len(),
                        if per_key == 3 { " × 3 (CUBICSPLINE)" } else { "" }
                    )
                    .into());
                }
                tracks.push(Track {
                    node,
                    property,
                    times,
                    outputs,
                    per_key,
                    width,
                    interpolation,
                });
            }
            out.push(Clip {
                name: a.name.clone().unwrap_or_else(|| ai.to_string()),
                tracks,
            });
        }
        Ok(out)
    }

    /// The paper's thickness a pagecurl book states in its scene's extras, metres.
    fn paper(&self) -> Option<f64> {
        self.root.scenes.iter().find_map(|s| {
            let extras: serde_json::Value = serde_json::from_str(s.extras.as_ref()?.get()).ok()?;
            extras.pointer("/pagecurl/paper")?.as_f64()
        })
    }
}

/// The pose clip `clip` starts from (see the module's text).
fn start_pose(clip: &Clip, clips: &[Clip], leaves: &[Leaf]) -> Pose {
    let mut pose = Pose::default();
    let Some((own, back)) = names::turn_number(&clip.name) else {
        return pose;
    };
    let turns: HashMap<u64, &Clip> = clips
        .iter()
        .filter_map(|c| match names::turn_number(&c.name) {
            Some((n, false)) => Some((n, c)),
            _ => None,
        })
        .collect();
    for leaf in leaves {
        if let Some(turn) = turns.get(&leaf.number) {
            let turned = leaf.number < own || (back && leaf.number == own);
            let end = turn.tracks.iter().map(Track::end).fold(0.0, f64::max);
            pose.apply(turn, if turned { end } else { 0.0 });
        }
    }
    pose
}

/// Which of `leaves` clip `clip` moves: a channel on the leaf, a face or a node above them.
fn moved(clip: &Clip, leaves: &[Leaf], nodes: &Nodes) -> Vec<usize> {
    let driven: std::collections::HashSet<usize> = clip.tracks.iter().map(|t| t.node).collect();
    let above = |mut n: usize| {
        for _ in 0..=nodes.parent.len() {
            if driven.contains(&n) {
                return true;
            }
            match nodes.parent[n] {
                Some(p) => n = p,
                None => return false,
            }
        }
        false
    };
    (0..leaves.len())
        .filter(|&i| {
            let l = &leaves[i];
            above(l.node) || l.faces.iter().any(|(n, _, _)| driven.contains(n))
        })
        .collect()
}

/// Plays the clips (at most [`MAX_CLIPS`] of those that move leaves) and measures the gaps.
fn measure_gaps(leaves: &[Leaf], nodes: &Nodes, clips: &[Clip], paper: Option<f64>) -> Option<LeafGap> {
    use rayon::prelude::*;
    let moving: Vec<(usize, Vec<usize>)> = clips
        .iter()
        .enumerate()
        .map(|(i, c)| (i, moved(c, leaves, nodes)))
        .filter(|(_, m)| !m.is_empty())
        .collect();
    if moving.is_empty() {
        return None;
    }
    // Leaves lying on each other are a paper apart: twice that is always within reach.
    let reach = 2.0 * paper.unwrap_or(0.0);
    let n = moving.len();
    let picked: Vec<&(usize, Vec<usize>)> = if n <= MAX_CLIPS {
        moving.iter().collect()
    } else {
        let mut at: Vec<usize> = (0..MAX_CLIPS).map(|k| k * (n - 1) / (MAX_CLIPS - 1)).collect();
        at.dedup();
        at.into_iter().map(|k| &moving[k]).collect()
    };
    let measured: Vec<(ClipGap, usize)> = picked
        .par_iter()
        .filter_map(|(ci, movers)| clip_gap(&clips[*ci], movers, clips, leaves, nodes, reach))
        .collect();
    let instants = measured.iter().map(|m| m.1).sum();
    let clips_out: Vec<ClipGap> = measured.into_iter().map(|m| m.0).collect();
    let worst = clips_out
        .iter()
        .min_by(|a, b| a.closest.total_cmp(&b.closest))?
        .clone();
    Some(LeafGap {
        closest: worst.closest,
        clip: worst.name.clone(),
        time: worst.time,
        leaves: worst.leaves.clone(),
        paper,
        moving_clips: n,
        measured_clips: clips_out.len(),
        instants,
        clips: clips_out,
    })
}

/// One clip's closest approach, and the instants it was measured at.
fn clip_gap(
    clip: &Clip,
    movers: &[usize],
    clips: &[Clip],
    leaves: &[Leaf],
    nodes: &Nodes,
    reach: f64,
) -> Option<(ClipGap, usize)> {
    let mut times: Vec<f64> = clip.tracks.iter().flat_map(|t| t.times.iter().copied()).collect();
    times.sort_by(f64::total_cmp);
    times.dedup();
    let mut instants = times.clone();
    for w in times.windows(2) {
        instants.extend((1..=BETWEEN).map(|i| w[0] + (w[1] - w[0]) * i as f64 / (BETWEEN + 1) as f64));
    }
    instants.sort_by(f64::total_cmp);
    if instants.len() > MAX_INSTANTS {
        let n = instants.len();
        instants = (0..MAX_INSTANTS)
            .map(|k| instants[k * (n - 1) / (MAX_INSTANTS - 1)])
            .collect();
    }
    let mut pairs: Vec<(usize, usize)> = Vec::new();
    for &m in movers {
        for o in [m.wrapping_sub(1), m + 1] {
            if o < leaves.len() && !pairs.contains(&(m.min(o), m.max(o))) {
                pairs.push((m.min(o), m.max(o)));
            }
        }
    }
    let start = start_pose(clip, clips, leaves);
    // What the clip does not move is placed once.
    let still: HashMap<usize, Placed<'_>> = pairs
        .iter()
        .flat_map(|&(a, b)| [a, b])
        .filter(|i| !movers.contains(i))
        .map(|i| {
            (
                i,
                Placed::new(nodes.mid(&leaves[i], &start), &leaves[i].mid, reach),
            )
        })
        .collect();
    // The side each leaf of a pair starts on of the other, fixed when first in reach.
    let mut sides = vec![[None, None]; pairs.len()];
    let mut best: Option<(f64, f64, usize)> = None;
    for &time in &instants {
        let mut pose = start.clone();
        pose.apply(clip, time);
        let moving: HashMap<usize, Placed<'_>> = movers
            .iter()
            .map(|&i| {
                (
                    i,
                    Placed::new(nodes.mid(&leaves[i], &pose), &leaves[i].mid, reach),
                )
            })
            .collect();
        let placed = |i: usize| {
            moving
                .get(&i)
                .or_else(|| still.get(&i))
                .expect("a leaf of a pair")
        };
        for (k, &(a, b)) in pairs.iter().enumerate() {
            let (pa, pb) = (placed(a), placed(b));
            if !pa.near(pb) {
                continue;
            }
            let ab = gap(&pa.points, pb, &mut sides[k][0]);
            let ba = gap(&pb.points, pa, &mut sides[k][1]);
            if let Some(g) = [ab, ba].into_iter().flatten().min_by(f64::total_cmp)
                && best.is_none_or(|b| g < b.0)
            {
                best = Some((g, time, k));
            }
        }
    }
    let (closest, time, k) = best?;
    let (a, b) = pairs[k];
    Some((
        ClipGap {
            name: clip.name.clone(),
            closest,
            time,
            leaves: [leaves[a].name.clone(), leaves[b].name.clone()],
        },
        instants.len(),
    ))
}
