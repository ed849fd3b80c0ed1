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
//!
//! What people give as text is read here too, so that every program reads it alike: a
//! count, rate and length of frames become a [`Timing`]; option values parse through
//! [`values`] and [`std::str::FromStr`]; a book file becomes a [`Book`]
//! ([`book::read_book_file`]). Errors name the option they are about by [`Opt`], and a
//! program shows them in its own words with [`Error::named`].
#![deny(missing_docs)]

// The layers, from the bottom: the model (the curl and the page), the motion (the turn
// sampled, keyed and played), the files (reading, staging, names, images), the formats both
// writers and inspector agree on, the glTF layer every glTF asset is written through; then
// the assets written from them (export, book, preview, shader) and the inspector, which
// reads files independently of the writers.
pub mod book;
mod error;
mod export;
mod files;
mod format;
mod gltf;
pub mod inspect;
pub mod limits;
mod model;
mod motion;
mod options;
pub mod preview;
#[cfg(feature = "shader")]
pub mod shader;

pub use crate::files::input;
pub use crate::model::{curl, kernel, page, turn};
pub use crate::motion::{drag, keying, playback};
pub use crate::options::values;

pub use crate::book::{
    Book, BookSummary, Cover, CoverImages, Pages, export_book, export_book_with, write_book_glb,
};
pub use crate::curl::CurlParams;
pub use crate::error::{BookFileError, Error, ParseError, Result};
#[doc(hidden)]
pub use crate::export::{Summary, export, export_with, write_glb};
pub use crate::files::Control;
/// Fault injection and tracing of the commit of an export's files, for the test suite's
/// rollback and durability tests (the `test-hooks` feature; not part of the library's
/// interface).
#[cfg(feature = "test-hooks")]
#[doc(hidden)]
pub use crate::files::staging::{CommitStep, Durable, inject_commit_fault, trace_durability};
pub use crate::format::Format;
pub use crate::model::frame::{FrameBuf, FrameMetrics};
pub use crate::model::mesh::{Direction, MeshLayout, MeshSize, Orientation, Part, Placement};
pub use crate::motion::sample::{Animation, FrameInfo};
pub use crate::options::opt::{Message, Names, Opt};
pub use crate::options::{DEFAULT_THICKNESS_M, Interpolation, Keys, Options, Targets, Timing};
pub use crate::page::{Grid, PAPERS, Page, PageSize, Paper};
pub use crate::turn::Turn;
