//! A turn's curves as data, for a program that evaluates them itself (`pagecurl curves
//! --json`, and `web/pagecurl.js`, which evaluates them as [`Turn::params`] does).
//!
//! Two kinds, as there are two kinds of turn:
//!
//! - a keyframed turn ([`Turn::Keyframed`]): its keys (t, θ in degrees, Ay in page heights,
//!   ρ in degrees) and the slope of its monotone cubic at each key, per curve
//!   ([`MonotoneCubic::slopes`]); each piece between two keys is the cubic Hermite polynomial
//!   through the two keys with those slopes, as [`MonotoneCubic::eval`] evaluates it;
//! - a built-in turn ([`Turn::Default`], [`Turn::Flick`], [`Turn::Lazy`], [`Turn::Custom`]):
//!   the knobs of its construction ([`DefaultTurn`]), which is not a cubic: ρ and the corner's
//!   lead are smootherstep polynomials and θ is solved from the corner's elevation.

use super::{DefaultTurn, MonotoneCubic, Turn};
use serde::Serialize;

/// A turn's curves, as `pagecurl curves --json` writes them.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Curves {
    /// The layout's version: 1.
    pub version: u32,
    /// The turn's name ([`Turn::label`]).
    pub turn: String,
    /// How the curves are made.
    #[serde(flatten)]
    pub kind: CurvesKind,
}

/// How a turn's curves are made: see the [module docs](self).
#[derive(Clone, Debug, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "kebab-case")]
#[non_exhaustive]
pub enum CurvesKind {
    /// A built-in turn: [`DefaultTurn`]'s construction with these knobs.
    BuiltIn {
        /// The knobs.
        built_in: Knobs,
    },
    /// A keyframed turn: monotone cubics through the keys.
    Keyframes {
        /// The keys, one array per field, in the file's units.
        keys: Columns,
        /// Each curve's slope at each key, per unit of t, in the same units.
        slopes: Slopes,
    },
}

/// [`DefaultTurn`]'s knobs.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Knobs {
    /// λ, [`DefaultTurn::lead`].
    pub lead: f64,
    /// μ, [`DefaultTurn::curl`].
    pub curl: f64,
    /// a_far in page heights, [`DefaultTurn::apex_far`].
    pub apex_far: f64,
    /// a_near in page heights, [`DefaultTurn::apex_near`].
    pub apex_near: f64,
}

/// The keys of a keyframed turn, one array per field.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Columns {
    /// Turn times, strictly increasing from 0 to 1.
    pub t: Vec<f64>,
    /// θ in degrees.
    pub theta_deg: Vec<f64>,
    /// The apex in page heights (negative).
    pub apex: Vec<f64>,
    /// ρ in degrees.
    pub rotation_deg: Vec<f64>,
}

/// The slopes of a keyframed turn's three curves at its keys.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Slopes {
    /// dθ/dt in degrees.
    pub theta_deg: Vec<f64>,
    /// dAy/dt in page heights.
    pub apex: Vec<f64>,
    /// dρ/dt in degrees.
    pub rotation_deg: Vec<f64>,
}

impl Turn {
    /// The turn's curves as data: see [`Curves`].
    #[must_use]
    pub fn curves(&self) -> Curves {
        let knobs = |d: DefaultTurn| CurvesKind::BuiltIn {
            built_in: Knobs {
                lead: d.lead,
                curl: d.curl,
                apex_far: d.apex_far,
                apex_near: d.apex_near,
            },
        };
        let kind = match self {
            Turn::Default => knobs(DefaultTurn::default()),
            Turn::Custom(d) => knobs(*d),
            Turn::Flick => knobs(DefaultTurn::FLICK),
            Turn::Lazy => knobs(DefaultTurn::LAZY),
            Turn::Keyframed(k) => {
                let column = |f: fn(&super::Key) -> f64| k.keys().iter().map(f).collect::<Vec<f64>>();
                let t = column(|key| key.t);
                let slopes = |f: fn(&super::Key) -> f64| {
                    MonotoneCubic::new(t.clone(), column(f))
                        .expect("a keyframed turn's keys make a cubic")
                        .slopes()
                };
                CurvesKind::Keyframes {
                    slopes: Slopes {
                        theta_deg: slopes(|key| key.theta_deg),
                        apex: slopes(|key| key.apex),
                        rotation_deg: slopes(|key| key.rotation_deg),
                    },
                    keys: Columns {
                        theta_deg: column(|key| key.theta_deg),
                        apex: column(|key| key.apex),
                        rotation_deg: column(|key| key.rotation_deg),
                        t,
                    },
                }
            }
        };
        Curves {
            version: 1,
            turn: self.label(),
            kind,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::turn::Keyframes;

    /// The keyframed curves evaluated from the data alone, as a program reading the JSON
    /// would: Hermite pieces through the keys with the given slopes.
    fn hermite(t: &[f64], y: &[f64], m: &[f64], x: f64) -> f64 {
        let n = t.len();
        if x <= t[0] {
            return y[0];
        }
        if x >= t[n - 1] {
            return y[n - 1];
        }
        let k = t.partition_point(|&ti| ti <= x) - 1;
        if x == t[k] {
            return y[k];
        }
        let h = t[k + 1] - t[k];
        let s = (x - t[k]) / h;
        let u = 1.0 - s;
        let v = y[k]
            + (y[k + 1] - y[k]) * (s * s * (3.0 - 2.0 * s))
            + h * (m[k] * s * u * u - m[k + 1] * s * s * u);
        v.clamp(y[k].min(y[k + 1]), y[k].max(y[k + 1]))
    }

    #[test]
    fn the_keys_and_slopes_give_back_the_turn() {
        let text =
            std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/turn-example.toml"))
                .unwrap();
        let turn = Turn::Keyframed(Keyframes::from_toml(&text).unwrap());
        let CurvesKind::Keyframes { keys, slopes } = turn.curves().kind else {
            panic!("a keyframed turn's curves are keyframes");
        };
        let Turn::Keyframed(k) = &turn else { unreachable!() };
        for i in 0..=1000 {
            let x = f64::from(i) / 1000.0;
            let want = k.at(x);
            assert_eq!(
                hermite(&keys.t, &keys.theta_deg, &slopes.theta_deg, x),
                want.theta_deg,
                "t = {x}"
            );
            assert_eq!(
                hermite(&keys.t, &keys.apex, &slopes.apex, x),
                want.apex,
                "t = {x}"
            );
            assert_eq!(
                hermite(&keys.t, &keys.rotation_deg, &slopes.rotation_deg, x),
                want.rotation_deg,
                "t = {x}"
            );
        }
    }

    #[test]
    fn built_in_turns_give_their_knobs() {
        let json = serde_json::to_value(Turn::Flick.curves()).unwrap();
        assert_eq!(
            json,
            serde_json::json!({"version": 1, "turn": "flick", "kind": "built-in",
                "built_in": {"lead": 1.0, "curl": 0.9, "apex_far": 4.0, "apex_near": 0.8}})
        );
    }
}
