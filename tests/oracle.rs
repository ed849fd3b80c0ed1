//! The curl and rotation against cases computed in float64 by an independent implementation
//! (`fixtures/cone_cases.json`).

mod common;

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
    // The other tests take their exact positions from this formula (tests/common), so it is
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
