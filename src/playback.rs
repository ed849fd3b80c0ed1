//! What an engine shows between keyframes, and how far that is from the exact turn.
//!
//! An animated glTF file stores the turn as key shapes (morph targets) and an animation whose
//! sampler blends them at the display rate. With one-hot keys (at key k, target k has weight 1
//! and every other weight is 0) the shape shown at any instant is a weighted sum of key shapes,
//! with weights that depend only on the key times and the sampler's interpolation, as the glTF
//! specification defines them ([`weights`]):
//!
//! - `STEP`: key k's shape until the next key;
//! - `LINEAR`: `(1 − s) P_k + s P_{k+1}` with `s` the fraction of the way from key k to k + 1
//!   (a straight chord between key shapes: edges shrink in between);
//! - `CUBICSPLINE`: the cubic Hermite curve through `P_k` and `P_{k+1}` whose tangents are
//!   given by the keys' in- and out-tangents. [`Blend::Cubic`] takes each key's tangent from its
//!   neighbours: the slope at `t_k` of the parabola through keys k − 1, k, k + 1, which is right
//!   for unevenly spaced keys (second-order accurate), and 0 at the first and last key so that
//!   the page starts and lands at rest. Every vertex then follows a C¹ cubic through its key
//!   positions.
//!
//! [`Keyed::error_at`] measures what is shown against the exact turn ([`crate::curl`], `f64`)
//! at many instants: the largest relative change of a paper edge's length (the *playback
//! stretch*) and the largest distance of a vertex from where the exact turn has it, in page
//! heights (the *playback position error*). The keyframe error (the chord error of flat
//! triangles, present at every instant whatever the keys) is measured with them, so that a
//! bound below it can be refused ([`crate::keying`]).

use crate::curl::{self, CurlParams};
use crate::page::Page;
use glam::{DVec2, DVec3};

/// How a sampler blends neighbouring keys (glTF's interpolation modes, one-hot keys).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Blend {
    /// glTF `STEP`: each key's shape until the next key.
    Step,
    /// glTF `LINEAR`: a straight blend of neighbouring key shapes.
    Linear,
    /// glTF `CUBICSPLINE` with tangents from neighbouring keys (see the module docs).
    Cubic,
}

/// The weight of each key's shape at `time` (seconds), as glTF's sampler gives them for
/// one-hot keys at `times` (strictly increasing): at most four `(key, weight)` pairs, whose
/// weights sum to 1. Before the first key and after the last, the end key's shape.
#[must_use]
pub fn weights(times: &[f64], blend: Blend, time: f64) -> Vec<(usize, f64)> {
    let n = times.len();
    assert!(n >= 1, "at least one key");
    if n == 1 || time <= times[0] {
        return vec![(0, 1.0)];
    }
    if time >= times[n - 1] {
        return vec![(n - 1, 1.0)];
    }
    // The key interval [t_k, t_{k+1}) holding `time`.
    let k = times.partition_point(|&t| t <= time) - 1;
    let dt = times[k + 1] - times[k];
    let s = (time - times[k]) / dt;
    match blend {
        Blend::Step => vec![(k, 1.0)],
        Blend::Linear => vec![(k, 1.0 - s), (k + 1, s)],
        Blend::Cubic => {
            let (s2, s3) = (s * s, s * s * s);
            let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
            let h10 = s3 - 2.0 * s2 + s;
            let h01 = -2.0 * s3 + 3.0 * s2;
            let h11 = s3 - s2;
            let mut out: Vec<(usize, f64)> = vec![(k, h00), (k + 1, h01)];
            for (key, h) in [(k, h10), (k + 1, h11)] {
                for (i, c) in tangent(times, key) {
                    out.push((i, dt * h * c));
                }
            }
            merge(out)
        }
    }
}

/// The tangent at key `k` as a combination of key shapes: `Σ c_i P_i` over `(i, c_i)`. The
/// slope of the parabola through keys k − 1, k and k + 1 at t_k; none (zero) at either end.
#[must_use]
pub fn tangent(times: &[f64], k: usize) -> Vec<(usize, f64)> {
    if k == 0 || k + 1 >= times.len() {
        return Vec::new();
    }
    let h0 = times[k] - times[k - 1];
    let h1 = times[k + 1] - times[k];
    vec![
        (k - 1, -h1 / (h0 * (h0 + h1))),
        (k, (h1 - h0) / (h0 * h1)),
        (k + 1, h0 / (h1 * (h0 + h1))),
    ]
}

/// `(key, weight)` pairs with each key once, in key order.
fn merge(mut pairs: Vec<(usize, f64)>) -> Vec<(usize, f64)> {
    pairs.sort_by_key(|p| p.0);
    let mut out: Vec<(usize, f64)> = Vec::with_capacity(4);
    for (i, w) in pairs {
        match out.last_mut() {
            Some(last) if last.0 == i => last.1 += w,
            _ => out.push((i, w)),
        }
    }
    out
}

/// How far what an engine shows is from the exact turn, over a whole playback.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PlaybackError {
    /// The largest relative change of a paper edge's length from its rest length, at any
    /// instant measured (keys and between them).
    pub stretch: f64,
    /// The largest distance of a vertex from its place in the exact turn at the same instant,
    /// in page heights.
    pub position: f64,
    /// The largest relative edge change of the exact turn's own mesh at the instants measured:
    /// the keyframe (chord) error, which no choice of keys removes.
    pub keyframe: f64,
    /// The playback time (seconds) of the worst stretch.
    pub stretch_at: f64,
    /// The playback time (seconds) of the worst position error.
    pub position_at: f64,
}

impl PlaybackError {
    /// The worse of two.
    #[must_use]
    pub fn worst(self, other: PlaybackError) -> PlaybackError {
        let (stretch, stretch_at) = if other.stretch > self.stretch {
            (other.stretch, other.stretch_at)
        } else {
            (self.stretch, self.stretch_at)
        };
        let (position, position_at) = if other.position > self.position {
            (other.position, other.position_at)
        } else {
            (self.position, self.position_at)
        };
        PlaybackError {
            stretch,
            position,
            keyframe: self.keyframe.max(other.keyframe),
            stretch_at,
            position_at,
        }
    }
}

/// A turn as keys: the page, the curl parameters at each key and the key times.
///
/// `params(u)` gives the exact turn at turn time u ∈ [0, 1], which plays at `u × duration`
/// seconds. The key shapes are the exact turn at the keys (`f64`).
pub struct Keyed<'a, F: Fn(f64) -> CurlParams> {
    page: &'a Page,
    params: F,
    duration: f64,
    /// Key times in seconds.
    times: Vec<f64>,
    shapes: Vec<Vec<DVec3>>,
    rest: Vec<DVec2>,
    /// Unique grid edges `(a, b, rest length)`.
    edges: Vec<(usize, usize, f64)>,
}

impl<'a, F: Fn(f64) -> CurlParams> Keyed<'a, F> {
    /// Keys at turn times `keys` (strictly increasing, from 0 to 1) of the turn `params` on
    /// `page`, played over `duration` seconds.
    pub fn new(page: &'a Page, params: F, duration: f64, keys: &[f64]) -> Keyed<'a, F> {
        let rest = page.rest_points();
        let shapes = keys.iter().map(|&u| shape(&rest, params(u))).collect();
        Keyed {
            page,
            params,
            duration,
            times: keys.iter().map(|u| u * duration).collect(),
            shapes,
            edges: grid_edges(page, &rest),
            rest,
        }
    }

    /// Key times in seconds.
    #[must_use]
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The shape shown at `time` seconds (page frame).
    #[must_use]
    pub fn shown(&self, blend: Blend, time: f64) -> Vec<DVec3> {
        let mut out = vec![DVec3::ZERO; self.rest.len()];
        for (k, w) in weights(&self.times, blend, time) {
            for (o, p) in out.iter_mut().zip(&self.shapes[k]) {
                *o += w * *p;
            }
        }
        out
    }

    /// The playback error at the instants `times` (seconds).
    #[must_use]
    pub fn error_at(&self, blend: Blend, times: impl IntoIterator<Item = f64>) -> PlaybackError {
        let height = self.page.size().height;
        let mut worst = PlaybackError::default();
        for time in times {
            let exact = shape(&self.rest, (self.params)(time / self.duration));
            let shown = self.shown(blend, time);
            let position = shown
                .iter()
                .zip(&exact)
                .map(|(a, b)| a.distance(*b))
                .fold(0.0, f64::max)
                / height;
            let stretch = stretch_of(&shown, &self.edges);
            let keyframe = stretch_of(&exact, &self.edges);
            worst = worst.worst(PlaybackError {
                stretch,
                position,
                keyframe,
                stretch_at: time,
                position_at: time,
            });
        }
        worst
    }

    /// The playback error over the key interval starting at key `k`, at `samples` instants
    /// spread evenly inside it (its ends are keys).
    #[must_use]
    pub fn interval_error(&self, blend: Blend, k: usize, samples: usize) -> PlaybackError {
        let (a, b) = (self.times[k], self.times[k + 1]);
        self.error_at(
            blend,
            (1..=samples).map(|i| a + (b - a) * i as f64 / (samples + 1) as f64),
        )
    }
}

/// The exact shape of the page's grid at `params` (page frame, `f64`).
fn shape(rest: &[DVec2], params: CurlParams) -> Vec<DVec3> {
    rest.iter().map(|&p| curl::deform(p, params)).collect()
}

/// The unique edges of the page's triangles (along x, along y, and the (+x, +y) diagonal),
/// with their rest lengths.
fn grid_edges(page: &Page, rest: &[DVec2]) -> Vec<(usize, usize, f64)> {
    let grid = page.grid();
    let mut edges = Vec::new();
    for j in 0..=grid.rows {
        for i in 0..=grid.cols {
            let a = page.index(i, j) as usize;
            let mut push = |b: u32| {
                let b = b as usize;
                edges.push((a, b, rest[a].distance(rest[b])));
            };
            if i < grid.cols {
                push(page.index(i + 1, j));
            }
            if j < grid.rows {
                push(page.index(i, j + 1));
                if i < grid.cols {
                    push(page.index(i + 1, j + 1));
                }
            }
        }
    }
    edges
}

/// The largest relative change of an edge's length from its rest length.
fn stretch_of(points: &[DVec3], edges: &[(usize, usize, f64)]) -> f64 {
    edges
        .iter()
        .map(|&(a, b, rest)| (points[a].distance(points[b]) - rest).abs() / rest)
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_weights_are_those_of_the_gltf_rules_and_sum_to_one() {
        let times = [0.0, 0.1, 0.3, 0.35, 1.0];
        for blend in [Blend::Step, Blend::Linear, Blend::Cubic] {
            for k in 0..=100 {
                let t = k as f64 / 100.0;
                let w = weights(&times, blend, t);
                let sum: f64 = w.iter().map(|p| p.1).sum();
                assert!((sum - 1.0).abs() < 1e-12, "{blend:?} at {t}: {w:?}");
            }
            // At a key, that key alone.
            let at_key: Vec<(usize, f64)> = weights(&times, blend, 0.3)
                .into_iter()
                .filter(|p| p.1 != 0.0)
                .collect();
            assert_eq!(at_key, vec![(2, 1.0)], "{blend:?}");
        }
        // Halfway from 0.1 to 0.3, and a tenth of the way from 0.35 to 1.
        let half = weights(&times, Blend::Linear, 0.2);
        assert!(
            half.len() == 2 && half.iter().all(|p| (p.1 - 0.5).abs() < 1e-12),
            "{half:?}"
        );
        let tenth = weights(&times, Blend::Linear, 0.415);
        assert_eq!(tenth.iter().map(|p| p.0).collect::<Vec<_>>(), [3, 4]);
        assert!((tenth[1].1 - 0.1).abs() < 1e-12, "{tenth:?}");
        assert_eq!(weights(&times, Blend::Step, 0.29), vec![(1, 1.0)]);
    }

    #[test]
    fn the_cubic_reproduces_a_parabola_through_uneven_keys() {
        // Values of a quadratic at uneven keys: the parabola tangents make the interior
        // Hermite pieces exact (the end pieces have zero end tangents, so are not).
        let times = [0.0, 0.2, 0.5, 0.6, 1.0];
        let f = |t: f64| 3.0 * t * t - 2.0 * t + 0.5;
        for k in 1..=2 {
            let (a, b) = (times[k], times[k + 1]);
            for i in 1..10 {
                let t = a + (b - a) * i as f64 / 10.0;
                let v: f64 = weights(&times, Blend::Cubic, t)
                    .iter()
                    .map(|&(j, w)| w * f(times[j]))
                    .sum();
                assert!((v - f(t)).abs() < 1e-12, "t = {t}: {v} vs {}", f(t));
            }
        }
    }
}
