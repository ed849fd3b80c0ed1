//! Keyframed turns: the three curves given as keys in a TOML or JSON file and joined by a
//! monotone cubic.
//!
//! # The file
//!
//! A list of keys. Each key gives the turn's state at one turn time:
//!
//! | field | unit | allowed | meaning |
//! |---|---|---|---|
//! | `t` | turn time | 0 to 1, strictly increasing from key to key | when |
//! | `theta_deg` | degrees | more than 0, at most 90 | the cone's half-angle θ; 90 is flat, smaller curls more |
//! | `apex` | page heights | negative, down to −1000 | the cone's apex Ay on the binding: −1.5 is 1.5 page heights below the page's bottom edge |
//! | `rotation_deg` | degrees | 0 at the first key, 180 at the last | the rotation ρ about the binding: 0 lies on the right, 180 on the left |
//!
//! TOML: one `[[key]]` table per key, and an optional `name`:
//!
//! ```toml
//! name = "my turn"
//!
//! [[key]]
//! t = 0.0
//! theta_deg = 90.0
//! apex = -6.0
//! rotation_deg = 0.0
//!
//! [[key]]
//! t = 1.0
//! theta_deg = 90.0
//! apex = -6.0
//! rotation_deg = 180.0
//! ```
//!
//! JSON: an object with an optional `"name"` and a `"keys"` array of objects with the same
//! four fields:
//!
//! ```json
//! {"name": "my turn", "keys": [
//!   {"t": 0, "theta_deg": 90, "apex": -6, "rotation_deg": 0},
//!   {"t": 1, "theta_deg": 90, "apex": -6, "rotation_deg": 180}
//! ]}
//! ```
//!
//! The format comes from the file's extension (`.toml` or `.json`, in any case). Fields other
//! than these are refused, with the line and column where they stand.
//!
//! # What is checked when the file is read
//!
//! Each with the key's number (1-based) and the field: at least 2 keys; every value finite;
//! `t` in [0, 1] and strictly increasing; the first key at t = 0 and the last at t = 1; θ in
//! (0°, 90°]; the apex negative and at least −1000 page heights ([`APEX_FARTHEST`]); and the
//! turn starting and ending flat (rule 1): the first key has θ = 90° and ρ = 0°, the last
//! θ = 90° and ρ = 180°. What depends on the page's size and on the curves between the keys
//! (rules 3 and 4: no scroll, nothing below the book, which also refuses a ρ outside 0°–180°;
//! and rule 2 once more, after scaling) is decided on the whole curves, between the keys as
//! well as at them, by [`crate::turn::check`], which names the rule, the time and the vertex.
//!
//! # Between the keys
//!
//! Each of the three curves (θ in degrees, the apex in page heights, ρ in degrees) is
//! interpolated on its own by a [`MonotoneCubic`]: a piecewise cubic Hermite curve with
//! Fritsch–Carlson monotone slopes (the construction and the proof are in its docs). It is
//! C¹, passes through every key exactly, has zero rate at t = 0 and t = 1 (the page starts
//! and lands at rest), and is monotone between any two neighbouring keys, so it never
//! overshoots: every value between two keys lies between those keys' values (exactly, in
//! floating point too: values are clamped into that range against rounding). So θ never
//! exceeds 90° and the apex never reaches 0 between keys that keep those limits; nothing
//! needs clamping to the rules' limits. θ and ρ are then converted from degrees to
//! radians (90° → π/2 and 180° → π exactly), and the apex is multiplied by the page height
//! (so a turn's shape does not depend on the page's size, only on its proportions).

use crate::curl::{CurlParams, FLAT_THETA};
use crate::page::PageSize;
use crate::{Error, Result};
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI};
use std::fmt;
use std::path::Path;

/// One key of a keyframed turn, in the file's units.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Key {
    /// Turn time, in [0, 1].
    pub t: f64,
    /// Cone half-angle θ in degrees, in (0, 90]; 90 is a flat page.
    pub theta_deg: f64,
    /// The apex Ay on the binding in page heights; negative (below the page's bottom edge).
    pub apex: f64,
    /// Rotation ρ about the binding in degrees: 0 lies on the right, 180 on the left.
    pub rotation_deg: f64,
}

/// The farthest apex a key may give, in page heights. A page curled round so far an apex is
/// a cylinder of radius |Ay| tan θ; beyond this the apex's distance would swamp the page's own
/// coordinates in the `f32` kernel (and at 1e308 page heights it overflows to infinity).
pub const APEX_FARTHEST: f64 = -1000.0;

/// The field names of a [`Key`], as a file spells them.
const FIELDS: [&str; 4] = ["t", "theta_deg", "apex", "rotation_deg"];

/// The layout of a TOML keyframe file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct TomlFile {
    name: Option<String>,
    #[serde(default)]
    key: Vec<Key>,
}

/// The layout of a JSON keyframe file.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct JsonFile {
    name: Option<String>,
    #[serde(default)]
    keys: Vec<Key>,
}

/// The format of a keyframe file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum KeyFormat {
    /// TOML: `[[key]]` tables.
    Toml,
    /// JSON: `{"keys": [...]}`.
    Json,
}

impl KeyFormat {
    /// The format a path's extension names (`.toml` or `.json`, in any case), if any.
    #[must_use]
    pub fn from_path(path: &Path) -> Option<KeyFormat> {
        let ext = path.extension()?.to_str()?.to_ascii_lowercase();
        match ext.as_str() {
            "toml" => Some(KeyFormat::Toml),
            "json" => Some(KeyFormat::Json),
            _ => None,
        }
    }
}

/// What is wrong with a keyframe file.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum KeyframeError {
    /// The text is not valid TOML or JSON, or does not have the fields a keyframe file has.
    Syntax {
        /// 1-based line and column where the parser stopped, when it says.
        position: Option<(usize, usize)>,
        /// The parser's message.
        message: String,
    },
    /// Fewer than two keys.
    TooFewKeys {
        /// How many keys there are.
        found: usize,
    },
    /// One key is not valid.
    Key {
        /// The key's number, 1-based, in file order.
        key: usize,
        /// The offending field (`t`, `theta_deg`, `apex` or `rotation_deg`).
        field: &'static str,
        /// What is wrong and what is allowed.
        message: String,
    },
}

impl fmt::Display for KeyframeError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            KeyframeError::Syntax {
                position: Some((line, column)),
                message,
            } => write!(f, "line {line}, column {column}: {message}"),
            KeyframeError::Syntax {
                position: None,
                message,
            } => f.write_str(message),
            KeyframeError::TooFewKeys { found } => write!(
                f,
                "a turn needs at least 2 keys (one at t = 0 and one at t = 1), found {found}"
            ),
            KeyframeError::Key {
                key,
                field: _,
                message,
            } => write!(f, "key {key}: {message}"),
        }
    }
}

impl std::error::Error for KeyframeError {}

/// A turn given by keys: θ(t), Ay(t) and ρ(t) interpolated by monotone cubics.
///
/// Built by [`Keyframes::new`], [`Keyframes::from_toml`], [`Keyframes::from_json`] or
/// [`Keyframes::load`], all of which check the keys as the [module docs](self) say.
#[derive(Clone, Debug, PartialEq)]
pub struct Keyframes {
    name: Option<String>,
    keys: Vec<Key>,
    theta_deg: MonotoneCubic,
    apex: MonotoneCubic,
    rotation_deg: MonotoneCubic,
    /// The file the keys were read from, if any ([`Keyframes::load`]).
    file: FileOf,
}

/// The file keys were read from: not part of the curves, so two turns of the same keys are
/// equal wherever they were read from. An output is refused the name of this file.
#[derive(Clone, Debug, Default)]
struct FileOf(Option<std::path::PathBuf>);

impl PartialEq for FileOf {
    fn eq(&self, _: &FileOf) -> bool {
        true
    }
}

impl Keyframes {
    /// Checks `keys` (see the [module docs](self)) and builds the curves through them.
    pub fn new(name: Option<String>, keys: Vec<Key>) -> Result<Keyframes, KeyframeError> {
        validate(&keys)?;
        let times: Vec<f64> = keys.iter().map(|k| k.t).collect();
        let curve = |value: fn(&Key) -> f64| {
            MonotoneCubic::new(times.clone(), keys.iter().map(value).collect())
                .expect("validated keys: at least two, finite, strictly increasing t")
        };
        Ok(Keyframes {
            theta_deg: curve(|k| k.theta_deg),
            apex: curve(|k| k.apex),
            rotation_deg: curve(|k| k.rotation_deg),
            name,
            keys,
            file: FileOf::default(),
        })
    }

    /// The file the keys were read from, for keys [`Keyframes::load`] read.
    pub(crate) fn file(&self) -> Option<&Path> {
        self.file.0.as_deref()
    }

    /// Reads keys from TOML text (`[[key]]` tables and an optional `name`).
    pub fn from_toml(text: &str) -> Result<Keyframes, KeyframeError> {
        let file: TomlFile = toml::from_str(text).map_err(|e| KeyframeError::Syntax {
            position: e.span().map(|span| line_column(text, span.start)),
            message: e.message().to_owned(),
        })?;
        Keyframes::new(file.name, file.key)
    }

    /// Reads keys from JSON text (`{"name": ..., "keys": [...]}`, the name optional). A
    /// byte order mark before the text is skipped, as TOML's reader does.
    pub fn from_json(text: &str) -> Result<Keyframes, KeyframeError> {
        let text = text.strip_prefix('\u{feff}').unwrap_or(text);
        let file: JsonFile = serde_json::from_str(text).map_err(|e| {
            let (line, column) = (e.line(), e.column());
            let full = e.to_string();
            let suffix = format!(" at line {line} column {column}");
            let message = full.strip_suffix(&suffix).unwrap_or(&full).to_owned();
            KeyframeError::Syntax {
                position: (line > 0).then_some((line, column)),
                message,
            }
        })?;
        Keyframes::new(file.name, file.keys)
    }

    /// Reads a keyframe file, TOML or JSON by its extension.
    ///
    /// The file is opened as [`crate::input`] says: a regular file of at most
    /// [`crate::limits::KEYFRAMES_MAX_BYTES`].
    ///
    /// Errors: [`Error::InvalidInput`] naming the file for any other extension, a file that
    /// does not exist, is not a regular file or is too large, text that is not UTF-8, or a
    /// [`KeyframeError`]; [`Error::Io`] if the file exists but cannot be read.
    pub fn load(path: impl AsRef<Path>) -> Result<Keyframes> {
        let path = path.as_ref();
        let invalid = |message: String| Error::InvalidInput {
            path: path.to_owned(),
            message,
        };
        let Some(format) = KeyFormat::from_path(path) else {
            return Err(invalid(
                "cannot tell the format of a keyframe file: use a .toml or .json extension".into(),
            ));
        };
        let bytes = crate::input::read(path, "the keyframe file", crate::input::Kind::Keyframes)?;
        let text = String::from_utf8(bytes).map_err(|e| {
            invalid(format!(
                "not UTF-8 text (invalid byte at offset {})",
                e.utf8_error().valid_up_to()
            ))
        })?;
        let parsed = match format {
            KeyFormat::Toml => Keyframes::from_toml(&text),
            KeyFormat::Json => Keyframes::from_json(&text),
        };
        let mut keys = parsed.map_err(|source| Error::Keyframes {
            path: path.to_owned(),
            source,
        })?;
        keys.file = FileOf(Some(path.to_owned()));
        Ok(keys)
    }

    /// The turn's name, if the file gives one.
    #[must_use]
    pub fn name(&self) -> Option<&str> {
        self.name.as_deref()
    }

    /// The keys, as given.
    #[must_use]
    pub fn keys(&self) -> &[Key] {
        &self.keys
    }

    /// The interpolated curves at `t` (clamped to [0, 1]) in the file's units: degrees and
    /// page heights. At a key's `t` these are that key's values exactly.
    #[must_use]
    pub fn at(&self, t: f64) -> Key {
        let t = t.clamp(0.0, 1.0);
        Key {
            t,
            theta_deg: self.theta_deg.eval(t),
            apex: self.apex.eval(t),
            rotation_deg: self.rotation_deg.eval(t),
        }
    }

    /// The curl parameters at `t` (clamped to [0, 1]) for a page of the given size: θ and ρ
    /// in radians, Ay in metres (the apex in page heights times the page height).
    #[must_use]
    pub fn params(&self, t: f64, size: PageSize) -> CurlParams {
        let key = self.at(t);
        CurlParams {
            // θ ≤ 90° between keys, and radians() is monotone with 90° ↦ π/2 exactly; the
            // `min` states that θ ≤ π/2 whatever the rounding.
            theta: radians(key.theta_deg).min(FLAT_THETA),
            apex_y: key.apex * size.height,
            rotation: radians(key.rotation_deg),
        }
    }
}

/// Degrees to radians, with the angles a turn must hit exactly (90° → π/2, 180° → π) made
/// exact whatever `f64::to_radians` rounds to.
#[must_use]
fn radians(deg: f64) -> f64 {
    if deg == 90.0 {
        FRAC_PI_2
    } else if deg == 180.0 {
        PI
    } else {
        deg.to_radians()
    }
}

/// The 1-based line and column (in characters) of byte `offset` in `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let mut offset = offset.min(text.len());
    while !text.is_char_boundary(offset) {
        offset -= 1;
    }
    let before = &text[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, text[line_start..offset].chars().count() + 1)
}

/// The checks of the [module docs](self), in file order, key by key.
fn validate(keys: &[Key]) -> Result<(), KeyframeError> {
    if keys.len() < 2 {
        return Err(KeyframeError::TooFewKeys { found: keys.len() });
    }
    let error = |key: usize, field: &'static str, message: String| KeyframeError::Key { key, field, message };
    let last = keys.len();
    for (i, key) in keys.iter().enumerate() {
        let n = i + 1;
        let values = [key.t, key.theta_deg, key.apex, key.rotation_deg];
        for (field, value) in FIELDS.into_iter().zip(values) {
            if !value.is_finite() {
                return Err(error(
                    n,
                    field,
                    format!("{field} must be a finite number, got {value}"),
                ));
            }
        }
        if !(0.0..=1.0).contains(&key.t) {
            return Err(error(n, "t", format!("t must be from 0 to 1, got {}", key.t)));
        }
        if n == 1 && key.t != 0.0 {
            return Err(error(
                n,
                "t",
                format!("t must be 0 (a turn starts at t = 0), got {}", key.t),
            ));
        }
        if n > 1 && key.t <= keys[i - 1].t {
            return Err(error(
                n,
                "t",
                format!(
                    "t = {} must be greater than key {}'s t = {} (keys go in order of strictly increasing t)",
                    key.t,
                    n - 1,
                    keys[i - 1].t
                ),
            ));
        }
        if n == last && key.t != 1.0 {
            return Err(error(
                n,
                "t",
                format!(
                    "t must be 1 in the last key (a turn ends at t = 1), got {}",
                    key.t
                ),
            ));
        }
        if !(key.theta_deg > 0.0 && key.theta_deg <= 90.0) {
            return Err(error(
                n,
                "theta_deg",
                format!(
                    "theta_deg must be more than 0 and at most 90 (90 is flat), got {}",
                    key.theta_deg
                ),
            ));
        }
        if !(key.apex < 0.0 && key.apex >= APEX_FARTHEST) {
            return Err(error(
                n,
                "apex",
                format!(
                    "apex must be negative and at least {APEX_FARTHEST} (in page heights below the page's bottom edge, like -1.5), got {}",
                    crate::limits::short_number(key.apex)
                ),
            ));
        }
    }
    let ends = [
        (1, "start flat on the right", 0.0, &keys[0]),
        (last, "end flat on the left", 180.0, &keys[last - 1]),
    ];
    for (n, what, rotation, key) in ends {
        if key.theta_deg != 90.0 {
            return Err(error(
                n,
                "theta_deg",
                format!("theta_deg must be 90 (a turn must {what}), got {}", key.theta_deg),
            ));
        }
        if key.rotation_deg != rotation {
            return Err(error(
                n,
                "rotation_deg",
                format!(
                    "rotation_deg must be {rotation} (a turn must {what}), got {}",
                    key.rotation_deg
                ),
            ));
        }
    }
    Ok(())
}

/// A monotone piecewise cubic Hermite interpolant (Fritsch–Carlson) through points
/// (x₀, y₀) … (xₙ₋₁, yₙ₋₁), with zero slope at both ends.
///
/// # Construction
///
/// On each interval [x_k, x_{k+1}], of width h_k and secant slope δ_k = (y_{k+1} − y_k)/h_k,
/// the curve is the cubic Hermite polynomial with the values y_k, y_{k+1} and the slopes m_k,
/// m_{k+1} at its ends. Neighbouring pieces share their end point's value and slope, so the
/// curve is C¹ whatever the slopes are; the slopes decide its shape. They are chosen after
/// F. N. Fritsch and R. E. Carlson, "Monotone Piecewise Cubic Interpolation" (SIAM J. Numer.
/// Anal. 17(2), 1980), with the interior slope of F. N. Fritsch and J. Butland, "A Method for
/// Constructing Local Monotone Piecewise Cubic Interpolants" (SIAM J. Sci. Stat. Comput. 5(2),
/// 1984):
///
/// - at the two ends, m = 0: a turn starts and lands at rest, as the built-in turns do;
/// - at an interior point where the secants on either side differ in sign or one is zero (a
///   local extremum or the start of a flat stretch), m_k = 0;
/// - otherwise, the weighted harmonic mean of the two secants:
///   `m_k = (w₁ + w₂) / (w₁/δ_{k−1} + w₂/δ_k)`, with `w₁ = 2h_k + h_{k−1}` and
///   `w₂ = h_k + 2h_{k−1}` (for even spacing, the plain harmonic mean).
///
/// # Why each piece is monotone
///
/// Write a = m_k/δ_k and b = m_{k+1}/δ_k (for δ_k ≠ 0). The slopes above have the sign of
/// δ_k or are zero, so a, b ≥ 0, and the harmonic mean is at most 3 times either secant:
/// `m_k/δ_{k−1} = (w₁ + w₂)/(w₁ + w₂ δ_{k−1}/δ_k) < 1 + w₂/w₁ ≤ 3` because w₂ ≤ 2w₁, and
/// likewise `m_k/δ_k < 1 + w₁/w₂ ≤ 3`. So (a, b) lies in the square [0, 3]², which is in
/// Fritsch and Carlson's region of monotonicity. Directly: with s ∈ [0, 1] across the piece,
/// the cubic's slope divided by δ_k is `6s(1−s) + a(1−s)(1−3s) + b s(3s−2)`, affine in (a, b);
/// at the square's corners (0,0), (3,0), (0,3), (3,3) it is 6s(1−s), 3(1−s)², 3s², 3(2s−1)²,
/// all ≥ 0, so it is ≥ 0 on the whole square. Where δ_k = 0 both end slopes are 0 and the
/// piece is constant. Hence every piece runs monotonically from y_k to y_{k+1}: the curve is
/// monotone wherever the points are, never overshoots, and every value between x_k and
/// x_{k+1} lies between y_k and y_{k+1}, even where the points are not monotone (the
/// extremes of the curve are at the points).
///
/// # Evaluation
///
/// In `f64`, as `y_k + (y_{k+1} − y_k)(3s² − 2s³) + h_k (m_k s(1−s)² − m_{k+1} s²(1−s))`,
/// which is exactly y_k on a flat stretch; at a point's own x it returns that point's y
/// exactly. Rounding does put values a few ulps outside [y_k, y_{k+1}] near a point reached
/// steeply (between −2.9 and a key at −4e-18, unclamped, it even reaches 0: an apex in the
/// page). So each value is clamped into its piece's range, and the range guarantee holds
/// exactly in floating point too: θ never exceeds the 90° of its keys and the apex never
/// reaches 0. The clamp moves a value by rounding error only, so smoothness is unaffected.
#[derive(Clone, Debug, PartialEq)]
pub struct MonotoneCubic {
    /// (x, y, slope) per point, x strictly increasing.
    points: Vec<[f64; 3]>,
}

impl MonotoneCubic {
    /// The interpolant through `(xs[k], ys[k])`, or `None` unless there are at least two
    /// points, as many x as y, all finite, and x strictly increasing.
    #[must_use]
    pub fn new(xs: Vec<f64>, ys: Vec<f64>) -> Option<MonotoneCubic> {
        let valid = xs.len() >= 2
            && xs.len() == ys.len()
            && xs.iter().chain(&ys).all(|v| v.is_finite())
            && xs.windows(2).all(|w| w[0] < w[1]);
        if !valid {
            return None;
        }
        let n = xs.len();
        let secant = |k: usize| (ys[k + 1] - ys[k]) / (xs[k + 1] - xs[k]);
        let mut points: Vec<[f64; 3]> = xs.iter().zip(&ys).map(|(&x, &y)| [x, y, 0.0]).collect();
        for k in 1..n - 1 {
            let (d0, d1) = (secant(k - 1), secant(k));
            if d0 == 0.0 || d1 == 0.0 || (d0 > 0.0) != (d1 > 0.0) {
                continue;
            }
            let (h0, h1) = (xs[k] - xs[k - 1], xs[k + 1] - xs[k]);
            let (w1, w2) = (2.0 * h1 + h0, h1 + 2.0 * h0);
            points[k][2] = (w1 + w2) / (w1 / d0 + w2 / d1);
        }
        Some(MonotoneCubic { points })
    }

    /// The slope at each point, in order.
    #[must_use]
    pub fn slopes(&self) -> Vec<f64> {
        self.points.iter().map(|p| p[2]).collect()
    }

    /// The curve's value at `x`; constant beyond the first and last points.
    #[must_use]
    pub fn eval(&self, x: f64) -> f64 {
        let points = &self.points;
        let (first, last) = (points[0], points[points.len() - 1]);
        if x.is_nan() {
            return f64::NAN;
        }
        if x <= first[0] {
            return first[1];
        }
        if x >= last[0] {
            return last[1];
        }
        // The piece [x_k, x_{k+1}) holding x: k + 1 is the first point beyond x.
        let k = points.partition_point(|p| p[0] <= x) - 1;
        let ([x0, y0, m0], [x1, y1, m1]) = (points[k], points[k + 1]);
        if x == x0 {
            return y0;
        }
        let h = x1 - x0;
        let s = (x - x0) / h;
        let u = 1.0 - s;
        let value = y0 + (y1 - y0) * (s * s * (3.0 - 2.0 * s)) + h * (m0 * s * u * u - m1 * s * s * u);
        value.clamp(y0.min(y1), y0.max(y1))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_file_that_does_not_parse_keeps_its_typed_error() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("turn.toml");
        std::fs::write(&path, "[[key]]\nt = 0\n").unwrap();
        match Keyframes::load(&path) {
            Err(Error::Keyframes {
                path: named,
                source: KeyframeError::Syntax { .. },
            }) => assert_eq!(named, path),
            other => panic!("not a typed keyframe error: {other:?}"),
        }
    }

    #[test]
    fn the_flat_angles_convert_exactly() {
        assert_eq!(radians(90.0), FRAC_PI_2);
        assert_eq!(radians(180.0), PI);
        assert_eq!(radians(0.0), 0.0);
        // Just below 90°, the conversion stays at or below π/2.
        assert!(radians(f64::from_bits(90f64.to_bits() - 1)) <= FRAC_PI_2);
    }

    #[test]
    fn line_and_column_count_characters() {
        let text = "ab\nθc = 1\n";
        assert_eq!(line_column(text, 0), (1, 1));
        assert_eq!(line_column(text, 3), (2, 1));
        assert_eq!(line_column(text, 5), (2, 2)); // after the two-byte θ
    }

    #[test]
    fn slopes_are_zero_at_extrema_and_ends_and_within_three_secants() {
        let xs = vec![0.0, 0.1, 0.5, 0.6, 1.0];
        let ys = vec![0.0, 10.0, 11.0, 5.0, 5.0];
        let c = MonotoneCubic::new(xs, ys).unwrap();
        let m = c.slopes();
        assert_eq!(m[0], 0.0);
        assert!(m[1] > 0.0 && m[1] <= 3.0 * 2.5); // the smaller secant is 1 / 0.4 = 2.5
        assert_eq!(m[2], 0.0); // a maximum
        assert_eq!(m[3], 0.0); // the start of a flat stretch
        assert_eq!(m[4], 0.0);
        assert_eq!(c.eval(0.8), 5.0);
    }

    #[test]
    fn invalid_points_are_refused() {
        assert!(MonotoneCubic::new(vec![0.0], vec![1.0]).is_none());
        assert!(MonotoneCubic::new(vec![0.0, 0.0], vec![1.0, 2.0]).is_none());
        assert!(MonotoneCubic::new(vec![0.0, 1.0], vec![1.0]).is_none());
        assert!(MonotoneCubic::new(vec![0.0, 1.0], vec![1.0, f64::NAN]).is_none());
    }
}
