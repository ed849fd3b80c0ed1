//! What the file's own animation shows between its keys: the sampler evaluated as the glTF
//! specification defines STEP, LINEAR and CUBICSPLINE, at [`RATE_HZ`] instants a second and
//! halfway between every two keys, and each mesh shown measured as the frames are (its edges
//! against frame 0's, the paper's for a page in pagecurl's layout).
//!
//! The sampler here is the inspector's own, on purpose: it reads the keys, tangents and
//! interpolation the file holds and evaluates them from the specification's formulas, without
//! the writers' model of the same sampler ([`crate::playback::weights`], which computes what
//! the writers mean to store). A mistake in that model then shows here as a difference
//! between what a file says and what it plays, rather than being repeated on both sides; only
//! the rate of instants ([`RATE_HZ`]) is shared, so that both measure at the same instants.
//!
//! # Bounded whatever the seconds and the keys
//!
//! Between two keys a sampler's output, and so every vertex shown (an affine function of
//! the weights), is a polynomial of degree at most 3 in the fraction `s` of the way from one
//! key to the next, whatever the interval lasts: a second or a year of stillness show the
//! same shapes, only slower. So the instants a second stop mattering past a point: a key
//! interval in which the 240 Hz instants would be more than [`PER_INTERVAL`] is measured at
//! [`PER_INTERVAL`] instants evenly spread in `s` instead (its first key included), which
//! resolves a cubic as finely as a display does a 4-second interval. pagecurl's turns have
//! a dozen or more keys a second: their intervals never come near it at any duration up to
//! about an hour a key.
//!
//! A sampler of very many keys still has a midpoint and at least one instant in every
//! interval: one played at more than [`MAX_PLAYED`] instants in all is measured at that
//! many of them, evenly spread (first and last included), its report saying how many. And
//! all the plays of a file together (its animation and its clips' distinct samplers) show
//! at most [`PLAY_WORK`] vertices: shared out as the leaf gap's work is, a play that needs
//! less than its share in full, the others at fewer instants, evenly spread (never fewer
//! than 2), and if even that does not fit, only as many clips as it allows.

use super::super::measure::{self, Frames};
use super::super::report::PlaybackReport;
use crate::playback::RATE_HZ;
use glam::DVec3;
use std::sync::Arc;

/// A weights sampler as read: key times, the output (`per_key` × targets floats a key) and
/// its interpolation.
pub(super) struct Sampler {
    /// Its input and output accessors.
    pub(super) accessors: (usize, usize),
    pub(super) times: Arc<Vec<f64>>,
    pub(super) outputs: Arc<Vec<f64>>,
    /// 1 for STEP and LINEAR, 3 for CUBICSPLINE (in-tangent, value, out-tangent).
    pub(super) per_key: usize,
    pub(super) interpolation: &'static str,
}

impl Sampler {
    /// Its [`Schedule`]; `None` when the keys hold no time to play.
    pub(super) fn schedule(&self) -> Option<Schedule<'_>> {
        let (first, last) = (*self.times.first()?, *self.times.last()?);
        let duration = last - first;
        (duration.is_finite() && duration > 0.0).then(|| Schedule::new(&self.times))
    }

    /// The non-zero weights `(target, weight)` the sampler gives at `time`, for `targets`
    /// targets.
    pub(super) fn weights(&self, targets: usize, time: f64) -> Vec<(usize, f64)> {
        blend(
            &self.times,
            &self.outputs,
            self.per_key,
            targets,
            self.interpolation,
            time,
        )
        .into_iter()
        .enumerate()
        .filter(|p| p.1 != 0.0)
        .collect()
    }
}

/// Where `time` falls among key `times` (sorted, at least one).
pub(super) enum Bracket {
    /// At or outside the keys: key k's value holds.
    Key(usize),
    /// Between keys k and k + 1, a fraction `s` of the way, `dt` apart.
    Between { k: usize, s: f64, dt: f64 },
}

/// [`Bracket`] of `time` among `times`.
pub(super) fn bracket(times: &[f64], time: f64) -> Bracket {
    let n = times.len();
    if n == 1 || time <= times[0] {
        return Bracket::Key(0);
    }
    if time >= times[n - 1] {
        return Bracket::Key(n - 1);
    }
    // Clamped: keys out of order (which the validator refuses) must not index past the ends.
    let k = times.partition_point(|&t| t <= time).clamp(1, n - 1) - 1;
    let dt = times[k + 1] - times[k];
    Bracket::Between {
        k,
        s: (time - times[k]) / dt,
        dt,
    }
}

/// A sampler's output at `time`, as the glTF specification defines STEP, LINEAR and
/// CUBICSPLINE, component by component: `width` values a key (`per_key` × `width` floats
/// a key in `outputs`: 3 × for CUBICSPLINE's in-tangent, value and out-tangent). LINEAR
/// here is the componentwise blend (a rotation's is a spherical one, which the caller does).
pub(super) fn blend(
    times: &[f64],
    outputs: &[f64],
    per_key: usize,
    width: usize,
    interpolation: &str,
    time: f64,
) -> Vec<f64> {
    let block = |k: usize, b: usize| {
        let start = k * per_key * width + b * width;
        &outputs[start..start + width]
    };
    let (k, s, dt) = match bracket(times, time) {
        Bracket::Key(k) => return block(k, per_key / 2).to_vec(),
        Bracket::Between { k, s, dt } => (k, s, dt),
    };
    let terms: Vec<(&[f64], f64)> = match interpolation {
        "STEP" => vec![(block(k, 0), 1.0)],
        "LINEAR" => vec![(block(k, 0), 1.0 - s), (block(k + 1, 0), s)],
        _ => {
            let (s2, s3) = (s * s, s * s * s);
            vec![
                (block(k, 1), 2.0 * s3 - 3.0 * s2 + 1.0),
                (block(k, 2), dt * (s3 - 2.0 * s2 + s)),
                (block(k + 1, 1), -2.0 * s3 + 3.0 * s2),
                (block(k + 1, 0), dt * (s3 - s2)),
            ]
        }
    };
    (0..width)
        .map(|j| terms.iter().map(|(b, h)| h * b[j]).sum())
        .collect()
}

/// The most instants one key interval is played at (see the module's text).
pub(super) const PER_INTERVAL: usize = 1024;

/// The most instants one sampler is played at (see the module's text).
pub(super) const MAX_PLAYED: usize = 1 << 16;

/// Vertices shown and measured by all the plays of a file together: about three seconds of
/// one core; pagecurl's own files (a 384 × 576 grid at 9 frames shows 112 million) are played
/// in full.
pub(super) const PLAY_WORK: u64 = 1 << 28;

/// The 240 Hz instants of a playback from `first` over `duration` seconds are
/// `first + duration * i / n` for `i` in `0..=n`; this many at most, so that `i` stays exact.
const MAX_GRID: u64 = 1 << 52;

/// Where a [`Schedule`] bounded a playback.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub(super) struct Bounds {
    /// Key intervals played at [`PER_INTERVAL`] instants of their own, of how many.
    pub(super) intervals: (usize, usize),
    /// The instants played and, before they were thinned to that many, the instants, if
    /// they were.
    pub(super) thinned: Option<(usize, usize)>,
}

impl Bounds {
    /// Adds `other`'s counts to these.
    pub(super) fn add(&mut self, other: Bounds) {
        self.intervals.0 += other.intervals.0;
        self.intervals.1 += other.intervals.1;
        if let Some((played, all)) = other.thinned {
            let (p, a) = self.thinned.unwrap_or_default();
            self.thinned = Some((p + played, a + all));
        }
    }

    /// What a note says of them, for a playback named `what`; `None` when nothing was bounded.
    pub(super) fn note(&self, what: &str) -> Option<String> {
        let mut parts = Vec::new();
        if self.intervals.0 > 0 {
            parts.push(format!(
                "{} of {} key intervals played at {PER_INTERVAL} instants each, evenly spread, rather than at {RATE_HZ} Hz (the shape between two keys is a cubic in the fraction of the way, however long they are apart)",
                self.intervals.0, self.intervals.1
            ));
        }
        if let Some((played, all)) = self.thinned {
            parts.push(format!(
                "{played} of {all} instants played, evenly spread, within the bounds of inspect's playing"
            ));
        }
        (!parts.is_empty()).then(|| format!("{what}: {}", parts.join("; ")))
    }
}

/// The instants a sampler of key `times` (at least two, increasing) is played at, sorted: the
/// 240 Hz instants over its span, at most [`PER_INTERVAL`] in any key interval (else that many
/// evenly spread in it), and halfway between every two keys; at most [`MAX_PLAYED`] of them,
/// or fewer if asked ([`Schedule::take`]), evenly spread.
pub(super) struct Schedule<'a> {
    times: &'a [f64],
    /// The 240 Hz instants are `first + duration * i / n`, `i` in `0..=n`.
    n: u64,
    /// Where each key interval's instants end in the sorted list.
    ends: Vec<usize>,
    bounds: Bounds,
}

impl<'a> Schedule<'a> {
    pub(super) fn new(times: &'a [f64]) -> Schedule<'a> {
        let duration = times[times.len() - 1] - times[0];
        let n = ((RATE_HZ * duration).ceil() as u64).clamp(1, MAX_GRID);
        let mut schedule = Schedule {
            times,
            n,
            ends: Vec::with_capacity(times.len() - 1),
            bounds: Bounds::default(),
        };
        let intervals = times.len() - 1;
        let mut total = 0usize;
        for k in 0..intervals {
            let (lo, hi) = schedule.span(k);
            let own = hi - lo > PER_INTERVAL as u64;
            schedule.bounds.intervals.0 += usize::from(own);
            // Its midpoint, and its grid instants or its own.
            let count = if own {
                PER_INTERVAL + usize::from(k + 1 == intervals)
            } else {
                (hi - lo) as usize
            };
            total = total.saturating_add(1 + count);
            schedule.ends.push(total);
        }
        schedule.bounds.intervals.1 = intervals;
        schedule
    }

    /// The instants played unless fewer are asked for.
    pub(super) fn len(&self) -> usize {
        self.ends.last().copied().unwrap_or(0).min(MAX_PLAYED)
    }

    fn grid(&self, i: u64) -> f64 {
        let (first, last) = (self.times[0], self.times[self.times.len() - 1]);
        first + (last - first) * i as f64 / self.n as f64
    }

    /// The first grid index at or after `t` (the grid never decreases with the index).
    fn from(&self, t: f64) -> u64 {
        let (mut lo, mut hi) = (0u64, self.n + 1);
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if self.grid(mid) < t {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        lo
    }

    /// Key interval `k`'s grid indices (the last one's reach past the last key).
    fn span(&self, k: usize) -> (u64, u64) {
        let intervals = self.times.len() - 1;
        let lo = if k == 0 { 0 } else { self.from(self.times[k]) };
        let hi = if k + 1 == intervals {
            self.n + 1
        } else {
            self.from(self.times[k + 1])
        };
        (lo, hi.max(lo))
    }

    /// Key interval `k`'s instants, sorted; every one lies in it (the last's also after it).
    fn chunk(&self, k: usize) -> Vec<f64> {
        let intervals = self.times.len() - 1;
        let (a, b) = (self.times[k], self.times[k + 1]);
        let (lo, hi) = self.span(k);
        let mut out: Vec<f64> = if hi - lo > PER_INTERVAL as u64 {
            let own = PER_INTERVAL + usize::from(k + 1 == intervals);
            (0..own)
                .map(|j| a + (b - a) * j as f64 / PER_INTERVAL as f64)
                .collect()
        } else {
            (lo..hi).map(|i| self.grid(i)).collect()
        };
        out.push(0.5 * (a + b));
        out.sort_by(f64::total_cmp);
        out
    }

    /// At most `most` of the instants (at least 2), evenly spread, the first and last among
    /// them, and where the schedule was bounded.
    pub(super) fn take(&self, most: usize) -> (Vec<f64>, Bounds) {
        let total = self.ends.last().copied().unwrap_or(0);
        let most = most.clamp(2, MAX_PLAYED);
        let intervals = self.times.len() - 1;
        let mut bounds = self.bounds;
        if total <= most {
            return ((0..intervals).flat_map(|k| self.chunk(k)).collect(), bounds);
        }
        bounds.thinned = Some((most, total));
        // The k-th of `most` is instant k (total − 1) / (most − 1), found in its interval,
        // without listing them all.
        let mut out = Vec::with_capacity(most);
        let mut held: Option<(usize, Vec<f64>)> = None;
        for m in 0..most {
            let g = (m as u128 * (total as u128 - 1) / (most as u128 - 1)) as usize;
            let k = self.ends.partition_point(|&e| e <= g);
            let start = if k == 0 { 0 } else { self.ends[k - 1] };
            if held.as_ref().is_none_or(|h| h.0 != k) {
                held = Some((k, self.chunk(k)));
            }
            let values = &held.as_ref().expect("held").1;
            out.push(values[(g - start).min(values.len() - 1)]);
        }
        (out, bounds)
    }
}

/// Adds to `shown` each target's `deltas` times its weight in `weights` (`(target, weight)`
/// pairs, as [`Sampler::weights`] gives them).
pub(super) fn add_weighted(shown: &mut [DVec3], weights: &[(usize, f64)], deltas: &[Vec<DVec3>]) {
    for &(j, w) in weights {
        for (p, d) in shown.iter_mut().zip(&deltas[j]) {
            *p += w * *d;
        }
    }
}

/// Plays `sampler` on the mesh whose base is `base` and whose targets' POSITION deltas are
/// `deltas`, measuring every mesh shown with `frames` (a fresh measure, its first push the
/// base) at no more than `most` instants, and where its [`Schedule`] bounded it. `None` when
/// the keys hold no time to play.
pub(super) fn play(
    sampler: &Sampler,
    base: &[DVec3],
    deltas: &[Vec<DVec3>],
    mut frames: Frames,
    most: usize,
) -> Option<(PlaybackReport, Bounds)> {
    let (instants, bounds) = sampler.schedule()?.take(most);
    frames.push("base".into(), None, base, None);
    let mut shown = base.to_vec();
    for &time in &instants {
        shown.copy_from_slice(base);
        add_weighted(&mut shown, &sampler.weights(deltas.len(), time), deltas);
        frames.push(String::new(), Some(time), &shown, None);
    }
    let reports = frames.finish();
    let worst = measure::worst(&reports[1..]);
    let (edges, paper) = (worst.max_edge_error, worst.paper_edge_error);
    let at = |e: &Option<super::super::Extreme>| e.as_ref().map(|e| (e.value, reports[e.frame].time));
    let (stretch, stretch_at) = match (at(&paper), at(&edges)) {
        (Some((v, t)), _) => (Some(v), t),
        (None, Some((v, t))) => (Some(v), t),
        (None, None) => (None, None),
    };
    Some((
        PlaybackReport {
            interpolation: sampler.interpolation,
            rate_hz: RATE_HZ,
            instants: instants.len(),
            paper: paper.is_some(),
            stretch,
            stretch_at,
            lowest: worst.min_height.map(|e| e.value),
            claimed: None,
        },
        bounds,
    ))
}

/// Plays the animation's sampler (`main`) and the clips' distinct `samplers` (one of them
/// `main`'s is not played again) on the mesh of `base` and `deltas`, measuring each with a
/// fresh `frames()`, all within [`PLAY_WORK`] (see the module's text); what the bounds left
/// out is noted. The reports: `main`'s, and each of `samplers`' (`None` when not played).
pub(super) fn play_all(
    main: Option<&Sampler>,
    samplers: &[Sampler],
    base: &[DVec3],
    deltas: &[Vec<DVec3>],
    frames: impl Fn() -> Frames,
    notes: &mut Vec<String>,
) -> (Option<PlaybackReport>, Vec<Option<PlaybackReport>>) {
    let same = |a: &Sampler, b: &Sampler| a.accessors == b.accessors && a.interpolation == b.interpolation;
    // The plays, main's first; each sampler's play.
    let mut plays: Vec<&Sampler> = main.into_iter().collect();
    let mut play_of = Vec::with_capacity(samplers.len());
    for s in samplers {
        match plays.iter().position(|p| same(p, s)) {
            Some(i) if i == 0 && main.is_some() => play_of.push(i),
            _ => {
                plays.push(s);
                play_of.push(plays.len() - 1);
            }
        }
    }
    let vertices = (base.len() as u64).max(1);
    let schedules: Vec<Option<Schedule<'_>>> = plays.iter().map(|s| s.schedule()).collect();
    // Every play's first and last instants must fit: else fewer plays (main's the first).
    let most = usize::try_from(PLAY_WORK / (2 * vertices))
        .unwrap_or(usize::MAX)
        .max(1);
    let kept: Vec<usize> = super::spread(&(0..plays.len()).collect::<Vec<_>>(), most);
    let costs: Vec<u64> = kept
        .iter()
        .map(|&i| schedules[i].as_ref().map_or(0, |s| s.len() as u64 * vertices))
        .collect();
    let shares = super::share(&costs, PLAY_WORK);
    let mut reports: Vec<Option<(PlaybackReport, Bounds)>> = vec![None; plays.len()];
    for (&i, share) in kept.iter().zip(shares) {
        let most = usize::try_from(share / vertices).unwrap_or(usize::MAX);
        reports[i] = play(plays[i], base, deltas, frames(), most);
    }
    let main_report = main.and_then(|_| reports[0].clone());
    if let Some((_, bounds)) = &main_report {
        notes.extend(bounds.note("the animation's playback"));
    }
    let mut bounds = Bounds::default();
    let clip_plays: Vec<usize> = {
        let mut v = play_of.clone();
        v.sort_unstable();
        v.dedup();
        v
    };
    for &i in &clip_plays {
        if let Some((_, b)) = &reports[i] {
            bounds.add(*b);
        }
    }
    notes.extend(bounds.note("the clips' playback"));
    let unplayed = clip_plays.iter().filter(|i| !kept.contains(i)).count();
    if unplayed > 0 {
        notes.push(format!(
            "the clips' playback: {unplayed} of their {} distinct samplers not played, within the bounds of inspect's playing (their clips show no playback)",
            clip_plays.len()
        ));
    }
    (
        main_report.map(|(p, _)| p),
        play_of
            .iter()
            .map(|&i| reports[i].as_ref().map(|r| r.0.clone()))
            .collect(),
    )
}
