//! The glTF output contract, checked on files re-imported with the `gltf` crate: playback
//! reproduces every frame, the sampler is well formed, two-sided UVs and normals are right,
//! and the extras carry the curl parameters.

use crate::common;

use common::{
    GltfAsset, bounds_of, fixture, load_gltf, stated_position_bounds, temp_dir, textbook_deform,
    textbook_normal,
};
use glam::{DVec2, DVec3, Vec3};
use pagecurl::{Grid, Interpolation, Options, Orientation, PageSize, Turn};
use std::f64::consts::{FRAC_PI_2, PI};

/// The default options with the bare sheet: its two faces are the paper (thick pages have
/// their own tests in tests/it/features.rs), and 31 evenly spaced keys (tests/it/playback.rs
/// tests keys placed where the turn needs them).
fn sheet() -> Options {
    Options {
        thickness: 0.0,
        keys: pagecurl::Keys::Even,
        ..Options::default()
    }
}

fn export(options: &Options, name: &str) -> (tempfile::TempDir, GltfAsset) {
    let dir = temp_dir();
    let path = dir.path().join(name);
    pagecurl::export(&path, options).unwrap();
    let asset = load_gltf(&path);
    (dir, asset)
}

/// The position and front normal of rest point `p` at frame `k`, in output coordinates, by the
/// textbook formula with the curl parameters the file gives for that frame (checked on their
/// own against values from outside the code, below).
fn exact(options: &Options, asset: &GltfAsset, k: usize, p: DVec2) -> (DVec3, DVec3) {
    let column = |name: &str| asset.column(name)[k];
    let (theta, apex_y, rotation) = (column("theta"), column("apex_y"), column("rotation"));
    let map_exact = |v: DVec3| match options.orientation {
        Orientation::Flat => DVec3::new(v.x, v.z, -v.y),
        Orientation::Upright => v,
    };
    (
        map_exact(textbook_deform(p, theta, apex_y, rotation)),
        map_exact(textbook_normal(p, theta, apex_y, rotation)),
    )
}

/// Rest point (page frame) of output vertex `v` of a base mesh.
fn rest_point(options: &Options, v: Vec3) -> DVec2 {
    match options.orientation {
        Orientation::Flat => DVec2::new(v.x as f64, -v.z as f64),
        Orientation::Upright => DVec2::new(v.x as f64, v.y as f64),
    }
}

fn check_playback(options: &Options, asset: &GltfAsset) {
    let n = options.frames;
    assert_eq!(asset.keys(), n, "one key per frame");
    assert_eq!(asset.times.len(), n, "one keyframe per frame");
    // CUBICSPLINE holds an in-tangent, a value and an out-tangent per key and target.
    let per_key = match asset.interpolation {
        gltf::animation::Interpolation::CubicSpline => 3,
        _ => 1,
    };
    assert_eq!(
        asset.weights.len(),
        per_key * n * (n - 1),
        "sampler output count = targets × keyframes (× 3 for CUBICSPLINE)"
    );
    assert!(
        asset.times.windows(2).all(|w| w[0] < w[1]),
        "times strictly increase"
    );
    let grid = asset.base.len() / 2;
    for k in 0..n {
        let time = k as f64 / options.fps;
        let key = f64::from(asset.times[k]);
        assert!(
            key <= time && time - key < 1e-6 * time.max(1.0),
            "keyframe {k} at {key}, not k / fps"
        );
        let weights = asset.weights_at(time);
        let (pos, nrm) = asset.blend(&weights);
        for (i, (p, nm)) in pos.iter().zip(&nrm).enumerate() {
            let (want_p, want_n) = exact(options, asset, k, rest_point(options, asset.base[i]));
            let want_n = if i < grid { want_n } else { -want_n };
            let err = (p.as_dvec3() - want_p).length();
            assert!(
                err < 1e-5,
                "frame {k} vertex {i}: {p} vs exact {want_p} ({err:e} m)"
            );
            let err_n = (nm.as_dvec3() - want_n).length();
            assert!(
                err_n < 1e-5,
                "frame {k} vertex {i}: normal {nm} vs exact {want_n}"
            );
            assert!(
                (nm.length() - 1.0).abs() < 1e-5,
                "frame {k} vertex {i}: |n| = {}",
                nm.length()
            );
        }
    }
}

#[test]
fn playback_at_each_keyframe_time_reproduces_the_exact_curl() {
    for name in ["page.glb", "page.gltf"] {
        let options = sheet();
        let (_dir, asset) = export(&options, name);
        check_playback(&options, &asset);
    }
    let options = Options {
        frames: 7,
        keys: pagecurl::Keys::Even,
        fps: 24.0,
        grid: Grid { cols: 5, rows: 7 },
        orientation: Orientation::Upright,
        ..sheet()
    };
    let (_dir, asset) = export(&options, "upright.glb");
    check_playback(&options, &asset);
}

/// What the default `.glb` and `.gltf` rely on: nothing but what every importer tried plays
/// right (Godot 3 bakes CUBICSPLINE weights to no keys at all and reads a sparse accessor
/// without a buffer view as view 0; Blender 5 and assimp misread CUBICSPLINE weights): LINEAR
/// samplers, and every accessor dense, in a buffer view.
#[test]
fn the_default_export_uses_only_linear_samplers_and_dense_accessors() {
    for (name, options) in [
        ("page.glb", Options::default()),
        ("page.gltf", Options::default()),
        ("printed.glb", common::printed(31)),
        (
            "sheet.glb",
            Options {
                thickness: 0.0,
                ..Options::default()
            },
        ),
        (
            "compressed.glb",
            Options {
                compress: true,
                ..Options::default()
            },
        ),
    ] {
        let options = Options {
            keys: Options::default().keys,
            ..options
        };
        let dir = temp_dir();
        let path = dir.path().join(name);
        pagecurl::export(&path, &options).unwrap();
        let json = common::gltf_json(&path);
        let samplers: Vec<&str> = json["animations"]
            .as_array()
            .unwrap()
            .iter()
            .flat_map(|a| a["samplers"].as_array().unwrap())
            .map(|s| s["interpolation"].as_str().unwrap_or("LINEAR"))
            .collect();
        assert!(!samplers.is_empty(), "{name}: an animation");
        assert!(samplers.iter().all(|&i| i == "LINEAR"), "{name}: {samplers:?}");
        for (i, a) in json["accessors"].as_array().unwrap().iter().enumerate() {
            assert!(a.get("sparse").is_none(), "{name}: accessor {i} is sparse: {a}");
            assert!(
                a.get("bufferView").is_some(),
                "{name}: accessor {i} has no buffer view"
            );
        }
    }
}

#[test]
fn linear_blends_neighbouring_frames_and_step_holds_them() {
    let options = Options {
        frames: 5,
        interpolation: Interpolation::Linear,
        ..sheet()
    };
    let (_dir, linear) = export(&options, "linear.glb");
    assert_eq!(linear.interpolation, gltf::animation::Interpolation::Linear);
    // Halfway from key 1 to key 2: targets 0 and 1 (key 0 is the base shape).
    let mid = 1.5 / options.fps;
    let w = linear.weights_at(mid);
    assert!(
        (w[0] - 0.5).abs() < 1e-6 && (w[1] - 0.5).abs() < 1e-6 && w[2] == 0.0,
        "{w:?}"
    );

    let (_dir, step) = export(
        &Options {
            interpolation: Interpolation::Step,
            ..options
        },
        "step.glb",
    );
    assert_eq!(step.interpolation, gltf::animation::Interpolation::Step);
    assert_eq!(step.weights_at(mid), vec![1.0, 0.0, 0.0, 0.0]);
    // At exactly k / fps a STEP player shows frame k, never the one before.
    for k in 0..5 {
        let mut want = vec![0.0; 4];
        if k > 0 {
            want[k - 1] = 1.0;
        }
        assert_eq!(step.weights_at(k as f64 / options.fps), want, "frame {k}");
    }
}

#[test]
fn extras_name_the_targets_and_carry_the_curl_parameters() {
    let options = sheet();
    let (_dir, asset) = export(&options, "page.glb");
    let names: Vec<&str> = asset.mesh_extras["targetNames"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    // A target for every key but the first, whose shape is the base.
    assert_eq!(names.len(), 30);
    assert_eq!((names[0], names[29]), ("key_0002", "key_0031"));
    // The default turn is the code's own curve; what is known of it from outside is that it
    // starts flat on the right and ends flat on the left, half a turn later.
    let (t, time) = (asset.column("t"), asset.column("time"));
    let (theta, rho) = (asset.column("theta"), asset.column("rotation"));
    assert_eq!((theta[0], rho[0]), (FRAC_PI_2, 0.0));
    assert_eq!((theta[30], rho[30]), (FRAC_PI_2, PI));
    for k in 0..31 {
        assert!((t[k] * 30.0 - k as f64).abs() < 1e-12, "t[{k}] = {}", t[k]);
        assert!(
            (time[k] * 30.0 - k as f64).abs() < 1e-12,
            "time[{k}] = {}",
            time[k]
        );
    }
    let page = &asset.mesh_extras["pagecurl"]["page"];
    assert_eq!(
        (page["width"].as_f64(), page["cols"].as_u64()),
        (Some(0.108), Some(24))
    );
}

#[test]
fn a_keyframed_turn_records_its_keys_and_plays_them_back() {
    // 21 frames are t = k / 20, which falls on every key of the example turn: there the curl
    // columns must be the file's own numbers, and the positions the textbook curl of them.
    let path = fixture("turn-example.json");
    let options = Options {
        frames: 21,
        keys: pagecurl::Keys::Even,
        grid: Grid { cols: 8, rows: 12 },
        turn: Turn::from_arg(path.to_str().unwrap()).unwrap(),
        ..sheet()
    };
    let (_dir, asset) = export(&options, "page.glb");
    let file = common::read_json(&path);
    let keys = file["keys"].as_array().unwrap();
    assert_eq!(keys.len(), 7);
    let close = |got: f64, want: f64| (got - want).abs() <= 1e-14 * want.abs().max(1.0);
    for key in keys {
        let number = |name: &str| key[name].as_f64().unwrap();
        let k = (number("t") * 20.0).round() as usize;
        let want = (
            number("theta_deg") * PI / 180.0,
            number("apex") * options.size.height,
            number("rotation_deg") * PI / 180.0,
        );
        let got = (
            asset.column("theta")[k],
            asset.column("apex_y")[k],
            asset.column("rotation")[k],
        );
        assert!(
            close(got.0, want.0) && close(got.1, want.1) && close(got.2, want.2),
            "frame {k}: (θ, Ay, ρ) = {got:?}, the file says {want:?}"
        );
    }
    check_playback(&options, &asset);
}

#[test]
fn every_position_accessor_states_the_exact_bounds_of_its_data() {
    // glTF requires exact `min`/`max` on every POSITION accessor; a morph target's bound its
    // deltas, not the positions they lead to.
    let upright = Options {
        frames: 7,
        keys: pagecurl::Keys::Even,
        orientation: Orientation::Upright,
        ..Options::default()
    };
    for (name, options) in [
        ("page.glb", sheet()),
        ("page.gltf", Options::default()),
        ("upright.glb", upright),
    ] {
        let (dir, asset) = export(&options, name);
        let stated = stated_position_bounds(&dir.path().join(name));
        assert_eq!(stated.len(), 1 + asset.targets.len(), "{name}: accessors");
        assert_eq!(stated[0], bounds_of(&asset.base), "{name}: base");
        for (k, (deltas, _)) in asset.targets.iter().enumerate() {
            assert_eq!(stated[k + 1], bounds_of(deltas), "{name}: target {k}");
        }
    }
}

#[test]
fn each_side_has_its_own_outward_normals_and_reads_the_right_way_round() {
    let options = Options {
        grid: Grid { cols: 4, rows: 6 },
        ..sheet()
    };
    let (_dir, asset) = export(&options, "page.glb");
    let grid = asset.base.len() / 2;
    assert!(
        !asset.double_sided,
        "each side is its own surface, culled from behind"
    );
    // At rest the front faces up (+Y), the back down.
    assert!(asset.base_normals[..grid].iter().all(|n| *n == Vec3::Y));
    assert!(asset.base_normals[grid..].iter().all(|n| *n == Vec3::NEG_Y));
    // Every triangle winds counter-clockwise seen from its own normal's side, in every frame.
    for k in 0..asset.keys() {
        let (pos, nrm) = asset.frame(k);
        for tri in &asset.triangles {
            let [a, b, c] = tri.map(|i| pos[i as usize]);
            let face = (b - a).cross(c - a);
            let vertex_normal = nrm[tri[0] as usize];
            assert!(
                face.dot(vertex_normal) > 0.0,
                "frame {k}: triangle {tri:?} faces the wrong way"
            );
        }
    }
    // UV corners: the front's top-left is the top of the binding; the back's is the top of the
    // outer edge (the back is read after the turn, with the binding on its right).
    let size = PageSize::default();
    let uv_at = |x: f32, y: f32, back: bool| {
        let range = if back { grid..2 * grid } else { 0..grid };
        let i = range
            .into_iter()
            .find(|i| {
                let v = asset.base[*i];
                (v.x - x).abs() < 1e-6 && (-v.z - y).abs() < 1e-6
            })
            .unwrap();
        asset.uvs[i]
    };
    let (w, h) = (size.width as f32, size.height as f32);
    assert_eq!(uv_at(0.0, h, false), [0.0, 0.0]);
    assert_eq!(uv_at(w, h, false), [1.0, 0.0]);
    assert_eq!(uv_at(w, 0.0, false), [1.0, 1.0]);
    assert_eq!(uv_at(w, h, true), [0.0, 0.0]);
    assert_eq!(uv_at(0.0, h, true), [1.0, 0.0]);
    assert_eq!(uv_at(0.0, 0.0, true), [1.0, 1.0]);
}

#[test]
fn the_page_starts_on_plus_x_and_lands_face_down_on_minus_x() {
    let (_dir, asset) = export(&sheet(), "page.glb");
    let (first, _) = asset.frame(0);
    let (last, last_n) = asset.frame(30);
    assert!(first.iter().all(|p| p.x >= 0.0 && p.y == 0.0));
    assert!(
        last.iter().all(|p| p.x <= 1e-7 && p.y.abs() < 1e-7),
        "lands flat on −X"
    );
    let grid = last.len() / 2;
    assert!(
        last_n[..grid].iter().all(|n| (*n - Vec3::NEG_Y).length() < 1e-6),
        "front faces down"
    );
    assert!(
        last_n[grid..].iter().all(|n| (*n - Vec3::Y).length() < 1e-6),
        "back faces up"
    );
}

#[test]
fn same_options_give_the_same_bytes() {
    let dir = temp_dir();
    let options = sheet();
    let (a, b) = (dir.path().join("a.glb"), dir.path().join("b.glb"));
    pagecurl::export(&a, &options).unwrap();
    pagecurl::export(&b, &options).unwrap();
    let bytes = std::fs::read(&a).unwrap();
    assert_eq!(bytes, std::fs::read(&b).unwrap());
    let mut memory = Vec::new();
    let summary = pagecurl::write_glb(&mut memory, &options).unwrap();
    assert_eq!(memory, bytes);
    assert_eq!(summary.bytes, bytes.len() as u64);
}

#[test]
fn the_docs_name_the_materials_and_nodes_every_format_writes() {
    // The table of names between `<!-- names -->` and `<!-- /names -->`, wherever it is.
    let (page, text) = crate::docs::page_holding("<!-- names -->");
    let text = text
        .split("<!-- names -->")
        .nth(1)
        .unwrap()
        .split("<!-- /names -->")
        .next()
        .unwrap();
    let dir = common::temp_dir();
    let options = pagecurl::Options::default();
    pagecurl::export(dir.path().join("page.glb"), &options).unwrap();
    let (doc, _, _) = gltf::import(dir.path().join("page.glb")).unwrap();
    let mut names: Vec<String> = doc.materials().map(|m| m.name().unwrap().to_owned()).collect();
    assert_eq!(names.len(), 3, "{names:?}");
    let scene = doc.scenes().next().unwrap();
    let node = doc.nodes().next().unwrap();
    let animation = doc.animations().next().unwrap();
    for name in [
        scene.name(),
        node.name(),
        node.mesh().unwrap().name(),
        animation.name(),
    ] {
        names.push(name.unwrap().to_owned());
    }
    pagecurl::export(dir.path().join("page.obj"), &options).unwrap();
    let mtl = std::fs::read_to_string(dir.path().join("page.mtl")).unwrap();
    let obj_names: Vec<&str> = mtl.lines().filter_map(|l| l.strip_prefix("newmtl ")).collect();
    assert_eq!(obj_names.len(), 3, "{mtl}");
    for name in names.iter().map(String::as_str).chain(obj_names) {
        assert!(
            text.contains(&format!("`{name}`")),
            "{} does not name {name}",
            page.display()
        );
    }
}

#[test]
fn a_bare_sheets_faces_store_their_positions_once() {
    let dir = temp_dir();
    let sheet = dir.path().join("sheet.glb");
    let options = Options {
        thickness: 0.0,
        ..Options::default()
    };
    pagecurl::export(&sheet, &options).unwrap();
    let (doc, _, _) = gltf::import(&sheet).unwrap();
    let prims: Vec<_> = doc.meshes().next().unwrap().primitives().collect();
    assert_eq!(prims.len(), 2);
    let page = pagecurl::Page::new(options.size, options.grid).unwrap();
    let g = page.grid_vertex_count();
    let positions = |p: &gltf::Primitive| {
        let a = p.get(&gltf::Semantic::Positions).unwrap();
        (a.index(), a.count())
    };
    // One POSITION accessor for both faces, one face's vertices long; the same for every
    // target's deltas.
    assert_eq!(positions(&prims[0]), positions(&prims[1]));
    assert_eq!(positions(&prims[0]).1, g);
    for (a, b) in prims[0].morph_targets().zip(prims[1].morph_targets()) {
        let (a, b) = (a.positions().unwrap(), b.positions().unwrap());
        assert_eq!((a.index(), a.count()), (b.index(), g));
    }
    // Their normals are their own.
    let normals = |p: &gltf::Primitive| p.get(&gltf::Semantic::Normals).unwrap().index();
    assert_ne!(normals(&prims[0]), normals(&prims[1]));
    // The bytes stored for the targets: positions once (one face), normals for both faces.
    let mut accessors = std::collections::BTreeMap::new();
    for p in &prims {
        for t in p.morph_targets() {
            for a in [t.positions().unwrap(), t.normals().unwrap()] {
                accessors.insert(a.index(), a.count() * a.size());
            }
        }
    }
    let targets = prims[0].morph_targets().count();
    assert_eq!(accessors.values().sum::<usize>(), targets * (g * 12 + 2 * g * 12));
}
