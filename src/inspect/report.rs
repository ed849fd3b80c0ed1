//! What [`inspect`](super::inspect) reports: the report's types, and how what a reader finds
//! and the frames it measures become a report.

use super::{FileKind, measure};
use serde::Serialize;
use std::path::Path;

/// What [`inspect`](super::inspect) finds in a file.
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
    /// What the animation shows between its keys, if it has any.
    pub playback: Option<PlaybackReport>,
    /// For a file with several animations (a book's clips), each one's playback on the
    /// inspected mesh's morph targets; empty otherwise.
    pub clips: Vec<ClipPlayback>,
    /// For a book in pagecurl's layout, how close its consecutive leaves come in its clips.
    pub leaf_gap: Option<LeafGap>,
    /// pagecurl's curl parameters, if the file carries them.
    pub curl: Option<CurlReport>,
    /// Every frame, in order.
    pub per_frame: Vec<FrameReport>,
    /// The worst frame of each measure.
    pub worst: Worst,
    /// Things worth knowing that did not stop the inspection.
    pub notes: Vec<String>,
}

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
    /// Every animation's name in the file, in order (a book's clips: `turn_0001`, …), this
    /// one's included; unnamed ones as their index.
    pub clips: Vec<String>,
}

/// What the file's animation shows between its keys, measured by playing its sampler.
#[derive(Clone, Debug, Serialize)]
#[non_exhaustive]
pub struct PlaybackReport {
    /// The sampler's interpolation: `LINEAR`, `STEP` or `CUBICSPLINE`.
    pub interpolation: &'static str,
    /// Instants played a second, over the keys' span.
    pub rate_hz: f64,
    /// Instants played in all: the rate's and one halfway between every two keys, within the
    /// bounds the [inspect docs](super) give (at most 1024 in a key interval, 65536 in all).
    pub instants: usize,
    /// Whether `stretch` is the paper's (the mid-surface of a page in pagecurl's layout) or
    /// every edge's.
    pub paper: bool,
    /// The largest relative change of an edge's length from frame 0 at any instant played.
    pub stretch: Option<f64>,
    /// When, in seconds.
    pub stretch_at: Option<f64>,
    /// The lowest Y shown at any instant.
    pub lowest: Option<f64>,
    /// What the file itself says of its playback (pagecurl's `mesh.extras.pagecurl.playback`),
    /// against the exact turn, which only its writer knows.
    pub claimed: Option<ClaimedPlayback>,
}

/// One clip of a file with several animations: what playing it shows of the inspected mesh's
/// morph targets.
#[derive(Clone, Debug, Serialize)]
#[non_exhaustive]
pub struct ClipPlayback {
    /// The animation's name (its index if it has none).
    pub name: String,
    /// The node whose weights it drives, when it drives a mesh that reads the inspected
    /// mesh's morph targets (a book's turning leaf).
    pub node: Option<String>,
    /// Its channels that move nodes rigidly (rotation, translation, scale): they stretch
    /// nothing.
    pub rigid_channels: usize,
    /// Its weights sampler played as [`Report::playback`] is (clips that share a sampler
    /// share the figures); `None` without such a channel.
    pub playback: Option<PlaybackReport>,
}

/// How close a book's consecutive leaves come as its clips play: the distance from each
/// leaf's mid-surface (halfway between its faces) to the next one's, negative where a leaf
/// has passed through the other. Leaves lying on each other are a paper's thickness apart.
#[derive(Clone, Debug, Serialize)]
#[non_exhaustive]
pub struct LeafGap {
    /// The closest approach, metres, in any clip measured.
    pub closest: f64,
    /// The clip it occurs in.
    pub clip: String,
    /// When, seconds into the clip.
    pub time: f64,
    /// The two leaves' nodes.
    pub leaves: [String; 2],
    /// The paper's thickness the book states, metres.
    pub paper: Option<f64>,
    /// Clips that move leaves.
    pub moving_clips: usize,
    /// Of those, the clips measured (all of them, or that many evenly spread).
    pub measured_clips: usize,
    /// Instants measured in all: every key of each clip and halfway between each two.
    pub instants: usize,
    /// Each measured clip's closest approach.
    pub clips: Vec<ClipGap>,
}

/// One clip's closest approach of two consecutive leaves.
#[derive(Clone, Debug, Serialize)]
#[non_exhaustive]
pub struct ClipGap {
    /// The clip's name.
    pub name: String,
    /// Metres, as [`LeafGap::closest`].
    pub closest: f64,
    /// Seconds into the clip.
    pub time: f64,
    /// The two leaves' nodes.
    pub leaves: [String; 2],
}

/// The playback figures a pagecurl file states.
#[derive(Clone, Copy, Debug, Serialize)]
#[non_exhaustive]
pub struct ClaimedPlayback {
    /// The paper's largest relative edge change.
    pub stretch: Option<f64>,
    /// The largest distance from the exact turn, in page heights.
    pub position: Option<f64>,
    /// The bound the keys were placed for, if they were.
    pub max_error: Option<f64>,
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

impl Report {
    /// The report of `path`, a file of `kind` read as `source` with `triangles` triangles,
    /// that found nothing else: no normals, animation or curl parameters, and no frames
    /// measured yet. A reader sets what it found on it, and [`Report::measured`] adds the
    /// frames.
    pub(super) fn new(
        path: &Path,
        kind: FileKind,
        source: String,
        triangles: usize,
        notes: Vec<String>,
    ) -> Report {
        Report {
            file: path.display().to_string(),
            kind,
            source,
            up_axis: "Y",
            frames: 0,
            vertices: 0,
            triangles,
            edges: 0,
            skipped_edges: 0,
            has_normals: false,
            target_normals: None,
            time_unit: None,
            animation: None,
            playback: None,
            clips: Vec::new(),
            leaf_gap: None,
            curl: None,
            per_frame: Vec::new(),
            worst: measure::worst(&[]),
            notes,
        }
    }

    /// The report with `frames` measured, and curl parameters attached to frames
    /// `first_curl_frame..` (one per entry of `curl_frames`). `reference_only` drops the first
    /// frame from the list after it has served as the reference of the edge errors (a glTF
    /// base shape the animation never shows by itself).
    pub(super) fn measured(
        self,
        frames: measure::Frames,
        first_curl_frame: usize,
        curl_frames: &[FrameCurl],
        reference_only: bool,
    ) -> Report {
        let vertices = frames.vertices();
        let edges = frames.unique_edges();
        let skipped_edges = frames.skipped_edges();
        let mut per_frame = frames.finish();
        if reference_only && per_frame.len() > 1 {
            per_frame.remove(0);
            for (i, f) in per_frame.iter_mut().enumerate() {
                f.index = i;
            }
        }
        for (frame, curl) in per_frame.iter_mut().skip(first_curl_frame).zip(curl_frames) {
            frame.curl = Some(*curl);
        }
        Report {
            frames: per_frame.len(),
            vertices,
            edges,
            skipped_edges,
            worst: measure::worst(&per_frame),
            per_frame,
            ..self
        }
    }
}
