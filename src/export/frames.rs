//! What every writer shares: the exported mesh frame by frame, and the curl parameters stored
//! beside it.

use crate::format::sidecar::{self, Columns, Lenient, PageBlock, PlaybackBlock, Sidecar, column};
use crate::model::frame::{FrameBuf, FrameMetrics};
use crate::model::mesh::MeshLayout;
use crate::motion::sample::Animation;
use crate::options::Options;
use crate::playback::PlaybackError;
use glam::Vec3;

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

/// The sidecar of an export of `source`'s frames with their `metrics`: the block stored in
/// `mesh.extras.pagecurl` (glTF) and in the sidecar JSON of OBJ sequences and point caches
/// (with their `files`).
pub(crate) fn sidecar(
    source: &Source,
    metrics: &[FrameMetrics],
    files: Option<Vec<String>>,
    playback: Option<&PlaybackError>,
) -> Sidecar {
    let page = source.animation.page();
    let frames = source.animation.frames();
    let options = source.options;
    Sidecar {
        version: sidecar::VERSION.into(),
        page: PageBlock {
            width: page.size().width.into(),
            height: page.size().height.into(),
            thickness: options.thickness.into(),
            cols: u64::from(page.grid().cols).into(),
            rows: u64::from(page.grid().rows).into(),
        }
        .into(),
        turn: options.turn.label().into(),
        orientation: options.orientation.name().to_owned().into(),
        direction: options.direction.name().to_owned().into(),
        reverse: options.reverse.into(),
        fps: Lenient(source.animation.fps()),
        files: Lenient(files.map(|f| f.into_iter().map(Lenient::from).collect())),
        frames: Columns {
            time: column(frames.iter().map(|f| f.time)),
            t: column(frames.iter().map(|f| f.t)),
            theta: column(frames.iter().map(|f| f.params.theta)),
            apex_y: column(frames.iter().map(|f| f.params.apex_y)),
            rotation: column(frames.iter().map(|f| f.params.rotation)),
            max_edge_error: column(metrics.iter().map(|m| m.max_edge_error)),
            min_height: column(metrics.iter().map(|m| m.min_height)),
        }
        .into(),
        playback: Lenient(playback.map(|p| PlaybackBlock {
            interpolation: options.interpolation.gltf_name().to_owned().into(),
            max_error: Lenient(source.animation.bound()),
            rate_hz: crate::playback::rate_hz(options.duration()).into(),
            stretch: p.stretch.into(),
            position: p.position.into(),
            stretch_at: p.stretch_at.into(),
            position_at: p.position_at.into(),
        })),
    }
}
