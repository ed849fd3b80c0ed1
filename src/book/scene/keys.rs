//! The clips' keys as the file stores them (`f32`): the curl's times and `CUBICSPLINE`
//! weights, forwards and back; the rotation's times and quaternions, forwards and back; the
//! covers' hinges opening and closing; and the riffle's times, each leaf's the turn's
//! shifted. Every clip's samplers read these few outputs.

use super::super::motion::{self, SpinKeys};
use super::super::plan::Plan;
use super::views::{View, Way};

/// Every key output of the book.
pub(crate) struct Keys {
    /// The curl's key times, forwards and back, seconds (each an `f32`, held as `f64`).
    curl_times: [Vec<f64>; 2],
    /// Their weights outputs (none without targets).
    weights: [Vec<f32>; 2],
    /// The rotation's key times.
    spin_times: Vec<f32>,
    /// Its outputs, forwards and back.
    spin: [Vec<f32>; 2],
    /// The covers' key times, and the hinges' outputs (`[closing][board]`).
    cover_times: Vec<f32>,
    hinges: [[Vec<f32>; 2]; 2],
    /// Each riffle leaf's times: its rotation's, its curl's.
    riffle: Vec<(Vec<f32>, Vec<f32>)>,
}

/// The `CUBICSPLINE` output of one-hot weights for keys at `times` whose shapes are `shape[k]`
/// (`None`: the base shape, no weight), over `targets` targets.
fn weights_output(times: &[f64], shape: &[Option<usize>], targets: usize) -> Vec<f32> {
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

/// The `CUBICSPLINE` output of rotation keys: in-tangent, value, out-tangent for each.
fn rotation_output(keys: &SpinKeys) -> Vec<f32> {
    let mut out = Vec::with_capacity(12 * keys.times.len());
    for (v, r) in keys.values.iter().zip(&keys.rates) {
        for q in [r, v, r] {
            out.extend(q.to_array().map(|c| c as f32));
        }
    }
    out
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
                weights_output(&times, &turn_shapes, targets),
                weights_output(&back_times, &back_shapes, targets),
            ]
        } else {
            [Vec::new(), Vec::new()]
        };
        // The rotation's keys are evenly spaced: backwards they fall at the same times.
        let spin_keys: Vec<f64> = plan.spin_keys.times.iter().map(|t| t / duration).collect();
        let back_spin = SpinKeys::new(
            &plan.spin,
            &spin_keys,
            duration,
            |u| motion::rotation_at(turn, size, 1.0 - u),
            |u| -motion::rotation_rate(turn, size, 1.0 - u),
        );
        let spin = [rotation_output(&plan.spin_keys), rotation_output(&back_spin)];
        // Closing: the board lifts, the spine follows; opening is closing backwards.
        let (mut cover_times, mut hinges) = (Vec::new(), <[[Vec<f32>; 2]; 2]>::default());
        if let Some(board_close) = &plan.cover_keys {
            let keys: Vec<f64> = board_close.times.iter().map(|t| t / duration).collect();
            cover_times = to_f32(board_close.times.iter().copied());
            for (closing, out) in [false, true].into_iter().zip(&mut hinges) {
                let at = move |u: f64| if closing { u } else { 1.0 - u };
                let dir = if closing { 1.0 } else { -1.0 };
                // The spine's hinge (0 of the pair) or the board's (1).
                let pick = |pair: (f64, f64), board: bool| if board { pair.1 } else { pair.0 };
                *out = [false, true].map(|board| {
                    rotation_output(&SpinKeys::new(
                        &plan.spin,
                        &keys,
                        duration,
                        |u| pick(motion::hinges(at(u)), board),
                        |u| dir * pick(motion::hinge_rates(at(u)), board),
                    ))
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
            spin_times: to_f32(plan.spin_keys.times.iter().copied()),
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
            View::SpinTimes => self.spin_times.clone(),
            View::Spin(w) => self.spin[way(w)].clone(),
            View::CoverTimes => self.cover_times.clone(),
            View::Hinge { closing, board } => self.hinges[usize::from(closing)][usize::from(board)].clone(),
            View::RiffleSpin(j) => self.riffle[j].0.clone(),
            View::RiffleCurl(j) => self.riffle[j].1.clone(),
            _ => panic!("{view:?} holds no keys"),
        }
    }
}
