//! What an engine shows between keys: the `.glb` is read back with the `gltf` crate, its
//! sampler evaluated as the glTF specification defines STEP, LINEAR and CUBICSPLINE at many
//! instants between keys, and the mesh shown compared with the exact turn at each instant.

use crate::common;

use common::playback::play;
use common::{GltfAsset, load_gltf, temp_dir};
use pagecurl::{Interpolation, Keys, Options, Turn};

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
        assert_eq!(asset.interpolation, gltf::animation::Interpolation::Linear);
        assert!(
            // A basis of at most 48 targets (the flick's 18 the most; the default turn's 14).
            asset.targets.len() <= 48,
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
        // No key a sliver before the next: Blender's importers take keys within a hundredth
        // of a frame as one (its BEZT_BINARYSEARCH_THRESH; 0.42 ms at its default 24 fps:
        // Blender 5 merged the example's last two keys when they were 0.32 ms apart). The
        // flick's fastest keys, placed within 60 % of the bound for its basis, are 1.3 ms apart.
        let closest = asset
            .times
            .windows(2)
            .map(|w| f64::from(w[1] - w[0]))
            .fold(f64::INFINITY, f64::min);
        assert!(closest >= 1e-3, "{}: keys {closest:.2e} s apart", turn.label());
    }
}

#[test]
fn the_default_page_is_a_basis_of_few_targets_weighted_within_0_to_1() {
    let sheet = Options {
        thickness: 0.0,
        ..Options::default()
    };
    let printed = Options {
        front_image: Some(common::fixture("front.png")),
        back_image: Some(common::fixture("back.jpg")),
        ..Options::default()
    };
    for (name, options) in [
        ("page", Options::default()),
        ("sheet", sheet),
        ("printed", printed),
    ] {
        let dir = temp_dir();
        let path = dir.path().join("page.glb");
        let summary = pagecurl::export(&path, &options).unwrap();
        let bytes = std::fs::metadata(&path).unwrap().len();
        let asset = load_gltf(&path);
        let (keys, targets) = (asset.times.len(), asset.targets.len());
        assert!(
            summary.basis && summary.targets == Some(targets),
            "{name}: {summary:?}"
        );
        assert!(
            targets <= 48 && targets < keys - 1,
            "{name}: {targets} targets, {keys} keys"
        );
        assert!(bytes <= 2_500_000, "{name}: {bytes} bytes");
        // Every weight in [0, 1] (Blender's and Unity's sliders clamp to it); none at the
        // first key, the base shape; the landed page the first target alone.
        assert_eq!(
            asset.weights.len(),
            keys * targets,
            "{name}: dense LINEAR weights"
        );
        assert!(asset.weights.iter().all(|w| (0.0..=1.0).contains(w)), "{name}");
        assert!(
            asset.weights[..targets].iter().all(|&w| w == 0.0),
            "{name}: key 0"
        );
        let last = &asset.weights[(keys - 1) * targets..];
        assert!(
            last[0] > 0.0 && last[1..].iter().all(|&w| w == 0.0),
            "{name}: {last:?}"
        );
        let json = common::gltf_json(&path);
        let names = json["meshes"][0]["extras"]["targetNames"].as_array().unwrap();
        assert_eq!(names[0], "basis_01", "{name}");
        assert_eq!(names.len(), targets, "{name}");
        let shown = play(&asset, &options);
        assert!(
            shown.stretch <= BOUND && shown.position <= BOUND,
            "{name}: {shown:?}"
        );
    }
    // One target a key on request.
    let options = Options {
        targets: pagecurl::Targets::Keys,
        ..Options::default()
    };
    let asset = export(&options);
    assert_eq!(asset.targets.len() + 1, asset.times.len());
}

#[test]
fn cubic_keys_placed_for_the_bound_keep_it_with_fewer_keys() {
    let linear = export(&Options::default());
    let options = Options {
        interpolation: Interpolation::Cubic,
        ..Options::default()
    };
    let cubic = export(&options);
    assert_eq!(cubic.interpolation, gltf::animation::Interpolation::CubicSpline);
    assert!(
        cubic.keys() < linear.keys(),
        "{} cubic keys, {} linear",
        cubic.keys(),
        linear.keys()
    );
    let shown = play(&cubic, &options);
    assert!(shown.stretch <= BOUND && shown.position <= BOUND, "{shown:?}");
}

#[test]
fn default_keys_half_a_spacing_early_are_caught() {
    // Every key but the last played halfway between its own time and the key before's: what
    // a player shows of a file whose times are off.
    let options = Options::default();
    let mut asset = export(&options);
    let n = asset.times.len();
    let last = asset.times[n - 1];
    for k in (1..n).rev() {
        asset.times[k] = 0.5 * (asset.times[k - 1] + asset.times[k]);
    }
    asset.times[n - 1] = last;
    let shown = play(&asset, &options);
    assert!(shown.position > BOUND, "{shown:?}");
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
    let options = Options {
        interpolation: Interpolation::Cubic,
        ..Options::default()
    };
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
