//! The default turn's invariants over a dense sampling (DESIGN.md rules 1–6), each check also
//! run once on a curve that breaks it, so that it is known to be able to fail.

use glam::Vec3;
use pagecurl::curl::{self, CurlParams};
use pagecurl::kernel::FrameKernel;
use pagecurl::{Grid, Page, PageSize, Turn};
use std::f64::consts::{FRAC_PI_2, PI};

fn page() -> Page {
    Page::new(PageSize::default(), Grid { cols: 24, rows: 36 }).unwrap()
}

fn default_curves(t: f64) -> CurlParams {
    Turn::Default.params(t, PageSize::default())
}

/// Vertex positions of `page` at `t` (page frame), through the f32 kernel as exported.
fn positions(page: &Page, curves: &impl Fn(f64) -> CurlParams, t: f64) -> Vec<Vec3> {
    let k = FrameKernel::new(curves(t));
    page.rest_points()
        .iter()
        .map(|p| k.deform(p.as_vec2()).0)
        .collect()
}

fn samples(n: usize) -> impl Iterator<Item = f64> {
    (0..n).map(move |k| k as f64 / (n - 1) as f64)
}

#[test]
fn both_ends_are_exactly_flat() {
    let (start, end) = (default_curves(0.0), default_curves(1.0));
    assert_eq!((start.theta, start.rotation), (FRAC_PI_2, 0.0));
    assert_eq!((end.theta, end.rotation), (FRAC_PI_2, PI));
    let page = page();
    for (t, x_sign) in [(0.0, 1.0), (1.0, -1.0)] {
        for (p, rest) in positions(&page, &default_curves, t)
            .iter()
            .zip(page.rest_points())
        {
            assert!(
                p.z.abs() < 1e-7 && (p.x - x_sign * rest.x as f32).abs() < 1e-7,
                "t = {t}: {p}"
            );
        }
    }
}

#[test]
fn apex_stays_below_the_page_and_scales_with_it() {
    for t in samples(2001) {
        let p = default_curves(t);
        assert!(p.apex_y < 0.0, "t = {t}: Ay = {}", p.apex_y);
        let big = Turn::Default.params(
            t,
            PageSize {
                width: 1.08,
                height: 1.75,
            },
        );
        assert!((big.apex_y - 10.0 * p.apex_y).abs() < 1e-12 && (big.theta - p.theta).abs() < 1e-12);
    }
}

/// Largest wrap angle β over `page`'s vertices at `t`.
fn max_wrap(page: &Page, curves: &impl Fn(f64) -> CurlParams, t: f64) -> f64 {
    let p = curves(t);
    if p.is_flat() {
        return 0.0;
    }
    page.rest_points()
        .iter()
        .map(|v| curl::wrap_angle(*v, p.theta, p.apex_y))
        .fold(0.0, f64::max)
}

#[test]
fn no_vertex_wraps_past_half_a_turn() {
    let page = page();
    let worst = samples(2001)
        .map(|t| max_wrap(&page, &default_curves, t))
        .fold(0.0, f64::max);
    assert!(worst <= PI && worst > 0.5, "max β = {worst}");
    // The same check on a tight curl with a near apex (a scroll).
    let scroll = |t: f64| CurlParams {
        theta: 0.08,
        apex_y: -0.05,
        rotation: PI * t,
    };
    assert!(samples(11).any(|t| max_wrap(&page, &scroll, t) > PI));
}

fn min_height(page: &Page, curves: &impl Fn(f64) -> CurlParams, n: usize) -> f32 {
    samples(n)
        .flat_map(|t| positions(page, curves, t))
        .map(|p| p.z)
        .fold(f32::INFINITY, f32::min)
}

#[test]
fn no_vertex_passes_below_the_book() {
    let page = page();
    let lowest = min_height(&page, &default_curves, 2001);
    assert!(lowest >= -1e-6, "min z = {lowest} m");
    // Filament-style: the page lands still curled, so its corner dips below the left page.
    let lands_curled = |t: f64| CurlParams {
        theta: FRAC_PI_2 - 0.4 * t,
        apex_y: -0.5,
        rotation: PI * t,
    };
    assert!(min_height(&page, &lands_curled, 101) < -1e-3);
}

/// The largest distance any vertex moves between consecutive frames of an `n`-frame turn.
fn max_step(page: &Page, curves: &impl Fn(f64) -> CurlParams, n: usize) -> f32 {
    let frames: Vec<Vec<Vec3>> = samples(n).map(|t| positions(page, curves, t)).collect();
    frames
        .windows(2)
        .flat_map(|w| w[0].iter().zip(&w[1]).map(|(a, b)| a.distance(*b)))
        .fold(0.0, f32::max)
}

#[test]
fn vertices_never_jump_between_frames() {
    // For continuous curves the largest step halves when the frame count doubles.
    let page = page();
    let steps: Vec<f32> = [31, 61, 121, 241]
        .map(|n| max_step(&page, &default_curves, n))
        .to_vec();
    for w in steps.windows(2) {
        assert!(w[0] / w[1] > 1.8, "steps {steps:?}");
    }
    // ConeCurl's first phase, sin(π/2 · t^0.05), is nearly a jump at t = 0: the first step
    // does not shrink with more frames.
    let jumpy = |t: f64| CurlParams {
        theta: FRAC_PI_2 - 1.2 * (FRAC_PI_2 * t.powf(0.05)).sin(),
        apex_y: -0.3,
        rotation: PI * t,
    };
    let steps: Vec<f32> = [31, 61, 121, 241].map(|n| max_step(&page, &jumpy, n)).to_vec();
    assert!(steps.windows(2).any(|w| w[0] / w[1] < 1.8), "steps {steps:?}");
}

/// The largest change of a curve's rate between neighbouring samples, at `n` samples. It goes
/// to zero as `n` grows exactly when the rate is continuous.
fn max_rate_jump(curve: &impl Fn(f64) -> f64, n: usize) -> f64 {
    let h = 1.0 / (n - 1) as f64;
    let values: Vec<f64> = samples(n).map(curve).collect();
    let rates: Vec<f64> = values.windows(2).map(|w| (w[1] - w[0]) / h).collect();
    rates.windows(2).map(|w| (w[1] - w[0]).abs()).fold(0.0, f64::max)
}

fn is_c1(curve: &impl Fn(f64) -> f64) -> bool {
    let (coarse, fine) = (max_rate_jump(curve, 2001), max_rate_jump(curve, 8001));
    fine < coarse / 2.0
}

#[test]
fn curves_are_c1() {
    assert!(is_c1(&|t| default_curves(t).theta), "θ");
    assert!(is_c1(&|t| default_curves(t).apex_y), "Ay");
    assert!(is_c1(&|t| default_curves(t).rotation), "ρ");
    // A hand-tuned three-phase curve with kinks between its phases is not.
    let phased = |t: f64| {
        if t < 0.3 {
            90.0 - 270.0 * t
        } else {
            9.0 - 2.0 * (t - 0.3)
        }
    };
    assert!(!is_c1(&phased));
}

#[test]
fn the_lower_outer_corner_lifts_first() {
    let page = page();
    let grid = page.grid();
    let corner = page.index(grid.cols, 0) as usize;
    let top_corner = page.index(grid.cols, grid.rows) as usize;
    let mut checked = 0;
    for t in samples(401).skip(1) {
        let pos = positions(&page, &default_curves, t);
        let highest = (0..pos.len())
            .max_by(|a, b| pos[*a].z.total_cmp(&pos[*b].z))
            .unwrap();
        let corner_angle = f64::from(pos[corner].z).atan2(f64::from(pos[corner].x));
        if corner_angle > PI / 3.0 {
            // Lifted well clear; near the vertical, the less-curled points just above the
            // corner stand a little higher.
            break;
        }
        assert_eq!(
            highest, corner,
            "t = {t}: highest vertex is {highest}, not the corner"
        );
        assert!(pos[corner].z > pos[top_corner].z, "t = {t}");
        checked += 1;
    }
    assert!(
        checked > 50,
        "the corner leads for a good part of the turn ({checked} samples)"
    );
}
