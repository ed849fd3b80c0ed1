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
//! - Scene `book`; node `leaf_0001` … (the pivot on the axle, rotated by the turn) each with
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

mod file;
mod flaw;
mod gltf;
mod layout;
mod motion;
mod pages;
mod picture;

pub use file::{BookFile, is_book_file, read_book_file};
#[cfg(feature = "test-hooks")]
pub use flaw::Flaw;
#[cfg(not(feature = "test-hooks"))]
use flaw::Flaw;
pub use pages::{images_and_folders, images_in, natural_order};
pub use picture::{BookPicture, draw_book, picture_book};

use crate::files::Control;
use crate::files::images::{self, Image};
use crate::format::Format;
use crate::keying::{self, Bound};
use crate::model::frame::{FrameBuf, FrameMetrics};
use crate::model::mesh::{self, Direction, MeshLayout, Orientation, Part, Placement};
use crate::motion::sample::Animation;
use crate::options::opt::message;
use crate::page::{Grid, Page, PageSize};
use crate::playback::{Blend, PlaybackError};
use crate::turn::Turn;
use crate::{Error, Opt, Result, limits};
use glam::{DVec3, Vec2, Vec3};
use layout::{Block, Layout};
use motion::{Spin, SpinKeys};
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
    /// The pages. Default: [`Pages::Plain`] of 20 leaves. See [`limits::BOOK_LEAVES`].
    pub pages: Pages,
    /// The covers. Default: [`Cover::Hard`].
    pub cover: Cover,
    /// The boards' thickness in metres, the spine's too. Default: `None`,
    /// [`Cover::default_thickness`]. See [`limits::BOARD_M`].
    pub board_thickness: Option<f64>,
    /// How far the boards reach past the pages, metres. Default: `None`,
    /// [`Cover::default_margin`]. See [`limits::MARGIN_M`].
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
    /// [`limits::THICKNESS_M`]; 0 (a bare sheet) is refused, as such leaves cannot stack.
    pub thickness: f64,
    /// The turn's curves, the same for every leaf. Default: [`Turn::Default`].
    pub turn: Turn,
    /// The reading direction: right to left mirrors the whole book. Default: [`Direction::Ltr`].
    pub direction: Direction,
    /// Where the book lies. Default: [`Orientation::Flat`].
    pub orientation: Orientation,
    /// Every clip's length in seconds (a riffle of N leaves lasts 1 + (N − 1)/8 times as
    /// long). Default: 1. See [`limits::DURATION_S`].
    pub duration: f64,
    /// The playback bound the leaf's keys are placed for (as [`crate::Keys::Fit`]).
    /// Default: `None`, 1e-3 (or just above a coarse grid's chord error).
    pub max_error: Option<f64>,
    /// The most morph targets the leaf's keys may take. Default: 240.
    pub max_targets: usize,
    /// Leaves a `riffle` clip flips through, as a reader does: from the spread the book lies
    /// open at, this many leaves of the stack they start on each turn as `turn_` clips do,
    /// each [`RIFFLE_SPACING`] of [`Book::duration`] after the one before. Default: 0, no
    /// riffle clip; else 2 to [`limits::RIFFLE_LEAVES`]' end, and no more than the leaves
    /// left on that stack.
    pub riffle: usize,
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

/// A book, checked and computed: what the writer writes.
pub(crate) struct Plan<'a> {
    pub(crate) book: &'a Book,
    pub(crate) layout: Layout,
    /// +1 left to right, −1 right to left.
    pub(crate) sign: f64,
    pub(crate) spin: Spin,
    /// The leaf's mesh.
    pub(crate) mesh: MeshLayout,
    /// The curl's key times, turn time 0 to 1.
    pub(crate) keys: Vec<f64>,
    /// Each key's positions and normals, output coordinates, leaf mesh frame.
    pub(crate) shapes: Vec<(Vec<Vec3>, Vec<Vec3>)>,
    /// The rotation keys of a forward turn: evenly spaced, as many as keep the angle within a
    /// small share of the bound (their times serve the turn back too).
    pub(crate) spin_keys: SpinKeys,
    /// Leaves turned at rest.
    pub(crate) turned: usize,
    /// The pages' images, page 1 first (`None`: plain).
    pub(crate) page_images: Vec<Option<Image>>,
    /// The covers' images, in [`CoverImages`]' order.
    pub(crate) cover_images: [Option<Image>; 4],
    pub(crate) metrics: FrameMetrics,
    pub(crate) playback: PlaybackError,
    pub(crate) angle_error: f64,
    pub(crate) overlap: f64,
    /// The riffle's closest approach of two of its leaves' mid-surfaces, metres.
    pub(crate) riffle_gap: Option<f64>,
}

/// Checks a value against a range of metres, naming the option.
fn check_length(option: Opt, value: f64, range: &std::ops::RangeInclusive<f64>) -> Result<()> {
    if value.is_finite() && range.contains(&value) {
        return Ok(());
    }
    Err(Error::invalid(
        option,
        format!("{} mm", limits::short_number(value * 1e3)),
        format!(
            "{} to {} mm",
            limits::short_number(range.start() * 1e3),
            limits::short_number(range.end() * 1e3)
        ),
    ))
}

impl Book {
    /// Leaves turned at rest: those before the spread [`Book::open_at`] shows.
    fn turned(&self) -> usize {
        self.open_at / 2
    }

    /// The checks that need no work: counts, ranges and combinations.
    fn check_options(&self) -> Result<(Page, Layout)> {
        let leaves = self.pages.leaves();
        if !limits::BOOK_LEAVES.contains(&leaves) {
            let (option, got) = match &self.pages {
                Pages::Plain(n) => (Opt::Pages, format!("{n}")),
                Pages::Images(images) => (Opt::Pages, format!("{} images, {leaves} leaves", images.len())),
            };
            return Err(Error::invalid(
                option,
                got,
                limits::describe_range(&limits::BOOK_LEAVES, "leaves"),
            ));
        }
        let pages = 2 * leaves;
        if self.open_at == 0 || self.open_at > pages {
            let message = if self.open_at == 0 {
                format!("pages are numbered from 1: give 1 to {pages}")
            } else {
                format!(
                    "page {} is beyond the last page: the book has {pages} pages ({leaves} leaves); give 1 to {pages}",
                    self.open_at
                )
            };
            return Err(Error::option(Opt::OpenAt, message));
        }
        if self.riffle > 0 {
            let left = leaves - self.turned();
            let most = left.min(*limits::RIFFLE_LEAVES.end());
            if !limits::RIFFLE_LEAVES.contains(&self.riffle) || self.riffle > left {
                return Err(Error::option(
                    Opt::Riffle,
                    if left < 2 {
                        format!(
                            "a riffle flips 2 leaves at least, and the stack it starts on at page {} holds {left}: open the book at an earlier page",
                            self.open_at
                        )
                    } else {
                        format!(
                            "must be 0 (no riffle) or 2 to {most} leaves{} (got {})",
                            if left < *limits::RIFFLE_LEAVES.end() {
                                format!(
                                    ", the leaves left on the stack it starts on at page {}",
                                    self.open_at
                                )
                            } else {
                                String::new()
                            },
                            self.riffle
                        )
                    },
                ));
            }
        }
        if self.thickness == 0.0 {
            return Err(Error::option(
                Opt::Thickness,
                format!(
                    "a book's leaves stack by the paper's thickness, so it cannot be 0: give {} to {} mm (0.1 mm is common paper)",
                    limits::THICKNESS_MIN_M * 1e3,
                    limits::THICKNESS_M.end() * 1e3
                ),
            ));
        }
        let page = Page::new(self.size, self.grid)?;
        // The thickness's own range (and the curl's radius, later) as for a page.
        mesh::check_thickness(&self.turn, self.size, std::iter::empty(), self.thickness)?;
        let duration_range = &limits::DURATION_S;
        if !(self.duration.is_finite() && duration_range.contains(&self.duration)) {
            return Err(Error::invalid(
                Opt::Duration,
                self.duration,
                limits::describe_range(duration_range, "s"),
            ));
        }
        if self.cover == Cover::None {
            let given = [
                (Opt::Board, self.board_thickness.is_some()),
                (Opt::Margin, self.margin.is_some()),
            ];
            let no_covers = || {
                message![
                    "the book has no covers (",
                    Cover,
                    " none): give ",
                    Cover,
                    " hard or soft"
                ]
            };
            if let Some(&(option, _)) = given.iter().find(|g| g.1) {
                return Err(Error::InvalidOption {
                    option,
                    message: no_covers(),
                });
            }
            if let Some((name, _)) = self.cover_images.named().iter().find(|c| c.1.is_some()) {
                return Err(Error::InvalidOption {
                    option: cover_option(name),
                    message: no_covers(),
                });
            }
        }
        let block = leaves as f64 * self.thickness;
        if block > self.size.width {
            return Err(Error::option(
                Opt::Pages,
                format!(
                    "a block of {leaves} leaves of {} mm ({} mm) is thicker than the page is wide ({} mm): a turning leaf swings its binding edge about the axle at up to 0.7 times the block's thickness, farther than the page reaches; give at most {} leaves, thinner paper or a wider page",
                    limits::short_number(self.thickness * 1e3),
                    limits::short_number((block * 1e3 * 1e6).round() / 1e6),
                    limits::short_number((self.size.width * 1e3 * 1e6).round() / 1e6),
                    (self.size.width / self.thickness * (1.0 + 1e-12)).floor()
                ),
            ));
        }
        let board = self.board_thickness.unwrap_or(self.cover.default_thickness());
        let margin = self.margin.unwrap_or(self.cover.default_margin());
        if self.cover != Cover::None {
            check_length(Opt::Board, board, &limits::BOARD_M)?;
            check_length(Opt::Margin, margin, &limits::MARGIN_M)?;
        }
        let mut layout = Layout::new(leaves, self.size, self.thickness, board, margin);
        match self.flaw() {
            Some(Flaw::AxleDrop(d)) => {
                layout.axle -= d;
                layout.lift = d;
            }
            Some(Flaw::Gutter(f)) => layout.gap *= f,
            Some(Flaw::RiffleTogether) | None => {}
        }
        Ok((page, layout))
    }

    /// The leaf's key times: placed where the curl needs them for a `CUBICSPLINE` blend.
    fn place_keys(&self, page: &Page) -> Result<Vec<f64>> {
        crate::options::check_fit(self.max_error, self.max_targets)?;
        crate::turn::check(&self.turn, page)?;
        let (turn, size, duration) = (&self.turn, page.size(), self.duration);
        let curl = move |u: f64| motion::curl_at(turn, size, u);
        let bound = match self.max_error {
            Some(e) => Bound {
                stretch: e,
                position: e,
            },
            None => {
                let default = Bound::default();
                let floor = keying::floor(page, curl, duration);
                Bound {
                    stretch: default.stretch.max(1.5 * keying::least_bound(floor)),
                    ..default
                }
            }
        };
        keying::place(page, curl, duration, Blend::Cubic, bound, self.max_targets + 2).map_err(|e| match e {
            keying::KeyingError::TooManyKeys { reached, .. } => {
                let (targets, within) = (self.max_targets, bound.stretch);
                let (stretch, position) = (reached.stretch, reached.position);
                let least = keying::least_bound(stretch.max(position));
                Error::InvalidOption {
                    option: Opt::MaxTargets,
                    message: message![
                        "{targets} morph targets do not keep a leaf's playback within {within:e}: the keys placed reach a stretch of {stretch:.2e} and a position error of {position:.2e} page heights; give ",
                        MaxError,
                        " {least:.1e} or more, or more ",
                        MaxTargets
                    ],
                }
            }
            e => crate::options::fit_error(&e, bound.stretch, self.max_targets),
        })
    }

    /// Checks the book and computes everything the writer needs.
    pub(crate) fn plan(&self) -> Result<Plan<'_>> {
        let (page, layout) = self.check_options()?;
        let page_images = self.load_page_images()?;
        let cover_images = self.load_cover_images()?;
        let size = page.size();
        let sign = match self.direction {
            Direction::Ltr => 1.0,
            Direction::Rtl => -1.0,
        };
        let spin = Spin::new(self.orientation, sign);
        let reach = motion::leaf_reach(&layout);
        let bound = self.max_error.unwrap_or(Bound::default().position);
        // The rotation's keys keep its angle well within the bound, and within a fraction of
        // the tolerance at the leaf's far edge, where a leaf settles onto a stack.
        let spin_keys = motion::spin_keys(&spin, &self.turn, size, self.duration, |angle| {
            angle * reach <= (motion::ROTATION_SHARE * bound * size.height).min(0.25 * OVERLAP_TOLERANCE_M)
        });
        let placed = self.place_keys(&page)?;
        let keys = motion::keep_above(
            &page,
            &self.turn,
            self.duration,
            &placed,
            |time| spin.angle(spin_keys.shown(time)),
            0.5 * OVERLAP_TOLERANCE_M,
            self.max_targets + 2,
        )
        .map_err(|depth| {
            let targets = self.max_targets;
            Error::InvalidOption {
                option: Opt::MaxTargets,
                message: message![
                    "{targets} morph targets do not keep the leaf out of the stack it lands on in playback (it would dip {depth:.1e} m into it); give more ",
                    MaxTargets
                ],
            }
        })?;
        // The turn's rules at the keys, and the thickness against the curl's radius.
        let animation = Animation::keyed(page, &self.turn, &keys, self.duration, false)?;
        let key_times = animation.frames().iter().map(|f| f.t);
        mesh::check_thickness(&self.turn, size, key_times, self.thickness)?;
        let mesh = MeshLayout::new(
            page,
            Placement {
                orientation: self.orientation,
                direction: self.direction,
                thickness: self.thickness,
            },
        );
        let rest: Vec<Vec2> = page.rest_points().iter().map(|p| p.as_vec2()).collect();
        let mut metrics: Option<FrameMetrics> = None;
        let shapes = keys
            .iter()
            .map(|&u| {
                let params = motion::curl_at(&self.turn, size, u);
                let mut frame = FrameBuf {
                    positions: vec![Vec3::ZERO; rest.len()],
                    normals: vec![Vec3::ZERO; rest.len()],
                };
                crate::kernel::FrameKernel::new(params).deform_all(
                    &rest,
                    &mut frame.positions,
                    &mut frame.normals,
                );
                let mut m = crate::model::frame::measure(&page, &frame.positions, params);
                m.max_face_edge_error = mesh.face_edge_error(&frame).unwrap_or(m.max_edge_error);
                metrics = Some(metrics.map_or(m, |w| w.worst(m)));
                let n = mesh.vertex_count();
                let (mut p, mut q) = (vec![Vec3::ZERO; n], vec![Vec3::ZERO; n]);
                mesh.fill(&frame, &mut p, &mut q);
                (p, q)
            })
            .collect();
        let (playback, angle_error) =
            motion::leaf_playback(&page, &self.turn, &keys, self.duration, &spin, &spin_keys, reach);
        let overlap = self.check_clearance(&page, &layout, &keys, &spin, &spin_keys)?;
        let riffle_gap = self.check_riffle(&page, &layout, &keys, &spin, &spin_keys)?;
        Ok(Plan {
            book: self,
            layout,
            sign,
            spin,
            mesh,
            keys,
            shapes,
            spin_keys,
            turned: self.turned(),
            page_images,
            cover_images,
            metrics: metrics.expect("two keys at least"),
            playback,
            angle_error,
            overlap,
            riffle_gap,
        })
    }

    /// The time between two leaves of the riffle starting their turns, seconds.
    pub(crate) fn riffle_spacing(&self) -> f64 {
        if self.flaw() == Some(Flaw::RiffleTogether) {
            0.0
        } else {
            RIFFLE_SPACING * self.duration
        }
    }

    /// The leaves the riffle clip turns, first to last (none without one).
    pub(crate) fn riffle_leaves(&self) -> std::ops::RangeInclusive<usize> {
        let first = self.turned() + 1;
        first..=first + self.riffle - 1
    }

    /// The riffle's leaves in playback: the first, middle and last two consecutive ones'
    /// mid-surfaces, while both are in flight, at every key of either and halfway between,
    /// are at least the paper's thickness apart (the later leaf under the earlier, as they
    /// lay), less [`OVERLAP_TOLERANCE_M`]; a riffle for which they are not is refused. The
    /// closest approach, metres (`None` without a riffle).
    fn check_riffle(
        &self,
        page: &Page,
        layout: &Layout,
        keys: &[f64],
        spin: &Spin,
        spin_keys: &SpinKeys,
    ) -> Result<Option<f64>> {
        use rayon::prelude::*;
        if self.riffle == 0 {
            return Ok(None);
        }
        let mid = KeyFaces::new(self, page, keys, 0.0);
        let g = page.grid_vertex_count();
        // The front's triangles: on the grid's vertices, which the mid-surface shares.
        let mut triangles = page.triangles();
        triangles.truncate(triangles.len() / 2);
        let surface = crate::model::surface::Surface::new(triangles, g);
        let spacing = self.riffle_spacing();
        // The times of the leaf ahead: its keys, the one behind's, and halfway between.
        let mut times: Vec<f64> = mid
            .times
            .iter()
            .chain(&spin_keys.times)
            .flat_map(|&t| [t, t + spacing])
            // Before, the leaf behind lies on its stack; after, the one ahead on the other:
            // check_clearance's leaves against the stacks.
            .filter(|&t| (spacing..=self.duration).contains(&t))
            .collect();
        times.sort_by(f64::total_cmp);
        times.dedup();
        let mut instants = times.clone();
        instants.extend(times.windows(2).map(|w| 0.5 * (w[0] + w[1])));
        let placed = |leaf: usize, time: f64| -> Vec<DVec3> {
            let angle = spin.angle(spin_keys.shown(time));
            let (offset, axle) = (layout.binding(leaf), layout.axle_point());
            mid.shown(time)[..g]
                .iter()
                .map(|&p| axle + crate::curl::rotate(offset + p, angle))
                .collect()
        };
        // The first, middle and last pairs: the others lie between them, as in
        // check_clearance's leaves.
        let leaves: Vec<usize> = self.riffle_leaves().collect();
        let mut pairs: Vec<&[usize]> = leaves.windows(2).collect();
        let last = pairs.len() - 1;
        pairs = [0, last / 2, last].iter().map(|&k| pairs[k]).collect();
        pairs.dedup();
        let closest = pairs
            .par_iter()
            .map(|pair| {
                let mut sides = [None, None];
                let mut closest = f64::INFINITY;
                for &t in &instants {
                    let ahead =
                        crate::model::surface::Placed::new(placed(pair[0], t), &surface, 2.0 * layout.paper);
                    let behind = crate::model::surface::Placed::new(
                        placed(pair[1], (t - spacing).max(0.0)),
                        &surface,
                        2.0 * layout.paper,
                    );
                    if !ahead.near(&behind) {
                        continue;
                    }
                    let a = crate::model::surface::gap(&ahead.points, &behind, &mut sides[0]);
                    let b = crate::model::surface::gap(&behind.points, &ahead, &mut sides[1]);
                    for g in [a, b].into_iter().flatten() {
                        closest = closest.min(g);
                    }
                }
                (closest, pair[0], pair[1])
            })
            .reduce(|| (f64::INFINITY, 0, 0), |a, b| if b.0 < a.0 { b } else { a });
        let (gap, ahead, behind) = closest;
        if gap < layout.paper - OVERLAP_TOLERANCE_M {
            let (gap_mm, paper_mm) = (gap * 1e3, limits::short_number(layout.paper * 1e3));
            return Err(Error::InvalidOption {
                option: Opt::Riffle,
                message: message![
                    "leaf {behind} would come within {gap_mm:.3} mm of leaf {ahead} ahead of it, closer than the paper's {paper_mm} mm, following it an eighth of the turn later: this turn cannot riffle; give another ",
                    Turn,
                    ", or no ",
                    Riffle
                ],
            });
        }
        Ok(Some(gap))
    }

    /// How deep the leaves that turn farthest from the axle (the first and the last) and the
    /// middle one go, as playback shows them (the curl's morph blend of `keys`, turned by the
    /// rotation's blend of `spin_keys`), into the stacks, the boards, the spine or the surface
    /// below: at [`crate::playback::RATE_HZ`] instants a second, halfway between keys and at
    /// eight instants inside every key interval. A book for which any does is refused.
    fn check_clearance(
        &self,
        page: &Page,
        layout: &Layout,
        keys: &[f64],
        spin: &Spin,
        spin_keys: &SpinKeys,
    ) -> Result<f64> {
        use rayon::prelude::*;
        let n = layout.leaves;
        let mut leaves = vec![1, n.div_ceil(2), n];
        leaves.dedup();
        let faces = KeyFaces::new(self, page, keys, 0.5 * layout.paper);
        let mut instants = motion::instants(&faces.times, self.duration);
        for w in faces.times.windows(2) {
            instants.extend((1..=8).map(|i| w[0] + (w[1] - w[0]) * f64::from(i) / 9.0));
        }
        let deepest = instants
            .par_iter()
            .map(|&time| {
                let shown = faces.shown(time);
                let angle = spin.angle(spin_keys.shown(time));
                leaves
                    .iter()
                    .map(|&leaf| (leaf_overlap(page, layout, leaf, &shown, angle), leaf, time))
                    .fold((0.0f64, 0, 0.0), |a, b| if b.0 > a.0 { b } else { a })
            })
            .reduce(|| (0.0, 0, 0.0), |a, b| if b.0 > a.0 { b } else { a });
        let (depth, leaf, time) = deepest;
        // Below a nanometre is the rounding of a leaf lying on the stack it touches.
        let depth = if depth < 1e-9 { 0.0 } else { depth };
        if depth > OVERLAP_TOLERANCE_M && self.flaw().is_none() {
            return Err(Error::option(
                Opt::Pages,
                format!(
                    "a block of {n} leaves of {} mm ({:.1} mm) is too thick for this page to turn over: leaf {leaf} would cut {:.2} mm into the leaves below it at {time:.3} s; give fewer pages, thinner paper or a wider page",
                    self.thickness * 1e3,
                    n as f64 * self.thickness * 1e3,
                    depth * 1e3,
                ),
            ));
        }
        Ok(depth)
    }

    fn load_page_images(&self) -> Result<Vec<Option<Image>>> {
        let Pages::Images(paths) = &self.pages else {
            return Ok(Vec::new());
        };
        let mut total = 0u64;
        let mut out = Vec::with_capacity(paths.len());
        for (k, path) in paths.iter().enumerate() {
            let part = if k % 2 == 0 { Part::Front } else { Part::Back };
            let image = images::read_as(part, path, &format!("the image of page {}", k + 1))?;
            total += image.bytes.len() as u64;
            check_image_bytes(total)?;
            out.push(Some(image));
        }
        Ok(out)
    }

    fn load_cover_images(&self) -> Result<[Option<Image>; 4]> {
        let mut out: [Option<Image>; 4] = Default::default();
        for (slot, (name, path)) in out.iter_mut().zip(self.cover_images.named()) {
            if let Some(path) = path {
                *slot = Some(images::read_as(Part::Front, path, &format!("the {name} image"))?);
            }
        }
        Ok(out)
    }
}

/// The time between two leaves of a riffle starting their turns, as a share of
/// [`Book::duration`].
pub const RIFFLE_SPACING: f64 = 0.125;

/// Penetration deeper than this (metres) is a crossing: well above `f32` rounding of
/// positions a metre from the origin, far below the thinnest paper.
pub(crate) const OVERLAP_TOLERANCE_M: f64 = 1e-6;

/// The option that prints the cover named `name`.
fn cover_option(name: &str) -> Opt {
    match name {
        "front cover" => Opt::FrontCover,
        "inside front cover" => Opt::InsideFrontCover,
        "inside back cover" => Opt::InsideBackCover,
        _ => Opt::BackCover,
    }
}

/// Refuses page images that would not fit in memory together.
fn check_image_bytes(total: u64) -> Result<()> {
    if total > limits::MEMORY_BUDGET {
        return Err(Error::option(
            Opt::Pages,
            format!(
                "the page images hold {} together, over the {} memory budget they are embedded within; use smaller images",
                limits::human_bytes(total),
                limits::human_bytes(limits::MEMORY_BUDGET)
            ),
        ));
    }
    Ok(())
}

/// A leaf's two faces at the curl's keys, in its own frame (binding edge at the origin,
/// mid-surface through it), exact (`f64`): what the morph targets hold.
struct KeyFaces {
    /// Key times, seconds.
    times: Vec<f64>,
    /// Per key: the front face's grid vertices, then the back's.
    faces: Vec<Vec<DVec3>>,
}

impl KeyFaces {
    fn new(book: &Book, page: &Page, keys: &[f64], half: f64) -> KeyFaces {
        let rest = page.rest_points();
        let faces = keys
            .iter()
            .map(|&u| {
                let params = motion::curl_at(&book.turn, page.size(), u);
                let (mut front, mut back) = (Vec::with_capacity(rest.len()), Vec::with_capacity(rest.len()));
                for &p in &rest {
                    let q = crate::curl::curl(p, params.theta, params.apex_y);
                    let n = crate::curl::curl_normal(p, params.theta, params.apex_y);
                    front.push(q + half * n);
                    back.push(q - half * n);
                }
                front.extend(back);
                front
            })
            .collect();
        KeyFaces {
            times: keys.iter().map(|u| u * book.duration).collect(),
            faces,
        }
    }

    /// The faces playback shows at `time`: the keys blended as the file's sampler does.
    fn shown(&self, time: f64) -> Vec<DVec3> {
        let mut out = vec![DVec3::ZERO; self.faces[0].len()];
        for (k, w) in crate::playback::weights(&self.times, Blend::Cubic, time) {
            for (o, p) in out.iter_mut().zip(&self.faces[k]) {
                *o += w * *p;
            }
        }
        out
    }
}

/// How deep leaf `leaf`, turned by `angle` about the axle with its faces `shown` (see
/// [`KeyFaces`]), is inside anything else of the book lying at rest (the stack it leaves,
/// the one it lands on, the boards, the spine), or below the surface the book lies on; 0
/// when it is clear. At the faces' vertices and the midpoints of their triangles' edges.
fn leaf_overlap(page: &Page, layout: &Layout, leaf: usize, shown: &[DVec3], angle: f64) -> f64 {
    let mut blocks = vec![layout.right_stack(leaf + 1), layout.left_stack(leaf - 1)];
    blocks.extend(layout.boards_open());
    blocks.retain(|b| !b.is_empty());
    let (offset, axle) = (layout.binding(leaf), layout.axle_point());
    let world: Vec<DVec3> = shown
        .iter()
        .map(|&p| axle + crate::curl::rotate(offset + p, angle))
        .collect();
    let depth_at = |x: DVec3| blocks.iter().map(|b| -b.signed_distance(x)).fold(-x.z, f64::max);
    let grid = page.grid();
    let g = page.grid_vertex_count();
    let mut depth = 0.0f64;
    for face in [0, g] {
        for j in 0..=grid.rows {
            for i in 0..=grid.cols {
                let a = world[face + page.index(i, j) as usize];
                depth = depth.max(depth_at(a));
                let mut ends = Vec::with_capacity(3);
                if i < grid.cols {
                    ends.push(page.index(i + 1, j));
                }
                if j < grid.rows {
                    ends.push(page.index(i, j + 1));
                    if i < grid.cols {
                        ends.push(page.index(i + 1, j + 1));
                    }
                }
                for b in ends {
                    depth = depth.max(depth_at(0.5 * (a + world[face + b as usize])));
                }
            }
        }
    }
    depth
}

impl Plan<'_> {
    /// The summary of this book written as `format`: `bytes` in `files`.
    fn summary(&self, format: Format, bytes: u64, files: Vec<PathBuf>) -> BookSummary {
        BookSummary {
            format,
            leaves: self.layout.leaves,
            pages: 2 * self.layout.leaves,
            clips: self.clip_names(),
            keys: self.keys.len(),
            targets: self.keys.len() - 2,
            vertices: self.mesh.vertex_count(),
            bytes,
            files,
            metrics: self.metrics,
            playback: self.playback,
            angle_error: self.angle_error,
            overlap: self.overlap,
            riffle_gap: self.riffle_gap,
        }
    }

    /// The clips' names: each leaf's turn and turn back, then the cover's.
    pub(crate) fn clip_names(&self) -> Vec<String> {
        let n = self.layout.leaves;
        let mut names: Vec<String> = (0..n)
            .flat_map(|i| {
                let label = crate::files::names::frame_label(i, n);
                [format!("turn_{label}"), format!("back_{label}")]
            })
            .collect();
        if self.layout.covers {
            names.extend(["open".to_string(), "close".to_string()]);
        }
        if self.book.riffle > 0 {
            names.push("riffle".to_string());
        }
        names
    }

    /// Where a page-frame point of the book (mirrored for right to left) lies in the
    /// output's coordinates.
    pub(crate) fn place(&self, p: DVec3) -> Vec3 {
        self.book.orientation.map(Layout::mirror(p, self.sign).as_vec3())
    }

    /// The stacks and boards at rest, for checks.
    #[allow(dead_code)]
    pub(crate) fn blocks(&self) -> Vec<Block> {
        let mut blocks = vec![
            self.layout.right_stack(self.turned + 1),
            self.layout.left_stack(self.turned),
        ];
        blocks.extend(self.layout.boards_open());
        blocks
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
    let plan = book.plan()?;
    control.check().map_err(|e| crate::files::io_error(path, e))?;
    let (bytes, files) = gltf::export(path, format, &plan, control)?;
    Ok(plan.summary(format, bytes, files))
}

/// Writes `book` as a `.glb` into `writer` (no files involved; [`BookSummary::files`] is
/// empty).
pub fn write_book_glb(writer: &mut impl std::io::Write, book: &Book) -> Result<BookSummary> {
    let plan = book.plan()?;
    let bytes = gltf::write_glb(writer, &plan)?;
    Ok(plan.summary(Format::Glb, bytes, Vec::new()))
}
