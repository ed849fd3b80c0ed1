//! `pagecurl::inspect` on pagecurl's own exports, on foreign files built by hand, on broken
//! files, and under a seeded mutation fuzz.

use crate::common;

use base64::Engine as _;
use common::{Rng, glb_bytes, glb_raw, mutate, sheet, temp_dir};
use pagecurl::inspect::{Report, inspect};
use pagecurl::{Error, Options};
use serde_json::{Value, json};
use std::path::{Path, PathBuf};

/// The message of the `InvalidInput` or `Inspect` error that inspecting `path` must give.
#[track_caller]
fn refusal(path: &Path) -> String {
    match inspect(path) {
        Err(Error::InvalidInput { message, .. }) => message,
        Err(Error::Inspect { source, .. }) => source.to_string(),
        Err(e) => panic!("{}: not InvalidInput or Inspect: {e}", path.display()),
        Ok(r) => panic!("{}: accepted:\n{r}", path.display()),
    }
}

#[track_caller]
fn refused_with(path: &Path, expected: &str) {
    let message = refusal(path);
    assert!(
        message.contains(expected),
        "{}: {message:?} lacks {expected:?}",
        path.display()
    );
}

#[track_caller]
fn ok(path: &Path) -> Report {
    inspect(path).unwrap_or_else(|e| panic!("{e}"))
}

// ---------------------------------------------------------------------------------------------
// (a) pagecurl's own exports.

#[test]
fn own_exports_agree_with_the_exporters_metrics() {
    let dir = temp_dir();
    let options = sheet(9);
    for name in ["page.glb", "page.gltf", "page.obj"] {
        let summary = pagecurl::export(dir.path().join(name), &options).unwrap();
        let gltf = !name.ends_with(".obj");
        let (file, block) = if gltf {
            let file = dir.path().join(name);
            let block = common::load_gltf(&file).mesh_extras["pagecurl"].clone();
            (file, block)
        } else {
            let sidecar = std::fs::read(dir.path().join("page.json")).unwrap();
            (
                dir.path().join("page_0004.obj"),
                serde_json::from_slice(&sidecar).unwrap(),
            )
        };
        let report = ok(&file);
        // An animation playing one target per keyframe: the frames are the targets (the base
        // shape is only the reference of the edge errors), so they match the export's.
        assert_eq!(report.frames, summary.frames, "{name}");
        assert_eq!(report.per_frame.len(), report.frames);
        assert_eq!(report.vertices, summary.vertices, "{name}");
        assert_eq!(report.triangles, summary.triangles, "{name}");
        assert!(report.has_normals);
        assert_eq!(report.skipped_edges, 0);

        // Per frame, the exporter measured against the rest page; frame 0 here is that page.
        let expected = common::column(&block, "max_edge_error");
        assert_eq!(expected.len(), summary.frames);
        for (k, want) in expected.iter().enumerate() {
            let got = report.per_frame[k].max_edge_error.unwrap();
            assert!((got - want).abs() < 1e-6, "{name} frame {k}: {got} vs {want}");
        }
        let worst = report.worst.max_edge_error.as_ref().unwrap().value;
        assert!(
            (worst - summary.metrics.max_edge_error).abs() < 1e-6,
            "{name}: {worst} vs {}",
            summary.metrics.max_edge_error
        );
        assert!(
            summary.metrics.max_edge_error > 1e-4,
            "the check has something to see"
        );
        for f in &report.per_frame {
            assert!(f.min_height.unwrap() >= -1e-6, "{name} frame {}", f.index);
            assert!(f.max_normal_error.unwrap() < 1e-5, "{name} frame {}", f.index);
            assert_eq!(f.non_finite_positions + f.non_finite_normals, 0);
        }

        // The curl parameters, frame by frame.
        let curl = report.curl.as_ref().expect("curl parameters found");
        assert_eq!(curl.frames_with_parameters, summary.frames);
        assert_eq!(curl.version, Some(1));
        assert_eq!((curl.cols, curl.rows), (Some(6), Some(9)));
        assert_eq!(curl.orientation.as_deref(), Some("flat"));
        let columns = ["t", "theta", "apex_y", "rotation"].map(|c| common::column(&block, c));
        for k in 0..summary.frames {
            let c = report.per_frame[k].curl.expect("parameters");
            assert_eq!(
                [c.t, c.theta, c.apex_y, c.rotation],
                columns.clone().map(|col| col[k])
            );
        }
        if gltf {
            let a = report.animation.as_ref().expect("animation");
            // The first key shows the base shape: every other key a target of its own.
            assert_eq!(a.keyframes, summary.frames);
            assert_eq!(a.one_hot, summary.frames - 1);
            assert!(a.in_order && a.not_one_hot.is_empty());
            assert_eq!(a.interpolation, "LINEAR");
            assert_eq!(report.per_frame[0].label, "base");
            assert_eq!(report.per_frame[1].label, "key_0002");
            assert!(
                report.source.contains("played one per keyframe"),
                "{}",
                report.source
            );
            for k in 0..summary.frames {
                let t = report.per_frame[k].time.unwrap();
                assert!((t - k as f64 / options.fps).abs() < 1e-6);
            }
        } else {
            assert_eq!(report.per_frame[0].label, "page_0001.obj");
            assert!(report.animation.is_none());
        }
        let text = report.to_string();
        for part in ["frames", "vertices", "worst edge error", "up axis"] {
            assert!(text.contains(part), "{text}");
        }
    }
}

#[test]
fn an_obj_sequence_is_found_from_any_frame_its_sidecar_or_its_name() {
    let dir = temp_dir();
    pagecurl::export(dir.path().join("page.obj"), &sheet(9)).unwrap();
    let reports: Vec<Report> = ["page_0001.obj", "page_0009.obj", "page.json", "page.obj"]
        .iter()
        .map(|n| ok(&dir.path().join(n)))
        .collect();
    for r in &reports {
        assert_eq!(r.frames, 9);
        assert_eq!(r.per_frame[8].label, "page_0009.obj");
        assert_eq!(
            r.per_frame[4].max_edge_error,
            reports[0].per_frame[4].max_edge_error
        );
    }
}

#[test]
fn long_animations_list_the_ends_and_the_worst_frames() {
    let dir = temp_dir();
    let options = Options {
        frames: 61,
        keys: pagecurl::Keys::Even,
        ..sheet(9)
    };
    pagecurl::export(dir.path().join("page.glb"), &options).unwrap();
    let report = ok(&dir.path().join("page.glb"));
    let text = report.to_string();
    let rows = text
        .lines()
        .filter(|l| l.trim_start().starts_with(|c: char| c.is_ascii_digit()))
        .count();
    assert!((10..=13).contains(&rows), "{rows} rows:\n{text}");
    let worst = report.worst.max_edge_error.clone().unwrap();
    assert!(
        text.contains(&format!("  {}  {}", worst.frame, worst.label)),
        "{text}"
    );
    assert!(text.contains("of 61 frames listed"), "{text}");
    let json = serde_json::to_value(&report).unwrap();
    assert_eq!(json["per_frame"].as_array().unwrap().len(), 61);
}

// ---------------------------------------------------------------------------------------------
// (b) Foreign glTF files, built by hand.

/// A glTF asset under construction: one binary buffer, its views and accessors.
struct Asset {
    root: Value,
    bin: Vec<u8>,
}

impl Default for Asset {
    fn default() -> Asset {
        Asset {
            root: json!({
                "asset": {"version": "2.0", "generator": "tests/it/inspect.rs"},
                "buffers": [{"byteLength": 0}],
                "bufferViews": [],
                "accessors": [],
            }),
            bin: Vec::new(),
        }
    }
}

fn f32_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|v| v.to_le_bytes()).collect()
}

impl Asset {
    fn view(&mut self, bytes: &[u8], stride: Option<usize>) -> usize {
        let view = append(&mut self.root, &mut self.bin, bytes);
        if let Some(s) = stride {
            self.root["bufferViews"][view]["byteStride"] = json!(s);
        }
        view
    }

    fn accessor(&mut self, accessor: Value) -> usize {
        push_accessor(&mut self.root, accessor)
    }

    /// A float VEC3 accessor (with bounds, as glTF requires for POSITION).
    fn vec3(&mut self, values: &[f32]) -> usize {
        let view = self.view(&f32_bytes(values), None);
        let axis = |k: usize| values.iter().skip(k).step_by(3).copied();
        let min: Vec<f32> = (0..3).map(|k| axis(k).fold(f32::INFINITY, f32::min)).collect();
        let max: Vec<f32> = (0..3)
            .map(|k| axis(k).fold(f32::NEG_INFINITY, f32::max))
            .collect();
        self.accessor(
            json!({"bufferView": view, "componentType": 5126, "count": values.len() / 3,
            "type": "VEC3", "min": min, "max": max}),
        )
    }

    fn scalars(&mut self, values: &[f32]) -> usize {
        let view = self.view(&f32_bytes(values), None);
        self.accessor(
            json!({"bufferView": view, "componentType": 5126, "count": values.len(), "type": "SCALAR"}),
        )
    }

    fn indices(&mut self, values: &[u16]) -> usize {
        let bytes: Vec<u8> = values.iter().flat_map(|v| v.to_le_bytes()).collect();
        let view = self.view(&bytes, None);
        self.accessor(
            json!({"bufferView": view, "componentType": 5123, "count": values.len(), "type": "SCALAR"}),
        )
    }

    fn root(&self, meshes: Value) -> Value {
        let mut root = self.root.clone();
        root["meshes"] = meshes;
        root["nodes"] = json!([{"mesh": 0, "name": "n"}]);
        root["scenes"] = json!([{"nodes": [0]}]);
        root["scene"] = json!(0);
        root
    }
}

/// Writes `root` as a `.gltf` whose buffer is a base64 `data:` URI.
fn write_gltf(path: &Path, mut root: Value, bin: &[u8]) {
    let data = base64::engine::general_purpose::STANDARD.encode(bin);
    root["buffers"][0]["uri"] = json!(format!("data:application/octet-stream;base64,{data}"));
    std::fs::write(path, serde_json::to_vec_pretty(&root).unwrap()).unwrap();
}

/// How target 0's POSITION delta (vertex 1 moves by +1 in x) and target 1's (vertex 2 moves
/// by −1.5 in y) are stored.
#[derive(Clone, Copy, Debug)]
enum Deltas {
    /// Plain floats.
    Dense,
    /// Sparse: target 0 over a buffer view of zeros, target 1 without a buffer view.
    Sparse,
    /// Target 0 as normalized signed bytes (127 → 1.0, stride 4); target 1 floats.
    NormalizedBytes,
}

/// The unit right triangle (0,0,0), (1,0,0), (0,1,0), non-indexed, with two morph targets.
fn triangle(deltas: Deltas, normals: bool) -> (Value, Vec<u8>) {
    let mut a = Asset::default();
    let base = a.vec3(&[0., 0., 0., 1., 0., 0., 0., 1., 0.]);
    let t1 = [0., 0., 0., 0., 0., 0., 0., -1.5, 0.];
    let (t0, t1) = match deltas {
        Deltas::Dense => (a.vec3(&[0., 0., 0., 1., 0., 0., 0., 0., 0.]), a.vec3(&t1)),
        Deltas::Sparse => {
            let zeros = a.view(&[0u8; 36], None);
            let i0 = a.view(&1u16.to_le_bytes(), None);
            let v0 = a.view(&f32_bytes(&[1., 0., 0.]), None);
            let i1 = a.view(&[2u8], None);
            let v1 = a.view(&f32_bytes(&[0., -1.5, 0.]), None);
            let t0 = a.accessor(
                json!({"bufferView": zeros, "componentType": 5126, "count": 3, "type": "VEC3",
                "min": [0, 0, 0], "max": [1, 0, 0],
                "sparse": {"count": 1, "indices": {"bufferView": i0, "componentType": 5123},
                           "values": {"bufferView": v0}}}),
            );
            let t1 = a.accessor(json!({"componentType": 5126, "count": 3, "type": "VEC3",
                "min": [0, -1.5, 0], "max": [0, 0, 0],
                "sparse": {"count": 1, "indices": {"bufferView": i1, "componentType": 5121},
                           "values": {"bufferView": v1}}}));
            (t0, t1)
        }
        Deltas::NormalizedBytes => {
            let view = a.view(&[0, 0, 0, 0, 127, 0, 0, 0, 0, 0, 0, 0], Some(4));
            let t0 = a.accessor(
                json!({"bufferView": view, "componentType": 5120, "normalized": true,
                "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 0, 0]}),
            );
            (t0, a.vec3(&t1))
        }
    };
    let mut attributes = json!({"POSITION": base});
    let mut target0 = json!({"POSITION": t0});
    if normals {
        attributes["NORMAL"] = json!(a.vec3(&[0., 0., 1., 0., 0., 1., 0., 0., 1.]));
        // Vertex 0's normal doubles in target 0; target 1 has no NORMAL.
        target0["NORMAL"] = json!(a.vec3(&[0., 0., 1., 0., 0., 0., 0., 0., 0.]));
    }
    let mesh = json!([{"name": "tri", "primitives": [{"attributes": attributes,
        "targets": [target0, {"POSITION": t1}]}]}]);
    (a.root(mesh), a.bin)
}

#[track_caller]
fn check_triangle(report: &Report, normals: bool) {
    assert_eq!(
        (report.frames, report.vertices, report.triangles, report.edges),
        (3, 3, 1, 3)
    );
    assert!(report.animation.is_none() && report.curl.is_none());
    assert_eq!(report.has_normals, normals);
    // Target 0 carries NORMAL deltas when the mesh has normals; target 1 never does.
    assert_eq!(report.target_normals, Some((usize::from(normals), 2)));
    let labels: Vec<&str> = report.per_frame.iter().map(|f| f.label.as_str()).collect();
    assert_eq!(labels, ["base", "target 0", "target 1"]);
    let f = &report.per_frame;
    // Frame 1: edge 0–1 doubles. Frame 2: edge 0–2 halves, vertex 2 at y = −0.5.
    assert_eq!(f[0].max_edge_error, Some(0.0));
    assert_eq!(f[1].max_edge_error, Some(1.0));
    assert_eq!(f[2].max_edge_error, Some(0.5));
    assert_eq!(
        [f[0].min_height, f[1].min_height, f[2].min_height],
        [Some(0.0), Some(0.0), Some(-0.5)]
    );
    let normal_errors = [
        f[0].max_normal_error,
        f[1].max_normal_error,
        f[2].max_normal_error,
    ];
    if normals {
        assert_eq!(normal_errors, [Some(0.0), Some(1.0), Some(0.0)]);
        assert_eq!(report.worst.max_normal_error.as_ref().unwrap().frame, 1);
    } else {
        assert_eq!(normal_errors, [None, None, None]);
        assert!(report.worst.max_normal_error.is_none());
        assert!(!report.to_string().contains("normal err"));
    }
    assert_eq!(report.worst.max_edge_error.as_ref().unwrap().frame, 1);
    let lowest = report.worst.min_height.as_ref().unwrap();
    assert_eq!((lowest.frame, lowest.value), (2, -0.5));
}

#[test]
fn a_hand_made_triangle_with_two_targets_in_every_encoding() {
    let dir = temp_dir();
    for deltas in [Deltas::Dense, Deltas::Sparse, Deltas::NormalizedBytes] {
        for normals in [true, false] {
            let (root, bin) = triangle(deltas, normals);
            let gltf = dir.path().join("tri.gltf");
            write_gltf(&gltf, root.clone(), &bin);
            let report = ok(&gltf);
            check_triangle(&report, normals);
            assert_eq!(report.kind, pagecurl::inspect::FileKind::Gltf);
            assert!(report.notes.is_empty(), "{deltas:?}: {:?}", report.notes);
            let glb = dir.path().join("tri.glb");
            std::fs::write(&glb, glb_bytes(&root, &bin)).unwrap();
            let report = ok(&glb);
            check_triangle(&report, normals);
            assert_eq!(report.kind, pagecurl::inspect::FileKind::Glb);
        }
    }
}

#[test]
fn a_buffer_in_a_percent_encoded_file_beside_the_gltf() {
    let dir = temp_dir();
    let (mut root, bin) = triangle(Deltas::Dense, true);
    std::fs::write(dir.path().join("my data.bin"), &bin).unwrap();
    root["buffers"][0]["uri"] = json!("my%20data.bin");
    let path = dir.path().join("tri.gltf");
    std::fs::write(&path, serde_json::to_vec(&root).unwrap()).unwrap();
    check_triangle(&ok(&path), true);
    std::fs::write(dir.path().join("my data.bin"), &bin[..bin.len() - 4]).unwrap();
    refused_with(&path, "byteLength is");
}

/// A mesh of two primitives over the triangle's vertices (indexed), each with two morph
/// targets: sharing every accessor, or each with its own copies.
fn two_primitives(shared: bool) -> (Value, Vec<u8>) {
    let mut a = Asset::default();
    let primitive = |a: &mut Asset, indices: &[u16]| {
        let position = a.vec3(&[0., 0., 0., 1., 0., 0., 0., 1., 0.]);
        let t0 = a.vec3(&[0., 0., 0., 1., 0., 0., 0., 0., 0.]);
        let t1 = a.vec3(&[0., 0., 0., 0., 0., 0., 0., -1.5, 0.]);
        let i = a.indices(indices);
        json!({"attributes": {"POSITION": position}, "indices": i,
               "targets": [{"POSITION": t0}, {"POSITION": t1}]})
    };
    let front = primitive(&mut a, &[0, 1, 2]);
    let back = if shared {
        let mut back = front.clone();
        back["indices"] = json!(a.indices(&[0, 2, 1]));
        back
    } else {
        primitive(&mut a, &[0, 2, 1])
    };
    (a.root(json!([{"primitives": [front, back]}])), a.bin)
}

#[test]
fn primitives_sharing_accessors_share_vertices_and_others_add_theirs() {
    let dir = temp_dir();
    let path = dir.path().join("two.gltf");
    for (shared, vertices, edges) in [(true, 3, 3), (false, 6, 6)] {
        let (root, bin) = two_primitives(shared);
        write_gltf(&path, root, &bin);
        let r = ok(&path);
        assert_eq!(
            (r.frames, r.vertices, r.triangles, r.edges),
            (3, vertices, 2, edges)
        );
        assert!(!r.has_normals);
        let errors: Vec<Option<f64>> = r.per_frame.iter().map(|f| f.max_edge_error).collect();
        assert_eq!(errors, [Some(0.0), Some(1.0), Some(0.5)]);
        assert!(r.source.contains("2 primitives"), "{}", r.source);
    }
}

#[test]
fn an_animation_reports_keyframes_and_which_are_one_hot() {
    let dir = temp_dir();
    let path = dir.path().join("anim.glb");
    for (weights, one_hot, not_one_hot, in_order, times) in [
        // A frame sequence: the frames are the two targets, the base only their reference.
        (vec![1., 0., 0., 1.], 2, vec![], true, vec![Some(0.0), Some(1.0)]),
        // All zero (the base), one-hot, no 1 at all, a 1 beside another weight.
        (
            vec![0., 0., 1., 0., 0.5, 0.5, 1., 0.5],
            1,
            vec![2, 3],
            false,
            vec![Some(0.0), Some(1.0), None],
        ),
    ] {
        let (mut root, mut bin) = triangle(Deltas::Dense, false);
        let mut a = Asset {
            root: root.clone(),
            bin: std::mem::take(&mut bin),
        };
        let keys = weights.len() / 2;
        let input = a.scalars(&(0..keys).map(|k| k as f32).collect::<Vec<_>>());
        let output = a.scalars(&weights);
        root = a.root(root["meshes"].clone());
        root["animations"] = json!([{"name": "play", "samplers": [{"input": input, "output": output,
            "interpolation": "STEP"}], "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}]}]);
        std::fs::write(&path, glb_bytes(&root, &a.bin)).unwrap();
        let r = ok(&path);
        let anim = r.animation.as_ref().expect("animation");
        assert_eq!(anim.keyframes, keys);
        assert_eq!(anim.interpolation, "STEP");
        assert_eq!(anim.one_hot, one_hot);
        assert_eq!(anim.not_one_hot, not_one_hot);
        assert_eq!(anim.in_order, in_order);
        assert_eq!(anim.name.as_deref(), Some("play"));
        assert_eq!(anim.node_name.as_deref(), Some("n"));
        let got: Vec<Option<f64>> = r.per_frame.iter().map(|f| f.time).collect();
        assert_eq!(got, times);
        assert_eq!(r.time_unit, Some("seconds"));
    }
}

#[test]
fn rule_violations_that_do_not_stop_reading_are_notes() {
    let dir = temp_dir();
    let (mut root, bin) = triangle(Deltas::Dense, true);
    root["accessors"][0].as_object_mut().unwrap().remove("min");
    root["meshes"]
        .as_array_mut()
        .unwrap()
        .insert(0, json!({"primitives": [{"attributes": {"POSITION": 0}}]}));
    root["nodes"][0]["mesh"] = json!(1);
    let path = dir.path().join("tri.gltf");
    write_gltf(&path, root, &bin);
    let r = ok(&path);
    check_triangle(&r, true);
    assert!(r.source.starts_with("mesh 1 \"tri\""), "{}", r.source);
    let notes = r.notes.join("\n");
    assert!(
        notes.contains("glTF validation") && notes.contains("min"),
        "{notes}"
    );
    assert!(notes.contains("the first with morph targets"), "{notes}");
}

// ---------------------------------------------------------------------------------------------
// (b) Foreign OBJ sequences.

#[test]
fn a_foreign_obj_sequence_with_polygons_and_a_nan() {
    let dir = temp_dir();
    let quad = |x: &str| {
        format!("# two frames\nv 0 0 0\nv {x} 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 2\nf 1//1 2//1 3//1 4//1\n")
    };
    std::fs::write(dir.path().join("q_00010.obj"), quad("1")).unwrap();
    std::fs::write(dir.path().join("q_00011.obj"), quad("3")).unwrap();
    std::fs::write(dir.path().join("q_00009.obj"), quad("nan")).unwrap();
    std::fs::write(dir.path().join("q_009.obj"), "not a frame: three digits").unwrap();
    let r = ok(&dir.path().join("q_00011.obj"));
    assert_eq!((r.frames, r.vertices, r.triangles, r.edges), (3, 4, 2, 5));
    let labels: Vec<&str> = r.per_frame.iter().map(|f| f.label.as_str()).collect();
    assert_eq!(labels, ["q_00009.obj", "q_00010.obj", "q_00011.obj"]);
    // Frame 0 has a NaN vertex: its edges are skipped, the rest measured.
    assert_eq!(r.per_frame[0].non_finite_positions, 1);
    assert_eq!(r.skipped_edges, 2, "edges 0-1 and 1-2 touch vertex 1");
    assert_eq!(r.per_frame[1].max_edge_error, Some(0.0));
    assert_eq!(r.per_frame[2].max_edge_error, Some(0.0));
    assert_eq!(r.per_frame[0].max_normal_error, Some(1.0));
    assert_eq!(r.worst.non_finite_frames, 1);
    assert!(r.to_string().contains("non-finite"));

    // Frame 0 fine, an overflow to infinity later: that vertex's edges are left out of that
    // frame only.
    std::fs::write(dir.path().join("q_00009.obj"), quad("1")).unwrap();
    std::fs::write(dir.path().join("q_00010.obj"), quad("1e999")).unwrap();
    let r = ok(&dir.path().join("q_00009.obj"));
    assert_eq!(r.skipped_edges, 0);
    assert_eq!(r.per_frame[1].non_finite_positions, 1);
    assert_eq!(r.per_frame[1].max_edge_error, Some(0.0));
    // Frame 2: vertex 1 at x = 3: edge 0–1 triples, 1–2 goes from 1 to √5.
    assert_eq!(r.per_frame[2].max_edge_error, Some(2.0));
}

#[test]
fn a_lone_obj_is_one_frame() {
    let dir = temp_dir();
    let path = dir.path().join("plain.obj");
    std::fs::write(&path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    let r = ok(&path);
    assert_eq!((r.frames, r.vertices, r.triangles), (1, 3, 1));
    assert!(!r.has_normals);
    assert!(r.source.contains("single OBJ"), "{}", r.source);
}

// ---------------------------------------------------------------------------------------------
// (c) Point caches.

const CACHE_FRAMES: [[f32; 9]; 2] = [
    [0., 0., 0., 1., 0., 0., 0., 1., 0.],
    [0., 0., 0., 2., 0., 0., 0., -0.25, 0.],
];

fn pc2_bytes(points: i32, samples: i32, frames: &[[f32; 9]]) -> Vec<u8> {
    let mut out = b"POINTCACHE2\0".to_vec();
    out.extend_from_slice(&1i32.to_le_bytes());
    out.extend_from_slice(&points.to_le_bytes());
    out.extend_from_slice(&1.0f32.to_le_bytes()); // start frame
    out.extend_from_slice(&0.5f32.to_le_bytes()); // sample rate
    out.extend_from_slice(&samples.to_le_bytes());
    for f in frames {
        out.extend(f.iter().flat_map(|v| v.to_le_bytes()));
    }
    out
}

fn mdd_bytes(frames_n: i32, points: i32, frames: &[[f32; 9]]) -> Vec<u8> {
    let mut out = frames_n.to_be_bytes().to_vec();
    out.extend_from_slice(&points.to_be_bytes());
    for k in 0..frames.len() {
        out.extend_from_slice(&(k as f32 / 24.0).to_be_bytes());
    }
    for f in frames {
        out.extend(f.iter().flat_map(|v| v.to_be_bytes()));
    }
    out
}

#[test]
fn point_caches_with_and_without_their_obj() {
    let dir = temp_dir();
    let pc2 = dir.path().join("c.pc2");
    let mdd = dir.path().join("d.mdd");
    std::fs::write(&pc2, pc2_bytes(3, 2, &CACHE_FRAMES)).unwrap();
    std::fs::write(&mdd, mdd_bytes(2, 3, &CACHE_FRAMES)).unwrap();
    for (path, times, unit) in [
        (&pc2, [1.0, 1.5], "frames"),
        (&mdd, [0.0, f64::from(1.0f32 / 24.0)], "seconds"),
    ] {
        let r = ok(path);
        assert_eq!((r.frames, r.vertices, r.triangles, r.edges), (2, 3, 0, 0));
        assert!(!r.has_normals);
        assert_eq!(r.per_frame[1].max_edge_error, None, "points only");
        assert_eq!(r.per_frame[1].min_height, Some(-0.25));
        assert_eq!(r.per_frame[0].time, Some(times[0]));
        assert_eq!(r.per_frame[1].time, Some(times[1]));
        assert_eq!(r.time_unit, Some(unit));
        assert!(r.source.contains("points only"), "{}", r.source);

        std::fs::write(path.with_extension("obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
        let r = ok(path);
        assert_eq!((r.triangles, r.edges), (1, 3));
        // Edge 0–1 doubles; 0–2 drops to a quarter.
        assert_eq!(r.per_frame[1].max_edge_error, Some(1.0));
        assert_eq!(r.per_frame[0].max_edge_error, Some(0.0));

        std::fs::write(path.with_extension("obj"), "v 0 0 0\nv 1 0 0\nf 1 2 1\n").unwrap();
        let e = inspect(path).unwrap_err();
        assert!(e.to_string().contains(".obj: 2 vertices, but"), "{e}");
    }
}

// ---------------------------------------------------------------------------------------------
// (d) Refusals.

/// Appends `bytes` to the buffer `bin` of `root` as a new buffer view; returns the view's
/// index.
fn append(root: &mut Value, bin: &mut Vec<u8>, bytes: &[u8]) -> usize {
    while !bin.len().is_multiple_of(4) {
        bin.push(0);
    }
    let views = root["bufferViews"].as_array_mut().unwrap();
    views.push(json!({"buffer": 0, "byteOffset": bin.len(), "byteLength": bytes.len()}));
    let view = views.len() - 1;
    bin.extend_from_slice(bytes);
    root["buffers"][0]["byteLength"] = json!(bin.len());
    view
}

/// Appends an accessor; returns its index.
fn push_accessor(root: &mut Value, accessor: Value) -> usize {
    let accessors = root["accessors"].as_array_mut().unwrap();
    accessors.push(accessor);
    accessors.len() - 1
}

type Breakage = Box<dyn Fn(&mut Value, &mut Vec<u8>)>;

#[test]
fn broken_gltf_is_refused_with_a_reason() {
    let dir = temp_dir();
    let gltf = dir.path().join("bad.gltf");
    // The triangle without normals: accessors 0 (base), 1 and 2 (targets), one view each.
    let cases: Vec<(&str, Breakage)> = vec![
        (
            "POSITION refers to accessor 99, but the file has 3 accessors",
            Box::new(|r, _| {
                r["meshes"][0]["primitives"][0]["attributes"]["POSITION"] = json!(99);
            }),
        ),
        (
            "4 elements of 12 bytes (stride 12) from offset 0 reach past the end of buffer view 0 (36 bytes)",
            Box::new(|r, _| r["accessors"][0]["count"] = json!(4)),
        ),
        (
            "more than 4294967295 vertices",
            Box::new(|r, _| r["accessors"][0]["count"] = json!(u64::MAX)),
        ),
        (
            "morph target 1 POSITION: accessor 2 has 2 elements, the vertices number 3",
            Box::new(|r, _| r["accessors"][2]["count"] = json!(2)),
        ),
        (
            "buffer view 1: 36 bytes at offset 4000 reach past the end of buffer 0",
            Box::new(|r, _| r["bufferViews"][1]["byteOffset"] = json!(4000)),
        ),
        (
            "buffer 0: byteLength is 100000 but the data has only 108 bytes",
            Box::new(|r, _| r["buffers"][0]["byteLength"] = json!(100000)),
        ),
        (
            "mode LINES is not supported; inspect reads TRIANGLES only",
            Box::new(|r, _| r["meshes"][0]["primitives"][0]["mode"] = json!(1)),
        ),
        (
            "type VEC2 where VEC3 is expected",
            Box::new(|r, _| r["accessors"][1]["type"] = json!("VEC2")),
        ),
        (
            "byteStride 4 is less than an element (12 bytes)",
            Box::new(|r, _| r["bufferViews"][0]["byteStride"] = json!(4)),
        ),
        (
            "accessor 42 does not exist",
            Box::new(|r, _| {
                r["meshes"][0]["primitives"][0]["targets"][1]["POSITION"] = json!(42);
            }),
        ),
        (
            "buffer view 17 does not exist",
            Box::new(|r, _| r["accessors"][1]["bufferView"] = json!(17)),
        ),
        (
            "index 7 (entry 2 of accessor 3) is out of range: 3 vertices",
            Box::new(|r, bin| {
                let view = append(r, bin, &[0, 0, 1, 0, 7, 0]);
                let i = push_accessor(
                    r,
                    json!({"bufferView": view, "componentType": 5123, "count": 3, "type": "SCALAR"}),
                );
                r["meshes"][0]["primitives"][0]["indices"] = json!(i);
            }),
        ),
        (
            "indices must be unsigned integers",
            Box::new(|r, bin| {
                let view = append(r, bin, &[0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0]);
                let i = push_accessor(
                    r,
                    json!({"bufferView": view, "componentType": 5126, "count": 3, "type": "SCALAR"}),
                );
                r["meshes"][0]["primitives"][0]["indices"] = json!(i);
            }),
        ),
        (
            "sparse index 7 (entry 0) is out of range: the accessor has 3 elements",
            Box::new(|r, bin| {
                let view = append(r, bin, &[7]);
                r["accessors"][2]["sparse"] = json!({"count": 1,
                "indices": {"bufferView": view, "componentType": 5121}, "values": {"bufferView": 0}});
            }),
        ),
        (
            "sparse count 5 exceeds the accessor's count 3",
            Box::new(|r, _| {
                r["accessors"][2]["sparse"] = json!({"count": 5,
                "indices": {"bufferView": 0, "componentType": 5121}, "values": {"bufferView": 0}});
            }),
        ),
        (
            // A zero-filled base is bounded by a fixed limit, not by data.
            "a sparse accessor without a buffer view may have at most 65536 elements",
            Box::new(|r, _| {
                r["accessors"][0] = json!({"componentType": 5126, "count": 1u64 << 30, "type": "VEC3",
                    "min": [0, 0, 0], "max": [0, 0, 0],
                    "sparse": {"count": 1, "indices": {"bufferView": 0, "componentType": 5121}, "values": {"bufferView": 0}}});
            }),
        ),
        (
            // A zero-filled target is bounded by the base, checked before it is filled.
            "morph target 1 POSITION: accessor 2 has 1099511627776 elements, the vertices number 3",
            Box::new(|r, _| {
                r["accessors"][2] = json!({"componentType": 5126, "count": 1u64 << 40, "type": "VEC3",
                    "sparse": {"count": 1, "indices": {"bufferView": 0, "componentType": 5121}, "values": {"bufferView": 0}}});
            }),
        ),
        (
            // A non-indexed primitive claiming 4 billion vertices: refused by its data before
            // its triangles are listed.
            "4294967295 elements of 12 bytes (stride 12) from offset 0 reach past the end of buffer view 0",
            Box::new(|r, _| r["accessors"][0]["count"] = json!(u32::MAX)),
        ),
        (
            "primitive 1 has 1 morph targets, primitive 0 has 2",
            Box::new(|r, _| {
                let p = r["meshes"][0]["primitives"][0].clone();
                let mut q = p.clone();
                q["targets"].as_array_mut().unwrap().pop();
                r["meshes"][0]["primitives"] = json!([p, q]);
            }),
        ),
        (
            "unknown interpolation",
            Box::new(|r, _| {
                r["animations"] = json!([{"samplers": [{"input": 0, "output": 0, "interpolation": "BOUNCY"}],
                "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}]}]);
            }),
        ),
        (
            "sampler 3 does not exist",
            Box::new(|r, _| {
                r["animations"] = json!([{"samplers": [], "channels": [{"sampler": 3, "target": {"node": 0, "path": "weights"}}]}]);
            }),
        ),
        (
            "the output has 3 values, expected 2 keyframes × 2 targets",
            Box::new(|r, _| {
                let input = push_accessor(
                    r,
                    json!({"bufferView": 0, "componentType": 5126, "count": 2, "type": "SCALAR"}),
                );
                let output = push_accessor(
                    r,
                    json!({"bufferView": 0, "componentType": 5126, "count": 3, "type": "SCALAR"}),
                );
                r["animations"] = json!([{"samplers": [{"input": input, "output": output}],
                "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}]}]);
            }),
        ),
        (
            "requires KHR_draco_mesh_compression",
            Box::new(|r, _| r["extensionsRequired"] = json!(["KHR_draco_mesh_compression"])),
        ),
        (
            "has no POSITION",
            Box::new(|r, _| {
                r["meshes"][0]["primitives"][0]["attributes"]
                    .as_object_mut()
                    .unwrap()
                    .remove("POSITION");
            }),
        ),
        (
            "the file has no meshes",
            Box::new(|r, _| {
                r["meshes"] = json!([]);
                r["nodes"][0].as_object_mut().unwrap().remove("mesh");
            }),
        ),
        (
            "node 0 \"n\": mesh 0 does not exist (the file has 0 meshes; the validator's UNRESOLVED_REFERENCE)",
            Box::new(|r, _| r["meshes"] = json!([])),
        ),
    ];
    for (expected, breakage) in &cases {
        let (mut root, mut bin) = triangle(Deltas::Dense, false);
        breakage(&mut root, &mut bin);
        write_gltf(&gltf, root, &bin);
        refused_with(&gltf, expected);
    }

    let (mut root, bin) = triangle(Deltas::Dense, false);
    std::fs::write(&gltf, "{\"asset\": ").unwrap();
    refused_with(&gltf, "bad glTF JSON");
    root["buffers"][0]["uri"] = json!("missing.bin");
    std::fs::write(&gltf, serde_json::to_vec(&root).unwrap()).unwrap();
    refused_with(&gltf, "buffer 0: cannot read missing.bin");
    root["buffers"][0]["uri"] = json!("https://example.com/tri.bin");
    std::fs::write(&gltf, serde_json::to_vec(&root).unwrap()).unwrap();
    refused_with(&gltf, "is not a relative path");
    root["buffers"][0]["uri"] = json!("data:application/octet-stream;base64,@@@@");
    std::fs::write(&gltf, serde_json::to_vec(&root).unwrap()).unwrap();
    refused_with(&gltf, "not valid base64");

    // GLB containers.
    let glb = dir.path().join("bad.glb");
    let good = glb_bytes(&triangle(Deltas::Dense, false).0, &bin);
    std::fs::write(&glb, &good[..good.len() / 2]).unwrap();
    refused_with(&glb, "truncated GLB: the header says");
    std::fs::write(&glb, &good[..7]).unwrap();
    refused_with(&glb, "less than the 12-byte header");
    let mut chunk = good.clone();
    chunk[12..16].copy_from_slice(&u32::MAX.to_le_bytes());
    std::fs::write(&glb, &chunk).unwrap();
    refused_with(&glb, "chunk 0 (JSON) says 4294967295 bytes");
    let mut version = good.clone();
    version[4] = 1;
    std::fs::write(&glb, &version).unwrap();
    refused_with(&glb, "GLB version 1");
    let mut short = good.clone();
    short[8..12].copy_from_slice(&4u32.to_le_bytes());
    std::fs::write(&glb, &short).unwrap();
    refused_with(&glb, "no JSON chunk");
    std::fs::write(&glb, b"\x00\x01garbage\xff").unwrap();
    refused_with(&glb, "bad glTF JSON");
    let mut no_bin = good[..12 + 8].to_vec();
    let json_len = u32::from_le_bytes(good[12..16].try_into().unwrap()) as usize;
    no_bin.extend_from_slice(&good[20..20 + json_len]);
    let total = no_bin.len() as u32;
    no_bin[8..12].copy_from_slice(&total.to_le_bytes());
    std::fs::write(&glb, &no_bin).unwrap();
    refused_with(&glb, "the file has none");
}

#[test]
fn broken_obj_sequences_are_refused_naming_the_file() {
    let dir = temp_dir();
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
    let write = |name: &str, text: &str| std::fs::write(dir.path().join(name), text).unwrap();
    write("s_0001.obj", tri);
    write("s_0002.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\n");
    let e = inspect(&dir.path().join("s_0001.obj")).unwrap_err().to_string();
    assert!(e.contains("s_0002.obj: 4 vertices where s_0001.obj has 3"), "{e}");
    write("s_0002.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 3 2\n");
    let e = inspect(&dir.path().join("s_0001.obj")).unwrap_err().to_string();
    assert!(
        e.contains("s_0002.obj: its faces differ from s_0001.obj's"),
        "{e}"
    );
    write("s_0002.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 9\n");
    let e = inspect(&dir.path().join("s_0001.obj")).unwrap_err().to_string();
    assert!(e.contains("s_0002.obj: line 4: a face refers to vertex 9"), "{e}");
    write("s_0002.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 -4\n");
    refused_with(&dir.path().join("s_0001.obj"), "reaches before the first vertex");
    write("s_0002.obj", "v 0 0 0\nv 1 oops 0\n");
    refused_with(&dir.path().join("s_0001.obj"), "line 2: \"oops\" is not a number");
    write("s_0002.obj", "v 0 0 0\nv 1 0\n");
    refused_with(&dir.path().join("s_0001.obj"), "needs 3 numbers");
    write("s_02.obj", tri);
    write("s_0002.obj", tri);
    write("s_00002.obj", tri);
    refused_with(
        &dir.path().join("s_0001.obj"),
        "has the same frame number as s_00002.obj",
    );

    refused_with(&dir.path().join("s_0099.obj"), "cannot read");
    write("lonely.json", "{}");
    refused_with(&dir.path().join("lonely.json"), "no lonely_<digits>.obj frames");
    refused_with(&dir.path().join("nothing.obj"), "cannot read");
    write("empty.obj", "# nothing\n");
    refused_with(&dir.path().join("empty.obj"), "holds no vertices");
    write("garbage.obj", "\u{0}\u{1}\u{2} f 1 2 3\n\u{7f}");
    refused_with(&dir.path().join("garbage.obj"), "holds no vertices");
    refused_with(dir.path(), "is a folder");
    write("what.fbx", "Kaydara FBX Binary");
    refused_with(&dir.path().join("what.fbx"), "cannot tell what this is");
}

#[test]
fn broken_point_caches_are_refused_before_allocating() {
    let dir = temp_dir();
    let pc2 = dir.path().join("c.pc2");
    let mdd = dir.path().join("c.mdd");
    let write = |path: &Path, bytes: &[u8]| std::fs::write(path, bytes).unwrap();

    let full = pc2_bytes(3, 2, &CACHE_FRAMES);
    write(&pc2, &full[..full.len() - 1]);
    refused_with(
        &pc2,
        "truncated PC2: the header says 2 samples of 3 points (72 bytes), but 71 bytes follow",
    );
    write(&pc2, &full[..10]);
    refused_with(&pc2, "less than the 32-byte header");
    // A header claiming 2^31 − 1 points in a 100-byte file.
    let mut huge = pc2_bytes(i32::MAX, 1, &[]);
    huge.resize(100, 0);
    write(&pc2, &huge);
    refused_with(&pc2, "2147483647 points");
    write(&pc2, &pc2_bytes(i32::MAX, i32::MAX, &[]));
    refused_with(&pc2, "truncated PC2");
    write(&pc2, &pc2_bytes(-3, 2, &CACHE_FRAMES));
    refused_with(&pc2, "cannot be negative");
    write(&pc2, &pc2_bytes(3, 0, &[]));
    refused_with(&pc2, "holds nothing");
    let mut sig = full.clone();
    sig[0] = b'X';
    write(&pc2, &sig);
    refused_with(&pc2, "not a PC2 file");
    let mut version = full.clone();
    version[12] = 2;
    write(&pc2, &version);
    refused_with(&pc2, "PC2 version 2");

    let full = mdd_bytes(2, 3, &CACHE_FRAMES);
    write(&mdd, &full[..full.len() - 5]);
    refused_with(&mdd, "truncated MDD");
    write(&mdd, &mdd_bytes(i32::MAX, i32::MAX, &[]));
    refused_with(&mdd, "more than 2^64");
    write(&mdd, &full[..3]);
    refused_with(&mdd, "less than the 8-byte header");
    write(&mdd, &mdd_bytes(-1, 3, &[]));
    refused_with(&mdd, "cannot be negative");
    // Extra bytes are a note, not a refusal.
    let mut longer = full.clone();
    longer.extend_from_slice(&[0; 5]);
    write(&mdd, &longer);
    assert!(
        ok(&mdd)
            .notes
            .iter()
            .any(|n| n.contains("5 bytes after the last sample"))
    );
}

// ---------------------------------------------------------------------------------------------
// (e) Seeded mutation fuzz: inspect returns Ok or Err, never panics.

/// Replaces a file's contents in place. Not `fs::write`: truncating a file to zero and
/// rewriting it makes ext4 flush it on close (`auto_da_alloc`), which costs milliseconds a
/// round on a busy disk; writing over it and then setting its length does not.
fn overwrite(path: &Path, bytes: &[u8]) {
    use std::io::Write as _;
    let mut file = std::fs::OpenOptions::new().write(true).open(path).unwrap();
    file.write_all(bytes).unwrap();
    file.set_len(bytes.len() as u64).unwrap();
}

/// One seed: the file inspected, the file mutated (itself or a companion), and whether the
/// mutated file is text.
struct Seed {
    inspect: PathBuf,
    mutated: PathBuf,
    text: bool,
    /// Whether a broken file refuses the inspection (a broken sidecar is only a note).
    can_refuse: bool,
    /// The bytes mutated.
    original: Vec<u8>,
    /// Set: `original` is a GLB's JSON, written back in a valid GLB container around this
    /// BIN chunk, so mutations reach the accessors instead of stopping at the container.
    glb_bin: Option<Vec<u8>>,
}

#[test]
fn mutated_files_never_panic() {
    const ROUNDS: usize = 6000;
    let dir = temp_dir();
    let d = dir.path();

    // A GLB with an animation, indices and a sparse target.
    let (root, bin) = {
        let (mut root, bin) = triangle(Deltas::Sparse, true);
        let mut a = Asset {
            root: root.clone(),
            bin,
        };
        let input = a.scalars(&[0.0, 1.0]);
        let output = a.scalars(&[1.0, 0.0, 0.0, 1.0]);
        let indices = a.indices(&[0, 1, 2]);
        let mut meshes = root["meshes"].clone();
        meshes[0]["primitives"][0]["indices"] = json!(indices);
        root = a.root(meshes);
        root["meshes"][0]["extras"] = json!({"targetNames": ["a", "b"],
            "pagecurl": {"version": 1, "frames": {"t": [0, 1], "theta": [1, 1], "apex_y": [-1, -1], "rotation": [0, 3]}}});
        root["animations"] = json!([{"samplers": [{"input": input, "output": output}],
            "channels": [{"sampler": 0, "target": {"node": 0, "path": "weights"}}]}]);
        (root, a.bin)
    };
    std::fs::write(d.join("f.glb"), glb_bytes(&root, &bin)).unwrap();
    let glb_json = serde_json::to_vec_pretty(&root).unwrap();
    std::fs::write(d.join("g.glb"), glb_raw(&glb_json, &bin)).unwrap();
    write_gltf(&d.join("f.gltf"), root, &bin);
    let tri = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvn 0 0 1\nf 1//1 2//1 4//1 3//1\nf -1 -2 -3\n";
    std::fs::write(d.join("s_0001.obj"), tri).unwrap();
    std::fs::write(d.join("s_0002.obj"), tri.replace("v 1 1 0", "v 2 2 0")).unwrap();
    std::fs::write(
        d.join("s.json"),
        serde_json::to_vec(&json!({"version": 1, "files": ["s_0001.obj", "s_0002.obj"],
            "frames": {"time": [0, 1], "t": [0, 1], "theta": [1, 1], "apex_y": [-1, -1], "rotation": [0, 3]}}))
        .unwrap(),
    )
    .unwrap();
    std::fs::write(d.join("c.pc2"), pc2_bytes(3, 2, &CACHE_FRAMES)).unwrap();
    std::fs::write(d.join("c.obj"), "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n").unwrap();
    std::fs::write(d.join("m.mdd"), mdd_bytes(2, 3, &CACHE_FRAMES)).unwrap();
    // A book of two leaves: its nodes, clips and leaves' gap.
    let book = pagecurl::Book {
        pages: pagecurl::Pages::Plain(2),
        grid: pagecurl::Grid { cols: 2, rows: 2 },
        ..Default::default()
    };
    pagecurl::export_book(d.join("b.gltf"), &book).unwrap();
    assert!(inspect(&d.join("b.gltf")).unwrap().leaf_gap.is_some());

    let seed = |inspect: &str, mutated: &str, text: bool| Seed {
        inspect: d.join(inspect),
        mutated: d.join(mutated),
        text,
        can_refuse: !mutated.ends_with(".json"),
        original: std::fs::read(d.join(mutated)).unwrap(),
        glb_bin: None,
    };
    let seeds = [
        seed("f.glb", "f.glb", false),
        Seed {
            original: glb_json,
            glb_bin: Some(bin.clone()),
            ..seed("g.glb", "g.glb", true)
        },
        seed("f.gltf", "f.gltf", true),
        seed("s_0001.obj", "s_0002.obj", true),
        seed("s_0002.obj", "s.json", true),
        seed("c.pc2", "c.pc2", false),
        seed("c.pc2", "c.obj", true),
        seed("m.mdd", "m.mdd", false),
        seed("b.gltf", "b.gltf", true),
    ];
    for s in &seeds {
        ok(&s.inspect);
    }
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let mut outcomes = vec![(0usize, 0usize); seeds.len()];

    let start = std::time::Instant::now();
    for round in 0..ROUNDS {
        let k = round % seeds.len();
        let s = &seeds[k];
        let mut bytes = s.original.clone();
        mutate(&mut rng, &mut bytes, s.text);
        match &s.glb_bin {
            Some(bin) => overwrite(&s.mutated, &glb_raw(&bytes, bin)),
            None => overwrite(&s.mutated, &bytes),
        }
        let path = s.inspect.clone();
        let result = std::panic::catch_unwind(move || {
            let r = inspect(&path);
            if let Ok(report) = &r {
                let _ = report.to_string();
                serde_json::to_string(report).expect("serialises");
            }
            r.is_ok()
        });
        match result {
            Ok(true) => outcomes[k].0 += 1,
            Ok(false) => outcomes[k].1 += 1,
            Err(_) => panic!(
                "round {round}: inspecting {} panicked after mutating {} into {bytes:?}",
                s.inspect.display(),
                s.mutated.display()
            ),
        }
        match &s.glb_bin {
            Some(bin) => overwrite(&s.mutated, &glb_raw(&s.original, bin)),
            None => overwrite(&s.mutated, &s.original),
        }
    }
    for (s, (accepted, refused)) in seeds.iter().zip(&outcomes) {
        assert!(
            *accepted > 0 && (*refused > 0 || !s.can_refuse),
            "{}: {accepted} accepted, {refused} refused: the mutations should do both",
            s.mutated.display()
        );
    }
    eprintln!(
        "{ROUNDS} mutations in {:.1} s: {outcomes:?} (accepted, refused) per seed",
        start.elapsed().as_secs_f64()
    );
}

#[test]
fn a_thick_page_is_measured_on_its_paper_and_on_its_faces_as_the_export_measures_it() {
    let dir = temp_dir();
    let options = Options {
        thickness: 1.5e-3,
        ..sheet(9)
    };
    for name in ["card.glb", "card.obj"] {
        let summary = pagecurl::export(dir.path().join(name), &options).unwrap();
        let file = if name.ends_with(".obj") {
            dir.path().join("card_0005.obj")
        } else {
            dir.path().join(name)
        };
        let report = ok(&file);
        let paper = report
            .worst
            .paper_edge_error
            .as_ref()
            .expect("paper measured")
            .value;
        let faces = report.worst.max_edge_error.as_ref().unwrap().value;
        // The paper is what the export measures on its mid-surface; the faces bend more.
        assert!(
            (paper - summary.metrics.max_edge_error).abs() < 1e-6,
            "{name}: paper {paper} vs the export's {}",
            summary.metrics.max_edge_error
        );
        assert!(faces > 2.0 * paper, "{name}: faces {faces}, paper {paper}");
        // glTF morph targets carry NORMAL deltas; OBJ frames have normals of their own.
        // The first key is the base shape: every other key is a target.
        let targets = (!name.ends_with(".obj")).then_some((summary.frames - 1, summary.frames - 1));
        assert_eq!(report.target_normals, targets, "{name}");
        let text = report.to_string();
        for part in ["paper err", "face err", "paper edge error", "face edge error"] {
            assert!(text.contains(part), "{name} lacks {part}:\n{text}");
        }
    }
    // A bare sheet: its faces are the paper, one figure.
    let summary = pagecurl::export(dir.path().join("sheet.glb"), &sheet(9)).unwrap();
    let report = ok(&dir.path().join("sheet.glb"));
    assert!(report.worst.paper_edge_error.is_none());
    assert!((report.worst.max_edge_error.unwrap().value - summary.metrics.max_edge_error).abs() < 1e-6);
}

#[test]
fn inspect_plays_the_animation_between_keys_and_agrees_with_the_export() {
    let dir = temp_dir();
    for (name, options) in [
        ("cubic.gltf", Options::default()),
        (
            "linear.glb",
            Options {
                keys: pagecurl::Keys::Even,
                interpolation: pagecurl::Interpolation::Linear,
                ..Options::default()
            },
        ),
    ] {
        let path = dir.path().join(name);
        let summary = pagecurl::export(&path, &options).unwrap();
        let said = summary.playback.expect("glTF playback");
        let report = ok(&path);
        let played = report.playback.as_ref().expect("played");
        assert!(played.paper, "{name}: measured on the paper");
        let stretch = played.stretch.unwrap();
        // inspect plays the file's f32 data by the glTF rules; the export measured its f64
        // keys: they agree to a few per cent.
        assert!(
            (stretch - said.stretch).abs() <= 0.05 * said.stretch,
            "{name}: {stretch} vs {}",
            said.stretch
        );
        let claimed = played.claimed.expect("the file says");
        assert_eq!(claimed.stretch, Some(said.stretch));
        assert_eq!(claimed.position, Some(said.position));
        assert!(report.to_string().contains("playback   "), "{report}");
    }
    // Linear chords shrink the page: what inspect finds between the keys is ten times the
    // keyframes' own error.
    let report = ok(&dir.path().join("linear.glb"));
    let stretch = report.playback.unwrap().stretch.unwrap();
    assert!(stretch > 5e-3, "{stretch}");
}
