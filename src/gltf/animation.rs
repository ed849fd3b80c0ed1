//! Animations: a clip's channels, each a node's property driven by a sampler, and channels
//! that play the same keys (the same input and output accessors) sharing one sampler.

use crate::options::Interpolation;
use gltf_json as json;
use json::validation::Checked::Valid;

/// glTF's name for how a sampler blends between keys.
#[must_use]
pub(crate) fn interpolation(interpolation: Interpolation) -> json::animation::Interpolation {
    match interpolation {
        Interpolation::Cubic => json::animation::Interpolation::CubicSpline,
        Interpolation::Linear => json::animation::Interpolation::Linear,
        Interpolation::Step => json::animation::Interpolation::Step,
    }
}

/// One clip, built channel by channel.
pub(crate) struct Clip {
    name: String,
    interpolation: json::animation::Interpolation,
    samplers: Vec<json::animation::Sampler>,
    channels: Vec<json::animation::Channel>,
}

impl Clip {
    /// An empty clip named `name`, whose samplers blend by `interpolation`.
    pub(crate) fn new(name: String, interpolation: Interpolation) -> Clip {
        Clip {
            name,
            interpolation: self::interpolation(interpolation),
            samplers: Vec::new(),
            channels: Vec::new(),
        }
    }

    /// Drives `node`'s `path` by the keys at `input` with values `output`, through the
    /// sampler of an earlier channel that plays the same keys, or a new one.
    pub(crate) fn channel(
        &mut self,
        node: json::Index<json::Node>,
        path: json::animation::Property,
        input: json::Index<json::Accessor>,
        output: json::Index<json::Accessor>,
    ) {
        let sampler = match (self.samplers.iter()).position(|s| s.input == input && s.output == output) {
            Some(i) => i,
            None => {
                self.samplers.push(json::animation::Sampler {
                    input,
                    output,
                    interpolation: Valid(self.interpolation),
                    extensions: None,
                    extras: None,
                });
                self.samplers.len() - 1
            }
        };
        self.channels.push(json::animation::Channel {
            sampler: json::Index::new(sampler as u32),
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

    /// The clip as glTF writes it.
    pub(crate) fn into_json(self) -> json::Animation {
        json::Animation {
            name: Some(self.name),
            channels: self.channels,
            samplers: self.samplers,
            extensions: None,
            extras: None,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use json::animation::Property::{MorphTargetWeights, Rotation};

    #[test]
    fn channels_that_play_the_same_keys_share_a_sampler() {
        let (a, b) = (json::Index::new(0), json::Index::new(1));
        let (input, other, output) = (json::Index::new(0), json::Index::new(1), json::Index::new(2));
        let mut clip = Clip::new("turn".into(), Interpolation::Cubic);
        clip.channel(a, Rotation, input, output);
        clip.channel(b, MorphTargetWeights, input, output);
        clip.channel(b, Rotation, other, output);
        let clip = clip.into_json();
        let samplers: Vec<u32> = clip.channels.iter().map(|c| c.sampler.value() as u32).collect();
        assert_eq!(samplers, [0, 0, 1]);
        assert_eq!(clip.samplers.len(), 2);
        assert_eq!(
            clip.samplers[1].interpolation,
            Valid(json::animation::Interpolation::CubicSpline)
        );
    }
}
