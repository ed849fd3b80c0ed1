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
//! Other clips start from the nodes as the file leaves them.
//!
//! # What is measured of a large book
//!
//! The measure is bounded whatever the number of leaves, clips, keys and seconds, and
//! whatever the leaves' grid; where a bound acts, a note says so, and the report's counts
//! (clips measured, instants) are what was measured:
//!
//! - clips: at most [`MAX_CLIPS`] of those that move leaves, evenly spread, the first and the
//!   last among them (a book's turns are alike: every leaf turns with the same motion);
//! - pairs: at most [`MAX_PAIRS`] pairs of consecutive leaves in a clip, evenly spread (a
//!   riffle of 16 leaves has 17);
//! - instants: at most [`MAX_INSTANTS`] in a clip, evenly spread among its keys and
//!   midpoints; and all clips together at most [`WORK`] vertex visits (a leaf's mid-surface
//!   placed at an instant visits its vertices once, a pair measured both ways twice), shared
//!   among the clips so that a clip that needs less than its share is measured in full and
//!   the others at as many instants as their share allows, evenly spread, never fewer than
//!   two (its first and last); if even that does not fit, fewer clips are measured.
//!
//! Instants come from the keys, not from the seconds: a clip that lies still for a long time
//! costs no more than a quick one. pagecurl's own books (20 to 10000 leaves of 24 × 36
//! quads, a riffle of up to 16 leaves, any duration) are measured in full at every key and
//! halfway between, except a turn whose keyframe file gives it many keys (the 300-leaf
//! example book's 1 s turn): then at several hundred instants a clip, evenly spread, still
//! more than twice a 240 Hz display's.

mod gaps;

use super::playback::{Bracket, blend, bracket};
use super::scene::{Channel, Clip, Property};
use super::*;
use crate::format::names;
use crate::inspect::report::{ClipGap, LeafGap};
use crate::model::mesh::Part;
use crate::model::surface::{Placed, Surface, gap};
use gaps::measure_gaps;
use glam::{DMat4, DQuat};
use std::collections::{BTreeMap, HashMap, HashSet};

/// Clips measured at most.
pub(super) const MAX_CLIPS: usize = 24;

/// Instants measured in one clip at most: a clip of more keys is measured at that many of
/// its instants, evenly spread.
const MAX_INSTANTS: usize = 2048;

/// Pairs of consecutive leaves measured in one clip at most, evenly spread.
const MAX_PAIRS: usize = 32;

/// Vertex visits all measured clips may take together (see the module's text): about ten
/// seconds of one core, and more than a 20-leaf book's clips and a riffle of 16 leaves take.
const WORK: u64 = 1 << 26;

/// Vertices a leaf's face may use for its gap to be measured.
const MAX_LEAF_VERTICES: usize = 1 << 18;

/// Instants measured between each two keys of a clip.
const BETWEEN: usize = 1;

impl Channel {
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

impl Clip {
    fn tracks(&self) -> impl Iterator<Item = &Channel> {
        self.channels.iter().map(|(_, c)| c)
    }
}

/// A face's shape: the vertices its triangles use (in order), their base positions and
/// morph targets' POSITION deltas, and its triangles on them (for a front, the mid-surface's).
struct Shape {
    base: Vec<DVec3>,
    deltas: Vec<Vec<DVec3>>,
    surface: Surface,
}

impl Shape {
    /// The positions of its vertices with morph `weights`.
    fn at(&self, weights: &[f64]) -> Vec<DVec3> {
        let mut out = self.base.clone();
        for (w, d) in weights.iter().zip(&self.deltas) {
            if *w != 0.0 {
                for (o, d) in out.iter_mut().zip(d) {
                    *o += *w * *d;
                }
            }
        }
        out
    }

    fn vertices(&self) -> usize {
        self.base.len()
    }
}

/// A leaf: its node and its faces' nodes and shapes (the front's vertices paired in order
/// with the back's), the front's triangles being its mid-surface's.
struct Leaf {
    name: String,
    number: u64,
    node: usize,
    faces: [(usize, Arc<Shape>); 2],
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
        for t in clip.tracks() {
            self.0.insert((t.node, t.property), t.at(time));
        }
    }
}

impl Nodes {
    fn world(&self, node: usize, pose: &Pose) -> DMat4 {
        let mut m = DMat4::IDENTITY;
        let mut at = Some(node);
        // The hierarchy has no loops (checked); the bound is only a guard.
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
        let face = |(node, shape): &(usize, Arc<Shape>)| {
            let weights = pose
                .0
                .get(&(*node, Property::Weights))
                .unwrap_or(&self.weights[*node]);
            let m = self.world(*node, pose);
            shape
                .at(weights)
                .into_iter()
                .map(|p| m.transform_point3(p))
                .collect::<Vec<_>>()
        };
        let (front, back) = (face(&leaf.faces[0]), face(&leaf.faces[1]));
        front.iter().zip(&back).map(|(f, b)| 0.5 * (*f + *b)).collect()
    }

    /// The nodes whose values place leaf `leaf`: its faces, its node and those above it.
    fn chain(&self, leaf: &Leaf) -> Vec<usize> {
        let mut chain = vec![leaf.faces[0].0, leaf.faces[1].0];
        let mut at = Some(leaf.node);
        while let Some(n) = at {
            if chain.contains(&n) || chain.len() > self.parent.len() {
                break;
            }
            chain.push(n);
            at = self.parent[n];
        }
        chain
    }
}

impl Asset<'_> {
    /// The closest approach of a book's consecutive leaves in its clips, if the file is a
    /// book in pagecurl's layout with clips that move its leaves. `clips` and `parent` are
    /// the animations and the hierarchy as [`scene`](super::scene) checked them.
    pub(super) fn leaf_gap(
        &self,
        clips: &[Clip],
        parent: &[Option<usize>],
        notes: &mut Vec<String>,
    ) -> Fallible<Option<LeafGap>> {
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
        let mut shapes: HashMap<usize, Arc<Shape>> = HashMap::new();
        let mut leaves = Vec::new();
        // Nodes named as leaves without both faces: left out, and said so.
        let mut faceless: Vec<String> = Vec::new();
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
                faceless.push(crate::input::printable(name).into_owned());
                continue;
            };
            let mut face = |n: usize| -> Fallible<(usize, Arc<Shape>)> {
                let mesh = root.nodes[n].mesh.expect("a face with a mesh").value();
                if let Some(s) = shapes.get(&mesh) {
                    return Ok((n, s.clone()));
                }
                let s = Arc::new(self.shape(mesh, notes)?);
                shapes.insert(mesh, s.clone());
                Ok((n, s))
            };
            let faces = [face(front)?, face(back)?];
            if faces[0].1.vertices() > MAX_LEAF_VERTICES {
                notes.push(format!(
                    "leaf gap: {} uses {} vertices a face, over the {MAX_LEAF_VERTICES} measured; not measured",
                    crate::input::printable(name),
                    faces[0].1.vertices()
                ));
                return Ok(None);
            }
            if faces[0].1.vertices() != faces[1].1.vertices() {
                notes.push(format!(
                    "leaf gap: {} front and back use {} and {} vertices; the leaf is left out",
                    crate::input::printable(name),
                    faces[0].1.vertices(),
                    faces[1].1.vertices()
                ));
                continue;
            }
            leaves.push(Leaf {
                name: name.to_string(),
                number,
                node: i,
                faces,
            });
        }
        if !faceless.is_empty() {
            let mut named = faceless[..faceless.len().min(3)].join(", ");
            if faceless.len() > 3 {
                named += &format!(" and {} more", faceless.len() - 3);
            }
            let verb = if faceless.len() == 1 { "has" } else { "have" };
            notes.push(format!(
                "leaf gap: {named} {verb} no front and back child showing a mesh; left out"
            ));
        }
        if leaves.len() < 2 {
            return Ok(None);
        }
        leaves.sort_by_key(|l| l.number);
        let nodes = self.nodes(parent);
        Ok(measure_gaps(&leaves, &nodes, clips, self.paper(), notes))
    }

    /// Mesh `mesh`'s first primitive as a [`Shape`], its memory counted first.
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
        let targets = p.targets.as_deref().unwrap_or_default();
        let indices = match p.indices {
            Some(i) => self.accessor(i.value(), &what)?.count.0,
            None => count as u64,
        };
        // Kept: at most every vertex with each target's delta, the triangles twice (as read,
        // and on the vertices used) and the border's flags; while reading: one accessor's
        // values, twice.
        let vertices = count as u64;
        self.charge(
            vertices
                .saturating_mul(24 * (1 + targets.len() as u64) + 8)
                .saturating_add(indices.saturating_mul(12)),
            || format!("{what}: {count} vertices and {} morph targets", targets.len()),
        )?;
        self.fits(vertices.saturating_mul(48), || {
            format!("{what}: a target, as read")
        })?;
        let triangles = self.triangles(p, count, &what, notes)?;
        let mut used: Vec<u32> = triangles.iter().flatten().copied().collect();
        used.sort_unstable();
        used.dedup();
        let pick = |all: Vec<DVec3>| -> Vec<DVec3> { used.iter().map(|&i| all[i as usize]).collect() };
        let base = pick(self.read_vec3(position, count, &format!("{what} POSITION"), false)?);
        let mut deltas = Vec::new();
        for (k, t) in targets.iter().enumerate() {
            deltas.push(match t.positions {
                Some(i) => pick(self.read_vec3(i.value(), count, &format!("{what} target {k}"), true)?),
                None => vec![DVec3::ZERO; used.len()],
            });
        }
        let mut at = vec![0u32; count];
        for (k, &v) in used.iter().enumerate() {
            at[v as usize] = k as u32;
        }
        let triangles: Vec<[u32; 3]> = triangles.iter().map(|t| t.map(|v| at[v as usize])).collect();
        Ok(Shape {
            base,
            deltas,
            surface: Surface::new(triangles, used.len()),
        })
    }

    fn nodes(&self, parent: &[Option<usize>]) -> Nodes {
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
            parent: parent.to_vec(),
            weights: self
                .root
                .nodes
                .iter()
                .map(|node| {
                    let mesh = node.mesh.map(|m| m.value());
                    let count = mesh.map_or(0, |m| self.mesh_targets(m));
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

    /// The paper's thickness a pagecurl book states in its scene's extras, metres.
    fn paper(&self) -> Option<f64> {
        self.root.scenes.iter().find_map(|s| {
            let extras: serde_json::Value = serde_json::from_str(s.extras.as_ref()?.get()).ok()?;
            extras.pointer("/pagecurl/paper")?.as_f64()
        })
    }
}

/// The pose clip `clip` starts from (see the module's text), on the nodes in `chains` (the
/// others are not looked at): the `turn_` clips of the leaves, in order, that drive any of
/// them.
fn start_pose(clip: &Clip, turns: &HashMap<u64, &Clip>, leaves: &[Leaf], chains: &HashSet<usize>) -> Pose {
    let mut pose = Pose::default();
    let Some((own, back)) = names::turn_number(&clip.name) else {
        return pose;
    };
    for leaf in leaves {
        if let Some(turn) = turns.get(&leaf.number)
            && turn.tracks().any(|t| chains.contains(&t.node))
        {
            let turned = leaf.number < own || (back && leaf.number == own);
            let end = turn.tracks().map(Channel::end).fold(0.0, f64::max);
            pose.apply(turn, if turned { end } else { 0.0 });
        }
    }
    pose
}

/// Which leaves each node places: for a node, the leaves whose faces, node or a node above
/// them it is; a clip that drives it moves them.
fn placing(leaves: &[Leaf], nodes: &Nodes) -> HashMap<usize, Vec<usize>> {
    let mut placing: HashMap<usize, Vec<usize>> = HashMap::new();
    for (i, leaf) in leaves.iter().enumerate() {
        for n in nodes.chain(leaf) {
            placing.entry(n).or_default().push(i);
        }
    }
    placing
}

/// Which of the leaves a clip moves, in order: those its channels' nodes place.
fn moved(clip: &Clip, placing: &HashMap<usize, Vec<usize>>) -> Vec<usize> {
    let mut moved: Vec<usize> = clip
        .tracks()
        .filter_map(|t| placing.get(&t.node))
        .flatten()
        .copied()
        .collect();
    moved.sort_unstable();
    moved.dedup();
    moved
}
