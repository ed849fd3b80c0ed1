// The cone curl of a page turn (Hong, Card and Chen), its rotation about the binding and its
// placement in glTF coordinates: pagecurl's CPU kernel (src/model/kernel.rs) as a shader library.
//
// Every function takes a page point in metres, page frame (x away from the binding, 0..W;
// y along it, 0..H), and curl = (theta, apex_y, rotation): the cone's half-angle θ (radians,
// π/2 is flat), its apex Ay on the binding (metres, below the page: negative) and the
// rotation ρ about the binding (radians, 0 on the right-hand side, π on the left). They
// return what a pagecurl export holds for that vertex and instant, before any node transform.
//
// The formula is the kernel's stable form (no cancellation near the flat limit), the flat
// page (θ = π/2, or an apex at −∞) is the identity exactly, the normals are analytic, and
// sine, cosine and arctangent are pagecurl's own range-reduced polynomials (the kernel's
// coefficients): GPUs' built-in ones are too coarse for the page to match the exported
// frames (SwiftShader's sin and cos are off by up to 2e-4).

// The placement, baked in by `pagecurl shader` from --thickness, --direction and
// --orientation (the values below are the defaults: 0.1 mm, ltr, flat).
const PAGECURL_HALF_THICKNESS: f32 = 0.00005;
const PAGECURL_MIRROR_X: f32 = 1.0;
const PAGECURL_UPRIGHT: bool = false;

// θ at or above π/2 (rounded to f32) is a flat page.
const PAGECURL_FLAT_THETA: f32 = 1.5707963267948966;
// An apex below this is infinitely far: a flat page too.
const PAGECURL_FAR_APEX: f32 = -3.0e38;

// tan(π/8): above it, atan is taken about π/4 instead of 0.
const PAGECURL_TAN_EIGHTH_PI: f32 = 0.41421357;
const PAGECURL_QUARTER_PI: f32 = 0.7853981633974483;
const PAGECURL_HALF_PI: f32 = 1.5707963267948966;
const PAGECURL_PI: f32 = 3.141592653589793;
const PAGECURL_TWO_OVER_PI: f32 = 0.6366197723675814;
// π/2 in three parts for range reduction (Cody and Waite): n·A and n·B are exact for
// |n| < 4096.
const PAGECURL_PIO2_A: f32 = 1.5703125;
const PAGECURL_PIO2_B: f32 = 4.838705e-4;
const PAGECURL_PIO2_C: f32 = -4.371139e-8;

// atan(z) = z + z³ P(z²) on |z| ≤ tan(π/8).
fn pagecurl_atan_poly(zz: f32) -> f32 {
    return ((0.08520492 * zz - 0.14024143) * zz + 0.19991238) * zz - 0.33333287;
}

// sin(r) = r + r³ S(r²) on |r| ≤ π/4.
fn pagecurl_sin_poly(rr: f32) -> f32 {
    return (-0.0001958789 * rr + 0.008332748) * rr - 0.16666664;
}

// cos(r) = 1 − r²/2 + r⁴ C(r²) on |r| ≤ π/4.
fn pagecurl_cos_poly(rr: f32) -> f32 {
    return (2.4547942e-5 * rr - 0.0013888302) * rr + 0.041666664;
}

// The angle of (x, y) from the +x axis, in [−π, π], as atan2(y, x).
fn pagecurl_atan(y: f32, x: f32) -> f32 {
    let ax = abs(x);
    let ay = abs(y);
    let hi = select(ay, ax, ax > ay);
    let lo = select(ax, ay, ax > ay);
    // A ratio in [0, 1], then in [−tan π/8, tan π/8] about 0 or π/4; one division.
    let about_quarter = lo > PAGECURL_TAN_EIGHTH_PI * hi;
    let num = select(lo, lo - hi, about_quarter);
    let den = select(hi, lo + hi, about_quarter);
    // den is 0 only at the origin, where num is 0 too and the angle is 0.
    let z = num / select(1.0, den, den > 0.0);
    let zz = z * z;
    var r = z + z * zz * pagecurl_atan_poly(zz);
    r = select(r, r + PAGECURL_QUARTER_PI, about_quarter);
    r = select(r, PAGECURL_HALF_PI - r, ay > ax);
    r = select(r, PAGECURL_PI - r, x < 0.0);
    return select(r, -r, y < 0.0);
}

// (sin v, cos v), for |v| up to 6000.
fn pagecurl_sin_cos(v: f32) -> vec2<f32> {
    // v = n·π/2 + r with |r| ≤ π/4.
    let n = round(v * PAGECURL_TWO_OVER_PI);
    let q = i32(n) & 3;
    let r = ((v - n * PAGECURL_PIO2_A) - n * PAGECURL_PIO2_B) - n * PAGECURL_PIO2_C;
    let rr = r * r;
    let s = r + r * rr * pagecurl_sin_poly(rr);
    let c = 1.0 - 0.5 * rr + rr * rr * pagecurl_cos_poly(rr);
    // Quadrant n mod 4: (s, c), (c, −s), (−s, −c), (−c, s).
    let odd = (q & 1) == 1;
    let a = select(s, c, odd);
    let b = select(c, s, odd);
    return vec2<f32>(select(a, -a, (q & 2) == 2), select(b, -b, ((q + 1) & 2) == 2));
}

// A page point and the front's normal after the curl and the rotation, in the page frame.
struct PagecurlSurface {
    position: vec3<f32>,
    normal: vec3<f32>,
}

// The page's mid-surface at page_xy: the curl, then the rotation about the binding.
fn pagecurl_surface(page_xy: vec2<f32>, curl: vec3<f32>) -> PagecurlSurface {
    var position = vec3<f32>(page_xy, 0.0);
    var normal = vec3<f32>(0.0, 0.0, 1.0);
    if curl.x < PAGECURL_FLAT_THETA && curl.y > PAGECURL_FAR_APEX {
        let theta = pagecurl_sin_cos(curl.x);
        let sin_t = theta.x;
        let cos_t = theta.y;
        let dy = page_xy.y - curl.y;
        let r_apex = sqrt(page_xy.x * page_xy.x + dy * dy);
        let alpha = pagecurl_atan(page_xy.x, dy);
        // sin(β/2), cos(β/2), β = α / sin θ.
        let half_beta = pagecurl_sin_cos(alpha * (0.5 / sin_t));
        let s = half_beta.x;
        let c = half_beta.y;
        let sin_beta = 2.0 * s * c;
        let one_minus_cos_beta = 2.0 * s * s;
        // 1 − cos α without cancellation. The denominator vanishes only straight below an
        // apex inside the page (α = π), where 1 − cos α = 2.
        let denominator = r_apex * (r_apex + dy);
        let one_minus_cos_alpha = select(2.0, page_xy.x * page_xy.x / denominator, denominator > 0.0);
        position = vec3<f32>(
            r_apex * sin_t * sin_beta,
            page_xy.y + r_apex * (one_minus_cos_alpha - sin_t * sin_t * one_minus_cos_beta),
            r_apex * sin_t * cos_t * one_minus_cos_beta,
        );
        normal = vec3<f32>(
            -cos_t * sin_beta,
            sin_t * cos_t * one_minus_cos_beta,
            1.0 - cos_t * cos_t * one_minus_cos_beta,
        );
    }
    let rho = pagecurl_sin_cos(curl.z);
    let sin_r = rho.x;
    let cos_r = rho.y;
    return PagecurlSurface(
        vec3<f32>(position.x * cos_r - position.z * sin_r, position.y, position.x * sin_r + position.z * cos_r),
        vec3<f32>(normal.x * cos_r - normal.z * sin_r, normal.y, normal.x * sin_r + normal.z * cos_r),
    );
}

// One face of a page with thickness: the mid-surface lifted by h/2 above the book (so the
// page rests on it at both ends) and offset by h/2 along the side's normal (side = 1 for the
// front, −1 for the back); in the page frame.
fn pagecurl_face(surface: PagecurlSurface, side: f32) -> vec3<f32> {
    let lifted = surface.position + vec3<f32>(0.0, 0.0, PAGECURL_HALF_THICKNESS);
    return lifted + PAGECURL_HALF_THICKNESS * (side * surface.normal);
}

// A page-frame point or vector in glTF coordinates: mirrored across the binding for a
// right-to-left book, then placed flat (page (x, y, z) → (x, z, −y)) or upright.
fn pagecurl_place(v: vec3<f32>) -> vec3<f32> {
    let m = vec3<f32>(v.x * PAGECURL_MIRROR_X, v.y, v.z);
    if PAGECURL_UPRIGHT {
        return m;
    }
    return vec3<f32>(m.x, m.z, -m.y);
}

// The front face's vertex at page_xy for this curl, in glTF coordinates.
fn pagecurl_position(page_xy: vec2<f32>, curl: vec3<f32>) -> vec3<f32> {
    return pagecurl_place(pagecurl_face(pagecurl_surface(page_xy, curl), 1.0));
}

// The front face's unit normal at page_xy for this curl, in glTF coordinates.
fn pagecurl_normal(page_xy: vec2<f32>, curl: vec3<f32>) -> vec3<f32> {
    return pagecurl_place(pagecurl_surface(page_xy, curl).normal);
}

// The back face's vertex at page_xy (the same page point seen from the other side).
fn pagecurl_back_position(page_xy: vec2<f32>, curl: vec3<f32>) -> vec3<f32> {
    return pagecurl_place(pagecurl_face(pagecurl_surface(page_xy, curl), -1.0));
}

// The back face's unit normal at page_xy: the front's, reversed.
fn pagecurl_back_normal(page_xy: vec2<f32>, curl: vec3<f32>) -> vec3<f32> {
    return pagecurl_place(-pagecurl_surface(page_xy, curl).normal);
}

// The outward normal of the rim of a page with thickness along the boundary segment from
// page point a_xy to b_xy (the boundary taken counter-clockwise seen from the front at
// rest); the rim's four vertices are the front and back positions at a_xy and b_xy. Zero for
// a page without thickness, which has no rim.
fn pagecurl_rim_normal(a_xy: vec2<f32>, b_xy: vec2<f32>, curl: vec3<f32>) -> vec3<f32> {
    let a = pagecurl_surface(a_xy, curl);
    let b = pagecurl_surface(b_xy, curl);
    let along = pagecurl_face(b, 1.0) - pagecurl_face(a, 1.0);
    // Along the edge × from the back face to the front one (a's normal stands in for it).
    let n = cross(along, a.normal);
    let length = sqrt(dot(n, n));
    let outward = select(vec3<f32>(0.0), n * (1.0 / length), length > 0.0 && PAGECURL_HALF_THICKNESS > 0.0);
    return pagecurl_place(outward);
}
