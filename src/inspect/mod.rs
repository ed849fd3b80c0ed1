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
//! Anything that stops the frames from being rebuilt exactly is refused, and so is what the
//! Khronos glTF validator calls an error and would change what a figure means. A file that is
//! missing, not a regular file (a FIFO, a device, a folder) or larger than its kind allows is
//! an [`Error::InvalidInput`] (every file is opened as [`crate::input`] says; a file that
//! exists but cannot be read is an [`Error::Io`]). The rest is an [`Error::Inspect`] naming
//! the file and, as an [`InspectError`], what is wrong, naming the object (node, mesh,
//! animation, channel, sampler, accessor) and, for a validator error, its issue code:
//!
//! - [`InspectError::OverBudget`]: what would need more than
//!   [`crate::limits::INSPECT_MEMORY_BYTES`] of working memory, checked before the memory is
//!   allocated and counted with everything held so far (for glTF: the parsed JSON, the values
//!   of every accessor the animations use, each read once however many channels and clips
//!   share it, the mesh as rebuilt, the targets' deltas kept to play the animation and a
//!   book's leaf shapes), naming the accessor, the samplers or the counts;
//! - [`InspectError::Invalid`]: a buffer URI leading out of the asset's folder, truncated or
//!   malformed headers and chunks (checked against the file's length before anything is
//!   allocated), bad JSON, references to objects that do not exist, accessors or buffer views
//!   that reach past their data, wrong accessor types, indices out of range, counts that
//!   disagree (targets and base, frames of a sequence, a cache and its OBJ, an animation's
//!   output and its keys), primitive modes other than TRIANGLES, unsupported compression
//!   extensions, URIs other than `data:` and relative paths; and in the scene and its
//!   animations, a node loop (a node its own child among them), a node with two parents, a
//!   scene node that is not a root, a channel, child, mesh or scene node that does not exist,
//!   a matrix beside TRS or animated, non-unit rotations, weights that do not match the morph
//!   targets (or drive a mesh that has none: a leaf made to show a cover), two channels on one
//!   target, key times that are NaN, infinite, negative or not each after the one before,
//!   NaN or infinite output values, and rotation keys that are not unit quaternions (a zero
//!   one among them). The glTF reader's `scene` module lists them with the validator's codes.
//!
//! # Bounds on time
//!
//! What is measured grows with the mesh, never with the seconds, and only up to a bound with
//! the keys, the clips and a book's leaves; where a bound acts, a note says so and the
//! report's counts are what was measured.
//!
//! - **Playing an animation** ([`Report::playback`], [`Report::clips`]): at 240 Hz and
//!   halfway between keys, but at most 1024 instants in one key interval (evenly spread in
//!   it, rather than at 240 Hz: between two keys the shape is a cubic in the fraction of the
//!   way, however long the interval lasts) and at most 65536 instants in all (evenly spread).
//!   Clips that share a sampler are played once.
//! - **A book's leaf gap** ([`Report::leaf_gap`]): at most 24 of the clips that move leaves,
//!   32 pairs of consecutive leaves a clip and 2048 instants a clip (keys and midpoints),
//!   each evenly spread, and about 67 million vertex visits for all clips together, shared
//!   out so that light clips are measured in full and heavy ones at fewer instants (never
//!   fewer than their first and last); leaves of more than 262144 vertices a face are not
//!   measured. pagecurl's own books of up to 10000 leaves at the default grid, and riffles of
//!   up to 16 leaves, are measured at every key of the clips measured and halfway between; a
//!   turn from a keyframe file of many keys at several hundred instants a clip.
//!
//! The report's text ([`Report`]'s `Display`) escapes control characters in everything that
//! came from the file (names, labels, notes; see [`crate::input::printable`]); its JSON is
//! escaped by the serialiser.
//!
//! Reported, not refused, because they are what an inspection is for: non-finite positions
//! and normals (counted per frame and left out of the measures, where an animation's
//! non-finite values, which drive every frame it shows, are refused), degenerate edges, keyframes
//! that are not one-hot, glTF rule violations that do not stop reading, leftover bytes, and
//! curl parameters that are malformed or do not match the frames (then left out).

mod cache;
mod display;
mod gltf;
mod measure;
mod obj;
mod report;
mod sidecar;

pub use crate::error::InspectError;
pub use report::{
    AnimationReport, ClaimedPlayback, ClipGap, ClipPlayback, CurlReport, Extreme, FrameCurl, FrameReport,
    LeafGap, PlaybackReport, Report, Worst,
};

/// The kinds of file [`inspect`] reads: the formats export writes.
pub use crate::format::Format as FileKind;

use crate::input::{self, Kind};
use crate::{Error, Result};
use sidecar::{curl_block, face_vertices};
use std::path::Path;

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
                gltf::inspect(path, &bytes, options)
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
