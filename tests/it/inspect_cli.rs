//! `pagecurl inspect` as a user runs it.

use crate::common;

use common::{run, small, temp_dir};

fn export_small(dir: &std::path::Path, name: &str) -> pagecurl::Summary {
    pagecurl::export(dir.join(name), &small(7)).unwrap()
}

/// The value after `key` on the line of the report's header that starts with it.
fn field<'a>(stdout: &'a str, key: &str) -> Option<&'a str> {
    stdout.lines().find_map(|l| l.strip_prefix(key)).map(str::trim)
}

#[test]
fn inspect_prints_frames_and_vertices() {
    let dir = temp_dir();
    let summary = export_small(dir.path(), "page.glb");
    let (status, stdout, stderr) = run(&["inspect", "page.glb"], dir.path());
    assert!(status.success(), "{stderr}");
    // The animation plays one morph target per frame: the same frames as the export.
    let frames = summary.frames.to_string();
    assert_eq!(field(&stdout, "frames"), Some(frames.as_str()), "{stdout}");
    let vertices = summary.vertices.to_string();
    assert_eq!(field(&stdout, "vertices"), Some(vertices.as_str()), "{stdout}");
    // A page of the default thickness: its paper and its faces, each named.
    for part in [
        "paper edge error",
        "face edge error",
        "key_0007",
        "paper err",
        "face err",
        "min height",
        "up axis",
    ] {
        assert!(stdout.contains(part), "lacks {part:?}:\n{stdout}");
    }
    assert!(stderr.is_empty(), "{stderr}");
}

#[test]
fn inspect_json_parses() {
    let dir = temp_dir();
    let summary = export_small(dir.path(), "page.obj");
    let (status, stdout, stderr) = run(&["inspect", "--json", "page_0003.obj"], dir.path());
    assert!(status.success(), "{stderr}");
    let report: serde_json::Value = serde_json::from_str(&stdout).expect("JSON");
    assert_eq!(report["kind"], "obj");
    assert_eq!(report["frames"], summary.frames);
    assert_eq!(report["vertices"], summary.vertices);
    assert_eq!(report["per_frame"].as_array().unwrap().len(), summary.frames);
    assert_eq!(report["per_frame"][6]["label"], "page_0007.obj");
    assert!(report["per_frame"][3]["curl"]["theta"].is_f64());
    assert!(report["worst"]["max_edge_error"]["value"].as_f64().unwrap() > 0.0);
}

#[test]
fn garbage_exits_3_with_an_error_on_stderr_only() {
    let dir = temp_dir();
    std::fs::write(
        dir.path().join("page.glb"),
        b"glTF\x02\x00\x00\x00\xff\xff\x00\x00garbage",
    )
    .unwrap();
    std::fs::write(dir.path().join("c.pc2"), b"POINTCACHE2\0\x01\0\0\0").unwrap();
    for (args, says) in [
        (vec!["inspect", "page.glb"], "truncated GLB"),
        (vec!["inspect", "--json", "page.glb"], "truncated GLB"),
        (vec!["inspect", "c.pc2"], "truncated PC2"),
        (vec!["inspect", "missing.gltf"], "cannot read"),
        (vec!["inspect", "missing_0001.obj"], "cannot read"),
    ] {
        let (status, stdout, stderr) = run(&args, dir.path());
        assert_eq!(status.code(), Some(3), "{args:?}: {stderr}");
        assert!(stdout.is_empty(), "{args:?}: stdout {stdout:?}");
        assert!(stderr.starts_with("error: "), "{args:?}: {stderr:?}");
        assert!(stderr.contains(says), "{args:?}: {stderr:?} lacks {says:?}");
    }
}
