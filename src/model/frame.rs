//! A page's shape at one instant ([`FrameBuf`]: its grid's positions and normals, page
//! frame) and how far it is from a perfect, unstretched page above the book
//! ([`FrameMetrics`], [`measure`]).

use crate::curl::{self, CurlParams};
use crate::page::Page;
use glam::{DVec2, Vec3};

/// Positions and front normals of one side's grid vertices at one instant, page frame.
#[derive(Clone, Debug, Default)]
pub struct FrameBuf {
    /// Deformed positions, in grid vertex order (see [`crate::page`]).
    pub positions: Vec<Vec3>,
    /// Unit normals of the front side; the back's are their negatives.
    pub normals: Vec<Vec3>,
}

/// How far one frame is from a perfect, unstretched page above the book.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrameMetrics {
    /// The largest relative change of any triangle edge's length from its rest length, on
    /// the paper: the page's mid-surface, which the curl keeps unstretched up to the chord
    /// error of flat triangles.
    pub max_edge_error: f64,
    /// The same on the faces as written: for a page with thickness, its two faces, offset
    /// ±h/2 along the normal, bend by about κh/2 more than the paper; for a bare sheet, the
    /// paper's [`FrameMetrics::max_edge_error`].
    pub max_face_edge_error: f64,
    /// The lowest height z' of any vertex above the book plane, in metres (negative: below).
    pub min_height: f64,
    /// The largest wrap angle β of any point, in radians (π: half way round the cone).
    pub max_wrap: f64,
}

impl FrameMetrics {
    /// The worst of two sets of metrics.
    #[must_use]
    pub fn worst(self, other: FrameMetrics) -> FrameMetrics {
        FrameMetrics {
            max_edge_error: self.max_edge_error.max(other.max_edge_error),
            max_face_edge_error: self.max_face_edge_error.max(other.max_face_edge_error),
            min_height: self.min_height.min(other.min_height),
            max_wrap: self.max_wrap.max(other.max_wrap),
        }
    }
}

/// Edge errors compare every unique triangle edge ([`Page::edges`]) with its exact rest
/// length; the wrap angle is the exact one for `params` at the lower outer corner, where it
/// is largest.
///
/// The edges are walked as slices of whole rows (each row against itself shifted by one
/// vertex, against the row above, and against the row above shifted by one) rather than
/// through [`Page::edges`], so that the comparison vectorises: this runs on every frame.
///
/// # Panics
/// If `positions` does not hold one point per grid vertex.
#[must_use]
pub fn measure(page: &Page, positions: &[Vec3], params: CurlParams) -> FrameMetrics {
    assert_eq!(positions.len(), page.grid_vertex_count());
    let grid = page.grid();
    let (cols, rows) = (grid.cols as usize, grid.rows as usize);
    let size = page.size();
    let (dx, dy) = (size.width / cols as f64, size.height / rows as f64);
    let diagonal = dx.hypot(dy);
    let stride = cols + 1;
    let mut max_edge_error = 0.0f64;
    for j in 0..=rows {
        let row = &positions[j * stride..(j + 1) * stride];
        max_edge_error = max_edge_error.max(max_relative_error(&row[..cols], &row[1..], dx));
        if j < rows {
            let up = &positions[(j + 1) * stride..(j + 2) * stride];
            max_edge_error = max_edge_error.max(max_relative_error(row, up, dy));
            max_edge_error = max_edge_error.max(max_relative_error(&row[..cols], &up[1..], diagonal));
        }
    }
    let min_height = positions.iter().map(|p| p.z).fold(f32::INFINITY, f32::min);
    let max_wrap = curl::wrap_angle(DVec2::new(size.width, 0.0), params.theta, params.apex_y);
    FrameMetrics {
        max_edge_error,
        max_face_edge_error: max_edge_error,
        min_height: f64::from(min_height),
        max_wrap,
    }
}

/// The largest |‖aᵢ − bᵢ‖ − rest| / rest over pairs.
///
/// In `f32`, with eight independent running maxima and plain comparisons (no NaN-aware
/// `max`), so that the loop vectorises: this runs on every edge of every frame. Its own
/// rounding is about 3e-7 of the result's scale, far below the errors it measures; the test
/// suite checks lengths in `f64` on the re-imported files.
fn max_relative_error(a: &[Vec3], b: &[Vec3], rest: f64) -> f64 {
    const LANES: usize = 8;
    let rest32 = rest as f32;
    let error = |p: Vec3, q: Vec3| {
        let d = p - q;
        ((d.x * d.x + d.y * d.y + d.z * d.z).sqrt() - rest32).abs()
    };
    let mut lanes = [0.0f32; LANES];
    let whole = a.len().min(b.len()) / LANES * LANES;
    for (ca, cb) in a[..whole].chunks_exact(LANES).zip(b[..whole].chunks_exact(LANES)) {
        for l in 0..LANES {
            let e = error(ca[l], cb[l]);
            if e > lanes[l] {
                lanes[l] = e;
            }
        }
    }
    let tail = a[whole..].iter().zip(&b[whole..]).map(|(p, q)| error(*p, *q));
    f64::from(lanes.into_iter().chain(tail).fold(0.0, f32::max)) / rest
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::page::{Grid, PageSize};

    /// The largest relative edge change over [`Page::edges`], in `f64`, and the kind of the
    /// edge that has it (0 along x, 1 along y, 2 diagonal).
    fn by_edges(page: &Page, positions: &[Vec3]) -> (f64, usize) {
        let rest = page.rest_points();
        let stride = page.grid().cols + 1;
        page.edges()
            .map(|(a, b)| {
                let (a, b) = (a as usize, b as usize);
                let length = positions[a].as_dvec3().distance(positions[b].as_dvec3());
                let at_rest = rest[a].distance(rest[b]);
                let kind = match b - a {
                    1 => 0,
                    d if d == stride as usize => 1,
                    _ => 2,
                };
                ((length - at_rest).abs() / at_rest, kind)
            })
            .fold((0.0, 3), |w, e| if e.0 > w.0 { e } else { w })
    }

    #[test]
    fn measure_walks_the_pages_edges() {
        let page = Page::new(PageSize::default(), Grid { cols: 5, rows: 7 }).unwrap();
        let rest = page.rest_points();
        let mut seed = 12345u64;
        let mut next = move || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut kinds = [0; 3];
        for _ in 0..60 {
            // Each vertex moved by its own few tenths of a millimetre: the worst edge is a
            // different one, of each kind in turn.
            let positions: Vec<Vec3> = rest
                .iter()
                .map(|p| {
                    Vec3::new(
                        (p.x + 4e-4 * next()) as f32,
                        (p.y + 4e-4 * next()) as f32,
                        (4e-4 * next()) as f32,
                    )
                })
                .collect();
            let (want, kind) = by_edges(&page, &positions);
            kinds[kind] += 1;
            let got = measure(&page, &positions, CurlParams::REST).max_edge_error;
            assert!(
                (got - want).abs() <= 1e-4 * want,
                "{got} vs {want} (edge kind {kind})"
            );
        }
        assert!(kinds.iter().all(|&k| k > 0), "worst edges by kind: {kinds:?}");
    }
}
