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

use super::super::measure::{self, Frames};
use super::super::report::PlaybackReport;
use crate::playback::RATE_HZ;
use glam::DVec3;

/// A weights sampler as read: key times, the output (`per_key` × targets floats a key) and
/// its interpolation.
pub(super) struct Sampler {
    pub(super) times: Vec<f64>,
    pub(super) outputs: Vec<f64>,
    /// 1 for STEP and LINEAR, 3 for CUBICSPLINE (in-tangent, value, out-tangent).
    pub(super) per_key: usize,
    pub(super) interpolation: &'static str,
}

impl Sampler {
    /// The non-zero weights `(target, weight)` the sampler gives at `time`, for `targets`
    /// targets.
    fn weights(&self, targets: usize, time: f64) -> Vec<(usize, f64)> {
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

/// Plays `sampler` on the mesh whose base is `base` and whose targets' POSITION deltas are
/// `deltas`, measuring every mesh shown with `frames` (a fresh measure, its first push the
/// base). `None` when the keys hold no time to play.
pub(super) fn play(
    sampler: &Sampler,
    base: &[DVec3],
    deltas: &[Vec<DVec3>],
    mut frames: Frames,
) -> Option<PlaybackReport> {
    let (first, last) = (*sampler.times.first()?, *sampler.times.last()?);
    let duration = last - first;
    if !(duration.is_finite() && duration > 0.0) {
        return None;
    }
    let n = ((RATE_HZ * duration).ceil() as usize).clamp(1, 1 << 20);
    let mut instants: Vec<f64> = (0..=n).map(|i| first + duration * i as f64 / n as f64).collect();
    instants.extend(sampler.times.windows(2).map(|w| 0.5 * (w[0] + w[1])));
    instants.sort_by(f64::total_cmp);
    frames.push("base".into(), None, base, None);
    let mut shown = base.to_vec();
    for &time in &instants {
        shown.copy_from_slice(base);
        for (j, w) in sampler.weights(deltas.len(), time) {
            for (p, d) in shown.iter_mut().zip(&deltas[j]) {
                *p += w * *d;
            }
        }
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
    Some(PlaybackReport {
        interpolation: sampler.interpolation,
        rate_hz: RATE_HZ,
        instants: instants.len(),
        paper: paper.is_some(),
        stretch,
        stretch_at,
        lowest: worst.min_height.map(|e| e.value),
        claimed: None,
    })
}
