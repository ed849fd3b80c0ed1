//! The binary buffer's layout, worked out once: every buffer view in the order it is
//! written, with its offset, length and content. The JSON's buffer views and accessors, the
//! binary writer and the size estimate all read it.

use crate::mesh::{MeshSize, Part};

/// `n` rounded up to a multiple of 4: every buffer view starts 4-byte aligned.
pub(super) fn pad4(n: u64) -> u64 {
    (n + 3) & !3
}

/// Whether vertex indices need 32 bits (16-bit indices may not use 65535, the restart value).
pub(super) fn wide_indices(vertices: usize) -> bool {
    vertices > usize::from(u16::MAX)
}

/// What a buffer view holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Content {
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
    /// Texture coordinates: `f32` u, v per vertex.
    Uvs,
    /// An embedded image, by its index among the images: the file's bytes.
    Image(usize),
    /// The animation's keyframe times: one `f32` per key.
    Times,
    /// The indices of the weights output's non-zero entries (see [`super::weights`]).
    WeightIndices,
    /// Their values, `f32`.
    WeightValues,
    /// Morph target k (key k + 1: the first key's shape is the base), POSITION deltas from
    /// the base.
    TargetPositions(usize),
    /// Morph target k, NORMAL deltas from the base.
    TargetNormals(usize),
}

/// One buffer view: where it starts in the buffer, how many bytes it holds (before its
/// padding) and what.
#[derive(Clone, Copy, Debug)]
pub(super) struct View {
    pub(super) content: Content,
    pub(super) offset: u64,
    pub(super) bytes: u64,
}

impl View {
    /// The zero bytes written after the view's data, up to the next 4-byte boundary.
    pub(super) fn padding(&self) -> usize {
        (pad4(self.bytes) - self.bytes) as usize
    }
}

/// Every buffer view of the asset's one buffer, in the order they are written.
#[derive(Clone, Debug)]
pub(super) struct BufferPlan {
    views: Vec<View>,
    len: u64,
    /// Whether indices are 32-bit.
    pub(super) wide_indices: bool,
    /// Vertices of the mesh.
    pub(super) vertices: usize,
    /// Keys: the base shape and one morph target for each of the others.
    pub(super) frames: usize,
    /// For a bare sheet, whose two faces lie at the same places: the vertices of one face.
    /// Then positions and position deltas are stored for the front face only, and the back
    /// face's primitive shares them (its normals and UVs are its own, in the second half of
    /// those views).
    pub(super) shared_face: Option<usize>,
}

/// The bytes of the weights output's sparse entries: indices, then values.
#[derive(Clone, Copy, Debug)]
pub(super) struct WeightBytes {
    pub(super) indices: u64,
    pub(super) values: u64,
}

impl BufferPlan {
    /// The layout for a mesh of `size` over `frames` keys whose weights take `weights`, with
    /// images of `images` bytes embedded after the UVs (none for a `.gltf`, whose images are
    /// files of their own).
    pub(super) fn new(size: &MeshSize, frames: usize, weights: WeightBytes, images: &[u64]) -> BufferPlan {
        let verts = size.vertices as u64;
        let wide = wide_indices(size.vertices);
        let vec3 = 12 * verts;
        let shared_face = size
            .present_parts()
            .all(|(p, _)| p != Part::Rim)
            .then_some(size.grid_vertices);
        // Positions: the front face's alone when the back shares them.
        let points = shared_face.map_or(vec3, |g| 12 * g as u64);
        let mut contents: Vec<(Content, u64)> = size
            .present_parts()
            .map(|(part, triangles)| {
                let bytes = 3 * triangles as u64 * if wide { 4 } else { 2 };
                (Content::Indices { part, triangles }, bytes)
            })
            .collect();
        contents.extend([
            (Content::Positions, points),
            (Content::Normals, vec3),
            (Content::Uvs, 8 * verts),
        ]);
        contents.extend(images.iter().enumerate().map(|(i, &b)| (Content::Image(i), b)));
        let f = frames as u64;
        contents.extend([
            (Content::Times, 4 * f),
            (Content::WeightIndices, weights.indices),
            (Content::WeightValues, weights.values),
        ]);
        for k in 0..frames - 1 {
            contents.extend([
                (Content::TargetPositions(k), points),
                (Content::TargetNormals(k), vec3),
            ]);
        }
        let mut offset = 0;
        let views = contents
            .into_iter()
            .map(|(content, bytes)| {
                let view = View {
                    content,
                    offset,
                    bytes,
                };
                offset += pad4(bytes);
                view
            })
            .collect();
        BufferPlan {
            views,
            len: offset,
            wide_indices: wide,
            vertices: size.vertices,
            frames,
            shared_face,
        }
    }

    /// The buffer's length in bytes, padding included.
    pub(super) fn len(&self) -> u64 {
        self.len
    }

    /// Every view, in the order they are written.
    pub(super) fn views(&self) -> &[View] {
        &self.views
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::page::{Grid, Page, PageSize};

    const WEIGHTS: WeightBytes = WeightBytes {
        indices: 6,
        values: 12,
    };

    fn size(cols: u32, rows: u32, thickness: f64) -> MeshSize {
        MeshSize::of(
            &Page::new(PageSize::default(), Grid { cols, rows }).unwrap(),
            thickness,
        )
    }

    #[test]
    fn views_follow_each_other_aligned_and_fill_the_buffer() {
        for (size, images) in [
            (size(1, 1, 0.0), vec![]),
            (size(3, 5, 1e-4), vec![5, 8]),
            (size(200, 200, 0.0), vec![1]),
        ] {
            let plan = BufferPlan::new(&size, 4, WEIGHTS, &images);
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
            assert_eq!(plan.views().len(), parts + 3 + images.len() + 3 + 2 * 3);
        }
    }

    #[test]
    fn indices_widen_past_65535_vertices() {
        // 200 × 200 quads: 2 × 201² = 80802 vertices.
        let plan = BufferPlan::new(&size(200, 200, 0.0), 2, WEIGHTS, &[]);
        assert!(plan.wide_indices);
        let Content::Indices { triangles, .. } = plan.views()[0].content else {
            panic!("indices first")
        };
        assert_eq!(plan.views()[0].bytes, 12 * triangles as u64);
        assert!(!BufferPlan::new(&size(24, 36, 0.0), 2, WEIGHTS, &[]).wide_indices);
    }
}
