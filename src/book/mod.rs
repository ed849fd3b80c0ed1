//! The whole book in one glTF asset: leaves stacked on both sides of the spine, covers and a
//! spine, and every turn a clip of its own, with the motion stored once for every leaf.
//!
//! ```no_run
//! let book = pagecurl::Book { pages: pagecurl::Pages::Plain(300), ..Default::default() };
//! let summary = pagecurl::export_book("book.glb", &book)?;
//! println!("{} leaves, {} clips, {} bytes", summary.leaves, summary.clips.len(), summary.bytes);
//! # Ok::<(), pagecurl::Error>(())
//! ```
//!
//! # The model
//!
//! Page 1 is the front of leaf 1, page 2 its back, and so on; an odd count leaves the last
//! back blank. The leaves lie in two stacks either side of the spine, each leaf flat on the
//! one below it, with the paper's thickness between them. A turn is the page's own turn (the
//! same curves as [`crate::export()`], the same keyframe files) about an **axle**: a line
//! along the spine at half the text block's height. Every leaf keeps a fixed offset from the
//! axle (its place in the block), so a leaf lying at height c + a on the right-hand stack
//! lands at c − a on the left-hand one, exactly on the leaves turned before it, whichever
//! leaf it is: every leaf turns alike, and the stacks' heights follow the leaves. The
//! leaves' binding edges stand one above the other at the stacks' inner faces, which are a
//! spine's width apart (the text block's thickness); the spine lies flat between them, under
//! the gutter, and joins the boards. (Leaves are hinged on their place in the block, like a
//! lay-flat binding, rather than bent into a gutter: a bend that differs from leaf to leaf
//! would need a copy of the motion for each.) The rotation about the axle is rigid, and a
//! turning leaf stays above the plane through its binding edge (the turn's own rule), whose
//! height never drops below the lower of the leaf's two places on the stacks: so the leaf
//! never passes through the other leaves, the boards or the spine. This is checked on every
//! book before it is written, and a book for which it fails is refused.
//!
//! The covers (hard boards, or soft card the pages' size) hinge on the spine: closing, the
//! front board turns a quarter about the spine's edge and the spine a quarter about the back
//! board's binding edge, both one way only, which keeps both clear of the text block.
//!
//! # The asset
//!
//! - Scene `book scene`, its root node `book` (not one name for both: Godot would rename the
//!   node `book 2`); node `leaf_0001` … (the pivot on the axle, rotated by the turn) each with
//!   a child `sheet_0001` … offset to the leaf's place, whose children `sheet_0001 front`,
//!   `sheet_0001 back` and `sheet_0001 rim` show the leaf's parts, a mesh of one primitive
//!   each (three.js binds a clip's weights by the names of a mesh's primitives, which a mesh
//!   shared by several nodes repeats); `back cover`, `spine hinge` with `spine` and `front
//!   cover hinge` with `front cover`.
//! - One set of accessors for every leaf: base shape, UVs, triangles and morph targets (the
//!   curl at each key). Plain parts share one mesh for every leaf; a printed side has a mesh
//!   of its own that only names its material.
//! - Clips: `turn_0001` turns leaf 1 from its start to the other stack, `back_0001` turns it
//!   back; `open` and `close` for the cover; with [`Book::riffle`], `riffle`, in which that
//!   many leaves from the spread the book rests at turn one after another. Each leaf's clips
//!   drive its pivot's rotation and its parts' morph weights, all from one pair of samplers'
//!   outputs (the riffle's own times aside).
//! - The book rests at the spread [`Book::open_at`] names. A clip plays from the spread it
//!   belongs to: `turn_0005` from the spread where leaves 1 to 4 lie turned; played in order
//!   and held at their ends (three.js `clampWhenFinished`), the clips read the book through.
//! - The names are the format's (`format/names.rs`), which the inspector reads too.
//! - With [`Book::compress`], every buffer view but the images is compressed
//!   (`EXT_meshopt_compression`), and the book's figures and checks are its decoded leaf's.
//!
//! # The stages
//!
//! As a page's export: the plan (`plan.rs`) checks the book and computes what it holds,
//! refusing a book too large for its format or the memory budget before any work, from its
//! counts, with the checks that play it (`clearance.rs`) and, compressed, the leaf as stored
//! (`packed.rs`); the scene (`scene/`) makes it a glTF asset on the glTF layer
//! (`src/gltf/`), whose writer puts the files in place.

mod boards;
mod clearance;
mod file;
mod flaw;
mod layout;
mod motion;
mod packed;
mod pages;
mod picture;
mod plan;
mod scene;

pub use file::{BookFile, is_book_file, read_book_file};
#[cfg(feature = "test-hooks")]
pub use flaw::Flaw;
#[cfg(not(feature = "test-hooks"))]
use flaw::Flaw;
pub use pages::{images_and_folders, images_in, natural_order};
pub use picture::{BookPicture, draw_book, picture_book, picture_book_with};

use crate::files::Control;
use crate::files::images::Image;
use crate::files::names::Input;
use crate::format::Format;
use crate::gltf::write::{Companions, write_files};
use crate::model::frame::FrameMetrics;
use crate::model::mesh::{Direction, Orientation};
use crate::options::Interpolation;
use crate::page::{Grid, PageSize};
use crate::playback::PlaybackError;
use crate::turn::Turn;
use crate::{Error, Opt, Result};
use plan::Plan;
use std::path::{Path, PathBuf};

/// The pages of a book.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Pages {
    /// This many plain leaves (twice as many blank pages).
    Plain(usize),
    /// One image (PNG or JPEG) a page, page 1 first: the front of leaf 1, then its back, and
    /// so on; an odd count leaves the last leaf's back blank. See [`images_in`] for a folder.
    Images(Vec<PathBuf>),
}

impl Pages {
    /// The leaves these pages make.
    #[must_use]
    pub fn leaves(&self) -> usize {
        match self {
            Pages::Plain(n) => *n,
            Pages::Images(images) => images.len().div_ceil(2),
        }
    }
}

/// The covers of a book.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[non_exhaustive]
pub enum Cover {
    /// Hard boards, [`Book::margin`] larger than the pages at the head, tail and fore-edge,
    /// and a spine of the same board between them. Default.
    #[default]
    Hard,
    /// Soft covers: card the pages' size, moved as boards are (they do not curl), with a
    /// spine of the same card.
    Soft,
    /// No covers and no spine: the text block alone.
    None,
}

impl Cover {
    /// The name `--cover` takes: `hard`, `soft` or `none`.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Cover::Hard => "hard",
            Cover::Soft => "soft",
            Cover::None => "none",
        }
    }

    /// The board's thickness when [`Book::board_thickness`] does not say: 2 mm for hard
    /// boards, 0.3 mm for soft card, 0 without covers.
    #[must_use]
    pub fn default_thickness(self) -> f64 {
        match self {
            Cover::Hard => 2e-3,
            Cover::Soft => 3e-4,
            Cover::None => 0.0,
        }
    }

    /// How far the covers reach past the pages when [`Book::margin`] does not say: 3 mm
    /// for hard boards, none for soft ones.
    #[must_use]
    pub fn default_margin(self) -> f64 {
        match self {
            Cover::Hard => 3e-3,
            Cover::Soft | Cover::None => 0.0,
        }
    }
}

/// Images printed on the covers (PNG or JPEG); each reads the right way round as that side
/// is seen: the front cover with the spine on its left (for a left-to-right book), the
/// inside covers as the pages beside them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CoverImages {
    /// The outside of the front cover. Default: none (plain board).
    pub front: Option<PathBuf>,
    /// The inside of the front cover, beside page 1. Default: none.
    pub inside_front: Option<PathBuf>,
    /// The inside of the back cover, beside the last page. Default: none.
    pub inside_back: Option<PathBuf>,
    /// The outside of the back cover. Default: none.
    pub back: Option<PathBuf>,
}

impl CoverImages {
    pub(crate) fn named(&self) -> [(&'static str, Option<&Path>); 4] {
        [
            ("front cover", self.front.as_deref()),
            ("inside front cover", self.inside_front.as_deref()),
            ("inside back cover", self.inside_back.as_deref()),
            ("back cover", self.back.as_deref()),
        ]
    }
}

/// Everything that shapes a book. Override single fields with
/// `Book { pages: Pages::Plain(300), ..Default::default() }`.
#[derive(Clone, Debug, PartialEq)]
pub struct Book {
    /// The pages. Default: [`Pages::Plain`] of 20 leaves. See [`limits::BOOK_LEAVES`](crate::limits::BOOK_LEAVES).
    pub pages: Pages,
    /// The covers. Default: [`Cover::Hard`].
    pub cover: Cover,
    /// The boards' thickness in metres, the spine's too. Default: `None`,
    /// [`Cover::default_thickness`]. See [`limits::BOARD_M`](crate::limits::BOARD_M).
    pub board_thickness: Option<f64>,
    /// How far the boards reach past the pages, metres. Default: `None`,
    /// [`Cover::default_margin`]. See [`limits::MARGIN_M`](crate::limits::MARGIN_M).
    pub margin: Option<f64>,
    /// Images printed on the covers. Default: none.
    pub cover_images: CoverImages,
    /// The page the book lies open at (1-based): the spread that shows it. Default: 1, the
    /// first spread (the front cover open, page 1 on top of the stack it starts on).
    pub open_at: usize,
    /// Page size in metres. Default: 0.108 × 0.175 (a paperback).
    pub size: PageSize,
    /// Quads across × along every leaf. Default: 24 × 36.
    pub grid: Grid,
    /// The paper's thickness in metres: the leaves stack by it. Default: 0.1 mm. See
    /// [`limits::THICKNESS_M`](crate::limits::THICKNESS_M); 0 (a bare sheet) is refused, as such leaves cannot stack.
    pub thickness: f64,
    /// The turn's curves, the same for every leaf. Default: [`Turn::Default`].
    pub turn: Turn,
    /// The reading direction: right to left mirrors the whole book. Default: [`Direction::Ltr`].
    pub direction: Direction,
    /// Where the book lies. Default: [`Orientation::Flat`].
    pub orientation: Orientation,
    /// Every clip's length in seconds (a riffle of N leaves lasts 1 + (N − 1)/8 times as
    /// long). Default: 1. See [`limits::DURATION_S`](crate::limits::DURATION_S).
    pub duration: f64,
    /// The playback bound the leaf's keys are placed for (as [`crate::Keys::Fit`]).
    /// Default: `None`, 1e-3 (or just above a coarse grid's chord error).
    pub max_error: Option<f64>,
    /// The most morph targets the leaf's keys may take. Default: 240.
    pub max_targets: usize,
    /// Leaves a `riffle` clip flips through, as a reader does: from the spread the book lies
    /// open at, this many leaves of the stack they start on each turn as `turn_` clips do,
    /// each [`RIFFLE_SPACING`] of [`Book::duration`] after the one before. Default: 0, no
    /// riffle clip; else 2 to [`limits::RIFFLE_LEAVES`](crate::limits::RIFFLE_LEAVES)' end, and no more than the leaves
    /// left on that stack.
    pub riffle: usize,
    /// Compress the asset (`EXT_meshopt_compression`, which the file then requires), as
    /// [`crate::Options::compress`] compresses a page: the leaf's positions and normals
    /// rounded to fixed steps (its positions to 2^-22 m at most, so that no leaf comes
    /// closer to another than the book's checks allow), every buffer view but the images
    /// through meshoptimizer's codecs. Read by three.js, Babylon.js and glTFast (with its
    /// meshopt package), not by Blender 3.4 or Godot. The figures the summary and the
    /// file's extras state are the compressed file's, as decoded. Default: false.
    pub compress: bool,
    /// How every clip's samplers blend the keys (the curl's weights, the leaves' and the
    /// covers' rotations), which the keys are placed for and the book is played by in its
    /// checks: [`Interpolation::Linear`] (glTF `LINEAR`: weights blended straight, rotations
    /// by slerp), which every importer tried plays as written, or [`Interpolation::Cubic`]
    /// (`CUBICSPLINE`), which takes fewer keys but which Godot 3, Blender's own importer
    /// and assimp play wrong; [`Interpolation::Step`] is refused (a leaf would jump from key
    /// to key). Default: `Linear`.
    pub interpolation: Interpolation,
    /// A deliberate mistake, for the test suite (the `test-hooks` feature).
    #[cfg(feature = "test-hooks")]
    #[doc(hidden)]
    pub flaw: Option<Flaw>,
}

impl Default for Book {
    fn default() -> Self {
        Book {
            pages: Pages::Plain(20),
            cover: Cover::default(),
            board_thickness: None,
            margin: None,
            cover_images: CoverImages::default(),
            open_at: 1,
            size: PageSize::default(),
            grid: Grid::default(),
            thickness: crate::DEFAULT_THICKNESS_M,
            turn: Turn::default(),
            direction: Direction::default(),
            orientation: Orientation::default(),
            duration: 1.0,
            max_error: None,
            max_targets: 240,
            riffle: 0,
            compress: false,
            interpolation: Interpolation::Linear,
            #[cfg(feature = "test-hooks")]
            flaw: None,
        }
    }
}

/// What a book export wrote.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub struct BookSummary {
    /// The format written.
    pub format: Format,
    /// Leaves in the text block.
    pub leaves: usize,
    /// Pages (twice the leaves).
    pub pages: usize,
    /// Every clip's name, in the file's order: `turn_0001`, `back_0001`, …, `open`, `close`
    /// (with covers), `riffle` (with one).
    pub clips: Vec<String>,
    /// Keys of the leaf's curl (its first and last are the flat page).
    pub keys: usize,
    /// Morph targets, stored once for every leaf.
    pub targets: usize,
    /// Vertices of one leaf.
    pub vertices: usize,
    /// Bytes written, all files together.
    pub bytes: u64,
    /// The files written.
    pub files: Vec<PathBuf>,
    /// The leaf's keyframes at their worst: paper and face edge errors.
    pub metrics: FrameMetrics,
    /// What playback of a turn shows against the exact motion, at its worst over the leaves.
    pub playback: PlaybackError,
    /// The largest error of a leaf's angle about the axle in playback, radians.
    pub angle_error: f64,
    /// How deep any leaf goes into another leaf, a stack, a board or the spine over the
    /// turns checked, metres: 0 (they may touch, as a leaf lying on the stack does).
    pub overlap: f64,
    /// With a riffle clip, the closest approach of two of its leaves' mid-surfaces, metres:
    /// the paper's thickness at least (as they lie on each other).
    pub riffle_gap: Option<f64>,
}

/// The time between two leaves of a riffle starting their turns, as a share of
/// [`Book::duration`].
pub const RIFFLE_SPACING: f64 = 0.125;

/// Penetration deeper than this (metres) is a crossing: well above `f32` rounding of
/// positions a metre from the origin, far below the thinnest paper.
pub(crate) const OVERLAP_TOLERANCE_M: f64 = 1e-6;

impl Book {
    /// The files the book reads (its pages' and covers' images, its keyframe file), with what
    /// each is read as: no output may take their place.
    pub(crate) fn inputs(&self) -> Vec<Input> {
        let pages = match &self.pages {
            Pages::Images(paths) => paths.as_slice(),
            Pages::Plain(_) => &[],
        };
        let pages =
            (pages.iter().enumerate()).map(|(k, p)| Input::new(p, format!("the image of page {}", k + 1)));
        let covers = (self.cover_images.named().into_iter())
            .filter_map(|(name, path)| Some(Input::new(path?, format!("the {name} image"))));
        let turn = self.turn.file().map(|f| Input::new(f, "the keyframe file"));
        pages.chain(covers).chain(turn).collect()
    }
}

/// Exports `book` to `path`: a `.glb`, or a `.gltf` with its `.bin` and image copies beside
/// it. Nothing is written if the book is invalid, and a failure part-way leaves any earlier
/// file of the same name as it was.
pub fn export_book(path: impl AsRef<Path>, book: &Book) -> Result<BookSummary> {
    export_book_with(path, book, &Control::default())
}

/// [`export_book`] with cancellation (progress is not reported: a book takes about a second).
pub fn export_book_with(path: impl AsRef<Path>, book: &Book, control: &Control) -> Result<BookSummary> {
    let path = path.as_ref();
    let format = Format::from_path(path)?;
    if !matches!(format, Format::Glb | Format::Gltf) {
        return Err(Error::option(
            Opt::Output,
            format!(
                "a book is written as glTF: use a .glb or .gltf extension (got .{})",
                format.name()
            ),
        ));
    }
    crate::files::names::check_output_name(path, format)?;
    crate::files::names::check_destination_dir(path)?;
    let companions = Companions::of(path, format);
    let inputs = book.inputs();
    let images_read = |pages: &[Option<Image>], covers: &[Option<Image>; 4], leaves: usize| {
        let copies = (companions.as_ref())
            .map_or_else(Vec::new, |c| scene::copy_names(book, leaves, pages, covers, c));
        let files = crate::gltf::write::destinations(path, format, &copies);
        crate::files::names::check_outputs(path, &files, &inputs)
    };
    let plan = book.plan_to_write(&images_read, control.cancel)?;
    control.check().map_err(|e| crate::files::io_error(path, e))?;
    let scene = scene::build(&plan, companions.as_ref());
    let (bytes, files) = write_files(path, format, &scene.json, &scene, &scene.copies, control)?;
    Ok(plan.summary(format, bytes, files))
}

/// Writes `book` as a `.glb` into `writer` (no files involved; [`BookSummary::files`] is
/// empty).
pub fn write_book_glb(writer: &mut impl std::io::Write, book: &Book) -> Result<BookSummary> {
    let plan = book.plan_to_write(&|_, _, _| Ok(()), None)?;
    let scene = scene::build(&plan, None);
    let bytes = crate::gltf::write::write_glb(writer, &scene.json, &scene, &Control::default())?;
    Ok(plan.summary(Format::Glb, bytes, Vec::new()))
}
