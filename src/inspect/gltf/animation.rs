//! The animation on the mesh's morph weights: which keyframes are one-hot and when each
//! target is shown.

use super::*;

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
}
