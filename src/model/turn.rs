//! Turns: the three curves θ(t), Ay(t), ρ(t) over t ∈ [0, 1], and the rules every turn keeps.
//!
//! # The turns
//!
//! - Built in ([`Turn::BUILT_IN`], `--turn NAME`): `default` ([`Turn::Default`]), `flick`
//!   ([`Turn::Flick`]) and `lazy` ([`Turn::Lazy`]), all one construction, [`DefaultTurn`],
//!   with different knobs ([`DefaultTurn::FLICK`], [`DefaultTurn::LAZY`]); any knobs within
//!   its documented ranges keep every rule by construction ([`Turn::Custom`]).
//! - Keyframed ([`Turn::Keyframed`], `--turn FILE`): keys in a TOML or JSON file joined by a
//!   monotone cubic; see [`keys`] for the format. The curves are C¹ by construction; rules
//!   1–4 are checked when the file is read (what does not depend on the page) and by
//!   [`check`] when it is sampled for a page.
//!
//! # The rules
//!
//! A turn is valid when, at every instant t ∈ [0, 1] (not only at the instants it is sampled):
//!
//! 1. it starts and ends flat: θ(0) = θ(1) = π/2, ρ(0) = 0, ρ(1) = π;
//! 2. the apex lies below the page's bottom edge: Ay(t) < 0;
//! 3. no point is wrapped more than half way round the cone (β ≤ π), so the page never
//!    winds into a scroll;
//! 4. no point passes below the book: z' ≥ 0 everywhere (the other pages lie in z = 0);
//!
//! and its curves are C¹ (no jumps in value or rate, so vertices never teleport between
//! frames), with the lower outer corner lifting first. [`check`] decides rules 1–4 on the
//! curves themselves (exactly between the keys of a keyframed turn) and says which rule broke,
//! when, and at which vertex; C¹ and the corner are properties of how a
//! turn is built, and the test suite checks them for every built-in turn and the example
//! keyframe files (a keyframe file decides for itself whether its corner lifts first).
//!
//! Rules 3 and 4 have closed forms. β is largest at the lower outer corner (W, 0), where the
//! angle about the apex is largest. A curled point at elevation φ above the page's own plane
//! (seen from the binding) ends up at angle ρ + φ from the right-hand stack, and φ is largest
//! at that same corner ([`curl::corner_elevation`]); so the whole page is above the book
//! exactly when 0 ≤ ρ and ρ + φ_corner ≤ π.

use crate::curl::{self, CurlParams, FLAT_THETA};
use crate::page::{Page, PageSize};
use glam::DVec2;
use std::f64::consts::PI;
use std::fmt;
use std::path::Path;

pub mod curves;
pub mod keys;

pub use curves::{Curves, CurvesKind};
pub use keys::{Key, KeyFormat, KeyframeError, Keyframes, MonotoneCubic};

/// A page turn.
#[derive(Clone, Debug, PartialEq, Default)]
#[non_exhaustive]
pub enum Turn {
    /// The built-in turn; see [`DefaultTurn`].
    #[default]
    Default,
    /// The built-in turn with its knobs changed.
    Custom(DefaultTurn),
    /// A quick flick, the built-in turn with [`DefaultTurn::FLICK`]'s knobs.
    Flick,
    /// A slow, lazy turn, the built-in turn with [`DefaultTurn::LAZY`]'s knobs.
    Lazy,
    /// Curves given by keys, usually from a file; see [`keys`].
    Keyframed(Keyframes),
}

impl Turn {
    /// The names of the built-in turns, as [`Turn::from_arg`] takes them.
    pub const BUILT_IN: [&'static str; 3] = ["default", "flick", "lazy"];

    /// The built-in turn called `name` (one of [`Turn::BUILT_IN`]), if there is one.
    #[must_use]
    pub fn built_in(name: &str) -> Option<Turn> {
        match name {
            "default" => Some(Turn::Default),
            "flick" => Some(Turn::Flick),
            "lazy" => Some(Turn::Lazy),
            _ => None,
        }
    }

    /// The turn a command line names: a built-in turn's name ([`Turn::BUILT_IN`]), or the
    /// path of a keyframe file, TOML or JSON by its extension (see [`keys`]).
    ///
    /// Errors: [`crate::Error::InvalidInput`] for a name that is neither a built-in turn nor
    /// an existing file (listing the built-in turns), for a file whose extension is not
    /// `.toml` or `.json`, and for a keyframe file that is not valid (naming the key and the
    /// field, or the line and column); [`crate::Error::Io`] when the file cannot be read.
    /// Rules that depend on the page's size are checked later, when the turn is sampled
    /// ([`check`]).
    pub fn from_arg(arg: &str) -> crate::Result<Turn> {
        if let Some(turn) = Turn::built_in(arg) {
            return Ok(turn);
        }
        let path = Path::new(arg);
        let built_in = Turn::BUILT_IN.join(", ");
        // `metadata` does not open the file, so it cannot block on a FIFO.
        let message = match std::fs::metadata(path) {
            Ok(meta) if meta.is_file() => return Keyframes::load(path).map(Turn::Keyframed),
            Ok(meta) => format!(
                "is {}, not a keyframe file (.toml or .json); the built-in turns are {built_in}",
                crate::input::describe(&meta)
            ),
            Err(e) if !crate::input::is_missing(&e) => return Err(crate::Error::io(path, e)),
            Err(_) => Turn::missing_message(arg, path, &built_in),
        };
        Err(crate::Error::InvalidInput {
            path: arg.into(),
            message,
        })
    }

    /// Why `arg`, naming no file, is not a turn.
    fn missing_message(arg: &str, path: &Path, built_in: &str) -> String {
        if KeyFormat::from_path(path).is_some() || arg.contains(std::path::is_separator) {
            format!("no such keyframe file; the built-in turns are {built_in}")
        } else {
            format!(
                "no such turn: use a built-in turn ({built_in}) or the path of a keyframe file (.toml or .json)"
            )
        }
    }

    /// The keyframe file the turn was read from, if it was.
    pub(crate) fn file(&self) -> Option<&Path> {
        match self {
            Turn::Keyframed(keys) => keys.file(),
            _ => None,
        }
    }

    /// A short name for the turn, as stored in the exports' curl parameters: a built-in
    /// turn's name, `custom` for changed knobs, a keyframe file's `name` (or `keyframes`).
    #[must_use]
    pub fn label(&self) -> String {
        match self {
            Turn::Default => "default".into(),
            Turn::Custom(_) => "custom".into(),
            Turn::Flick => "flick".into(),
            Turn::Lazy => "lazy".into(),
            Turn::Keyframed(keys) => keys.name().unwrap_or("keyframes").into(),
        }
    }

    /// The curl parameters at `t` (clamped to [0, 1]) for a page of the given size.
    #[must_use]
    pub fn params(&self, t: f64, size: PageSize) -> CurlParams {
        match self {
            Turn::Default => DefaultTurn::default().params(t, size),
            Turn::Custom(turn) => turn.params(t, size),
            Turn::Flick => DefaultTurn::FLICK.params(t, size),
            Turn::Lazy => DefaultTurn::LAZY.params(t, size),
            Turn::Keyframed(keys) => keys.params(t, size),
        }
    }
}

/// The built-in turn, designed from what a reader sees rather than tuned by hand.
///
/// A reader lifts the page by its lower outer corner, carries the corner over the binding and
/// lets the page fall flat on the other side. So the turn is built from two motions: the page
/// as a whole rotates by ρ(t), and the corner, which leads, sits at angle ψ(t) ≥ ρ(t) from the
/// right-hand stack. Both follow the smootherstep `S(u) = 6u⁵ − 15u⁴ + 10u³` (zero rate and
/// acceleration at both ends: the page starts at rest and lands at rest):
///
/// ```text
/// ρ(t)  = π S(t)
/// ψ(t)  = π S(t + λ t (1 − t))                        the corner runs ahead (λ = lead)
/// φ(t)  = μ (ψ(t) − ρ(t))                             corner's elevation above the page plane
/// Ay(t) = −H (a_far − (a_far − a_near) · 16 t² (1 − t)²)
/// θ(t)  = the half-angle at which the corner's elevation is φ(t)
/// ```
///
/// The curl supplies the corner's lead: θ(t) solves `corner_elevation(W, θ, Ay) = φ` (the
/// elevation falls strictly as θ grows, so the root is unique; it is found by bisection to
/// full precision). What follows, by construction, for any knobs with 0 ≤ λ ≤ 1, 0 ≤ μ ≤ 1
/// and a_far, a_near > 0 (the built-in turns [`DefaultTurn::default`], [`DefaultTurn::FLICK`]
/// and [`DefaultTurn::LAZY`] all are):
///
/// - Flat ends: at t = 0 and 1, ψ = ρ, so φ = 0 and θ = π/2 exactly; ρ(0) = 0, ρ(1) = π.
/// - Apex below the page: the bump 16 t² (1 − t)² lies in [0, 1], so Ay lies between
///   −a_far · H and −a_near · H, both < 0; it scales with the page height, so a small and a
///   large page turn alike.
/// - No scroll: the time warp `t + λ t (1 − t)` is increasing (its rate 1 + λ (1 − 2t) ≥
///   1 − λ ≥ 0) and maps [0, 1] onto itself, so 0 ≤ ψ − ρ = π (S(warp) − S(t)); that gap
///   grows with λ and is largest at λ = 1, where it peaks at 0.4331 π near t = 0.42. So
///   φ ≤ 0.434 π μ < π/2 always, and β at the corner reaches π only as φ → π/2.
/// - Never below the book: ψ ≤ π and ρ + φ ≤ ψ because μ ≤ 1, so the leading corner at most
///   touches the left-hand page; φ shrinks like (1 − t)³ at the end, so the page lands flat.
/// - C¹ (indeed smooth): S, the time warp and the apex bump are polynomials, and θ(t) is a
///   smooth function of φ and Ay because the elevation's derivative in θ never vanishes.
/// - The corner lifts first: the corner leads the rotation, so early in the turn it is the
///   highest point of the page.
///
/// The apex is far at the ends of the turn (a gentle, nearly cylindrical bend) and nearest at
/// mid-turn, where the curl is most conical: the bottom curls more than the top, as a page
/// held by its corner does.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DefaultTurn {
    /// λ: how far ahead (in the time warp `t + λ t (1 − t)`) the corner runs; 0 to 1.
    /// Default: 0.6.
    pub lead: f64,
    /// μ: the share of the corner's lead taken up by curling the page (the rest is the page
    /// leaning less far); 0 to 1. Default: 0.8.
    pub curl: f64,
    /// a_far: the apex's distance below the page at the ends, in page heights. Default: 6.
    pub apex_far: f64,
    /// a_near: the apex's distance below the page at mid-turn, in page heights. Default: 1.2.
    pub apex_near: f64,
}

impl Default for DefaultTurn {
    fn default() -> Self {
        DefaultTurn {
            lead: 0.6,
            curl: 0.8,
            apex_far: 6.0,
            apex_near: 1.2,
        }
    }
}

impl DefaultTurn {
    /// A quick flick (`--turn flick`): the corner is whipped over fast and the page curls hard
    /// around a near apex, as when a reader flicks a page over with a thumb.
    ///
    /// - `lead` 1 (the largest that keeps the rules): the corner's time warp becomes
    ///   1 − (1 − t)², so ψ is half way over at t ≈ 0.29 instead of 0.5, and the corner
    ///   stands vertical at t ≈ 0.31 while the page body has rotated only 31° (in the
    ///   default turn: t ≈ 0.39, 53°). The corner races ahead and the page follows it,
    ///   which is what reads as a whip.
    /// - `curl` 0.9: most of that lead is taken up by curling, so the corner stands up to 70°
    ///   above the page's own plane (39° in the default turn) and the curl is strong. 0.9
    ///   rather than 1 leaves margins: the corner's wrap β stays at 141° at most on a
    ///   paperback, clear of a scroll (180°), and the corner keeps a gap of (1 − μ)(ψ − ρ)
    ///   above the left-hand pages instead of skimming them.
    /// - `apex_far` 4, `apex_near` 0.8: a nearer apex (0.8 page heights at mid-turn, against
    ///   1.2) makes the curl more conical: the bottom of the page, where the thumb is, curls
    ///   much more than the top.
    pub const FLICK: DefaultTurn = DefaultTurn {
        lead: 1.0,
        curl: 0.9,
        apex_far: 4.0,
        apex_near: 0.8,
    };

    /// A slow, lazy turn (`--turn lazy`): the page is lifted gently and rolls over with a soft,
    /// nearly cylindrical bend, as when a reader turns a page without hurry. Played over more
    /// frames or at a lower `--fps` it also lasts longer.
    ///
    /// - `lead` 0.4: the corner runs only a little ahead of the page, so the page body leans
    ///   back behind its corner less; the page moves more as one piece.
    /// - `curl` 0.7: a smaller share of that smaller lead is curl, so the curl is gentle: the
    ///   corner stands at most 23° above the page's own plane (39° in the default turn).
    /// - `apex_far` 9, `apex_near` 2: a far apex makes the bend nearly cylindrical, the top
    ///   of the page curling almost as much as the bottom, with no sharp, conical corner.
    pub const LAZY: DefaultTurn = DefaultTurn {
        lead: 0.4,
        curl: 0.7,
        apex_far: 9.0,
        apex_near: 2.0,
    };
}

/// The smootherstep 6u⁵ − 15u⁴ + 10u³: 0 → 1 with zero first and second derivatives at both
/// ends.
#[inline]
#[must_use]
pub fn smootherstep(u: f64) -> f64 {
    u * u * u * (u * (u * 6.0 - 15.0) + 10.0)
}

impl DefaultTurn {
    /// The curl parameters at `t` (clamped to [0, 1]).
    #[must_use]
    pub fn params(&self, t: f64, size: PageSize) -> CurlParams {
        let t = t.clamp(0.0, 1.0);
        let rotation = PI * smootherstep(t);
        let corner_angle = PI * smootherstep(t + self.lead * t * (1.0 - t));
        let elevation = self.curl * (corner_angle - rotation);
        let bump = 16.0 * t * t * (1.0 - t) * (1.0 - t);
        let apex_y = -size.height * (self.apex_far - (self.apex_far - self.apex_near) * bump);
        CurlParams {
            theta: theta_for_elevation(elevation, size.width, apex_y),
            apex_y,
            rotation,
        }
    }
}

/// The cone half-angle θ at which the lower outer corner of a page of width `width` stands
/// at `elevation` radians above the page plane, with the apex at `apex_y`.
///
/// `elevation` ≤ 0 gives the flat θ = π/2 exactly. The answer lies between the half-angle at
/// which the corner would wrap half way round the cone (β = π) and π/2; it is found by
/// bisection, which is deterministic and exact to the last bit of the bracket.
#[must_use]
pub fn theta_for_elevation(elevation: f64, width: f64, apex_y: f64) -> f64 {
    if elevation <= 0.0 {
        return FLAT_THETA;
    }
    let (mut lo, mut hi) = (curl::half_turn_theta(width, apex_y), FLAT_THETA);
    loop {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            return hi;
        }
        if curl::corner_elevation(width, mid, apex_y) > elevation {
            lo = mid;
        } else {
            hi = mid;
        }
    }
}

/// Which rule of a turn broke.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum Rule {
    /// A curve gave NaN or an infinite value.
    NotFinite,
    /// θ outside (0, π/2].
    ThetaRange,
    /// The turn does not start flat on the right (θ(0) = π/2, ρ(0) = 0).
    FlatStart,
    /// The turn does not end flat on the left (θ(1) = π/2, ρ(1) = π).
    FlatEnd,
    /// The apex is not below the page (Ay ≥ 0).
    ApexInPage,
    /// Some point is wrapped more than half way round the cone (β > π).
    Scroll,
    /// Some point passes below the book (z' < 0).
    BelowBook,
}

/// A broken rule: which one, when, and where.
#[derive(Clone, Debug, PartialEq)]
pub struct TurnViolation {
    /// The rule.
    pub rule: Rule,
    /// The turn time t ∈ [0, 1] at which it broke.
    pub t: f64,
    /// The curl parameters at that time.
    pub params: CurlParams,
    /// The grid vertex (front-side index, see [`crate::page`]) where it is worst, if the rule
    /// is about points.
    pub vertex: Option<usize>,
    /// The offending value, as the rule says: θ in radians, Ay in metres, β in radians; for
    /// [`Rule::BelowBook`], the lowest vertex's height z in metres (negative), or, for a page
    /// turned so far past the left-hand pages that it comes up above them again, the lower
    /// outer corner's angle from the right-hand pages in radians (more than π).
    pub value: f64,
}

impl fmt::Display for TurnViolation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let t = self.t;
        let p = self.params;
        let at_vertex = |f: &mut fmt::Formatter<'_>| match self.vertex {
            Some(v) => write!(f, "vertex {v}, "),
            None => Ok(()),
        };
        match self.rule {
            Rule::NotFinite => write!(
                f,
                "curves are not finite at t = {t:.3} (θ = {}, Ay = {}, ρ = {})",
                p.theta, p.apex_y, p.rotation
            ),
            Rule::ThetaRange => write!(
                f,
                "cone angle θ = {:.4} rad at t = {t:.3} is outside (0, π/2]",
                p.theta
            ),
            Rule::FlatStart => write!(
                f,
                "turn must start flat on the right (θ = π/2, ρ = 0), got θ = {:.6}, ρ = {:.6} at t = 0",
                p.theta, p.rotation
            ),
            Rule::FlatEnd => write!(
                f,
                "turn must end flat on the left (θ = π/2, ρ = π), got θ = {:.6}, ρ = {:.6} at t = 1",
                p.theta, p.rotation
            ),
            Rule::ApexInPage => write!(
                f,
                "cone apex must lie below the page (Ay < 0), got Ay = {} m at t = {t:.3}",
                p.apex_y
            ),
            Rule::Scroll => {
                write!(f, "page winds into a scroll at t = {t:.3} (")?;
                at_vertex(f)?;
                write!(f, "β = {:.1}° > 180°)", self.value.to_degrees())
            }
            Rule::BelowBook if self.value < 0.0 => {
                write!(f, "page passes below the book at t = {t:.3} (")?;
                at_vertex(f)?;
                write!(f, "z = {:.3e} m)", self.value)
            }
            Rule::BelowBook => {
                write!(f, "page passes below the book at t = {t:.3} (")?;
                at_vertex(f)?;
                write!(
                    f,
                    "turned {:.1}° from the right-hand pages, through the left-hand ones at 180°)",
                    self.value.to_degrees()
                )
            }
        }
    }
}

impl std::error::Error for TurnViolation {}

/// Largest allowed β beyond π and largest allowed angle past the left-hand page, in radians:
/// room for floating-point rounding, nothing more.
const ANGLE_TOLERANCE: f64 = 1e-12;

/// Instants at which a built-in turn is sampled by [`check`], beyond its frames: a safety net
/// under the proof that its construction keeps every rule (see [`DefaultTurn`]).
const BUILT_IN_SAMPLES: usize = 4096;

/// The narrowest stretch of turn time that [`check`] splits a keyframed turn into while it
/// looks for a violation. A stretch this narrow whose ends keep every rule is accepted: within
/// it the curves move by their rate times 2⁻²⁴ of the turn at most, about 2e-7 rad for a
/// quick turn.
const NARROWEST: f64 = 1.0 / (1u64 << 24) as f64;

/// Checks rules 1–4 (see the module docs) on `turn`'s curves themselves, for `page`: whether
/// a turn is valid does not depend on where it is sampled.
///
/// - A keyframed turn is decided exactly between its keys. Each of its curves is monotone
///   from key to key ([`MonotoneCubic`]), so on any stretch of time inside one piece the
///   curves lie between their values at the stretch's ends; and the wrap β and the corner's
///   elevation φ both grow as θ falls and as the apex nears the page. That bounds β and
///   ρ + φ over a whole stretch from its two ends; a stretch whose bounds keep the rules is
///   valid throughout, any other is halved until a violation is found at an instant or the
///   stretch is narrower than 2⁻²⁴ of the turn. θ's range, the apex and ρ ≥ 0 need only the
///   keys (the pieces never overshoot them).
/// - A built-in turn ([`Turn::Default`], [`Turn::Flick`], [`Turn::Lazy`], [`Turn::Custom`])
///   keeps the rules by construction when its knobs are in their documented ranges (see
///   [`DefaultTurn`]); it is sampled at 4096 instants as a safety net, which is also all that
///   stands between [`Turn::Custom`] knobs outside those ranges and a broken turn.
///
/// Returns the earliest violation found.
pub fn check(turn: &Turn, page: &Page) -> Result<(), TurnViolation> {
    match turn {
        Turn::Keyframed(keys) => check_keyframed(keys, page),
        _ => check_at(turn, page, uniform(BUILT_IN_SAMPLES)),
    }
}

/// `n` instants evenly spread over [0, 1], both ends included.
fn uniform(n: usize) -> impl Iterator<Item = f64> {
    (0..n).map(move |k| k as f64 / (n - 1) as f64)
}

/// Checks rules 1–4 (see the module docs) at each time in `times` (each in [0, 1]), plus t = 0
/// and t = 1, on `page`: only at those instants. [`check`] decides on the whole curves.
///
/// Returns the earliest violation: `times` may come in any order (frames and the instants
/// between them, say); they are checked in increasing order.
pub fn check_at(turn: &Turn, page: &Page, times: impl IntoIterator<Item = f64>) -> Result<(), TurnViolation> {
    check_curves(page, |t| turn.params(t, page.size()), times)
}

/// [`check_at`] for curves given as a function from t to the curl parameters.
pub fn check_curves(
    page: &Page,
    curves: impl Fn(f64) -> CurlParams,
    times: impl IntoIterator<Item = f64>,
) -> Result<(), TurnViolation> {
    check_ends(&curves, 0.0)?;
    let mut times: Vec<f64> = times.into_iter().chain([1.0]).collect();
    times.sort_by(f64::total_cmp);
    times.dedup();
    for t in times {
        check_instant(page, t, curves(t))?;
    }
    check_ends(&curves, 1.0)
}

/// Rule 1 at `t` = 0 (a flat start on the right) or 1 (a flat end on the left).
fn check_ends(curves: impl Fn(f64) -> CurlParams, t: f64) -> Result<(), TurnViolation> {
    let p = curves(t);
    let violation = |rule| TurnViolation {
        rule,
        t,
        params: p,
        vertex: None,
        value: p.theta,
    };
    if t == 0.0 && (p.theta != FLAT_THETA || p.rotation != 0.0) {
        return Err(violation(Rule::FlatStart));
    }
    if t == 1.0 && (p.theta != FLAT_THETA || (p.rotation - PI).abs() > ANGLE_TOLERANCE) {
        return Err(violation(Rule::FlatEnd));
    }
    Ok(())
}

/// Checks rules 2–4 (see the module docs) for one pose of the page, such as a dragged one
/// ([`crate::drag`]): finite values, θ in (0, π/2], the apex below the page, no scroll and
/// nothing below the book. A violation's `t` is NaN: a pose has no turn time.
pub fn check_pose(page: &Page, params: CurlParams) -> Result<(), TurnViolation> {
    check_instant(page, f64::NAN, params)
}

/// Rules 2–4 (and finite, in-range values) at one instant.
fn check_instant(page: &Page, t: f64, p: CurlParams) -> Result<(), TurnViolation> {
    let size = page.size();
    let violation = |rule, vertex, value| TurnViolation {
        rule,
        t,
        params: p,
        vertex,
        value,
    };
    if !(p.theta.is_finite() && p.rotation.is_finite()) || p.apex_y.is_nan() || p.apex_y == f64::INFINITY {
        return Err(violation(Rule::NotFinite, None, f64::NAN));
    }
    if !(p.theta > 0.0 && p.theta <= FLAT_THETA) {
        return Err(violation(Rule::ThetaRange, None, p.theta));
    }
    if p.apex_y >= 0.0 {
        return Err(violation(Rule::ApexInPage, None, p.apex_y));
    }
    let corner = page.index(page.grid().cols, 0) as usize;
    let beta = curl::wrap_angle(DVec2::new(size.width, 0.0), p.theta, p.apex_y);
    if !p.is_flat() && beta > PI + ANGLE_TOLERANCE {
        return Err(violation(Rule::Scroll, Some(corner), beta));
    }
    let elevation = curl::corner_elevation(size.width, p.theta, p.apex_y);
    if p.rotation < -ANGLE_TOLERANCE || p.rotation + elevation > PI + ANGLE_TOLERANCE {
        // The lowest vertex when the page dips below z = 0; the corner when it is turned so
        // far past the left-hand pages that it comes up above them again (ρ = 400°, say).
        let (vertex, z) = lowest_vertex(page, p);
        return Err(if z < 0.0 {
            violation(Rule::BelowBook, Some(vertex), z)
        } else {
            violation(Rule::BelowBook, Some(corner), p.rotation + elevation)
        });
    }
    Ok(())
}

/// Whether the rules hold throughout a stretch of a turn on which every curve is monotone,
/// known only by its curl parameters `a` and `b` at its two ends (see [`check`]).
fn stretch_keeps_the_rules(width: f64, a: CurlParams, b: CurlParams) -> bool {
    let theta = a.theta.min(b.theta);
    let apex_y = a.apex_y.max(b.apex_y);
    let rotation = (a.rotation.min(b.rotation), a.rotation.max(b.rotation));
    if !(theta > 0.0 && a.theta.max(b.theta) <= FLAT_THETA && apex_y < 0.0) {
        return false;
    }
    let flat = theta == FLAT_THETA;
    let beta = curl::wrap_angle(DVec2::new(width, 0.0), theta, apex_y);
    let elevation = curl::corner_elevation(width, theta, apex_y);
    (flat || beta <= PI + ANGLE_TOLERANCE)
        && rotation.0 >= -ANGLE_TOLERANCE
        && rotation.1 + elevation <= PI + ANGLE_TOLERANCE
}

/// [`check`] for a keyframed turn: exact at the keys, certified between them.
fn check_keyframed(keys: &Keyframes, page: &Page) -> Result<(), TurnViolation> {
    let size = page.size();
    let curves = |t: f64| keys.params(t, size);
    check_ends(curves, 0.0)?;
    let times: Vec<f64> = keys.keys().iter().map(|k| k.t).collect();
    for piece in times.windows(2) {
        certify(
            piece[0],
            piece[1],
            curves,
            |a, b| stretch_keeps_the_rules(size.width, a, b),
            |t, p| check_instant(page, t, p),
        )?;
    }
    check_instant(page, 1.0, curves(1.0))?;
    check_ends(curves, 1.0)
}

/// Decides a rule over [t0, t1], a stretch on which every curve is monotone: `instant` checks
/// one instant, `stretch` says whether the rule holds throughout a stretch known by its ends'
/// parameters (a sufficient test). Stretches that `stretch` cannot clear are halved, earliest
/// first, down to [`NARROWEST`]; so the first error `instant` returns is the earliest
/// violation. t1 itself is left to the caller (it starts the next stretch).
fn certify<E>(
    t0: f64,
    t1: f64,
    curves: impl Fn(f64) -> CurlParams,
    stretch: impl Fn(CurlParams, CurlParams) -> bool,
    instant: impl Fn(f64, CurlParams) -> Result<(), E>,
) -> Result<(), E> {
    let mut todo = vec![(t0, curves(t0), t1, curves(t1))];
    while let Some((a, pa, b, pb)) = todo.pop() {
        // Everything before `a` is cleared, so a violation at `a` is the earliest one.
        instant(a, pa)?;
        if stretch(pa, pb) || b - a <= NARROWEST {
            continue;
        }
        let m = 0.5 * (a + b);
        let pm = curves(m);
        todo.push((m, pm, b, pb));
        todo.push((a, pa, m, pm));
    }
    Ok(())
}

/// The tightest radius of curvature of the curl, `|Ay| tan θ` (at the page point nearest the
/// apex), over the whole turn, with the time at which it is reached; `None` for a turn that
/// never curls. Exact between the keys of a keyframed turn, as [`check`] is; over 4096
/// instants and `times` for a built-in one.
#[must_use]
pub fn tightest_radius(
    turn: &Turn,
    size: PageSize,
    times: impl IntoIterator<Item = f64>,
) -> Option<(f64, f64)> {
    let curves = |t: f64| turn.params(t, size);
    let tightest = std::cell::Cell::new(None::<(f64, f64)>);
    let consider = |t: f64, p: CurlParams| {
        if let Some(r) = curl_radius(p)
            && tightest.get().is_none_or(|(best, _)| r < best)
        {
            tightest.set(Some((r, t)));
        }
        Ok::<(), std::convert::Infallible>(())
    };
    let Turn::Keyframed(keys) = turn else {
        for t in uniform(BUILT_IN_SAMPLES).chain(times) {
            let _ = consider(t, curves(t));
        }
        return tightest.get();
    };
    // A first guess from 64 instants per piece; then each piece is searched for anything
    // tighter: on a monotone stretch the radius is at least |max Ay| tan(min θ), and stretches
    // whose bound is below the tightest radius found so far are halved (see `certify`).
    let key_times: Vec<f64> = keys.keys().iter().map(|k| k.t).collect();
    for piece in key_times.windows(2) {
        for k in 0..=64 {
            let t = piece[0] + (piece[1] - piece[0]) * f64::from(k) / 64.0;
            let _ = consider(t, curves(t));
        }
    }
    let clear = |a: CurlParams, b: CurlParams| {
        let bound = CurlParams {
            theta: a.theta.min(b.theta),
            apex_y: a.apex_y.max(b.apex_y),
            rotation: 0.0,
        };
        curl_radius(bound).is_none_or(|r| tightest.get().is_some_and(|(best, _)| r >= best * (1.0 - 1e-9)))
    };
    for piece in key_times.windows(2) {
        let _ = certify(piece[0], piece[1], curves, clear, consider);
    }
    tightest.get()
}

/// The curl's tightest radius of curvature `|Ay| tan θ`, `None` for a flat page.
fn curl_radius(p: CurlParams) -> Option<f64> {
    (!p.is_flat()).then(|| -p.apex_y * p.theta.tan())
}

/// The grid vertex with the lowest z' and that height, for error messages.
fn lowest_vertex(page: &Page, params: CurlParams) -> (usize, f64) {
    page.rest_points()
        .into_iter()
        .map(|p| curl::deform(p, params).z)
        .enumerate()
        .fold(
            (0, f64::INFINITY),
            |best, (k, z)| if z < best.1 { (k, z) } else { best },
        )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::page::Grid;

    fn page() -> Page {
        Page::new(PageSize::default(), Grid { cols: 8, rows: 12 }).unwrap()
    }

    #[test]
    fn theta_for_elevation_inverts_corner_elevation() {
        let (w, ay) = (0.108, -0.2);
        for phi in [1e-6, 0.1, 0.5, 1.0, 1.4] {
            let theta = theta_for_elevation(phi, w, ay);
            let back = curl::corner_elevation(w, theta, ay);
            assert!((back - phi).abs() < 1e-12, "φ = {phi}: θ = {theta} gives {back}");
        }
        assert_eq!(theta_for_elevation(0.0, w, ay), FLAT_THETA);
    }

    #[test]
    fn every_built_in_turn_keeps_the_rules() {
        for name in Turn::BUILT_IN {
            let turn = Turn::built_in(name).unwrap();
            assert_eq!(Turn::from_arg(name).unwrap(), turn);
            check(&turn, &page()).unwrap();
        }
    }

    #[test]
    fn the_corner_leads_the_page_by_less_than_a_right_angle_whatever_the_lead() {
        // The bound the no-scroll argument of `DefaultTurn` rests on: S(warp) − S(t) < 0.434
        // for every lead up to 1, largest at lead 1.
        let gap = |lead: f64| {
            (0..=100_000)
                .map(|k| {
                    let t = k as f64 / 100_000.0;
                    smootherstep(t + lead * t * (1.0 - t)) - smootherstep(t)
                })
                .fold(0.0, f64::max)
        };
        let gaps: Vec<f64> = (0..=10).map(|k| gap(k as f64 / 10.0)).collect();
        assert!(gaps.windows(2).all(|w| w[0] < w[1]), "{gaps:?}");
        assert!(gaps[10] > 0.433 && gaps[10] < 0.434, "{}", gaps[10]);
    }

    fn dense() -> impl Iterator<Item = f64> {
        (0..=200).map(|k| k as f64 / 200.0)
    }

    /// The default turn with one curve changed, for the negative tests.
    fn altered(change: impl Fn(f64, &mut CurlParams)) -> impl Fn(f64) -> CurlParams {
        move |t| {
            let mut p = Turn::Default.params(t, PageSize::default());
            change(t, &mut p);
            p
        }
    }

    #[test]
    fn leaning_past_the_left_page_is_refused_with_time_and_vertex() {
        // Rotate 10% further mid-turn while keeping the curl: the leading corner goes under.
        let curves = altered(|t, p| p.rotation *= 1.0 + 0.4 * (PI * t).sin().powi(2));
        let e = check_curves(&page(), curves, dense()).unwrap_err();
        assert_eq!(e.rule, Rule::BelowBook);
        assert!(e.value < 0.0 && e.vertex.is_some(), "{e:?}");
        assert!(
            e.to_string().starts_with("page passes below the book at t = 0."),
            "{e}"
        );
    }

    #[test]
    fn the_earliest_violation_is_reported_whatever_the_order_of_the_times() {
        let curves = || altered(|t, p| p.rotation *= 1.0 + 0.4 * (PI * t).sin().powi(2));
        let sorted = check_curves(&page(), curves(), dense()).unwrap_err();
        let frames_first = [0.75, 0.6].into_iter().chain(dense());
        let shuffled = check_curves(&page(), curves(), frames_first).unwrap_err();
        assert_eq!(shuffled, sorted);
        assert!(sorted.t < 0.6, "{sorted}");
    }

    #[test]
    fn apex_in_the_page_is_refused() {
        let curves = altered(|t, p| {
            if t > 0.4 && t < 0.6 {
                p.apex_y = 0.05;
            }
        });
        let e = check_curves(&page(), curves, dense()).unwrap_err();
        assert_eq!(e.rule, Rule::ApexInPage);
        assert!(e.t > 0.4 && e.t < 0.6);
    }

    #[test]
    fn a_tight_curl_near_the_apex_is_refused_as_a_scroll() {
        let curves = altered(|t, p| {
            if t > 0.2 && t < 0.3 {
                p.theta = 0.05;
                p.apex_y = -0.05;
            }
        });
        let e = check_curves(&page(), curves, dense()).unwrap_err();
        assert_eq!(e.rule, Rule::Scroll, "{e}");
        assert!(e.value > PI);
    }

    #[test]
    fn turns_that_do_not_start_or_end_flat_are_refused() {
        let e = check_curves(&page(), altered(|_, p| p.theta = 1.5), dense()).unwrap_err();
        assert_eq!(e.rule, Rule::FlatStart);
        let e = check_curves(&page(), altered(|t, p| p.rotation = 0.9 * PI * t), dense()).unwrap_err();
        assert_eq!(e.rule, Rule::FlatEnd);
        let e = check_curves(&page(), altered(|_, p| p.theta = f64::NAN), [0.5]).unwrap_err();
        assert_eq!(e.rule, Rule::FlatStart);
        let nan_mid = altered(|t, p| {
            if t == 0.5 {
                p.rotation = f64::NAN
            }
        });
        assert_eq!(
            check_curves(&page(), nan_mid, [0.5]).unwrap_err().rule,
            Rule::NotFinite
        );
    }
}
