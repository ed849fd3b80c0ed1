//! The leaf as [`Book::compress`] stores it: the page's packer ([`crate::gltf::pack`]) on the
//! leaf's mesh, the base shape and every morph target rounded and packed, and every key as a
//! reader decodes it, which the book's figures and checks are then taken on.
//!
//! Positions are rounded to the page's step (the playback bound times the shortest paper
//! edge, a quarter of the paper at most), and to a quarter of the clearance tolerance at
//! most ([`OVERLAP_TOLERANCE_M`]), so that a base shape and a target rounded by half a step
//! each keep a decoded leaf within the tolerance of where the exact one lies: the checks that
//! play the book then see its decoded leaves as clear as its exact ones.

use super::{Book, OVERLAP_TOLERANCE_M};
use crate::curl::CurlParams;
use crate::gltf::json::Bounds;
use crate::gltf::meshopt::{self, Compressed};
use crate::gltf::pack::{self, Packer};
use crate::keying::Bound;
use crate::model::frame::FrameMetrics;
use crate::model::mesh::MeshLayout;
use crate::page::Page;
use glam::{DVec3, Vec3};
use rayon::prelude::*;

/// The leaf's views that hold its shapes, packed.
pub(crate) struct PackedLeaf {
    /// The vertex order and steps the leaf's other views (triangles, UVs) are packed with.
    pub(crate) packer: Packer,
    /// The base shape's positions and normals.
    pub(crate) positions: Compressed,
    pub(crate) normals: Compressed,
    /// The base shape's positions' bounds, as decoded.
    pub(crate) base_bounds: Bounds,
    /// Each morph target's POSITION and NORMAL deltas, and its POSITION deltas' bounds as
    /// decoded.
    pub(crate) targets: Vec<(Compressed, Compressed, Bounds)>,
}

/// Every key of the leaf as decoded.
pub(crate) struct Decoded {
    /// The keyframes' metrics at their worst.
    pub(crate) metrics: FrameMetrics,
    /// Each key's paper (mid-surface) less the exact key's, at every grid vertex, page frame.
    pub(crate) paper_errors: Vec<Vec<Vec3>>,
    /// Each key's front then back grid vertices, in the leaf's own frame.
    pub(crate) faces: Vec<Vec<DVec3>>,
}

/// The step exponent of the leaf's positions: the page's, and a quarter of the clearance
/// tolerance at most.
fn position_exponent(page: &Page, book: &Book) -> i32 {
    let bound = book.max_error.unwrap_or(Bound::default().stretch);
    pack::position_exponent(page, book.thickness, bound)
        .min(meshopt::step_exponent(OVERLAP_TOLERANCE_M / 4.0))
}

impl PackedLeaf {
    /// The leaf of `mesh` on `page` with key shapes `shapes` (positions and normals, mesh
    /// order, output coordinates) at curl parameters `params`, packed; and as decoded.
    pub(crate) fn new(
        page: &Page,
        mesh: &MeshLayout,
        shapes: &[(Vec<Vec3>, Vec<Vec3>)],
        params: &[CurlParams],
        book: &Book,
    ) -> (PackedLeaf, Decoded) {
        let (packer, base) = Packer::new(mesh, None, position_exponent(page, book), &shapes[0]);
        let n = shapes.len();
        let g = page.grid_vertex_count();
        // The first and last keys are the base shape: the others are the targets.
        let keys: Vec<_> = (shapes.par_iter().zip(params).enumerate())
            .map(|(k, ((p, q), &params))| packer.key(mesh, p, q, params, (1..n - 1).contains(&k)))
            .collect();
        let mut targets = Vec::with_capacity(n.saturating_sub(2));
        let mut decoded = Decoded {
            metrics: keys[0].metrics,
            paper_errors: Vec::with_capacity(n),
            faces: Vec::with_capacity(n),
        };
        for key in keys {
            if let Some(words) = &key.target {
                let (positions, normals) = packer.target_views(words);
                targets.push((positions, normals, key.bounds));
            }
            decoded.metrics = decoded.metrics.worst(key.metrics);
            // The mesh lifts the mid-surface by half the paper, onto the plane it lies on.
            let lift = DVec3::new(0.0, 0.0, 0.5 * book.thickness);
            decoded.faces.push(
                (key.shown[..2 * g].iter())
                    .map(|&p| mesh.unmap(p).as_dvec3() - lift)
                    .collect(),
            );
            decoded.paper_errors.push(key.paper_error);
        }
        let leaf = PackedLeaf {
            packer,
            positions: base.positions,
            normals: base.normals,
            base_bounds: base.bounds,
            targets,
        };
        (leaf, decoded)
    }
}
