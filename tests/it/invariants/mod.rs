//! The invariants every turn keeps (DESIGN.md rules 1–6), as checks that work on any curves,
//! so that a test file can run the whole set on any turn (`keeps_every_invariant!`):
//! tests/it/turn.rs runs it on the built-in turns, tests/it/keyframes.rs on the example files.
//!
//! Each check returns what it measured, or `Err` with what broke, so that a test can also
//! show it failing on a broken turn.
#![allow(dead_code)]

use glam::Vec3;
use pagecurl::curl::{self, CurlParams};
use pagecurl::kernel::FrameKernel;
use pagecurl::{Grid, Page, PageSize};
use std::f64::consts::{FRAC_PI_2, PI};

/// The page the invariants are checked on: the default size and grid.
pub fn page() -> Page {
    page_of(PageSize::default())
}

/// A page of `size` with the default grid.
pub fn page_of(size: PageSize) -> Page {
    Page::new(size, Grid { cols: 24, rows: 36 }).unwrap()
}

/// `n` evenly spread instants over [0, 1], both ends included.
pub fn samples(n: usize) -> impl Iterator<Item = f64> {
    (0..n).map(move |k| k as f64 / (n - 1) as f64)
}

/// Vertex positions of `page` at `t` (page frame), through the f32 kernel as exported.
pub fn positions(page: &Page, curves: &impl Fn(f64) -> CurlParams, t: f64) -> Vec<Vec3> {
    let k = FrameKernel::new(curves(t));
    page.rest_points()
        .iter()
        .map(|p| k.deform(p.as_vec2()).0)
        .collect()
}

/// Rule 1: θ(0) = θ(1) = π/2 and ρ(0) = 0, ρ(1) = π exactly, and the exported vertices lie
/// flat on the right at t = 0 and flat on the left at t = 1.
pub fn ends_are_flat(page: &Page, curves: &impl Fn(f64) -> CurlParams) -> Result<(), String> {
    let (start, end) = (curves(0.0), curves(1.0));
    if (start.theta, start.rotation) != (FRAC_PI_2, 0.0) {
        return Err(format!("start: θ = {}, ρ = {}", start.theta, start.rotation));
    }
    if (end.theta, end.rotation) != (FRAC_PI_2, PI) {
        return Err(format!("end: θ = {}, ρ = {}", end.theta, end.rotation));
    }
    for (t, x_sign) in [(0.0, 1.0), (1.0, -1.0)] {
        for (p, rest) in positions(page, curves, t).iter().zip(page.rest_points()) {
            if !(p.z.abs() < 1e-7 && (p.x - x_sign * rest.x as f32).abs() < 1e-7) {
                return Err(format!("t = {t}: vertex at {p}, not flat"));
            }
        }
    }
    Ok(())
}

/// Rule 2: Ay < 0 over 2001 instants, and a page ten times as large gets an apex ten times
/// as far and the same angles (Ay in page heights). Returns the nearest apex, in page heights.
pub fn apex_is_below_and_scales(params: impl Fn(f64, PageSize) -> CurlParams) -> Result<f64, String> {
    let small = PageSize::default();
    let big = PageSize {
        width: 10.0 * small.width,
        height: 10.0 * small.height,
    };
    let mut nearest = f64::INFINITY;
    for t in samples(2001) {
        let (p, q) = (params(t, small), params(t, big));
        let below = p.apex_y < 0.0;
        if !below {
            return Err(format!("t = {t}: Ay = {}", p.apex_y));
        }
        let scaled = (q.apex_y - 10.0 * p.apex_y).abs() <= 1e-12 * q.apex_y.abs().max(1.0);
        if !(scaled && (q.theta - p.theta).abs() < 1e-12 && (q.rotation - p.rotation).abs() < 1e-12) {
            return Err(format!("t = {t}: {p:?} on the small page, {q:?} on the big one"));
        }
        nearest = nearest.min(-p.apex_y / small.height);
    }
    Ok(nearest)
}

/// Largest wrap angle β over `page`'s vertices at `t`.
pub fn max_wrap_at(page: &Page, curves: &impl Fn(f64) -> CurlParams, t: f64) -> f64 {
    let p = curves(t);
    if p.is_flat() {
        return 0.0;
    }
    page.rest_points()
        .iter()
        .map(|v| curl::wrap_angle(*v, p.theta, p.apex_y))
        .fold(0.0, f64::max)
}

/// Rule 3: the largest β over 2001 instants, which must be at most π.
pub fn max_wrap(page: &Page, curves: &impl Fn(f64) -> CurlParams) -> Result<f64, String> {
    let worst = samples(2001)
        .map(|t| max_wrap_at(page, curves, t))
        .fold(0.0, f64::max);
    if worst <= PI {
        Ok(worst)
    } else {
        Err(format!("max β = {worst} > π"))
    }
}

/// The lowest exported vertex height over `n` instants.
pub fn min_height_over(page: &Page, curves: &impl Fn(f64) -> CurlParams, n: usize) -> f32 {
    samples(n)
        .flat_map(|t| positions(page, curves, t))
        .map(|p| p.z)
        .fold(f32::INFINITY, f32::min)
}

/// Rule 4: the lowest exported vertex over 2001 instants, which must be ≥ −1e-6 m.
pub fn min_height(page: &Page, curves: &impl Fn(f64) -> CurlParams) -> Result<f32, String> {
    let lowest = min_height_over(page, curves, 2001);
    if lowest >= -1e-6 {
        Ok(lowest)
    } else {
        Err(format!("min z = {lowest} m"))
    }
}

/// The largest distance any vertex moves between consecutive frames of an `n`-frame turn.
pub fn max_step(page: &Page, curves: &impl Fn(f64) -> CurlParams, n: usize) -> f32 {
    let frames: Vec<Vec<Vec3>> = samples(n).map(|t| positions(page, curves, t)).collect();
    frames
        .windows(2)
        .flat_map(|w| w[0].iter().zip(&w[1]).map(|(a, b)| a.distance(*b)))
        .fold(0.0, f32::max)
}

/// Rule 5, positions: for continuous curves the largest step between frames halves when the
/// frame count doubles (31, 61, 121, 241 frames). Returns the steps.
pub fn never_jumps(page: &Page, curves: &impl Fn(f64) -> CurlParams) -> Result<Vec<f32>, String> {
    let steps: Vec<f32> = [31, 61, 121, 241].map(|n| max_step(page, curves, n)).to_vec();
    if steps.windows(2).all(|w| w[0] / w[1] > 1.8) {
        Ok(steps)
    } else {
        Err(format!("steps {steps:?} do not halve"))
    }
}

/// The largest change of a curve's rate between neighbouring samples, at `n` samples. It goes
/// to zero as `n` grows exactly when the rate is continuous.
pub fn max_rate_jump(curve: &impl Fn(f64) -> f64, n: usize) -> f64 {
    let h = 1.0 / (n - 1) as f64;
    let values: Vec<f64> = samples(n).map(curve).collect();
    let rates: Vec<f64> = values.windows(2).map(|w| (w[1] - w[0]) / h).collect();
    rates.windows(2).map(|w| (w[1] - w[0]).abs()).fold(0.0, f64::max)
}

/// Rule 5, rates: the rate-jump detector at 2001 and 8001 samples.
pub fn is_c1(curve: &impl Fn(f64) -> f64) -> bool {
    let (coarse, fine) = (max_rate_jump(curve, 2001), max_rate_jump(curve, 8001));
    fine < coarse / 2.0
}

/// Rule 5 on all three curves; `Err` names the curve that is not C¹.
pub fn curves_are_c1(curves: &impl Fn(f64) -> CurlParams) -> Result<(), String> {
    if !is_c1(&|t| curves(t).theta) {
        return Err("θ is not C¹".into());
    }
    if !is_c1(&|t| curves(t).apex_y) {
        return Err("Ay is not C¹".into());
    }
    if !is_c1(&|t| curves(t).rotation) {
        return Err("ρ is not C¹".into());
    }
    Ok(())
}

/// Rule 6: over 401 instants, until the lower outer corner stands π/3 above the right-hand
/// stack, it is the highest vertex and higher than the upper outer corner; this must hold for
/// more than 50 instants. Returns how many instants were checked.
pub fn corner_lifts_first(page: &Page, curves: &impl Fn(f64) -> CurlParams) -> Result<usize, String> {
    let grid = page.grid();
    let corner = page.index(grid.cols, 0) as usize;
    let top_corner = page.index(grid.cols, grid.rows) as usize;
    let mut checked = 0;
    for t in samples(401).skip(1) {
        let pos = positions(page, curves, t);
        let highest = (0..pos.len())
            .max_by(|a, b| pos[*a].z.total_cmp(&pos[*b].z))
            .unwrap();
        let corner_angle = f64::from(pos[corner].z).atan2(f64::from(pos[corner].x));
        if corner_angle > PI / 3.0 {
            // Lifted well clear; near the vertical, the less-curled points just above the
            // corner stand a little higher.
            break;
        }
        if highest != corner {
            return Err(format!("t = {t}: highest vertex is {highest}, not the corner"));
        }
        let above = pos[corner].z > pos[top_corner].z;
        if !above {
            return Err(format!("t = {t}: the upper corner is as high as the lower one"));
        }
        checked += 1;
    }
    if checked > 50 {
        Ok(checked)
    } else {
        Err(format!("the corner leads for only {checked} samples"))
    }
}

/// The whole invariant suite, one test per invariant, for one turn. The calling test file
/// must have `page` and `Turn`, `CurlParams`, `PageSize`, `Options` in scope.
#[macro_export]
macro_rules! keeps_every_invariant {
    ($module:ident, $turn:expr) => {
        mod $module {
            use super::*;

            fn turn() -> Turn {
                $turn
            }

            fn curves() -> impl Fn(f64) -> CurlParams {
                let turn = turn();
                move |t| turn.params(t, PageSize::default())
            }

            #[test]
            fn both_ends_are_exactly_flat() {
                invariants::ends_are_flat(&page(), &curves()).unwrap();
            }

            #[test]
            fn apex_stays_below_the_page_and_scales_with_it() {
                let turn = turn();
                let nearest = invariants::apex_is_below_and_scales(|t, size| turn.params(t, size)).unwrap();
                eprintln!(
                    "{}: nearest apex {nearest:.3} page heights",
                    stringify!($module)
                );
            }

            #[test]
            fn no_vertex_wraps_past_half_a_turn() {
                let worst = invariants::max_wrap(&page(), &curves()).unwrap();
                eprintln!(
                    "{}: max β = {:.2}° ({worst:.4} rad)",
                    stringify!($module),
                    worst.to_degrees()
                );
            }

            #[test]
            fn no_vertex_passes_below_the_book() {
                let lowest = invariants::min_height(&page(), &curves()).unwrap();
                eprintln!("{}: min z = {lowest:e} m", stringify!($module));
            }

            #[test]
            fn vertices_never_jump_between_frames() {
                invariants::never_jumps(&page(), &curves()).unwrap();
            }

            #[test]
            fn curves_are_c1() {
                invariants::curves_are_c1(&curves()).unwrap();
            }

            #[test]
            fn the_lower_outer_corner_lifts_first() {
                let checked = invariants::corner_lifts_first(&page(), &curves()).unwrap();
                eprintln!(
                    "{}: corner highest for {checked} of 400 instants",
                    stringify!($module)
                );
            }

            #[test]
            fn keeps_rules_1_to_4_as_an_export_checks_them() {
                let options = Options {
                    turn: turn(),
                    ..Default::default()
                };
                options.animation().unwrap();
            }
        }
    };
}
