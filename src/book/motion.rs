//! How a book moves: the leaf's curl at its keys (one copy for every leaf), the rotation
//! about the axle, the covers' hinges, and how far playback strays from the exact motion.
//!
//! A leaf's motion is split in two, and each half is stored once for the whole book:
//!
//! - the *curl*, the page's cone bend with the rotation left out, as morph targets: keys
//!   placed where the curl needs them ([`crate::keying::place`] on the curl alone) for the
//!   book's sampler ([`super::Book::interpolation`]): `LINEAR` (dense one-hot weights,
//!   blended straight), or `CUBICSPLINE` with tangents from the neighbouring keys
//!   ([`crate::playback::tangent`]); the first and last keys are the flat page, the base
//!   shape, so only the keys between have targets;
//! - the *rotation* ρ(t) about the axle, as a quaternion on the leaf's pivot node, at keys
//!   of its own: `LINEAR`, a slerp between keys (the angle runs straight from key to key);
//!   `CUBICSPLINE`, with the exact rate as its tangents (glTF normalises the blended
//!   quaternion). Either way it stays a rotation: the paper is not stretched by it.

use super::layout::Layout;
use crate::curl::CurlParams;
use crate::model::mesh::Orientation;
use crate::page::{Page, PageSize};
use crate::playback::{self, Blend, Bracket, Keyed, PlaybackError};
use crate::turn::{Turn, smootherstep};
use glam::{DQuat, DVec3, DVec4};
use std::f64::consts::FRAC_PI_2;
use std::sync::atomic::AtomicBool;

/// The curl of `turn` at turn time `u` on a page of `size`, without its rotation.
pub(crate) fn curl_at(turn: &Turn, size: PageSize, u: f64) -> CurlParams {
    CurlParams {
        rotation: 0.0,
        ..turn.params(u, size)
    }
}

/// The turn's rotation ρ at turn time `u`.
pub(crate) fn rotation_at(turn: &Turn, size: PageSize, u: f64) -> f64 {
    turn.params(u, size).rotation
}

/// dρ/du at turn time `u` (central differences inside, one-sided at the ends).
pub(crate) fn rotation_rate(turn: &Turn, size: PageSize, u: f64) -> f64 {
    let d = 1e-6;
    let (a, b) = ((u - d).max(0.0), (u + d).min(1.0));
    (rotation_at(turn, size, b) - rotation_at(turn, size, a)) / (b - a)
}

/// A rotation about the book's axle (the page frame's y axis), in output coordinates.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Spin {
    /// The axis a positive page-frame angle turns about, in output coordinates: the page
    /// frame's −y (an angle takes +x towards +z), mapped.
    axis: DVec3,
    /// +1 for a left-to-right book, −1 for its mirror image.
    sign: f64,
}

impl Spin {
    pub(crate) fn new(orientation: Orientation, sign: f64) -> Spin {
        let axis = orientation.map(glam::Vec3::NEG_Y).as_dvec3();
        Spin { axis, sign }
    }

    /// The quaternion (x, y, z, w) of page-frame angle `angle` (mirrored for a
    /// right-to-left book).
    pub(crate) fn quaternion(&self, angle: f64) -> DVec4 {
        let (s, c) = (0.5 * self.sign * angle).sin_cos();
        (self.axis * s).extend(c)
    }

    /// d/dt of [`Spin::quaternion`] when the angle changes at `rate` a second.
    pub(crate) fn quaternion_rate(&self, angle: f64, rate: f64) -> DVec4 {
        let (s, c) = (0.5 * self.sign * angle).sin_cos();
        (0.5 * rate) * (self.axis * (self.sign * c)).extend(-self.sign * s)
    }

    /// The page-frame angle of a unit quaternion about this axis.
    pub(crate) fn angle(&self, q: DVec4) -> f64 {
        2.0 * (self.sign * q.truncate().dot(self.axis)).atan2(q.w)
    }
}

/// Rotation keys: a quaternion and its rate at every key time, both in seconds, and how the
/// sampler blends them.
pub(crate) struct SpinKeys {
    /// Key times, seconds.
    pub(crate) times: Vec<f64>,
    /// The quaternion at each key.
    pub(crate) values: Vec<DVec4>,
    /// Its rate at each key (the in- and out-tangent alike of a `CUBICSPLINE` sampler), per
    /// second.
    pub(crate) rates: Vec<DVec4>,
    /// The sampler's blend: [`Blend::Linear`] (glTF's `LINEAR` rotation, a slerp of
    /// neighbouring keys), [`Blend::Cubic`] (the Hermite curve through the keys with the
    /// rates as tangents, normalised) or [`Blend::Step`].
    pub(crate) blend: Blend,
}

impl SpinKeys {
    /// The keys of `angle(u)` (page frame, turn time u) at turn times `keys` over
    /// `duration` seconds, blended by `blend`; `rate(u)` is dangle/du.
    pub(crate) fn new(
        spin: &Spin,
        keys: &[f64],
        duration: f64,
        angle: impl Fn(f64) -> f64,
        rate: impl Fn(f64) -> f64,
        blend: Blend,
    ) -> SpinKeys {
        SpinKeys {
            blend,
            times: keys.iter().map(|u| u * duration).collect(),
            values: keys.iter().map(|&u| spin.quaternion(angle(u))).collect(),
            rates: keys
                .iter()
                .map(|&u| spin.quaternion_rate(angle(u), rate(u) / duration))
                .collect(),
        }
    }

    /// What glTF's sampler shows at `time` seconds, from the keys as stored (`f32`): for
    /// `LINEAR`, the slerp of the two keys either side (the specification's rule for
    /// rotations); for `CUBICSPLINE`, the Hermite blend of values and tangents, normalised.
    pub(crate) fn shown(&self, time: f64) -> DVec4 {
        let f = |v: DVec4| v.as_vec4().as_dvec4();
        let q = match playback::bracket(&self.times, time) {
            Bracket::Held(k) => f(self.values[k]),
            Bracket::Inside { key: k, dt, s } => match self.blend {
                Blend::Step => f(self.values[k]),
                Blend::Linear => {
                    let q = |v: DVec4| DQuat::from_vec4(f(v)).normalize();
                    DVec4::from(q(self.values[k]).slerp(q(self.values[k + 1]), s))
                }
                Blend::Cubic => {
                    let [h00, h10, h01, h11] = playback::hermite(s);
                    h00 * f(self.values[k])
                        + dt * h10 * f(self.rates[k])
                        + h01 * f(self.values[k + 1])
                        + dt * h11 * f(self.rates[k + 1])
                }
            },
        };
        q.normalize()
    }

    /// The keys as a sampler's output stores them (`f32` x, y, z, w): for `CUBICSPLINE`
    /// in-tangent, value and out-tangent of each key, else the values alone.
    pub(crate) fn output(&self) -> Vec<f32> {
        let f = |q: &DVec4| q.to_array().map(|c| c as f32);
        if self.blend == Blend::Cubic {
            let mut out = Vec::with_capacity(12 * self.times.len());
            for (v, r) in self.values.iter().zip(&self.rates) {
                for q in [r, v, r] {
                    out.extend(f(q));
                }
            }
            out
        } else {
            self.values.iter().flat_map(f).collect()
        }
    }

    /// The largest error of the angle shown against `angle(u)`, at the playback's
    /// [`playback::instants`].
    pub(crate) fn angle_error(&self, spin: &Spin, duration: f64, angle: impl Fn(f64) -> f64) -> f64 {
        playback::instants(&self.times, duration)
            .into_iter()
            .map(|time| (spin.angle(self.shown(time)) - angle(time / duration)).abs())
            .fold(0.0, f64::max)
    }
}

/// The share of the playback bound the rotation's keys may take, at the farthest point of a
/// leaf from the axle: the rest is the curl's.
pub(crate) const ROTATION_SHARE: f64 = 0.02;

/// [`ROTATION_SHARE`] for a `LINEAR` sampler, whose chords take more keys: the curl's keys
/// aim at [`crate::keying::MARGIN`] of the bound, which leaves the rotation this much.
pub(crate) const LINEAR_ROTATION_SHARE: f64 = 0.05;

/// Evenly spaced keys of `angle(u)` (page frame, turn time u; `rate` its derivative in u)
/// blended by `blend`, 9, 17, 33, … of them: the first whose angle error in playback `good`
/// takes (at most 1025).
pub(crate) fn even_keys(
    spin: &Spin,
    duration: f64,
    angle: impl Fn(f64) -> f64 + Copy,
    rate: impl Fn(f64) -> f64 + Copy,
    blend: Blend,
    good: impl Fn(f64) -> bool,
) -> SpinKeys {
    let mut count = 9;
    loop {
        // Key times as stored (`f32` seconds), so the angles are those of the stored times.
        let keys: Vec<f64> = (0..count)
            .map(|k| f64::from((duration * k as f64 / (count - 1) as f64) as f32) / duration)
            .collect();
        let keys = SpinKeys::new(spin, &keys, duration, angle, rate, blend);
        if count >= 1025 || good(keys.angle_error(spin, duration, angle)) {
            return keys;
        }
        count = 2 * count - 1;
    }
}

/// The largest distance of `angle` from its chord over turn times `a` to `b`: what a
/// `LINEAR` (slerp) sampler with keys at both ends shows against it, radians (at 64
/// instants inside, many more than a smooth angle's one bulge between keys needs).
pub(crate) fn chord_error(angle: impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let (ya, yb) = (angle(a), angle(b));
    (1..64)
        .map(|i| {
            let s = f64::from(i) / 64.0;
            (angle(a + (b - a) * s) - (ya + s * (yb - ya))).abs()
        })
        .fold(0.0, f64::max)
}

/// Key times (turn time, 0 to 1, each an `f32` second over `duration`) placed by a forward
/// reach: from each key, the next as far on as `fits(from, to)` allows (bisection; the
/// interval's error grows with its length), so that keys go where the motion bends.
pub(crate) fn reach_keys(duration: f64, fits: impl Fn(f64, f64) -> bool) -> Vec<f64> {
    let stored = |u: f64| f64::from((duration * u) as f32) / duration;
    let mut keys = vec![0.0];
    let mut a = 0.0;
    while a < 1.0 {
        if fits(a, 1.0) {
            keys.push(1.0);
            break;
        }
        let (mut lo, mut hi) = (a, 1.0);
        for _ in 0..30 {
            let mid = 0.5 * (lo + hi);
            if fits(a, mid) { lo = mid } else { hi = mid }
        }
        // The time as stored, and past the key before (a step of an `f32` at least).
        let next = [stored(lo), stored(hi)]
            .into_iter()
            .find(|&u| u > a)
            .unwrap_or(1.0);
        keys.push(next);
        a = next;
    }
    keys
}

/// The rotation's keys for `blend`: for `CUBICSPLINE`, [`even_keys`]; for `LINEAR`, placed
/// by [`reach_keys`] where the angle bends, on a chord error that `good` takes (tightened
/// until the error measured in playback is one `good` takes, too).
pub(crate) fn spin_keys(
    spin: &Spin,
    turn: &Turn,
    size: PageSize,
    duration: f64,
    blend: Blend,
    good: impl Fn(f64) -> bool,
) -> SpinKeys {
    let angle = |u: f64| rotation_at(turn, size, u);
    let rate = |u: f64| rotation_rate(turn, size, u);
    if blend == Blend::Cubic {
        return even_keys(spin, duration, angle, rate, blend, good);
    }
    // The angle at many even instants, for the chords' errors (the turn is costly to
    // evaluate, and the reach tries many chords).
    const TABLE: usize = 8192;
    let table: Vec<f64> = (0..=TABLE).map(|i| angle(i as f64 / TABLE as f64)).collect();
    let chord = |a: f64, b: f64| {
        let (ya, yb) = (angle(a), angle(b));
        let line = |u: f64| ya + (u - a) / (b - a) * (yb - ya);
        let (lo, hi) = (
            (a * TABLE as f64).floor() as usize + 1,
            (b * TABLE as f64).ceil() as usize,
        );
        let mid = 0.5 * (a + b);
        (lo..hi.min(TABLE + 1))
            .map(|i| (i as f64 / TABLE as f64, table[i]))
            .filter(|&(u, _)| u > a && u < b)
            .chain([(mid, angle(mid))])
            .map(|(u, y)| (y - line(u)).abs())
            .fold(0.0, f64::max)
    };
    let mut share = 1.0;
    loop {
        let keys = reach_keys(duration, |a, b| good(chord(a, b) / share));
        let keys = SpinKeys::new(spin, &keys, duration, angle, rate, blend);
        if good(keys.angle_error(spin, duration, angle)) || share < 0.1 {
            return keys;
        }
        share *= 0.8;
    }
}

/// Adds keys to the curl's `keys` (turn times) until the leaf shown in playback (the curl's
/// morph blend, `blend`, turned by the rotation's blend) never dips more than `tol` metres below the
/// plane through its binding edge (`shown_angle(time)` is the rotation's blend), as the exact
/// turn never does (rule 4 of [`crate::turn`]).
/// The exact turn's margin vanishes as it lands (the leaf settles onto the stack), and so
/// does the blend's error, but not as fast: keys go where the blend would cut into the
/// stack. At most `max_keys`; `Err` with the depth reached if they do not do.
#[allow(clippy::too_many_arguments)]
pub(crate) fn keep_above(
    page: &Page,
    turn: &Turn,
    duration: f64,
    keys: &[f64],
    blend: Blend,
    shown_angle: impl Fn(f64) -> f64 + Sync,
    tol: f64,
    max_keys: usize,
    stop: Option<&AtomicBool>,
) -> Result<Vec<f64>, f64> {
    use rayon::prelude::*;
    let size = page.size();
    let curl = |u: f64| curl_at(turn, size, u);
    let mut keyed = Keyed::new(page, curl, duration, keys).stopping_on(stop);
    loop {
        if keyed.stopped() {
            // The caller, seeing the flag, throws these away.
            return Ok(keyed.keys().to_vec());
        }
        let times = keyed.times().to_vec();
        let worst = (0..times.len() - 1)
            .into_par_iter()
            .map(|k| {
                let (a, b) = (times[k], times[k + 1]);
                let n = playback::spread(b - a, duration, 4.0, 24);
                (1..n)
                    .map(|i| {
                        let time = a + (b - a) * i as f64 / n as f64;
                        let angle = shown_angle(time);
                        let (s, c) = angle.sin_cos();
                        let depth = keyed
                            .shown(blend, time)
                            .iter()
                            .map(|p| -(p.x * s + p.z * c))
                            .fold(f64::NEG_INFINITY, f64::max);
                        (depth, k, time)
                    })
                    .fold((f64::NEG_INFINITY, 0, 0.0), |x, y| if y.0 > x.0 { y } else { x })
            })
            .reduce(
                || (f64::NEG_INFINITY, 0, 0.0),
                |x, y| if y.0 > x.0 { y } else { x },
            );
        let (depth, k, time) = worst;
        if depth <= tol {
            return Ok(keyed.keys().to_vec());
        }
        if keyed.keys().len() >= max_keys {
            return Err(depth);
        }
        let (a, b) = (keyed.keys()[k], keyed.keys()[k + 1]);
        keyed.insert(
            k + 1,
            (time / duration).clamp(a + 0.1 * (b - a), b - 0.1 * (b - a)),
        );
    }
}

/// What playback of the leaves shows against the exact motion: the curl's morph blend
/// `blend` (stretch, and position in page heights) and, on top of its position error, the rotation's
/// angle error times the farthest any point of a leaf is from the axle.
#[allow(clippy::too_many_arguments)]
pub(crate) fn leaf_playback(
    page: &Page,
    turn: &Turn,
    keys: &[f64],
    duration: f64,
    blend: Blend,
    spin: &Spin,
    spin_keys: &SpinKeys,
    reach: f64,
    stop: Option<&AtomicBool>,
) -> (PlaybackError, f64) {
    let size = page.size();
    let curl = |u: f64| curl_at(turn, size, u);
    let morph = Keyed::new(page, curl, duration, keys)
        .stopping_on(stop)
        .playback_error(blend);
    let angle = spin_keys.angle_error(spin, duration, |u| rotation_at(turn, size, u));
    let position = morph.position + angle * reach / size.height;
    (PlaybackError { position, ..morph }, angle)
}

/// The covers' hinge angles at closing time `u` (0: open, 1: closed), page frame, for a
/// left-to-right book: the spine's turn about the back board's binding edge and the front
/// board's turn about the spine's other edge, each a quarter turn (negative: from +z towards
/// +x). The board lifts first and the spine follows; both move one way only, which keeps
/// them clear of the text block (see [`super`]).
pub(crate) fn hinges(u: f64) -> (f64, f64) {
    let (spine, board) = hinge_phases(u);
    (-FRAC_PI_2 * smootherstep(spine), -FRAC_PI_2 * smootherstep(board))
}

/// The rates of [`hinges`], per unit of `u` (the smootherstep's rate vanishes where either
/// phase is clamped, so the chain rule needs no case for it).
pub(crate) fn hinge_rates(u: f64) -> (f64, f64) {
    let rate = |v: f64| 30.0 * v * v * (1.0 - v) * (1.0 - v);
    let (spine, board) = hinge_phases(u);
    (
        -FRAC_PI_2 * rate(spine) / (1.0 - SPINE_FROM),
        -FRAC_PI_2 * rate(board) / BOARD_UNTIL,
    )
}

/// When, in closing time, the spine starts to rise.
const SPINE_FROM: f64 = 0.3;
/// When, in closing time, the board has turned its quarter.
const BOARD_UNTIL: f64 = 0.6;

fn hinge_phases(u: f64) -> (f64, f64) {
    let u = u.clamp(0.0, 1.0);
    (
        ((u - SPINE_FROM) / (1.0 - SPINE_FROM)).clamp(0.0, 1.0),
        (u / BOARD_UNTIL).clamp(0.0, 1.0),
    )
}

/// The farthest a point of a leaf can be from the axle, in metres.
pub(crate) fn leaf_reach(layout: &Layout) -> f64 {
    let across = 0.5 * layout.gap + layout.page.width;
    let up = 0.5 * layout.leaves as f64 * layout.paper + layout.paper;
    across.hypot(up + layout.page.width)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_quaternion_turns_page_x_towards_page_z_in_every_orientation_and_direction() {
        for orientation in [Orientation::Flat, Orientation::Upright] {
            for sign in [1.0, -1.0] {
                let spin = Spin::new(orientation, sign);
                let q = spin.quaternion(0.3);
                let rot = glam::DQuat::from_xyzw(q.x, q.y, q.z, q.w);
                let x = orientation.map(glam::Vec3::X * sign as f32).as_dvec3();
                let z = orientation.map(glam::Vec3::Z).as_dvec3();
                let want = x * 0.3f64.cos() + z * 0.3f64.sin();
                assert!((rot * x - want).length() < 1e-12, "{orientation:?} {sign}");
                assert!((spin.angle(q) - 0.3).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn the_quaternion_rate_is_its_derivative() {
        let spin = Spin::new(Orientation::Flat, -1.0);
        let (a, rate, d) = (1.1, 2.5, 1e-6);
        let numeric = (spin.quaternion(a + rate * d) - spin.quaternion(a - rate * d)) / (2.0 * d);
        assert!((numeric - spin.quaternion_rate(a, rate)).length() < 1e-8);
    }

    #[test]
    fn hinges_run_one_way_from_open_to_closed_with_their_rates() {
        assert_eq!(hinges(0.0), (0.0, 0.0));
        let (s, b) = hinges(1.0);
        assert!((s + FRAC_PI_2).abs() < 1e-15 && (b + FRAC_PI_2).abs() < 1e-15);
        let mut last = (0.0, 0.0);
        for i in 1..=1000 {
            let u = f64::from(i) / 1000.0;
            let now = hinges(u);
            assert!(now.0 <= last.0 && now.1 <= last.1);
            let d = 1e-7;
            let (a, b) = (hinges(u - d), hinges((u + d).min(1.0)));
            let step = (u + d).min(1.0) - (u - d);
            let rates = hinge_rates(u);
            assert!(((b.0 - a.0) / step - rates.0).abs() < 1e-4, "{u}");
            assert!(((b.1 - a.1) / step - rates.1).abs() < 1e-4, "{u}");
            last = now;
        }
    }
}
