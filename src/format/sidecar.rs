//! pagecurl's sidecar: the page, the turn and per-frame curl parameters and metrics, written
//! as `mesh.extras.pagecurl` in glTF and as `NAME.json` beside OBJ sequences and point
//! caches, and read back by inspect (to report the curl) and by the OBJ writer (to find the
//! frames an earlier export listed as its own).
//!
//! One struct serves both ways. Written, every field is present (`files` only where there
//! are files). Read, every field is
//! optional and read leniently ([`Lenient`]): a field that is missing or of another type
//! reads as absent instead of failing the whole block, so that a file written by another
//! version or another tool is still reported on, and what is missing is said.

use serde::de::DeserializeOwned;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// The layout version written and known.
pub(crate) const VERSION: u64 = 1;

/// A value that may be absent: written as the value (fields that hold none are left out),
/// read as `None` when the field is missing or holds something else.
#[derive(Clone, Debug, PartialEq)]
pub(crate) struct Lenient<T>(pub(crate) Option<T>);

impl<T> Default for Lenient<T> {
    fn default() -> Self {
        Lenient(None)
    }
}

impl<T> Lenient<T> {
    fn is_none(&self) -> bool {
        self.0.is_none()
    }
}

impl<T> From<T> for Lenient<T> {
    fn from(value: T) -> Self {
        Lenient(Some(value))
    }
}

impl<T: Serialize> Serialize for Lenient<T> {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match &self.0 {
            Some(value) => value.serialize(s),
            None => s.serialize_none(),
        }
    }
}

impl<'de, T: DeserializeOwned> Deserialize<'de> for Lenient<T> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let value = serde_json::Value::deserialize(d)?;
        Ok(Lenient(serde_json::from_value(value).ok()))
    }
}

/// [`Lenient`] for a field that holds an object: anything else (an array among them, which
/// serde would otherwise read field by field in order) reads as absent.
fn object<'de, D: Deserializer<'de>, T: DeserializeOwned>(d: D) -> Result<Lenient<T>, D::Error> {
    let value = serde_json::Value::deserialize(d)?;
    Ok(Lenient(
        value
            .is_object()
            .then(|| serde_json::from_value(value).ok())
            .flatten(),
    ))
}

/// A column of numbers, one a frame; an entry that is not a number reads as `None`.
pub(crate) type Column = Lenient<Vec<Lenient<f64>>>;

/// The sidecar, and the glTF mesh's `extras.pagecurl`.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(default)]
pub(crate) struct Sidecar {
    /// Layout version of this block ([`VERSION`]).
    pub(crate) version: Lenient<u64>,
    #[serde(deserialize_with = "object")]
    pub(crate) page: Lenient<PageBlock>,
    /// The turn's label: a built-in turn's name or the keyframe file's.
    pub(crate) turn: Lenient<String>,
    /// `flat` or `upright`.
    pub(crate) orientation: Lenient<String>,
    /// `ltr` or `rtl`.
    pub(crate) direction: Lenient<String>,
    pub(crate) reverse: Lenient<bool>,
    /// The rate of evenly spaced frames (none for keys placed where the turn needs them).
    #[serde(skip_serializing_if = "Lenient::is_none")]
    pub(crate) fps: Lenient<f64>,
    /// The files of the export (OBJ sequences and point caches; none in glTF, where the
    /// field is left out).
    #[serde(skip_serializing_if = "Lenient::is_none")]
    pub(crate) files: Lenient<Vec<Lenient<String>>>,
    #[serde(deserialize_with = "object")]
    pub(crate) frames: Lenient<Columns>,
    /// What glTF playback shows between keys (glTF only).
    #[serde(deserialize_with = "object", skip_serializing_if = "Lenient::is_none")]
    pub(crate) playback: Lenient<PlaybackBlock>,
}

/// What the animation shows at every instant of playback, against the exact turn.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(default)]
pub(crate) struct PlaybackBlock {
    /// The sampler's interpolation: `CUBICSPLINE`, `LINEAR` or `STEP`.
    pub(crate) interpolation: Lenient<String>,
    /// The bound the keys were placed for (`--max-error`), or none for evenly spaced keys.
    #[serde(skip_serializing_if = "Lenient::is_none")]
    pub(crate) max_error: Lenient<f64>,
    /// Instants measured a second (and halfway between every two keys).
    pub(crate) rate_hz: Lenient<f64>,
    /// The largest relative change of a paper (mid-surface) edge's length.
    pub(crate) stretch: Lenient<f64>,
    /// The largest distance of a vertex from the exact turn, in page heights.
    pub(crate) position: Lenient<f64>,
    /// Playback times, seconds, of the worst stretch and the worst position.
    pub(crate) stretch_at: Lenient<f64>,
    pub(crate) position_at: Lenient<f64>,
}

/// The page: size and thickness in metres, quads across and along.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(default)]
pub(crate) struct PageBlock {
    pub(crate) width: Lenient<f64>,
    pub(crate) height: Lenient<f64>,
    pub(crate) thickness: Lenient<f64>,
    pub(crate) cols: Lenient<u64>,
    pub(crate) rows: Lenient<u64>,
}

/// Per-frame columns, one entry per frame.
#[derive(Clone, Debug, Default, Serialize, Deserialize)]
#[serde(default)]
pub(crate) struct Columns {
    /// Playback time, seconds.
    pub(crate) time: Column,
    /// Turn time in [0, 1].
    pub(crate) t: Column,
    /// Cone half-angle θ, radians.
    pub(crate) theta: Column,
    /// Cone apex Ay, metres.
    pub(crate) apex_y: Column,
    /// Rotation ρ about the binding, radians.
    pub(crate) rotation: Column,
    /// The frame's largest relative edge-length error.
    pub(crate) max_edge_error: Column,
    /// The frame's lowest height, metres.
    pub(crate) min_height: Column,
}

impl Sidecar {
    /// Reads a sidecar from parsed JSON, leniently: anything but an object reads as a block
    /// with nothing in it.
    pub(crate) fn read(value: &serde_json::Value) -> Sidecar {
        if !value.is_object() {
            return Sidecar::default();
        }
        Sidecar::deserialize(value).unwrap_or_default()
    }

    /// The files listed, each that is a string.
    pub(crate) fn listed_files(&self) -> impl Iterator<Item = &str> {
        self.files.0.iter().flatten().filter_map(|f| f.0.as_deref())
    }
}

/// A column of values, as written.
pub(crate) fn column(values: impl IntoIterator<Item = f64>) -> Column {
    Lenient(Some(values.into_iter().map(Lenient::from).collect()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fields_of_another_type_read_as_absent_and_the_rest_still_reads() {
        let value = serde_json::json!({
            "version": 1.5,
            "page": [0.1, 0.2],
            "turn": "flick",
            "fps": "thirty",
            "files": ["a_0001.obj", 7],
            "frames": {"t": [0, 0.5, "x"], "theta": "none"},
        });
        let sidecar = Sidecar::read(&value);
        assert_eq!(sidecar.version.0, None);
        assert!(sidecar.page.0.is_none(), "an array is not a page");
        assert_eq!(sidecar.turn.0.as_deref(), Some("flick"));
        assert_eq!(sidecar.fps.0, None);
        assert_eq!(sidecar.listed_files().collect::<Vec<_>>(), ["a_0001.obj"]);
        let frames = sidecar.frames.0.unwrap();
        let t: Vec<Option<f64>> = frames.t.0.unwrap().into_iter().map(|v| v.0).collect();
        assert_eq!(t, [Some(0.0), Some(0.5), None]);
        assert!(frames.theta.0.is_none());
        assert!(Sidecar::read(&serde_json::json!([1, 2])).version.0.is_none());
    }

    #[test]
    fn what_is_written_reads_back() {
        let sidecar = Sidecar {
            version: VERSION.into(),
            fps: 24.0.into(),
            frames: Columns {
                time: column([0.0, 0.5]),
                ..Columns::default()
            }
            .into(),
            ..Sidecar::default()
        };
        let json = serde_json::to_value(&sidecar).unwrap();
        assert_eq!(json["version"], VERSION);
        assert_eq!(json["frames"]["time"], serde_json::json!([0.0, 0.5]));
        assert!(json.get("files").is_none(), "no files, no field");
        let back = Sidecar::read(&json);
        assert_eq!(back.version.0, Some(VERSION));
        assert_eq!(back.frames.0.unwrap().time, column([0.0, 0.5]));
    }
}
