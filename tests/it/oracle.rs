//! The curl and rotation against cases computed in float64 by an independent implementation
//! (`fixtures/cone_cases.json`).

use crate::common;

use glam::{DVec2, DVec3, Vec2};
use pagecurl::curl::{self, CurlParams};
use pagecurl::kernel::FrameKernel;

struct Case {
    p: DVec2,
    params: CurlParams,
    curled: DVec3,
    rotated: DVec3,
}

fn cases() -> Vec<Case> {
    let text =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/fixtures/cone_cases.json")).unwrap();
    let json: serde_json::Value = serde_json::from_str(&text).unwrap();
    let v2 = |v: &serde_json::Value| DVec2::new(v[0].as_f64().unwrap(), v[1].as_f64().unwrap());
    let v3 = |v: &serde_json::Value| {
        DVec3::new(
            v[0].as_f64().unwrap(),
            v[1].as_f64().unwrap(),
            v[2].as_f64().unwrap(),
        )
    };
    let cases: Vec<Case> = json["cases"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| Case {
            p: v2(&c["p"]),
            params: CurlParams {
                theta: c["theta"].as_f64().unwrap(),
                apex_y: c["apex_y"].as_f64().unwrap(),
                rotation: c["rotation"].as_f64().unwrap(),
            },
            curled: v3(&c["curled"]),
            rotated: v3(&c["curled_and_rotated"]),
        })
        .collect();
    assert!(cases.len() >= 40, "fixture has {} cases", cases.len());
    cases
}

/// Agreement with the float64 oracle: a few ulps of values of size about 1 (the oracle used
/// the textbook form, which rounds differently near the flat limit).
const F64_TOLERANCE: f64 = 1e-12;

#[test]
fn curl_matches_every_oracle_case() {
    for (i, c) in cases().iter().enumerate() {
        let got = curl::curl(c.p, c.params.theta, c.params.apex_y);
        let err = (got - c.curled).abs().max_element();
        assert!(
            err < F64_TOLERANCE,
            "case {i}: p {} θ {} Ay {}: got {got}, oracle {} (err {err:e})",
            c.p,
            c.params.theta,
            c.params.apex_y,
            c.curled
        );
    }
}

#[test]
fn curl_and_rotation_match_every_oracle_case() {
    for (i, c) in cases().iter().enumerate() {
        let got = curl::deform(c.p, c.params);
        let err = (got - c.rotated).abs().max_element();
        assert!(
            err < F64_TOLERANCE,
            "case {i}: got {got}, oracle {} (err {err:e})",
            c.rotated
        );
    }
}

#[test]
fn f32_kernel_matches_every_oracle_case() {
    // The kernel works in f32; its error grows with the distance to the apex R (up to 20 here).
    for (i, c) in cases().iter().enumerate() {
        let (got, _) = FrameKernel::new(c.params).deform(Vec2::new(c.p.x as f32, c.p.y as f32));
        let r = c.p.x.hypot(c.p.y - c.params.apex_y);
        let err = (got.as_dvec3() - c.rotated).abs().max_element();
        assert!(
            err < 1e-7 * r.max(1.0) * 8.0,
            "case {i}: got {got}, oracle {} (err {err:e})",
            c.rotated
        );
    }
}

#[test]
fn the_test_suites_textbook_curl_matches_every_oracle_case() {
    // The other tests take their exact positions from this formula (tests/it/common), so it is
    // held to the oracle here, independently of pagecurl's own model.
    for (i, c) in cases().iter().enumerate() {
        let (theta, apex_y, rotation) = (c.params.theta, c.params.apex_y, c.params.rotation);
        let got = common::textbook_deform(c.p, theta, apex_y, rotation);
        let err = (got - c.rotated).abs().max_element();
        assert!(
            err < 1e-11,
            "case {i}: got {got}, oracle {} (err {err:e})",
            c.rotated
        );
    }
}

/// A point cache of the bare sheet, 2501 vertices × 61 frames: the kernel's own `f32` output,
/// in output coordinates, with the sidecar naming each frame's curl parameters.
fn fine_cache() -> (tempfile::TempDir, std::path::PathBuf) {
    let dir = common::temp_dir();
    let options = pagecurl::Options {
        grid: pagecurl::Grid { cols: 40, rows: 60 },
        ..common::sheet(61)
    };
    let path = dir.path().join("page.pc2");
    pagecurl::export(&path, &options).unwrap();
    (dir, path)
}

#[test]
fn exported_positions_are_within_five_ulps_of_the_textbook_curl() {
    // End to end: the polynomial atan2 and sin_cos, the folded constants, the frame's
    // parameters and the writer together. Today's worst is 3.7 ulps of the largest
    // coordinate; a change of 1e-4 of its value in a leading coefficient (the first two of
    // atan, the first of sin and of cos) gives 8 to 120. The others are pinned below.
    let (dir, path) = fine_cache();
    let cache = common::read_cache(&path);
    let sidecar = common::read_json(&dir.path().join("page.json"));
    let column = |name: &str| common::column(&sidecar, name);
    let (theta, apex, rho) = (column("theta"), column("apex_y"), column("rotation"));
    // Frame 0 is the page at rest: the exact rest points the kernel was given.
    let rest: Vec<DVec2> = cache.frames[0]
        .iter()
        .map(|v| common::to_page_frame(*v).truncate())
        .collect();
    let mut worst = (0.0f64, 0, 0);
    for (k, frame) in cache.frames.iter().enumerate() {
        for (i, v) in frame.iter().enumerate() {
            let want = common::textbook_deform(rest[i], theta[k], apex[k], rho[k]);
            let err = (common::to_page_frame(*v) - want).abs().max_element();
            let ulps = err / (want.abs().max_element().max(0.01) * f64::from(f32::EPSILON));
            if ulps > worst.0 {
                worst = (ulps, k, i);
            }
        }
    }
    let (ulps, k, i) = worst;
    assert!(
        ulps <= 5.0,
        "frame {k} vertex {i} is {ulps:.2} ulps from the textbook curl"
    );
}

/// FNV-1a, 64 bits.
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, b| {
        (h ^ u64::from(*b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

/// The digest of [`fine_cache`]'s file, recorded when it passed the accuracy test above.
const FINE_CACHE_DIGEST: u64 = 0xd67f_5345_22f6_616d;

#[test]
fn exported_positions_are_the_same_to_the_bit_as_when_their_accuracy_was_checked() {
    // Coefficients of higher order move the result by less than an ulp, below what any
    // accuracy bound can see, but they still flip bits: the output is promised identical on
    // every machine, instruction set and thread count, so it is pinned. A change that moves
    // it on purpose must pass the accuracy test above and then record the new digest here.
    let (_dir, path) = fine_cache();
    let digest = fnv1a(&std::fs::read(&path).unwrap());
    assert_eq!(
        digest, FINE_CACHE_DIGEST,
        "the exported positions changed (digest {digest:#018x})"
    );
}
