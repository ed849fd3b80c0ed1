//! The page never stretches: export, re-import with the `gltf` and `tobj` crates, rebuild every
//! frame and compare every triangle edge with its rest length.

use crate::common;

use common::{EdgeReport, check_edges, load_gltf, load_obj, obj_frames, temp_dir, to_page_frame};
use glam::DVec3;
use pagecurl::{Grid, Options};

fn options(cols: u32, rows: u32) -> Options {
    Options {
        grid: Grid { cols, rows },
        // The bare sheet: its two faces are the paper (thick pages have their own tests).
        thickness: 0.0,
        // One target a key: each keyframe is the exact turn there, whose only edge error is
        // the chord's. (A basis's keys lie within the playback bound of it instead, which
        // tests/it/playback.rs measures.)
        targets: pagecurl::Targets::Keys,
        ..Options::default()
    }
}

/// Re-imports a glTF export and checks every frame; returns each frame's report.
fn gltf_reports(path: &std::path::Path) -> Vec<EdgeReport> {
    let asset = load_gltf(path);
    let rest: Vec<DVec3> = asset.base.iter().map(|v| to_page_frame(*v)).collect();
    assert!(rest.iter().all(|p| p.z == 0.0), "base mesh is the flat rest page");
    let (theta, apex_y) = (asset.column("theta"), asset.column("apex_y"));
    (0..asset.keys())
        .map(|k| {
            let (pos, _) = asset.frame(k);
            let pos: Vec<DVec3> = pos.iter().map(|v| to_page_frame(*v)).collect();
            check_edges(&rest, &asset.triangles, &pos, theta[k], apex_y[k])
        })
        .collect()
}

fn worst(reports: &[EdgeReport]) -> EdgeReport {
    reports.iter().fold(EdgeReport::default(), |a, r| EdgeReport {
        max_shortening: a.max_shortening.max(r.max_shortening),
        max_stretch: a.max_stretch.max(r.max_stretch),
        failures: a.failures + r.failures,
        edges: a.edges + r.edges,
    })
}

#[test]
fn every_gltf_edge_is_within_the_chord_bound() {
    let dir = temp_dir();
    for name in ["page.glb", "page.gltf"] {
        let path = dir.path().join(name);
        pagecurl::export(&path, &options(24, 36)).unwrap();
        let w = worst(&gltf_reports(&path));
        assert_eq!(w.failures, 0, "{name}: {w:?}");
        assert!(
            w.max_shortening < 1e-3,
            "{name}: default grid error {}",
            w.max_shortening
        );
        assert!(w.max_shortening > 1e-5, "{name}: the turn should curl: {w:?}");
    }
}

#[test]
fn every_obj_edge_is_within_the_chord_bound() {
    let dir = temp_dir();
    pagecurl::export(dir.path().join("page.obj"), &options(24, 36)).unwrap();
    let sidecar: serde_json::Value = common::read_json(&dir.path().join("page.json"));
    let (theta, apex_y) = (
        common::column(&sidecar, "theta"),
        common::column(&sidecar, "apex_y"),
    );
    let files = obj_frames(dir.path(), "page");
    assert_eq!(files.len(), 31);
    let rest = load_obj(&files[0]);
    assert_eq!(rest.parts.len(), 2, "front and back");
    for (k, file) in files.iter().enumerate() {
        let frame = load_obj(file);
        for (part, rest_part) in frame.parts.iter().zip(&rest.parts) {
            let rest: Vec<DVec3> = rest_part.positions.iter().map(|v| to_page_frame(*v)).collect();
            let pos: Vec<DVec3> = part.positions.iter().map(|v| to_page_frame(*v)).collect();
            let r = check_edges(&rest, &part.triangles, &pos, theta[k], apex_y[k]);
            assert_eq!(r.failures, 0, "{} {}: {r:?}", file.display(), part.material);
        }
    }
}

/// The grids of the convergence tests: the spacing halves at each step.
const GRIDS: [(u32, u32); 3] = [(4, 6), (8, 12), (16, 24)];

/// Exports the default turn on a `cols` × `rows` grid into `dir`.
fn export_grid(dir: &std::path::Path, cols: u32, rows: u32) -> std::path::PathBuf {
    let path = dir.join(format!("g{cols}.glb"));
    pagecurl::export(&path, &options(cols, rows)).unwrap();
    path
}

/// True when each error is about four times the next: second-order convergence.
fn falls_four_times(errors: &[f64]) -> bool {
    errors
        .windows(2)
        .all(|pair| (3.2..4.8).contains(&(pair[0] / pair[1])))
}

#[test]
fn edge_error_falls_four_times_when_the_grid_spacing_halves() {
    let dir = temp_dir();
    let errors: Vec<f64> = GRIDS
        .into_iter()
        .map(|(c, r)| {
            let path = export_grid(dir.path(), c, r);
            let w = worst(&gltf_reports(&path));
            assert_eq!(w.failures, 0, "grid {c}x{r}: {w:?}");
            w.max_shortening
        })
        .collect();
    assert!(
        falls_four_times(&errors),
        "errors {errors:?} do not fall about 4x per halving"
    );
}

#[test]
fn the_check_catches_a_page_scaled_by_one_percent() {
    let dir = temp_dir();
    let path = dir.path().join("page.glb");
    pagecurl::export(&path, &options(8, 12)).unwrap();
    let asset = load_gltf(&path);
    let rest: Vec<DVec3> = asset.base.iter().map(|v| to_page_frame(*v)).collect();
    let (theta, apex_y) = (asset.column("theta"), asset.column("apex_y"));
    let k = asset.keys() / 2;
    let (pos, _) = asset.frame(k);
    let scaled: Vec<DVec3> = pos.iter().map(|v| to_page_frame(*v) * 1.01).collect();
    let r = check_edges(&rest, &asset.triangles, &scaled, theta[k], apex_y[k]);
    assert!(r.failures > r.edges / 2, "a 1% stretch must fail: {r:?}");
}

/// The paper's α = arcsin(Px / R), which equals atan2(Px, Py − Ay) only where Py ≥ Ay.
fn arcsin_form(p: DVec3, theta: f64, apex_y: f64) -> DVec3 {
    let r_apex = p.x.hypot(p.y - apex_y);
    let alpha = (p.x / r_apex).asin();
    let (r, beta) = (r_apex * theta.sin(), alpha / theta.sin());
    DVec3::new(
        r * beta.sin(),
        r_apex + apex_y - r * (1.0 - beta.cos()) * theta.sin(),
        r * (1.0 - beta.cos()) * theta.cos(),
    )
}

#[test]
fn the_check_catches_the_arcsin_form_with_the_apex_inside_the_page() {
    // With the apex half way up the page, the points below it fold back onto the wrong branch:
    // edges across the fold collapse, whatever the grid spacing, so the error does not
    // converge. (No edge lengthens, so the per-edge bound alone, which allows any shortening
    // right next to an apex, cannot see it.)
    let (theta, apex_y) = (0.5, 0.0875);
    let dir = temp_dir();
    let errors: Vec<f64> = GRIDS
        .into_iter()
        .map(|(c, r)| {
            let path = export_grid(dir.path(), c, r);
            let asset = load_gltf(&path);
            let rest: Vec<DVec3> = asset.base.iter().map(|v| to_page_frame(*v)).collect();
            let wrong: Vec<DVec3> = rest.iter().map(|p| arcsin_form(*p, theta, apex_y)).collect();
            check_edges(&rest, &asset.triangles, &wrong, theta, apex_y).max_shortening
        })
        .collect();
    assert!(
        !falls_four_times(&errors),
        "the wrong mapping must not converge: {errors:?}"
    );
    assert!(
        errors.iter().all(|e| *e > 0.05),
        "edges across the fold collapse: {errors:?}"
    );
    // The same formula with the apex below the page is the right one, and passes.
    let errors: Vec<f64> = GRIDS
        .into_iter()
        .map(|(c, _)| {
            let asset = load_gltf(&dir.path().join(format!("g{c}.glb")));
            let rest: Vec<DVec3> = asset.base.iter().map(|v| to_page_frame(*v)).collect();
            let right: Vec<DVec3> = rest.iter().map(|p| arcsin_form(*p, theta, -0.2)).collect();
            let report = check_edges(&rest, &asset.triangles, &right, theta, -0.2);
            assert_eq!(report.failures, 0, "{report:?}");
            report.max_shortening
        })
        .collect();
    assert!(falls_four_times(&errors), "{errors:?}");
}
