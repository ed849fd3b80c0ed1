//! The cone curl of Hong, Card and Chen, and the rigid rotation about the binding.
//!
//! Everything here is in the *page frame*: x runs away from the binding (0..W), y runs along
//! the binding (0..H), z points up out of the page, and the binding is the y axis. Lengths are
//! in metres, angles in radians. The functions are pure and work in `f64`; they are the exact
//! model that the fast per-frame kernel ([`crate::kernel`]) and the tests are checked against.
//!
//! A cone lies on the page plane and touches it along the binding. Its apex is
//! A = (0, Ay, 0) and its half-angle is θ. A page point P = (Px, Py, 0) maps to T:
//!
//! ```text
//! R  = |AP| = sqrt(Px² + (Py − Ay)²)
//! α  = atan2(Px, Py − Ay)              angle at A between +y and AP
//! r  = R sin θ                         radius of the cone's cross-section through T
//! β  = α / sin θ                       how far round that cross-section P is wrapped
//! Tx = r sin β
//! Ty = R + Ay − r (1 − cos β) sin θ
//! Tz = r (1 − cos β) cos θ
//! ```
//!
//! The code evaluates the same formula in a form that keeps its precision near the flat
//! limit, where `R + Ay` and `1 − cos β` would otherwise cancel:
//! `1 − cos β = 2 sin²(β/2)`, `1 − cos α = Px² / (R (R + Py − Ay))`, and
//! `Ty = Py + R (1 − cos α) − R sin²θ (1 − cos β)`.

use glam::{DVec2, DVec3};
use serde::Serialize;
use std::f64::consts::{FRAC_PI_2, PI};

/// The half-angle of a flat cone: θ = 90° turns the cone into the page plane.
pub const FLAT_THETA: f64 = FRAC_PI_2;

/// The curl and rotation of the page at one instant of a turn.
///
/// See also [`deform`], which applies them to a page point.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct CurlParams {
    /// Cone half-angle θ in radians, in (0, π/2]. π/2 is a flat page.
    pub theta: f64,
    /// The apex's position Ay on the binding, in metres (page frame). Must be negative: the
    /// apex lies below the page's bottom edge. `f64::NEG_INFINITY` is a flat page.
    pub apex_y: f64,
    /// Rotation ρ about the binding in radians: 0 lies on the right-hand side, π on the left.
    pub rotation: f64,
}

impl CurlParams {
    /// A flat page lying on the right-hand side (the start of a turn).
    pub const REST: CurlParams = CurlParams {
        theta: FLAT_THETA,
        apex_y: f64::NEG_INFINITY,
        rotation: 0.0,
    };

    /// True when the curl is the identity: θ = π/2 exactly, or the apex is infinitely far.
    #[inline]
    #[must_use]
    pub fn is_flat(self) -> bool {
        is_flat(self.theta, self.apex_y)
    }
}

#[inline]
fn is_flat(theta: f64, apex_y: f64) -> bool {
    theta == FLAT_THETA || apex_y == f64::NEG_INFINITY
}

/// Maps a page point onto the cone (no rotation).
///
/// `theta` is the half-angle in (0, π/2], `apex_y` the apex position on the binding (negative,
/// or `-inf` for a flat page). The flat limit (θ = π/2 or Ay = −∞) is the identity, computed
/// as such. Points on the binding (`p.x == 0`) stay where they are. Distances from the apex and
/// arc lengths are preserved, so the map is an isometry of the page onto the cone.
///
/// For `apex_y >= 0` the formula is still evaluated (in its atan2 form) but does not describe
/// a valid page turn; [`crate::turn`] refuses such parameters.
///
/// See also [`curl_normal`], [`wrap_angle`], [`deform`].
#[inline]
#[must_use]
pub fn curl(p: DVec2, theta: f64, apex_y: f64) -> DVec3 {
    if is_flat(theta, apex_y) {
        return DVec3::new(p.x, p.y, 0.0);
    }
    let (sin_t, cos_t) = theta.sin_cos();
    let dy = p.y - apex_y;
    let r_apex = p.x.hypot(dy);
    let alpha = p.x.atan2(dy);
    let (s, c) = (0.5 * alpha / sin_t).sin_cos(); // sin(β/2), cos(β/2)
    let one_minus_cos_beta = 2.0 * s * s;
    let one_minus_cos_alpha = if r_apex + dy > 0.0 {
        p.x * p.x / (r_apex * (r_apex + dy))
    } else {
        // P straight below the apex (only possible with the apex inside the page).
        1.0 - alpha.cos()
    };
    DVec3::new(
        r_apex * sin_t * (2.0 * s * c),
        p.y + r_apex * (one_minus_cos_alpha - sin_t * sin_t * one_minus_cos_beta),
        r_apex * sin_t * cos_t * one_minus_cos_beta,
    )
}

/// The unit normal of the front of the page (the side facing +z at rest) after [`curl`].
///
/// The cone is developable, so the normal is constant along each ruling and depends only on
/// β: `n = (−cos θ sin β, sin θ cos θ (1 − cos β), 1 − cos²θ (1 − cos β))`. The back of the
/// page has the opposite normal. A flat page gives +z exactly.
#[inline]
#[must_use]
pub fn curl_normal(p: DVec2, theta: f64, apex_y: f64) -> DVec3 {
    if is_flat(theta, apex_y) {
        return DVec3::Z;
    }
    let (sin_t, cos_t) = theta.sin_cos();
    let beta = wrap_angle(p, theta, apex_y);
    let (s, c) = (0.5 * beta).sin_cos();
    let one_minus_cos_beta = 2.0 * s * s;
    DVec3::new(
        -cos_t * (2.0 * s * c),
        sin_t * cos_t * one_minus_cos_beta,
        1.0 - cos_t * cos_t * one_minus_cos_beta,
    )
}

/// β = α / sin θ: how far (in radians) the point is wrapped round the cone's cross-section.
///
/// β > π means the page has wound past a half turn into a scroll. The flat limit gives α
/// (nothing is wrapped, but the angle about the apex is still well defined) for a finite apex
/// and 0 for an infinitely far one.
#[inline]
#[must_use]
pub fn wrap_angle(p: DVec2, theta: f64, apex_y: f64) -> f64 {
    if apex_y == f64::NEG_INFINITY {
        return 0.0;
    }
    p.x.atan2(p.y - apex_y) / theta.sin()
}

/// Rotates a page-frame point (or normal) rigidly about the binding (the y axis) by `rotation`.
///
/// `x' = x cos ρ − z sin ρ`, `y' = y`, `z' = x sin ρ + z cos ρ`: ρ = 0 leaves the page on the
/// right-hand side, ρ = π lays it face down on the left-hand side.
#[inline]
#[must_use]
pub fn rotate(v: DVec3, rotation: f64) -> DVec3 {
    let (s, c) = rotation.sin_cos();
    DVec3::new(v.x * c - v.z * s, v.y, v.x * s + v.z * c)
}

/// The full deformation of a page point at one instant: [`curl`] then [`rotate`].
#[inline]
#[must_use]
pub fn deform(p: DVec2, params: CurlParams) -> DVec3 {
    rotate(curl(p, params.theta, params.apex_y), params.rotation)
}

/// The front normal at a page point after the full deformation: [`curl_normal`] then
/// [`rotate`].
#[inline]
#[must_use]
pub fn deform_normal(p: DVec2, params: CurlParams) -> DVec3 {
    rotate(curl_normal(p, params.theta, params.apex_y), params.rotation)
}

/// The smallest half-angle θ at which the lower outer corner (W, 0) of a page of `width` is
/// wrapped no more than half way round the cone (β ≤ π) with the apex at `apex_y`:
/// `asin(α / π)`, α being the corner's angle about the apex (capped at π/2).
#[inline]
#[must_use]
pub fn half_turn_theta(width: f64, apex_y: f64) -> f64 {
    (width.atan2(-apex_y) / PI).min(1.0).asin()
}

/// The elevation (radians) of the most-curled page point above the page's own plane, seen
/// from the binding: `atan(cos θ · tan(β_c / 2))`, where β_c is the wrap angle of the lower
/// outer corner (W, 0), the point with the largest β.
///
/// A curled point at elevation φ and rotation ρ sits at angle ρ + φ from the right-hand
/// stack, so the page stays above the book (z ≥ 0) exactly when `ρ + corner_elevation ≤ π`.
/// Returns π/2 or more once β_c reaches π (the page would wind into a scroll).
#[inline]
#[must_use]
pub fn corner_elevation(width: f64, theta: f64, apex_y: f64) -> f64 {
    if is_flat(theta, apex_y) {
        return 0.0;
    }
    let beta = wrap_angle(DVec2::new(width, 0.0), theta, apex_y);
    if beta >= PI {
        return FRAC_PI_2 + (beta - PI);
    }
    (theta.cos() * (0.5 * beta).tan()).atan()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn naive(p: DVec2, theta: f64, apex_y: f64) -> DVec3 {
        let r_apex = (p.x * p.x + (p.y - apex_y).powi(2)).sqrt();
        let alpha = p.x.atan2(p.y - apex_y);
        let r = r_apex * theta.sin();
        let beta = alpha / theta.sin();
        DVec3::new(
            r * beta.sin(),
            r_apex + apex_y - r * (1.0 - beta.cos()) * theta.sin(),
            r * (1.0 - beta.cos()) * theta.cos(),
        )
    }

    #[test]
    fn stable_form_matches_textbook_form() {
        for &(x, y, theta, ay) in &[
            (0.3, 0.7, 0.4, -1.5),
            (0.8, 0.0, 0.2, -0.3),
            (0.1, 1.0, 1.2, -10.0),
            (0.8, 0.2, 0.05, -2.0),
        ] {
            let p = DVec2::new(x, y);
            let a = curl(p, theta, ay);
            let b = naive(p, theta, ay);
            assert!((a - b).length() < 1e-12, "{p} θ={theta} Ay={ay}: {a} vs {b}");
        }
    }

    #[test]
    fn flat_cone_is_identity() {
        let p = DVec2::new(0.37, 0.81);
        assert_eq!(curl(p, FLAT_THETA, -3.0), DVec3::new(0.37, 0.81, 0.0));
        assert_eq!(curl(p, 0.3, f64::NEG_INFINITY), DVec3::new(0.37, 0.81, 0.0));
        assert_eq!(curl_normal(p, FLAT_THETA, -3.0), DVec3::Z);
    }

    #[test]
    fn nearly_flat_cone_is_nearly_identity_without_cancellation() {
        // A far apex and a nearly flat cone: the stable form must give back the page point
        // to near machine precision, not lose digits to R + Ay with R ≈ 1e6.
        let p = DVec2::new(0.2, 0.3);
        let t = curl(p, FLAT_THETA - 1e-9, -1e6);
        assert!((t - DVec3::new(0.2, 0.3, 0.0)).length() < 1e-15, "{t}");
    }

    #[test]
    fn binding_edge_stays_put() {
        for y in [0.0, 0.25, 1.0] {
            let p = DVec2::new(0.0, y);
            assert_eq!(curl(p, 0.3, -2.0), DVec3::new(0.0, y, 0.0));
            let r = deform(
                p,
                CurlParams {
                    theta: 0.3,
                    apex_y: -2.0,
                    rotation: 2.0,
                },
            );
            assert!((r - DVec3::new(0.0, y, 0.0)).length() < 1e-15);
        }
    }

    #[test]
    fn distance_to_apex_is_preserved() {
        let apex = DVec3::new(0.0, -1.2, 0.0);
        for &(x, y) in &[(0.1, 0.1), (0.8, 0.0), (0.5, 1.0)] {
            let p = DVec2::new(x, y);
            let t = curl(p, 0.35, -1.2);
            let rest = (DVec3::new(x, y, 0.0) - apex).length();
            assert!(((t - apex).length() - rest).abs() < 1e-14);
        }
    }

    #[test]
    fn normal_is_unit_and_matches_finite_differences() {
        let (theta, ay) = (0.4, -0.9);
        let p = DVec2::new(0.55, 0.3);
        let h = 1e-6;
        let du = curl(p + DVec2::X * h, theta, ay) - curl(p - DVec2::X * h, theta, ay);
        let dv = curl(p + DVec2::Y * h, theta, ay) - curl(p - DVec2::Y * h, theta, ay);
        let fd = du.cross(dv).normalize();
        let n = curl_normal(p, theta, ay);
        assert!((n.length() - 1.0).abs() < 1e-14);
        assert!((n - fd).length() < 1e-8, "{n} vs {fd}");
    }

    #[test]
    fn corner_elevation_bounds_every_point() {
        let (w, h, theta, ay) = (0.6, 1.0, 0.3, -0.8);
        let phi = corner_elevation(w, theta, ay);
        for i in 0..=10 {
            for j in 0..=10 {
                let t = curl(DVec2::new(w * i as f64 / 10.0, h * j as f64 / 10.0), theta, ay);
                assert!(t.z.atan2(t.x) <= phi + 1e-12);
            }
        }
        let corner = curl(DVec2::new(w, 0.0), theta, ay);
        assert!((corner.z.atan2(corner.x) - phi).abs() < 1e-12);
    }

    #[test]
    fn rotation_by_pi_lays_the_page_face_down_on_the_left() {
        let v = rotate(DVec3::new(0.5, 0.2, 0.0), PI);
        assert!((v - DVec3::new(-0.5, 0.2, 0.0)).length() < 1e-15);
        let n = rotate(DVec3::Z, PI);
        assert!((n - DVec3::NEG_Z).length() < 1e-15);
    }
}
