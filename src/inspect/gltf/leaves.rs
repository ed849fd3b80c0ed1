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

use super::playback::{Bracket, blend, bracket};
use super::scene::{Channel, Clip, Property};
use super::*;
use crate::format::names;
use crate::inspect::report::{ClipGap, LeafGap};
use crate::model::mesh::Part;
use crate::model::surface::{Placed, Surface, gap};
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
        self.fits(vertices.saturating_mul(48), || format!("{what}: a target, as read"))?;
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

/// What one clip is measured on: its leaves moving, the pairs of consecutive leaves, the
/// instants, and the vertex visits one instant takes.
struct ClipPlan {
    clip: usize,
    movers: Vec<usize>,
    pairs: Vec<(usize, usize)>,
    instants: Vec<f64>,
    per_instant: u64,
    /// Instants (at most [`MAX_INSTANTS`]) and pairs the clip has, before the work's bound
    /// and [`MAX_PAIRS`].
    all: (usize, usize),
}

impl ClipPlan {
    fn new(clip: usize, movers: Vec<usize>, clips: &[Clip], leaves: &[Leaf]) -> ClipPlan {
        // Each channel's times are in order (checked): the runs merge in linear time.
        let mut times: Vec<f64> = clips[clip]
            .tracks()
            .flat_map(|t| t.times.iter().copied())
            .collect();
        times.sort_by(f64::total_cmp);
        times.dedup();
        let mut instants = times.clone();
        for w in times.windows(2) {
            instants.extend((1..=BETWEEN).map(|i| w[0] + (w[1] - w[0]) * i as f64 / (BETWEEN + 1) as f64));
        }
        drop(times);
        instants.sort_by(f64::total_cmp);
        let mut pairs: Vec<(usize, usize)> = Vec::new();
        let mut seen = HashSet::new();
        for &m in &movers {
            for o in [m.wrapping_sub(1), m + 1] {
                if o < leaves.len() && seen.insert((m.min(o), m.max(o))) {
                    pairs.push((m.min(o), m.max(o)));
                }
            }
        }
        let instants = spread(&instants, MAX_INSTANTS);
        let all = (instants.len(), pairs.len());
        let pairs = spread(&pairs, MAX_PAIRS);
        let movers: Vec<usize> = movers
            .into_iter()
            .filter(|m| pairs.iter().any(|&(a, b)| a == *m || b == *m))
            .collect();
        let vertices = |i: usize| leaves[i].faces[0].1.vertices() as u64;
        let per_instant = movers.iter().map(|&m| vertices(m)).sum::<u64>()
            + pairs.iter().map(|&(a, b)| vertices(a) + vertices(b)).sum::<u64>();
        ClipPlan {
            clip,
            movers,
            pairs,
            instants,
            per_instant: per_instant.max(1),
            all,
        }
    }
}

/// Plays the clips that move leaves (within the bounds of the module's text) and measures the
/// gaps; what the bounds left out is noted.
fn measure_gaps(
    leaves: &[Leaf],
    nodes: &Nodes,
    clips: &[Clip],
    paper: Option<f64>,
    notes: &mut Vec<String>,
) -> Option<LeafGap> {
    use rayon::prelude::*;
    let placing = placing(leaves, nodes);
    let moving: Vec<(usize, Vec<usize>)> = clips
        .iter()
        .enumerate()
        .map(|(i, c)| (i, moved(c, &placing)))
        .filter(|(_, m)| !m.is_empty())
        .collect();
    if moving.is_empty() {
        return None;
    }
    // Leaves lying on each other are a paper apart: twice that is always within reach.
    let reach = 2.0 * paper.unwrap_or(0.0);
    let n = moving.len();
    let picked = spread(&(0..n).collect::<Vec<_>>(), MAX_CLIPS);
    let mut plans: Vec<ClipPlan> = picked
        .iter()
        .map(|&k| ClipPlan::new(moving[k].0, moving[k].1.clone(), clips, leaves))
        .collect();
    // Every clip's first and last instants must fit: else fewer clips.
    let heaviest = plans.iter().map(|p| p.per_instant).max().unwrap_or(1);
    let most = usize::try_from(WORK / (2 * heaviest)).unwrap_or(usize::MAX).max(1);
    if plans.len() > most {
        let keep = spread(&(0..plans.len()).collect::<Vec<_>>(), most);
        let mut all: Vec<Option<ClipPlan>> = plans.into_iter().map(Some).collect();
        plans = keep.into_iter().filter_map(|k| all[k].take()).collect();
    }
    // The work shared out: light clips in full, heavy ones at fewer instants.
    let costs: Vec<u64> = plans
        .iter()
        .map(|p| p.instants.len() as u64 * p.per_instant)
        .collect();
    for (p, share) in plans.iter_mut().zip(share(&costs, WORK)) {
        let affordable = usize::try_from(share / p.per_instant).unwrap_or(usize::MAX);
        if affordable < p.instants.len() {
            p.instants = spread(&p.instants, affordable);
        }
    }
    let thinned = plans.iter().filter(|p| p.instants.len() < p.all.0).count();
    if thinned > 0 {
        let (measured, all) = plans
            .iter()
            .filter(|p| p.instants.len() < p.all.0)
            .fold((0, 0), |(m, a), p| (m + p.instants.len(), a + p.all.0));
        notes.push(format!(
            "leaf gap: {thinned} of the clips measured at fewer instants ({measured} of {all}), evenly spread, within the bound on the measure's work"
        ));
    }
    let crowded = plans.iter().filter(|p| p.pairs.len() < p.all.1).count();
    if crowded > 0 {
        notes.push(format!(
            "leaf gap: {crowded} of the clips measured move more than {MAX_PAIRS} pairs of consecutive leaves; {MAX_PAIRS} of each measured, evenly spread"
        ));
    }
    let turns: HashMap<u64, &Clip> = clips
        .iter()
        .filter_map(|c| match names::turn_number(&c.name) {
            Some((n, false)) => Some((n, c)),
            _ => None,
        })
        .collect();
    let measured: Vec<(ClipGap, usize)> = plans
        .par_iter()
        .filter_map(|p| clip_gap(p, clips, &turns, leaves, nodes, reach))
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
    plan: &ClipPlan,
    clips: &[Clip],
    turns: &HashMap<u64, &Clip>,
    leaves: &[Leaf],
    nodes: &Nodes,
    reach: f64,
) -> Option<(ClipGap, usize)> {
    let clip = &clips[plan.clip];
    let (movers, pairs) = (&plan.movers, &plan.pairs);
    let chains: HashSet<usize> = pairs
        .iter()
        .flat_map(|&(a, b)| [a, b])
        .flat_map(|i| nodes.chain(&leaves[i]))
        .collect();
    let start = start_pose(clip, turns, leaves, &chains);
    // What the clip does not move is placed once.
    let still: HashMap<usize, Placed<'_>> = pairs
        .iter()
        .flat_map(|&(a, b)| [a, b])
        .filter(|i| !movers.contains(i))
        .map(|i| {
            (
                i,
                Placed::new(nodes.mid(&leaves[i], &start), &leaves[i].faces[0].1.surface, reach),
            )
        })
        .collect();
    // The side each leaf of a pair starts on of the other, fixed when first in reach.
    let mut sides = vec![[None, None]; pairs.len()];
    let mut best: Option<(f64, f64, usize)> = None;
    // Every instant sets the same channels: one pose, overwritten.
    let mut pose = start.clone();
    for &time in &plan.instants {
        pose.apply(clip, time);
        let moving: HashMap<usize, Placed<'_>> = movers
            .iter()
            .map(|&i| {
                (
                    i,
                    Placed::new(nodes.mid(&leaves[i], &pose), &leaves[i].faces[0].1.surface, reach),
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
        plan.instants.len(),
    ))
}
