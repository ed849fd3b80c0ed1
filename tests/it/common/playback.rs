//! Playing a re-imported `.glb` against the exact turn: what an engine shows at many instants
//! between keys, its worst stretch and position error.

use super::GltfAsset;
use glam::{DVec3, Vec3};
use pagecurl::{Animation, Options};

/// What playback shows, at its worst over the instants measured.
#[derive(Debug, Default)]
pub struct Shown {
    /// The largest relative change of a paper (mid-surface) edge's length from its rest.
    pub stretch: f64,
    /// The largest distance of a vertex from the exact turn, in page heights.
    pub position: f64,
}

/// Instants measured a second: four times the rate keys are placed for.
pub const RATE_HZ: f64 = 960.0;

/// The exported mesh of the exact turn at each playback fraction of `us` (0 to 1,
/// increasing).
pub fn exact(options: &Options, us: &[f64]) -> Vec<Vec<Vec3>> {
    let page = pagecurl::Page::new(options.size, options.grid).unwrap();
    let animation = Animation::keyed(page, &options.turn, us, 1.0, options.reverse).unwrap();
    let layout = options.layout(&animation);
    (0..us.len())
        .map(|k| {
            let n = layout.vertex_count();
            let (mut p, mut normals) = (vec![Vec3::ZERO; n], vec![Vec3::ZERO; n]);
            layout.fill(&animation.sample(k), &mut p, &mut normals);
            p
        })
        .collect()
}

/// Plays `asset` (exported with `options`) at [`RATE_HZ`] and halfway between keys.
pub fn play(asset: &GltfAsset, options: &Options) -> Shown {
    let page = pagecurl::Page::new(options.size, options.grid).unwrap();
    let grid = page.grid();
    let rest = page.rest_points();
    let g = page.grid_vertex_count();
    let thick = options.thickness > 0.0;
    let duration = f64::from(*asset.times.last().unwrap());
    let n = (RATE_HZ * duration).ceil() as usize;
    let mut instants: Vec<f64> = (0..=n).map(|i| duration * i as f64 / n as f64).collect();
    instants.extend(asset.times.windows(2).map(|w| 0.5 * f64::from(w[0] + w[1])));
    instants.sort_by(f64::total_cmp);
    instants.dedup();
    let us: Vec<f64> = instants.iter().map(|t| (t / duration).min(1.0)).collect();
    let exact_meshes = exact(options, &us);
    let mut worst = Shown::default();
    for (time, exact) in instants.into_iter().zip(exact_meshes) {
        let (shown, _) = asset.blend(&asset.weights_at(time));
        let position = shown
            .iter()
            .zip(&exact)
            .map(|(a, b)| f64::from(a.distance(*b)))
            .fold(0.0, f64::max);
        worst.position = worst.position.max(position / page.size().height);
        // The paper: the mid-surface, halfway between the faces of a thick page.
        let mid = |i: usize| -> DVec3 {
            let front = shown[i].as_dvec3();
            if thick {
                0.5 * (front + shown[g + i].as_dvec3())
            } else {
                front
            }
        };
        for j in 0..=grid.rows {
            for i in 0..=grid.cols {
                let a = page.index(i, j) as usize;
                let mut ends = Vec::new();
                if i < grid.cols {
                    ends.push(page.index(i + 1, j));
                }
                if j < grid.rows {
                    ends.push(page.index(i, j + 1));
                    if i < grid.cols {
                        ends.push(page.index(i + 1, j + 1));
                    }
                }
                for b in ends {
                    let b = b as usize;
                    let rest_len = rest[a].distance(rest[b]);
                    let change = (mid(a).distance(mid(b)) - rest_len).abs() / rest_len;
                    worst.stretch = worst.stretch.max(change);
                }
            }
        }
    }
    worst
}
