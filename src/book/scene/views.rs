//! The book's buffer views, in the order they are written, from its counts alone: the leaf's
//! shape and morph targets once, the pages' images, the clips' keys, the covers' images and
//! boards with their keys, and the riffle's times. [`Counts::specs`] describes them to the
//! glTF layer's plan, so the size and memory estimate ([`Estimate`]), the JSON and the binary
//! writer read one list, and a book is sized before any work is done.

use crate::files::memory::Needs;
use crate::gltf::glb;
use crate::gltf::meshopt::{Filter, Layout, Mode};
use crate::gltf::plan::{BufferPlan, ViewSpec, wide_indices};
use crate::model::mesh::{MeshSize, Part};
use gltf_json::buffer::Target;

/// The parts of a leaf and of a board, in the order their triangles are written: a view's
/// part is its slot here.
pub(crate) const PARTS: [Part; 3] = [Part::Front, Part::Back, Part::Rim];

/// Vertices of a board: four for each of its six faces.
pub(crate) const BOARD_VERTICES: usize = 24;

/// The triangles of a board's part: two on its top (front) and bottom (back), eight on its
/// sides (rim).
pub(crate) const BOARD_TRIANGLES: [usize; 3] = [2, 2, 8];

/// A clip of a leaf: its turn, or its turn back.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Way {
    Turn,
    Back,
}

/// A board, in the order they are written.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Board {
    BackCover,
    Spine,
    FrontCover,
}

/// What a buffer view of the book holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum View {
    /// The leaf's triangles of a part (its slot in [`PARTS`]).
    LeafIndices(usize),
    /// The leaf's base shape (the flat page): positions, normals (`f32` x, y, z each).
    LeafPositions,
    LeafNormals,
    /// The leaf's texture coordinates (`f32` u, v; compressed, 16-bit normalized integers).
    LeafUvs,
    /// Morph target k's POSITION deltas from the base (target k is key k + 1).
    TargetPositions(usize),
    /// Its NORMAL deltas.
    TargetNormals(usize),
    /// A printed image embedded, by its place among the prints: the file's bytes.
    Image(usize),
    /// A turn's curl keys' times, forwards or back (`f32` seconds).
    CurlTimes(Way),
    /// Their weights: every target's at every key (`CUBICSPLINE`: in-tangent, value and
    /// out-tangent of each).
    CurlWeights(Way),
    /// The rotation's keys' times, forwards or back (evenly spaced cubic keys: one view, the
    /// turn's, for both).
    SpinTimes(Way),
    /// Its quaternions, forwards or back (`CUBICSPLINE`: with their tangents).
    Spin(Way),
    /// A board's positions, normals and UVs, and a part's triangles.
    BoardPositions(Board),
    BoardNormals(Board),
    BoardUvs(Board),
    BoardIndices(Board, usize),
    /// The covers' keys' times, opening or closing (evenly spaced cubic keys: one view, the
    /// opening's, for both).
    CoverTimes {
        closing: bool,
    },
    /// A hinge's quaternions: the spine's or the board's, opening or closing.
    Hinge {
        closing: bool,
        board: bool,
    },
    /// A riffle leaf's times: its rotation's, its curl's (the turn's, shifted).
    RiffleSpin(usize),
    RiffleCurl(usize),
}

/// The counts that fix every view of a book, and its JSON's size.
#[derive(Clone, Debug)]
pub(crate) struct Counts {
    /// The leaf's mesh.
    pub(crate) leaf: MeshSize,
    /// Leaves of the book.
    pub(crate) leaves: usize,
    /// The curl's keys (the first and last the base shape).
    pub(crate) keys: usize,
    /// The rotation's keys.
    pub(crate) spin_keys: usize,
    /// With covers, their keys.
    pub(crate) cover_keys: Option<usize>,
    /// Leaves of the riffle (0: none).
    pub(crate) riffle: usize,
    /// Printed pages: the first of [`Counts::prints`].
    pub(crate) printed_pages: usize,
    /// Every print's bytes: the pages', then the covers' (see [`super::prints`]).
    pub(crate) prints: Vec<u64>,
    /// Whether the prints are embedded (a `.glb`) or copied beside (a `.gltf`).
    pub(crate) embed: bool,
    /// Values a key of every sampler output: 3 for `CUBICSPLINE` (in-tangent, value,
    /// out-tangent), else 1 (and then keys placed unevenly, so that a clip played backwards
    /// has times of its own).
    pub(crate) per_key: usize,
    /// Whether these are the least counts the options allow (before the keys are placed):
    /// then a compressed view counts no bytes, so that the estimate stays below any book
    /// they make.
    pub(crate) least: bool,
}

impl Counts {
    /// The least counts `book` can have: two curl keys, nine rotation keys (and cover keys),
    /// and its images at the sizes their files have (a file that cannot be read counts
    /// nothing; reading it refuses it).
    pub(crate) fn least(book: &super::super::Book, leaf: MeshSize, covers: bool) -> Counts {
        let size = |path: &std::path::Path| {
            std::fs::metadata(path).map_or(0, |m| m.len().min(crate::limits::IMAGE_MAX_BYTES))
        };
        let mut prints: Vec<u64> = match &book.pages {
            super::super::Pages::Images(paths) => paths.iter().map(|p| size(p)).collect(),
            super::super::Pages::Plain(_) => Vec::new(),
        };
        let printed_pages = prints.len();
        let covers_named = book.cover_images.named();
        prints.extend((super::COVER_PRINTS.iter()).filter_map(|&slot| covers_named[slot].1.map(size)));
        Counts {
            leaf,
            leaves: book.pages.leaves(),
            keys: 2,
            spin_keys: 9,
            cover_keys: covers.then_some(9),
            riffle: book.riffle,
            printed_pages,
            prints,
            embed: true,
            per_key: per_key(book),
            least: true,
        }
    }

    /// The counts of `book` once its keys are placed: `keys` of the curl, `spin_keys` of
    /// the rotation, `cover_keys` with covers, and its images read, embedded or not.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn placed(
        book: &super::super::Book,
        leaf: MeshSize,
        keys: usize,
        spin_keys: usize,
        cover_keys: Option<usize>,
        page_images: &[Option<crate::files::images::Image>],
        cover_images: &[Option<crate::files::images::Image>; 4],
        embed: bool,
    ) -> Counts {
        let prints = super::prints(page_images, cover_images);
        Counts {
            leaf,
            leaves: book.pages.leaves(),
            keys,
            spin_keys,
            cover_keys,
            riffle: book.riffle,
            printed_pages: page_images.iter().flatten().count(),
            prints: prints.map(|i| i.bytes.len() as u64).collect(),
            embed,
            per_key: per_key(book),
            least: false,
        }
    }

    /// Morph targets: every key but the first and last.
    pub(crate) fn targets(&self) -> usize {
        self.keys.saturating_sub(2)
    }

    /// Every view, in the order written.
    pub(crate) fn views(&self) -> Vec<View> {
        let targets = self.targets();
        let parts = (self.leaf.present_parts()).map(|(part, _)| slot(part));
        let mut views: Vec<View> = parts.map(View::LeafIndices).collect();
        views.extend([View::LeafPositions, View::LeafNormals, View::LeafUvs]);
        views.extend((0..targets).flat_map(|k| [View::TargetPositions(k), View::TargetNormals(k)]));
        let images = |range: std::ops::Range<usize>| range.filter(|_| self.embed).map(View::Image);
        views.extend(images(0..self.printed_pages));
        views.extend([View::CurlTimes(Way::Turn), View::CurlTimes(Way::Back)]);
        if targets > 0 {
            views.extend([View::CurlWeights(Way::Turn), View::CurlWeights(Way::Back)]);
        }
        views.push(View::SpinTimes(Way::Turn));
        if self.per_key == 1 {
            views.push(View::SpinTimes(Way::Back));
        }
        views.extend([View::Spin(Way::Turn), View::Spin(Way::Back)]);
        if self.cover_keys.is_some() {
            views.extend(images(self.printed_pages..self.prints.len()));
            for board in [Board::BackCover, Board::Spine, Board::FrontCover] {
                views.extend([
                    View::BoardPositions(board),
                    View::BoardNormals(board),
                    View::BoardUvs(board),
                ]);
                views.extend((0..PARTS.len()).map(|part| View::BoardIndices(board, part)));
            }
            views.push(View::CoverTimes { closing: false });
            if self.per_key == 1 {
                views.push(View::CoverTimes { closing: true });
            }
            for closing in [false, true] {
                views.extend([false, true].map(|board| View::Hinge { closing, board }));
            }
        }
        for j in 0..self.riffle {
            views.push(View::RiffleSpin(j));
            if targets > 0 {
                views.push(View::RiffleCurl(j));
            }
        }
        views
    }

    /// Every view as the glTF layer's plan takes it: its bytes stored as they are, how
    /// `--compress` stores it, and its target.
    ///
    /// Compressed, the leaf's positions, normals and their deltas are floats rounded for the
    /// exponential filter (see [`crate::gltf::pack`]), its UVs 16-bit normalized integers;
    /// everything else (the boards, the keys) is stored exactly.
    pub(crate) fn specs(&self) -> Vec<ViewSpec<View>> {
        self.views().into_iter().map(|view| self.spec(view)).collect()
    }

    fn spec(&self, view: View) -> ViewSpec<View> {
        let (verts, n, targets) = (self.leaf.vertices, self.keys, self.targets());
        let index = if wide_indices(verts) { 4 } else { 2 };
        let (s, c, p) = (self.spin_keys, self.cover_keys.unwrap_or(0), self.per_key);
        let layout = |mode, filter, count, stride| {
            Some(Layout {
                mode,
                filter,
                count,
                stride,
            })
        };
        let exact = |count, stride| layout(Mode::Attributes, Filter::None, count, stride);
        let rounded = |count| layout(Mode::Attributes, Filter::Exponential, count, 12);
        let triangles =
            |count: usize, stride: usize| layout(Mode::Triangles, Filter::None, 3 * count, stride);
        let floats = |count: usize| 4 * count as u64;
        let (bytes, packed, target) = match view {
            View::LeafIndices(part) => {
                let t = (self.leaf.present_parts())
                    .find(|(p, _)| *p == PARTS[part])
                    .map_or(0, |(_, t)| t);
                let bytes = (3 * t * index) as u64;
                (bytes, triangles(t, index), Some(Target::ElementArrayBuffer))
            }
            View::LeafPositions | View::LeafNormals | View::TargetPositions(_) | View::TargetNormals(_) => {
                (floats(3 * verts), rounded(verts), Some(Target::ArrayBuffer))
            }
            View::LeafUvs => (floats(2 * verts), exact(verts, 4), Some(Target::ArrayBuffer)),
            View::Image(i) => (self.prints[i], None, None),
            View::CurlTimes(_) | View::RiffleCurl(_) => (floats(n), exact(n, 4), None),
            View::CurlWeights(_) => (floats(p * n * targets), exact(p * n * targets, 4), None),
            View::SpinTimes(_) | View::RiffleSpin(_) => (floats(s), exact(s, 4), None),
            View::Spin(_) => (floats(4 * p * s), exact(p * s, 16), None),
            View::BoardPositions(_) | View::BoardNormals(_) => (
                floats(3 * BOARD_VERTICES),
                exact(BOARD_VERTICES, 12),
                Some(Target::ArrayBuffer),
            ),
            View::BoardUvs(_) => (
                floats(2 * BOARD_VERTICES),
                exact(BOARD_VERTICES, 8),
                Some(Target::ArrayBuffer),
            ),
            View::BoardIndices(_, part) => {
                let t = BOARD_TRIANGLES[part];
                (6 * t as u64, triangles(t, 2), Some(Target::ElementArrayBuffer))
            }
            View::CoverTimes { .. } => (floats(c), exact(c, 4), None),
            View::Hinge { .. } => (floats(4 * p * c), exact(p * c, 16), None),
        };
        let spec = ViewSpec::new(view, bytes, packed);
        match target {
            Some(t) => spec.target(t),
            None => spec,
        }
    }

    /// An upper bound on the JSON's bytes: the root, the covers, materials and extras; each
    /// view's buffer view and accessor (compressed, with its extension object); each leaf's
    /// nodes and clips; each printed side's mesh (listing every target), material, texture
    /// and image; each riffle leaf's channels; and the targets' names in every mesh.
    pub(crate) fn json_bound(&self) -> u64 {
        let (targets, views) = (self.targets() as u64, self.views().len() as u64);
        let meshes = 3 + self.printed_pages as u64;
        (16 << 10)
            + 512 * views
            + 2048 * self.leaves as u64
            + 1024 * self.prints.len() as u64
            + 96 * targets * meshes
            + 1024 * self.riffle as u64
    }
}

/// Values a key of `book`'s sampler outputs ([`Counts::per_key`]).
fn per_key(book: &super::super::Book) -> usize {
    if book.interpolation == crate::options::Interpolation::Cubic {
        3
    } else {
        1
    }
}

/// A part's slot in [`PARTS`].
pub(crate) fn slot(part: Part) -> usize {
    PARTS.iter().position(|&p| p == part).expect("a part")
}

/// What a book takes: its bytes (sized as a `.glb`, which holds its images: at least a
/// `.gltf`'s files together) and the memory its writer needs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Estimate {
    pub(crate) bytes: u64,
    pub(crate) memory: u64,
}

impl Estimate {
    /// The estimate for a book of `counts`, compressed or not: from the counts alone, an
    /// upper bound on what the writer makes and holds (for [`Counts::least`], a bound below
    /// any book those counts allow).
    ///
    /// Memory: what every export holds ([`Needs::common`], the images among it); the key
    /// shapes (24 bytes a vertex a key) and the faces the clearance checks play (48 bytes a
    /// grid vertex a key, twice with a riffle); the JSON, as objects and as text (twice its
    /// bound); the view being written (the largest stored as it is). Compressed, also the
    /// vertex order and the base as decoded (32 bytes a vertex), every key as packed and
    /// decoded while the checks run (48 bytes a vertex and 12 a grid vertex, a key), and
    /// every view's bitstream, held until it is written.
    pub(crate) fn of(counts: &Counts, compress: bool) -> Estimate {
        let bound = |_, layout: Layout| if counts.least { 0 } else { layout.bound() };
        let compressed = compress.then_some(&bound as crate::gltf::plan::CompressedLen<View>);
        let plan = BufferPlan::new(counts.specs(), compressed);
        // The least counts take no JSON: it is a small part of any book.
        let json = if counts.least { 0 } else { counts.json_bound() };
        let (verts, grid, keys) = (
            counts.leaf.vertices as u64,
            counts.leaf.grid_vertices as u64,
            counts.keys as u64,
        );
        let images: u64 = counts.prints.iter().sum();
        let riffle = u64::from(counts.riffle > 0);
        let mut memory = Needs::common(&counts.leaf, counts.keys, images).fixed
            + 24 * verts * keys
            + 48 * grid * keys * (1 + riffle)
            + 2 * json
            + plan.largest_plain_view();
        if compress {
            memory += 32 * verts + (48 * verts + 12 * grid) * keys + plan.compressed_bytes();
        }
        Estimate {
            bytes: glb::len(json, plan.len()),
            memory,
        }
    }
}
