//! What an engine shows between keys: the `.glb` is read back with the `gltf` crate, its
//! sampler evaluated as the glTF specification defines STEP, LINEAR and CUBICSPLINE at many
//! instants between keys, and the mesh shown compared with the exact turn at each instant.

mod common;

use common::{GltfAsset, load_gltf, temp_dir};
use glam::{DVec3, Vec3};
use pagecurl::{Animation, Interpolation, Keys, Options, Turn};

/// What playback shows, at its worst over the instants measured.
#[derive(Debug, Default)]
struct Shown {
    /// The largest relative change of a paper (mid-surface) edge's length from its rest.
    stretch: f64,
    /// The largest distance of a vertex from the exact turn, in page heights.
    position: f64,
}

/// Instants measured a second: four times the rate keys are placed for.
const RATE_HZ: f64 = 960.0;

/// The exported mesh of the exact turn at each playback fraction of `us` (0 to 1,
/// increasing).
fn exact(options: &Options, us: &[f64]) -> Vec<Vec<Vec3>> {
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
fn play(asset: &GltfAsset, options: &Options) -> Shown {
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

fn export(options: &Options) -> GltfAsset {
    let dir = temp_dir();
    let path = dir.path().join("page.glb");
    pagecurl::export(&path, options).unwrap();
    load_gltf(&path)
}

const BOUND: f64 = 1e-3;

#[test]
fn the_default_export_plays_within_the_bound_for_every_built_in_turn_and_the_example() {
    let turns = [
        Turn::Default,
        Turn::Flick,
        Turn::Lazy,
        Turn::from_arg(common::fixture("turn-example.toml").to_str().unwrap()).unwrap(),
    ];
    for turn in turns {
        let options = Options {
            turn: turn.clone(),
            ..Options::default()
        };
        let asset = export(&options);
        assert_eq!(asset.interpolation, gltf::animation::Interpolation::CubicSpline);
        assert!(
            asset.targets.len() <= 30,
            "{}: {} targets",
            turn.label(),
            asset.targets.len()
        );
        let shown = play(&asset, &options);
        assert!(
            shown.stretch <= BOUND && shown.position <= BOUND,
            "{}: {shown:?}",
            turn.label()
        );
    }
}

#[test]
fn a_reversed_right_to_left_turn_with_a_bound_of_its_own_keeps_it() {
    let options = Options {
        turn: Turn::Flick,
        reverse: true,
        direction: pagecurl::Direction::Rtl,
        keys: Keys::Fit {
            max_error: Some(2e-3),
            max_targets: 100,
        },
        ..Options::default()
    };
    let shown = play(&export(&options), &options);
    assert!(shown.stretch <= 2e-3 && shown.position <= 2e-3, "{shown:?}");
}

#[test]
fn linear_playback_of_evenly_spaced_keys_is_caught_stretching() {
    // The former default: 31 evenly spaced keys, blended linearly.
    let options = Options {
        keys: Keys::Even,
        interpolation: Interpolation::Linear,
        ..Options::default()
    };
    let asset = export(&options);
    assert_eq!(asset.keys(), 31);
    let shown = play(&asset, &options);
    assert!(shown.stretch > 5.0 * BOUND, "{shown:?}");
    assert!(shown.position > 2.0 * BOUND, "{shown:?}");
}

#[test]
fn a_cubic_file_without_its_tangents_is_caught() {
    let options = Options::default();
    let mut asset = export(&options);
    let n = asset.targets.len();
    // Zero every in- and out-tangent: the values stay, the curve between them flattens.
    for (i, w) in asset.weights.iter_mut().enumerate() {
        if (i / n) % 3 != 1 {
            *w = 0.0;
        }
    }
    let shown = play(&asset, &options);
    assert!(shown.stretch > BOUND || shown.position > BOUND, "{shown:?}");
}

#[test]
fn the_summary_reports_what_playback_shows() {
    let options = Options::default();
    let dir = temp_dir();
    let path = dir.path().join("page.glb");
    let summary = pagecurl::export(&path, &options).unwrap();
    let reported = summary.playback.expect("glTF reports its playback");
    let shown = play(&load_gltf(&path), &options);
    // The summary measures at 240 Hz on the f64 turn, this test at 960 Hz on the file:
    // they agree to a few per cent.
    assert!(
        (reported.stretch - shown.stretch).abs() <= 0.05 * shown.stretch,
        "{reported:?} vs {shown:?}"
    );
    assert!(
        (reported.position - shown.position).abs() <= 0.05 * shown.position,
        "{reported:?} vs {shown:?}"
    );
}
