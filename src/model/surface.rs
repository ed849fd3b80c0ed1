//! How close two triangle surfaces come: each point's nearest point on the other surface,
//! found through a grid of cells, signed by the side of the surface it lies on. Used for
//! a book's leaves (their mid-surfaces) by `pagecurl book`, before it writes, and by
//! `pagecurl inspect`, on what was written.

use glam::DVec3;
use std::collections::HashMap;

/// A surface's triangles, and which of their edges and vertices lie on its border.
pub(crate) struct Surface {
    pub(crate) triangles: Vec<[u32; 3]>,
    border: Border,
}

impl Surface {
    /// The surface of `triangles` over `vertices` vertices.
    pub(crate) fn new(triangles: Vec<[u32; 3]>, vertices: usize) -> Surface {
        let border = Border::of(&triangles, vertices);
        Surface { triangles, border }
    }
}

/// Which edges (ab, bc, ca) of each triangle, and which vertices, lie on a surface's border.
struct Border {
    edges: Vec<[bool; 3]>,
    vertices: Vec<bool>,
}

impl Border {
    fn of(triangles: &[[u32; 3]], vertices: usize) -> Border {
        let key = |a: u32, b: u32| (a.min(b), a.max(b));
        let mut uses: HashMap<(u32, u32), u32> = HashMap::new();
        for t in triangles {
            for e in 0..3 {
                *uses.entry(key(t[e], t[(e + 1) % 3])).or_default() += 1;
            }
        }
        let mut border = Border {
            edges: Vec::with_capacity(triangles.len()),
            vertices: vec![false; vertices],
        };
        for t in triangles {
            let mut edges = [false; 3];
            for (e, on) in edges.iter_mut().enumerate() {
                let (a, b) = (t[e], t[(e + 1) % 3]);
                *on = uses[&key(a, b)] == 1;
                if *on {
                    border.vertices[a as usize] = true;
                    border.vertices[b as usize] = true;
                }
            }
            border.edges.push(edges);
        }
        border
    }
}

/// The closest point of triangle `t` to `p`, and what of the triangle it lies on: 0 inside,
/// 1 to 3 on edge ab, bc or ca, 4 to 6 at vertex a, b or c.
fn closest_on_triangle(p: DVec3, [a, b, c]: [DVec3; 3]) -> (DVec3, u8) {
    let (ab, ac, ap) = (b - a, c - a, p - a);
    let (d1, d2) = (ab.dot(ap), ac.dot(ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, 4);
    }
    let bp = p - b;
    let (d3, d4) = (ab.dot(bp), ac.dot(bp));
    if d3 >= 0.0 && d4 <= d3 {
        return (b, 5);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        return (a + ab * (d1 / (d1 - d3)), 1);
    }
    let cp = p - c;
    let (d5, d6) = (ab.dot(cp), ac.dot(cp));
    if d6 >= 0.0 && d5 <= d6 {
        return (c, 6);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        return (a + ac * (d2 / (d2 - d6)), 3);
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && d4 - d3 >= 0.0 && d5 - d6 >= 0.0 {
        return (b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6))), 2);
    }
    let denom = 1.0 / (va + vb + vc);
    (a + ab * (vb * denom) + ac * (vc * denom), 0)
}

/// A surface placed in space, with its triangles binned in a grid of cells (each
/// cell's triangles are `bins[starts[c]..starts[c + 1]]`) half as wide as its longest edge,
/// or twice `reach` if wider: a point's nearest point is found when it is within half a cell,
/// from the 2 × 2 × 2 cells nearest the point.
pub(crate) struct Placed<'a> {
    pub(crate) points: Vec<DVec3>,
    surface: &'a Surface,
    lo: DVec3,
    hi: DVec3,
    cell: f64,
    dims: [usize; 3],
    starts: Vec<u32>,
    bins: Vec<u32>,
}

/// Cells a grid may have at most; a larger surface gets wider cells.
const MAX_CELLS: usize = 1 << 20;

impl<'a> Placed<'a> {
    pub(crate) fn new(points: Vec<DVec3>, surface: &'a Surface, reach: f64) -> Placed<'a> {
        let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
        let mut longest = 0.0f64;
        for t in &surface.triangles {
            for e in 0..3 {
                let (a, b) = (points[t[e] as usize], points[t[(e + 1) % 3] as usize]);
                longest = longest.max(a.distance(b));
                lo = lo.min(a);
                hi = hi.max(a);
            }
        }
        let mut placed = Placed {
            points,
            surface,
            lo,
            hi,
            cell: 0.0,
            dims: [1; 3],
            starts: vec![0, 0],
            bins: Vec::new(),
        };
        let extent = hi - lo;
        if !extent.is_finite() {
            return placed;
        }
        let mut cell = (0.5 * longest)
            .max(2.0 * reach)
            .max(extent.max_element() * 1e-3)
            .max(1e-9);
        let dims = |cell: f64| extent.to_array().map(|e| (e / cell).floor() as usize + 1);
        while dims(cell).iter().product::<usize>() > MAX_CELLS {
            cell *= 2.0;
        }
        (placed.cell, placed.dims) = (cell, dims(cell));
        // Two passes: count each cell's triangles, then place them.
        let cells = placed.dims.iter().product::<usize>();
        let mut counts = vec![0u32; cells + 1];
        placed.each_cell(|c| counts[c + 1] += 1);
        for c in 0..cells {
            counts[c + 1] += counts[c];
        }
        let mut fill = counts.clone();
        let mut bins = vec![0u32; counts[cells] as usize];
        placed.each_cell_of_each(|t, c| {
            bins[fill[c] as usize] = t;
            fill[c] += 1;
        });
        (placed.starts, placed.bins) = (counts, bins);
        placed
    }

    fn each_cell(&self, mut f: impl FnMut(usize)) {
        self.each_cell_of_each(|_, c| f(c));
    }

    /// Calls `f(triangle, cell)` for every cell each triangle's box overlaps.
    fn each_cell_of_each(&self, mut f: impl FnMut(u32, usize)) {
        for (k, t) in self.surface.triangles.iter().enumerate() {
            let v = t.map(|i| self.points[i as usize]);
            let (a, b) = (
                self.cell_of(v[0].min(v[1]).min(v[2])),
                self.cell_of(v[0].max(v[1]).max(v[2])),
            );
            for z in a[2]..=b[2] {
                for y in a[1]..=b[1] {
                    for x in a[0]..=b[0] {
                        f(k as u32, self.index([x, y, z]));
                    }
                }
            }
        }
    }

    fn cell_of(&self, p: DVec3) -> [usize; 3] {
        let q = ((p - self.lo) / self.cell).floor();
        [0, 1, 2].map(|a| (q[a].max(0.0) as usize).min(self.dims[a] - 1))
    }

    fn index(&self, [x, y, z]: [usize; 3]) -> usize {
        (z * self.dims[1] + y) * self.dims[0] + x
    }

    /// Whether any point of `other` may be within half a cell of this surface.
    pub(crate) fn near(&self, other: &Placed<'_>) -> bool {
        let reach = 0.5 * self.cell.max(other.cell);
        self.cell > 0.0
            && (0..3).all(|a| other.lo[a] <= self.hi[a] + reach && other.hi[a] >= self.lo[a] - reach)
    }

    /// The distance from `p` to the nearest point of this surface, and whether that point is
    /// inside the surface (not on its border) with the side of `p` its triangle faces:
    /// `Some(true)` in front, `Some(false)` behind, `None` on the border. `None` altogether
    /// when nothing is within half a cell of `p`.
    fn nearest(&self, p: DVec3) -> Option<(f64, Option<bool>)> {
        if self.cell == 0.0 {
            return None;
        }
        // The 2 × 2 × 2 cells nearest p hold every triangle within half a cell of it.
        let q = (p - self.lo) / self.cell - 0.5;
        if !q.is_finite() || q.min_element() < -1.0 {
            return None;
        }
        let corner = q.floor();
        if (0..3).any(|a| corner[a] >= self.dims[a] as f64) {
            return None;
        }
        let mut best: Option<(f64, usize, DVec3, u8)> = None;
        for dz in 0..=1i64 {
            for dy in 0..=1i64 {
                for dx in 0..=1i64 {
                    let c = [corner.x as i64 + dx, corner.y as i64 + dy, corner.z as i64 + dz];
                    if (0..3).any(|a| c[a] < 0 || c[a] >= self.dims[a] as i64) {
                        continue;
                    }
                    let i = self.index(c.map(|v| v as usize));
                    for &k in &self.bins[self.starts[i] as usize..self.starts[i + 1] as usize] {
                        let t = self.surface.triangles[k as usize].map(|i| self.points[i as usize]);
                        let (on, feature) = closest_on_triangle(p, t);
                        let d = p.distance_squared(on);
                        if best.is_none_or(|b| d < b.0) {
                            best = Some((d, k as usize, on, feature));
                        }
                    }
                }
            }
        }
        let (d, k, on, feature) = best?;
        if d.sqrt() > 0.5 * self.cell {
            return None;
        }
        let tri = self.surface.triangles[k];
        let border = &self.surface.border;
        let inside = match feature {
            0 => true,
            1..=3 => !border.edges[k][feature as usize - 1],
            _ => !border.vertices[tri[feature as usize - 4] as usize],
        };
        let t = tri.map(|i| self.points[i as usize]);
        let normal = (t[1] - t[0]).cross(t[2] - t[0]);
        Some((d.sqrt(), inside.then(|| normal.dot(p - on) >= 0.0)))
    }
}

/// The gap from `points` to surface `to`, with the side each pair started on (`side`,
/// fixed at the first instant): the nearest point's distance, negative for a point on the
/// other side of the surface's inside. `None` when no point is within half a cell of it.
pub(crate) fn gap(points: &[DVec3], to: &Placed<'_>, side: &mut Option<bool>) -> Option<f64> {
    let found: Vec<(f64, Option<bool>)> = points.iter().filter_map(|&p| to.nearest(p)).collect();
    if side.is_none() {
        // The side most of the points inside the surface's reach lie on.
        let (front, back) = found.iter().fold((0usize, 0usize), |(f, b), (_, s)| match s {
            Some(true) => (f + 1, b),
            Some(false) => (f, b + 1),
            None => (f, b),
        });
        if front + back > 0 {
            *side = Some(front >= back);
        }
    }
    found
        .iter()
        .map(|&(d, s)| match (s, *side) {
            (Some(s), Some(start)) if s != start => -d,
            _ => d,
        })
        .min_by(f64::total_cmp)
}
