//! The OBJ sequence contract, checked on files re-imported with `tobj`.

use crate::common;

use common::{load_gltf, load_obj, obj_frames, obj_lines, sheet, temp_dir};
use pagecurl::Options;

#[test]
fn every_frame_has_the_same_vertices_and_topology() {
    let dir = temp_dir();
    let options = sheet(12);
    pagecurl::export(dir.path().join("page.obj"), &options).unwrap();
    let files = obj_frames(dir.path(), "page");
    let names: Vec<String> = files
        .iter()
        .map(|f| f.file_name().unwrap().to_string_lossy().into_owned())
        .collect();
    assert_eq!(names.first().map(String::as_str), Some("page_0001.obj"));
    assert_eq!(names.last().map(String::as_str), Some("page_0012.obj"));
    assert_eq!(names.len(), 12);
    let first = load_obj(&files[0]);
    let names: Vec<&str> = first.parts.iter().map(|p| p.material.as_str()).collect();
    assert_eq!(names, ["paper_front", "paper_back"]);
    assert_eq!(
        first.parts.iter().map(|p| p.positions.len()).sum::<usize>(),
        2 * 7 * 10,
        "front and back grids"
    );
    for file in &files {
        let f = load_obj(file);
        assert_eq!(f.parts.len(), first.parts.len());
        for (p, q) in f.parts.iter().zip(&first.parts) {
            assert_eq!(p.positions.len(), q.positions.len());
            assert_eq!(p.normals.len(), q.positions.len());
            assert_eq!(p.texcoords, q.texcoords);
            assert_eq!(p.triangles, q.triangles);
            assert_eq!(p.normal_triangles, q.triangles, "v, vt, vn share indices");
            assert_eq!(p.texcoord_triangles, q.triangles);
            assert!(p.normals.iter().all(|n| (n.length() - 1.0).abs() < 1e-6));
        }
    }
}

#[test]
fn positions_round_trip_bit_for_bit_and_match_the_gltf_order() {
    let dir = temp_dir();
    let options = sheet(12);
    pagecurl::export(dir.path().join("page.obj"), &options).unwrap();
    pagecurl::export(dir.path().join("page.glb"), &options).unwrap();
    let animation = options.animation().unwrap();
    let layout = options.layout(&animation);
    let gltf = load_gltf(&dir.path().join("page.glb"));
    for (k, file) in obj_frames(dir.path(), "page").iter().enumerate() {
        let frame = animation.sample(k);
        let n = layout.vertex_count();
        let (mut positions, mut normals) = (vec![glam::Vec3::ZERO; n], vec![glam::Vec3::ZERO; n]);
        layout.fill(&frame, &mut positions, &mut normals);
        let want = |i: usize| positions[i].to_array().map(f32::to_bits);
        // File order: vertex i of the file is vertex i of the mesh, exactly.
        let lines = obj_lines(file).v;
        assert_eq!(lines.len(), n);
        assert_eq!(n, 2 * frame.positions.len());
        for (i, v) in lines.iter().enumerate() {
            assert_eq!(v.to_array().map(f32::to_bits), want(i), "frame {k} v line {i}");
        }
        // Through tobj: every face corner lands on the same vertex as in the mesh.
        let obj = load_obj(file);
        for (part, theirs) in layout.parts().into_iter().zip(&obj.parts) {
            for (ours, t) in layout.triangles(part).iter().zip(&theirs.triangles) {
                for c in 0..3 {
                    let p = theirs.positions[t[c] as usize];
                    assert_eq!(
                        p.to_array().map(f32::to_bits),
                        want(ours[c] as usize),
                        "frame {k}"
                    );
                }
            }
        }
        let (gltf_pos, _) = gltf.frame(k);
        for (i, v) in lines.iter().enumerate() {
            let d = v.distance(gltf_pos[i]);
            assert!(d < 1e-6, "frame {k} vertex {i}: OBJ and glTF differ by {d} m");
        }
    }
}

#[test]
fn the_sidecar_lists_every_frame_with_its_parameters() {
    let dir = temp_dir();
    pagecurl::export(dir.path().join("turn.obj"), &sheet(12)).unwrap();
    let json: serde_json::Value = common::read_json(&dir.path().join("turn.json"));
    let files: Vec<&str> = json["files"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    assert_eq!(files.len(), 12);
    assert_eq!(files[11], "turn_0012.obj");
    assert_eq!(common::column(&json, "theta").len(), 12);
    assert_eq!(common::column(&json, "rotation")[11], std::f64::consts::PI);
    assert!(dir.path().join("turn.mtl").is_file());
}

#[test]
fn a_shorter_export_replaces_a_longer_sequence_whole() {
    let dir = temp_dir();
    let path = dir.path().join("page.obj");
    pagecurl::export(
        &path,
        &Options {
            frames: 20,
            ..sheet(12)
        },
    )
    .unwrap();
    assert_eq!(obj_frames(dir.path(), "page").len(), 20);
    std::fs::write(dir.path().join("page_notes.obj"), "keep me").unwrap();
    pagecurl::export(&path, &sheet(12)).unwrap();
    let left: Vec<_> = obj_frames(dir.path(), "page");
    assert_eq!(
        left.len(),
        13,
        "12 frames and the unrelated page_notes.obj: {left:?}"
    );
    assert!(dir.path().join("page_notes.obj").exists());
    assert!(!dir.path().join("page_0013.obj").exists());
}
