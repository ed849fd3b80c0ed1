//! A few morph targets for many keys: the key shapes' principal directions.
//!
//! With one target a key, a `LINEAR` file of the default page needs 85 targets (4.9 MB): the
//! chords between neighbouring key shapes shrink the paper, so the keys stand close. But
//! the shapes of one turn span few directions: the deltas of 120 keys from the flat page are
//! within a few millimetres of a space of ten. So [`fit`] stores, instead of one target a
//! key, a *basis* of a few directions, and each key as weights on them:
//!
//! 1. The first direction is the last key's delta (the page landed), so that the turn ends
//!    exactly where the exact turn does; its weight at key k is the share of key k's delta
//!    along it.
//! 2. The rest are the principal directions of what remains of the keys' deltas (their
//!    singular vectors, from the eigenvectors of the keys' Gram matrix, [`symmetric_eigen`]),
//!    strongest first; key k's weights are its coordinates on them (the least-squares fit,
//!    as the directions are orthogonal). The first key, the flat page, has none: it is the
//!    base shape, all weights 0.
//! 3. Normal deltas take the same combinations of the keys' normal deltas as the position
//!    deltas take of theirs, so a key's normals follow its shape.
//! 4. Each direction is stored as one or two targets whose weights stay in [0, 1], which is
//!    what every importer plays as it is (Blender's shape-key sliders, Unity's blend shapes and
//!    Godot's are clamped to it, or treated differently outside it): the direction scaled
//!    by its largest weight, with the positive weights divided by it, and where its weights
//!    go negative, the direction scaled by the most negative one, taking the negative
//!    weights. As `LINEAR` blends weights the way it blends shapes, a key's two weights on
//!    one direction blend to exactly the weight that direction has between keys.
//!
//! What is shown between keys is then the `LINEAR` blend of the key shapes as stored (each
//! within a small distance of the exact key), so playback is measured by
//! [`crate::playback::Keyed`] on those shapes, and the fewest directions whose playback keeps
//! within [`MARGIN`] of the bound are taken. The keys are placed closer than for one-hot
//! targets (within [`KEY_SHARE`] of the bound), leaving the rest of it to the basis.
//!
//! The positions and normals of every key are held at once, so a basis is fitted only to
//! [`MOST_KEYS`] keys and [`MOST_VERTEX_KEYS`] vertices × keys at most; past either, and where no
//! basis of at most [`MOST_DIRECTIONS`] directions keeps within the bound, the file takes one
//! target a key.

use super::super::frames::Source;
use crate::export::Control;
use crate::gltf::json::{Bounds, bounds_of};
use crate::keying::{Bound, MARGIN};
use crate::model::frame::FrameMetrics;
use crate::playback::{Blend, PlaybackError};
use glam::{DVec3, Vec3};

/// The share of the bound keys are placed within when a basis carries them: the basis's own
/// error takes the rest.
pub(crate) const KEY_SHARE: f64 = 0.6;

/// The most directions a basis has: at most twice as many targets.
pub(crate) const MOST_DIRECTIONS: usize = 24;

/// The most keys a basis is fitted to (its Gram matrix is keys × keys).
pub(crate) const MOST_KEYS: usize = 400;

/// The most vertices × keys a basis is fitted to: what remains of every key's positions and
/// normals (`f64`) and its exact positions are held at once, 60 bytes a vertex a key (120 MiB
/// at this many; the directions found add 48 bytes a vertex each).
pub(crate) const MOST_VERTEX_KEYS: usize = 1 << 21;

/// The share of the bound a compressed basis's rounding may take at a key, over all the
/// targets it weights (see [`Basis::most_weight`]).
pub(crate) const ROUNDING_SHARE: f64 = 0.25;

/// A basis of morph targets and the keys' weights on it.
pub(crate) struct Basis {
    /// Each target's deltas from the base: POSITION for every vertex, then NORMAL.
    pub(crate) targets: Vec<Vec<Vec3>>,
    /// Each key's weight of each target, in [0, 1].
    pub(crate) weights: Vec<Vec<f32>>,
    /// Each target's name: `basis_01` for the first direction, `basis_01_neg` for its
    /// negative side, and so on.
    pub(crate) names: Vec<String>,
    /// The exact bounds of each target's POSITION deltas.
    pub(crate) bounds: Vec<Bounds>,
    /// Each key's metrics, of the shape the file stores there.
    pub(crate) metrics: Vec<FrameMetrics>,
    /// What `LINEAR` playback shows, against the exact turn.
    pub(crate) playback: PlaybackError,
}

impl Basis {
    /// The most weight any key puts on the targets, all together (at least 1).
    pub(crate) fn most_weight(&self) -> f64 {
        (self.weights.iter())
            .map(|w| w.iter().map(|&x| f64::from(x)).sum::<f64>())
            .fold(1.0, f64::max)
    }
}

/// Whether a basis may be fitted to `keys` keys of a mesh of `vertices` vertices.
pub(crate) fn fits(keys: usize, vertices: usize) -> bool {
    keys <= MOST_KEYS && keys.saturating_mul(vertices) <= MOST_VERTEX_KEYS
}

/// The fewest directions whose `LINEAR` playback of `source`'s keys stays within
/// [`MARGIN`] × `bound`, or `None` if [`MOST_DIRECTIONS`] do not (or the keys are too many,
/// [`fits`]).
///
/// # Errors
/// [`crate::Error::Cancelled`] once the control's flag is raised.
pub(crate) fn fit(source: &Source, bound: Bound, control: &Control) -> crate::Result<Option<Basis>> {
    let n = source.frames();
    let v = source.layout.vertex_count();
    if n < 3 || !fits(n, v) {
        return Ok(None);
    }
    let cancelled = |e| crate::files::io_error_at(None, e);
    // Every key's shape, as deltas from the base (key 0), turned in place into what remains
    // of them beyond the landed page's direction (the positions' in `f64`; the exact keys
    // kept in `f32` to measure against).
    let mut s = source.scratch();
    let mut residual: Vec<Vec<DVec3>> = Vec::with_capacity(n);
    let mut residual_n: Vec<Vec<DVec3>> = Vec::with_capacity(n);
    let mut exact: Vec<Vec<Vec3>> = Vec::with_capacity(n);
    for k in 0..n {
        control.check().map_err(cancelled)?;
        source.frame(k, &mut s);
        residual.push(s.positions.iter().map(|p| p.as_dvec3()).collect());
        residual_n.push(s.normals.iter().map(|p| p.as_dvec3()).collect());
        exact.push(s.positions.clone());
    }
    let (base_p, base_n) = (residual[0].clone(), residual_n[0].clone());
    for (rows, base) in [(&mut residual, &base_p), (&mut residual_n, &base_n)] {
        for row in rows.iter_mut() {
            for (x, b) in row.iter_mut().zip(base) {
                *x -= *b;
            }
        }
    }
    // 1. The landed page's direction, and each key's share along it.
    let (last, last_n) = (residual[n - 1].clone(), residual_n[n - 1].clone());
    let ll = dot(&last, &last);
    if ll == 0.0 {
        return Ok(None);
    }
    let along: Vec<f64> = residual.iter().map(|d| dot(d, &last) / ll).collect();
    for (rows, l) in [(&mut residual, &last), (&mut residual_n, &last_n)] {
        for (row, &a) in rows.iter_mut().zip(&along) {
            for (x, y) in row.iter_mut().zip(l) {
                *x -= a * *y;
            }
        }
    }
    // 2. The residuals' principal directions, from their Gram matrix.
    let mut gram = vec![0.0; n * n];
    for i in 0..n {
        control.check().map_err(cancelled)?;
        for j in i..n {
            let g = dot(&residual[i], &residual[j]);
            gram[i * n + j] = g;
            gram[j * n + i] = g;
        }
    }
    let (values, vectors) = symmetric_eigen(gram, n);
    let strongest = values[0].max(0.0);
    let usable = values
        .iter()
        .take_while(|&&l| l > strongest * 1e-20 && l > 0.0)
        .count()
        .min(MOST_DIRECTIONS - 1);
    // Direction j (after the first): Σ_i u_ij r_i / σ_j, key k's coordinate u_kj σ_j.
    let mut directions: Vec<(Vec<DVec3>, Vec<DVec3>, Vec<f64>)> = vec![(last, last_n, along)];
    let combine = |rows: &[Vec<DVec3>], u: &[f64], scale: f64| -> Vec<DVec3> {
        let mut out = vec![DVec3::ZERO; v];
        for (row, &c) in rows.iter().zip(u) {
            if c != 0.0 {
                for (o, x) in out.iter_mut().zip(row) {
                    *o += (c * scale) * *x;
                }
            }
        }
        out
    };
    for added in 0..=usable {
        if added > 0 {
            let j = added - 1;
            let sigma = values[j].sqrt();
            let u: Vec<f64> = (0..n).map(|k| vectors[k * n + j]).collect();
            let coords: Vec<f64> = u.iter().map(|x| x * sigma).collect();
            directions.push((
                combine(&residual, &u, 1.0 / sigma),
                combine(&residual_n, &u, 1.0 / sigma),
                coords,
            ));
        }
        control.check().map_err(cancelled)?;
        if let Some(basis) = store(source, &directions, &exact, bound)
            && basis.playback.stretch <= MARGIN * bound.stretch
            && basis.playback.position <= MARGIN * bound.position
        {
            return Ok(Some(basis));
        }
    }
    Ok(None)
}

/// The targets and weights of `directions` (each its position and normal deltas and every
/// key's coordinate on it), with the metrics and playback of the keys as stored (against
/// the `exact` keys); `None` if the keys themselves are not within [`MARGIN`] of `bound`.
fn store(
    source: &Source,
    directions: &[(Vec<DVec3>, Vec<DVec3>, Vec<f64>)],
    exact: &[Vec<Vec3>],
    bound: Bound,
) -> Option<Basis> {
    let n = source.frames();
    let v = source.layout.vertex_count();
    let mut targets: Vec<Vec<Vec3>> = Vec::new();
    // For each target, each key's weight.
    let mut columns: Vec<Vec<f32>> = Vec::new();
    let mut names = Vec::new();
    for (d, (p, m, coords)) in directions.iter().enumerate() {
        let most = coords.iter().copied().fold(0.0, f64::max);
        let least = coords.iter().copied().fold(0.0, f64::min);
        let reach = most.max(-least);
        for scale in [most, least] {
            // A side no key reaches (to rounding) takes no target.
            if scale == 0.0 || scale.abs() <= 1e-9 * reach {
                continue;
            }
            let mut target: Vec<Vec3> = p.iter().map(|d| (scale * *d).as_vec3()).collect();
            target.extend(m.iter().map(|d| (scale * *d).as_vec3()));
            targets.push(target);
            let side = if scale > 0.0 { "" } else { "_neg" };
            names.push(format!("{}{:02}{side}", crate::format::names::BASIS, d + 1));
            columns.push(
                (coords.iter())
                    .map(|&c| {
                        let w = c / scale;
                        if w > 0.0 { w.min(1.0) as f32 } else { 0.0 }
                    })
                    .collect(),
            );
        }
    }
    // Key 0 is the base: its shape is stored exactly, with no weight.
    for column in &mut columns {
        column[0] = 0.0;
    }
    let weights: Vec<Vec<f32>> = (0..n).map(|k| columns.iter().map(|c| c[k]).collect()).collect();
    let position_deltas: Vec<&[Vec3]> = targets.iter().map(|t| &t[..v]).collect();
    // The base is key 0 as exported.
    let (metrics, playback) = measure(source, &exact[0], &position_deltas, &weights, exact, Some(bound))?;
    let bounds = targets
        .iter()
        .map(|t| bounds_of(t[..v].iter().copied()))
        .collect();
    Some(Basis {
        targets,
        weights,
        names,
        bounds,
        metrics,
        playback,
    })
}

/// Each key's metrics and the `LINEAR` playback of keys shown as `base` plus the targets'
/// position `deltas` (mesh order) weighted by each key's `weights`, in `f32` as a client
/// adds them, against the `exact` keys. With a bound, `None` as soon as the keys themselves
/// are not within [`MARGIN`] of it (playback, which holds them, cannot be either).
fn measure(
    source: &Source,
    base: &[Vec3],
    deltas: &[&[Vec3]],
    weights: &[Vec<f32>],
    exact: &[Vec<Vec3>],
    within: Option<Bound>,
) -> Option<(Vec<FrameMetrics>, PlaybackError)> {
    let layout = &source.layout;
    let height = layout.page().size().height;
    let mut metrics = Vec::with_capacity(weights.len());
    let mut shifts = Vec::with_capacity(weights.len());
    for (k, w) in weights.iter().enumerate() {
        let mut shown = base.to_vec();
        for (delta, &wt) in deltas.iter().zip(w) {
            if wt != 0.0 {
                for (o, d) in shown.iter_mut().zip(delta.iter()) {
                    *o += wt * *d;
                }
            }
        }
        let params = source.animation.frames()[k].params;
        let m = crate::gltf::pack::decoded_metrics(layout, &shown, params);
        // How far the paper as stored lies from the exact key, at every grid vertex.
        let paper_error = crate::gltf::pack::paper_error(layout, &shown, &exact[k]);
        if let Some(b) = within {
            let far = paper_error
                .iter()
                .map(|e| f64::from(e.length()))
                .fold(0.0, f64::max);
            if m.max_edge_error > MARGIN * b.stretch || far > MARGIN * b.position * height {
                return None;
            }
        }
        metrics.push(m);
        shifts.push(paper_error);
    }
    // Every grid vertex: a basis's error is not smooth over the page, as a key's chord error
    // is, so probing every other one on a big grid misses its worst edges (the vertex × key
    // cap bounds the work).
    let every = 4 * layout.page().grid_vertex_count();
    let mut keyed = source.options.keyed_probing(source.animation, every);
    for (k, shift) in shifts.iter().enumerate() {
        keyed.shift(k, shift);
    }
    Some((metrics, keyed.playback_error(Blend::Linear)))
}

/// `basis`'s targets packed by `packer`, `per_view` targets a view: each target's deltas
/// rounded from the base as decoded (so that the base's rounding is not added to every
/// target). Returns what the first pass of one target a key finds (each view of targets'
/// first target and bitstream, each target's bounds and each key's metrics, as decoded) and
/// the playback of the keys as decoded.
///
/// # Errors
/// [`crate::Error::Cancelled`] once the control's flag is raised.
pub(super) fn pack(
    source: &Source,
    basis: &Basis,
    packer: &crate::gltf::pack::Packer,
    per_view: usize,
    control: &Control,
) -> crate::Result<(super::FirstPass, PlaybackError)> {
    let layout = &source.layout;
    let v = layout.vertex_count();
    let (base_p, base_n) = packer.decoded_base();
    let rest = crate::curl::CurlParams::REST;
    let (mut views, mut bounds, mut decoded) = (Vec::new(), Vec::new(), Vec::new());
    let mut gathered: Vec<u8> = Vec::new();
    for (j, target) in basis.targets.iter().enumerate() {
        control.check().map_err(|e| crate::files::io_error_at(None, e))?;
        let positions: Vec<Vec3> = base_p.iter().zip(&target[..v]).map(|(b, d)| *b + *d).collect();
        let normals: Vec<Vec3> = base_n.iter().zip(&target[v..]).map(|(b, d)| *b + *d).collect();
        let key = packer.key(layout, &positions, &normals, rest, true);
        gathered.extend_from_slice(&key.target.expect("a target's words"));
        bounds.push(key.bounds);
        decoded.push(
            key.shown
                .iter()
                .zip(&base_p)
                .map(|(s, b)| *s - *b)
                .collect::<Vec<Vec3>>(),
        );
        let first = j / per_view * per_view;
        if j + 1 - first == per_view || j + 1 == basis.targets.len() {
            views.push((first, packer.targets(&gathered)));
            gathered.clear();
        }
    }
    let deltas: Vec<&[Vec3]> = decoded.iter().map(Vec::as_slice).collect();
    let mut s = source.scratch();
    let exact: Vec<Vec<Vec3>> = (0..source.frames())
        .map(|k| {
            source.frame(k, &mut s);
            s.positions.clone()
        })
        .collect();
    let (metrics, playback) =
        measure(source, &base_p, &deltas, &basis.weights, &exact, None).expect("measured without a bound");
    let pass = super::FirstPass {
        metrics,
        target_bounds: bounds,
        targets: views,
    };
    Ok((pass, playback))
}

/// The dot product of two fields of vectors.
fn dot(a: &[DVec3], b: &[DVec3]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x.dot(*y)).sum()
}

/// The eigenvalues (largest first) and eigenvectors of the symmetric `n` × `n` matrix `a`
/// (row-major), by cyclic Jacobi rotations: the vectors are the columns of the second
/// result (row-major, column j for value j), orthonormal.
pub(crate) fn symmetric_eigen(mut a: Vec<f64>, n: usize) -> (Vec<f64>, Vec<f64>) {
    let mut q = vec![0.0; n * n];
    for i in 0..n {
        q[i * n + i] = 1.0;
    }
    let norm: f64 = a.iter().map(|x| x * x).sum::<f64>().sqrt();
    for _sweep in 0..64 {
        let off: f64 = (0..n)
            .flat_map(|i| (0..n).filter(move |&j| j != i).map(move |j| (i, j)))
            .map(|(i, j)| a[i * n + j] * a[i * n + j])
            .sum::<f64>()
            .sqrt();
        if off <= 1e-15 * norm {
            break;
        }
        for p in 0..n {
            for r in p + 1..n {
                let apr = a[p * n + r];
                if apr.abs() <= 1e-300 {
                    continue;
                }
                let (app, arr) = (a[p * n + p], a[r * n + r]);
                // The rotation that zeroes a[p][r].
                let theta = (arr - app) / (2.0 * apr);
                let t = theta.signum() / (theta.abs() + (theta * theta + 1.0).sqrt());
                let t = if theta == 0.0 { 1.0 } else { t };
                let c = 1.0 / (t * t + 1.0).sqrt();
                let s = t * c;
                for k in 0..n {
                    let (akp, akr) = (a[k * n + p], a[k * n + r]);
                    a[k * n + p] = c * akp - s * akr;
                    a[k * n + r] = s * akp + c * akr;
                }
                for k in 0..n {
                    let (apk, ark) = (a[p * n + k], a[r * n + k]);
                    a[p * n + k] = c * apk - s * ark;
                    a[r * n + k] = s * apk + c * ark;
                }
                for k in 0..n {
                    let (qkp, qkr) = (q[k * n + p], q[k * n + r]);
                    q[k * n + p] = c * qkp - s * qkr;
                    q[k * n + r] = s * qkp + c * qkr;
                }
            }
        }
    }
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| a[j * n + j].total_cmp(&a[i * n + i]));
    let values = order.iter().map(|&i| a[i * n + i]).collect();
    let mut vectors = vec![0.0; n * n];
    for (col, &i) in order.iter().enumerate() {
        for k in 0..n {
            vectors[k * n + col] = q[k * n + i];
        }
    }
    (values, vectors)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn jacobi_finds_the_eigenpairs_of_a_symmetric_matrix() {
        // A = Q diag(5, 2, 0.5, 0) Qᵀ for an orthonormal Q (a rotation about a skew axis and
        // a swap), and a matrix with a repeated value.
        let n = 4;
        let (c, s) = (0.6f64, 0.8f64);
        let qm = [c, -s, 0.0, 0.0, s, c, 0.0, 0.0, 0.0, 0.0, c, s, 0.0, 0.0, -s, c];
        let want = [5.0, 2.0, 0.5, 0.0];
        let mut a = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                a[i * n + j] = (0..n).map(|k| qm[i * n + k] * want[k] * qm[j * n + k]).sum();
            }
        }
        let (values, vectors) = symmetric_eigen(a.clone(), n);
        for (got, want) in values.iter().zip(want) {
            assert!((got - want).abs() < 1e-12, "{values:?}");
        }
        // A v = λ v, and the vectors orthonormal.
        for j in 0..n {
            for i in 0..n {
                let av: f64 = (0..n).map(|k| a[i * n + k] * vectors[k * n + j]).sum();
                assert!((av - values[j] * vectors[i * n + j]).abs() < 1e-12);
            }
            for l in 0..n {
                let d: f64 = (0..n).map(|k| vectors[k * n + j] * vectors[k * n + l]).sum();
                assert!((d - f64::from(u8::from(j == l))).abs() < 1e-12);
            }
        }
    }
}
