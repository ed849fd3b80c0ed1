//! Printed pages, paper sizes, reading directions, reversed turns, thickness and point caches,
//! each checked on files re-imported with the `gltf` and `tobj` crates or read byte by byte.

use crate::common;

use common::{
    check_edges, fixture, listing, load_gltf, load_obj, obj_lines, printed, read_cache, read_json, run,
    sheet, temp_dir, to_page_frame,
};
use glam::{DVec3, Vec3};
use pagecurl::{Direction, Options, PageSize};

// ---------------------------------------------------------------- printed pages

#[test]
fn a_glb_embeds_both_prints_and_each_side_uses_its_own() {
    let dir = temp_dir();
    let path = dir.path().join("page.glb");
    pagecurl::export(&path, &printed(9)).unwrap();
    let (doc, _, images) = gltf::import(&path).unwrap();
    assert_eq!(images.len(), 2);
    let mesh = doc.meshes().next().unwrap();
    let mut seen = Vec::new();
    for prim in mesh.primitives() {
        let material = prim.material();
        let texture = material
            .pbr_metallic_roughness()
            .base_color_texture()
            .expect("textured");
        let image = texture.texture().source();
        let gltf::image::Source::View { mime_type, .. } = image.source() else {
            panic!("a .glb embeds its images");
        };
        seen.push((material.name().unwrap().to_owned(), mime_type.to_owned()));
        let decoded = &images[image.index()];
        assert_eq!((decoded.width, decoded.height), (64, 96));
    }
    // Each print's material is its part's and its image's: `paper front 3fa2c91e`.
    let parts: Vec<(&str, &str)> = seen
        .iter()
        .map(|(name, mime)| {
            let (part, print) = name.rsplit_once(' ').unwrap();
            assert!(
                print.len() == 8 && print.bytes().all(|b| b.is_ascii_hexdigit()),
                "{name}"
            );
            (part, mime.as_str())
        })
        .collect();
    assert_eq!(
        parts,
        [("paper front", "image/png"), ("paper back", "image/jpeg")]
    );
}

/// The materials' names of the `.glb` at `path`.
fn material_names(path: &std::path::Path) -> Vec<String> {
    let (doc, _, _) = gltf::import(path).unwrap();
    doc.materials().map(|m| m.name().unwrap().to_owned()).collect()
}

#[test]
fn two_assets_share_a_material_name_only_when_they_share_its_look() {
    // Engines that import materials by name (Godot, Unity, Unreal) give a second asset the
    // first's material of that name: a plain page imported after a printed one would show
    // the print, two books' page 1 the first book's.
    let dir = temp_dir();
    let (plain, print, swapped) = (
        dir.path().join("plain.glb"),
        dir.path().join("printed.glb"),
        dir.path().join("swapped.glb"),
    );
    let unprinted = Options {
        front_image: None,
        back_image: None,
        ..printed(9)
    };
    pagecurl::export(&plain, &unprinted).unwrap();
    pagecurl::export(&print, &printed(9)).unwrap();
    let mut options = printed(9);
    std::mem::swap(&mut options.front_image, &mut options.back_image);
    pagecurl::export(&swapped, &options).unwrap();
    let (plain, print, swapped) = (
        material_names(&plain),
        material_names(&print),
        material_names(&swapped),
    );
    assert_eq!(plain[..2], ["paper front", "paper back"]);
    // A rim (if any) is plain paper in both; the printed faces are not.
    assert_eq!(print[2..], plain[2..]);
    for face in 0..2 {
        assert_ne!(print[face], plain[face]);
        assert_ne!(print[face], swapped[face], "another image, another name");
    }
    // The same image, on either part: the same fingerprint.
    assert_eq!(
        print[0].rsplit_once(' ').unwrap().1,
        swapped[1].rsplit_once(' ').unwrap().1
    );
    let book = |name: &str, cover: pagecurl::Cover| {
        let path = dir.path().join(name);
        let book = pagecurl::Book {
            pages: pagecurl::Pages::Plain(2),
            cover,
            ..Default::default()
        };
        pagecurl::export_book(&path, &book).unwrap();
        material_names(&path)
    };
    let (hard, soft) = (
        book("hard.glb", pagecurl::Cover::Hard),
        book("soft.glb", pagecurl::Cover::Soft),
    );
    // Hard boards' cloth and soft card are two looks.
    let covers =
        |names: &[String]| -> Vec<String> { names.iter().filter(|n| n.contains("cover")).cloned().collect() };
    assert_eq!(covers(&hard), ["cloth cover", "cloth cover edge"]);
    assert_eq!(covers(&soft), ["card cover", "card cover edge"]);
}

#[test]
fn a_gltf_and_an_obj_sequence_copy_the_prints_beside_them() {
    let dir = temp_dir();
    pagecurl::export(dir.path().join("book.gltf"), &printed(9)).unwrap();
    let json: serde_json::Value = read_json(&dir.path().join("book.gltf"));
    let uris: Vec<&str> = json["images"]
        .as_array()
        .unwrap()
        .iter()
        .map(|i| i["uri"].as_str().unwrap())
        .collect();
    assert_eq!(uris, ["book_front.png", "book_back.jpg"]);
    assert_eq!(
        std::fs::read(dir.path().join("book_front.png")).unwrap(),
        std::fs::read(fixture("front.png")).unwrap()
    );
    assert_eq!(
        std::fs::read(dir.path().join("book_back.jpg")).unwrap(),
        std::fs::read(fixture("back.jpg")).unwrap()
    );

    pagecurl::export(dir.path().join("seq.obj"), &printed(9)).unwrap();
    let obj = load_obj(&dir.path().join("seq_0001.obj"));
    let textures: Vec<(&str, &str)> = obj
        .materials
        .iter()
        .map(|m| (m.name.as_str(), m.diffuse_texture.as_deref().unwrap_or("")))
        .collect();
    assert_eq!(
        textures,
        [("paper_front", "seq_front.png"), ("paper_back", "seq_back.jpg")]
    );
    assert!(dir.path().join("seq_front.png").is_file() && dir.path().join("seq_back.jpg").is_file());
}

/// Where each image corner lands: the UV (0, 0) / (1, 0) / (0, 1) of each side's vertices at
/// rest, in output coordinates (book flat, page frame y = −Z).
fn uv_corner(positions: &[Vec3], uvs: &[[f32; 2]], range: std::ops::Range<usize>, uv: [f32; 2]) -> Vec3 {
    let i = range
        .into_iter()
        .find(|i| uvs[*i] == uv)
        .unwrap_or_else(|| panic!("no vertex at {uv:?}"));
    positions[i]
}

#[test]
fn prints_read_the_right_way_round_in_both_directions() {
    let (w, h) = (
        PageSize::default().width as f32,
        PageSize::default().height as f32,
    );
    for direction in [Direction::Ltr, Direction::Rtl] {
        let dir = temp_dir();
        let path = dir.path().join("page.glb");
        let options = Options {
            direction,
            ..printed(9)
        };
        pagecurl::export(&path, &options).unwrap();
        let asset = load_gltf(&path);
        let g = asset.base.len() / 2;
        let (start, _) = asset.frame(0);
        let (end, _) = asset.frame(asset.keys() - 1);
        // Seen from above (+Y), with +X to the right and −Z away from the viewer: the side
        // facing up must have its image's top-left at the top-left of the page as it lies.
        let sign = if direction == Direction::Ltr { 1.0 } else { -1.0 };
        let front_tl = uv_corner(&start, &asset.uvs, 0..g, [0.0, 0.0]);
        let front_tr = uv_corner(&start, &asset.uvs, 0..g, [1.0, 0.0]);
        let front_bl = uv_corner(&start, &asset.uvs, 0..g, [0.0, 1.0]);
        let near = |a: Vec3, x: f32, z: f32| (a.x - x).abs() < 1e-5 && (a.z - z).abs() < 1e-5;
        // At the start the page lies on +X (ltr) or −X (rtl); the image's left is the smaller X.
        let (left, right) = if sign > 0.0 { (0.0, w) } else { (-w, 0.0) };
        assert!(
            near(front_tl, left, -h) && near(front_tr, right, -h) && near(front_bl, left, 0.0),
            "{direction:?} front"
        );
        let back_tl = uv_corner(&end, &asset.uvs, g..2 * g, [0.0, 0.0]);
        let back_tr = uv_corner(&end, &asset.uvs, g..2 * g, [1.0, 0.0]);
        let back_bl = uv_corner(&end, &asset.uvs, g..2 * g, [0.0, 1.0]);
        let (left, right) = if sign > 0.0 { (-w, 0.0) } else { (0.0, w) };
        assert!(
            near(back_tl, left, -h) && near(back_tr, right, -h) && near(back_bl, left, 0.0),
            "{direction:?} back"
        );
        // And each side faces up when it should.
        let (_, n0) = asset.frame(0);
        let (_, n1) = asset.frame(asset.keys() - 1);
        assert!(
            n0[..g].iter().all(|n| n.y > 0.999) && n1[g..].iter().all(|n| n.y > 0.999),
            "{direction:?}"
        );
    }
}

#[test]
fn obj_texture_coordinates_match_the_gltf_ones_flipped_to_obj_convention() {
    let dir = temp_dir();
    let options = Options {
        direction: Direction::Rtl,
        ..printed(9)
    };
    pagecurl::export(dir.path().join("p.obj"), &options).unwrap();
    pagecurl::export(dir.path().join("p.glb"), &options).unwrap();
    let asset = load_gltf(&dir.path().join("p.glb"));
    let vt = obj_lines(&dir.path().join("p_0001.obj")).vt;
    assert_eq!(vt.len(), asset.uvs.len());
    for (o, g) in vt.iter().zip(&asset.uvs) {
        assert_eq!((o[0], o[1]), (g[0], 1.0 - g[1]));
    }
}

#[test]
fn a_print_that_is_not_an_image_is_refused_and_nothing_is_written() {
    let dir = temp_dir();
    for (flag, file, says) in [
        (
            "--front",
            fixture("cone_cases.json"),
            "is not a PNG or JPEG image",
        ),
        (
            "--back",
            dir.path().join("missing.png"),
            "cannot read the back image",
        ),
    ] {
        let (status, _, stderr) = run(
            &["export", "-o", "page.glb", flag, file.to_str().unwrap()],
            dir.path(),
        );
        assert_eq!(status.code(), Some(3), "{stderr}");
        assert!(stderr.contains(says), "{stderr}");
        assert_eq!(listing(dir.path()).len(), 0);
    }
}

// ---------------------------------------------------------------- paper sizes

#[test]
fn paper_presets_and_units_give_the_page_size() {
    let dir = temp_dir();
    for (args, width, height) in [
        (vec!["--paper", "a4"], 0.210, 0.297),
        (vec!["--paper", "letter"], 0.2159, 0.2794),
        (vec!["--size", "148mmx210mm"], 0.148, 0.210),
        (vec!["--size", "6inx9in"], 0.1524, 0.2286),
    ] {
        let mut full = vec!["export", "-o", "page.glb", "--grid", "4x6", "--frames", "3"];
        full.extend(&args);
        let (status, _, stderr) = run(&full, dir.path());
        assert!(status.success(), "{args:?}: {stderr}");
        let asset = load_gltf(&dir.path().join("page.glb"));
        let page = &asset.mesh_extras["pagecurl"]["page"];
        assert!(
            (page["width"].as_f64().unwrap() - width).abs() < 1e-12,
            "{args:?}"
        );
        assert!(
            (page["height"].as_f64().unwrap() - height).abs() < 1e-12,
            "{args:?}"
        );
        let max_x = asset.base.iter().map(|v| v.x).fold(0.0, f32::max);
        assert!((f64::from(max_x) - width).abs() < 1e-6);
    }
    let (status, _, stderr) = run(
        &["export", "-o", "page.glb", "--paper", "a4", "--size", "1x1"],
        dir.path(),
    );
    assert_eq!(status.code(), Some(2));
    assert!(stderr.contains("cannot be used with"), "{stderr}");
}

#[test]
fn a_small_and_a_large_page_turn_alike() {
    // The same aspect ratio at twice the size: every frame is the small one scaled by two.
    let (small_size, large_size) = (
        PageSize {
            width: 0.1,
            height: 0.15,
        },
        PageSize {
            width: 0.2,
            height: 0.3,
        },
    );
    let sample = |size| {
        let options = Options { size, ..sheet(9) };
        let animation = options.animation().unwrap();
        (0..options.frames)
            .map(|k| animation.sample(k).positions)
            .collect::<Vec<_>>()
    };
    let (a, b) = (sample(small_size), sample(large_size));
    for (fa, fb) in a.iter().zip(&b) {
        for (p, q) in fa.iter().zip(fb) {
            assert!((*p * 2.0 - *q).length() < 1e-6, "{p} × 2 vs {q}");
        }
    }
}

// ---------------------------------------------------------------- directions and reversal

/// Frames of a glTF export as absolute positions (base + delta).
fn frames(asset: &common::GltfAsset) -> Vec<Vec<Vec3>> {
    (0..asset.keys()).map(|k| asset.frame(k).0).collect()
}

#[test]
fn each_direction_lands_on_its_side_and_keeps_the_rules() {
    for (direction, reverse, start_sign, end_sign) in [
        (Direction::Ltr, false, 1.0, -1.0),
        (Direction::Rtl, false, -1.0, 1.0),
        (Direction::Ltr, true, -1.0, 1.0),
        (Direction::Rtl, true, 1.0, -1.0),
    ] {
        let dir = temp_dir();
        let path = dir.path().join("page.glb");
        let options = Options {
            direction,
            reverse,
            ..sheet(9)
        };
        let summary = pagecurl::export(&path, &options).unwrap();
        assert!(
            summary.metrics.min_height >= -1e-6,
            "{direction:?} {reverse}: below the book"
        );
        let asset = load_gltf(&path);
        let f = frames(&asset);
        let side = |frame: &[Vec3]| {
            let x: f32 = frame.iter().map(|p| p.x).sum::<f32>() / frame.len() as f32;
            x.signum()
        };
        assert_eq!(side(&f[0]), start_sign, "{direction:?} {reverse}: start side");
        assert_eq!(
            side(f.last().unwrap()),
            end_sign,
            "{direction:?} {reverse}: landing side"
        );
        assert!(
            f.iter().flatten().all(|p| p.y >= -1e-6),
            "{direction:?} {reverse}: z ≥ 0"
        );
        for (k, frame) in f.iter().enumerate() {
            // Isometry in the mirrored page frame too.
            let unmirror = |v: &Vec3| {
                let x = if direction == Direction::Rtl { -v.x } else { v.x };
                DVec3::new(x as f64, -v.z as f64, v.y as f64)
            };
            let rest: Vec<DVec3> = f[0].iter().map(unmirror).collect();
            let pos: Vec<DVec3> = frame.iter().map(unmirror).collect();
            let r = check_edges(
                &rest,
                &asset.triangles,
                &pos,
                asset.column("theta")[k],
                asset.column("apex_y")[k],
            );
            assert_eq!(r.failures, 0, "{direction:?} {reverse} frame {k}: {r:?}");
        }
    }
}

#[test]
fn a_reversed_turn_plays_the_same_frames_backwards() {
    let dir = temp_dir();
    let (fwd, back) = (dir.path().join("f.glb"), dir.path().join("b.glb"));
    pagecurl::export(&fwd, &sheet(9)).unwrap();
    pagecurl::export(
        &back,
        &Options {
            reverse: true,
            ..sheet(9)
        },
    )
    .unwrap();
    let (f, b) = (frames(&load_gltf(&fwd)), frames(&load_gltf(&back)));
    let n = f.len();
    for k in 0..n {
        for (p, q) in f[k].iter().zip(&b[n - 1 - k]) {
            assert!(p.distance(*q) < 1e-6, "frame {k}");
        }
    }
    let t = load_gltf(&back).column("t");
    assert_eq!((t[0], t[n - 1]), (1.0, 0.0));
}

// ---------------------------------------------------------------- thickness

const THICK: f64 = 0.002;

fn thick() -> Options {
    Options {
        thickness: THICK,
        ..sheet(9)
    }
}

/// Front and back face positions and the rim count of every frame of a thick export.
fn thick_frames() -> (tempfile::TempDir, common::GltfAsset) {
    let dir = temp_dir();
    let path = dir.path().join("thick.glb");
    pagecurl::export(&path, &thick()).unwrap();
    let asset = load_gltf(&path);
    (dir, asset)
}

#[test]
fn the_faces_stay_one_thickness_apart_and_the_mid_surface_is_isometric() {
    let (_dir, asset) = thick_frames();
    let g = 7 * 10;
    assert_eq!(asset.base.len(), 2 * g + 4 * 2 * (6 + 9), "faces and rim");
    assert_eq!(
        asset.parts.iter().map(|p| p.0.as_str()).collect::<Vec<_>>(),
        ["paper front", "paper back", "paper rim"]
    );
    let to_page = to_page_frame;
    let (base, _) = asset.frame(0);
    let rest: Vec<DVec3> = (0..g)
        .map(|i| (to_page(base[i]) + to_page(base[g + i])) / 2.0)
        .collect();
    let grid_tris: Vec<[u32; 3]> = asset.triangles[..asset.parts[0].1].to_vec();
    for k in 0..asset.keys() {
        let (pos, nrm) = asset.frame(k);
        for i in 0..g {
            let (front, back) = (to_page(pos[i]), to_page(pos[g + i]));
            let n = to_page(nrm[i]);
            let gap = front - back;
            assert!(
                (gap.length() - THICK).abs() < 1e-6,
                "frame {k} vertex {i}: faces {} apart",
                gap.length()
            );
            assert!(
                (gap.normalize().dot(n) - 1.0).abs() < 1e-5,
                "frame {k} vertex {i}: front is on the normal's side"
            );
            assert!(
                back.z.min(front.z) >= -1e-6,
                "frame {k} vertex {i}: below the book"
            );
        }
        let mid: Vec<DVec3> = (0..g)
            .map(|i| (to_page(pos[i]) + to_page(pos[g + i])) / 2.0)
            .collect();
        let r = check_edges(
            &rest,
            &grid_tris,
            &mid,
            asset.column("theta")[k],
            asset.column("apex_y")[k],
        );
        assert_eq!(r.failures, 0, "frame {k}: mid-surface {r:?}");
    }
}

#[test]
fn the_faces_bend_like_card_shorter_inside_the_curl_and_longer_outside() {
    // Offset by h/2 from a surface of normal curvature κ, lengths across the curl change by
    // the factor 1 ∓ κ h/2: the front (inside the curl) shortens, the back lengthens.
    let (_dir, asset) = thick_frames();
    let g = 7 * 10;
    let tris: Vec<[u32; 3]> = asset.triangles[..asset.parts[0].1].to_vec();
    let (base, _) = asset.frame(0);
    let (theta, apex) = (asset.column("theta"), asset.column("apex_y"));
    let longest_edge = tris
        .iter()
        .flat_map(|t| (0..3).map(move |e| (t[e] as usize, t[(e + 1) % 3] as usize)))
        .map(|(a, b)| base[a].distance(base[b]) as f64)
        .fold(0.0, f64::max);
    let mut seen_curl = false;
    for k in 0..asset.keys() {
        let (pos, _) = asset.frame(k);
        let kappa = if theta[k] == std::f64::consts::FRAC_PI_2 {
            0.0
        } else {
            1.0 / (theta[k].tan() * -apex[k])
        };
        // The offset, plus the chord error of drawing a curved face with flat triangles.
        let allowed = kappa * THICK / 2.0 + (kappa * longest_edge).powi(2) / 24.0 + 1e-5;
        let (mut most_short, mut most_long) = (0.0f64, 0.0f64);
        for t in &tris {
            for e in 0..3 {
                let (a, b) = (t[e] as usize, t[(e + 1) % 3] as usize);
                let rest = base[a].distance(base[b]) as f64;
                let front = pos[a].distance(pos[b]) as f64 / rest - 1.0;
                let back = pos[g + a].distance(pos[g + b]) as f64 / rest - 1.0;
                most_short = most_short.min(front);
                most_long = most_long.max(back);
                assert!(
                    front.abs() <= allowed && back.abs() <= allowed,
                    "frame {k}: {front} {back} > {allowed}"
                );
            }
        }
        if kappa * THICK / 2.0 > 5e-3 {
            seen_curl = true;
            assert!(
                most_short < -0.5 * kappa * THICK / 2.0,
                "frame {k}: the inside face does not shorten"
            );
            assert!(
                most_long > 0.5 * kappa * THICK / 2.0,
                "frame {k}: the outside face does not lengthen"
            );
        }
    }
    assert!(seen_curl);
}

#[test]
fn the_rim_closes_the_page_in_every_frame() {
    let (_dir, asset) = thick_frames();
    for k in [0, asset.keys() / 2, asset.keys() - 1] {
        let (pos, _) = asset.frame(k);
        // Weld vertices that coincide; then every edge must have exactly two triangles.
        let key = |v: Vec3| {
            (
                (v.x * 1e6).round() as i64,
                (v.y * 1e6).round() as i64,
                (v.z * 1e6).round() as i64,
            )
        };
        let mut ids = std::collections::HashMap::new();
        let welded: Vec<usize> = pos
            .iter()
            .map(|v| {
                let n = ids.len();
                *ids.entry(key(*v)).or_insert(n)
            })
            .collect();
        let mut edges: std::collections::HashMap<(usize, usize), i32> = std::collections::HashMap::new();
        for t in &asset.triangles {
            for e in 0..3 {
                let (a, b) = (welded[t[e] as usize], welded[t[(e + 1) % 3] as usize]);
                *edges.entry((a.min(b), a.max(b))).or_default() += 1;
            }
        }
        let open: Vec<_> = edges.iter().filter(|(_, n)| **n != 2).collect();
        assert!(
            open.is_empty(),
            "frame {k}: {} edges not shared by two triangles",
            open.len()
        );
    }
}

#[test]
fn a_page_too_thick_for_its_curl_is_refused() {
    let dir = temp_dir();
    let (status, _, stderr) = run(
        &[
            "export",
            "-o",
            "page.glb",
            "--size",
            "5mmx7.5mm",
            "--thickness",
            "10",
        ],
        dir.path(),
    );
    assert_eq!(status.code(), Some(2), "{stderr}");
    assert!(
        stderr.contains("--thickness: 10 mm is too thick for this turn"),
        "{stderr}"
    );
    assert_eq!(listing(dir.path()).len(), 0);
}

// ---------------------------------------------------------------- point caches

#[test]
fn point_caches_hold_every_frame_in_the_base_obj_vertex_order() {
    let dir = temp_dir();
    let options = Options {
        thickness: 0.001,
        fps: 4.0,
        ..sheet(9)
    };
    pagecurl::export(dir.path().join("seq.obj"), &options).unwrap();
    for ext in ["pc2", "mdd"] {
        pagecurl::export(dir.path().join(format!("cache.{ext}")), &options).unwrap();
        let cache = read_cache(&dir.path().join(format!("cache.{ext}")));
        let base_obj = obj_lines(&dir.path().join("cache.obj"));
        let (base, faces) = (base_obj.v, base_obj.f);
        assert_eq!(cache.points, base.len(), "{ext}: points = base OBJ vertices");
        assert_eq!(cache.frames.len(), options.frames);
        assert_eq!(cache.frames[0], base, "{ext}: frame 0 is the base");
        if ext == "mdd" {
            // Frame k at k / fps seconds: at 4 frames a second, quarters, exact in binary.
            assert_eq!(cache.times, [0.0, 0.25, 0.5, 0.75, 1.0, 1.25, 1.5, 1.75, 2.0]);
        }
        let sidecar: serde_json::Value = read_json(&dir.path().join("cache.json"));
        let (theta, apex) = (
            common::column(&sidecar, "theta"),
            common::column(&sidecar, "apex_y"),
        );
        let to_page = |v: &Vec3| to_page_frame(*v);
        // The front face's triangles (the first part of the base OBJ) are the mid-surface
        // offset by h/2: compare their mid-surface with the rest page.
        let g = 7 * 10;
        let front: Vec<[u32; 3]> = faces
            .iter()
            .copied()
            .filter(|t| t.iter().all(|i| (*i as usize) < g))
            .collect();
        let rest: Vec<DVec3> = (0..g)
            .map(|i| (to_page(&base[i]) + to_page(&base[g + i])) / 2.0)
            .collect();
        for (k, frame) in cache.frames.iter().enumerate() {
            let seq = obj_lines(&dir.path().join(format!("seq_{:04}.obj", k + 1))).v;
            assert_eq!(frame, &seq, "{ext} frame {k} equals the OBJ sequence's frame");
            let mid: Vec<DVec3> = (0..g)
                .map(|i| (to_page(&frame[i]) + to_page(&frame[g + i])) / 2.0)
                .collect();
            let r = check_edges(&rest, &front, &mid, theta[k], apex[k]);
            assert_eq!(r.failures, 0, "{ext} frame {k}: {r:?}");
        }
    }
}

#[test]
fn the_thinnest_page_has_unit_normals_on_its_faces_and_rim() {
    // 1 µm: the rim's quads are a micrometre wide, and their normals must not vanish.
    let dir = temp_dir();
    let path = dir.path().join("thin.glb");
    let options = Options {
        thickness: pagecurl::limits::THICKNESS_MIN_M,
        ..sheet(9)
    };
    pagecurl::export(&path, &options).unwrap();
    let asset = load_gltf(&path);
    let g = 7 * 10; // grid vertices of one face
    for k in 0..asset.keys() {
        let (positions, normals) = asset.frame(k);
        for (i, n) in normals.iter().enumerate() {
            assert!(
                (n.length() - 1.0).abs() < 1e-5,
                "frame {k} vertex {i}: |n| = {}",
                n.length()
            );
        }
        // A rim quad's first corner is a front vertex; the rim's normal is square to it.
        for quad in (2 * g..positions.len()).step_by(4) {
            let front = (0..g)
                .find(|&i| positions[i] == positions[quad])
                .expect("corner on the front");
            let dot = normals[quad].dot(normals[front]);
            assert!(
                dot.abs() < 1e-4,
                "frame {k} rim vertex {quad}: n · n_front = {dot}"
            );
        }
    }
    // Thinner than that, other than 0, is refused before anything is written.
    let thinner = Options {
        thickness: 1e-303,
        ..sheet(9)
    };
    let e = pagecurl::export(dir.path().join("thinner.glb"), &thinner).unwrap_err();
    assert!(e.to_string().contains("or 0.001 to 10 mm (got 9.99"), "{e}");
    assert!(!dir.path().join("thinner.glb").exists());
}
