//! The animation on the mesh's morph weights: which keyframes are one-hot and when each
//! target is shown.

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
        let found = self.root.animations.iter().enumerate().find_map(|(ai, a)| {
            a.channels.iter().enumerate().find_map(|(ci, c)| {
                (c.target.path == Valid(json::animation::Property::MorphTargetWeights)
                    && holds(c.target.node.value()))
                .then_some((ai, a, ci, c))
            })
        });
        let Some((ai, anim, ci, channel)) = found else {
            return Ok((None, times));
        };
        let what = format!("animation {ai} channel {ci}");
        let sampler = anim
            .samplers
            .get(channel.sampler.value())
            .ok_or_else(|| format!("{what}: sampler {} does not exist", channel.sampler.value()))?;
        let (interpolation, per_key, inputs, outputs) = self.read_sampler(sampler, targets, &what)?;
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
            times: inputs.clone(),
            outputs,
            per_key,
            interpolation,
        });
        let node = channel.target.node.value();
        Ok((
            Some(AnimationReport {
                index: ai,
                name: anim.name.clone(),
                node,
                node_name: self.root.nodes.get(node).and_then(|n| n.name.clone()),
                interpolation,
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

    /// A weights sampler's interpolation, values a key (3 for CUBICSPLINE), input and output,
    /// the output's count checked against the keys and `targets` before it is read.
    fn read_sampler(
        &self,
        sampler: &json::animation::Sampler,
        targets: usize,
        what: &str,
    ) -> Fallible<(&'static str, usize, Vec<f64>, Vec<f64>)> {
        let (interpolation, per_key) = match sampler.interpolation {
            Valid(json::animation::Interpolation::Linear) => ("LINEAR", 1),
            Valid(json::animation::Interpolation::Step) => ("STEP", 1),
            Valid(json::animation::Interpolation::CubicSpline) => ("CUBICSPLINE", 3),
            Checked::Invalid => return Err(format!("{what}: unknown interpolation").into()),
        };
        let inputs = self.read(
            sampler.input.value(),
            Type::Scalar,
            &format!("{what} input"),
            false,
        )?;
        let keys = inputs.len();
        // The output's count is compared before it is read: then it is fixed by the
        // keyframes and the targets.
        let output = sampler.output.value();
        let declared = self.accessor(output, &format!("{what} output"))?.count.0;
        let expected = keys.checked_mul(targets).and_then(|n| n.checked_mul(per_key));
        if expected.map(|n| n as u64) != Some(declared) {
            return Err(format!(
                "{what}: the output has {declared} values, expected {keys} keyframes × {targets} targets{}",
                if per_key == 3 { " × 3 (CUBICSPLINE)" } else { "" }
            )
            .into());
        }
        let outputs = self.read(output, Type::Scalar, &format!("{what} output"), true)?;
        Ok((interpolation, per_key, inputs, outputs))
    }

    /// For a file with several animations (a book's clips): each one's weights sampler on a
    /// node whose mesh reads the morph targets of mesh `mesh` (the same accessors), read once
    /// for every distinct sampler, and how many channels move nodes rigidly.
    pub(super) fn clip_samplers(
        &self,
        mesh: usize,
        targets: usize,
    ) -> Fallible<(Vec<ClipSampler>, Vec<super::playback::Sampler>)> {
        if self.root.animations.len() < 2 || targets == 0 {
            return Ok((Vec::new(), Vec::new()));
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
        let mut clips = Vec::new();
        for (ai, a) in self.root.animations.iter().enumerate() {
            let name = a.name.clone().unwrap_or_else(|| ai.to_string());
            let weights = a.channels.iter().enumerate().find(|(_, c)| {
                c.target.path == Valid(json::animation::Property::MorphTargetWeights)
                    && shows_ours(c.target.node.value())
            });
            let rigid = a
                .channels
                .iter()
                .filter(|c| c.target.path != Valid(json::animation::Property::MorphTargetWeights))
                .count();
            let mut clip = ClipSampler {
                name,
                node: None,
                rigid,
                sampler: None,
            };
            if let Some((ci, c)) = weights {
                let what = format!("animation {ai} channel {ci}");
                let s = a
                    .samplers
                    .get(c.sampler.value())
                    .ok_or_else(|| format!("{what}: sampler {} does not exist", c.sampler.value()))?;
                let key = (
                    s.input.value(),
                    s.output.value(),
                    match s.interpolation {
                        Valid(json::animation::Interpolation::Linear) => "LINEAR",
                        Valid(json::animation::Interpolation::Step) => "STEP",
                        _ => "CUBICSPLINE",
                    },
                );
                let index = match read.iter().find(|(k, _)| *k == key) {
                    Some(&(_, i)) => i,
                    None => {
                        let (interpolation, per_key, times, outputs) =
                            self.read_sampler(s, targets, &what)?;
                        samplers.push(super::playback::Sampler {
                            times,
                            outputs,
                            per_key,
                            interpolation,
                        });
                        read.push((key, samplers.len() - 1));
                        samplers.len() - 1
                    }
                };
                let node = c.target.node.value();
                clip.node = Some(
                    self.root
                        .nodes
                        .get(node)
                        .and_then(|n| n.name.clone())
                        .unwrap_or_else(|| node.to_string()),
                );
                clip.sampler = Some(index);
            }
            clips.push(clip);
        }
        Ok((clips, samplers))
    }
}
