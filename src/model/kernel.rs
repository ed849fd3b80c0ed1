//! The per-frame curl kernel: the model of [`crate::curl`] specialised to one instant and
//! evaluated in `f32` over many page points.
//!
//! [`FrameKernel`] takes the trigonometry of θ and ρ out of the per-vertex work (computed once
//! in `f64`), leaving one `atan2`, one `sin_cos` and one square root per vertex. It has two
//! paths:
//!
//! - [`FrameKernel::deform`] / [`FrameKernel::deform_all_reference`]: the plain per-vertex loop
//!   with the standard library's `atan2` and `sin_cos`. The reference implementation.
//! - [`FrameKernel::deform_all`]: the fast path. The same formula with `atan2` and `sin_cos`
//!   replaced by polynomials (accurate to about an ulp, see [`fast`]) written as branch-free
//!   lane code that the compiler vectorises: SSE2 or NEON everywhere, and AVX2 or AVX-512 on
//!   x86-64 machines that have them (detected at run time, so the binary runs on any x86-64;
//!   see [`Isa`]). It uses only correctly rounded IEEE operations (no fused multiply-add, no
//!   approximate reciprocals), so every instruction set gives bit-identical results, and so
//!   does the scalar tail of each loop: a vertex's output never depends on where it sits in a
//!   buffer, on the CPU, or on how work is split between threads.
//!
//! The path is chosen once per process ([`Isa::active`]): the fastest this CPU has, or the one
//! the environment variable [`KERNEL_VAR`] (`PAGECURL_KERNEL`) names.

use crate::curl::CurlParams;
use glam::{Vec2, Vec3};
use std::sync::OnceLock;

/// The environment variable that chooses the fast path's instruction set: `portable`, `avx2`
/// or `avx512`; `auto`, empty or unset for the fastest this CPU has. The outputs are the same
/// whichever is chosen; only the speed differs. See [`Isa::active`].
pub const KERNEL_VAR: &str = "PAGECURL_KERNEL";

/// The instruction sets of the fast path (see [`Isa::active`] and
/// [`FrameKernel::deform_all_on`]). More may come (wider vectors, other architectures).
#[non_exhaustive]
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Isa {
    /// What the build targets (SSE2 on x86-64, NEON on aarch64): runs on every CPU.
    Portable,
    /// x86-64 AVX2, eight lanes.
    Avx2,
    /// x86-64 AVX-512F, sixteen lanes.
    Avx512,
}

impl Isa {
    /// Every path, slowest first.
    pub const ALL: [Isa; 3] = [Isa::Portable, Isa::Avx2, Isa::Avx512];

    /// The path's name, as [`KERNEL_VAR`] spells it: `portable`, `avx2` or `avx512`.
    #[must_use]
    pub const fn name(self) -> &'static str {
        match self {
            Isa::Portable => "portable",
            Isa::Avx2 => "avx2",
            Isa::Avx512 => "avx512",
        }
    }

    /// Whether this CPU can run the path. The portable path always can. (The standard
    /// library detects the CPU's features once and caches them.)
    #[must_use]
    pub fn available(self) -> bool {
        match self {
            Isa::Portable => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => std::arch::is_x86_feature_detected!("avx2"),
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The fastest path this CPU can run.
    #[must_use]
    pub fn fastest() -> Isa {
        fastest_of(Isa::available)
    }

    /// The path [`FrameKernel::deform_all`] takes in this process, decided on first use and
    /// kept: the one [`KERNEL_VAR`] names, or the fastest this CPU has when it names none.
    ///
    /// A value that cannot be honoured does not stop the library (the fast path has no error
    /// to return): a path this CPU lacks gives the fastest one below it, and an unknown name
    /// the fastest of all. [`requested`] says so, for a program that would rather refuse the
    /// value, as the `pagecurl` command does.
    #[must_use]
    pub fn active() -> Isa {
        static ACTIVE: OnceLock<Isa> = OnceLock::new();
        *ACTIVE.get_or_init(|| requested().unwrap_or_else(|e| e.fallback()))
    }
}

impl std::fmt::Display for Isa {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// Why the value of [`KERNEL_VAR`] cannot be honoured.
#[non_exhaustive]
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum KernelChoiceError {
    /// The variable names no path.
    #[error("{KERNEL_VAR}={value:?} names no kernel path: give auto, portable, avx2 or avx512")]
    Unknown {
        /// The variable's value.
        value: String,
        /// The path taken instead: the fastest this CPU has.
        fallback: Isa,
    },
    /// The variable names a path this CPU (or this architecture) cannot run.
    #[error(
        "{KERNEL_VAR}={isa}: this CPU cannot run the {isa} kernel path (the fastest it can run is {fallback})"
    )]
    Unavailable {
        /// The path asked for.
        isa: Isa,
        /// The path taken instead: the fastest this CPU has below the one asked for.
        fallback: Isa,
    },
}

impl KernelChoiceError {
    /// The path the library takes instead (see [`Isa::active`]).
    #[must_use]
    pub fn fallback(&self) -> Isa {
        match self {
            KernelChoiceError::Unknown { fallback, .. } | KernelChoiceError::Unavailable { fallback, .. } => {
                *fallback
            }
        }
    }
}

/// The path [`KERNEL_VAR`] asks for, checked against this CPU: the fastest this CPU has when
/// the variable is unset, empty or `auto` (names are taken in any case, spaces around them
/// ignored). Reads the variable anew at each call, while the kernel keeps the answer of its
/// first use ([`Isa::active`]).
///
/// # Errors
/// If the variable names no path, or one this CPU cannot run.
pub fn requested() -> Result<Isa, KernelChoiceError> {
    let value = std::env::var_os(KERNEL_VAR).map(|v| v.to_string_lossy().into_owned());
    choose(value.as_deref(), Isa::available)
}

/// [`requested`] for a given value of the variable on a CPU that can run the paths for which
/// `available` holds.
fn choose(value: Option<&str>, available: impl Fn(Isa) -> bool + Copy) -> Result<Isa, KernelChoiceError> {
    let value = value.unwrap_or("").trim();
    if value.is_empty() || value.eq_ignore_ascii_case("auto") {
        return Ok(fastest_of(available));
    }
    let Some(isa) = Isa::ALL
        .into_iter()
        .find(|isa| value.eq_ignore_ascii_case(isa.name()))
    else {
        return Err(KernelChoiceError::Unknown {
            value: value.to_owned(),
            fallback: fastest_of(available),
        });
    };
    if available(isa) {
        Ok(isa)
    } else {
        Err(KernelChoiceError::Unavailable {
            isa,
            fallback: fastest_of(|other| other < isa && available(other)),
        })
    }
}

/// The fastest path for which `available` holds; the portable path runs everywhere.
fn fastest_of(available: impl Fn(Isa) -> bool) -> Isa {
    Isa::ALL
        .into_iter()
        .rev()
        .find(|isa| *isa == Isa::Portable || available(*isa))
        .unwrap_or(Isa::Portable)
}

/// Points per block of the fast path.
const BLOCK: usize = 64;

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
    folded: Folded,
}

/// The fast path's constants: the curl's and the rotation's factors multiplied together once
/// per frame, so that each vertex needs fewer operations. With σ = sin θ, κ = cos θ and
/// u = sin(β/2)·cos(β/2), v = sin²(β/2) (so sin β = 2u, 1 − cos β = 2v):
///
/// ```text
/// x' = R (2σ cos ρ · u − 2σκ sin ρ · v)       nx' = −2κ cos ρ · u + 2κ² sin ρ · v − sin ρ
/// y' = Py + R (1 − cos α − 2σ² · v)           ny' = 2σκ · v
/// z' = R (2σ sin ρ · u + 2σκ cos ρ · v)       nz' = −2κ sin ρ · u − 2κ² cos ρ · v + cos ρ
/// ```
#[derive(Clone, Copy, Debug)]
struct Folded {
    xu: f32,
    xv: f32,
    yv: f32,
    zu: f32,
    zv: f32,
    nxu: f32,
    nxv: f32,
    nyv: f32,
    nzu: f32,
    nzv: f32,
}

impl FrameKernel {
    /// Precomputes what the per-vertex work needs from `params`.
    #[must_use]
    pub fn new(params: CurlParams) -> FrameKernel {
        let (sin_t, cos_t) = params.theta.sin_cos();
        let (sin_r, cos_r) = params.rotation.sin_cos();
        let (st, ct) = (2.0 * sin_t, 2.0 * cos_t);
        let folded = Folded {
            xu: (st * cos_r) as f32,
            xv: (-st * cos_t * sin_r) as f32,
            yv: (-st * sin_t) as f32,
            zu: (st * sin_r) as f32,
            zv: (st * cos_t * cos_r) as f32,
            nxu: (-ct * cos_r) as f32,
            nxv: (ct * cos_t * sin_r) as f32,
            nyv: (st * cos_t) as f32,
            nzu: (-ct * sin_r) as f32,
            nzv: (-ct * cos_t * cos_r) as f32,
        };
        FrameKernel {
            flat: params.is_flat(),
            sin_t: sin_t as f32,
            cos_t: cos_t as f32,
            half_inv_sin_t: (0.5 / sin_t) as f32,
            apex_y: params.apex_y as f32,
            sin_r: sin_r as f32,
            cos_r: cos_r as f32,
            folded,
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
        let r_apex = (p.x * p.x + dy * dy).sqrt();
        let alpha = p.x.atan2(dy);
        let (s, c) = (alpha * self.half_inv_sin_t).sin_cos(); // sin(β/2), cos(β/2)
        self.finish(p, dy, r_apex, s, c)
    }

    /// The formula's last step, shared by both paths: position and normal from the distance to
    /// the apex and sin(β/2), cos(β/2).
    #[inline(always)]
    fn finish(&self, p: Vec2, dy: f32, r_apex: f32, s: f32, c: f32) -> (Vec3, Vec3) {
        let sin_beta = 2.0 * s * c;
        let one_minus_cos_beta = 2.0 * s * s;
        // 1 − cos α without cancellation. The denominator vanishes only straight below an apex
        // inside the page (α = π), where 1 − cos α = 2.
        let denominator = r_apex * (r_apex + dy);
        let one_minus_cos_alpha = if denominator > 0.0 {
            p.x * p.x / denominator
        } else {
            2.0
        };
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

    /// [`FrameKernel::deform`] through the fast polynomial `atan2` and `sin_cos`, for a block
    /// of [`BLOCK`] points.
    ///
    /// The work goes stage by stage over the whole block (all angles, then all sines and
    /// cosines, then the rest) rather than point by point: each stage vectorises, and the
    /// block's vectors are independent chains the CPU can run side by side. One point through
    /// all stages is a long chain of dependent operations, which would leave the CPU waiting.
    #[inline(always)]
    fn deform_block(&self, points: &[Vec2; BLOCK], positions: &mut [Vec3], normals: &mut [Vec3]) {
        let mut dy = [0.0f32; BLOCK];
        let mut half_beta = [0.0f32; BLOCK];
        for i in 0..BLOCK {
            dy[i] = points[i].y - self.apex_y;
            half_beta[i] = fast::atan2(points[i].x, dy[i]) * self.half_inv_sin_t;
        }
        let (mut s, mut c) = ([0.0f32; BLOCK], [0.0f32; BLOCK]);
        for i in 0..BLOCK {
            (s[i], c[i]) = fast::sin_cos(half_beta[i]);
        }
        let f = self.folded;
        for i in 0..BLOCK {
            let (p, dy) = (points[i], dy[i]);
            let r_apex = (p.x * p.x + dy * dy).sqrt();
            let denominator = r_apex * (r_apex + dy);
            let one_minus_cos_alpha = if denominator > 0.0 {
                p.x * p.x / denominator
            } else {
                2.0
            };
            let (u, v) = (s[i] * c[i], s[i] * s[i]);
            positions[i] = Vec3::new(
                r_apex * (f.xu * u + f.xv * v),
                p.y + r_apex * (one_minus_cos_alpha + f.yv * v),
                r_apex * (f.zu * u + f.zv * v),
            );
            normals[i] = Vec3::new(
                f.nxu * u + f.nxv * v - self.sin_r,
                f.nyv * v,
                f.nzu * u + f.nzv * v + self.cos_r,
            );
        }
    }

    /// Deforms every point of `points` into `positions` and `normals` with the plain
    /// per-vertex loop of [`FrameKernel::deform`]: the reference for [`FrameKernel::deform_all`].
    ///
    /// # Panics
    /// If the three slices differ in length.
    pub fn deform_all_reference(&self, points: &[Vec2], positions: &mut [Vec3], normals: &mut [Vec3]) {
        assert!(points.len() == positions.len() && points.len() == normals.len());
        for ((p, pos), nrm) in points.iter().zip(positions).zip(normals) {
            (*pos, *nrm) = self.deform(*p);
        }
    }

    /// Deforms every point of `points` into `positions` and `normals` (same lengths), on the
    /// fast path: within a few `f32` ulps of [`FrameKernel::deform_all_reference`] (the test
    /// suite bounds it), and bit-identical on every CPU.
    ///
    /// # Panics
    /// If the three slices differ in length.
    pub fn deform_all(&self, points: &[Vec2], positions: &mut [Vec3], normals: &mut [Vec3]) {
        self.deform_all_on(Isa::active(), points, positions, normals);
    }

    /// [`FrameKernel::deform_all`] on a chosen instruction set, whatever [`Isa::active`] says:
    /// for tests and benchmarks that compare the paths. Returns false (and does nothing) if
    /// this CPU cannot run it.
    ///
    /// # Panics
    /// If the three slices differ in length.
    pub fn deform_all_on(
        &self,
        isa: Isa,
        points: &[Vec2],
        positions: &mut [Vec3],
        normals: &mut [Vec3],
    ) -> bool {
        assert!(points.len() == positions.len() && points.len() == normals.len());
        if !isa.available() {
            return false;
        }
        if self.flat {
            let normal = self.rotate(Vec3::Z);
            for ((p, pos), nrm) in points.iter().zip(positions).zip(normals) {
                (*pos, *nrm) = (self.rotate(p.extend(0.0)), normal);
            }
        } else {
            self.dispatch(isa, points, positions, normals);
        }
        true
    }

    /// The one place that enters the instruction-set copies of the fast loop. A path this
    /// CPU cannot run takes the portable loop (callers have checked already, so that is only
    /// a guard).
    #[inline]
    fn dispatch(&self, isa: Isa, points: &[Vec2], positions: &mut [Vec3], normals: &mut [Vec3]) {
        match isa {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: the guard checks that this CPU has AVX2.
            Isa::Avx2 if isa.available() => unsafe { self.deform_all_avx2(points, positions, normals) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: the guard checks that this CPU has AVX-512F.
            Isa::Avx512 if isa.available() => unsafe { self.deform_all_avx512(points, positions, normals) },
            _ => self.deform_all_lanes(points, positions, normals),
        }
    }

    /// The fast loop, written for the compiler to vectorise with whatever the build targets.
    #[inline(always)]
    fn deform_all_lanes(&self, points: &[Vec2], positions: &mut [Vec3], normals: &mut [Vec3]) {
        let blocks = points.len() / BLOCK;
        let whole = blocks * BLOCK;
        for ((p, pos), nrm) in points[..whole]
            .chunks_exact(BLOCK)
            .zip(positions[..whole].chunks_exact_mut(BLOCK))
            .zip(normals[..whole].chunks_exact_mut(BLOCK))
        {
            self.deform_block(p.try_into().expect("a whole block"), pos, nrm);
        }
        // The tail goes through the same block code, padded, so that its results are the
        // same as if it had sat inside a block.
        let tail = points.len() - whole;
        if tail > 0 {
            let mut block = [Vec2::ZERO; BLOCK];
            block[..tail].copy_from_slice(&points[whole..]);
            let (mut pos, mut nrm) = ([Vec3::ZERO; BLOCK], [Vec3::ZERO; BLOCK]);
            self.deform_block(&block, &mut pos, &mut nrm);
            positions[whole..].copy_from_slice(&pos[..tail]);
            normals[whole..].copy_from_slice(&nrm[..tail]);
        }
    }

    /// [`FrameKernel::deform_all_lanes`] compiled for AVX2 (eight lanes). AVX2 implies no FMA
    /// here: the compiler does not fuse separate multiplies and adds, so results match the
    /// other paths bit for bit.
    ///
    /// # Safety
    /// The CPU must support AVX2.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2")]
    unsafe fn deform_all_avx2(&self, points: &[Vec2], positions: &mut [Vec3], normals: &mut [Vec3]) {
        self.deform_all_lanes(points, positions, normals);
    }

    /// [`FrameKernel::deform_all_lanes`] compiled for AVX-512 (sixteen lanes); as with AVX2, no
    /// fused multiply-add.
    ///
    /// # Safety
    /// The CPU must support AVX-512F.
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f")]
    unsafe fn deform_all_avx512(&self, points: &[Vec2], positions: &mut [Vec3], normals: &mut [Vec3]) {
        self.deform_all_lanes(points, positions, normals);
    }
}

/// `atan2` and `sin_cos` as branch-free polynomials in `f32`, for the vectorised kernel.
///
/// The coefficients were fitted here by Chebyshev interpolation (in float64) on the reduced
/// ranges, at the lowest degrees that keep the curl within its accuracy budget: evaluated in
/// `f32` they are accurate to 5e-8 (atan on [0, tan π/8]), 5e-8 and 8e-8 (sin and cos on
/// [−π/4, π/4]), under an ulp of the results; the tests bound atan2 at 3 ulps and sin_cos at
/// 1e-7. Only +, −, ×, ÷, comparisons, selects and bit operations are used, so the compiler
/// turns a loop of calls into SIMD code and the results are the same on every instruction
/// set.
pub mod fast {
    use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};

    /// tan(π/8): above it, atan is taken about π/4 instead of 0.
    const TAN_PI_8: f32 = 0.414_213_57;
    /// atan(z) = z + z³ P(z²) on |z| ≤ tan(π/8).
    const ATAN: [f32; 4] = [-0.333_332_87, 0.199_912_38, -0.140_241_43, 0.085_204_92];
    /// sin(r) = r + r³ S(r²) on |r| ≤ π/4.
    const SIN: [f32; 3] = [-0.166_666_64, 0.008_332_748, -0.000_195_878_9];
    /// cos(r) = 1 − r²/2 + r⁴ C(r²) on |r| ≤ π/4.
    const COS: [f32; 3] = [0.041_666_664, -0.001_388_830_2, 2.454_794_2e-5];
    /// π/2 in three parts for range reduction (Cody and Waite): the first two have 8 and 12
    /// significant bits, so n·A and n·B are exact for |n| < 4096.
    const PIO2_A: f32 = 1.570_312_5;
    const PIO2_B: f32 = 4.838_705e-4;
    const PIO2_C: f32 = -4.371_139e-8;
    /// 1.5·2²³: added to a float of magnitude below 2²², rounds it to the nearest integer.
    const ROUND_MAGIC: f32 = 12_582_912.0;

    /// Evaluates c₀ + c₁u + c₂u² + … by Horner's rule.
    #[inline(always)]
    fn horner<const N: usize>(c: &[f32; N], u: f32) -> f32 {
        let mut acc = c[N - 1];
        for k in (0..N - 1).rev() {
            acc = acc * u + c[k];
        }
        acc
    }

    /// The angle of (x, y) from the +x axis, in (−π, π], as `f32::atan2(y, x)`.
    #[inline(always)]
    #[must_use]
    pub fn atan2(y: f32, x: f32) -> f32 {
        let (ax, ay) = (x.abs(), y.abs());
        // Selects rather than f32::max/min, whose NaN rules cost extra instructions.
        let (hi, lo) = if ax > ay { (ax, ay) } else { (ay, ax) };
        // Reduce to a ratio in [0, 1], then to [−tan π/8, tan π/8] about 0 or π/4; one division.
        let about_quarter = lo > TAN_PI_8 * hi;
        let num = if about_quarter { lo - hi } else { lo };
        let den = if about_quarter { lo + hi } else { hi };
        // den is 0 only at the origin, where num is 0 too and atan2 gives 0.
        let z = num / if den > 0.0 { den } else { 1.0 };
        let z2 = z * z;
        let mut r = z + z * z2 * horner(&ATAN, z2);
        if about_quarter {
            r += FRAC_PI_4;
        }
        if ay > ax {
            r = FRAC_PI_2 - r;
        }
        if x < 0.0 {
            r = PI - r;
        }
        r.copysign(y)
    }

    /// (sin v, cos v), as `f32::sin_cos`, for |v| up to 6000 (beyond, the range reduction
    /// loses accuracy; the curl needs |v| ≤ π/2).
    #[inline(always)]
    #[must_use]
    pub fn sin_cos(v: f32) -> (f32, f32) {
        // v = n·π/2 + r with |r| ≤ π/4. Adding 1.5·2²³ rounds to an integer in float
        // arithmetic (no float → int conversion, which does not vectorise well), and leaves n
        // in the low bits of the sum, so n mod 4 is a bit mask away.
        let shifted = v * std::f32::consts::FRAC_2_PI + ROUND_MAGIC;
        let nf = shifted - ROUND_MAGIC;
        let q = shifted.to_bits() & 3;
        let r = ((v - nf * PIO2_A) - nf * PIO2_B) - nf * PIO2_C;
        let r2 = r * r;
        let s = r + r * r2 * horner(&SIN, r2);
        let c = 1.0 - 0.5 * r2 + r2 * r2 * horner(&COS, r2);
        // Quadrant n mod 4: (s, c), (c, −s), (−s, −c), (−c, s).
        let (a, b) = if q & 1 == 1 { (c, s) } else { (s, c) };
        let sin = if q & 2 == 2 { -a } else { a };
        let cos = if (q + 1) & 2 == 2 { -b } else { b };
        (sin, cos)
    }
}

#[cfg(test)]
mod tests;
