//! What every writer shares: the exported mesh frame by frame, and the curl parameters stored
//! beside it.

use crate::Options;
use crate::mesh::MeshLayout;
use crate::sample::{Animation, FrameBuf, FrameMetrics};
use glam::Vec3;
use serde::Serialize;

/// The frames of one export: the animation, sampled and laid out as the exported mesh.
pub(crate) struct Source<'a> {
    pub(crate) animation: &'a Animation,
    pub(crate) options: &'a Options,
    pub(crate) layout: MeshLayout,
}

/// One thread's working space for [`Source::frame`] (the default holds only the sample, for
/// [`Source::frame_with`]).
#[derive(Default)]
pub(crate) struct Scratch {
    /// The frame's sample, page frame.
    pub(crate) frame: FrameBuf,
    /// The frame's vertex positions, output coordinates.
    pub(crate) positions: Vec<Vec3>,
    /// The frame's vertex normals, output coordinates.
    pub(crate) normals: Vec<Vec3>,
}

impl<'a> Source<'a> {
    pub(crate) fn new(animation: &'a Animation, options: &'a Options) -> Source<'a> {
        Source {
            animation,
            options,
            layout: options.layout(animation),
        }
    }

    pub(crate) fn frames(&self) -> usize {
        self.animation.frames().len()
    }

    pub(crate) fn scratch(&self) -> Scratch {
        let n = self.layout.vertex_count();
        Scratch {
            frame: FrameBuf::default(),
            positions: vec![Vec3::ZERO; n],
            normals: vec![Vec3::ZERO; n],
        }
    }

    /// Computes frame `k` of the exported mesh into `s`; returns its metrics, with the
    /// lowest height taken over the exported vertices (both faces of a thick page).
    pub(crate) fn frame(&self, k: usize, s: &mut Scratch) -> FrameMetrics {
        let (positions, normals) = (&mut s.positions, &mut s.normals);
        self.frame_with(k, &mut s.frame, |i, p, n| {
            positions[i] = p;
            normals[i] = n;
        })
    }

    /// [`Source::frame`], handing each exported vertex (index, position, normal) to `emit`
    /// instead of storing it; `frame` is working space.
    pub(crate) fn frame_with(
        &self,
        k: usize,
        frame: &mut FrameBuf,
        emit: impl FnMut(usize, Vec3, Vec3),
    ) -> FrameMetrics {
        let lowest = self.geometry_with(k, frame, emit);
        let mut metrics = self.animation.measure(k, frame);
        metrics.min_height = f64::from(lowest);
        metrics.max_face_edge_error = self
            .layout
            .face_edge_error(frame)
            .unwrap_or(metrics.max_edge_error);
        metrics
    }

    /// [`Source::frame_with`] without the metrics, for a second pass over frames already
    /// measured; returns the lowest height.
    pub(crate) fn geometry_with(
        &self,
        k: usize,
        frame: &mut FrameBuf,
        emit: impl FnMut(usize, Vec3, Vec3),
    ) -> f32 {
        self.animation.sample_into(k, frame);
        self.layout.fill_with(frame, emit)
    }
}

/// Per-frame curl parameters and metrics, as stored in `mesh.extras.pagecurl` (glTF) and in
/// the sidecar JSON of OBJ sequences and point caches. Columns, one entry per frame.
#[derive(Serialize)]
pub(crate) struct Metadata {
    /// Layout version of this block.
    version: u32,
    page: PageInfo,
    turn: String,
    orientation: &'static str,
    direction: &'static str,
    reverse: bool,
    fps: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    files: Option<Vec<String>>,
    frames: FrameColumns,
}

#[derive(Serialize)]
struct PageInfo {
    width: f64,
    height: f64,
    thickness: f64,
    cols: u32,
    rows: u32,
}

#[derive(Serialize, Default)]
struct FrameColumns {
    time: Vec<f64>,
    t: Vec<f64>,
    theta: Vec<f64>,
    apex_y: Vec<f64>,
    rotation: Vec<f64>,
    max_edge_error: Vec<f64>,
    min_height: Vec<f64>,
}

impl Metadata {
    pub(crate) fn new(source: &Source, metrics: &[FrameMetrics], files: Option<Vec<String>>) -> Metadata {
        let page = source.animation.page();
        let mut frames = FrameColumns::default();
        for (f, m) in source.animation.frames().iter().zip(metrics) {
            frames.time.push(f.time);
            frames.t.push(f.t);
            frames.theta.push(f.params.theta);
            frames.apex_y.push(f.params.apex_y);
            frames.rotation.push(f.params.rotation);
            frames.max_edge_error.push(m.max_edge_error);
            frames.min_height.push(m.min_height);
        }
        let options = source.options;
        Metadata {
            version: 1,
            page: PageInfo {
                width: page.size().width,
                height: page.size().height,
                thickness: options.thickness,
                cols: page.grid().cols,
                rows: page.grid().rows,
            },
            turn: options.turn.label(),
            orientation: options.orientation.name(),
            direction: options.direction.name(),
            reverse: options.reverse,
            fps: source.animation.fps(),
            files,
            frames,
        }
    }
}
