//! Measuring frames against frame 0: edge lengths, lowest point, normal lengths.

use super::{Extreme, FrameReport, InspectError, Worst};
use glam::DVec3;

/// Working memory per vertex, in bytes, while a mesh is rebuilt and measured: the base
/// positions and normals, one frame's positions and normals, and the values of the accessor
/// being read (as `f64`, then as points), 24 bytes each.
const VERTEX_BYTES: u64 = 8 * 24;
/// Working memory per triangle, in bytes: the triangle and its indices as read, its three
/// edges before they are made unique (8 bytes each) and after (16 bytes each), rounded up.
const TRIANGLE_BYTES: u64 = 128;
/// Working memory per frame, in bytes: its report, label and time, rounded up.
const FRAME_BYTES: u64 = 256;

/// Refuses a mesh of `vertices` vertices (normals included), `triangles` triangles and
/// `frames` frames when rebuilding and measuring it would need more than
/// [`crate::limits::INSPECT_MEMORY_BYTES`]. Called with the counts a file declares, before
/// anything of that size is allocated.
pub(super) fn check_memory(vertices: u64, triangles: u64, frames: u64) -> Result<(), InspectError> {
    check_bytes(
        memory(vertices, triangles, frames),
        &format!("{vertices} vertices, {triangles} triangles and {frames} frames"),
    )
}

/// The working memory of rebuilding and measuring a mesh of `vertices` vertices (normals
/// included), `triangles` triangles and `frames` frames, bytes.
pub(super) fn memory(vertices: u64, triangles: u64, frames: u64) -> u64 {
    vertices
        .saturating_mul(VERTEX_BYTES)
        .saturating_add(triangles.saturating_mul(TRIANGLE_BYTES))
        .saturating_add(frames.saturating_mul(FRAME_BYTES))
}

/// Refuses `bytes` of working memory for `what` when they are over
/// [`crate::limits::INSPECT_MEMORY_BYTES`].
pub(super) fn check_bytes(bytes: u64, what: &str) -> Result<(), InspectError> {
    let budget = crate::limits::INSPECT_MEMORY_BYTES;
    if bytes > budget {
        return Err(InspectError::OverBudget {
            what: what.to_owned(),
            needed: bytes,
            budget,
        });
    }
    Ok(())
}

/// An edge `(a, b)` and its length in frame 0.
type Edge = (u32, u32, f64);

/// The unique edges of a mesh and their lengths in frame 0, and the frames measured so far.
///
/// Frames are pushed one at a time, so a reader can stream them: only frame 0's edge lengths
/// are kept.
pub(super) struct Frames {
    vertices: usize,
    /// Unique edges `(a, b)` with `a < b`, until frame 0 arrives.
    pending: Vec<(u32, u32)>,
    /// Edges with a finite, non-zero length in frame 0: `(a, b, length)`.
    edges: Vec<Edge>,
    unique_edges: usize,
    skipped_edges: usize,
    has_edges: bool,
    /// For a two-faced page: the vertices of one face (its twin on the other face is `g`
    /// further on), and the mid-surface's unique edges with their lengths in frame 0.
    faces: Option<(usize, Vec<Edge>)>,
    reports: Vec<FrameReport>,
}

impl Frames {
    /// A mesh of `vertices` vertices and these triangles (every index below `vertices`; the
    /// readers check that). No triangles: points only, no edge error.
    pub(super) fn new(vertices: usize, triangles: &[[u32; 3]]) -> Frames {
        let mut pending: Vec<(u32, u32)> = triangles
            .iter()
            .flat_map(|t| [(t[0], t[1]), (t[1], t[2]), (t[2], t[0])])
            .filter(|(a, b)| a != b)
            .map(|(a, b)| (a.min(b), a.max(b)))
            .collect();
        pending.sort_unstable();
        pending.dedup();
        Frames {
            vertices,
            unique_edges: pending.len(),
            has_edges: !triangles.is_empty(),
            pending,
            edges: Vec::new(),
            skipped_edges: 0,
            faces: None,
            reports: Vec::new(),
        }
    }

    /// Says that the mesh is a page with two faces in pagecurl's layout: vertex `i` of the
    /// front (`i < g`) and vertex `g + i` of the back are the same grid point, the faces its
    /// thickness apart (0 for a bare sheet). Then every frame is also measured on the paper
    /// itself, the mid-surface halfway between the faces ([`FrameReport::paper_edge_error`]):
    /// what the curl keeps unstretched, where the faces of a thick page bend by about κh/2.
    /// Ignored unless it is called before the first frame and the mesh has 2g vertices or
    /// more; dropped at frame 0 if the two faces are not a constant distance apart there, or
    /// coincide (a bare sheet, whose edge error is its paper's).
    pub(super) fn pair_faces(&mut self, g: usize) {
        if self.reports.is_empty() && g > 0 && 2 * g <= self.vertices {
            self.faces = Some((g, Vec::new()));
        }
    }

    /// Vertices per frame.
    pub(super) fn vertices(&self) -> usize {
        self.vertices
    }

    /// Unique triangle edges (two triangles sharing an edge count it once).
    pub(super) fn unique_edges(&self) -> usize {
        self.unique_edges
    }

    /// Edges left out of the edge error: zero or non-finite length in frame 0.
    pub(super) fn skipped_edges(&self) -> usize {
        self.skipped_edges
    }

    /// Measures the next frame. `positions` holds one point per vertex; `normals` is any list
    /// of normals (each is checked for unit length on its own), or `None` when the format
    /// has none.
    pub(super) fn push(
        &mut self,
        label: String,
        time: Option<f64>,
        positions: &[DVec3],
        normals: Option<&[DVec3]>,
    ) {
        debug_assert_eq!(positions.len(), self.vertices);
        let point = |i: u32| positions.get(i as usize).copied();
        let mid = |g: usize, i: u32| {
            let (a, b) = (positions.get(i as usize)?, positions.get(g + i as usize)?);
            Some(0.5 * (*a + *b))
        };
        if self.reports.is_empty()
            && let Some((g, rest)) = &mut self.faces
        {
            let g = *g;
            let gaps: Vec<f64> = (0..g).map(|i| positions[i].distance(positions[g + i])).collect();
            let (lo, hi) = gaps
                .iter()
                .fold((f64::INFINITY, 0.0f64), |(lo, hi), &d| (lo.min(d), hi.max(d)));
            // Faces that coincide are the paper itself: the edge error says it all.
            if hi > 1e-9 && hi - lo <= 1e-6 * (1.0 + hi) {
                for &(a, b) in &self.pending {
                    if (b as usize) < g
                        && let (Some(p), Some(q)) = (mid(g, a), mid(g, b))
                        && p.distance(q).is_finite()
                        && p.distance(q) > 0.0
                    {
                        rest.push((a, b, p.distance(q)));
                    }
                }
            } else {
                self.faces = None;
            }
        }
        if self.reports.is_empty() {
            for (a, b) in std::mem::take(&mut self.pending) {
                match (point(a), point(b)) {
                    (Some(p), Some(q)) if p.distance(q).is_finite() && p.distance(q) > 0.0 => {
                        self.edges.push((a, b, p.distance(q)));
                    }
                    _ => self.skipped_edges += 1,
                }
            }
        }
        let max_edge_error = self.has_edges.then(|| {
            let mut worst = 0.0f64;
            for &(a, b, rest) in &self.edges {
                if let (Some(p), Some(q)) = (point(a), point(b)) {
                    let length = p.distance(q);
                    if length.is_finite() {
                        worst = worst.max((length - rest).abs() / rest);
                    }
                }
            }
            worst
        });
        let paper_edge_error = self.faces.as_ref().map(|(g, rest)| {
            let mut worst = 0.0f64;
            for &(a, b, length0) in rest {
                if let (Some(p), Some(q)) = (mid(*g, a), mid(*g, b)) {
                    let length = p.distance(q);
                    if length.is_finite() {
                        worst = worst.max((length - length0).abs() / length0);
                    }
                }
            }
            worst
        });
        let finite: Vec<&DVec3> = positions.iter().filter(|p| p.is_finite()).collect();
        let min_height = finite.iter().map(|p| p.y).reduce(f64::min);
        let non_finite_positions = positions.len() - finite.len();
        let (max_normal_error, non_finite_normals) = match normals {
            None => (None, 0),
            Some(normals) => {
                let errors: Vec<f64> = normals
                    .iter()
                    .filter(|n| n.is_finite())
                    .map(|n| (n.length() - 1.0).abs())
                    .collect();
                let bad = normals.len() - errors.len();
                (errors.into_iter().reduce(f64::max), bad)
            }
        };
        self.reports.push(FrameReport {
            index: self.reports.len(),
            label,
            time,
            max_edge_error,
            paper_edge_error,
            min_height,
            max_normal_error,
            non_finite_positions,
            non_finite_normals,
            curl: None,
        });
    }

    /// The frames measured, in order.
    pub(super) fn finish(self) -> Vec<FrameReport> {
        self.reports
    }
}

/// The worst frame of each measure.
pub(super) fn worst(frames: &[FrameReport]) -> Worst {
    let pick = |value: fn(&FrameReport) -> Option<f64>, better: fn(f64, f64) -> bool| {
        let mut best: Option<Extreme> = None;
        for f in frames {
            if let Some(v) = value(f)
                && best.as_ref().is_none_or(|b| better(v, b.value))
            {
                best = Some(Extreme {
                    value: v,
                    frame: f.index,
                    label: f.label.clone(),
                });
            }
        }
        best
    };
    Worst {
        max_edge_error: pick(|f| f.max_edge_error, |a, b| a > b),
        paper_edge_error: pick(|f| f.paper_edge_error, |a, b| a > b),
        min_height: pick(|f| f.min_height, |a, b| a < b),
        max_normal_error: pick(|f| f.max_normal_error, |a, b| a > b),
        non_finite_frames: frames
            .iter()
            .filter(|f| f.non_finite_positions + f.non_finite_normals > 0)
            .count(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_over_the_budget_are_a_typed_refusal_naming_them() {
        match check_memory(1 << 40, 0, 2) {
            Err(InspectError::OverBudget { what, needed, budget }) => {
                assert_eq!(what, "1099511627776 vertices, 0 triangles and 2 frames");
                assert!(needed > budget && budget == crate::limits::INSPECT_MEMORY_BYTES);
            }
            other => panic!("not an OverBudget refusal: {other:?}"),
        }
        assert_eq!(check_memory(10, 10, 2), Ok(()));
    }

    #[test]
    fn a_stretched_edge_and_a_degenerate_one() {
        let tris = [[0, 1, 2], [2, 1, 0], [0, 0, 3]];
        let rest = [DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::ZERO];
        let mut frames = Frames::new(4, &tris);
        assert_eq!(frames.unique_edges(), 4, "01 12 02 shared once, 03; 00 dropped");
        frames.push("0".into(), None, &rest, None);
        assert_eq!(frames.skipped_edges(), 1, "0-3 has zero length at rest");
        let moved = [DVec3::ZERO, 2.0 * DVec3::X, DVec3::Y, DVec3::NAN];
        frames.push("1".into(), None, &moved, Some(&[DVec3::Y, 2.0 * DVec3::X]));
        let reports = frames.finish();
        assert_eq!(reports[0].max_edge_error, Some(0.0));
        // 0-1 doubles (error 1); 1-2 goes from √2 to √5.
        assert_eq!(reports[1].max_edge_error, Some(1.0));
        assert_eq!(reports[1].non_finite_positions, 1);
        assert_eq!(reports[1].min_height, Some(0.0));
        assert_eq!(reports[1].max_normal_error, Some(1.0));
        let worst = worst(&reports);
        assert_eq!(worst.max_edge_error.unwrap().frame, 1);
        assert_eq!(worst.non_finite_frames, 1);
    }
}
