//! The animation's weights: what the sampler's output holds, stored dense up to
//! [`DENSE_FLOATS`], sparse beyond.
//!
//! The base shape is the first key's, so key k > 0 is morph target k − 1 and the first key
//! has no target (its deltas would all be zero). A key's value is one-hot: 1 for its own
//! target, 0 for every other (all 0 at the first key). A
//! `CUBICSPLINE` output also holds each key's in- and out-tangent, both the slope of the
//! polynomial through the neighbouring keys ([`crate::playback::tangent`]): a few weights a
//! key. glTF lays a sampler's output out key after key, `targets` floats each (for
//! `CUBICSPLINE`: in-tangent, value, out-tangent). Of those N × targets (× 3) floats, O(N)
//! are not zero. A sparse accessor without a buffer view would hold just them, but several
//! importers misread one (Godot 3 takes it for buffer view 0 once it holds more than 2592
//! values; VTK's shapes vary from run to run): so the output is stored dense, every float in a
//! buffer view of its own, which every reader plays. Only past [`DENSE_FLOATS`] (1 MiB of
//! them: 512 keys with LINEAR or STEP, 296 with CUBICSPLINE; keys placed for the bound are at
//! most 241) is it sparse, so that a file of thousands of evenly spaced keys grows with the
//! keys, not with their square.

use crate::options::Interpolation;
use crate::playback::tangent;

/// The most floats a weights output stores dense: 1 MiB of them.
pub(super) const DENSE_FLOATS: usize = 1 << 18;

/// How a weights output is stored: its views' sizes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Stored {
    /// Every float, in one view.
    Dense {
        /// Floats in the output.
        count: usize,
    },
    /// Its non-zero entries: their indices in one view, their values in another.
    Sparse {
        /// Entries.
        entries: usize,
        /// Whether their indices take 32 bits.
        wide: bool,
    },
}

impl Stored {
    /// How an output of `count` floats with `entries` non-zero ones is stored.
    pub(super) fn of(count: usize, entries: usize) -> Stored {
        if count <= DENSE_FLOATS {
            Stored::Dense { count }
        } else {
            Stored::Sparse {
                entries,
                wide: count > usize::from(u16::MAX),
            }
        }
    }

    /// At least as many bytes as the weights of any sampler of `keys` keys take, laid out as
    /// one dense view: for estimates made before the keys are placed. A dense output holds at
    /// most 3 × keys × (keys − 1) floats (`CUBICSPLINE`), and no more than [`DENSE_FLOATS`];
    /// a sparse one at most eleven non-zero weights a key, each an index and a value (the
    /// bytes of two floats).
    pub(super) fn at_most(keys: usize) -> Stored {
        let dense = (3 * keys * keys.saturating_sub(1)).min(DENSE_FLOATS);
        Stored::Dense {
            count: dense.max(22 * keys),
        }
    }
}

/// The weights output of a sampler, as its non-zero entries.
#[derive(Clone, Debug, PartialEq)]
pub(super) struct Weights {
    /// Floats in the whole output (keys × targets, × 3 for `CUBICSPLINE`).
    pub(super) count: usize,
    /// `(index into the output, value)`, indices strictly increasing.
    pub(super) entries: Vec<(u32, f32)>,
}

impl Weights {
    /// The output for keys at `times` (seconds, increasing; the first key is the base shape)
    /// played with `interpolation`.
    pub(super) fn new(times: &[f64], interpolation: Interpolation) -> Weights {
        let keys = times.len();
        let targets = keys - 1;
        let cubic = interpolation == Interpolation::Cubic;
        let per_key = if cubic { 3 * targets } else { targets };
        let mut entries = Vec::with_capacity(if cubic { 11 * keys } else { keys });
        for k in 0..keys {
            let start = k * per_key;
            // Key shape i is target i − 1; the base (key 0) carries no weight.
            let mut put = |block: usize, pairs: &[(usize, f64)]| {
                for &(i, w) in pairs {
                    if i > 0 && w != 0.0 {
                        let index = start + block * targets + (i - 1);
                        entries.push((u32::try_from(index).expect("output fits u32"), w as f32));
                    }
                }
            };
            if cubic {
                let slope = tangent(times, k);
                put(0, &slope);
                put(1, &[(k, 1.0)]);
                put(2, &slope);
            } else {
                put(0, &[(k, 1.0)]);
            }
        }
        Weights {
            count: keys * per_key,
            entries,
        }
    }

    /// The `LINEAR` output of keys whose weights are `rows` (a row a key, a weight a target).
    pub(super) fn of_keys(rows: &[Vec<f32>]) -> Weights {
        let targets = rows.first().map_or(0, Vec::len);
        let entries = (rows.iter().flatten().enumerate())
            .filter(|(_, w)| **w != 0.0)
            .map(|(i, &w)| (u32::try_from(i).expect("output fits u32"), w))
            .collect();
        Weights {
            count: rows.len() * targets,
            entries,
        }
    }

    /// Whether the indices need 32 bits.
    pub(super) fn wide(&self) -> bool {
        self.count > usize::from(u16::MAX)
    }

    /// How this output is stored.
    pub(super) fn stored(&self) -> Stored {
        Stored::of(self.count, self.entries.len())
    }

    /// Every float of the output, little-endian (the view of a dense output).
    pub(super) fn dense_data(&self) -> Vec<u8> {
        let mut out = vec![0u8; 4 * self.count];
        for &(i, v) in &self.entries {
            let at = 4 * i as usize;
            out[at..at + 4].copy_from_slice(&v.to_le_bytes());
        }
        out
    }

    /// Bytes of the indices.
    pub(super) fn index_bytes(&self) -> u64 {
        self.entries.len() as u64 * if self.wide() { 4 } else { 2 }
    }

    /// The indices' bytes, little-endian.
    pub(super) fn index_data(&self) -> Vec<u8> {
        let wide = self.wide();
        let mut out = Vec::with_capacity(self.index_bytes() as usize);
        for &(i, _) in &self.entries {
            if wide {
                out.extend_from_slice(&i.to_le_bytes());
            } else {
                out.extend_from_slice(&(i as u16).to_le_bytes());
            }
        }
        out
    }

    /// The values' bytes, little-endian.
    pub(super) fn value_data(&self) -> Vec<u8> {
        self.entries.iter().flat_map(|e| e.1.to_le_bytes()).collect()
    }

    /// The whole output, dense (for tests).
    #[cfg(test)]
    fn dense(&self) -> Vec<f32> {
        let mut out = vec![0.0; self.count];
        for &(i, v) in &self.entries {
            out[i as usize] = v;
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::playback::{Blend, weights};

    /// The weights glTF's sampler computes from a dense output at `time`, per the
    /// specification's formulas.
    fn sampled(times: &[f64], out: &[f32], cubic: bool, time: f64) -> Vec<f64> {
        let targets = times.len() - 1;
        let at = |k: usize, block: usize, j: usize| {
            let per_key = if cubic { 3 * targets } else { targets };
            f64::from(out[k * per_key + block * targets + j])
        };
        let value = if cubic { 1 } else { 0 };
        let k = times
            .partition_point(|&t| t <= time)
            .saturating_sub(1)
            .min(times.len() - 2);
        let dt = times[k + 1] - times[k];
        let s = ((time - times[k]) / dt).clamp(0.0, 1.0);
        (0..targets)
            .map(|j| {
                if cubic {
                    let (s2, s3) = (s * s, s * s * s);
                    (2.0 * s3 - 3.0 * s2 + 1.0) * at(k, 1, j)
                        + dt * (s3 - 2.0 * s2 + s) * at(k, 2, j)
                        + (-2.0 * s3 + 3.0 * s2) * at(k + 1, 1, j)
                        + dt * (s3 - s2) * at(k + 1, 0, j)
                } else {
                    (1.0 - s) * at(k, value, j) + s * at(k + 1, value, j)
                }
            })
            .collect()
    }

    #[test]
    fn the_sparse_output_plays_as_the_playback_model_says() {
        let times = [0.0, 0.1, 0.3, 0.35, 0.6, 1.0];
        for (interpolation, blend, cubic) in [
            (Interpolation::Cubic, Blend::Cubic, true),
            (Interpolation::Linear, Blend::Linear, false),
        ] {
            let w = Weights::new(&times, interpolation);
            assert!(w.entries.windows(2).all(|p| p[0].0 < p[1].0), "indices increase");
            let dense = w.dense();
            for i in 0..=200 {
                let time = f64::from(i) / 200.0;
                let got = sampled(&times, &dense, cubic, time);
                let mut want = vec![0.0; times.len() - 1];
                for (k, weight) in weights(&times, blend, time) {
                    if k > 0 {
                        want[k - 1] += weight;
                    }
                }
                for (g, w) in got.iter().zip(&want) {
                    assert!(
                        (g - w).abs() < 1e-6,
                        "{interpolation:?} at {time}: {got:?} vs {want:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_output_is_dense_up_to_its_limit_and_estimates_hold_either_way() {
        let times = |n: usize| (0..n).map(|k| k as f64 / (n - 1) as f64).collect::<Vec<_>>();
        let w = Weights::new(&times(7), Interpolation::Cubic);
        let bytes: Vec<u8> = w.dense().iter().flat_map(|v| v.to_le_bytes()).collect();
        assert_eq!(w.dense_data(), bytes);
        assert_eq!(w.stored(), Stored::Dense { count: 3 * 7 * 6 });
        // 512 LINEAR keys fit (512 × 511 floats), 513 do not.
        for (keys, dense) in [(512, true), (513, false)] {
            let w = Weights::new(&times(keys), Interpolation::Linear);
            assert_eq!(matches!(w.stored(), Stored::Dense { .. }), dense, "{keys} keys");
        }
        // The estimate is at least what either storage takes.
        for keys in [2, 100, 296, 297, 512, 513, 3000] {
            let Stored::Dense { count: most } = Stored::at_most(keys) else {
                panic!("an estimate is one dense view")
            };
            for interpolation in [Interpolation::Linear, Interpolation::Cubic] {
                let w = Weights::new(&times(keys), interpolation);
                let bytes = match w.stored() {
                    Stored::Dense { count } => 4 * count,
                    Stored::Sparse { entries, wide } => entries * if wide { 8 } else { 6 },
                };
                assert!(
                    bytes <= 4 * most,
                    "{keys} {interpolation:?}: {bytes} > {}",
                    4 * most
                );
            }
        }
    }

    #[test]
    fn the_entries_grow_with_the_keys_not_their_square() {
        let times = |n: usize| (0..n).map(|k| k as f64 / (n - 1) as f64).collect::<Vec<_>>();
        for n in [10, 100, 3000] {
            let cubic = Weights::new(&times(n), Interpolation::Cubic);
            assert_eq!(cubic.count, 3 * n * (n - 1));
            assert!(cubic.entries.len() <= 11 * n, "{n}: {}", cubic.entries.len());
            let step = Weights::new(&times(n), Interpolation::Step);
            assert_eq!(step.entries.len(), n - 1);
        }
    }
}
