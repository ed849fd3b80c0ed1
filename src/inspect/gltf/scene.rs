//! The scene's nodes and the animations' channels, checked as the Khronos glTF validator
//! checks them, and read once.
//!
//! What the validator calls an error and what would change the meaning of a figure inspect
//! reports is refused here, before any figure is computed, in a message that names the
//! object (and the validator's issue code):
//!
//! - **nodes**: a child, mesh or scene node that does not exist (`UNRESOLVED_REFERENCE`), a
//!   node that is its own child or part of a loop (`NODE_LOOP`), a child listed twice
//!   (`DUPLICATE_ELEMENTS`), a node with two parents (`NODE_PARENT_OVERRIDE`), a scene node that is not a root (`SCENE_NON_ROOT_NODE`), a
//!   matrix beside a translation, rotation or scale (`NODE_MATRIX_TRS`), a rotation that is
//!   not a unit quaternion (`ROTATION_NON_UNIT`), weights on a node or mesh that do not match
//!   its morph targets (`NODE_WEIGHTS_INVALID`, `MESH_INVALID_WEIGHTS_COUNT`) or on a node
//!   without a mesh (`UNSATISFIED_DEPENDENCY`);
//! - **channels**: a sampler or node that does not exist (`UNRESOLVED_REFERENCE`), the
//!   rotation, translation or scale of a node with a matrix
//!   (`ANIMATION_CHANNEL_TARGET_NODE_MATRIX`), the weights of a node whose mesh has no morph
//!   targets, or that has no mesh (`ANIMATION_CHANNEL_TARGET_NODE_WEIGHTS_NO_MORPHS`; a leaf
//!   made to show a cover's mesh, say), two channels of one animation on the same target
//!   (`ANIMATION_DUPLICATE_TARGETS`), an output whose count is not the keys' (times the
//!   targets, times 3 for `CUBICSPLINE`; `ANIMATION_SAMPLER_OUTPUT_ACCESSOR_INVALID_COUNT`);
//! - **samplers' data**: no keys, key times that are NaN or infinite (`ACCESSOR_INVALID_FLOAT`),
//!   negative (`ACCESSOR_ANIMATION_INPUT_NEGATIVE`) or not each after the one before
//!   (`ACCESSOR_ANIMATION_INPUT_NON_INCREASING`); output values that are NaN or infinite
//!   (`ACCESSOR_INVALID_FLOAT`); rotation keys whose length differs from 1 by more than the
//!   validator's [`UNIT_TOLERANCE`], a zero quaternion among them
//!   (`ACCESSOR_ANIMATION_SAMPLER_OUTPUT_NON_NORMALIZED_QUATERNION`).
//!
//! A channel on a path this reader does not know (an extension's) is left out: the validator
//! only warns of it. Samplers no channel uses are not read. Non-finite vertex positions and
//! normals stay reported, not refused (see the [inspect docs](crate::inspect)): they are
//! what an inspection of a broken export is for, and are counted per frame.
//!
//! A sampler's accessors are read once, whatever the number of channels and animations that
//! use them (a book's clips share one motion), and the values of every accessor the channels
//! use are counted against inspect's memory budget, all together, before any is read.

use super::*;
use std::collections::{HashMap, HashSet};
use std::sync::Arc;

/// How far from 1 a unit quaternion's length may be: the Khronos validator's tolerance for
/// four-component unit vectors (slightly more than signed 8-bit quantization's error).
pub(super) const UNIT_TOLERANCE: f64 = 0.00769;

/// What a channel drives.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub(super) enum Property {
    Translation,
    Rotation,
    Scale,
    Weights,
}

impl Property {
    fn name(self) -> &'static str {
        match self {
            Property::Translation => "translation",
            Property::Rotation => "rotation",
            Property::Scale => "scale",
            Property::Weights => "weights",
        }
    }
}

/// One channel, checked and read: the node and property it drives, and its sampler's data
/// (the same allocation for every channel that reads the same accessors).
pub(super) struct Channel {
    pub(super) node: usize,
    pub(super) property: Property,
    /// The sampler's input and output accessors.
    pub(super) accessors: (usize, usize),
    pub(super) times: Arc<Vec<f64>>,
    /// `per_key` × `width` values a key.
    pub(super) outputs: Arc<Vec<f64>>,
    /// 1 for STEP and LINEAR, 3 for CUBICSPLINE (in-tangent, value, out-tangent).
    pub(super) per_key: usize,
    /// Values of one element: 3, 4 (a rotation) or the mesh's morph targets.
    pub(super) width: usize,
    pub(super) interpolation: &'static str,
}

/// One animation as read: its name (its index if it has none) and its channels, in order
/// (those on paths this reader does not know left out).
pub(super) struct Clip {
    pub(super) name: String,
    pub(super) channels: Vec<(usize, Channel)>,
}

/// A channel's plan, before its data is read.
struct Plan {
    animation: usize,
    channel: usize,
    sampler: usize,
    node: usize,
    property: Property,
    input: usize,
    output: usize,
    per_key: usize,
    width: usize,
    interpolation: &'static str,
}

impl Asset<'_> {
    /// A node for messages: `node 3 "sheet_0001"`.
    pub(super) fn node_name(&self, i: usize) -> String {
        match self.root.nodes.get(i).and_then(|n| n.name.as_deref()) {
            Some(name) => format!("node {i} {name:?}"),
            None => format!("node {i}"),
        }
    }

    /// A mesh for messages: `mesh 3 "back cover"`.
    fn mesh_label(&self, i: usize) -> String {
        match self.root.meshes.get(i).and_then(|m| m.name.as_deref()) {
            Some(name) => format!("mesh {i} {name:?}"),
            None => format!("mesh {i}"),
        }
    }

    /// Morph targets of mesh `m` (its first primitive's: glTF requires them equal).
    pub(super) fn mesh_targets(&self, m: usize) -> usize {
        self.root
            .meshes
            .get(m)
            .and_then(|m| m.primitives.first())
            .map_or(0, |p| p.targets.as_ref().map_or(0, Vec::len))
    }

    /// Every node's parent, after refusing what the validator calls an error in the node
    /// hierarchy and the nodes' own values (see the [module docs](self)).
    pub(super) fn check_nodes(&self) -> Fallible<Vec<Option<usize>>> {
        let nodes = &self.root.nodes;
        let n = nodes.len();
        let mut parent: Vec<Option<usize>> = vec![None; n];
        for (i, node) in nodes.iter().enumerate() {
            let what = || self.node_name(i);
            for c in node.children.iter().flatten().map(|c| c.value()) {
                if c >= n {
                    return Err(format!(
                        "{}: child {c} does not exist (the file has {n} nodes; the validator's UNRESOLVED_REFERENCE)",
                        what()
                    )
                    .into());
                }
                if c == i {
                    return Err(format!("{} is its own child (the validator's NODE_LOOP)", what()).into());
                }
                if parent[c] == Some(i) {
                    return Err(format!(
                        "{} lists {} among its children twice (the validator's DUPLICATE_ELEMENTS)",
                        what(),
                        self.node_name(c)
                    )
                    .into());
                }
                if let Some(p) = parent[c] {
                    return Err(format!(
                        "{} has two parents, node {p} and node {i} (the validator's NODE_PARENT_OVERRIDE)",
                        self.node_name(c)
                    )
                    .into());
                }
                parent[c] = Some(i);
            }
            if let Some(m) = node.mesh.map(|m| m.value()) {
                if m >= self.root.meshes.len() {
                    return Err(format!(
                        "{}: mesh {m} does not exist (the file has {} meshes; the validator's UNRESOLVED_REFERENCE)",
                        what(),
                        self.root.meshes.len()
                    )
                    .into());
                }
                if let Some(w) = &node.weights
                    && w.len() != self.mesh_targets(m)
                {
                    return Err(format!(
                        "{}: {} weights for the {} morph targets of {} (the validator's NODE_WEIGHTS_INVALID)",
                        what(),
                        w.len(),
                        self.mesh_targets(m),
                        self.mesh_label(m)
                    )
                    .into());
                }
            } else if node.weights.is_some() {
                return Err(format!(
                    "{} has weights but no mesh (the validator's UNSATISFIED_DEPENDENCY)",
                    what()
                )
                .into());
            }
            if node.matrix.is_some()
                && (node.translation.is_some() || node.rotation.is_some() || node.scale.is_some())
            {
                return Err(format!(
                    "{} has both a matrix and a translation, rotation or scale (the validator's NODE_MATRIX_TRS)",
                    what()
                )
                .into());
            }
            if let Some(q) = node.rotation {
                let length = q.0.iter().map(|&c| f64::from(c).powi(2)).sum::<f64>().sqrt();
                if (length - 1.0).abs() > UNIT_TOLERANCE {
                    return Err(format!(
                        "{}: its rotation has length {}, not 1 (the validator's ROTATION_NON_UNIT)",
                        what(),
                        length_text(length)
                    )
                    .into());
                }
            }
        }
        for (i, m) in self.root.meshes.iter().enumerate() {
            if let Some(w) = &m.weights
                && w.len() != self.mesh_targets(i)
            {
                return Err(format!(
                    "{}: {} weights for its {} morph targets (the validator's MESH_INVALID_WEIGHTS_COUNT)",
                    self.mesh_label(i),
                    w.len(),
                    self.mesh_targets(i)
                )
                .into());
            }
        }
        // One parent each: a loop is a parent chain that comes back to where it started.
        // 0: not seen, 1: on the chain being walked, 2: leads to a root.
        let mut state = vec![0u8; n];
        for start in 0..n {
            let mut chain: Vec<usize> = Vec::new();
            let mut at = Some(start);
            while let Some(i) = at {
                match state[i] {
                    2 => break,
                    1 => {
                        let from = chain.iter().position(|&c| c == i).unwrap_or(0);
                        let mut looped: Vec<String> = chain[from..].iter().map(|c| c.to_string()).collect();
                        if looped.len() > 8 {
                            looped.truncate(8);
                            looped.push("…".into());
                        }
                        looped.push(i.to_string());
                        return Err(format!(
                            "{} is part of a node loop (child to parent: {}; the validator's NODE_LOOP)",
                            self.node_name(i),
                            looped.join(" → ")
                        )
                        .into());
                    }
                    _ => {
                        state[i] = 1;
                        chain.push(i);
                        at = parent[i];
                    }
                }
            }
            for c in chain {
                state[c] = 2;
            }
        }
        for (si, scene) in self.root.scenes.iter().enumerate() {
            for r in scene.nodes.iter().map(|r| r.value()) {
                match parent.get(r) {
                    None => {
                        return Err(format!(
                            "scene {si}: node {r} does not exist (the file has {n} nodes; the validator's UNRESOLVED_REFERENCE)"
                        )
                        .into());
                    }
                    Some(Some(p)) => {
                        return Err(format!(
                            "scene {si}: {} is not a root node: it is a child of node {p} (the validator's SCENE_NON_ROOT_NODE)",
                            self.node_name(r)
                        )
                        .into());
                    }
                    Some(None) => {}
                }
            }
        }
        Ok(parent)
    }

    /// Every animation's channels, checked (see the [module docs](self)) and read, each
    /// sampler's accessors once.
    pub(super) fn clips(&self) -> Fallible<Vec<Clip>> {
        use json::animation::{Interpolation, Property as P};
        let nodes = self.root.nodes.len();
        let mut plans = Vec::new();
        for (ai, a) in self.root.animations.iter().enumerate() {
            let mut targets: HashMap<(usize, Property), usize> = HashMap::new();
            for (ci, c) in a.channels.iter().enumerate() {
                let what = format!("animation {ai} channel {ci}");
                let si = c.sampler.value();
                let s = a
                    .samplers
                    .get(si)
                    .ok_or_else(|| {
                        format!(
                            "{what}: sampler {si} does not exist (the animation has {} samplers; the validator's UNRESOLVED_REFERENCE)",
                            a.samplers.len()
                        )
                    })?;
                let node = c.target.node.value();
                if node >= nodes {
                    return Err(format!(
                        "{what}: node {node} does not exist (the file has {nodes} nodes; the validator's UNRESOLVED_REFERENCE)"
                    )
                    .into());
                }
                let (property, width) = match c.target.path {
                    Valid(P::Translation) => (Property::Translation, 3),
                    Valid(P::Rotation) => (Property::Rotation, 4),
                    Valid(P::Scale) => (Property::Scale, 3),
                    Valid(P::MorphTargetWeights) => {
                        let mesh = self.root.nodes[node].mesh.map(|m| m.value());
                        let targets = mesh.map_or(0, |m| self.mesh_targets(m));
                        if targets == 0 {
                            return Err(format!(
                                "{what} drives the morph weights of {}, {} (the validator's ANIMATION_CHANNEL_TARGET_NODE_WEIGHTS_NO_MORPHS)",
                                self.node_name(node),
                                match mesh {
                                    Some(m) => format!("whose {} has no morph targets", self.mesh_label(m)),
                                    None => "which has no mesh".into(),
                                }
                            )
                            .into());
                        }
                        (Property::Weights, targets)
                    }
                    Checked::Invalid => continue,
                };
                if property != Property::Weights && self.root.nodes[node].matrix.is_some() {
                    return Err(format!(
                        "{what} drives the {} of {}, which has a matrix (the validator's ANIMATION_CHANNEL_TARGET_NODE_MATRIX)",
                        property.name(),
                        self.node_name(node)
                    )
                    .into());
                }
                if let Some(other) = targets.insert((node, property), ci) {
                    return Err(format!(
                        "{what} drives the {} of {}, as channel {other} does (the validator's ANIMATION_DUPLICATE_TARGETS)",
                        property.name(),
                        self.node_name(node)
                    )
                    .into());
                }
                let (interpolation, per_key) = match s.interpolation {
                    Valid(Interpolation::Linear) => ("LINEAR", 1),
                    Valid(Interpolation::Step) => ("STEP", 1),
                    Valid(Interpolation::CubicSpline) => ("CUBICSPLINE", 3),
                    Checked::Invalid => return Err(format!("{what}: unknown interpolation").into()),
                };
                let (input, output) = (s.input.value(), s.output.value());
                let keys = self.accessor(input, &format!("{what} input"))?.count.0;
                let declared = self.accessor(output, &format!("{what} output"))?.count.0;
                // Weights are scalars, one a target; the others one element a key.
                let elements = if property == Property::Weights { width } else { 1 };
                let expected = keys
                    .checked_mul(elements as u64)
                    .and_then(|n| n.checked_mul(per_key as u64));
                if expected != Some(declared) {
                    let per = if property == Property::Weights {
                        format!(" × {width} targets")
                    } else {
                        String::new()
                    };
                    return Err(format!(
                        "{what}: the output has {declared} values, expected {keys} keyframes{per}{} (the validator's ANIMATION_SAMPLER_OUTPUT_ACCESSOR_INVALID_COUNT)",
                        if per_key == 3 { " × 3 (CUBICSPLINE)" } else { "" }
                    )
                    .into());
                }
                plans.push(Plan {
                    animation: ai,
                    channel: ci,
                    sampler: si,
                    node,
                    property,
                    input,
                    output,
                    per_key,
                    width,
                    interpolation,
                });
            }
        }
        self.read_plans(&plans)?;
        let mut clips: Vec<Clip> = (self.root.animations.iter().enumerate())
            .map(|(i, a)| Clip {
                name: a.name.clone().unwrap_or_else(|| i.to_string()),
                channels: Vec::new(),
            })
            .collect();
        let shared = |i: usize| self.values.borrow().get(&i).cloned().unwrap_or_default();
        for p in plans {
            clips[p.animation].channels.push((
                p.channel,
                Channel {
                    node: p.node,
                    property: p.property,
                    accessors: (p.input, p.output),
                    times: shared(p.input),
                    outputs: shared(p.output),
                    per_key: p.per_key,
                    width: p.width,
                    interpolation: p.interpolation,
                },
            ));
        }
        Ok(clips)
    }

    /// Reads the accessors of every planned channel once, after counting all their values
    /// against the budget, and checks the samplers' data.
    fn read_plans(&self, plans: &[Plan]) -> Fallible<()> {
        // Every accessor once, with the type and the name of its first use.
        let mut order: Vec<(usize, Type, String, bool)> = Vec::new();
        let mut seen = HashSet::new();
        for p in plans {
            let sampler = format!("animation {} sampler {}", p.animation, p.sampler);
            let ty = match p.property {
                Property::Weights => Type::Scalar,
                Property::Rotation => Type::Vec4,
                _ => Type::Vec3,
            };
            for (i, ty, what, fixed) in [
                (p.input, Type::Scalar, format!("{sampler} input"), false),
                (p.output, ty, format!("{sampler} output"), true),
            ] {
                if seen.insert(i) {
                    order.push((i, ty, what, fixed));
                }
            }
        }
        let mut bytes = 0u64;
        for (i, ty, what, fixed) in &order {
            let l = self.locate(*i, *ty, what, *fixed)?;
            bytes = bytes.saturating_add((l.count as u64).saturating_mul(l.dims as u64).saturating_mul(8));
        }
        self.charge(bytes, || {
            format!(
                "the animations' samplers ({} accessors read by {} channels)",
                order.len(),
                plans.len()
            )
        })?;
        for (i, ty, what, fixed) in &order {
            let values = self.read(*i, *ty, what, *fixed)?;
            self.values.borrow_mut().insert(*i, Arc::new(values));
        }
        let values = self.values.borrow();
        let mut checked = HashSet::new();
        for p in plans {
            let what = format!("animation {} sampler {}", p.animation, p.sampler);
            if checked.insert((p.input, None)) {
                check_times(&values[&p.input])
                    .map_err(|m| format!("{what}: input accessor {}: {m}", p.input))?;
            }
            let rotation = p.property == Property::Rotation;
            if checked.insert((p.output, Some((rotation, p.per_key)))) {
                check_outputs(&values[&p.output], rotation.then_some(p.per_key))
                    .map_err(|m| format!("{what}: output accessor {}: {m}", p.output))?;
            }
        }
        Ok(())
    }
}

/// A value read from a file, for a message: as the file's `f32` has it when it is one
/// (`-1.5e-9`, not its 17 digits as `f64`), `NaN`, `infinite` or `-infinite`.
fn number(x: f64) -> String {
    if x.is_nan() {
        return "NaN".into();
    }
    if x.is_infinite() {
        return if x > 0.0 { "infinite" } else { "-infinite" }.into();
    }
    let single = x as f32;
    if f64::from(single) == x {
        if single != 0.0 && !(1e-4..1e15).contains(&single.abs()) {
            format!("{single:e}")
        } else {
            single.to_string()
        }
    } else {
        crate::limits::short_number(x)
    }
}

/// A quaternion's length for a message: `0`, or four decimals.
fn length_text(length: f64) -> String {
    if length == 0.0 {
        "0".into()
    } else if length.is_finite() {
        format!("{length:.4}")
    } else {
        number(length)
    }
}

/// Why key times are not what glTF requires, if they are not: at least one, each finite,
/// none negative, each after the one before.
fn check_times(times: &[f64]) -> std::result::Result<(), String> {
    let n = number;
    if times.is_empty() {
        return Err("no keys".into());
    }
    for (k, &t) in times.iter().enumerate() {
        if !t.is_finite() {
            return Err(format!(
                "key {k}'s time is {} (the validator's ACCESSOR_INVALID_FLOAT)",
                n(t)
            ));
        }
        if t < 0.0 {
            return Err(format!(
                "key {k}'s time {} s is negative (the validator's ACCESSOR_ANIMATION_INPUT_NEGATIVE)",
                n(t)
            ));
        }
        if k > 0 && t <= times[k - 1] {
            return Err(format!(
                "key {k}'s time {} s is not after key {}'s, {} s (the validator's ACCESSOR_ANIMATION_INPUT_NON_INCREASING)",
                n(t),
                k - 1,
                n(times[k - 1])
            ));
        }
    }
    Ok(())
}

/// Why a sampler's output values are not what glTF requires, if they are not: each finite,
/// and for a rotation (`per_key` values a key, the middle one the value) each key's value a
/// unit quaternion.
fn check_outputs(values: &[f64], rotation: Option<usize>) -> std::result::Result<(), String> {
    if let Some(k) = values.iter().position(|v| !v.is_finite()) {
        return Err(format!(
            "value {k} is {} (the validator's ACCESSOR_INVALID_FLOAT)",
            number(values[k])
        ));
    }
    if let Some(per_key) = rotation {
        for (k, key) in values.chunks_exact(4 * per_key).enumerate() {
            let q = &key[4 * (per_key / 2)..4 * (per_key / 2) + 4];
            let length = q.iter().map(|c| c * c).sum::<f64>().sqrt();
            if (length - 1.0).abs() > UNIT_TOLERANCE {
                return Err(format!(
                    "key {k}'s rotation has length {}, not 1 (the validator's ACCESSOR_ANIMATION_SAMPLER_OUTPUT_NON_NORMALIZED_QUATERNION)",
                    length_text(length)
                ));
            }
        }
    }
    Ok(())
}
