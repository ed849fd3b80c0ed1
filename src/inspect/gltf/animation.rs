//! The animation on the mesh's morph weights: which keyframes are one-hot and when each
//! target is shown.

use super::scene::{Clip, Property};
use super::*;

/// One clip's weights on the inspected mesh's targets: its name, the node its channel drives,
/// how many of its channels move nodes rigidly, and which of the distinct samplers read it
/// plays (see [`Asset::clip_samplers`]).
pub(super) struct ClipSampler {
    pub(super) name: String,
    pub(super) node: Option<String>,
    pub(super) rigid: usize,
    pub(super) sampler: Option<usize>,
}

/// When each frame is shown, from the animation's one-hot keyframes (and an all-zero one for
/// the base).
pub(super) struct FrameTimes {
    pub(super) base: Option<f64>,
    pub(super) targets: Vec<Option<f64>>,
    /// The sampler as read, to play it.
    pub(super) sampler: Option<super::playback::Sampler>,
}

impl Asset<'_> {
    /// The first animation channel on the morph weights of a node holding mesh `mesh`, and
    /// the time at which each frame is shown by a one-hot keyframe.
    pub(super) fn animation(
        &self,
        mesh: usize,
        targets: usize,
        clips: &[Clip],
    ) -> Fallible<(Option<AnimationReport>, FrameTimes)> {
        let mut times = FrameTimes {
            base: None,
            targets: vec![None; targets],
            sampler: None,
        };
        if targets == 0 {
            return Ok((None, times));
        }
        let holds = |node: usize| {
            self.root
                .nodes
                .get(node)
                .is_some_and(|n| n.mesh.is_some_and(|m| m.value() == mesh))
        };
        let found = clips.iter().enumerate().find_map(|(ai, clip)| {
            clip.channels
                .iter()
                .find_map(|(_, c)| (c.property == Property::Weights && holds(c.node)).then_some((ai, c)))
        });
        let Some((ai, channel)) = found else {
            return Ok((None, times));
        };
        let anim = &self.root.animations[ai];
        let (inputs, outputs, per_key) = (&channel.times, &channel.outputs, channel.per_key);
        let keys = inputs.len();
        // In order: key k shows target k, or (the base being the first key's shape) the base
        // at key 0 and target k − 1 at key k.
        let offset = keys.wrapping_sub(targets);
        let (mut one_hot, mut not_one_hot, mut in_order) = (0, Vec::new(), offset <= 1);
        for (k, key) in outputs.chunks_exact(targets * per_key).enumerate() {
            // CUBICSPLINE stores in-tangents, values and out-tangents: the values are the middle.
            let weights = key
                .get(targets * (per_key / 2)..targets * (per_key / 2 + 1))
                .unwrap_or_default();
            let ones: Vec<usize> = (0..targets).filter(|&j| weights.get(j) == Some(&1.0)).collect();
            let zeros = weights.iter().filter(|w| **w == 0.0).count();
            let time = inputs.get(k).copied();
            match ones.as_slice() {
                [j] if zeros == targets - 1 => {
                    one_hot += 1;
                    in_order &= *j + offset == k;
                    if let Some(slot) = times.targets.get_mut(*j) {
                        slot.get_or_insert(time.unwrap_or(f64::NAN));
                    }
                }
                [] if zeros == targets => {
                    in_order &= offset == 1 && k == 0;
                    times.base.get_or_insert(time.unwrap_or(f64::NAN));
                }
                _ => {
                    in_order = false;
                    not_one_hot.push(k);
                }
            }
        }
        times.sampler = Some(super::playback::Sampler {
            accessors: channel.accessors,
            times: inputs.clone(),
            outputs: outputs.clone(),
            per_key,
            interpolation: channel.interpolation,
        });
        let node = channel.node;
        Ok((
            Some(AnimationReport {
                index: ai,
                name: anim.name.clone(),
                node,
                node_name: self.root.nodes.get(node).and_then(|n| n.name.clone()),
                interpolation: channel.interpolation,
                keyframes: keys,
                duration: inputs.last().copied(),
                one_hot,
                not_one_hot,
                in_order,
                clips: (self.root.animations.iter().enumerate())
                    .map(|(i, a)| a.name.clone().unwrap_or_else(|| i.to_string()))
                    .collect(),
            }),
            times,
        ))
    }

    /// For a file with several animations (a book's clips): each one's weights sampler on a
    /// node whose mesh reads the morph targets of mesh `mesh` (the same accessors), one for
    /// every distinct sampler, and how many channels move nodes rigidly.
    pub(super) fn clip_samplers(
        &self,
        mesh: usize,
        targets: usize,
        clips: &[Clip],
    ) -> (Vec<ClipSampler>, Vec<super::playback::Sampler>) {
        if self.root.animations.len() < 2 || targets == 0 {
            return (Vec::new(), Vec::new());
        }
        let first_target = |m: usize| {
            let p = self.root.meshes.get(m)?.primitives.first()?;
            let t = p.targets.as_ref()?.first()?;
            Some(t.positions?.value())
        };
        let ours = first_target(mesh);
        let shows_ours = |node: usize| {
            self.root
                .nodes
                .get(node)
                .and_then(|n| n.mesh)
                .is_some_and(|m| m.value() == mesh || (ours.is_some() && first_target(m.value()) == ours))
        };
        let mut read: Vec<((usize, usize, &'static str), usize)> = Vec::new();
        let mut samplers = Vec::new();
        let mut out = Vec::new();
        for (clip, a) in clips.iter().zip(&self.root.animations) {
            let weights = clip
                .channels
                .iter()
                .find(|(_, c)| c.property == Property::Weights && shows_ours(c.node) && c.width == targets);
            let rigid = a
                .channels
                .iter()
                .filter(|c| c.target.path != Valid(json::animation::Property::MorphTargetWeights))
                .count();
            let mut played = ClipSampler {
                name: clip.name.clone(),
                node: None,
                rigid,
                sampler: None,
            };
            if let Some((_, c)) = weights {
                let key = (c.accessors.0, c.accessors.1, c.interpolation);
                let index = match read.iter().find(|(k, _)| *k == key) {
                    Some(&(_, i)) => i,
                    None => {
                        samplers.push(super::playback::Sampler {
                            accessors: c.accessors,
                            times: c.times.clone(),
                            outputs: c.outputs.clone(),
                            per_key: c.per_key,
                            interpolation: c.interpolation,
                        });
                        read.push((key, samplers.len() - 1));
                        samplers.len() - 1
                    }
                };
                played.node = Some(
                    self.root
                        .nodes
                        .get(c.node)
                        .and_then(|n| n.name.clone())
                        .unwrap_or_else(|| c.node.to_string()),
                );
                played.sampler = Some(index);
            }
            out.push(played);
        }
        (out, samplers)
    }
}
