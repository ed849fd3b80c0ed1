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
//! 3. [`Animation`]: the turn sampled at N frames, validated ([`sample`]).
//! 4. An exporter streams the frames to disk ([`mod@export`]).
//!
//! ```no_run
//! let summary = pagecurl::export("page.glb", &pagecurl::Options::default())?;
//! println!("{} frames, paper edge error {:.1e}", summary.frames, summary.metrics.max_edge_error);
//! # Ok::<(), pagecurl::Error>(())
//! ```
//!
//! The maths lives in [`curl`] (exact, `f64`) and [`kernel`] (per frame, `f32`).
#![deny(missing_docs)]

pub mod curl;
pub mod drag;
mod error;
pub mod export;
pub mod input;
pub mod inspect;
pub mod kernel;
pub mod keying;
pub mod limits;
pub mod mesh;
pub mod page;
pub mod playback;
pub mod preview;
pub mod sample;
pub mod turn;

pub use crate::curl::CurlParams;
pub use crate::error::{Error, Result};
pub use crate::export::{
    Control, Format, Interpolation, Orientation, Summary, export, export_with, write_glb,
};
pub use crate::mesh::Direction;
pub use crate::page::{Grid, PAPERS, Page, PageSize, Paper};
pub use crate::sample::{Animation, FrameMetrics};
pub use crate::turn::Turn;

/// The default page thickness in metres: 0.1 mm, common 80 g/m² office and book paper.
pub const DEFAULT_THICKNESS_M: f64 = 1e-4;

/// Everything that shapes an export. Override single fields with
/// `Options { frames: 61, ..Default::default() }`.
#[derive(Clone, Debug, PartialEq)]
pub struct Options {
    /// Page size in metres. Default: 0.108 × 0.175 (a mass-market paperback).
    pub size: PageSize,
    /// Quads across × along the page. Default: 24 × 36.
    pub grid: Grid,
    /// Frames sampled, both ends included; see [`limits::FRAMES`]. Default: 31.
    pub frames: usize,
    /// Playback rate; frame k plays at k / fps seconds. See [`limits::FPS`]. Default: 30
    /// (so the default turn lasts one second).
    pub fps: f64,
    /// How the animation blends between frames. Default: [`Interpolation::Linear`].
    pub interpolation: Interpolation,
    /// Where the book lies in the output's coordinates. Default: [`Orientation::Flat`].
    pub orientation: Orientation,
    /// The turn's curves. Default: [`Turn::Default`].
    pub turn: Turn,
    /// The book's reading direction. Default: [`Direction::Ltr`].
    pub direction: Direction,
    /// Play the turn backwards: turning back a page. Default: false.
    pub reverse: bool,
    /// Page thickness in metres: the page is a thin closed solid, its two faces offset
    /// ±h/2 from the mid-surface and joined by a rim, so it renders right in every renderer
    /// (culling or not, ray traced or not). 0 gives the bare sheet: two coincident
    /// single-sided faces. See [`limits::THICKNESS_M`]. Default: [`DEFAULT_THICKNESS_M`],
    /// 0.1 mm.
    pub thickness: f64,
    /// An image (PNG or JPEG) printed on the front: embedded in a `.glb`, copied beside a
    /// `.gltf` or an OBJ sequence. Its top-left is the page's top-left as the front is read.
    /// Default: none (plain paper).
    pub front_image: Option<std::path::PathBuf>,
    /// An image printed on the back, read after the turn. Default: none (plain paper).
    pub back_image: Option<std::path::PathBuf>,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            size: PageSize::default(),
            grid: Grid::default(),
            frames: 31,
            fps: 30.0,
            interpolation: Interpolation::default(),
            orientation: Orientation::default(),
            turn: Turn::default(),
            direction: Direction::default(),
            reverse: false,
            thickness: DEFAULT_THICKNESS_M,
            front_image: None,
            back_image: None,
        }
    }
}

impl Options {
    /// Validates the options and samples the turn they describe.
    pub fn animation(&self) -> Result<Animation> {
        let page = Page::new(self.size, self.grid)?;
        let animation = Animation::new(page, &self.turn, self.frames, self.fps, self.reverse)?;
        let times = animation.frames().iter().map(|f| f.t);
        mesh::check_thickness(&self.turn, page.size(), times, self.thickness)?;
        Ok(animation)
    }

    /// The exported mesh these options describe (see [`mesh`]).
    #[must_use]
    pub fn layout(&self, animation: &Animation) -> mesh::MeshLayout {
        mesh::MeshLayout::new(
            *animation.page(),
            self.orientation,
            self.direction,
            self.thickness,
        )
    }
}
