//! Turning a page by dragging its lower outer corner: the curl parameters that put the corner
//! where the reader's pointer holds it.
//!
//! Two ways, both in the page frame (x away from the binding, y along it, z up, metres):
//!
//! - [`along`]: the instant of a turn whose corner is nearest the pointer. The page moves only
//!   as that turn moves it; dragging scrubs the turn.
//! - [`free`]: θ, Ay and ρ solved for the pointer itself, keeping every rule of a turn (apex
//!   below the page, no scroll, never below the book). It rests on two facts of the cone curl.
//!   The rotation ρ turns the page about the binding (the y axis), so it changes neither the
//!   corner's height along the binding `y` nor its distance `d` from the binding; and the
//!   curl keeps every point's distance from the apex, so the corner, at distance
//!   `√(W² + Ay²)` from the apex (0, Ay, 0) at rest, stays there: `d² + (y − Ay)² = W² + Ay²`,
//!   which gives the apex at once, `Ay = (d² + y² − W²) / (2y)`. θ then sets `d` (the corner
//!   comes nearer the binding as θ falls), found by bisection, and ρ is what is left of the
//!   pointer's angle about the binding once the curl has lifted the corner by its elevation.
//!
//! A pointer the page cannot reach (below the book, beyond the corner's reach, nearer the
//! binding than the tightest curl allows) gets the nearest pose that keeps the rules, with
//! [`Grab::reached`] false.

use crate::curl::{self, CurlParams, FLAT_THETA};
use crate::page::PageSize;
use crate::turn::Turn;
use crate::turn::keys::APEX_FARTHEST;
use glam::{DVec2, DVec3};
use std::f64::consts::{FRAC_PI_2, PI};

/// A pose of the page that puts its lower outer corner at, or as near as the rules allow to,
/// the pointer.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grab {
    /// The curl and rotation.
    pub params: CurlParams,
    /// The turn time, for [`along`].
    pub t: Option<f64>,
    /// Where the corner is in that pose (page frame, metres).
    pub corner: DVec3,
    /// Whether the corner is at the pointer (within 1e-9 of the page height); false when the
    /// pointer is out of reach and the pose is the nearest the rules allow.
    pub reached: bool,
}

/// Where the lower outer corner (W, 0) of a page of `size` is at `params` (page frame).
#[must_use]
pub fn corner(size: PageSize, params: CurlParams) -> DVec3 {
    curl::deform(DVec2::new(size.width, 0.0), params)
}

/// Whether `corner` is at `pointer`, within 1e-9 page heights.
fn at(size: PageSize, corner: DVec3, pointer: DVec3) -> bool {
    corner.distance(pointer) <= 1e-9 * size.height
}

/// The instant of `turn` on a page of `size` whose lower outer corner is nearest `pointer`.
///
/// Searches 512 instants, then narrows the nearest down by golden-section search between its
/// neighbours.
#[must_use]
pub fn along(turn: &Turn, size: PageSize, pointer: DVec3) -> Grab {
    let distance = |t: f64| corner(size, turn.params(t, size)).distance_squared(pointer);
    const N: usize = 512;
    let best = (0..=N)
        .map(|k| k as f64 / N as f64)
        .min_by(|a, b| distance(*a).total_cmp(&distance(*b)))
        .expect("instants");
    let (mut lo, mut hi) = ((best - 1.0 / N as f64).max(0.0), (best + 1.0 / N as f64).min(1.0));
    let ratio = 0.5 * (5f64.sqrt() - 1.0);
    for _ in 0..80 {
        let (a, b) = (hi - ratio * (hi - lo), lo + ratio * (hi - lo));
        if distance(a) <= distance(b) {
            hi = b;
        } else {
            lo = a;
        }
    }
    let t = [lo, hi, best]
        .into_iter()
        .min_by(|a, b| distance(*a).total_cmp(&distance(*b)))
        .expect("candidates");
    let params = turn.params(t, size);
    let c = corner(size, params);
    Grab {
        params,
        t: Some(t),
        corner: c,
        reached: at(size, c, pointer),
    }
}

/// The corner's distance from the binding after the curl alone at (θ, Ay).
fn reach(width: f64, theta: f64, apex_y: f64) -> f64 {
    let c = curl::curl(DVec2::new(width, 0.0), theta, apex_y);
    c.x.hypot(c.z)
}

/// The pose whose corner is at `pointer` (page frame), solved for θ, Ay and ρ, or the nearest
/// pose that keeps every rule of a turn when the pointer is out of reach.
///
/// The apex is kept between just below the page (1e-6 page heights) and
/// [`APEX_FARTHEST`] page heights below it, θ at or above the half-turn wrap, and ρ between 0
/// and π less the corner's elevation (so no point goes below the book).
#[must_use]
pub fn free(size: PageSize, pointer: DVec3) -> Grab {
    let (w, h) = (size.width, size.height);
    // The pointer in cylinder coordinates about the binding, kept above the book: one below
    // it is taken to the nearer side, the right-hand pages (0) or the left-hand ones (π).
    let y = pointer.y;
    let angle = pointer.z.atan2(pointer.x);
    let angle = if angle < 0.0 {
        if angle < -FRAC_PI_2 { PI } else { 0.0 }
    } else {
        angle
    };
    let d = pointer.x.hypot(pointer.z);
    let (apex_lo, apex_hi) = (APEX_FARTHEST * h, -1e-6 * h);
    // The apex the corner's distance from it demands; flat (any apex) when the pointer is at
    // the corner's flat reach, W from the binding's foot.
    let apex_y = if y > 0.0 {
        ((d * d + y * y - w * w) / (2.0 * y)).clamp(apex_lo, apex_hi)
    } else {
        apex_lo
    };
    // θ: the corner's distance from the binding falls as θ falls, from W (flat) to its
    // tightest at the half-turn wrap.
    let (mut lo, mut hi) = (curl::half_turn_theta(w, apex_y), FLAT_THETA);
    let theta = if d >= reach(w, hi, apex_y) {
        hi
    } else if d <= reach(w, lo, apex_y) {
        lo
    } else {
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if mid <= lo || mid >= hi {
                break;
            }
            if reach(w, mid, apex_y) > d {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        0.5 * (lo + hi)
    };
    let elevation = curl::corner_elevation(w, theta, apex_y);
    let rotation = (angle - elevation).clamp(0.0, (PI - elevation).max(0.0));
    let params = CurlParams {
        theta,
        apex_y,
        rotation,
    };
    let c = corner(size, params);
    Grab {
        params,
        t: None,
        corner: c,
        reached: at(size, c, pointer),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::page::{Grid, Page};

    fn size() -> PageSize {
        PageSize::default()
    }

    #[test]
    fn the_corner_nears_the_binding_as_the_cone_narrows() {
        // What the bisection in `free` rests on.
        let w = size().width;
        for apex in [-0.01, -0.1, -1.0, -100.0] {
            let lo = curl::half_turn_theta(w, apex);
            let reaches: Vec<f64> = (0..=200)
                .map(|k| reach(w, lo + (FLAT_THETA - lo) * f64::from(k) / 200.0, apex))
                .collect();
            assert!(
                reaches.windows(2).all(|p| p[0] < p[1]),
                "apex {apex}: {reaches:?}"
            );
            assert!((reaches[200] - w).abs() < 1e-12);
        }
    }

    #[test]
    fn every_frame_of_every_built_in_turn_round_trips() {
        let page = Page::new(size(), Grid::default()).unwrap();
        for name in Turn::BUILT_IN {
            let turn = Turn::built_in(name).unwrap();
            for k in 0..=60 {
                let t = f64::from(k) / 60.0;
                let params = turn.params(t, size());
                let c = corner(size(), params);
                // Along the turn: the same instant, the same corner.
                let g = along(&turn, size(), c);
                assert!(
                    g.reached,
                    "{name} t = {t}: along reaches {:?} for {c:?}",
                    g.corner
                );
                assert!((g.t.unwrap() - t).abs() < 1e-6, "{name} t = {t}: {:?}", g.t);
                // Free: a pose with that corner, keeping the rules, and the same pose where
                // the page is curled (a flat page's apex is anywhere).
                let g = free(size(), c);
                assert!(g.reached, "{name} t = {t}: free reaches {:?} for {c:?}", g.corner);
                crate::turn::check_pose(&page, g.params).unwrap_or_else(|e| panic!("{name} t = {t}: {e}"));
                // (Near flat, the apex barely moves the corner: compare poses where it does.)
                if !params.is_flat() && params.theta < FLAT_THETA - 0.01 {
                    let p = g.params;
                    assert!(
                        (p.theta - params.theta).abs() < 1e-7
                            && (p.apex_y - params.apex_y).abs() < 1e-6 * size().height
                            && (p.rotation - params.rotation).abs() < 1e-7,
                        "{name} t = {t}: {p:?} for {params:?}"
                    );
                }
            }
        }
    }

    #[test]
    fn any_pointer_gets_a_pose_that_keeps_the_rules_and_out_of_reach_says_so() {
        let page = Page::new(size(), Grid::default()).unwrap();
        let (w, h) = (size().width, size().height);
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut random = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut refused = 0;
        for _ in 0..1000 {
            // Poses that keep the rules: their corners are within reach.
            let apex_y = -(0.05 + 10.0 * random()) * h;
            let lo = curl::half_turn_theta(w, apex_y);
            let theta = lo + (FLAT_THETA - lo) * (0.02 + 0.98 * random());
            let elevation = curl::corner_elevation(w, theta, apex_y);
            let rotation = (PI - elevation) * random();
            let params = CurlParams {
                theta,
                apex_y,
                rotation,
            };
            let pointer = corner(size(), params);
            let g = free(size(), pointer);
            assert!(
                g.reached,
                "{params:?}: corner {pointer:?}, free gives {:?}",
                g.corner
            );
            crate::turn::check_pose(&page, g.params).unwrap_or_else(|e| panic!("{params:?}: {e}"));
        }
        for _ in 0..1000 {
            // Anywhere in a box past the page's reach, below the book and past its edges too.
            let pointer = DVec3::new(
                (random() * 2.0 - 1.0) * 1.5 * w,
                (random() * 1.5 - 0.25) * h,
                (random() * 1.25 - 0.25) * 1.5 * w,
            );
            let g = free(size(), pointer);
            crate::turn::check_pose(&page, g.params).unwrap_or_else(|e| panic!("{pointer:?}: {e}"));
            assert!(g.params.apex_y < 0.0 && g.params.theta <= FLAT_THETA);
            assert_eq!(g.reached, g.corner.distance(pointer) <= 1e-9 * h);
            if pointer.z < -1e-9 || pointer.length() > w + 1e-9 {
                assert!(!g.reached, "{pointer:?} is out of reach");
            }
            refused += usize::from(!g.reached);
        }
        assert!(refused > 500, "{refused} of the box's 1000 out of reach");
    }

    #[test]
    fn a_pointer_just_below_the_book_takes_the_page_to_the_nearer_side() {
        let w = size().width;
        // At rest on either side, a hair below the book: flat there, not on the other side.
        for (x, rotation) in [(w, 0.0), (-w, PI)] {
            let g = free(size(), DVec3::new(x, 0.0, -1e-17));
            assert!(
                g.params.theta == FLAT_THETA && g.params.rotation == rotation,
                "x = {x}: {:?}",
                g.params
            );
        }
    }
}
