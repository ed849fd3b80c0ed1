//! What `--compress` stores of a page's mesh (a page's turn, or a book's leaf, which is a
//! page): the vertices in an order meshoptimizer's codecs compress well,
//! positions and normals rounded for the exponential filter, UVs as 16-bit integers, and each
//! view's bitstream (see [`super::meshopt`] for the codecs and why these steps). Everything
//! a decoder gets back is worked out here too, so that the accessors' bounds, the keyframe
//! metrics and the playback error are those of the file as decoded, not of the mesh before
//! rounding.
//!
//! Vertex order: the attribute codec stores each element as byte-wise differences from the
//! one before, and the index codec each triangle by the vertices it shares with recent ones.
//! Each face's vertices are stored column by column along the binding, where the turn
//! changes least from one vertex to the next, and its triangles quad by quad in the same
//! order; the back face as the front, the rim as the mesh has it. On the default turn this
//! takes two thirds of the bytes of rows across the page (1.6e5 against 2.7e5), and 5% fewer
//! than numbering the vertices as the triangles first use them (the order the index codec
//! prefers, which interleaves neighbouring columns); meshoptimizer's vertex cache order for
//! the triangles makes the indices larger still.

use super::json::{Bounds, bounds_of};
use super::meshopt::{self, Compressed, Filter, Layout, Mode};
use crate::model::frame::FrameMetrics;
use crate::model::mesh::{MeshLayout, Part};
use crate::page::Page;
use glam::Vec3;

/// The vertex order, the steps and the base shape as decoded: what every frame is packed
/// against.
pub(crate) struct Packer {
    /// `order[n]`: the mesh vertex stored n-th.
    order: Vec<u32>,
    /// `rank[v]`: where mesh vertex v is stored (the inverse of `order`).
    rank: Vec<u32>,
    /// Positions stored: every vertex's, or for a bare sheet the front face's (the back
    /// face's vertex set shares them).
    points: usize,
    /// Positions and their deltas are rounded to 2^this (metres).
    position_exponent: i32,
    /// Targets' normal deltas are rounded to 2^this ([`meshopt::NORMAL_EXPONENT`], or finer
    /// for targets that keys mix: [`Packer::finer_target_normals`]).
    target_normal_exponent: i32,
    /// The base shape as decoded, stored order: positions (`points` of them), normals.
    base: (Vec<Vec3>, Vec<Vec3>),
}

/// The base shape packed: its views' bitstreams, and its positions' exact bounds as decoded.
pub(crate) struct PackedBase {
    pub(crate) positions: Compressed,
    pub(crate) normals: Compressed,
    pub(crate) bounds: Bounds,
}

/// One key packed: its target's words as stored, POSITION then NORMAL deltas (none for the
/// first key, the base), the bounds of its POSITION deltas as decoded, and the key as decoded.
pub(crate) struct PackedKey {
    pub(crate) target: Option<Vec<u8>>,
    pub(crate) bounds: Bounds,
    /// The key's metrics, measured on the positions as decoded.
    pub(crate) metrics: FrameMetrics,
    /// How far the decoded paper (mid-surface) lies from the exact key at every grid
    /// vertex, page frame.
    pub(crate) paper_error: Vec<Vec3>,
    /// The key's positions as decoded (mesh order, output coordinates).
    pub(crate) shown: Vec<Vec3>,
}

/// The step exponent for positions: the largest power of two not above `max_error ×` the
/// shortest paper edge (see [`meshopt::position_exponent`]), and for a page with thickness
/// not above a quarter of it, so that the faces keep apart however thin the page.
pub(crate) fn position_exponent(page: &Page, thickness: f64, max_error: f64) -> i32 {
    let (size, grid) = (page.size(), page.grid());
    let edge = (size.width / f64::from(grid.cols)).min(size.height / f64::from(grid.rows));
    let exponent = meshopt::position_exponent(max_error, edge);
    if thickness > 0.0 {
        exponent.min(meshopt::step_exponent(thickness / 4.0))
    } else {
        exponent
    }
}

/// `values` rounded for the exponential filter at 2^`exponent`: the words to store, and the
/// values they decode to.
fn round(values: &[Vec3], exponent: i32) -> (Vec<u8>, Vec<Vec3>) {
    let flat: &[f32] = bytemuck::cast_slice(values);
    let words = meshopt::exponential(flat, 3, exponent);
    let decoded = words
        .chunks_exact(3)
        .map(|w| {
            Vec3::new(
                meshopt::exponential_value(w[0]),
                meshopt::exponential_value(w[1]),
                meshopt::exponential_value(w[2]),
            )
        })
        .collect();
    (bytemuck::cast_slice(&words).to_vec(), decoded)
}

/// `data`'s bitstream as `layout` stores it.
fn compressed(data: &[u8], layout: Layout) -> Compressed {
    meshopt::compress(data, layout)
}

/// The layout of `count` vec3s for the exponential filter.
fn vec3s(count: usize) -> Layout {
    Layout {
        mode: Mode::Attributes,
        filter: Filter::Exponential,
        count,
        stride: 12,
    }
}

/// Each face's quads column by column (along the binding), two triangles each: the key by
/// which a face's triangle sorts, from its smallest vertex (the quad's first corner, index
/// j (cols + 1) + i within the face).
fn quad_key(triangle: &[u32; 3], first: u32, cols: u32) -> (u32, u32) {
    let a = triangle.iter().min().expect("three vertices") - first;
    (a % (cols + 1), a / (cols + 1))
}

impl Packer {
    /// The packer for `layout`'s mesh (`shared_face`: a bare sheet's face, whose positions
    /// both faces share), positions at 2^`position_exponent`, and the base shape `base`
    /// (positions and normals, mesh order). Returns it with the base packed.
    pub(crate) fn new(
        layout: &MeshLayout,
        shared_face: Option<usize>,
        position_exponent: i32,
        base: &(Vec<Vec3>, Vec<Vec3>),
    ) -> (Packer, PackedBase) {
        let vertices = layout.vertex_count();
        let g = layout.page().grid_vertex_count();
        let (cols, rows) = (layout.page().grid().cols, layout.page().grid().rows);
        // Each face column by column, along the binding.
        let face = |v: usize| {
            let (i, j) = (v as u32 % (cols + 1), v as u32 / (cols + 1));
            i * (rows + 1) + j
        };
        // The back face as the front; the rim as the mesh has it.
        let rank: Vec<u32> = (0..vertices)
            .map(|v| match v {
                v if v < g => face(v),
                v if v < 2 * g => g as u32 + face(v - g),
                v => v as u32,
            })
            .collect();
        let mut order = vec![0; vertices];
        for (v, &n) in rank.iter().enumerate() {
            order[n as usize] = v as u32;
        }
        let points = shared_face.unwrap_or(vertices);
        let stored = |values: &[Vec3], count: usize| -> Vec<Vec3> {
            order[..count].iter().map(|&v| values[v as usize]).collect()
        };
        let (position_words, positions) = round(&stored(&base.0, points), position_exponent);
        let (normal_words, normals) = round(&stored(&base.1, vertices), meshopt::NORMAL_EXPONENT);
        let packed = PackedBase {
            positions: compressed(&position_words, vec3s(points)),
            normals: compressed(&normal_words, vec3s(vertices)),
            bounds: bounds_of(positions.iter().copied()),
        };
        let packer = Packer {
            order,
            rank,
            points,
            position_exponent,
            target_normal_exponent: meshopt::NORMAL_EXPONENT,
            base: (positions, normals),
        };
        (packer, packed)
    }

    /// One target's bytes as stored, decoded: POSITION and NORMAL deltas.
    pub(crate) fn target_bytes(&self) -> u64 {
        12 * (self.points + self.order.len()) as u64
    }

    /// The bitstream of consecutive targets' `words` (as [`Packer::key`] gives them, one
    /// target after the other).
    pub(crate) fn targets(&self, words: &[u8]) -> Compressed {
        let per_target = self.target_bytes() as usize;
        debug_assert_eq!(words.len() % per_target, 0);
        compressed(words, vec3s(words.len() / 12))
    }

    /// The bitstreams of one target's `words` (as [`Packer::key`] gives them) in two views:
    /// its POSITION deltas, and its NORMAL deltas.
    pub(crate) fn target_views(&self, words: &[u8]) -> (Compressed, Compressed) {
        debug_assert_eq!(words.len() as u64, self.target_bytes());
        let (positions, normals) = words.split_at(12 * self.points);
        (
            compressed(positions, vec3s(self.points)),
            compressed(normals, vec3s(self.order.len())),
        )
    }

    /// This packer, rounding targets' normal deltas `bits` finer: for targets that a key
    /// mixes, whose roundings add up.
    #[must_use]
    pub(crate) fn finer_target_normals(mut self, bits: i32) -> Packer {
        self.target_normal_exponent -= bits;
        self
    }

    /// The base as decoded: positions and normals, mesh order.
    pub(crate) fn decoded_base(&self) -> (Vec<Vec3>, Vec<Vec3>) {
        (0..self.order.len())
            .map(|v| (self.base.0[self.point(v)], self.base.1[self.rank[v] as usize]))
            .unzip()
    }

    /// Where mesh vertex `v`'s position is stored.
    fn point(&self, v: usize) -> usize {
        let n = self.rank[v] as usize;
        if n >= self.points { n - self.points } else { n }
    }

    /// Key `k` packed, from its positions and normals (mesh order, output coordinates) and
    /// its curl parameters: as a morph target (its deltas from the decoded base) when
    /// `target`, and as decoded.
    pub(crate) fn key(
        &self,
        layout: &MeshLayout,
        positions: &[Vec3],
        normals: &[Vec3],
        params: crate::curl::CurlParams,
        target: bool,
    ) -> PackedKey {
        let vertices = self.order.len();
        let (mut packed, mut bounds) = (None, (Vec::new(), Vec::new()));
        let shown: Vec<Vec3> = if target {
            let deltas: Vec<Vec3> = (self.order[..self.points].iter().zip(&self.base.0))
                .map(|(&v, b)| positions[v as usize] - *b)
                .collect();
            let (words, decoded) = round(&deltas, self.position_exponent);
            let normal_deltas: Vec<Vec3> = (self.order.iter().zip(&self.base.1))
                .map(|(&v, b)| normals[v as usize] - *b)
                .collect();
            let (normal_words, _) = round(&normal_deltas, self.target_normal_exponent);
            let mut target = words;
            target.extend_from_slice(&normal_words);
            packed = Some(target);
            bounds = bounds_of(decoded.iter().copied());
            (0..vertices)
                .map(|v| {
                    let n = self.point(v);
                    self.base.0[n] + decoded[n]
                })
                .collect()
        } else {
            (0..vertices).map(|v| self.base.0[self.point(v)]).collect()
        };
        let paper_error = paper_error(layout, &shown, positions);
        PackedKey {
            target: packed,
            bounds,
            metrics: decoded_metrics(layout, &shown, params),
            paper_error,
            shown,
        }
    }

    /// A part's `triangles` (mesh indices) as stored: renumbered, the faces' in quad order
    /// along the binding, numbered from the first vertex of their vertex set (`first`, mesh
    /// index: a bare sheet's back face is a set of its own); 32-bit when `wide`.
    pub(crate) fn triangles(&self, layout: &MeshLayout, part: Part, first: u32, wide: bool) -> Compressed {
        let g = layout.page().grid_vertex_count() as u32;
        let cols = layout.page().grid().cols;
        let mut triangles = layout.triangles(part).to_vec();
        match part {
            Part::Front => triangles.sort_by_key(|t| quad_key(t, 0, cols)),
            Part::Back => triangles.sort_by_key(|t| quad_key(t, g, cols)),
            Part::Rim => {}
        }
        // Each vertex set takes the same indices in both orders.
        let mut bytes = Vec::with_capacity(triangles.len() * if wide { 12 } else { 6 });
        for &v in triangles.iter().flatten() {
            let i = self.rank[v as usize] - first;
            if wide {
                bytes.extend_from_slice(&i.to_le_bytes());
            } else {
                bytes.extend_from_slice(&(i as u16).to_le_bytes());
            }
        }
        let layout = Layout {
            mode: Mode::Triangles,
            filter: Filter::None,
            count: 3 * triangles.len(),
            stride: if wide { 4 } else { 2 },
        };
        meshopt::compress(&bytes, layout)
    }

    /// Texture coordinates (mesh order) as stored: 16-bit normalized integers.
    pub(crate) fn uvs(&self, uvs: &[[f32; 2]]) -> Compressed {
        let bytes: Vec<u8> = (self.order.iter())
            .flat_map(|&v| {
                let [u, w] = uvs[v as usize];
                [
                    meshopt::unorm16(u).to_le_bytes(),
                    meshopt::unorm16(w).to_le_bytes(),
                ]
            })
            .flatten()
            .collect();
        let layout = Layout {
            mode: Mode::Attributes,
            filter: Filter::None,
            count: self.order.len(),
            stride: 4,
        };
        meshopt::compress(&bytes, layout)
    }
}

/// `data` stored exactly, `stride` bytes an element, in `mode`: animation data as
/// attributes, sparse indices as an index sequence.
pub(crate) fn exact(data: &[u8], mode: Mode, stride: usize) -> Compressed {
    let layout = Layout {
        mode,
        filter: Filter::None,
        count: data.len() / stride,
        stride,
    };
    meshopt::compress(data, layout)
}

/// How far the paper (the mid-surface, halfway between the faces of a thick page) of the
/// mesh `shown` lies from that of `exact`, at every grid vertex, page frame: both in mesh
/// order, output coordinates.
pub(crate) fn paper_error(layout: &MeshLayout, shown: &[Vec3], exact: &[Vec3]) -> Vec<Vec3> {
    let g = layout.page().grid_vertex_count();
    let thick = layout.half_thickness() > 0.0;
    let error = |v: usize| shown[v] - exact[v];
    (0..g)
        .map(|i| {
            layout.unmap(if thick {
                0.5 * (error(i) + error(g + i))
            } else {
                error(i)
            })
        })
        .collect()
}

/// The keyframe metrics of the decoded positions `shown` (mesh order, output coordinates),
/// at curl parameters `params`: measured as the exact frame's are
/// ([`crate::export::frames`]), in the page frame.
pub(crate) fn decoded_metrics(
    layout: &MeshLayout,
    shown: &[Vec3],
    params: crate::curl::CurlParams,
) -> FrameMetrics {
    let page = layout.page();
    let g = page.grid_vertex_count();
    let thick = layout.half_thickness() > 0.0;
    let placed: Vec<Vec3> = shown.iter().map(|&p| layout.unmap(p)).collect();
    // The paper: the mid-surface, halfway between the faces of a thick page.
    let paper: Vec<Vec3> = (0..g)
        .map(|i| {
            if thick {
                0.5 * (placed[i] + placed[g + i])
            } else {
                placed[i]
            }
        })
        .collect();
    let mut metrics = crate::model::frame::measure(page, &paper, params);
    metrics.min_height = f64::from(placed.iter().map(|p| p.z).fold(f32::INFINITY, f32::min));
    if thick {
        let flat = crate::curl::CurlParams::REST;
        let face = |range: std::ops::Range<usize>| {
            crate::model::frame::measure(page, &placed[range], flat).max_edge_error
        };
        metrics.max_face_edge_error = face(0..g).max(face(g..2 * g));
    }
    metrics
}
