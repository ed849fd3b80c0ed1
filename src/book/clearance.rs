//! The checks that play a book before it is written: no leaf cuts into the stacks, the
//! boards, the spine or the surface at any instant of a turn, and a riffle's leaves keep a
//! paper's thickness apart. Both are run on the leaf's faces as the file has them: exact, or
//! under [`Book::compress`] as decoded.

use super::layout::Layout;
use super::motion::{self, Spin, SpinKeys};
use super::{Book, OVERLAP_TOLERANCE_M};
use crate::options::opt::message;
use crate::page::Page;
use crate::playback::Blend;
use crate::{Error, Opt, Result, limits};
use glam::DVec3;
use std::sync::atomic::{AtomicBool, Ordering};

/// Whether `stop` is raised: the checks then stop short, and their caller throws their
/// figures away.
fn stopped(stop: Option<&AtomicBool>) -> bool {
    stop.is_some_and(|s| s.load(Ordering::Relaxed))
}

impl Book {
    /// The riffle's leaves in playback: the first, middle and last two consecutive ones'
    /// mid-surfaces, while both are in flight, at every key of either and halfway between,
    /// are at least the paper's thickness apart (the later leaf under the earlier, as they
    /// lay), less [`OVERLAP_TOLERANCE_M`]; a riffle for which they are not is refused. The
    /// closest approach, metres (`None` without a riffle).
    pub(super) fn check_riffle(
        &self,
        page: &Page,
        layout: &Layout,
        mid: Option<&KeyFaces>,
        spin: &Spin,
        spin_keys: &SpinKeys,
        stop: Option<&AtomicBool>,
    ) -> Result<Option<f64>> {
        use rayon::prelude::*;
        let Some(mid) = mid.filter(|_| self.riffle > 0) else {
            return Ok(None);
        };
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
                    if stopped(stop) {
                        break;
                    }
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
    /// below: at [`crate::playback::rate_hz`] instants a second, halfway between keys and at
    /// eight instants inside every key interval. A book for which any does is refused.
    pub(super) fn check_clearance(
        &self,
        page: &Page,
        layout: &Layout,
        faces: &KeyFaces,
        spin: &Spin,
        spin_keys: &SpinKeys,
        stop: Option<&AtomicBool>,
    ) -> Result<f64> {
        use rayon::prelude::*;
        let n = layout.leaves;
        let mut leaves = vec![1, n.div_ceil(2), n];
        leaves.dedup();
        let mut instants = crate::playback::instants(&faces.times, self.duration);
        for w in faces.times.windows(2) {
            instants.extend((1..=8).map(|i| w[0] + (w[1] - w[0]) * f64::from(i) / 9.0));
        }
        let deepest = instants
            .par_iter()
            .map(|&time| {
                if stopped(stop) {
                    return (0.0, 0, 0.0);
                }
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
}

/// A leaf's two faces at the curl's keys, in its own frame (binding edge at the origin,
/// mid-surface through it), exact (`f64`): what the morph targets hold.
pub(super) struct KeyFaces {
    /// Key times, seconds.
    times: Vec<f64>,
    /// Per key: the front face's grid vertices, then the back's.
    faces: Vec<Vec<DVec3>>,
    /// How the file's sampler blends them.
    blend: Blend,
}

impl KeyFaces {
    /// The exact faces at turn times `keys`, `half` the paper's thickness either side of
    /// the mid-surface (0: the mid-surface twice).
    pub(super) fn new(book: &Book, page: &Page, keys: &[f64], half: f64) -> KeyFaces {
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
            blend: book.interpolation.blend(),
        }
    }

    /// The faces as a file stores them: `faces[k]`, key k's front then back grid vertices
    /// (the leaf's own frame), at turn times `keys` over `duration` seconds, blended by
    /// `blend`.
    pub(super) fn decoded(keys: &[f64], duration: f64, blend: Blend, faces: Vec<Vec<DVec3>>) -> KeyFaces {
        KeyFaces {
            times: keys.iter().map(|u| u * duration).collect(),
            faces,
            blend,
        }
    }

    /// The mid-surface halfway between these faces, vertex by vertex (twice, as
    /// [`KeyFaces::new`] makes it with no thickness).
    pub(super) fn mid(&self) -> KeyFaces {
        let faces = (self.faces.iter())
            .map(|f| {
                let g = f.len() / 2;
                let mid: Vec<DVec3> = (0..g).map(|i| 0.5 * (f[i] + f[g + i])).collect();
                [mid.clone(), mid].concat()
            })
            .collect();
        KeyFaces {
            times: self.times.clone(),
            faces,
            blend: self.blend,
        }
    }

    /// The faces playback shows at `time`: the keys blended as the file's sampler does.
    fn shown(&self, time: f64) -> Vec<DVec3> {
        let mut out = vec![DVec3::ZERO; self.faces[0].len()];
        for (k, w) in crate::playback::weights(&self.times, self.blend, time) {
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
    let g = page.grid_vertex_count();
    let mut depth = 0.0f64;
    for face in [&world[..g], &world[g..]] {
        depth = face.iter().map(|&a| depth_at(a)).fold(depth, f64::max);
        for (a, b) in page.edges() {
            depth = depth.max(depth_at(0.5 * (face[a as usize] + face[b as usize])));
        }
    }
    depth
}
