//! The page's buffer views, in the order they are written: each part's triangles, the base
//! shape (positions, normals, UVs), the embedded images, the animation's times and weights
//! (dense, or sparse past [`super::weights::DENSE_FLOATS`]), then the morph targets. [`PagePlan::new`] describes them to the glTF layer's
//! [`BufferPlan`] from the counts alone, so the size estimate, the JSON and the binary writer
//! read one list. Under `--compress` each view's [`Layout`] says how it is stored.

use super::weights::Stored;
use crate::gltf::meshopt::{Compressed, Filter, Layout, Mode};
use crate::gltf::plan::{BufferPlan, View, ViewSpec, wide_indices};
use crate::model::mesh::{MeshSize, Part};
use gltf_json::buffer::Target;

/// For a bare sheet, whose two faces lie at the same places: the vertices of one face (see
/// [`PagePlan::shared_face`]); `None` for a page with a rim.
pub(super) fn shared_face(size: &MeshSize) -> Option<usize> {
    size.present_parts()
        .all(|(p, _)| p != Part::Rim)
        .then_some(size.grid_vertices)
}

/// What a buffer view holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Content {
    /// One part's triangles: 3 × `triangles` indices, 16 or 32 bits each.
    Indices {
        /// The part.
        part: Part,
        /// Its triangles.
        triangles: usize,
    },
    /// The base shape's positions (frame 0): `f32` x, y, z per vertex.
    Positions,
    /// The base shape's normals.
    Normals,
    /// Texture coordinates: `f32` u, v per vertex (compressed: 16-bit normalized integers).
    Uvs,
    /// An embedded image, by its index among the images: the file's bytes.
    Image(usize),
    /// The animation's keyframe times: one `f32` per key.
    Times,
    /// The weights output, every float of it (see [`super::weights`]).
    Weights,
    /// The indices of a sparse weights output's non-zero entries.
    WeightIndices,
    /// Their values, `f32`.
    WeightValues,
    /// Morph targets `first` to `first + count - 1` (target k is key k + 1: the first key's
    /// shape is the base), one after the other: each target's POSITION deltas from the base,
    /// then its NORMAL deltas, `f32` x, y, z each (12 bytes an element, the view's stride).
    Targets {
        /// The first target in the view.
        first: usize,
        /// How many.
        count: usize,
    },
}

/// The most bytes of morph-target deltas one compressed view holds (decoded), so that the
/// targets of a small mesh share a few views (each view costs a buffer view and its extension
/// object in the JSON) while the codec's work on a large one stays a target at a time.
pub(super) const TARGET_VIEW_BYTES: u64 = 1 << 20;

/// How many targets each view of targets holds: all of them in one view when stored as they
/// are (a view may be any length); compressed, as many as fit in [`TARGET_VIEW_BYTES`] (at
/// least one). `per_target` is one target's bytes.
pub(super) fn targets_per_view(targets: usize, per_target: u64, compressed: bool) -> usize {
    if compressed {
        ((TARGET_VIEW_BYTES / per_target.max(1)) as usize).clamp(1, targets.max(1))
    } else {
        targets.max(1)
    }
}

/// One morph target's bytes: POSITION deltas for `points`, NORMAL deltas for `vertices`.
pub(super) fn target_bytes(points: usize, vertices: usize) -> u64 {
    12 * (points + vertices) as u64
}

/// The compressed size of each view under `--compress` (see [`crate::gltf::plan::CompressedLen`]).
pub(super) type CompressedLen<'a> = crate::gltf::plan::CompressedLen<'a, Content>;

/// The counts that fix every view's size.
#[derive(Clone, Copy, Debug)]
struct Counts {
    vertices: usize,
    /// Positions stored: every vertex's, or a bare sheet's front face's.
    points: usize,
    frames: usize,
    wide_indices: bool,
    weights: Stored,
}

impl Counts {
    /// How `--compress` stores `content` (`None`: as it is; images, compressed already).
    ///
    /// Positions, normals and their deltas are floats rounded for the exponential filter
    /// (see [`super::meshopt`]); UVs 16-bit normalized integers; indices, times and weights
    /// exactly as they are.
    fn form(&self, content: Content) -> Option<Layout> {
        let index_stride = |wide: bool| if wide { 4 } else { 2 };
        let (mode, filter, count, stride) = match content {
            Content::Indices { triangles, .. } => (
                Mode::Triangles,
                Filter::None,
                3 * triangles,
                index_stride(self.wide_indices),
            ),
            Content::Positions => (Mode::Attributes, Filter::Exponential, self.points, 12),
            Content::Normals => (Mode::Attributes, Filter::Exponential, self.vertices, 12),
            Content::Targets { count, .. } => (
                Mode::Attributes,
                Filter::Exponential,
                count * (self.points + self.vertices),
                12,
            ),
            Content::Uvs => (Mode::Attributes, Filter::None, self.vertices, 4),
            Content::Image(_) => return None,
            Content::Times => (Mode::Attributes, Filter::None, self.frames, 4),
            Content::Weights => (Mode::Attributes, Filter::None, self.dense_weights(), 4),
            Content::WeightIndices => {
                let (entries, wide) = self.sparse_weights();
                (Mode::Indices, Filter::None, entries, index_stride(wide))
            }
            Content::WeightValues => (Mode::Attributes, Filter::None, self.sparse_weights().0, 4),
        };
        Some(Layout {
            mode,
            filter,
            count,
            stride,
        })
    }

    /// The bytes of `content` stored as it is (images aside, whose sizes are given).
    fn plain_bytes(&self, content: Content) -> u64 {
        let index = |wide: bool| if wide { 4 } else { 2 };
        let (verts, points) = (self.vertices as u64, self.points as u64);
        match content {
            Content::Indices { triangles, .. } => 3 * triangles as u64 * index(self.wide_indices),
            Content::Positions => 12 * points,
            Content::Normals => 12 * verts,
            Content::Targets { count, .. } => count as u64 * target_bytes(self.points, self.vertices),
            Content::Uvs => 8 * verts,
            Content::Image(_) => unreachable!("an image's size is its file's"),
            Content::Times => 4 * self.frames as u64,
            Content::Weights => 4 * self.dense_weights() as u64,
            Content::WeightIndices => {
                let (entries, wide) = self.sparse_weights();
                entries as u64 * index(wide)
            }
            Content::WeightValues => 4 * self.sparse_weights().0 as u64,
        }
    }

    /// The floats of a dense weights output (0 if sparse).
    fn dense_weights(&self) -> usize {
        match self.weights {
            Stored::Dense { count } => count,
            Stored::Sparse { .. } => 0,
        }
    }

    /// The entries of a sparse weights output and whether their indices are 32-bit.
    fn sparse_weights(&self) -> (usize, bool) {
        match self.weights {
            Stored::Sparse { entries, wide } => (entries, wide),
            Stored::Dense { .. } => (0, false),
        }
    }
}

/// The page's buffer: its views laid out, and the mesh's counts the JSON and the writer need.
#[derive(Clone, Debug)]
pub(super) struct PagePlan {
    /// The views, in the order they are written.
    pub(super) buffer: BufferPlan<Content>,
    /// Whether indices are 32-bit.
    pub(super) wide_indices: bool,
    /// Vertices of the mesh.
    pub(super) vertices: usize,
    /// Keys: the base shape and one morph target for each of the others.
    pub(super) frames: usize,
    /// Morph targets: one a key but the first, or those of a basis.
    pub(super) targets: usize,
    /// For a bare sheet, whose two faces lie at the same places: the vertices of one face.
    /// Then positions and position deltas are stored for the front face only, and the back
    /// face's primitive shares them (its normals and UVs are its own, in the second half of
    /// those views).
    pub(super) shared_face: Option<usize>,
}

impl PagePlan {
    /// The layout for a mesh of `size` over `frames` keys and `targets` morph targets (one a
    /// key but the first, or a basis's) whose weights are stored as
    /// `weights` says, with images of `images` bytes embedded after the UVs (none for a `.gltf`,
    /// whose images are files of their own); under `--compress`, with every other view
    /// compressed to the bytes `compressed` gives.
    pub(super) fn new(
        size: &MeshSize,
        frames: usize,
        targets: usize,
        weights: Stored,
        images: &[u64],
        compressed: Option<CompressedLen>,
    ) -> PagePlan {
        let wide = wide_indices(size.vertices);
        let shared_face = shared_face(size);
        let counts = Counts {
            vertices: size.vertices,
            // Positions: the front face's alone when the back shares them.
            points: shared_face.unwrap_or(size.vertices),
            frames,
            wide_indices: wide,
            weights,
        };
        let mut contents: Vec<Content> = size
            .present_parts()
            .map(|(part, triangles)| Content::Indices { part, triangles })
            .collect();
        contents.extend([Content::Positions, Content::Normals, Content::Uvs]);
        contents.extend((0..images.len()).map(Content::Image));
        contents.push(Content::Times);
        match weights {
            Stored::Dense { .. } => contents.push(Content::Weights),
            Stored::Sparse { .. } => contents.extend([Content::WeightIndices, Content::WeightValues]),
        }
        let per_view = targets_per_view(
            targets,
            target_bytes(counts.points, counts.vertices),
            compressed.is_some(),
        );
        contents.extend((0..targets).step_by(per_view).map(|first| Content::Targets {
            first,
            count: per_view.min(targets - first),
        }));
        // Views that several accessors read (one a vertex set) state their elements' size;
        // compressed, UVs are 16-bit normalized integers.
        let sets = if shared_face.is_some() { 2 } else { 1 };
        let uv_size = if compressed.is_some() { 4 } else { 8 };
        let specs = contents.into_iter().map(|content| {
            let bytes = match content {
                Content::Image(i) => images[i],
                _ => counts.plain_bytes(content),
            };
            let spec = ViewSpec::new(content, bytes, counts.form(content));
            let (target, stride) = match content {
                Content::Indices { .. } => (Some(Target::ElementArrayBuffer), None),
                Content::Normals => (Some(Target::ArrayBuffer), (sets > 1).then_some(12)),
                Content::Uvs => (Some(Target::ArrayBuffer), (sets > 1).then_some(uv_size)),
                Content::Positions => (Some(Target::ArrayBuffer), None),
                Content::Targets { .. } => (Some(Target::ArrayBuffer), Some(12)),
                Content::Image(_)
                | Content::Times
                | Content::Weights
                | Content::WeightIndices
                | Content::WeightValues => (None, None),
            };
            let spec = spec.stride(stride);
            match target {
                Some(t) => spec.target(t),
                None => spec,
            }
        });
        PagePlan {
            buffer: BufferPlan::new(specs, compressed),
            wide_indices: wide,
            vertices: size.vertices,
            frames,
            targets,
            shared_face,
        }
    }

    /// The buffer's length in bytes, padding included.
    pub(super) fn len(&self) -> u64 {
        self.buffer.len()
    }

    /// Every view, in the order they are written.
    pub(super) fn views(&self) -> &[View<Content>] {
        self.buffer.views()
    }
}

/// Every view's bitstream under `--compress`, by the content it holds (images, stored as
/// they are, have none).
pub(super) struct Packed(pub(super) Vec<(Content, Compressed)>);

impl Packed {
    /// The bitstream of the view holding `content`; `None` for an image.
    pub(super) fn get(&self, content: Content) -> Option<&Compressed> {
        self.0.iter().find(|(c, _)| *c == content).map(|(_, c)| c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::gltf::plan::pad4;
    use crate::page::{Grid, Page, PageSize};

    /// The dense weights of 4 LINEAR keys.
    const WEIGHTS: Stored = Stored::Dense { count: 12 };

    fn size(cols: u32, rows: u32, thickness: f64) -> MeshSize {
        MeshSize::of(
            &Page::new(PageSize::default(), Grid { cols, rows }).unwrap(),
            thickness,
        )
    }

    #[test]
    fn dense_weights_take_one_view_and_sparse_ones_two() {
        let views = |weights| {
            let plan = PagePlan::new(&size(3, 5, 1e-4), 4, 3, weights, &[], None);
            plan.views()
                .iter()
                .filter(|v| {
                    matches!(
                        v.content,
                        Content::Weights | Content::WeightIndices | Content::WeightValues
                    )
                })
                .map(|v| (v.content, v.bytes))
                .collect::<Vec<_>>()
        };
        assert_eq!(views(WEIGHTS), vec![(Content::Weights, 48)]);
        let sparse = Stored::Sparse {
            entries: 3,
            wide: false,
        };
        assert_eq!(
            views(sparse),
            vec![(Content::WeightIndices, 6), (Content::WeightValues, 12)]
        );
    }

    #[test]
    fn views_follow_each_other_aligned_and_fill_the_buffer() {
        for (size, images) in [
            (size(1, 1, 0.0), vec![]),
            (size(3, 5, 1e-4), vec![5, 8]),
            (size(200, 200, 0.0), vec![1]),
        ] {
            let plan = PagePlan::new(&size, 4, 3, WEIGHTS, &images, None);
            let mut end = 0;
            for view in plan.views() {
                assert_eq!(view.offset, end, "{view:?}");
                assert_eq!(view.offset % 4, 0);
                end = view.offset + view.bytes + view.padding() as u64;
            }
            assert_eq!(end, plan.len());
            let parts = plan
                .views()
                .iter()
                .filter(|v| matches!(v.content, Content::Indices { .. }))
                .count();
            assert_eq!(parts, size.present_parts().count());
            // The three targets share one view.
            assert_eq!(plan.views().len(), parts + 3 + images.len() + 2 + 1);
            let targets = plan.views().last().unwrap();
            assert_eq!(targets.content, Content::Targets { first: 0, count: 3 });
            let points = plan.shared_face.unwrap_or(size.vertices);
            assert_eq!(targets.bytes, 3 * 12 * (points + size.vertices) as u64);
        }
    }

    #[test]
    fn indices_widen_past_65535_vertices() {
        // 200 × 200 quads: 2 × 201² = 80802 vertices.
        let plan = PagePlan::new(&size(200, 200, 0.0), 2, 1, WEIGHTS, &[], None);
        assert!(plan.wide_indices);
        let Content::Indices { triangles, .. } = plan.views()[0].content else {
            panic!("indices first")
        };
        assert_eq!(plan.views()[0].bytes, 12 * triangles as u64);
        assert!(!PagePlan::new(&size(24, 36, 0.0), 2, 1, WEIGHTS, &[], None).wide_indices);
    }

    #[test]
    fn compressed_views_have_a_place_in_the_fallback_buffer_and_images_stay_as_they_are() {
        for size in [size(3, 5, 1e-4), size(24, 36, 0.0)] {
            // Every view compresses to 5 bytes but the images (7 and 9 bytes).
            let plan = PagePlan::new(&size, 4, 3, WEIGHTS, &[7, 9], Some(&|_, _| 5));
            let (mut end, mut fallback) = (0, 0);
            for view in plan.views() {
                assert_eq!(view.offset, end, "{view:?}");
                end = view.offset + pad4(view.bytes);
                match (view.content, view.compressed) {
                    (Content::Image(i), None) => assert_eq!(view.bytes, [7, 9][i]),
                    (_, Some(unpacked)) => {
                        assert_eq!(view.bytes, 5);
                        assert_eq!(unpacked.offset, fallback, "{view:?}");
                        fallback += pad4(unpacked.layout.bytes());
                    }
                    _ => panic!("{view:?}"),
                }
            }
            assert_eq!((plan.len(), plan.buffer.fallback_len()), (end, Some(fallback)));
            let uvs = plan.views().iter().find(|v| v.content == Content::Uvs).unwrap();
            assert_eq!(uvs.compressed.unwrap().layout.bytes(), 4 * size.vertices as u64);
            let positions = plan
                .views()
                .iter()
                .find(|v| v.content == Content::Positions)
                .unwrap();
            let points = plan.shared_face.unwrap_or(size.vertices);
            assert_eq!(positions.compressed.unwrap().layout.count, points);
        }
    }

    #[test]
    fn compressed_targets_share_views_of_at_most_a_mebibyte_decoded() {
        for (size, frames) in [
            (size(2, 2, 1e-4), 3001),
            (size(24, 36, 1e-4), 18),
            (size(512, 720, 0.0), 5),
        ] {
            let plan = PagePlan::new(&size, frames, frames - 1, WEIGHTS, &[], Some(&|_, _| 5));
            let points = plan.shared_face.unwrap_or(size.vertices);
            let per_target = target_bytes(points, size.vertices);
            let mut next = 0;
            for view in plan.views() {
                if let Content::Targets { first, count } = view.content {
                    assert_eq!(first, next, "{view:?}");
                    let decoded = view.compressed.unwrap().layout.bytes();
                    assert_eq!(decoded, count as u64 * per_target);
                    assert!(count == 1 || decoded <= TARGET_VIEW_BYTES, "{view:?}");
                    next += count;
                }
            }
            assert_eq!(next, frames - 1);
            let views = plan
                .views()
                .iter()
                .filter(|v| matches!(v.content, Content::Targets { .. }))
                .count();
            // As few views as the limit allows.
            assert_eq!(
                views,
                (frames - 1).div_ceil(targets_per_view(frames - 1, per_target, true))
            );
            assert!(
                views < frames - 1 || per_target > TARGET_VIEW_BYTES / 2,
                "{views} views"
            );
        }
    }
}
