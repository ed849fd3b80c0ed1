//! The per-frame curl kernel: the model of [`crate::curl`] specialised to one instant and
//! evaluated in `f32` over many page points.
//!
//! [`FrameKernel`] takes the trigonometry of θ and ρ out of the per-vertex work (computed once
//! in `f64`), leaving one `atan2`, one `sin_cos` and one `hypot` per vertex. It is the
//! reference implementation for faster kernels and the fallback where they are unavailable.

use crate::curl::CurlParams;
use glam::{Vec2, Vec3};

/// One instant of a turn, ready to deform page points.
#[derive(Clone, Copy, Debug)]
pub struct FrameKernel {
    flat: bool,
    sin_t: f32,
    cos_t: f32,
    half_inv_sin_t: f32,
    apex_y: f32,
    sin_r: f32,
    cos_r: f32,
}

impl FrameKernel {
    /// Precomputes what the per-vertex work needs from `params`.
    #[must_use]
    pub fn new(params: CurlParams) -> FrameKernel {
        let (sin_t, cos_t) = params.theta.sin_cos();
        let (sin_r, cos_r) = params.rotation.sin_cos();
        FrameKernel {
            flat: params.is_flat(),
            sin_t: sin_t as f32,
            cos_t: cos_t as f32,
            half_inv_sin_t: (0.5 / sin_t) as f32,
            apex_y: params.apex_y as f32,
            sin_r: sin_r as f32,
            cos_r: cos_r as f32,
        }
    }

    /// Rotates a page-frame vector about the binding by this instant's ρ.
    #[inline]
    #[must_use]
    pub fn rotate(&self, v: Vec3) -> Vec3 {
        Vec3::new(
            v.x * self.cos_r - v.z * self.sin_r,
            v.y,
            v.x * self.sin_r + v.z * self.cos_r,
        )
    }

    /// The deformed position and front normal of page point `p` (page frame, metres).
    #[inline]
    #[must_use]
    pub fn deform(&self, p: Vec2) -> (Vec3, Vec3) {
        if self.flat {
            return (self.rotate(p.extend(0.0)), self.rotate(Vec3::Z));
        }
        let dy = p.y - self.apex_y;
        let r_apex = p.x.hypot(dy);
        let alpha = p.x.atan2(dy);
        let (s, c) = (alpha * self.half_inv_sin_t).sin_cos(); // sin(β/2), cos(β/2)
        let sin_beta = 2.0 * s * c;
        let one_minus_cos_beta = 2.0 * s * s;
        // 1 − cos α without cancellation; dy > 0 because the apex is below the page.
        let one_minus_cos_alpha = p.x * p.x / (r_apex * (r_apex + dy));
        let position = Vec3::new(
            r_apex * self.sin_t * sin_beta,
            p.y + r_apex * (one_minus_cos_alpha - self.sin_t * self.sin_t * one_minus_cos_beta),
            r_apex * self.sin_t * self.cos_t * one_minus_cos_beta,
        );
        let normal = Vec3::new(
            -self.cos_t * sin_beta,
            self.sin_t * self.cos_t * one_minus_cos_beta,
            1.0 - self.cos_t * self.cos_t * one_minus_cos_beta,
        );
        (self.rotate(position), self.rotate(normal))
    }

    /// Deforms every point of `points` into `positions` and `normals` (same lengths).
    ///
    /// # Panics
    /// If the three slices differ in length.
    pub fn deform_all(&self, points: &[Vec2], positions: &mut [Vec3], normals: &mut [Vec3]) {
        assert!(points.len() == positions.len() && points.len() == normals.len());
        for ((p, pos), nrm) in points.iter().zip(positions).zip(normals) {
            (*pos, *nrm) = self.deform(*p);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::curl;
    use glam::DVec2;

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
}
