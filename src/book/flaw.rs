//! Deliberate mistakes in a book's geometry, for the test suite's checks that must be seen to
//! fail. Public only with the `test-hooks` feature, which the integration tests turn on.

use super::Book;

/// A deliberate mistake in the book's geometry, for tests that must see the checks fail.
#[doc(hidden)]
#[cfg_attr(not(feature = "test-hooks"), allow(dead_code))]
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Flaw {
    /// The axle this far (metres) below where it belongs, the leaves' offsets kept: each leaf
    /// still starts on its stack but lands that far too low, twice over.
    AxleDrop(f64),
    /// The spine's width (the gap between the stacks' binding edges) times this factor:
    /// below 0 the stacks overlap at the gutter.
    Gutter(f64),
    /// The riffle's leaves all start at once (no spacing): each leaf and the one under it
    /// turn together a paper apart along the pivot's axis, closer than that where they
    /// slope.
    RiffleTogether,
}

impl Book {
    /// The mistake the book is built with, if any: none without the `test-hooks` feature.
    pub(super) fn flaw(&self) -> Option<Flaw> {
        #[cfg(feature = "test-hooks")]
        return self.flaw;
        #[cfg(not(feature = "test-hooks"))]
        None
    }
}
