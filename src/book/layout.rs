//! Where everything of a book lies: the leaves on their stacks, the axle they turn about, the
//! boards and the spine.
//!
//! All in the book's page frame: x across the book (the leaves' binding edges at x = ±g/2,
//! the spine between them), y along the spine (the pages from y = 0 to H), z up from the
//! surface the book lies on. A left-to-right book is described here; a right-to-left one is
//! its mirror image (x → −x), which [`Layout::mirror`] applies.
//!
//! The model (see [`super`] for why): every leaf turns about one axle, the line x = 0,
//! z = c along the spine at half the text block's height, c = t + N h / 2 (t the board's
//! thickness, N leaves of thickness h). Leaf i's mid-surface keeps its place relative to the
//! axle, the offset (g/2, a_i) with a_i = ((N + 1)/2 − i) h, and turns with the page's own
//! rotation ρ about it: at ρ = 0 it lies on the right-hand stack at height c + a_i =
//! t + (N − i + ½) h, at ρ = π on the left-hand one at c − a_i = t + (i − ½) h. So every leaf
//! lands exactly on the leaves turned before it, and the stacks' heights follow the leaves;
//! the rotation is the same for every leaf, and only the fixed offset differs.

use crate::page::PageSize;
use glam::DVec3;

/// A box in the book's page frame: `lo` to `hi` on each axis.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Block {
    pub(crate) lo: DVec3,
    pub(crate) hi: DVec3,
}

impl Block {
    /// The signed distance from `p` to this box: negative inside (how deep), positive
    /// outside (how far).
    pub(crate) fn signed_distance(&self, p: DVec3) -> f64 {
        let centre = 0.5 * (self.lo + self.hi);
        let half = 0.5 * (self.hi - self.lo);
        let q = (p - centre).abs() - half;
        q.max(DVec3::ZERO).length() + q.max_element().min(0.0)
    }

    /// Whether this box holds anything (a stack of no leaves does not).
    pub(crate) fn is_empty(&self) -> bool {
        (self.hi - self.lo).min_element() <= 0.0
    }
}

/// The dimensions of a book, and where its parts lie.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Layout {
    /// Leaves in the text block.
    pub(crate) leaves: usize,
    /// The page's size.
    pub(crate) page: PageSize,
    /// The paper's thickness h, metres.
    pub(crate) paper: f64,
    /// The boards' (and spine's) thickness t, metres; 0 without covers.
    pub(crate) board: f64,
    /// How far the boards reach past the pages at the head, the tail and the fore-edge.
    pub(crate) margin: f64,
    /// The spine's width g: the gap between the two stacks' binding edges, N h.
    pub(crate) gap: f64,
    /// The axle's height c.
    pub(crate) axle: f64,
    /// Whether the book has covers (and a spine).
    pub(crate) covers: bool,
    /// Added to every leaf's offset from the axle: 0 but in a deliberately wrong book.
    pub(crate) lift: f64,
}

impl Layout {
    /// The layout of `leaves` leaves of `paper` thickness on a page of `page`, with boards of
    /// `board` thickness reaching `margin` past the pages (no covers when `board` is 0).
    pub(crate) fn new(leaves: usize, page: PageSize, paper: f64, board: f64, margin: f64) -> Layout {
        let block = leaves as f64 * paper;
        Layout {
            leaves,
            page,
            paper,
            board,
            margin,
            gap: block,
            axle: board + 0.5 * block,
            covers: board > 0.0,
            lift: 0.0,
        }
    }

    /// Leaf i's (1-based) offset a_i from the axle, along the leaf's normal at rest.
    pub(crate) fn offset(&self, leaf: usize) -> f64 {
        ((self.leaves as f64 + 1.0) / 2.0 - leaf as f64) * self.paper + self.lift
    }

    /// Where leaf i's mid-surface binding edge sits relative to the axle, in the leaf's own
    /// turning frame: (g/2, 0, a_i).
    pub(crate) fn binding(&self, leaf: usize) -> DVec3 {
        DVec3::new(0.5 * self.gap, 0.0, self.offset(leaf))
    }

    /// The axle's point at y = 0.
    pub(crate) fn axle_point(&self) -> DVec3 {
        DVec3::new(0.0, 0.0, self.axle)
    }

    /// The height of leaf i's mid-surface lying on the right (`right`) or the left.
    #[cfg(test)]
    pub(crate) fn rest_height(&self, leaf: usize, right: bool) -> f64 {
        if right {
            self.axle + self.offset(leaf)
        } else {
            self.axle - self.offset(leaf)
        }
    }

    /// The right-hand stack of leaves `from..=leaves` (none when `from` is past the last).
    pub(crate) fn right_stack(&self, from: usize) -> Block {
        let count = (self.leaves + 1).saturating_sub(from.max(1)) as f64;
        let x = 0.5 * self.gap;
        Block {
            lo: DVec3::new(x, 0.0, self.board),
            hi: DVec3::new(
                x + self.page.width,
                self.page.height,
                self.board + count * self.paper,
            ),
        }
    }

    /// The left-hand stack of leaves `1..=to`.
    pub(crate) fn left_stack(&self, to: usize) -> Block {
        let count = to.min(self.leaves) as f64;
        let x = -0.5 * self.gap;
        Block {
            lo: DVec3::new(x - self.page.width, 0.0, self.board),
            hi: DVec3::new(x, self.page.height, self.board + count * self.paper),
        }
    }

    /// A board's width (binding edge to fore-edge) and height.
    pub(crate) fn board_size(&self) -> (f64, f64) {
        (
            self.page.width + self.margin,
            self.page.height + 2.0 * self.margin,
        )
    }

    /// The boards and the spine of the book lying open: the back board under the right-hand
    /// stack, the spine between the stacks, the front board under the left-hand stack.
    pub(crate) fn boards_open(&self) -> Vec<Block> {
        if !self.covers {
            return Vec::new();
        }
        let (w, h) = self.board_size();
        let (g, t, m) = (0.5 * self.gap, self.board, self.margin);
        vec![
            Block {
                lo: DVec3::new(g, -m, 0.0),
                hi: DVec3::new(g + w, h - m, t),
            },
            Block {
                lo: DVec3::new(-g, -m, 0.0),
                hi: DVec3::new(g, h - m, t),
            },
            Block {
                lo: DVec3::new(-g - w, -m, 0.0),
                hi: DVec3::new(-g, h - m, t),
            },
        ]
    }

    /// The hinge the spine turns about when the book closes: the back board's binding edge,
    /// on its upper face.
    pub(crate) fn spine_hinge(&self) -> DVec3 {
        DVec3::new(0.5 * self.gap, 0.0, self.board)
    }

    /// The front board's hinge relative to the spine's: the spine's other edge.
    pub(crate) fn cover_hinge(&self) -> DVec3 {
        DVec3::new(-self.gap, 0.0, 0.0)
    }

    /// `p` mirrored for a right-to-left book (`sign` −1), as it is for a left-to-right one
    /// (`sign` 1).
    pub(crate) fn mirror(p: DVec3, sign: f64) -> DVec3 {
        DVec3::new(sign * p.x, p.y, p.z)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn layout(leaves: usize) -> Layout {
        Layout::new(leaves, PageSize::default(), 1e-4, 2e-3, 3e-3)
    }

    #[test]
    fn a_leaf_turned_over_the_axle_lands_on_the_leaves_turned_before_it() {
        let l = layout(7);
        for i in 1..=7 {
            let right = l.rest_height(i, true);
            let left = l.rest_height(i, false);
            // On the right it lies on leaves i+1..N, on the left on leaves 1..i-1.
            assert!((right - (l.right_stack(i + 1).hi.z + 0.5e-4)).abs() < 1e-12);
            assert!((left - (l.left_stack(i - 1).hi.z + 0.5e-4)).abs() < 1e-12);
            // Turning by π about the axle maps one to the other.
            assert!((right + left - 2.0 * l.axle).abs() < 1e-12);
        }
        assert!(l.right_stack(8).is_empty() && l.left_stack(0).is_empty());
    }

    #[test]
    fn signed_distance_is_negative_inside_and_the_distance_outside() {
        let b = Block {
            lo: DVec3::ZERO,
            hi: DVec3::ONE,
        };
        assert!((b.signed_distance(DVec3::splat(0.5)) + 0.5).abs() < 1e-12);
        assert!((b.signed_distance(DVec3::new(0.5, 0.5, 1.25)) - 0.25).abs() < 1e-12);
        assert!((b.signed_distance(DVec3::new(2.0, 2.0, 0.5)) - 2f64.sqrt()).abs() < 1e-12);
    }
}
