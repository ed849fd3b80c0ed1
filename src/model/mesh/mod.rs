//! The exported mesh: how the page's grid becomes the vertices, triangles and UVs that every
//! writer emits, identically in every format.
//!
//! Vertex order: the front face's grid (G = (cols + 1)(rows + 1) vertices, in grid order),
//! then the back face's grid, then, for a page with thickness, the rim: four vertices per
//! boundary segment of the grid, going round the page counter-clockwise seen from the front
//! at rest (bottom edge, outer edge, top edge, binding edge).
//!
//! A page without thickness has its two faces at the same positions, with opposite normals.
//! A page of thickness h has its mid-surface (the curled grid, which stays isometric) lifted
//! by h/2 above the book and rotated about a binding line at that height, so that it rests on
//! the book (z ≥ 0) at both ends; its faces are offset by ±h/2 along the mid-surface's normal,
//! and the rim closes them.
//!
//! Right-to-left books mirror the whole page across the binding (x → −x in the page frame):
//! the page starts on the left and lands on the right. Triangles are wound the other way and
//! the two faces' UVs swap their u direction, so that nothing reads mirrored.

mod placement;

#[cfg(feature = "shader")]
pub(crate) use placement::check_thickness_range;
pub use placement::{Direction, Orientation, Placement, check_thickness};

use crate::model::frame::FrameBuf;
use crate::page::{Page, Side};
use glam::Vec3;

/// The parts of the mesh that get their own material.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// The face up at the start of the turn.
    Front,
    /// The face up at the end of the turn.
    Back,
    /// The edge of a page with thickness.
    Rim,
}

impl Part {
    /// The part's name, used for its material.
    #[must_use]
    pub fn name(self) -> &'static str {
        match self {
            Part::Front => "front",
            Part::Back => "back",
            Part::Rim => "rim",
        }
    }
}

/// One boundary segment of the grid, from grid vertex `a` to grid vertex `b`, going round the
/// page counter-clockwise seen from the front.
#[derive(Clone, Copy, Debug)]
struct Segment {
    a: u32,
    b: u32,
}

/// The counts of a [`MeshLayout`], known without building it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MeshSize {
    /// Vertices of one face's grid.
    pub grid_vertices: usize,
    /// All vertices: two faces and the rim.
    pub vertices: usize,
    /// All triangles.
    pub triangles: usize,
    /// Triangles of each part, in the order they are written.
    pub parts: [(Part, usize); 3],
}

impl MeshSize {
    /// The counts of the mesh of `page` with thickness `thickness` metres.
    #[must_use]
    pub fn of(page: &Page, thickness: f64) -> MeshSize {
        let grid = page.grid();
        // The rim: one segment per quad edge on the page's boundary.
        let segments = if thickness > 0.0 {
            2 * (grid.cols as usize + grid.rows as usize)
        } else {
            0
        };
        let face = page.triangle_count() / 2;
        MeshSize {
            grid_vertices: page.grid_vertex_count(),
            vertices: page.vertex_count() + 4 * segments,
            triangles: page.triangle_count() + 2 * segments,
            parts: [(Part::Front, face), (Part::Back, face), (Part::Rim, 2 * segments)],
        }
    }

    /// The parts present and their triangle counts, in the order they are written.
    pub fn present_parts(&self) -> impl Iterator<Item = (Part, usize)> + '_ {
        self.parts
            .iter()
            .copied()
            .filter(|(part, n)| *part != Part::Rim || *n > 0)
    }
}

/// The exported mesh of one page.
#[derive(Clone, Debug)]
pub struct MeshLayout {
    page: Page,
    orientation: Orientation,
    direction: Direction,
    half_thickness: f32,
    rim: Vec<Segment>,
    /// Each part with its triangles, in the order they are written.
    triangles: Vec<(Part, Vec<[u32; 3]>)>,
}

impl MeshLayout {
    /// The mesh of `page` as `placement` places it (thickness 0: two coincident faces, no
    /// rim).
    #[must_use]
    pub fn new(page: Page, placement: Placement) -> MeshLayout {
        let Placement {
            orientation,
            direction,
            thickness,
        } = placement;
        let rim = if thickness > 0.0 {
            boundary(&page)
        } else {
            Vec::new()
        };
        let triangles = part_triangles(&page, direction, &rim);
        MeshLayout {
            page,
            orientation,
            direction,
            half_thickness: (0.5 * thickness) as f32,
            rim,
            triangles,
        }
    }

    /// Maps an output vector (a difference of output positions, or a normal) back into the
    /// page frame: the inverse of the orientation and of a right-to-left page's mirroring.
    #[inline]
    #[must_use]
    pub fn unmap(&self, v: Vec3) -> Vec3 {
        let v = self.orientation.unmap(v);
        match self.direction {
            Direction::Ltr => v,
            Direction::Rtl => Vec3::new(-v.x, v.y, v.z),
        }
    }

    /// Half the page's thickness, metres (0 for a bare sheet).
    #[must_use]
    pub fn half_thickness(&self) -> f32 {
        self.half_thickness
    }

    /// The page.
    #[must_use]
    pub fn page(&self) -> &Page {
        &self.page
    }

    /// All vertices: two faces and the rim.
    #[must_use]
    pub fn vertex_count(&self) -> usize {
        self.page.vertex_count() + 4 * self.rim.len()
    }

    /// All triangles.
    #[must_use]
    pub fn triangle_count(&self) -> usize {
        self.page.triangle_count() + 2 * self.rim.len()
    }

    /// The counts of this mesh.
    #[must_use]
    pub fn size(&self) -> MeshSize {
        let face = self.page.triangle_count() / 2;
        MeshSize {
            grid_vertices: self.page.grid_vertex_count(),
            vertices: self.vertex_count(),
            triangles: self.triangle_count(),
            parts: [
                (Part::Front, face),
                (Part::Back, face),
                (Part::Rim, 2 * self.rim.len()),
            ],
        }
    }

    /// The parts present, in the order their triangles are written.
    #[must_use]
    pub fn parts(&self) -> Vec<Part> {
        self.triangles.iter().map(|(part, _)| *part).collect()
    }

    /// The triangles of one part, counter-clockwise seen from outside (empty for a part the
    /// page does not have).
    #[must_use]
    pub fn triangles(&self, part: Part) -> &[[u32; 3]] {
        self.triangles
            .iter()
            .find(|(p, _)| *p == part)
            .map_or(&[], |(_, t)| t.as_slice())
    }

    /// Texture coordinates of every vertex (glTF convention: origin top-left, v down).
    ///
    /// The rim takes the front face's coordinates of its boundary vertices.
    #[must_use]
    pub fn uvs(&self) -> Vec<[f32; 2]> {
        let (front, back) = match self.direction {
            Direction::Ltr => (Side::Front, Side::Back),
            // Mirrored: each face reads with the binding on the other side.
            Direction::Rtl => (Side::Back, Side::Front),
        };
        let mut uvs = self.page.uvs(front);
        uvs.extend(self.page.uvs(back));
        let front_uvs = uvs[..self.page.grid_vertex_count()].to_vec();
        for s in &self.rim {
            let (a, b) = (front_uvs[s.a as usize], front_uvs[s.b as usize]);
            uvs.extend([a, b, b, a]);
        }
        uvs
    }

    /// The largest relative edge-length error of the two faces of a page with thickness in
    /// `frame` (measured as every frame is), or `None` for a bare sheet, whose faces are
    /// the mid-surface itself. The faces are measured in the page frame: placement and
    /// mirroring are rigid and change no length.
    #[must_use]
    pub fn face_edge_error(&self, frame: &FrameBuf) -> Option<f64> {
        let h = self.half_thickness;
        if h == 0.0 {
            return None;
        }
        let flat = crate::curl::CurlParams::REST;
        let mut face = Vec::with_capacity(frame.positions.len());
        let mut worst = 0.0f64;
        for sign in [1.0f32, -1.0] {
            face.clear();
            face.extend(
                frame
                    .positions
                    .iter()
                    .zip(&frame.normals)
                    .map(|(p, n)| *p + sign * h * *n),
            );
            worst = worst.max(crate::model::frame::measure(&self.page, &face, flat).max_edge_error);
        }
        Some(worst)
    }

    /// Output positions and normals (in output coordinates) of every vertex for one frame of
    /// the mid-surface (page frame, as [`crate::Animation::sample_into`] gives it). Returns
    /// the lowest height of any vertex above the book plane, in metres.
    ///
    /// # Panics
    /// If the buffers do not hold [`MeshLayout::vertex_count`] vertices, or `frame` one per
    /// grid vertex.
    pub fn fill(&self, frame: &FrameBuf, positions: &mut [Vec3], normals: &mut [Vec3]) -> f32 {
        assert!(positions.len() == self.vertex_count() && normals.len() == self.vertex_count());
        self.fill_with(frame, |i, p, n| {
            positions[i] = p;
            normals[i] = n;
        })
    }

    /// [`MeshLayout::fill`], handing each vertex's index, position and normal to `emit`
    /// instead of storing them, so that a writer can turn them into what it writes (deltas,
    /// bounds) in the same pass over memory. Vertices come in index order.
    ///
    /// # Panics
    /// If `frame` does not hold one point per grid vertex.
    #[inline]
    pub fn fill_with(&self, frame: &FrameBuf, mut emit: impl FnMut(usize, Vec3, Vec3)) -> f32 {
        let g = self.page.grid_vertex_count();
        assert_eq!(frame.positions.len(), g);
        let h = self.half_thickness;
        let lift = Vec3::new(0.0, 0.0, h);
        let mirror = match self.direction {
            Direction::Ltr => Vec3::ONE,
            Direction::Rtl => Vec3::new(-1.0, 1.0, 1.0),
        };
        let out = |v: Vec3| self.orientation.map(v * mirror);
        let mut lowest = f32::INFINITY;
        // Each face in turn, so that vertices come in index order.
        for (face, sign) in [(0, 1.0f32), (g, -1.0)] {
            for i in 0..g {
                let (p, n) = (frame.positions[i] + lift, frame.normals[i] * sign);
                let q = p + h * n;
                lowest = lowest.min(q.z);
                emit(face + i, out(q), out(n));
            }
        }
        for (k, s) in self.rim.iter().enumerate() {
            let (a, b) = (s.a as usize, s.b as usize);
            let (pa, pb) = (frame.positions[a] + lift, frame.positions[b] + lift);
            let (na, nb) = (frame.normals[a], frame.normals[b]);
            let corners = [pa + h * na, pb + h * nb, pb - h * nb, pa - h * na];
            // Outward: along the edge × from the back face to the front one. That second
            // side is 2h·na; na stands in for it so a thin page's normal does not underflow.
            let normal = (corners[1] - corners[0]).cross(na).normalize_or_zero();
            for (c, corner) in corners.iter().enumerate() {
                emit(2 * g + 4 * k + c, out(*corner), out(normal));
            }
        }
        lowest
    }
}

/// Every part's triangles, counter-clockwise seen from outside: the faces' from the page grid,
/// the rim's two per segment; all wound the other way for a mirrored (right-to-left) page.
fn part_triangles(page: &Page, direction: Direction, rim: &[Segment]) -> Vec<(Part, Vec<[u32; 3]>)> {
    let g = page.grid_vertex_count() as u32;
    let mut faces = page.triangles();
    let back = faces.split_off(faces.len() / 2);
    let mut parts = vec![(Part::Front, faces), (Part::Back, back)];
    if !rim.is_empty() {
        let first = 2 * g;
        let quads = (0..rim.len() as u32).flat_map(|s| {
            // front(a), front(b), back(b), back(a): see `MeshLayout::fill`.
            let q = first + 4 * s;
            [[q + 3, q + 2, q + 1], [q + 3, q + 1, q]]
        });
        parts.push((Part::Rim, quads.collect()));
    }
    if direction == Direction::Rtl {
        for t in parts.iter_mut().flat_map(|(_, t)| t.iter_mut()) {
            t.swap(1, 2);
        }
    }
    parts
}

/// The grid's boundary segments, counter-clockwise seen from the front at rest.
fn boundary(page: &Page) -> Vec<Segment> {
    let (cols, rows) = (page.grid().cols, page.grid().rows);
    let mut corners = Vec::new();
    corners.extend((0..cols).map(|i| (i, 0)));
    corners.extend((0..rows).map(|j| (cols, j)));
    corners.extend((1..=cols).rev().map(|i| (i, rows)));
    corners.extend((1..=rows).rev().map(|j| (0, j)));
    let n = corners.len();
    (0..n)
        .map(|k| {
            let (a, b) = (corners[k], corners[(k + 1) % n]);
            Segment {
                a: page.index(a.0, a.1),
                b: page.index(b.0, b.1),
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curl::CurlParams;
    use crate::kernel::FrameKernel;
    use crate::page::{Grid, PageSize};
    use glam::Vec2;

    fn frame(page: &Page, params: CurlParams) -> FrameBuf {
        let points: Vec<Vec2> = page.rest_points().iter().map(|p| p.as_vec2()).collect();
        let mut f = FrameBuf {
            positions: vec![Vec3::ZERO; points.len()],
            normals: vec![Vec3::ZERO; points.len()],
        };
        FrameKernel::new(params).deform_all(&points, &mut f.positions, &mut f.normals);
        f
    }

    fn placed(orientation: Orientation, direction: Direction, thickness: f64) -> Placement {
        Placement {
            orientation,
            direction,
            thickness,
        }
    }

    fn page() -> Page {
        Page::new(PageSize::default(), Grid { cols: 4, rows: 6 }).unwrap()
    }

    #[test]
    fn mesh_sizes_are_those_of_the_built_mesh() {
        for thickness in [0.0, 0.001] {
            let layout = MeshLayout::new(page(), placed(Orientation::Upright, Direction::Ltr, thickness));
            let size = MeshSize::of(&page(), thickness);
            assert_eq!(size, layout.size());
            assert_eq!(size.vertices, layout.vertex_count());
            assert_eq!(size.triangles, layout.triangle_count());
            assert_eq!(size.grid_vertices, page().grid_vertex_count());
            let parts: Vec<(Part, usize)> = layout
                .parts()
                .into_iter()
                .map(|p| (p, layout.triangles(p).len()))
                .collect();
            assert_eq!(size.present_parts().collect::<Vec<_>>(), parts);
        }
    }

    #[test]
    fn the_rim_goes_once_round_the_page() {
        let layout = MeshLayout::new(page(), placed(Orientation::Upright, Direction::Ltr, 0.001));
        assert_eq!(layout.rim.len(), 2 * (4 + 6));
        for w in layout.rim.windows(2) {
            assert_eq!(w[0].b, w[1].a, "segments chain");
        }
        assert_eq!(layout.rim.last().unwrap().b, layout.rim[0].a, "and close");
    }

    #[test]
    fn every_triangle_faces_its_normal_in_both_directions_and_with_thickness() {
        let params = CurlParams {
            theta: 0.4,
            apex_y: -0.2,
            rotation: 1.0,
        };
        for direction in [Direction::Ltr, Direction::Rtl] {
            for thickness in [0.0, 0.002] {
                let layout = MeshLayout::new(page(), placed(Orientation::Flat, direction, thickness));
                let n = layout.vertex_count();
                let (mut pos, mut nrm) = (vec![Vec3::ZERO; n], vec![Vec3::ZERO; n]);
                layout.fill(&frame(&page(), params), &mut pos, &mut nrm);
                for part in layout.parts() {
                    for t in layout.triangles(part) {
                        let [a, b, c] = t.map(|i| pos[i as usize]);
                        let face = (b - a).cross(c - a);
                        let v = nrm[t[0] as usize];
                        assert!(face.dot(v) > 0.0, "{direction:?} {thickness} {part:?} {t:?}");
                    }
                }
            }
        }
    }

    #[test]
    fn a_thick_page_rests_on_the_book_at_both_ends() {
        let layout = MeshLayout::new(page(), placed(Orientation::Upright, Direction::Ltr, 0.002));
        let n = layout.vertex_count();
        let (mut pos, mut nrm) = (vec![Vec3::ZERO; n], vec![Vec3::ZERO; n]);
        for rotation in [0.0, std::f64::consts::PI] {
            let params = CurlParams {
                rotation,
                ..CurlParams::REST
            };
            let lowest = layout.fill(&frame(&page(), params), &mut pos, &mut nrm);
            assert!(lowest.abs() < 1e-7, "rotation {rotation}: lowest {lowest}");
            let highest = pos.iter().map(|p| p.z).fold(f32::MIN, f32::max);
            assert!((highest - 0.002).abs() < 1e-7);
        }
    }
}
