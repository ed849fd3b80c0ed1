//! Everything that shapes an export, in one struct with public fields and defaults.
//!
//! The stages below take the plain values they need ([`Page`], [`Turn`], [`Placement`]);
//! only the entry points ([`crate::export()`], [`crate::preview`]) take [`Options`] whole.

use crate::Result;
use crate::mesh::{self, Direction, MeshLayout, Orientation, Placement};
use crate::page::{Grid, Page, PageSize};
use crate::sample::Animation;
use crate::turn::Turn;

/// How playback blends between sampled frames.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub enum Interpolation {
    /// Blend linearly between neighbouring frames (glTF `LINEAR`).
    #[default]
    Linear,
    /// Hold each frame until the next (glTF `STEP`).
    Step,
}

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
    /// Frames sampled, both ends included; see [`crate::limits::FRAMES`]. Default: 31.
    pub frames: usize,
    /// Playback rate; frame k plays at k / fps seconds. See [`crate::limits::FPS`]. Default: 30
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
    /// single-sided faces. See [`crate::limits::THICKNESS_M`]. Default: [`DEFAULT_THICKNESS_M`],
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

    /// How these options place the page: orientation, direction and thickness.
    #[must_use]
    pub fn placement(&self) -> Placement {
        Placement {
            orientation: self.orientation,
            direction: self.direction,
            thickness: self.thickness,
        }
    }

    /// The exported mesh these options describe (see [`MeshLayout`]).
    #[must_use]
    pub fn layout(&self, animation: &Animation) -> MeshLayout {
        MeshLayout::new(*animation.page(), self.placement())
    }
}
