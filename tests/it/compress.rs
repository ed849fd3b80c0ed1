//! `--compress`: the file re-imported through meshoptimizer's own decoder (the `meshopt`
//! crate) and played against the exact turn as tests/it/playback.rs plays uncompressed files;
//! its size; and what it refuses.

use crate::common;

use common::playback::{Shown, play};
use common::{GltfAsset, load_gltf, temp_dir};
use pagecurl::{Direction, Options, Orientation, Turn};

/// What rounding may add to the playback stretch of a file whose keys are placed within
/// `bound`: each end of a paper edge moves by at most half a step in each coordinate (√3 / 2
/// steps), and the step is at most the bound times the shortest edge, so an edge's length
/// changes by at most √3 × the bound more.
fn rounding_stretch(bound: f64) -> f64 {
    3f64.sqrt() * bound
}

/// The bound a file's keys were placed for, as its extras say.
fn bound_of(asset: &GltfAsset) -> f64 {
    asset.mesh_extras["pagecurl"]["playback"]["max_error"]
        .as_f64()
        .expect("playback.max_error")
}

/// The step positions are rounded to: the largest power of two not above the bound times
/// the shortest paper edge, and for a page with thickness not above a quarter of it.
fn step(options: &Options, bound: f64) -> f32 {
    let edge = (options.size.width / f64::from(options.grid.cols))
        .min(options.size.height / f64::from(options.grid.rows));
    let mut step = (bound * edge).log2().floor().exp2();
    if options.thickness > 0.0 {
        step = step.min((options.thickness / 4.0).log2().floor().exp2());
    }
    step as f32
}

fn export(dir: &std::path::Path, name: &str, options: &Options) -> (pagecurl::Summary, GltfAsset) {
    let path = dir.join(name);
    let summary = pagecurl::export(&path, options).unwrap();
    (summary, load_gltf(&path))
}

/// Exports `options` plain and compressed, checks that the compressed file decodes to the
/// plain one's keys within the rounding, plays it against the exact turn and checks what it
/// shows against the bound, the rounding and the summary. Returns what it shows, and the
/// playback error the plain file's summary reports.
fn check(what: &str, options: &Options) -> (Shown, pagecurl::playback::PlaybackError) {
    let dir = temp_dir();
    let (plain_summary, plain) = export(dir.path(), "plain.glb", options);
    let compress = Options {
        compress: true,
        ..options.clone()
    };
    let (summary, packed) = export(dir.path(), "packed.glb", &compress);
    let packed = packed.in_order_of(&plain);
    assert_eq!(packed.keys(), plain.keys(), "{what}: the same keys");
    assert_eq!(packed.times, plain.times, "{what}: times are stored exactly");
    assert_eq!(
        packed.weights, plain.weights,
        "{what}: weights are stored exactly"
    );
    // The same triangles, each wound the same way (the codec may rotate a triangle).
    let canonical = |a: &GltfAsset| {
        let mut t: Vec<[u32; 3]> = (a.triangles.iter())
            .map(|t| {
                let r = (0..3).min_by_key(|&r| t[r]).unwrap();
                [t[r], t[(r + 1) % 3], t[(r + 2) % 3]]
            })
            .collect();
        t.sort_unstable();
        t
    };
    let (mine, theirs) = (canonical(&packed), canonical(&plain));
    let only = |a: &[[u32; 3]], b: &[[u32; 3]]| {
        a.iter()
            .filter(|t| !b.contains(t))
            .take(4)
            .copied()
            .collect::<Vec<_>>()
    };
    assert!(
        mine == theirs,
        "{what}: triangles differ: {:?} against {:?}",
        only(&mine, &theirs),
        only(&theirs, &mine)
    );
    for (a, b) in packed.uvs.iter().zip(&plain.uvs) {
        assert!(
            (a[0] - b[0]).abs() <= 0.5 / 65535.0 + 1e-7,
            "{what}: {a:?} vs {b:?}"
        );
        assert!(
            (a[1] - b[1]).abs() <= 0.5 / 65535.0 + 1e-7,
            "{what}: {a:?} vs {b:?}"
        );
    }
    // Every key within half a step of the plain one in each coordinate (2^-18 m on the
    // default page), normals within half of 2^-8 (a basis's keys add up the roundings of the
    // targets they mix, each finer for it: their base's and theirs, 2^-8 at most).
    let bound = bound_of(&packed);
    let step = step(options, bound);
    let normal_step = if summary.basis {
        2f32.powi(-8)
    } else {
        2f32.powi(-9)
    };
    for k in 0..plain.keys() {
        let (p, n) = packed.key_shape(k);
        let (q, m) = plain.key_shape(k);
        for (a, b) in p.iter().zip(&q) {
            assert!(
                (*a - *b).abs().max_element() <= step / 2.0 + 1e-7,
                "{what}: key {k}: {a} vs {b}"
            );
        }
        for (a, b) in n.iter().zip(&m) {
            assert!(
                (*a - *b).abs().max_element() <= normal_step + 1e-6,
                "{what}: key {k}: {a} vs {b}"
            );
        }
    }
    let shown = play(&packed, options);
    assert!(
        shown.stretch <= bound + rounding_stretch(bound) && shown.position <= bound,
        "{what}: {shown:?} (bound {bound:e})"
    );
    // The summary tells what the compressed file shows (at 240 Hz on the probes, against
    // this test's 960 Hz on every vertex).
    let reported = summary.playback.expect("glTF reports its playback");
    assert!(
        (reported.stretch - shown.stretch).abs() <= 0.05 * shown.stretch,
        "{what}: {reported:?} vs {shown:?}"
    );
    assert!(
        (reported.position - shown.position).abs() <= 0.05 * shown.position,
        "{what}: {reported:?} vs {shown:?}"
    );
    (shown, plain_summary.playback.expect("glTF reports its playback"))
}

#[test]
fn the_compressed_default_export_decodes_to_its_keys_and_plays_within_the_bound_and_the_rounding() {
    // On a basis (the default), whose rounding is finer by the most weight a key puts on
    // the targets: within the bound itself.
    let (shown, plain) = check("default", &Options::default());
    assert!(shown.stretch <= 1e-3 && shown.position <= 1e-3, "{shown:?}");
    // Rounding shows: the summary does not report the plain file's figure.
    assert!(shown.stretch != plain.stretch, "{shown:?} against {plain:?}");
    // One target a key.
    let keys = Options {
        targets: pagecurl::Targets::Keys,
        ..Options::default()
    };
    let (shown, plain) = check("one target a key", &keys);
    assert!(shown.stretch > plain.stretch, "{shown:?} against {plain:?}");
}

#[test]
fn compressed_sheets_thick_pages_and_every_placement_decode_and_play_within_the_bound() {
    let grid = pagecurl::Grid { cols: 10, rows: 14 };
    let example = Turn::from_arg(common::fixture("turn-example.toml").to_str().unwrap()).unwrap();
    let cases = [
        (
            "sheet, right to left, upright, flick",
            Options {
                thickness: 0.0,
                direction: Direction::Rtl,
                orientation: Orientation::Upright,
                turn: Turn::Flick,
                grid,
                ..Options::default()
            },
        ),
        (
            "1 mm thick, reversed, the keyframe example",
            Options {
                thickness: 1e-3,
                reverse: true,
                turn: example,
                grid,
                ..Options::default()
            },
        ),
    ];
    for (what, options) in cases {
        check(what, &options);
    }
}

#[test]
fn a_file_whose_rounding_is_coarser_than_the_step_is_caught() {
    // A compressed file, its POSITION deltas rounded again, to sixteen times the step.
    let options = Options {
        grid: pagecurl::Grid { cols: 10, rows: 14 },
        ..Options::default()
    };
    let dir = temp_dir();
    let (_, plain) = export(dir.path(), "plain.glb", &options);
    let compress = Options {
        compress: true,
        ..options.clone()
    };
    let (_, packed) = export(dir.path(), "packed.glb", &compress);
    let mut packed = packed.in_order_of(&plain);
    let bound = bound_of(&packed);
    let coarse = 16.0 * step(&options, bound);
    for (deltas, _) in &mut packed.targets {
        for d in deltas {
            *d = (*d / coarse).round() * coarse;
        }
    }
    let shown = play(&packed, &options);
    assert!(shown.stretch > bound + rounding_stretch(bound), "{shown:?}");
}

#[test]
fn compressed_is_a_fifth_of_plain_and_cubic_beats_gltfpack_of_the_former_default() {
    // gltfpack 1.3.0 -cc of `--frames 31 --interpolation linear` (the former default): 185952
    // bytes, measured by scripts/compress_bench (BENCHMARKS.md).
    const GLTFPACK_CC: u64 = 185_952;
    // That budget was set for cubic keys, a fifth of the default LINEAR ones; one target a
    // key compressed takes at most a fifth of its plain bytes.
    let dir = temp_dir();
    for interpolation in [pagecurl::Interpolation::Cubic, pagecurl::Interpolation::Linear] {
        let options = Options {
            interpolation,
            targets: pagecurl::Targets::Keys,
            ..Options::default()
        };
        let (plain, _) = export(dir.path(), "plain.glb", &options);
        let compress = Options {
            compress: true,
            ..options
        };
        let (packed, _) = export(dir.path(), "packed.glb", &compress);
        assert_eq!(packed.frames, plain.frames, "the same keys");
        if interpolation == pagecurl::Interpolation::Cubic {
            assert!(packed.bytes <= GLTFPACK_CC, "{} bytes", packed.bytes);
        }
        assert!(
            5 * packed.bytes <= plain.bytes,
            "{interpolation:?}: {} of {} bytes",
            packed.bytes,
            plain.bytes
        );
    }
    // The default, on a basis: at most 400 KB compressed, a quarter of its plain bytes.
    let (plain, _) = export(dir.path(), "plain.glb", &Options::default());
    let compress = Options {
        compress: true,
        ..Options::default()
    };
    let (packed, _) = export(dir.path(), "packed.glb", &compress);
    assert!(packed.basis && packed.frames == plain.frames, "{packed:?}");
    assert!(
        packed.bytes <= 400_000 && 4 * packed.bytes <= plain.bytes,
        "{} of {} bytes",
        packed.bytes,
        plain.bytes
    );
    // A key more adds one target: under 4 bytes a vertex (24 uncompressed).
    let keys = |frames: usize| {
        let options = Options {
            compress: true,
            keys: pagecurl::Keys::Even,
            frames,
            ..Options::default()
        };
        export(dir.path(), "even.glb", &options).0.bytes
    };
    let per_key = (keys(41) - keys(21)) / 20;
    assert!(per_key < 4 * plain.vertices as u64, "{per_key} bytes a key");
}

#[test]
fn a_compressed_gltf_names_its_buffer_and_a_fallback_without_data() {
    let dir = temp_dir();
    let options = Options {
        compress: true,
        ..Options::default()
    };
    let path = dir.path().join("page.gltf");
    pagecurl::export(&path, &options).unwrap();
    let root = common::read_json(&path);
    assert_eq!(
        root["extensionsRequired"],
        serde_json::json!(["EXT_meshopt_compression"])
    );
    assert_eq!(root["buffers"][0]["uri"], "page.bin");
    assert!(root["buffers"][1].get("uri").is_none());
    assert_eq!(
        root["buffers"][1]["extensions"]["EXT_meshopt_compression"]["fallback"],
        true
    );
    let bin = std::fs::metadata(dir.path().join("page.bin")).unwrap().len();
    assert_eq!(root["buffers"][0]["byteLength"], bin);
    // It plays as the .glb does.
    let asset = load_gltf(&path);
    let glb = dir.path().join("page.glb");
    pagecurl::export(&glb, &options).unwrap();
    let other = load_gltf(&glb);
    assert_eq!(asset.base, other.base);
    assert_eq!(asset.targets, other.targets);
}

#[test]
fn compression_is_refused_for_formats_without_buffer_views() {
    let dir = temp_dir();
    for name in ["page.obj", "page.pc2", "page.mdd"] {
        let options = Options {
            compress: true,
            ..Options::default()
        };
        let e = pagecurl::export(dir.path().join(name), &options).unwrap_err();
        assert!(
            e.to_string().starts_with("compress: applies to glTF output only"),
            "{name}: {e}"
        );
    }
    assert!(common::listing(dir.path()).is_empty(), "nothing written");
}
