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
//!   neighbours ([`tangent`]): the slope at `t_k` of the polynomial through keys k − 2 … k + 2,
//!   which is right for unevenly spaced keys (fourth-order accurate), and 0 at the first and
//!   last key so that the page starts and lands at rest. Every vertex then follows a C¹ cubic
//!   through its key positions. (The parabola through three keys, second-order accurate, needs
//!   about a quarter more keys for the same bound on the built-in turns.)
//!
//! [`Keyed::error_at`] measures what is shown against the exact turn ([`crate::curl`], `f64`)
//! at many instants: the largest relative change of a paper edge's length (the *playback
//! stretch*) and the largest distance of a vertex from where the exact turn has it, in page
//! heights (the *playback position error*). The keyframe error (the chord error of flat
//! triangles, present at every instant whatever the keys) is measured with them, so that a
//! bound below it can be refused ([`crate::keying`]).

use crate::curl::{self, CurlParams};

/// Instants a second [`Keyed::playback_error`] measures: a fast display's rate.
pub const RATE_HZ: f64 = 240.0;

/// The most instants a playback is measured at evenly over its length: [`RATE_HZ`] a second
/// of a turn up to 10 s long. A longer turn is the same motion slowed down (its keys stand at
/// the same shares of it, with the same shapes), so it is measured at as many instants, at
/// the same shares of it ([`rate_hz`]), and the work does not grow with its length.
pub const MOST_INSTANTS: usize = 2400;

/// Instants a second a playback of `duration` seconds is measured at: [`RATE_HZ`], or fewer
/// for a turn so long that they would be more than [`MOST_INSTANTS`].
#[must_use]
pub fn rate_hz(duration: f64) -> f64 {
    RATE_HZ.min(MOST_INSTANTS as f64 / duration)
}

/// How many intervals [`rate_hz`] cuts `span` seconds of a playback of `duration` into (at
/// least `least`): `factor` × its instants over that span, rounded up.
#[must_use]
pub fn spread(span: f64, duration: f64, factor: f64, least: usize) -> usize {
    let n = (factor * (span / duration) * (rate_hz(duration) * duration).min(MOST_INSTANTS as f64)).ceil();
    (n as usize).max(least)
}
use crate::page::Page;
use glam::{DVec2, DVec3};
use std::sync::atomic::{AtomicBool, Ordering};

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

/// Where a sampler stands at `time` among keys at `times` (strictly increasing, one at
/// least): glTF's rule, the same for every interpolation and every sampler the writers
/// write (morph weights and rotations alike).
///
/// See also [`hermite`], [`weights`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Bracket {
    /// At or before the first key, at or after the last, or the only key: its value holds.
    Held(usize),
    /// Inside the interval from key `key` to the next, which lasts `dt` seconds, a fraction
    /// `s` (0 ≤ s < 1) of the way through it.
    Inside {
        /// The interval's first key.
        key: usize,
        /// The interval's length, seconds.
        dt: f64,
        /// How far through the interval `time` is.
        s: f64,
    },
}

/// [`Bracket`] of `time` among `times`.
///
/// # Panics
/// If `times` is empty.
#[must_use]
pub fn bracket(times: &[f64], time: f64) -> Bracket {
    let last = times.len() - 1;
    match time {
        _ if last == 0 || time <= times[0] => Bracket::Held(0),
        _ if time >= times[last] => Bracket::Held(last),
        _ => {
            // The key interval [t_k, t_{k+1}) holding `time`.
            let key = times.partition_point(|&t| t <= time) - 1;
            let dt = times[key + 1] - times[key];
            let s = (time - times[key]) / dt;
            Bracket::Inside { key, dt, s }
        }
    }
}

/// glTF's `CUBICSPLINE` basis at fraction `s` of a key interval: the weights of the first
/// key's value, of its out-tangent times the interval's length, of the second key's value
/// and of its in-tangent times the length.
#[inline]
#[must_use]
pub fn hermite(s: f64) -> [f64; 4] {
    let (s2, s3) = (s * s, s * s * s);
    [
        2.0 * s3 - 3.0 * s2 + 1.0,
        s3 - 2.0 * s2 + s,
        -2.0 * s3 + 3.0 * s2,
        s3 - s2,
    ]
}

/// The weight of each key's shape at `time` (seconds), as glTF's sampler gives them for
/// one-hot keys at `times` (strictly increasing): at most four `(key, weight)` pairs, whose
/// weights sum to 1. Before the first key and after the last, the end key's shape
/// ([`bracket`]).
#[must_use]
pub fn weights(times: &[f64], blend: Blend, time: f64) -> Vec<(usize, f64)> {
    assert!(!times.is_empty(), "at least one key");
    let (k, dt, s) = match bracket(times, time) {
        Bracket::Held(k) => return vec![(k, 1.0)],
        Bracket::Inside { key, dt, s } => (key, dt, s),
    };
    match blend {
        Blend::Step => vec![(k, 1.0)],
        Blend::Linear => vec![(k, 1.0 - s), (k + 1, s)],
        Blend::Cubic => {
            let [h00, h10, h01, h11] = hermite(s);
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

/// The instants a playback of keys at `times` is measured at, over `duration` seconds:
/// [`rate_hz`] a second (the first and last included; at most [`MOST_INSTANTS`] intervals),
/// then halfway between every two keys.
#[must_use]
pub fn instants(times: &[f64], duration: f64) -> Vec<f64> {
    let n = spread(duration, duration, 1.0, 1);
    let mut out: Vec<f64> = (0..=n).map(|i| duration * i as f64 / n as f64).collect();
    out.extend(times.windows(2).map(|w| 0.5 * (w[0] + w[1])));
    out
}

/// Keys on either side of key k whose shapes make its tangent: five keys in all where there
/// are as many, fewer near the ends.
pub const TANGENT_REACH: usize = 2;

/// The tangent at key `k` as a combination of key shapes: `Σ c_i P_i` over `(i, c_i)`. The
/// slope at t_k of the polynomial through keys k − 2 … k + 2 (as many as there are), which is
/// exact for key values on a polynomial of degree four (and of degree three next to the
/// ends), however unevenly the keys are spaced; none (zero) at either end, so that the page
/// starts and lands at rest.
#[must_use]
pub fn tangent(times: &[f64], k: usize) -> Vec<(usize, f64)> {
    let n = times.len();
    if k == 0 || k + 1 >= n {
        return Vec::new();
    }
    let (lo, hi) = (k.saturating_sub(TANGENT_REACH), (k + TANGENT_REACH).min(n - 1));
    let t = |i: usize| times[i];
    // The derivative at t_k of each Lagrange basis polynomial on keys lo..=hi.
    (lo..=hi)
        .map(|i| {
            let c = if i == k {
                (lo..=hi).filter(|&m| m != k).map(|m| 1.0 / (t(k) - t(m))).sum()
            } else {
                let others = || (lo..=hi).filter(move |&m| m != i);
                let num: f64 = others().filter(|&m| m != k).map(|m| t(k) - t(m)).product();
                let den: f64 = others().map(|m| t(i) - t(m)).product();
                num / den
            };
            (i, c)
        })
        .collect()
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
/// seconds. The key shapes are the exact turn at the keys (`f64`), on the page's grid or, for
/// a big grid, on probes: [`PROBES`] grid vertices at most, spread evenly over the page, each
/// with its grid edges (the errors are smooth over the page, so probes find their largest
/// values to within a few per cent).
pub struct Keyed<'a, F: Fn(f64) -> CurlParams> {
    page: &'a Page,
    params: F,
    duration: f64,
    /// Key times in turn time (0 to 1).
    keys: Vec<f64>,
    /// Key times in seconds.
    times: Vec<f64>,
    shapes: Vec<Vec<DVec3>>,
    /// Rest positions of the probed vertices.
    rest: Vec<DVec2>,
    /// The probed vertices' grid indices.
    grid: Vec<u32>,
    /// Edges between probed vertices, by index into `rest`.
    edges: Vec<Edge>,
    /// Once this is raised, measures stop short ([`Keyed::stopping_on`]).
    stop: Option<&'a AtomicBool>,
}

/// An edge between two probed vertices: `(a, b, rest length)`.
type Edge = (usize, usize, f64);

/// About the most grid vertices [`Keyed`] follows: all of them on grids of up to a quarter as
/// many (45 × 45 quads); on bigger grids each probe brings the far ends of its edges.
pub const PROBES: usize = 8192;

impl<'a, F: Fn(f64) -> CurlParams> Keyed<'a, F> {
    /// Keys at turn times `keys` (strictly increasing, from 0 to 1) of the turn `params` on
    /// `page`, played over `duration` seconds.
    pub fn new(page: &'a Page, params: F, duration: f64, keys: &[f64]) -> Keyed<'a, F> {
        Keyed::probing(page, params, duration, keys, PROBES)
    }

    /// [`Keyed::new`] following about `probes` grid vertices at most (see [`PROBES`]).
    pub fn probing(page: &'a Page, params: F, duration: f64, keys: &[f64], probes: usize) -> Keyed<'a, F> {
        let (rest, grid, edges) = probe(page, probes);
        let mut keyed = Keyed {
            page,
            params,
            duration,
            keys: Vec::new(),
            times: Vec::new(),
            shapes: Vec::new(),
            rest,
            grid,
            edges,
            stop: None,
        };
        for &u in keys {
            keyed.insert(keyed.keys.len(), u);
        }
        keyed
    }

    /// These keys, whose measures stop short once `stop` is raised (a cancellation): they
    /// then report no more than the instants measured so far, so the work that uses them
    /// ends soon, and its caller, seeing the flag, throws the result away.
    #[must_use]
    pub(crate) fn stopping_on(mut self, stop: Option<&'a AtomicBool>) -> Keyed<'a, F> {
        self.stop = stop;
        self
    }

    /// Whether the flag of [`Keyed::stopping_on`] is raised.
    pub(crate) fn stopped(&self) -> bool {
        self.stop.is_some_and(|s| s.load(Ordering::Relaxed))
    }

    /// Puts a key at turn time `u` in place `index` (between its neighbours).
    pub fn insert(&mut self, index: usize, u: f64) {
        self.keys.insert(index, u);
        self.times.insert(index, u * self.duration);
        self.shapes.insert(index, shape(&self.rest, (self.params)(u)));
    }

    /// Takes key `index` out, returning it (its turn time and shape) for [`Keyed::put`].
    pub fn take(&mut self, index: usize) -> (f64, Vec<DVec3>) {
        self.times.remove(index);
        (self.keys.remove(index), self.shapes.remove(index))
    }

    /// Puts back in place `index` a key [`Keyed::take`] took out.
    pub fn put(&mut self, index: usize, (u, shape): (f64, Vec<DVec3>)) {
        self.keys.insert(index, u);
        self.times.insert(index, u * self.duration);
        self.shapes.insert(index, shape);
    }

    /// Moves key `index`'s shape by `by[i]` at every grid vertex i (page frame, metres): the
    /// key as a file stores it after rounding, rather than the exact turn there.
    ///
    /// # Panics
    /// If `by` does not hold one vector per grid vertex.
    pub(crate) fn shift(&mut self, index: usize, by: &[glam::Vec3]) {
        assert_eq!(by.len(), self.page.grid_vertex_count());
        for (p, &i) in self.shapes[index].iter_mut().zip(&self.grid) {
            *p += by[i as usize].as_dvec3();
        }
    }

    /// Key times in turn time (0 to 1).
    #[must_use]
    pub fn keys(&self) -> &[f64] {
        &self.keys
    }

    /// Key times in seconds.
    #[must_use]
    pub fn times(&self) -> &[f64] {
        &self.times
    }

    /// The shape shown at `time` seconds (page frame, probed vertices).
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
            if self.stopped() {
                break;
            }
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

    /// [`Keyed::error_at`] over `times`, measured in parallel.
    #[must_use]
    pub fn error_par(&self, blend: Blend, times: &[f64]) -> PlaybackError
    where
        F: Sync,
    {
        use rayon::prelude::*;
        times
            .par_chunks(16)
            .map(|chunk| self.error_at(blend, chunk.iter().copied()))
            .reduce(PlaybackError::default, PlaybackError::worst)
    }

    /// What a player shows over the whole playback, against the exact turn, at the
    /// [`instants`] of its keys.
    #[must_use]
    pub fn playback_error(&self, blend: Blend) -> PlaybackError
    where
        F: Sync,
    {
        self.error_par(blend, &instants(&self.times, self.duration))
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

/// The probed vertices' rest positions, their grid indices and their grid edges: every grid
/// vertex on a grid of up to `most` vertices, else the vertices on every s-th column and row (and the last),
/// each with the grid edges leaving it ([`Page::edges_from`]), their far ends probed too.
fn probe(page: &Page, most: usize) -> (Vec<DVec2>, Vec<u32>, Vec<Edge>) {
    let grid = page.grid();
    let all = page.rest_points();
    let stride = |quads: u32| -> u32 {
        let s = (2.0 * (all.len() as f64 / most.max(4) as f64).sqrt()).ceil() as u32;
        s.clamp(1, quads.max(1))
    };
    let lines = |quads: u32| -> Vec<u32> {
        let s = stride(quads);
        let mut v: Vec<u32> = (0..=quads).step_by(s as usize).collect();
        if *v.last().expect("one line") != quads {
            v.push(quads);
        }
        v
    };
    let (cols, rows) = (lines(grid.cols), lines(grid.rows));
    let mut index = std::collections::HashMap::new();
    let (mut rest, mut probed) = (Vec::new(), Vec::new());
    let mut id = |i: u32, j: u32, rest: &mut Vec<DVec2>| -> usize {
        *index.entry((i, j)).or_insert_with(|| {
            probed.push(page.index(i, j));
            rest.push(all[page.index(i, j) as usize]);
            rest.len() - 1
        })
    };
    let mut edges = Vec::new();
    for &j in &rows {
        for &i in &cols {
            let a = id(i, j, &mut rest);
            for (bi, bj) in page.edges_from(i, j) {
                let b = id(bi, bj, &mut rest);
                edges.push((a, b, rest[a].distance(rest[b])));
            }
        }
    }
    (rest, probed, edges)
}

/// The exact shape of the page's grid at `params` (page frame, `f64`).
fn shape(rest: &[DVec2], params: CurlParams) -> Vec<DVec3> {
    rest.iter().map(|&p| curl::deform(p, params)).collect()
}

/// The largest relative change of an edge's length from its rest length.
fn stretch_of(points: &[DVec3], edges: &[Edge]) -> f64 {
    edges
        .iter()
        .map(|&(a, b, rest)| (points[a].distance(points[b]) - rest).abs() / rest)
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_long_playback_is_measured_at_a_bounded_number_of_instants() {
        let u = [0.0, 0.25, 0.5, 1.0];
        let at = |duration: f64| {
            let times: Vec<f64> = u.iter().map(|u| u * duration).collect();
            instants(&times, duration)
        };
        assert_eq!(at(1.0).len(), 241 + 3);
        let ten = at(10.0);
        for duration in [20.0, 1e3, 1e5] {
            let long = at(duration);
            assert_eq!(long.len(), ten.len(), "{duration} s");
            // The same instants of the turn, slowed down.
            for (a, b) in ten.iter().zip(&long) {
                assert!((a / 10.0 - b / duration).abs() < 1e-12, "{duration} s");
            }
        }
    }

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
    fn the_bracket_holds_the_end_keys_and_finds_the_interval_inside() {
        let times = [0.0, 0.25, 1.0];
        assert_eq!(bracket(&times, -1.0), Bracket::Held(0));
        assert_eq!(bracket(&times, 0.0), Bracket::Held(0));
        assert_eq!(bracket(&times, 1.0), Bracket::Held(2));
        assert_eq!(bracket(&times, 7.0), Bracket::Held(2));
        assert_eq!(bracket(&[0.5], 0.7), Bracket::Held(0));
        let inside = |key, dt, s| Bracket::Inside { key, dt, s };
        assert_eq!(bracket(&times, 0.25), inside(1, 0.75, 0.0));
        assert_eq!(bracket(&times, 0.125), inside(0, 0.25, 0.5));
        assert_eq!(bracket(&times, 0.625), inside(1, 0.75, 0.5));
    }

    #[test]
    fn the_cubic_reproduces_a_cubic_through_uneven_keys() {
        // Values of a cubic at uneven keys: the tangents (exact for it) make every interior
        // Hermite piece exact; the end pieces have zero end tangents, so are not.
        let times = [0.0, 0.2, 0.5, 0.6, 0.75, 1.0];
        let f = |t: f64| 4.0 * t * t * t + 3.0 * t * t - 2.0 * t + 0.5;
        for k in 1..=3 {
            let (a, b) = (times[k], times[k + 1]);
            for i in 1..10 {
                let t = a + (b - a) * f64::from(i) / 10.0;
                let v: f64 = weights(&times, Blend::Cubic, t)
                    .iter()
                    .map(|&(j, w)| w * f(times[j]))
                    .sum();
                assert!((v - f(t)).abs() < 1e-12, "t = {t}: {v} vs {}", f(t));
            }
        }
    }

    #[test]
    fn tangents_are_exact_for_a_quartic_inside_and_zero_at_the_ends() {
        let times = [0.0, 0.1, 0.25, 0.3, 0.6, 0.7, 1.0];
        let f = |t: f64| t.powi(4) - 2.0 * t * t * t + t;
        let df = |t: f64| 4.0 * t.powi(3) - 6.0 * t * t + 1.0;
        for k in 2..=4 {
            let slope: f64 = tangent(&times, k).iter().map(|&(i, c)| c * f(times[i])).sum();
            assert!((slope - df(times[k])).abs() < 1e-10, "key {k}: {slope}");
        }
        assert!(tangent(&times, 0).is_empty() && tangent(&times, 6).is_empty());
    }

    #[test]
    fn probes_cover_a_big_page_with_its_own_edges() {
        use crate::page::{Grid, PageSize};
        let small = Page::new(PageSize::default(), Grid { cols: 24, rows: 36 }).unwrap();
        let (rest, _, edges) = probe(&small, PROBES);
        assert_eq!(rest.len(), small.grid_vertex_count());
        assert_eq!(edges.len(), 24 * 37 + 25 * 36 + 24 * 36);
        let big = Page::new(PageSize::default(), Grid { cols: 400, rows: 600 }).unwrap();
        let (rest, _, edges) = probe(&big, PROBES);
        assert!(
            rest.len() <= PROBES * 5 / 4 && rest.len() > PROBES / 8,
            "{}",
            rest.len()
        );
        // Every probed edge is a grid edge: one quad long at most.
        let (w, h) = (big.size().width / 400.0, big.size().height / 600.0);
        assert!(edges.iter().all(|e| e.2 <= (w * w + h * h).sqrt() * (1.0 + 1e-9)));
        // The page's far corner is probed.
        let far = DVec2::new(big.size().width, big.size().height);
        assert!(rest.iter().any(|p| p.distance(far) < 1e-12));
    }
}
