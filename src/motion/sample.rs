//! A turn sampled at N instants: the frames an exporter writes, and how good they are.
//!
//! Frame k (0-based) is at turn time t = k / (N − 1) (1 − k / (N − 1) played backwards) and
//! playback time k / fps. Frames are
//! computed on demand into a reusable [`FrameBuf`], so exporters can stream any number of
//! them in constant memory.

use crate::curl::CurlParams;
use crate::kernel::FrameKernel;
use crate::model::frame::{FrameBuf, FrameMetrics, measure};
use crate::page::Page;
use crate::turn::{self, Turn};
use crate::{Error, Opt, Result, limits};
use glam::{Vec2, Vec3};

/// Frames of more vertices than this are computed on several threads, in chunks of this many.
const PARALLEL_CHUNK: usize = 1 << 14;

/// One sampled instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameInfo {
    /// 0-based frame number.
    pub index: usize,
    /// Turn time t ∈ [0, 1] (falling from 1 to 0 in a reversed animation).
    pub t: f64,
    /// Playback time in seconds: index / fps.
    pub time: f64,
    /// The curl and rotation at t.
    pub params: CurlParams,
}

/// A validated turn of a page, sampled at a fixed number of frames.
#[derive(Clone, Debug)]
pub struct Animation {
    page: Page,
    /// The rate of evenly spaced frames; none for keys placed where the turn needs them.
    fps: Option<f64>,
    /// The playback bound the keys were placed for, if they were.
    bound: Option<f64>,
    frames: Vec<FrameInfo>,
    rest: Vec<Vec2>,
}

impl Animation {
    /// Samples `turn` on `page` at `frames` instants (both ends included) played at `fps`;
    /// backwards (from t = 1 to t = 0: turning back a page) if `reverse`.
    ///
    /// Checks `frames` and `fps` against [`limits`], and the turn against the rules of
    /// [`crate::turn`] on its whole curves ([`turn::check`]) and at every frame.
    pub fn new(page: Page, turn: &Turn, frames: usize, fps: f64, reverse: bool) -> Result<Animation> {
        check_sampling(frames, fps)?;
        let last = (frames - 1) as f64;
        let instants = (0..frames).map(|index| {
            let t = if reverse {
                (last - index as f64) / last
            } else {
                index as f64 / last
            };
            (t, index as f64 / fps)
        });
        Animation::at(page, turn, instants, Some(fps))
    }

    /// Samples `turn` on `page` at the playback fractions `keys` (strictly increasing, from 0
    /// to 1: frame k plays at `keys[k] × duration` seconds); backwards if `reverse`. Checks
    /// the turn as [`Animation::new`] does.
    ///
    /// # Panics
    /// If `keys` are fewer than two or do not increase.
    pub fn keyed(page: Page, turn: &Turn, keys: &[f64], duration: f64, reverse: bool) -> Result<Animation> {
        assert!(
            keys.len() >= 2 && keys.windows(2).all(|w| w[0] < w[1]),
            "keys increase"
        );
        let instants = keys
            .iter()
            .map(|&u| (if reverse { 1.0 - u } else { u }, u * duration));
        Animation::at(page, turn, instants, None)
    }

    /// Samples `turn` at `(turn time, playback time)` instants and checks it.
    fn at(
        page: Page,
        turn: &Turn,
        instants: impl Iterator<Item = (f64, f64)>,
        fps: Option<f64>,
    ) -> Result<Animation> {
        let frames: Vec<FrameInfo> = instants
            .enumerate()
            .map(|(index, (t, time))| FrameInfo {
                index,
                t,
                time,
                params: turn.params(t, page.size()),
            })
            .collect();
        turn::check(turn, &page)?;
        turn::check_at(turn, &page, frames.iter().map(|f| f.t))?;
        check_finite(&page, &frames)?;
        let rest = page.rest_points().iter().map(|p| p.as_vec2()).collect();
        Ok(Animation {
            page,
            fps,
            bound: None,
            frames,
            rest,
        })
    }

    /// The page.
    #[must_use]
    pub fn page(&self) -> &Page {
        &self.page
    }

    /// Playback rate in frames per second of evenly spaced frames; none for keys placed
    /// where the turn needs them.
    #[must_use]
    pub fn fps(&self) -> Option<f64> {
        self.fps
    }

    /// The bound on playback error (relative edge change and page heights) the keys were
    /// placed for ([`crate::keying`]); none for evenly spaced frames.
    #[must_use]
    pub fn bound(&self) -> Option<f64> {
        self.bound
    }

    /// Records the bound the keys were placed for.
    pub(crate) fn placed_for(mut self, bound: f64) -> Animation {
        self.bound = Some(bound);
        self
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
        let kernel = FrameKernel::new(self.frames[k].params);
        if n <= PARALLEL_CHUNK {
            kernel.deform_all(&self.rest, &mut out.positions, &mut out.normals);
        } else {
            // Big pages: split the frame itself across threads (the kernel's results do not
            // depend on the split).
            use rayon::prelude::*;
            self.rest
                .par_chunks(PARALLEL_CHUNK)
                .zip(out.positions.par_chunks_mut(PARALLEL_CHUNK))
                .zip(out.normals.par_chunks_mut(PARALLEL_CHUNK))
                .for_each(|((p, pos), nrm)| kernel.deform_all(p, pos, nrm));
        }
    }

    /// Frame `k`, freshly allocated. See [`Animation::sample_into`].
    #[must_use]
    pub fn sample(&self, k: usize) -> FrameBuf {
        let mut out = FrameBuf::default();
        self.sample_into(k, &mut out);
        out
    }

    /// The metrics of frame `k` as computed in `frame` (see `measure`).
    #[must_use]
    pub fn measure(&self, k: usize, frame: &FrameBuf) -> FrameMetrics {
        measure(&self.page, &frame.positions, self.frames[k].params)
    }
}

/// Refuses frames that the `f32` kernel cannot compute: every frame's four page corners, the
/// points farthest from the apex and most wrapped, must come out finite. The rules and the
/// range of a keyframe's apex keep the parameters within what the kernel computes, so this is
/// a guard that no value a file would hold is NaN or infinite, not a rule a turn can break.
fn check_finite(page: &Page, frames: &[FrameInfo]) -> Result<()> {
    let size = page.size();
    let corners = [
        (0.0, 0.0),
        (size.width, 0.0),
        (0.0, size.height),
        (size.width, size.height),
    ];
    let corner_vertices = [
        page.index(0, 0),
        page.index(page.grid().cols, 0),
        page.index(0, page.grid().rows),
        page.index(page.grid().cols, page.grid().rows),
    ];
    for f in frames {
        let kernel = FrameKernel::new(f.params);
        for (k, (x, y)) in corners.into_iter().enumerate() {
            let (position, normal) = kernel.deform(Vec2::new(x as f32, y as f32));
            if !(position.is_finite() && normal.is_finite()) {
                return Err(Error::Turn(turn::TurnViolation {
                    rule: turn::Rule::NotFinite,
                    t: f.t,
                    params: f.params,
                    vertex: Some(corner_vertices[k] as usize),
                    value: f64::NAN,
                }));
            }
        }
    }
    Ok(())
}

/// Checks a frame count and playback rate against [`limits`].
pub fn check_sampling(frames: usize, fps: f64) -> Result<()> {
    if !limits::FRAMES.contains(&frames) {
        return Err(Error::invalid(
            Opt::Frames,
            frames,
            limits::describe_range(&limits::FRAMES, ""),
        ));
    }
    if !(fps.is_finite() && limits::FPS.contains(&fps)) {
        return Err(Error::invalid(
            Opt::Fps,
            limits::short_number(fps),
            limits::describe_range(&limits::FPS, ""),
        ));
    }
    Ok(())
}

/// Measures one frame's positions (grid vertex order, page frame) against the rest page.
///
#[cfg(test)]
mod tests {
    use super::*;
    use crate::page::{Grid, PageSize};
    use crate::turn::{DefaultTurn, Rule};

    #[test]
    fn frames_the_kernel_cannot_compute_are_refused() {
        // Knobs far outside their documented ranges: an apex 1e300 page heights away is a
        // finite f64 but overflows the kernel's f32, and every rule still holds.
        let knobs = DefaultTurn {
            apex_far: 1e300,
            apex_near: 1e300,
            ..DefaultTurn::default()
        };
        let page = Page::new(PageSize::default(), Grid { cols: 4, rows: 6 }).unwrap();
        let turn = Turn::Custom(knobs);
        turn::check(&turn, &page).unwrap();
        match Animation::new(page, &turn, 5, 30.0, false) {
            Err(Error::Turn(v)) => assert_eq!(v.rule, Rule::NotFinite, "{v}"),
            other => panic!("expected a refusal, got {other:?}"),
        }
        // Within the ranges, the same page is fine.
        Animation::new(page, &Turn::Default, 5, 30.0, false).unwrap();
    }
}
