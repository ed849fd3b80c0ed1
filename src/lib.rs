//! Page-turn animations for 3D books, exported as real assets.
//!
//! A page curls around an imaginary cone while it rotates about the binding, as described by
//! Hong, Card and Chen in "Turning Pages of 3D Electronic Books". The cone is developable, so
//! the curl never stretches the paper. This crate computes that motion exactly, samples it at
//! N instants and writes it as an animated glTF 2.0 asset (one morph target per frame) or as
//! an OBJ sequence.
//!
//! The pipeline reads as its stages:
//!
//! 1. [`Page`]: a two-sided grid of quads over W × H metres ([`page`]).
//! 2. [`Turn`]: the curves θ(t), Ay(t), ρ(t) and the rules they keep ([`turn`]).
//! 3. [`Animation`]: the turn sampled at N frames, validated.
//! 4. [`MeshLayout`]: the exported mesh, placed as [`Placement`] says (orientation,
//!    reading direction, thickness).
//! 5. A writer streams the frames to disk ([`export()`], in the [`Format`] the path names),
//!    driven by [`Options`].
//!
//! ```no_run
//! let summary = pagecurl::export("page.glb", &pagecurl::Options::default())?;
//! println!("{} frames, paper edge error {:.1e}", summary.frames, summary.metrics.max_edge_error);
//! # Ok::<(), pagecurl::Error>(())
//! ```
//!
//! The maths lives in [`curl`] (exact, `f64`) and [`kernel`] (per frame, `f32`).
#![deny(missing_docs)]

pub mod book;
pub mod curl;
pub mod drag;
mod error;
mod export;
mod format;
pub mod input;
pub mod inspect;
pub mod kernel;
pub mod keying;
pub mod limits;
mod mesh;
mod options;
pub mod page;
pub mod playback;
pub mod preview;
mod sample;
#[cfg(feature = "shader")]
pub mod shader;
mod surface;
pub mod turn;

pub use crate::book::{
    Book, BookSummary, Cover, CoverImages, Pages, export_book, export_book_with, write_book_glb,
};
pub use crate::curl::CurlParams;
pub use crate::error::{Error, Result};
#[doc(hidden)]
pub use crate::export::{CommitStep, Durable, inject_commit_fault, trace_durability};
pub use crate::export::{Control, Summary, export, export_with, write_glb};
pub use crate::format::Format;
pub use crate::mesh::{Direction, MeshLayout, MeshSize, Orientation, Part, Placement};
pub use crate::options::{DEFAULT_THICKNESS_M, Interpolation, Keys, Options};
pub use crate::page::{Grid, PAPERS, Page, PageSize, Paper};
pub use crate::sample::{Animation, FrameBuf, FrameInfo, FrameMetrics};
pub use crate::turn::Turn;
