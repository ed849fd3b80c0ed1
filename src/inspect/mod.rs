//! Inspecting animated meshes: glTF files with morph targets, OBJ sequences and point caches,
//! whoever wrote them.
//!
//! [`inspect`] reads one file (or the sequence it belongs to), rebuilds every frame and
//! measures each against frame 0:
//!
//! - **edge error**: the largest relative change |ℓ − ℓ₀| / ℓ₀ of any unique triangle edge's
//!   length from its length ℓ₀ in frame 0 (edges of zero or non-finite length in frame 0 are
//!   skipped and counted);
//! - **min height**: the lowest Y of any vertex (every format read here is Y-up: glTF by its
//!   specification, OBJ sequences and point caches by this project's convention);
//! - **normal error**: the largest |‖n‖ − 1| of any normal, where the format has normals.
//!
//! # What is read
//!
//! - **glTF** (`.glb`, `.gltf`; the content decides, not the extension): the first mesh with
//!   morph targets (the first mesh if none has any), all its primitives. When an animation on
//!   the mesh's node plays the targets one per keyframe, in order (a frame sequence, as
//!   pagecurl writes), frame k is base + target k and the base shape serves only as the
//!   reference "frame 0" of the edge errors; otherwise frame 0 is the base shape and frame k
//!   (k ≥ 1) is base + target k − 1, for POSITION and NORMAL. Primitives that
//!   share their POSITION, NORMAL and target accessors share their vertices (counted once);
//!   primitives with accessors of their own add theirs. Buffers come from the GLB `BIN`
//!   chunk, `data:` URIs (base64) or relative file URIs (percent-decoded, beside the file;
//!   a URI that leads out of the asset's folder is refused, see [`InspectOptions`]).
//!   Accessors may be sparse, with or without a buffer view, and of any component type glTF
//!   allows, normalized or not; primitives may be non-indexed. An animation channel on the
//!   weights of a node holding the mesh is reported: keyframes, interpolation, which
//!   keyframes are one-hot (exactly one weight 1, the rest 0) and the time each target is
//!   shown at. Problems the Khronos rules would flag but that do not stop reading (a missing
//!   `min`, say) become notes.
//! - **OBJ sequences**: any `NAME_<digits>.obj` (four digits or more) of a sequence, or its
//!   `NAME.json` sidecar, or `NAME.obj` itself when only the numbered files exist; every
//!   sibling `NAME_<digits>.obj` is read, in numeric order. A lone OBJ without numbered
//!   siblings is one frame. Only `v`, `vn` and `f` lines matter (faces may be polygons, fanned
//!   into triangles; indices may be negative); vertices keep their file order.
//! - **Point caches**: `.pc2` (little-endian) and `.mdd` (big-endian). Edges come from
//!   `NAME.obj` beside `NAME.pc2`/`NAME.mdd` when it exists; otherwise only points and
//!   heights are reported.
//! - **Curl parameters** written by pagecurl (glTF `mesh.extras.pagecurl`, the OBJ sidecar
//!   `NAME.json`): t, θ, Ay and ρ of each frame.
//!
//! # What is refused, and what is only reported
//!
//! Anything that stops the frames from being rebuilt exactly is refused. A file that is
//! missing, not a regular file (a FIFO, a device, a folder) or larger than its kind allows is
//! an [`Error::InvalidInput`] (every file is opened as [`crate::input`] says; a file that
//! exists but cannot be read is an [`Error::Io`]). The rest is an [`Error::Inspect`] naming
//! the file and, as an [`InspectError`], what is wrong: counts that would need more than
//! [`crate::limits::INSPECT_MEMORY_BYTES`] of working memory
//! ([`InspectError::OverBudget`], checked before the memory is allocated, naming the accessor
//! or the counts), and as [`InspectError::Invalid`]: a buffer URI leading out of the asset's folder,
//! truncated or malformed headers and chunks (checked against the file's length before
//! anything is allocated), bad JSON, references to objects that do not exist, accessors or
//! buffer views that reach past their data, wrong accessor types, indices out of range,
//! counts that disagree (targets and base, frames of a sequence, a cache and its OBJ),
//! primitive modes other than TRIANGLES, unsupported compression extensions, URIs other than
//! `data:` and relative paths.
//!
//! The report's text ([`Report`]'s `Display`) escapes control characters in everything that
//! came from the file (names, labels, notes; see [`crate::input::printable`]); its JSON is
//! escaped by the serialiser.
//!
//! Reported, not refused, because they are what an inspection is for: non-finite positions
//! and normals (counted per frame and left out of the measures), degenerate edges, keyframes
//! that are not one-hot, glTF rule violations that do not stop reading, leftover bytes, and
//! curl parameters that are malformed or do not match the frames (then left out).

mod cache;
mod error;
mod gltf_asset;
mod measure;
mod obj;

pub use error::InspectError;

use crate::format::sidecar::{self, Column, Sidecar};
use crate::input::{self, Kind, printable};
use crate::{Error, Result};
use serde::Serialize;
use std::fmt;
use std::path::Path;

/// What [`inspect`] finds in a file.
#[derive(Clone, Debug, Serialize)]
#[non_exhaustive]
pub struct Report {
    /// The file as given.
    pub file: String,
    /// What kind of file it is.
    pub kind: FileKind,
    /// What was read: which mesh and primitives, which files, which topology.
    pub source: String,
    /// The up axis heights are measured along: always `"Y"`.
    pub up_axis: &'static str,
    /// Frames rebuilt. For glTF: one per morph target when an animation plays them one per
    /// keyframe in order (the base shape is then only the reference of the edge errors),
    /// otherwise the base shape and one per morph target.
    pub frames: usize,
    /// Vertices per frame.
    pub vertices: usize,
    /// Triangles (after fanning polygons); 0 for a point cache without its OBJ.
    pub triangles: usize,
    /// Unique triangle edges.
    pub edges: usize,
    /// Edges left out of the edge error: zero or non-finite length in frame 0.
    pub skipped_edges: usize,
    /// Whether the frames have normals.
    pub has_normals: bool,
    /// For glTF morph targets: how many of the targets carry NORMAL deltas, of how many (a
    /// target without them leaves the lighting that of the base shape).
    pub target_normals: Option<(usize, usize)>,
    /// What [`FrameReport::time`] counts: `"seconds"` or `"frames"` (PC2 sample times).
    pub time_unit: Option<&'static str>,
    /// The glTF animation on the mesh's morph weights, if there is one.
    pub animation: Option<AnimationReport>,
    /// pagecurl's curl parameters, if the file carries them.
    pub curl: Option<CurlReport>,
    /// Every frame, in order.
    pub per_frame: Vec<FrameReport>,
    /// The worst frame of each measure.
    pub worst: Worst,
    /// Things worth knowing that did not stop the inspection.
    pub notes: Vec<String>,
}

/// The kinds of file [`inspect`] reads: the formats export writes.
pub use crate::format::Format as FileKind;

/// One rebuilt frame and its measures.
#[derive(Clone, Debug, Serialize)]
#[non_exhaustive]
pub struct FrameReport {
    /// 0-based frame number.
    pub index: usize,
    /// The frame's name: `base`, a morph target's name, a file name, `sample N`.
    pub label: String,
    /// When the frame plays, in [`Report::time_unit`], if the file says.
    pub time: Option<f64>,
    /// The largest relative change of any edge's length from frame 0. `None`: no edges.
    pub max_edge_error: Option<f64>,
    /// The largest relative change of a paper edge (the page's mid-surface, halfway between
    /// its two faces) from frame 0, for a page in pagecurl's layout (see the curl block);
    /// what the curl keeps unstretched. A thick page's faces bend by about κh/2 more.
    pub paper_edge_error: Option<f64>,
    /// The lowest Y of any finite vertex. `None`: no finite vertex.
    pub min_height: Option<f64>,
    /// The largest |‖n‖ − 1| of any finite normal. `None`: no normals.
    pub max_normal_error: Option<f64>,
    /// Vertices with a NaN or infinite coordinate (left out of the measures).
    pub non_finite_positions: usize,
    /// Normals with a NaN or infinite component (left out of the measures).
    pub non_finite_normals: usize,
    /// pagecurl's curl parameters for this frame, if the file carries them.
    pub curl: Option<FrameCurl>,
}

/// pagecurl's curl parameters of one frame.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct FrameCurl {
    /// Turn time t in [0, 1].
    pub t: f64,
    /// Cone half-angle θ, radians.
    pub theta: f64,
    /// Cone apex Ay, metres, page frame.
    pub apex_y: f64,
    /// Rotation ρ about the binding, radians.
    pub rotation: f64,
}

/// pagecurl's description of the turn, from the file's curl block.
#[derive(Clone, Debug, Default, Serialize)]
pub struct CurlReport {
    /// Layout version of the block.
    pub version: Option<u64>,
    /// Page width in metres.
    pub width: Option<f64>,
    /// Page height in metres.
    pub height: Option<f64>,
    /// Quads across.
    pub cols: Option<u64>,
    /// Quads along.
    pub rows: Option<u64>,
    /// Page thickness in metres.
    pub thickness: Option<f64>,
    /// `flat` or `upright`.
    pub orientation: Option<String>,
    /// Playback rate.
    pub fps: Option<f64>,
    /// How many frames have their parameters attached.
    pub frames_with_parameters: usize,
}

/// The glTF animation that plays the morph targets.
#[derive(Clone, Debug, Serialize)]
pub struct AnimationReport {
    /// Index of the animation.
    pub index: usize,
    /// Its name.
    pub name: Option<String>,
    /// The node whose weights it drives.
    pub node: usize,
    /// That node's name.
    pub node_name: Option<String>,
    /// `LINEAR`, `STEP` or `CUBICSPLINE`.
    pub interpolation: &'static str,
    /// Keyframes of the channel.
    pub keyframes: usize,
    /// Time of the last keyframe, seconds.
    pub duration: Option<f64>,
    /// Keyframes whose weights are exactly one 1 and otherwise 0.
    pub one_hot: usize,
    /// The keyframes that are not one-hot (an all-zero keyframe, showing the base, is not).
    pub not_one_hot: Vec<usize>,
    /// Whether there is one keyframe per target and keyframe k shows target k.
    pub in_order: bool,
}

/// One measure's worst frame.
#[derive(Clone, Debug, Serialize)]
pub struct Extreme {
    /// The value.
    pub value: f64,
    /// The frame it occurs in.
    pub frame: usize,
    /// That frame's label.
    pub label: String,
}

/// The worst frame of each measure.
#[derive(Clone, Debug, Serialize)]
pub struct Worst {
    /// The largest edge error, over every edge of the mesh as written.
    pub max_edge_error: Option<Extreme>,
    /// The largest paper (mid-surface) edge error.
    pub paper_edge_error: Option<Extreme>,
    /// The lowest point.
    pub min_height: Option<Extreme>,
    /// The largest normal length error.
    pub max_normal_error: Option<Extreme>,
    /// Frames with any non-finite position or normal.
    pub non_finite_frames: usize,
}

/// How [`inspect_with`] reads a file.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct InspectOptions {
    /// Read glTF buffers whose URI is an absolute path or leads out of the asset's folder
    /// (`../data.bin`, after percent-decoding), or that a symbolic link in the folder leads
    /// out of it to. Default: false: such buffers are refused, naming the URI, so that a
    /// file cannot make `inspect` read (and report on) files elsewhere.
    pub allow_outside: bool,
}

/// Reads an animated mesh and measures every frame, with the default [`InspectOptions`].
/// See the [module docs](self) for what is read, refused and reported.
pub fn inspect(path: &Path) -> Result<Report> {
    inspect_with(path, &InspectOptions::default())
}

/// How many bytes of a file of unknown kind are looked at to tell its kind.
const SNIFF_BYTES: usize = 4096;

/// [`inspect`] with options.
pub fn inspect_with(path: &Path, options: &InspectOptions) -> Result<Report> {
    let ext = path
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase);
    match ext.as_deref() {
        Some("obj" | "json") => obj::inspect(path),
        Some("pc2") => cache::inspect(path, FileKind::Pc2),
        Some("mdd") => cache::inspect(path, FileKind::Mdd),
        _ => {
            let mut file = input::open(path, WHAT, Kind::Glb)?;
            let head = file.peek(path, WHAT, SNIFF_BYTES)?;
            let glb = head.starts_with(b"glTF");
            let json = head.iter().find(|b| !b.is_ascii_whitespace()) == Some(&b'{');
            if glb || json || matches!(ext.as_deref(), Some("glb" | "gltf")) {
                let file = if glb {
                    file
                } else {
                    file.narrow(path, WHAT, Kind::GltfJson)?
                };
                let bytes = file.read_all(path, WHAT)?;
                gltf_asset::inspect(path, &bytes, options)
            } else if head.starts_with(crate::format::PC2_MAGIC) {
                cache::inspect(path, FileKind::Pc2)
            } else {
                Err(invalid(
                    path,
                    "cannot tell what this is: inspect reads .glb, .gltf, .obj (or an OBJ sequence's .json), .pc2 and .mdd files",
                ))
            }
        }
    }
}

/// How messages name the file given to inspect.
const WHAT: &str = "the file";

/// An [`Error::Inspect`] for `path`.
fn invalid(path: &Path, e: impl Into<InspectError>) -> Error {
    Error::Inspect {
        path: path.to_owned(),
        source: e.into(),
    }
}

/// Reads a whole file of `kind`, as [`crate::input`] says.
fn read(path: &Path, kind: Kind) -> Result<Vec<u8>> {
    input::read(path, WHAT, kind)
}

/// A file name for messages and labels.
fn file_name(path: &Path) -> String {
    path.file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| path.display().to_string())
}

/// The parts of a report the readers fill in; [`Parts::finish`] adds the rest.
struct Parts {
    kind: FileKind,
    source: String,
    frames: measure::Frames,
    triangles: usize,
    has_normals: bool,
    target_normals: Option<(usize, usize)>,
    time_unit: Option<&'static str>,
    animation: Option<AnimationReport>,
    curl: Option<CurlReport>,
    notes: Vec<String>,
}

impl Parts {
    /// The report, with curl parameters attached to frames `first_curl_frame..` (one per
    /// entry of `curl_frames`). `reference_only` drops the first frame from the list after it
    /// has served as the reference of the edge errors (a glTF base shape the animation never
    /// shows by itself).
    fn finish(
        self,
        path: &Path,
        first_curl_frame: usize,
        curl_frames: &[FrameCurl],
        reference_only: bool,
    ) -> Report {
        let vertices = self.frames.vertices();
        let edges = self.frames.unique_edges();
        let skipped_edges = self.frames.skipped_edges();
        let mut per_frame = self.frames.finish();
        if reference_only && per_frame.len() > 1 {
            per_frame.remove(0);
            for (i, f) in per_frame.iter_mut().enumerate() {
                f.index = i;
            }
        }
        for (frame, curl) in per_frame.iter_mut().skip(first_curl_frame).zip(curl_frames) {
            frame.curl = Some(*curl);
        }
        let worst = measure::worst(&per_frame);
        Report {
            file: path.display().to_string(),
            kind: self.kind,
            source: self.source,
            up_axis: "Y",
            frames: per_frame.len(),
            vertices,
            triangles: self.triangles,
            edges,
            skipped_edges,
            has_normals: self.has_normals,
            target_normals: self.target_normals,
            time_unit: self.time_unit,
            animation: self.animation,
            curl: self.curl,
            per_frame,
            worst,
            notes: self.notes,
        }
    }
}

/// The vertices of one face of a page in pagecurl's layout, from its curl block's grid:
/// (cols + 1)(rows + 1).
fn face_vertices(curl: &CurlReport) -> Option<usize> {
    let (cols, rows) = (curl.cols?, curl.rows?);
    usize::try_from(cols.checked_add(1)?.checked_mul(rows.checked_add(1)?)?).ok()
}

/// pagecurl's curl block (`mesh.extras.pagecurl`, or an OBJ sidecar), read leniently.
struct CurlBlock {
    report: CurlReport,
    /// One entry per frame, or empty when the columns are missing or do not fit.
    frames: Vec<FrameCurl>,
    /// The `time` column, when it fits.
    times: Option<Vec<f64>>,
    /// The `files` list (OBJ sidecar).
    files: Option<Vec<String>>,
}

/// Reads a curl block expected to describe `expected` frames. Problems become notes.
fn curl_block(value: &serde_json::Value, expected: usize, notes: &mut Vec<String>) -> CurlBlock {
    let block = Sidecar::read(value);
    let page = block.page.0.unwrap_or_default();
    let mut report = CurlReport {
        version: block.version.0,
        width: page.width.0,
        height: page.height.0,
        cols: page.cols.0,
        rows: page.rows.0,
        thickness: page.thickness.0,
        orientation: block.orientation.0,
        fps: block.fps.0,
        frames_with_parameters: 0,
    };
    if report.version.is_some_and(|v| v != sidecar::VERSION) {
        notes.push(format!(
            "curl parameters: layout version {} (this reader knows version {})",
            report.version.unwrap_or_default(),
            sidecar::VERSION
        ));
    }
    let columns = block.frames.0.unwrap_or_default();
    let column = |name: &str, column: &Column| -> std::result::Result<Vec<f64>, String> {
        let entries = column
            .0
            .as_ref()
            .ok_or_else(|| format!("no frames.{name} column"))?;
        if entries.len() != expected {
            return Err(format!(
                "frames.{name} has {} entries for {expected} frames",
                entries.len()
            ));
        }
        entries
            .iter()
            .map(|v| v.0.ok_or_else(|| format!("frames.{name} holds a non-number")))
            .collect()
    };
    let frames = match (
        column("t", &columns.t),
        column("theta", &columns.theta),
        column("apex_y", &columns.apex_y),
        column("rotation", &columns.rotation),
    ) {
        (Ok(t), Ok(theta), Ok(apex_y), Ok(rotation)) => (0..expected)
            .map(|k| FrameCurl {
                t: t[k],
                theta: theta[k],
                apex_y: apex_y[k],
                rotation: rotation[k],
            })
            .collect(),
        (a, b, c, d) => {
            let why = [a, b, c, d].into_iter().find_map(|r| r.err()).unwrap_or_default();
            notes.push(format!("curl parameters left out: {why}"));
            Vec::new()
        }
    };
    report.frames_with_parameters = frames.len();
    let files = block
        .files
        .0
        .and_then(|f| f.into_iter().map(|n| n.0).collect::<Option<Vec<_>>>());
    CurlBlock {
        report,
        frames,
        times: column("time", &columns.time).ok(),
        files,
    }
}

// ---------------------------------------------------------------------------------------------
// Display: a short aligned table. Up to MAX_ROWS frames are all listed; longer animations list
// the first and last EDGE_ROWS frames and each measure's worst frame, with "…" where frames are
// left out (the JSON report always has every frame).

/// Frames listed in full up to this many.
const MAX_ROWS: usize = 40;
/// Frames listed at each end of a longer animation.
const EDGE_ROWS: usize = 5;

fn sci(v: f64) -> String {
    if v == 0.0 { "0".into() } else { format!("{v:.2e}") }
}

fn opt(v: Option<f64>, f: fn(f64) -> String) -> String {
    v.map(f).unwrap_or_else(|| "-".into())
}

impl Report {
    /// The frames the table lists.
    fn rows(&self) -> Vec<usize> {
        let n = self.per_frame.len();
        if n <= MAX_ROWS {
            return (0..n).collect();
        }
        let w = &self.worst;
        let mut rows: Vec<usize> = (0..EDGE_ROWS).chain(n - EDGE_ROWS..n).collect();
        for e in [&w.max_edge_error, &w.min_height, &w.max_normal_error]
            .into_iter()
            .flatten()
        {
            rows.push(e.frame);
        }
        rows.sort_unstable();
        rows.dedup();
        rows
    }

    fn table(&self) -> Vec<Vec<String>> {
        let frames = &self.per_frame;
        let has = |f: fn(&FrameReport) -> bool| frames.iter().any(f);
        let time = has(|f| f.time.is_some());
        let edges = has(|f| f.max_edge_error.is_some());
        let paper = has(|f| f.paper_edge_error.is_some());
        let normals = has(|f| f.max_normal_error.is_some());
        let bad = has(|f| f.non_finite_positions + f.non_finite_normals > 0);
        let curl = has(|f| f.curl.is_some());
        let mut header = vec!["frame", "name"];
        if time {
            header.push(if self.time_unit == Some("frames") {
                "at frame"
            } else {
                "time s"
            });
        }
        if paper {
            header.push("paper err");
        }
        if edges {
            header.push(if paper { "face err" } else { "edge err" });
        }
        header.push("min height m");
        if normals {
            header.push("normal err");
        }
        if bad {
            header.push("non-finite");
        }
        if curl {
            header.extend(["t", "theta", "apex_y", "rotation"]);
        }
        let mut table = vec![header.into_iter().map(String::from).collect::<Vec<_>>()];
        let mut last = None;
        for k in self.rows() {
            if last.is_some_and(|l| l + 1 != k) {
                table.push(vec!["…".into()]);
            }
            last = Some(k);
            let f = &frames[k];
            let mut row = vec![k.to_string(), printable(&f.label).into_owned()];
            if time {
                row.push(opt(f.time, |t| format!("{t:.4}")));
            }
            if paper {
                row.push(opt(f.paper_edge_error, sci));
            }
            if edges {
                row.push(opt(f.max_edge_error, sci));
            }
            row.push(opt(f.min_height, sci));
            if normals {
                row.push(opt(f.max_normal_error, sci));
            }
            if bad {
                row.push((f.non_finite_positions + f.non_finite_normals).to_string());
            }
            if curl {
                match f.curl {
                    Some(c) => {
                        for v in [c.t, c.theta, c.apex_y, c.rotation] {
                            row.push(format!("{v:.4}"));
                        }
                    }
                    None => row.extend(std::iter::repeat_n("-".to_string(), 4)),
                }
            }
            table.push(row);
        }
        table
    }
}

impl fmt::Display for Report {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let mut head: Vec<(&str, String)> = vec![
            ("file", self.file.clone()),
            ("kind", self.kind.describe().to_string()),
            ("source", self.source.clone()),
        ];
        if let Some(a) = &self.animation {
            let mut line = format!(
                "{}{} on node {}{}: {} keyframes, {}, {} of them one-hot",
                a.index,
                a.name.as_ref().map(|n| format!(" {n:?}")).unwrap_or_default(),
                a.node,
                a.node_name
                    .as_ref()
                    .map(|n| format!(" {n:?}"))
                    .unwrap_or_default(),
                a.keyframes,
                a.interpolation,
                a.one_hot,
            );
            if a.in_order {
                line.push_str(", keyframe k shows target k");
            }
            head.push(("animation", line));
        }
        if let Some(c) = &self.curl {
            let mut line = format!(
                "pagecurl v{}",
                opt(c.version.map(|v| v as f64), |v| v.to_string())
            );
            if let (Some(w), Some(h)) = (c.width, c.height) {
                line.push_str(&format!(", page {w} × {h} m"));
            }
            if let (Some(cols), Some(rows)) = (c.cols, c.rows) {
                line.push_str(&format!(", {cols} × {rows} quads"));
            }
            if let Some(o) = &c.orientation {
                line.push_str(&format!(", {o}"));
            }
            if let Some(fps) = c.fps {
                line.push_str(&format!(", {fps} fps"));
            }
            line.push_str(&format!(", parameters for {} frames", c.frames_with_parameters));
            head.push(("curl", line));
        }
        head.push(("frames", self.frames.to_string()));
        head.push(("vertices", self.vertices.to_string()));
        head.push(("triangles", self.triangles.to_string()));
        let mut edges = self.edges.to_string();
        if self.skipped_edges > 0 {
            edges.push_str(&format!(
                " ({} of zero or non-finite length in frame 0 skipped)",
                self.skipped_edges
            ));
        }
        head.push(("edges", edges));
        let mut normals = String::from(if self.has_normals { "yes" } else { "none" });
        match self.target_normals {
            Some((0, n)) if n > 0 && self.has_normals => normals.push_str(&format!(
                "; none of the {n} morph targets carries NORMAL deltas: the lighting stays that of the base shape"
            )),
            Some((k, n)) if n > 0 && self.has_normals => normals.push_str(&format!(
                "; {k} of the {n} morph targets carry NORMAL deltas"
            )),
            _ => {}
        }
        head.push(("normals", normals));
        head.push(("up axis", "Y (min height is the lowest Y)".into()));
        let width = head.iter().map(|(k, _)| k.len()).max().unwrap_or(0);
        for (key, value) in &head {
            writeln!(f, "{key:<width$}  {}", printable(value))?;
        }

        writeln!(f)?;
        let table = self.table();
        let columns = table.iter().map(Vec::len).max().unwrap_or(0);
        let widths: Vec<usize> = (0..columns)
            .map(|c| {
                table
                    .iter()
                    .filter(|r| r.len() > 1)
                    .filter_map(|r| r.get(c))
                    .map(|s| s.chars().count())
                    .max()
                    .unwrap_or(0)
            })
            .collect();
        for row in &table {
            let mut line = String::new();
            for (c, (cell, w)) in row.iter().zip(&widths).enumerate() {
                let pad = w.saturating_sub(cell.chars().count());
                if c > 0 {
                    line.push_str("  ");
                }
                if c == 1 {
                    line.push_str(cell);
                    line.extend(std::iter::repeat_n(' ', pad));
                } else {
                    line.extend(std::iter::repeat_n(' ', pad));
                    line.push_str(cell);
                }
            }
            writeln!(f, "{}", line.trim_end())?;
        }
        if self.per_frame.len() > MAX_ROWS {
            writeln!(
                f,
                "({} of {} frames listed: the first and last {EDGE_ROWS} and the worst; --json lists all)",
                self.rows().len(),
                self.per_frame.len()
            )?;
        }

        writeln!(f)?;
        let w = &self.worst;
        let mut tail: Vec<(&str, String)> = Vec::new();
        let at = |e: &Extreme, unit: &str| {
            format!(
                "{}{unit} in frame {} ({})",
                sci(e.value),
                e.frame,
                printable(&e.label)
            )
        };
        if let Some(e) = &w.paper_edge_error {
            tail.push(("paper edge error", at(e, " (mid-surface, keyframes)")));
        }
        if let Some(e) = &w.max_edge_error {
            let name = if w.paper_edge_error.is_some() {
                "face edge error"
            } else {
                "worst edge error"
            };
            tail.push((name, at(e, " (every edge as written, keyframes)")));
        }
        if let Some(e) = &w.min_height {
            tail.push(("lowest point", at(e, " m")));
        }
        if let Some(e) = &w.max_normal_error {
            tail.push(("worst normal", at(e, "")));
        }
        if w.non_finite_frames > 0 {
            tail.push((
                "non-finite",
                format!(
                    "{} of {} frames have NaN or infinite values (left out of the measures)",
                    w.non_finite_frames,
                    self.per_frame.len()
                ),
            ));
        }
        let width = tail.iter().map(|(k, _)| k.len()).max().unwrap_or(0);
        for (key, value) in &tail {
            writeln!(f, "{key:<width$}  {value}")?;
        }
        if !self.notes.is_empty() {
            writeln!(f, "notes:")?;
            for note in &self.notes {
                writeln!(f, "  - {}", printable(note))?;
            }
        }
        Ok(())
    }
}
