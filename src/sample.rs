//! A turn sampled at N instants: the frames an exporter writes, and how good they are.
//!
//! Frame k (0-based) is at turn time t = k / (N − 1) and playback time k / fps. Frames are
//! computed on demand into a reusable [`FrameBuf`], so exporters can stream any number of
//! them in constant memory.

use crate::curl::{self, CurlParams};
use crate::kernel::FrameKernel;
use crate::page::Page;
use crate::turn::{self, Turn};
use crate::{Error, Result, limits};
use glam::{DVec2, Vec2, Vec3};

/// Extra instants, evenly spread over [0, 1], at which a turn is checked beyond the sampled
/// frames, so that a turn is valid between frames too.
const CHECK_SAMPLES: usize = 1024;

/// One sampled instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameInfo {
    /// 0-based frame number.
    pub index: usize,
    /// Turn time t ∈ [0, 1].
    pub t: f64,
    /// Playback time in seconds: index / fps.
    pub time: f64,
    /// The curl and rotation at t.
    pub params: CurlParams,
}

/// Positions and front normals of one side's grid vertices at one instant, page frame.
#[derive(Clone, Debug, Default)]
pub struct FrameBuf {
    /// Deformed positions, in grid vertex order (see [`crate::page`]).
    pub positions: Vec<Vec3>,
    /// Unit normals of the front side; the back's are their negatives.
    pub normals: Vec<Vec3>,
}

/// How far one frame is from a perfect, unstretched page above the book.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameMetrics {
    /// The largest relative change of any triangle edge's length from its rest length.
    pub max_edge_error: f64,
    /// The lowest height z' of any vertex above the book plane, in metres (negative: below).
    pub min_height: f64,
    /// The largest wrap angle β of any point, in radians (π: half way round the cone).
    pub max_wrap: f64,
}

impl FrameMetrics {
    /// The worst of two sets of metrics.
    #[must_use]
    pub fn worst(self, other: FrameMetrics) -> FrameMetrics {
        FrameMetrics {
            max_edge_error: self.max_edge_error.max(other.max_edge_error),
            min_height: self.min_height.min(other.min_height),
            max_wrap: self.max_wrap.max(other.max_wrap),
        }
    }
}

/// A validated turn of a page, sampled at a fixed number of frames.
#[derive(Clone, Debug)]
pub struct Animation {
    page: Page,
    fps: f64,
    frames: Vec<FrameInfo>,
    rest: Vec<Vec2>,
    rest_exact: Vec<DVec2>,
}

impl Animation {
    /// Samples `turn` on `page` at `frames` instants (both ends included) played at `fps`.
    ///
    /// Checks `frames` and `fps` against [`limits`] and the turn against the rules of
    /// [`crate::turn`] at every frame and at [`CHECK_SAMPLES`] instants between.
    pub fn new(page: Page, turn: &Turn, frames: usize, fps: f64) -> Result<Animation> {
        check_sampling(frames, fps)?;
        let last = (frames - 1) as f64;
        let frames: Vec<FrameInfo> = (0..frames)
            .map(|index| {
                let t = index as f64 / last;
                FrameInfo {
                    index,
                    t,
                    time: index as f64 / fps,
                    params: turn.params(t, page.size()),
                }
            })
            .collect();
        let dense = (0..CHECK_SAMPLES).map(|k| k as f64 / (CHECK_SAMPLES - 1) as f64);
        turn::check(turn, &page, frames.iter().map(|f| f.t).chain(dense))?;
        let rest_exact = page.rest_points();
        let rest = rest_exact.iter().map(|p| p.as_vec2()).collect();
        Ok(Animation {
            page,
            fps,
            frames,
            rest,
            rest_exact,
        })
    }

    /// The page.
    #[must_use]
    pub fn page(&self) -> &Page {
        &self.page
    }

    /// Playback rate in frames per second.
    #[must_use]
    pub fn fps(&self) -> f64 {
        self.fps
    }

    /// The sampled instants, in order.
    #[must_use]
    pub fn frames(&self) -> &[FrameInfo] {
        &self.frames
    }

    /// Rest positions of the grid vertices (page frame, `f32`).
    #[must_use]
    pub fn rest_points(&self) -> &[Vec2] {
        &self.rest
    }

    /// Computes frame `k` into `out`, reusing its allocations.
    ///
    /// # Panics
    /// If `k` is not a frame index.
    pub fn sample_into(&self, k: usize, out: &mut FrameBuf) {
        let n = self.rest.len();
        out.positions.resize(n, Vec3::ZERO);
        out.normals.resize(n, Vec3::ZERO);
        FrameKernel::new(self.frames[k].params).deform_all(&self.rest, &mut out.positions, &mut out.normals);
    }

    /// Frame `k`, freshly allocated. See [`Animation::sample_into`].
    #[must_use]
    pub fn sample(&self, k: usize) -> FrameBuf {
        let mut out = FrameBuf::default();
        self.sample_into(k, &mut out);
        out
    }

    /// The metrics of frame `k` as computed in `frame` (see [`measure`]).
    #[must_use]
    pub fn measure(&self, k: usize, frame: &FrameBuf) -> FrameMetrics {
        measure(
            &self.page,
            &self.rest_exact,
            &frame.positions,
            self.frames[k].params,
        )
    }
}

/// Checks a frame count and playback rate against [`limits`].
pub fn check_sampling(frames: usize, fps: f64) -> Result<()> {
    if !limits::FRAMES.contains(&frames) {
        return Err(Error::invalid(
            "frames",
            frames,
            limits::describe_range(&limits::FRAMES, ""),
        ));
    }
    if !(fps.is_finite() && limits::FPS.contains(&fps)) {
        return Err(Error::invalid(
            "fps",
            fps,
            limits::describe_range(&limits::FPS, ""),
        ));
    }
    Ok(())
}

/// Measures one frame's positions (grid vertex order, page frame) against the rest page
/// (`rest`, as [`Page::rest_points`] gives it).
///
/// Edge errors compare every unique triangle edge with its exact rest length; the wrap angle
/// is the exact one for `params` at the lower outer corner, where it is largest.
#[must_use]
pub fn measure(page: &Page, rest: &[DVec2], positions: &[Vec3], params: CurlParams) -> FrameMetrics {
    let max_edge_error = page
        .edges()
        .map(|(a, b)| {
            let (a, b) = (a as usize, b as usize);
            let rest_len = rest[a].distance(rest[b]);
            let len = positions[a].as_dvec3().distance(positions[b].as_dvec3());
            (len - rest_len).abs() / rest_len
        })
        .fold(0.0, f64::max);
    let min_height = positions
        .iter()
        .map(|p| f64::from(p.z))
        .fold(f64::INFINITY, f64::min);
    let size = page.size();
    let max_wrap = curl::wrap_angle(DVec2::new(size.width, 0.0), params.theta, params.apex_y);
    FrameMetrics {
        max_edge_error,
        min_height,
        max_wrap,
    }
}
