//! The clips' keys as the file stores them (`f32`): the curl's times and weights (dense;
//! `CUBICSPLINE`'s with their tangents), forwards and back; the rotation's times and quaternions, forwards and back; the
//! covers' hinges opening and closing; and the riffle's times, each leaf's the turn's
//! shifted. Every clip's samplers read these few outputs.

use super::super::motion::{self, SpinKeys};
use super::super::plan::Plan;
use super::views::{View, Way};
use crate::playback::Blend;

/// Every key output of the book.
pub(crate) struct Keys {
    /// The curl's key times, forwards and back, seconds (each an `f32`, held as `f64`).
    curl_times: [Vec<f64>; 2],
    /// Their weights outputs (none without targets).
    weights: [Vec<f32>; 2],
    /// The rotation's key times, forwards and back (evenly spaced cubic keys: the same).
    spin_times: [Vec<f32>; 2],
    /// Its outputs, forwards and back.
    spin: [Vec<f32>; 2],
    /// The covers' key times (`[closing]`: evenly spaced cubic keys, the same), and the
    /// hinges' outputs (`[closing][board]`).
    cover_times: [Vec<f32>; 2],
    hinges: [[Vec<f32>; 2]; 2],
    /// Each riffle leaf's times: its rotation's, its curl's.
    riffle: Vec<(Vec<f32>, Vec<f32>)>,
}

/// The output of one-hot weights for keys at `times` whose shapes are `shape[k]` (`None`:
/// the base shape, no weight), over `targets` targets: every weight of every key (dense),
/// for `CUBICSPLINE` with its in- and out-tangents.
fn weights_output(times: &[f64], shape: &[Option<usize>], targets: usize, blend: Blend) -> Vec<f32> {
    if blend != Blend::Cubic {
        let mut out = vec![0.0f32; times.len() * targets];
        for (k, j) in shape.iter().enumerate() {
            if let Some(j) = j {
                out[k * targets + j] = 1.0;
            }
        }
        return out;
    }
    let mut out = vec![0.0f32; 3 * times.len() * targets];
    for k in 0..times.len() {
        let block = |b: usize| 3 * k * targets + b * targets;
        let tangent = crate::playback::tangent(times, k);
        for b in [0, 2] {
            for &(i, c) in &tangent {
                if let Some(j) = shape[i] {
                    out[block(b) + j] += c as f32;
                }
            }
        }
        if let Some(j) = shape[k] {
            out[block(1) + j] = 1.0;
        }
    }
    out
}

/// Turn times `keys` played backwards over `duration`: 1 − each, last first, as `f32`
/// seconds (evenly spaced cubic keys are their own mirror image, and keep their times).
fn mirrored(keys: &[f64], duration: f64, blend: Blend) -> Vec<f64> {
    if blend == Blend::Cubic {
        return keys.to_vec();
    }
    (keys.iter().rev())
        // From the turn times, as the curl's back times are: never before 0.
        .map(|&u| f64::from(((1.0 - u) * duration) as f32) / duration)
        .collect()
}

/// `times` as `f32` seconds.
fn to_f32(times: impl Iterator<Item = f64>) -> Vec<f32> {
    times.map(|t| t as f32).collect()
}

impl Keys {
    /// The keys of `plan`'s clips.
    pub(crate) fn new(plan: &Plan) -> Keys {
        let book = plan.book;
        let (turn, size, duration) = (&book.turn, book.size, book.duration);
        let blend = book.interpolation.blend();
        let n = plan.keys.len();
        let targets = n - 2;
        let times: Vec<f64> = (plan.keys.iter())
            .map(|&u| f64::from((u * duration) as f32))
            .collect();
        // From the turn times, not as `duration` less the turn's stored times: the turn's last
        // key, rounded to an f32, can fall after `duration` (0.1 s is stored as 0.1000000015),
        // and a back_ clip would then start before 0, which glTF forbids.
        let back_times: Vec<f64> = (0..n)
            .map(|k| f64::from(((1.0 - plan.keys[n - 1 - k]) * duration) as f32))
            .collect();
        let shape_of = |k: usize| (1..n - 1).contains(&k).then(|| k - 1);
        let turn_shapes: Vec<Option<usize>> = (0..n).map(shape_of).collect();
        let back_shapes: Vec<Option<usize>> = (0..n).map(|k| shape_of(n - 1 - k)).collect();
        let weights = if targets > 0 {
            [
                weights_output(&times, &turn_shapes, targets, blend),
                weights_output(&back_times, &back_shapes, targets, blend),
            ]
        } else {
            [Vec::new(), Vec::new()]
        };
        // Backwards, the rotation's keys fall at the mirror images of its times.
        let spin_keys: Vec<f64> = plan.spin_keys.times.iter().map(|t| t / duration).collect();
        let back_spin = SpinKeys::new(
            &plan.spin,
            &mirrored(&spin_keys, duration, blend),
            duration,
            |u| motion::rotation_at(turn, size, 1.0 - u),
            |u| -motion::rotation_rate(turn, size, 1.0 - u),
            plan.spin_keys.blend,
        );
        let spin = [plan.spin_keys.output(), back_spin.output()];
        // Closing: the board lifts, the spine follows; opening is closing backwards.
        let (mut cover_times, mut hinges) = (<[Vec<f32>; 2]>::default(), <[[Vec<f32>; 2]; 2]>::default());
        if let Some(board_close) = &plan.cover_keys {
            let closing_keys: Vec<f64> = board_close.times.iter().map(|t| t / duration).collect();
            let opening_keys = mirrored(&closing_keys, duration, blend);
            for (closing, out) in [false, true].into_iter().zip(&mut hinges) {
                let keys = if closing { &closing_keys } else { &opening_keys };
                cover_times[usize::from(closing)] = to_f32(keys.iter().map(|u| u * duration));
                let at = move |u: f64| if closing { u } else { 1.0 - u };
                let dir = if closing { 1.0 } else { -1.0 };
                // The spine's hinge (0 of the pair) or the board's (1).
                let pick = |pair: (f64, f64), board: bool| if board { pair.1 } else { pair.0 };
                *out = [false, true].map(|board| {
                    SpinKeys::new(
                        &plan.spin,
                        keys,
                        duration,
                        |u| pick(motion::hinges(at(u)), board),
                        |u| dir * pick(motion::hinge_rates(at(u)), board),
                        board_close.blend,
                    )
                    .output()
                });
            }
        }
        // The riffle: its leaves turn as their turn_ clips do, each a spacing later than the
        // one before, on the turn's own outputs with its times shifted.
        let spacing = book.riffle_spacing();
        let riffle = (0..book.riffle)
            .map(|j| {
                let shift = j as f64 * spacing;
                (
                    to_f32(plan.spin_keys.times.iter().map(|t| t + shift)),
                    to_f32(times.iter().map(|t| t + shift)),
                )
            })
            .collect();
        Keys {
            curl_times: [times, back_times],
            weights,
            spin_times: [
                to_f32(plan.spin_keys.times.iter().copied()),
                to_f32(back_spin.times.iter().copied()),
            ],
            spin,
            cover_times,
            hinges,
            riffle,
        }
    }

    /// The floats of the key view `view`.
    ///
    /// # Panics
    ///
    /// If `view` holds no keys.
    pub(crate) fn floats(&self, view: View) -> Vec<f32> {
        let way = |w: Way| w as usize;
        match view {
            View::CurlTimes(w) => to_f32(self.curl_times[way(w)].iter().copied()),
            View::CurlWeights(w) => self.weights[way(w)].clone(),
            View::SpinTimes(w) => self.spin_times[way(w)].clone(),
            View::Spin(w) => self.spin[way(w)].clone(),
            View::CoverTimes { closing } => self.cover_times[usize::from(closing)].clone(),
            View::Hinge { closing, board } => self.hinges[usize::from(closing)][usize::from(board)].clone(),
            View::RiffleSpin(j) => self.riffle[j].0.clone(),
            View::RiffleCurl(j) => self.riffle[j].1.clone(),
            _ => panic!("{view:?} holds no keys"),
        }
    }
}
