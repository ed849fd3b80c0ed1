use super::*;
use crate::curl;
use glam::DVec2;

/// |got − want| in units of the last place of `want` (at least the smallest normal ulp).
fn ulps(got: f32, want: f64) -> f64 {
    let ulp = f64::from(f32::EPSILON) * want.abs().max(1e-30).max(f64::from(f32::MIN_POSITIVE));
    let ulp = 2f64.powi(ulp.log2().floor() as i32);
    (f64::from(got) - want).abs() / ulp
}

#[test]
fn fast_atan2_is_within_three_ulps_everywhere() {
    let mut worst = 0.0f64;
    for i in -400..=400 {
        for j in -400..=400 {
            let (y, x) = (i as f32 * 0.0173, j as f32 * 0.0091);
            let want = f64::from(y).atan2(f64::from(x));
            if want.abs() > 1e-3 {
                worst = worst.max(ulps(fast::atan2(y, x), want));
            }
        }
    }
    assert!(worst <= 3.0, "max error {worst} ulps");
    assert_eq!(fast::atan2(0.0, 1.0), 0.0);
    assert!((fast::atan2(1.0, 0.0) - std::f32::consts::FRAC_PI_2).abs() < 1e-7);
}

#[test]
fn fast_sin_cos_is_within_a_tenth_of_a_millionth_over_many_turns() {
    // Absolute error (relative error is meaningless next to the zeros of sin and cos).
    let mut worst = 0.0f64;
    for i in -400_000..=400_000 {
        let v = i as f32 * 1.37e-4 * if i % 7 == 0 { 100.0 } else { 1.0 };
        let (s, c) = fast::sin_cos(v);
        let (ws, wc) = (f64::from(v).sin(), f64::from(v).cos());
        worst = worst.max((f64::from(s) - ws).abs().max((f64::from(c) - wc).abs()));
    }
    assert!(worst <= 1e-7, "max |error| {worst:e}");
    assert_eq!(fast::sin_cos(0.0), (0.0, 1.0));
}

#[test]
fn fast_path_matches_the_reference_and_is_the_same_on_every_path() {
    let page = crate::Page::new(crate::PageSize::default(), crate::Grid { cols: 37, rows: 53 }).unwrap();
    let points: Vec<Vec2> = page.rest_points().iter().map(|p| p.as_vec2()).collect();
    let n = points.len();
    let mut worst = 0.0f32;
    for k in 0..=60 {
        let params = crate::Turn::Default.params(k as f64 / 60.0, page.size());
        let kernel = FrameKernel::new(params);
        let (mut p0, mut n0) = (vec![Vec3::ZERO; n], vec![Vec3::ZERO; n]);
        let (mut p1, mut n1) = (vec![Vec3::ZERO; n], vec![Vec3::ZERO; n]);
        kernel.deform_all_reference(&points, &mut p0, &mut n0);
        kernel.deform_all(&points, &mut p1, &mut n1);
        for i in 0..n {
            worst = worst.max((p0[i] - p1[i]).abs().max_element());
            assert!(
                (n0[i] - n1[i]).abs().max_element() < 1e-6,
                "frame {k} vertex {i} normal"
            );
        }
        if !params.is_flat() {
            for isa in Isa::ALL {
                let (mut p2, mut n2) = (vec![Vec3::ZERO; n], vec![Vec3::ZERO; n]);
                if kernel.deform_all_on(isa, &points, &mut p2, &mut n2) {
                    let bits = |v: &[Vec3]| {
                        v.iter()
                            .flat_map(|x| x.to_array().map(f32::to_bits))
                            .collect::<Vec<_>>()
                    };
                    assert!(
                        bits(&p1) == bits(&p2) && bits(&n1) == bits(&n2),
                        "frame {k}: {isa:?} differs"
                    );
                }
            }
        }
        // A vertex's result does not depend on where the buffer starts.
        let (mut p3, mut n3) = (vec![Vec3::ZERO; n - 3], vec![Vec3::ZERO; n - 3]);
        kernel.deform_all(&points[3..], &mut p3, &mut n3);
        assert_eq!(p3, p1[3..].to_vec());
    }
    let bound = 2e-6 * crate::PageSize::default().height as f32;
    assert!(
        worst < bound,
        "fast path differs from the reference by {worst:e} m"
    );
}

#[test]
fn the_variable_chooses_the_path_and_a_wrong_value_is_named() {
    let every = |_: Isa| true;
    let avx2_only = |isa: Isa| isa <= Isa::Avx2;
    let plain = |isa: Isa| isa == Isa::Portable;
    for unset in [None, Some(""), Some("auto"), Some(" AUTO ")] {
        assert_eq!(choose(unset, every), Ok(Isa::Avx512), "{unset:?}");
        assert_eq!(choose(unset, avx2_only), Ok(Isa::Avx2), "{unset:?}");
        assert_eq!(choose(unset, plain), Ok(Isa::Portable), "{unset:?}");
    }
    for isa in Isa::ALL {
        assert_eq!(choose(Some(isa.name()), every), Ok(isa));
        assert_eq!(choose(Some(&isa.name().to_uppercase()), every), Ok(isa));
    }
    assert_eq!(choose(Some("portable"), plain), Ok(Isa::Portable));
    let lacking = choose(Some("avx512"), avx2_only).unwrap_err();
    assert_eq!(
        lacking,
        KernelChoiceError::Unavailable {
            isa: Isa::Avx512,
            fallback: Isa::Avx2
        }
    );
    assert_eq!(
        lacking.to_string(),
        "PAGECURL_KERNEL=avx512: this CPU cannot run the avx512 kernel path (the fastest it can run is avx2)"
    );
    assert_eq!(choose(Some("avx2"), plain).unwrap_err().fallback(), Isa::Portable);
    let unknown = choose(Some("sse9"), avx2_only).unwrap_err();
    assert_eq!(unknown.fallback(), Isa::Avx2);
    assert_eq!(
        unknown.to_string(),
        "PAGECURL_KERNEL=\"sse9\" names no kernel path: give auto, portable, avx2 or avx512"
    );
}

/// Names the path [`Isa::active`] must have taken in a process whose [`KERNEL_VAR`] was set
/// by [`the_variable_takes_effect_in_a_fresh_process`].
const EXPECT_VAR: &str = "PAGECURL_KERNEL_TEST_EXPECT";

#[test]
fn active_path_is_the_one_asked_for() {
    // Run on its own, this checks the environment the tests were started in; run by the
    // test below, the path that test expects.
    let expected = match std::env::var(EXPECT_VAR) {
        Ok(name) => *Isa::ALL
            .iter()
            .find(|isa| isa.name() == name)
            .expect("a path's name"),
        Err(_) => requested().unwrap_or_else(|e| e.fallback()),
    };
    assert_eq!(Isa::active(), expected);
    // And the fast path takes it: a path this CPU lacks would have returned false.
    let kernel = FrameKernel::new(crate::Turn::Default.params(0.5, crate::PageSize::default()));
    let (mut p, mut n) = ([Vec3::ZERO; 3], [Vec3::ZERO; 3]);
    assert!(kernel.deform_all_on(Isa::active(), &[Vec2::new(0.05, 0.1); 3], &mut p, &mut n));
}

#[test]
fn the_variable_takes_effect_in_a_fresh_process() {
    // The path is decided once per process, so each value is tried in a new one: this test
    // binary, running only the test above.
    let best_up_to = |isa: Isa| {
        let mut best = Isa::Portable;
        for other in Isa::ALL {
            if other <= isa && other.available() {
                best = other;
            }
        }
        best
    };
    let fastest = best_up_to(Isa::Avx512);
    let cases = [
        ("portable", Isa::Portable),
        ("avx2", best_up_to(Isa::Avx2)),
        ("avx512", best_up_to(Isa::Avx512)),
        ("auto", fastest),
        ("", fastest),
        ("no-such-path", fastest),
    ];
    let exe = std::env::current_exe().expect("the test binary");
    for (value, expected) in cases {
        let out = std::process::Command::new(&exe)
            .args([
                "--exact",
                "model::kernel::tests::active_path_is_the_one_asked_for",
            ])
            .env(KERNEL_VAR, value)
            .env(EXPECT_VAR, expected.name())
            .output()
            .expect("run the test binary");
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success() && stdout.contains("1 passed"),
            "{KERNEL_VAR}={value:?} should give {expected}:\n{stdout}{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

#[test]
fn kernel_matches_the_f64_model() {
    let params = CurlParams {
        theta: 0.35,
        apex_y: -0.2,
        rotation: 1.9,
    };
    let k = FrameKernel::new(params);
    for &(x, y) in &[
        (0.0, 0.0),
        (0.108, 0.0),
        (0.05, 0.1),
        (0.108, 0.175),
        (0.001, 0.17),
    ] {
        let (pos, nrm) = k.deform(Vec2::new(x, y));
        let exact = curl::deform(DVec2::new(x as f64, y as f64), params);
        let exact_n = curl::deform_normal(DVec2::new(x as f64, y as f64), params);
        assert!(
            (pos.as_dvec3() - exact).length() < 1e-7,
            "({x}, {y}): {pos} vs {exact}"
        );
        assert!(
            (nrm.as_dvec3() - exact_n).length() < 1e-6,
            "({x}, {y}): {nrm} vs {exact_n}"
        );
    }
}

#[test]
fn flat_kernel_is_the_identity_at_rest() {
    let k = FrameKernel::new(CurlParams::REST);
    let p = Vec2::new(0.1, 0.07);
    assert_eq!(k.deform(p), (Vec3::new(0.1, 0.07, 0.0), Vec3::Z));
}
