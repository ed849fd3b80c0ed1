//! How much memory an export needs (a page's frames, streamed; a book, held whole), and how
//! many frames it may hold at once, within [`limits::MEMORY_BUDGET`].
//!
//! An export holds two kinds of memory. Some it holds throughout: the mesh's triangles, the
//! rest page, the base frame of a glTF, OBJ text that every frame shares, the curl
//! parameters of every frame. The rest it holds per frame in flight: the frame's sample and
//! what is written of it. Frames go in batches (see [`super::stream`]): while one batch is
//! written the next is computed, so two batches are in flight at once. The batch is as long
//! as the threads can use, but never longer than what is left of the budget allows, so the
//! memory an export takes does not grow with the number of cores beyond the budget, nor with
//! the number of frames beyond their metadata. When two frames do not fit, frames are
//! computed and written one at a time; when not even one fits, the export is refused before
//! any work is done.
//!
//! The figures are upper bounds, computed from the counts of vertices and triangles alone.

use crate::limits;
use crate::model::mesh::MeshSize;

/// Memory one batch of frames should take, when the budget leaves room: batches much larger
/// than this gain nothing.
const BATCH_BYTES: u64 = 8 << 20;

/// What the program takes whatever it exports: code, thread stacks, allocator slack.
const BASELINE: u64 = 24 << 20;

/// Lines of OBJ text formatted as one piece when a frame is too large to format whole.
pub(crate) const CHUNK_LINES: usize = 1 << 14;

/// Memory for the pieces of OBJ text in flight when frames are formatted piece by piece.
pub(crate) const CHUNK_MEMORY: u64 = 32 << 20;

/// OBJ text shared by every frame (`vt` and `f` lines) is built once and kept when it takes
/// at most this much, and formatted again for every frame otherwise.
pub(crate) const SHARED_TEXT_MAX: u64 = limits::MEMORY_BUDGET / 8;

/// A frame's `v` and `vn` lines are formatted whole, on one thread, when they take at most
/// this much, and piece by piece on every thread otherwise.
pub(crate) const WHOLE_FRAME_MAX: u64 = 8 << 20;

/// Upper bounds on the bytes of OBJ text, as [`super::obj`] writes it: a shortest-form `f32`
/// takes at most 15 characters ("-1.23456789e-38"), 16 with its separator.
pub(crate) mod obj_text {
    /// One `v` or `vn` line.
    pub(crate) const POSITION_LINE: u64 = 2 + 3 * 16;
    /// One `vt` line.
    pub(crate) const UV_LINE: u64 = 3 + 2 * 16;
    /// One `f` line of a mesh with `vertices` vertices (`f a/a/a b/b/b c/c/c`).
    pub(crate) fn face_line(vertices: usize) -> u64 {
        let digits = vertices.to_string().len() as u64;
        2 + 3 * (3 * digits + 3)
    }
}

/// The memory an export needs: `fixed` bytes throughout, and `per_frame` bytes for each frame
/// in flight.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Needs {
    pub(crate) fixed: u64,
    pub(crate) per_frame: u64,
}

/// How frames are batched.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Plan {
    /// Frames computed at once.
    pub(crate) batch: usize,
    /// Whether the next batch is computed while the last is written (two batches in
    /// flight), or only after (one).
    pub(crate) overlap: bool,
    /// The most memory this plan takes.
    pub(crate) bytes: u64,
}

impl Needs {
    /// What every export holds, whatever its format: the rest page (8 bytes a grid vertex),
    /// the triangles (12 bytes each, half as much again while they are built), the frames'
    /// parameters and metrics (about 128 bytes a frame), the images.
    pub(crate) fn common(size: &MeshSize, frames: usize, image_bytes: u64) -> Needs {
        Needs {
            fixed: BASELINE
                + 8 * size.grid_vertices as u64
                + 18 * size.triangles as u64
                + 128 * frames as u64
                + image_bytes,
            per_frame: 0,
        }
    }

    /// These needs with `fixed` and `per_frame` more.
    #[must_use]
    pub(crate) fn plus(self, fixed: u64, per_frame: u64) -> Needs {
        Needs {
            fixed: self.fixed + fixed,
            per_frame: self.per_frame + per_frame,
        }
    }

    /// The least memory an export with these needs can run in: one frame in flight.
    pub(crate) fn least(&self) -> u64 {
        self.fixed + self.per_frame
    }

    /// The batches for `threads` threads within `budget` bytes, or `None` if not even one
    /// frame fits.
    pub(crate) fn plan(&self, threads: usize, budget: u64) -> Option<Plan> {
        let per_frame = self.per_frame.max(1);
        let room = budget.checked_sub(self.fixed)?;
        let threads = threads.max(1) as u64;
        // One frame per thread at least, to keep every thread busy, up to eight per thread
        // where frames are small; then as many as two batches in the budget allow.
        let wanted = (BATCH_BYTES / per_frame).clamp(threads, 8 * threads);
        let fits = room / (2 * per_frame);
        if fits >= 1 {
            let batch = wanted.min(fits);
            return Some(Plan {
                batch: batch as usize,
                overlap: true,
                bytes: self.fixed + 2 * batch * per_frame,
            });
        }
        (room >= per_frame).then_some(Plan {
            batch: 1,
            overlap: false,
            bytes: self.fixed + per_frame,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MIB: u64 = 1 << 20;

    #[test]
    fn batches_grow_with_threads_only_as_far_as_the_budget_allows() {
        let needs = Needs {
            fixed: 100 * MIB,
            per_frame: 75 * MIB,
        };
        let budget = 1024 * MIB;
        let two = needs.plan(2, budget).unwrap();
        let many = needs.plan(16, budget).unwrap();
        let more = needs.plan(256, budget).unwrap();
        assert_eq!((two.batch, two.overlap), (2, true));
        assert!(many.batch > two.batch && many.bytes <= budget, "{many:?}");
        assert_eq!(many, more, "beyond the budget, more threads change nothing");
    }

    #[test]
    fn small_frames_go_eight_a_thread_and_large_ones_one_at_a_time() {
        let small = Needs {
            fixed: MIB,
            per_frame: 100_000,
        };
        assert_eq!(small.plan(4, 1 << 30).unwrap().batch, 32);
        let large = Needs {
            fixed: 500 * MIB,
            per_frame: 300 * MIB,
        };
        let plan = large.plan(16, 1 << 30).unwrap();
        assert_eq!((plan.batch, plan.overlap), (1, false));
        assert!(plan.bytes <= 1 << 30);
    }

    #[test]
    fn what_does_not_fit_has_no_plan() {
        let needs = Needs {
            fixed: 900 * MIB,
            per_frame: 200 * MIB,
        };
        assert_eq!(needs.plan(1, 1 << 30), None);
        assert!(needs.least() > 1 << 30);
        assert_eq!(
            Needs {
                fixed: 2 << 30,
                per_frame: 1
            }
            .plan(1, 1 << 30),
            None
        );
    }
}
