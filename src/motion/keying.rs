//! Keys where the turn needs them: few keyframes whose playback stays within a bound.
//!
//! [`place`] chooses key times along a turn so that what a sampler shows at every instant of
//! playback ([`crate::playback`]) stays within a [`Bound`] of the exact turn, in edge stretch
//! and in position. For `LINEAR`, whose blend between two keys depends on those two alone, it
//! puts each key as far from the one before as the bound allows. For `CUBICSPLINE`, whose
//! tangents reach two keys further, it starts from the two ends and, while some instant is out
//! of bounds, puts a key at the worst instant of the worst interval; then it takes keys out
//! again, one at a time, wherever the bound still holds without them. Instants are checked at least
//! [`RATE_HZ`] times a second of playback and at least [`SAMPLES`] times between any two keys,
//! against [`MARGIN`] of the bound. A change of key moves only the intervals its tangents
//! reach, so only those are measured again.
//!
//! The keyframes themselves have the chord error of flat triangles on a curved page, which no
//! choice of keys removes: a stretch bound at or below it is refused, naming it.

use crate::curl::CurlParams;
use crate::page::Page;
use crate::playback::{Blend, Keyed, PlaybackError, TANGENT_REACH};
use std::sync::atomic::{AtomicBool, Ordering};

/// Playback instants checked per second, at least: a fast display's rate.
pub use crate::playback::RATE_HZ;

/// Instants checked between any two neighbouring keys, at least.
pub const SAMPLES: usize = 12;

/// How far playback may stray from the exact turn.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Bound {
    /// The largest relative change of a paper edge's length. Default: 1e-3.
    pub stretch: f64,
    /// The largest distance of a vertex from the exact turn, in page heights. Default: 1e-3
    /// (0.18 mm on a paperback page; under a pixel of a page filling a 4K screen).
    pub position: f64,
}

impl Default for Bound {
    fn default() -> Self {
        Bound {
            stretch: 1e-3,
            position: 1e-3,
        }
    }
}

/// Why no keys meet a bound.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum KeyingError {
    /// The stretch bound is at or below the keyframes' own chord error.
    BelowFloor {
        /// The keyframe (chord) error of the page's grid over the turn.
        floor: f64,
    },
    /// Meeting the bound needs more keys than allowed.
    TooManyKeys {
        /// The most keys allowed.
        limit: usize,
        /// The playback error with that many keys, as placed.
        reached: PlaybackError,
    },
}

impl std::fmt::Display for KeyingError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            KeyingError::BelowFloor { floor } => write!(
                f,
                "the keyframes' own edge error (the chord error of the grid) is {floor:.2e}: a bound must be above it, or the grid finer"
            ),
            KeyingError::TooManyKeys { limit, reached } => write!(
                f,
                "{limit} keys reach a playback stretch of {:.2e} and a position error of {:.2e} page heights at best",
                reached.stretch, reached.position
            ),
        }
    }
}

impl std::error::Error for KeyingError {}

/// How far an interval's worst instant is over the bound: above 1 is out of bounds.
fn excess(e: &PlaybackError, bound: &Bound) -> f64 {
    (e.stretch / bound.stretch).max(e.position / bound.position)
}

/// The keyframe (chord) error of the page's grid over the turn `params`, the floor under any
/// stretch bound: its largest value over 1 + `RATE_HZ` × `duration` instants (at least 241,
/// at most 1 + [`crate::playback::MOST_INSTANTS`]).
#[must_use]
pub fn floor(page: &Page, params: impl Fn(f64) -> CurlParams, duration: f64) -> f64 {
    floor_stopping(page, params, duration, None)
}

/// [`floor`], stopping short once `stop` is raised.
fn floor_stopping(
    page: &Page,
    params: impl Fn(f64) -> CurlParams,
    duration: f64,
    stop: Option<&AtomicBool>,
) -> f64 {
    let n = crate::playback::spread(duration, duration, 1.0, 240);
    let keyed = Keyed::new(page, params, duration, &[0.0, 1.0]).stopping_on(stop);
    keyed
        .error_at(Blend::Step, (0..=n).map(|i| duration * i as f64 / n as f64))
        .keyframe
}

/// The share of the bound that keys are placed to meet at the instants checked, so that the
/// instants between them (a 2400 Hz check finds the same worst instants to within a few per
/// cent) stay within the whole bound.
pub const MARGIN: f64 = 0.9;

/// The smallest bound [`place`] takes above an error `e` (the floor, or what too few keys
/// reach), rounded up to two significant digits.
#[must_use]
pub fn least_bound(e: f64) -> f64 {
    let b = e / MARGIN;
    let scale = 10f64.powf(b.log10().floor() - 1.0);
    (b / scale).ceil() * scale
}

/// The bound keys are placed within for a requested `max_error` (stretch and position
/// alike): with none, [`Bound::default`], its stretch raised to 1.5 × [`least_bound`] of the
/// grid's [`floor`] on a grid too coarse for it.
#[must_use]
pub fn bound_for(
    page: &Page,
    params: impl Fn(f64) -> CurlParams,
    duration: f64,
    max_error: Option<f64>,
) -> Bound {
    bound_stopping(page, params, duration, max_error, None)
}

/// [`bound_for`], its floor stopping short once `stop` is raised.
fn bound_stopping(
    page: &Page,
    params: impl Fn(f64) -> CurlParams,
    duration: f64,
    max_error: Option<f64>,
    stop: Option<&AtomicBool>,
) -> Bound {
    match max_error {
        Some(e) => Bound {
            stretch: e,
            position: e,
        },
        None => {
            let default = Bound::default();
            Bound {
                stretch: default
                    .stretch
                    .max(1.5 * least_bound(floor_stopping(page, params, duration, stop))),
                ..default
            }
        }
    }
}

/// What keys are fitted for, which decides how many morph targets they take and how a
/// refusal reads.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Fitted {
    /// A page's export: its first key is the base shape, every other a morph target.
    Page,
    /// A book's leaf: its first and last keys are both the flat page, the base shape.
    Leaf,
}

/// [`place`] within the bound `max_error` asks for ([`bound_for`]), with at most
/// `max_targets` morph targets for `what`: the key times, and the bound they keep. Once
/// `stop` is raised, the placing ends within a few measures.
///
/// # Errors
/// [`crate::Error::InvalidOption`] naming what would be met, if no keys meet the bound;
/// [`crate::Error::Cancelled`] once `stop` is raised.
#[allow(clippy::too_many_arguments)]
pub(crate) fn fit(
    page: &Page,
    params: impl Fn(f64) -> CurlParams + Copy + Sync,
    duration: f64,
    blend: Blend,
    max_error: Option<f64>,
    max_targets: usize,
    what: Fitted,
    stop: Option<&AtomicBool>,
) -> crate::Result<(Vec<f64>, Bound)> {
    let bound = bound_stopping(page, params, duration, max_error, stop);
    let base_keys = match what {
        Fitted::Page => 1,
        Fitted::Leaf => 2,
    };
    let placed = place(
        page,
        params,
        duration,
        blend,
        bound,
        max_targets + base_keys,
        stop,
    );
    if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
        return Err(crate::Error::Cancelled);
    }
    match placed {
        Ok(keys) => Ok((keys, bound)),
        Err(e) => Err(fit_error(&e, bound.stretch, max_targets, what)),
    }
}

/// Keys within `share` of the bound `max_error` gives (see [`fit`]), at most `max_keys` of
/// them, and that bound; `None` where none are (the bound so cut is at or below the grid's
/// chord error, or needs more keys), or once `stop` is raised. For a file whose keys are
/// stored with an error of their own, which takes the rest of the bound.
#[allow(clippy::too_many_arguments)]
pub(crate) fn fit_within_share(
    page: &Page,
    params: impl Fn(f64) -> CurlParams + Copy + Sync,
    duration: f64,
    blend: Blend,
    max_error: Option<f64>,
    share: f64,
    max_keys: usize,
    stop: Option<&AtomicBool>,
) -> Option<(Vec<f64>, Bound)> {
    let bound = bound_stopping(page, params, duration, max_error, stop);
    let closer = Bound {
        stretch: share * bound.stretch,
        position: share * bound.position,
    };
    let keys = place(page, params, duration, blend, closer, max_keys, stop).ok()?;
    let stopped = stop.is_some_and(|s| s.load(Ordering::Relaxed));
    (!stopped).then_some((keys, bound))
}

/// The refusal of a bound that keys cannot meet, naming what would be met.
fn fit_error(e: &KeyingError, max_error: f64, max_targets: usize, what: Fitted) -> crate::Error {
    use crate::Opt;
    use crate::options::opt::message;
    match e {
        KeyingError::BelowFloor { floor } => {
            let least = least_bound(*floor);
            crate::Error::InvalidOption {
                option: Opt::MaxError,
                message: message![
                    "{max_error:e} is not above what the keyframes themselves have: flat triangles on the curled page change its edges by up to {floor:.2e} on this grid (their chord error), whatever the keys; give ",
                    MaxError,
                    " {least:.1e} or more, or a finer ",
                    Grid
                ],
            }
        }
        KeyingError::TooManyKeys { reached, .. } => {
            let (stretch, position) = (reached.stretch, reached.position);
            let least = least_bound(stretch.max(position));
            let message = match what {
                Fitted::Page => message![
                    "{max_targets} morph targets do not keep playback within {max_error:e}: the keys placed reach a stretch of {stretch:.2e} and a position error of {position:.2e} page heights; give ",
                    MaxError,
                    " {least:.1e} or more, more ",
                    MaxTargets,
                    ", or ",
                    Frames,
                    " N for evenly spaced keys"
                ],
                Fitted::Leaf => message![
                    "{max_targets} morph targets do not keep a leaf's playback within {max_error:e}: the keys placed reach a stretch of {stretch:.2e} and a position error of {position:.2e} page heights; give ",
                    MaxError,
                    " {least:.1e} or more, or more ",
                    MaxTargets
                ],
            };
            crate::Error::InvalidOption {
                option: Opt::MaxTargets,
                message,
            }
        }
    }
}

/// Key times (turn time, 0 to 1, both included) for the turn `params` on `page`, played over
/// `duration` seconds with `blend`, such that playback stays within `bound` at every instant
/// checked; at most `max_keys` (at least 2) of them. Once `stop` is raised (a cancellation),
/// its measures stop short and the keys it returns are of no use: the caller, seeing the
/// flag, throws them away.
///
/// # Errors
/// [`KeyingError::BelowFloor`] if the stretch bound is not above the grid's own chord error,
/// [`KeyingError::TooManyKeys`] if `max_keys` keys do not meet it.
#[allow(clippy::too_many_arguments)]
pub fn place(
    page: &Page,
    params: impl Fn(f64) -> CurlParams + Copy + Sync,
    duration: f64,
    blend: Blend,
    bound: Bound,
    max_keys: usize,
    stop: Option<&AtomicBool>,
) -> Result<Vec<f64>, KeyingError> {
    let floor = floor_stopping(page, params, duration, stop);
    if bound.stretch <= floor / MARGIN {
        return Err(KeyingError::BelowFloor { floor });
    }
    let aim = Bound {
        stretch: bound.stretch * MARGIN,
        position: bound.position * MARGIN,
    };
    // Keys are placed on a few probes first, then checked on all of them and added to where
    // that is needed (the errors are smooth over the page: the probes see nearly the same).
    let mut keyed = Keyed::probing(page, params, duration, &[0.0, 1.0], PLACING_PROBES).stopping_on(stop);
    if blend == Blend::Linear {
        reach(&mut keyed, aim, max_keys)?;
    } else {
        let mut errors = vec![interval(&keyed, blend, 0)];
        grow(&mut keyed, &mut errors, blend, aim, max_keys)?;
        prune(&mut keyed, &mut errors, blend, aim);
    }
    let mut full = Keyed::new(page, params, duration, keyed.keys()).stopping_on(stop);
    let mut errors = measure_all(&full, blend);
    grow(&mut full, &mut errors, blend, aim, max_keys)?;
    Ok(full.keys().to_vec())
}

/// About the most grid vertices keys are first placed on ([`place`]).
pub const PLACING_PROBES: usize = 400;

/// Every interval's error, measured in parallel.
fn measure_all<F: Fn(f64) -> CurlParams + Sync>(keyed: &Keyed<F>, blend: Blend) -> Vec<PlaybackError> {
    use rayon::prelude::*;
    (0..keyed.keys().len() - 1)
        .into_par_iter()
        .map(|k| interval(keyed, blend, k))
        .collect()
}

/// Puts keys at the worst instant of the worst interval until every interval is within `aim`.
fn grow<F: Fn(f64) -> CurlParams + Sync>(
    keyed: &mut Keyed<F>,
    errors: &mut Vec<PlaybackError>,
    blend: Blend,
    aim: Bound,
    max_keys: usize,
) -> Result<(), KeyingError> {
    let duration = keyed.times()[keyed.times().len() - 1];
    loop {
        let (worst, e) = errors
            .iter()
            .enumerate()
            .max_by(|a, b| excess(a.1, &aim).total_cmp(&excess(b.1, &aim)))
            .expect("one interval at least");
        if excess(e, &aim) <= 1.0 {
            break;
        }
        if keyed.keys().len() >= max_keys.max(2) {
            return Err(KeyingError::TooManyKeys {
                limit: max_keys,
                reached: errors
                    .iter()
                    .copied()
                    .fold(PlaybackError::default(), PlaybackError::worst),
            });
        }
        // A key at the worst instant of the worst interval (kept off the interval's ends).
        let at = if e.stretch / aim.stretch >= e.position / aim.position {
            e.stretch_at
        } else {
            e.position_at
        } / duration;
        let (a, b) = (keyed.keys()[worst], keyed.keys()[worst + 1]);
        keyed.insert(worst + 1, at.clamp(a + 0.1 * (b - a), b - 0.1 * (b - a)));
        errors.insert(worst + 1, PlaybackError::default());
        refresh(keyed, blend, errors, worst + 1);
    }
    Ok(())
}

/// Places `LINEAR` keys from the first on, each as far from the one before as `aim` allows:
/// what `LINEAR` shows between two keys depends on those two alone, so, as an interval's
/// error grows with its length, the farthest reach at every key gives the fewest keys. Each
/// reach is found by bisection, to [`REACH_STEPS`] halvings. `keyed` holds the keys 0 and 1.
fn reach<F: Fn(f64) -> CurlParams>(
    keyed: &mut Keyed<F>,
    aim: Bound,
    max_keys: usize,
) -> Result<(), KeyingError> {
    let fits = |keyed: &Keyed<F>, k: usize| excess(&interval(keyed, Blend::Linear, k), &aim) <= 1.0;
    let mut k = 0;
    while !fits(keyed, k) {
        if keyed.keys().len() >= max_keys.max(2) {
            let reached = (0..keyed.keys().len() - 1)
                .map(|i| interval(keyed, Blend::Linear, i))
                .fold(PlaybackError::default(), PlaybackError::worst);
            return Err(KeyingError::TooManyKeys {
                limit: max_keys,
                reached,
            });
        }
        // The next key lies in (from, to]: `lo` fits, `hi` does not.
        let from = keyed.keys()[k];
        let (mut lo, mut hi) = (from, keyed.keys()[k + 1]);
        for _ in 0..REACH_STEPS {
            let mid = 0.5 * (lo + hi);
            keyed.insert(k + 1, mid);
            if fits(keyed, k) {
                lo = mid;
            } else {
                hi = mid;
            }
            keyed.take(k + 1);
        }
        // However short, an interval keeps the keyframes' own error, which is below the aim.
        let at = if lo > from { lo } else { 0.5 * (from + hi) };
        keyed.insert(k + 1, at);
        k += 1;
    }
    // The last reach may fall just short of the end, leaving a sliver: a key a fraction of a
    // millisecond before the last, which some importers merge with it (Blender 5 took the
    // keyframed example turn's keys 0.32 ms apart as one). Then the last two intervals
    // share their span evenly, if both still fit.
    let n = keyed.keys().len();
    if n >= 3 {
        let (a, b, end) = (keyed.keys()[n - 3], keyed.keys()[n - 2], keyed.keys()[n - 1]);
        if end - b < SLIVER * (b - a) {
            let taken = keyed.take(n - 2);
            keyed.insert(n - 2, 0.5 * (a + end));
            if !(fits(keyed, n - 3) && fits(keyed, n - 2)) {
                keyed.take(n - 2);
                keyed.put(n - 2, taken);
            }
        }
    }
    Ok(())
}

/// A last interval shorter than this share of the one before is a sliver ([`reach`]).
const SLIVER: f64 = 0.25;

/// Halvings of the interval [`reach`] searches: the reach to within 2⁻²⁰ of the turn.
const REACH_STEPS: usize = 20;

/// Takes keys out where `aim` holds without them, the interior ones in turn.
fn prune<F: Fn(f64) -> CurlParams + Sync>(
    keyed: &mut Keyed<F>,
    errors: &mut Vec<PlaybackError>,
    blend: Blend,
    aim: Bound,
) {
    let mut k = 1;
    while k + 1 < keyed.keys().len() {
        let taken = keyed.take(k);
        let mut fewer = errors.clone();
        fewer.remove(k);
        refresh(keyed, blend, &mut fewer, k);
        if fewer.iter().all(|e| excess(e, &aim) <= 1.0) {
            *errors = fewer;
        } else {
            keyed.put(k, taken);
            k += 1;
        }
    }
}

/// The instants checked inside the key interval starting at key `k`: at least
/// [`crate::playback::rate_hz`] a second and [`SAMPLES`] in all.
fn interval<F: Fn(f64) -> CurlParams>(keyed: &Keyed<F>, blend: Blend, k: usize) -> PlaybackError {
    let times = keyed.times();
    let span = times[k + 1] - times[k];
    let duration = times[times.len() - 1];
    keyed.interval_error(blend, k, crate::playback::spread(span, duration, 1.0, SAMPLES))
}

/// Measures again, in parallel, the intervals whose playback a change of key `changed`
/// (inserted or taken out) can move: those whose ends' tangents reach that far.
fn refresh<F: Fn(f64) -> CurlParams + Sync>(
    keyed: &Keyed<F>,
    blend: Blend,
    errors: &mut [PlaybackError],
    changed: usize,
) {
    use rayon::prelude::*;
    let reach = TANGENT_REACH + 1;
    let from = changed.saturating_sub(reach);
    let to = (changed + reach).min(errors.len());
    errors[from..to]
        .par_iter_mut()
        .enumerate()
        .for_each(|(i, e)| *e = interval(keyed, blend, from + i));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::page::{Grid, PageSize};
    use crate::turn::Turn;

    fn page() -> Page {
        Page::new(PageSize::default(), Grid { cols: 12, rows: 18 }).unwrap()
    }

    /// Above the flick's chord error on this coarse grid (2.1e-3).
    const BOUND: Bound = Bound {
        stretch: 5e-3,
        position: 1e-3,
    };

    #[test]
    fn a_long_turn_is_checked_at_no_more_instants_than_a_ten_second_one() {
        use std::sync::atomic::{AtomicUsize, Ordering};
        let page = page();
        let turn = Turn::default();
        let size = page.size();
        let run = |duration: f64| {
            let calls = AtomicUsize::new(0);
            let (count, turn) = (&calls, &turn);
            let params = move |u: f64| {
                count.fetch_add(1, Ordering::Relaxed);
                turn.params(u, size)
            };
            let keys = place(&page, params, duration, Blend::Cubic, BOUND, 200, None).unwrap();
            (keys.len(), calls.into_inner())
        };
        let (keys_ten, calls_ten) = run(10.0);
        let (keys_long, calls_long) = run(1000.0);
        // The same motion slowed down: as many keys, and no more work.
        assert_eq!(keys_long, keys_ten);
        assert!(
            calls_long as f64 <= 1.05 * calls_ten as f64,
            "{calls_long} evaluations of the turn for 1000 s, {calls_ten} for 10 s"
        );
    }

    /// Figures for the notes: `cargo test --release --lib keying::tests::figures -- --ignored --nocapture`.
    #[test]
    #[ignore]
    fn figures() {
        let page = Page::new(PageSize::default(), Grid::default()).unwrap();
        let keys = |turn: &Turn| {
            let turn = turn.clone();
            let size = page.size();
            move |t| turn.params(t, size)
        };
        let uniform: Vec<f64> = (0..31).map(|k| k as f64 / 30.0).collect();
        let instants: Vec<f64> = (0..=240).map(|i| i as f64 / 240.0).collect();
        for turn in [Turn::Default, Turn::Flick, Turn::Lazy] {
            let params = keys(&turn);
            let keyed = Keyed::new(&page, &params, 1.0, &uniform);
            for blend in [Blend::Step, Blend::Linear, Blend::Cubic] {
                let e = keyed.error_at(blend, instants.iter().copied());
                eprintln!(
                    "{:?} 31 uniform keys {blend:?}: stretch {:.2e}, position {:.2e} H, keyframe {:.2e}",
                    turn.label(),
                    e.stretch,
                    e.position,
                    e.keyframe
                );
            }
            let placed = place(&page, &params, 1.0, Blend::Cubic, Bound::default(), 200, None).unwrap();
            let keyed = Keyed::new(&page, &params, 1.0, &placed);
            let e = keyed.error_at(Blend::Cubic, (0..=2400).map(|i| i as f64 / 2400.0));
            eprintln!(
                "{:?} placed cubic: {} keys, stretch {:.2e}, position {:.2e} H at 2400 Hz",
                turn.label(),
                placed.len(),
                e.stretch,
                e.position
            );
        }
    }

    #[test]
    fn placed_keys_keep_the_bound_at_every_instant_and_a_lazy_turn_needs_fewer() {
        let page = page();
        let mut counts = Vec::new();
        for turn in [Turn::Default, Turn::Flick, Turn::Lazy] {
            let size = page.size();
            let params = |t| turn.params(t, size);
            let keys = place(&page, params, 1.0, Blend::Cubic, BOUND, 100, None).unwrap();
            assert_eq!((keys[0], keys[keys.len() - 1]), (0.0, 1.0));
            assert!(keys.windows(2).all(|w| w[0] < w[1]), "{keys:?}");
            // Checked ten times more densely than the keys were placed.
            let keyed = Keyed::new(&page, params, 1.0, &keys);
            let e = keyed.error_at(Blend::Cubic, (0..=2400).map(|i| f64::from(i) / 2400.0));
            assert!(
                e.stretch <= BOUND.stretch && e.position <= BOUND.position,
                "{}: {e:?}",
                turn.label()
            );
            // Linear blending between the same keys is outside it.
            let linear = keyed.error_at(Blend::Linear, (0..=2400).map(|i| f64::from(i) / 2400.0));
            assert!(
                linear.stretch > BOUND.stretch || linear.position > BOUND.position,
                "{}: {linear:?}",
                turn.label()
            );
            counts.push(keys.len());
        }
        assert!(
            counts[2] < counts[1],
            "lazy {} keys, flick {}",
            counts[2],
            counts[1]
        );
    }

    #[test]
    fn too_few_keys_are_refused_with_what_they_reach() {
        let page = page();
        let params = |t| Turn::Flick.params(t, page.size());
        match place(&page, params, 1.0, Blend::Cubic, BOUND, 5, None) {
            Err(KeyingError::TooManyKeys { limit: 5, reached }) => {
                assert!(
                    reached.stretch > BOUND.stretch || reached.position > BOUND.position,
                    "{reached:?}"
                )
            }
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn a_bound_below_the_keyframe_error_is_refused_naming_it() {
        let page = page();
        let params = |t| Turn::Default.params(t, page.size());
        let floor = floor(&page, params, 1.0);
        assert!(floor > 1e-4, "{floor}");
        let bound = Bound {
            stretch: floor / 2.0,
            position: 1.0,
        };
        match place(&page, params, 1.0, Blend::Cubic, bound, 100, None) {
            Err(KeyingError::BelowFloor { floor: f }) => assert_eq!(f, floor),
            other => panic!("{other:?}"),
        }
    }
}
