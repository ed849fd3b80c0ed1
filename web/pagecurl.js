// pagecurl.js: a page turn at run time, in the browser or in Node. No dependencies.
//
// What pagecurl (the Rust crate) computes, evaluated here in float64 as it does:
//
// - turnParams(curves, t, size): a turn's curl parameters at turn time t, from the curves
//   `pagecurl curves --turn NAME|FILE --json` prints (a built-in turn's knobs, or a keyframed
//   turn's keys and the slopes of its monotone cubics), as Rust's `Turn::params` does;
// - curl, curlNormal, deform, deformNormal, place, facePosition: the cone curl, the rotation
//   about the binding and the export's placement (`pagecurl::curl`, the mesh layout), the
//   CPU reference for the GPU library `pagecurl shader` writes;
// - along, free, corner, checkPose: turning the page by dragging its lower outer corner
//   (`pagecurl::drag`): the instant of a turn whose corner is nearest a pointer, or θ, Ay and
//   ρ solved for the pointer while keeping every rule of a turn.
//
// Units: metres and radians. The page frame has x away from the binding (0..W), y along it
// (0..H), z out of the front of the page.

/**
 * @typedef {{ width: number, height: number }} PageSize  metres
 * @typedef {{ theta: number, apexY: number, rotation: number }} CurlParams
 *   θ in (0, π/2] (π/2 is flat), the apex Ay on the binding in metres (negative, or -Infinity
 *   for a flat page), ρ in radians (0 on the right-hand side, π on the left)
 * @typedef {[number, number, number]} Vec3
 * @typedef {{ lead: number, curl: number, apex_far: number, apex_near: number }} Knobs
 * @typedef {{ t: number[], theta_deg: number[], apex: number[], rotation_deg: number[] }} Columns
 * @typedef {{ theta_deg: number[], apex: number[], rotation_deg: number[] }} Slopes
 * @typedef {{ version: 1, turn: string, kind: 'built-in', built_in: Knobs }
 *   | { version: 1, turn: string, kind: 'keyframes', keys: Columns, slopes: Slopes }} Curves
 *   what `pagecurl curves --json` prints
 * @typedef {{ params: CurlParams, t: number | null, corner: Vec3, reached: boolean }} Grab
 *   a pose whose lower outer corner is at the pointer (reached) or as near as the rules allow
 * @typedef {{ orientation?: 'flat' | 'upright', direction?: 'ltr' | 'rtl', thickness?: number }} Placement
 *   as `pagecurl export` places the page (thickness in metres; defaults flat, ltr, 0.1 mm)
 */

/** θ of a flat page. */
export const FLAT_THETA = Math.PI / 2;
/** The farthest apex a turn may have, in page heights (`APEX_FARTHEST`). */
export const APEX_FARTHEST = -1000;
/** A flat page at rest on the right-hand side. @type {CurlParams} */
export const REST = Object.freeze({ theta: FLAT_THETA, apexY: -Infinity, rotation: 0 });
/** The default page: a paperback, 108 × 175 mm. @type {PageSize} */
export const DEFAULT_SIZE = Object.freeze({ width: 0.108, height: 0.175 });

const ANGLE_TOLERANCE = 1e-12;

/** @param {CurlParams} p */
export const isFlat = (p) => p.theta === FLAT_THETA || p.apexY === -Infinity;

/**
 * A page point on the cone, before the rotation (the stable form of `pagecurl::curl::curl`).
 * @param {number} x @param {number} y @param {number} theta @param {number} apexY
 * @returns {Vec3}
 */
export function curl(x, y, theta, apexY) {
  if (theta === FLAT_THETA || apexY === -Infinity) return [x, y, 0];
  const sinT = Math.sin(theta), cosT = Math.cos(theta);
  const dy = y - apexY;
  const r = Math.hypot(x, dy);
  const alpha = Math.atan2(x, dy);
  const half = 0.5 * alpha / sinT;
  const s = Math.sin(half), c = Math.cos(half);
  const oneMinusCosBeta = 2 * s * s;
  const oneMinusCosAlpha = r + dy > 0 ? x * x / (r * (r + dy)) : 1 - Math.cos(alpha);
  return [r * sinT * (2 * s * c), y + r * (oneMinusCosAlpha - sinT * sinT * oneMinusCosBeta), r * sinT * cosT * oneMinusCosBeta];
}

/**
 * How far the point is wrapped round the cone's cross-section, β = α / sin θ.
 * @param {number} x @param {number} y @param {number} theta @param {number} apexY
 */
export function wrapAngle(x, y, theta, apexY) {
  if (apexY === -Infinity) return 0;
  return Math.atan2(x, y - apexY) / Math.sin(theta);
}

/**
 * The front's unit normal after the curl, before the rotation.
 * @param {number} x @param {number} y @param {number} theta @param {number} apexY
 * @returns {Vec3}
 */
export function curlNormal(x, y, theta, apexY) {
  if (theta === FLAT_THETA || apexY === -Infinity) return [0, 0, 1];
  const sinT = Math.sin(theta), cosT = Math.cos(theta);
  const beta = wrapAngle(x, y, theta, apexY);
  const s = Math.sin(0.5 * beta), c = Math.cos(0.5 * beta);
  const oneMinusCosBeta = 2 * s * s;
  return [-cosT * (2 * s * c), sinT * cosT * oneMinusCosBeta, 1 - cosT * cosT * oneMinusCosBeta];
}

/** Rotates a page-frame vector about the binding by ρ. @param {Vec3} v @param {number} rotation @returns {Vec3} */
export function rotate(v, rotation) {
  const s = Math.sin(rotation), c = Math.cos(rotation);
  return [v[0] * c - v[2] * s, v[1], v[0] * s + v[2] * c];
}

/** The curl, then the rotation. @param {number} x @param {number} y @param {CurlParams} p @returns {Vec3} */
export const deform = (x, y, p) => rotate(curl(x, y, p.theta, p.apexY), p.rotation);
/** The front normal after the curl and the rotation. @param {number} x @param {number} y @param {CurlParams} p @returns {Vec3} */
export const deformNormal = (x, y, p) => rotate(curlNormal(x, y, p.theta, p.apexY), p.rotation);

/**
 * A page-frame point or vector in glTF coordinates, as an export places it: mirrored across
 * the binding for a right-to-left book, then flat (page (x, y, z) → (x, z, −y)) or upright.
 * @param {Vec3} v @param {Placement} [placement] @returns {Vec3}
 */
export function place(v, placement = {}) {
  const x = placement.direction === 'rtl' ? -v[0] : v[0];
  return placement.orientation === 'upright' ? [x, v[1], v[2]] : [x, v[2], -v[1]];
}

/**
 * A vertex of the front (side 1) or back (side −1) face in glTF coordinates, as an export
 * (and the shader library's pagecurl_position) gives it: the mid-surface lifted by h/2 and
 * offset by h/2 along the side's normal, then placed.
 * @param {number} x @param {number} y @param {CurlParams} p @param {Placement} [placement] @param {1 | -1} [side]
 * @returns {{ position: Vec3, normal: Vec3 }}
 */
export function facePosition(x, y, p, placement = {}, side = 1) {
  const h = 0.5 * (placement.thickness ?? 1e-4);
  const m = deform(x, y, p), n = deformNormal(x, y, p).map((c) => side * c);
  return { position: place([m[0] + h * n[0], m[1] + h * n[1], m[2] + h + h * n[2]], placement), normal: place(n, placement) };
}

/** The smallest θ at which the lower outer corner wraps at most half way round the cone. */
export function halfTurnTheta(width, apexY) {
  return Math.asin(Math.min(Math.atan2(width, -apexY) / Math.PI, 1));
}

/**
 * The elevation of the lower outer corner above the page's own plane, seen from the binding
 * (radians; π/2 or more once the corner wraps half way round).
 */
export function cornerElevation(width, theta, apexY) {
  if (theta === FLAT_THETA || apexY === -Infinity) return 0;
  const beta = wrapAngle(width, 0, theta, apexY);
  if (beta >= Math.PI) return Math.PI / 2 + (beta - Math.PI);
  return Math.atan(Math.cos(theta) * Math.tan(0.5 * beta));
}

/** The smootherstep 6u⁵ − 15u⁴ + 10u³. */
export const smootherstep = (u) => u * u * u * (u * (u * 6 - 15) + 10);

/** θ at which the corner stands at `elevation` above the page plane (bisection, as pagecurl). */
export function thetaForElevation(elevation, width, apexY) {
  if (elevation <= 0) return FLAT_THETA;
  let lo = halfTurnTheta(width, apexY), hi = FLAT_THETA;
  for (;;) {
    const mid = 0.5 * (lo + hi);
    if (mid <= lo || mid >= hi) return hi;
    if (cornerElevation(width, mid, apexY) > elevation) lo = mid;
    else hi = mid;
  }
}

/** A built-in turn (`DefaultTurn`) at t. @param {Knobs} k @param {number} t @param {PageSize} size @returns {CurlParams} */
function builtInParams(k, t, size) {
  t = Math.min(Math.max(t, 0), 1);
  const rotation = Math.PI * smootherstep(t);
  const cornerAngle = Math.PI * smootherstep(t + k.lead * t * (1 - t));
  const elevation = k.curl * (cornerAngle - rotation);
  const bump = 16 * t * t * (1 - t) * (1 - t);
  const apexY = -size.height * (k.apex_far - (k.apex_far - k.apex_near) * bump);
  return { theta: thetaForElevation(elevation, size.width, apexY), apexY, rotation };
}

/**
 * A monotone cubic (pagecurl's `MonotoneCubic::eval`) through (xs[k], ys[k]) with slopes
 * ms[k], at x; constant beyond the ends, and clamped into each piece's range.
 * @param {number[]} xs @param {number[]} ys @param {number[]} ms @param {number} x
 */
export function monotoneCubic(xs, ys, ms, x) {
  const n = xs.length;
  if (Number.isNaN(x)) return NaN;
  if (x <= xs[0]) return ys[0];
  if (x >= xs[n - 1]) return ys[n - 1];
  // The piece [x_k, x_{k+1}) holding x: k + 1 is the first point beyond x.
  let lo = 0, hi = n;
  while (lo < hi) { const mid = (lo + hi) >> 1; if (xs[mid] <= x) lo = mid + 1; else hi = mid; }
  const k = lo - 1;
  const x0 = xs[k], y0 = ys[k], m0 = ms[k], x1 = xs[k + 1], y1 = ys[k + 1], m1 = ms[k + 1];
  if (x === x0) return y0;
  const h = x1 - x0;
  const s = (x - x0) / h;
  const u = 1 - s;
  const value = y0 + (y1 - y0) * (s * s * (3 - 2 * s)) + h * (m0 * s * u * u - m1 * s * s * u);
  return Math.min(Math.max(value, Math.min(y0, y1)), Math.max(y0, y1));
}

/** Degrees to radians, with 90° → π/2 and 180° → π exactly, as pagecurl converts keys. */
const radians = (deg) => (deg === 90 ? Math.PI / 2 : deg === 180 ? Math.PI : deg * (Math.PI / 180));

/**
 * The turn's curl parameters at turn time t (clamped to [0, 1]) on a page of `size`.
 * @param {Curves} curves what `pagecurl curves --json` prints
 * @param {number} t @param {PageSize} [size]
 * @returns {CurlParams}
 */
export function turnParams(curves, t, size = DEFAULT_SIZE) {
  if (curves.kind === 'built-in') return builtInParams(curves.built_in, t, size);
  if (curves.kind !== 'keyframes') throw new Error(`unknown kind of curves: ${curves.kind}`);
  t = Math.min(Math.max(t, 0), 1);
  const { keys, slopes } = curves;
  const at = (field) => monotoneCubic(keys.t, keys[field], slopes[field], t);
  return { theta: Math.min(radians(at('theta_deg')), FLAT_THETA), apexY: at('apex') * size.height, rotation: radians(at('rotation_deg')) };
}

/** Where the lower outer corner (W, 0) is at `params` (page frame). @param {PageSize} size @param {CurlParams} params @returns {Vec3} */
export const corner = (size, params) => deform(size.width, 0, params);

const dist2 = (a, b) => (a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2 + (a[2] - b[2]) ** 2;
const reachedAt = (size, c, pointer) => Math.sqrt(dist2(c, pointer)) <= 1e-9 * size.height;

/**
 * The instant of a turn whose lower outer corner is nearest `pointer` (page frame): 512
 * instants, then golden-section search between the nearest one's neighbours.
 * @param {Curves} curves @param {PageSize} size @param {Vec3} pointer @returns {Grab}
 */
export function along(curves, size, pointer) {
  const distance = (t) => dist2(corner(size, turnParams(curves, t, size)), pointer);
  const N = 512;
  let best = 0, bestD = Infinity;
  for (let k = 0; k <= N; k++) { const d = distance(k / N); if (d < bestD) { best = k / N; bestD = d; } }
  let lo = Math.max(best - 1 / N, 0), hi = Math.min(best + 1 / N, 1);
  const ratio = 0.5 * (Math.sqrt(5) - 1);
  for (let i = 0; i < 80; i++) {
    const a = hi - ratio * (hi - lo), b = lo + ratio * (hi - lo);
    if (distance(a) <= distance(b)) hi = b; else lo = a;
  }
  let t = lo, tD = distance(lo);
  for (const c of [hi, best]) { const d = distance(c); if (d < tD) { t = c; tD = d; } }
  const params = turnParams(curves, t, size);
  const c = corner(size, params);
  return { params, t, corner: c, reached: reachedAt(size, c, pointer) };
}

/** The corner's distance from the binding after the curl alone. */
function reach(width, theta, apexY) {
  const c = curl(width, 0, theta, apexY);
  return Math.hypot(c[0], c[2]);
}

/**
 * The pose whose lower outer corner is at `pointer` (page frame), solved for θ, Ay and ρ, or
 * the nearest pose that keeps every rule of a turn (reached false) when it is out of reach:
 * the apex between 1e-6 and 1000 page heights below the page, θ at or above the half-turn
 * wrap, ρ from 0 to π less the corner's elevation.
 * @param {PageSize} size @param {Vec3} pointer @returns {Grab}
 */
export function free(size, pointer) {
  const w = size.width, h = size.height;
  const y = pointer[1];
  // Below the book, the nearer side: the right-hand pages (0) or the left-hand ones (π).
  const raw = Math.atan2(pointer[2], pointer[0]);
  const angle = raw < 0 ? (raw < -Math.PI / 2 ? Math.PI : 0) : raw;
  const d = Math.hypot(pointer[0], pointer[2]);
  const apexLo = APEX_FARTHEST * h, apexHi = -1e-6 * h;
  const apexY = y > 0 ? Math.min(Math.max((d * d + y * y - w * w) / (2 * y), apexLo), apexHi) : apexLo;
  let lo = halfTurnTheta(w, apexY), hi = FLAT_THETA;
  let theta;
  if (d >= reach(w, hi, apexY)) theta = hi;
  else if (d <= reach(w, lo, apexY)) theta = lo;
  else {
    for (let i = 0; i < 200; i++) {
      const mid = 0.5 * (lo + hi);
      if (mid <= lo || mid >= hi) break;
      if (reach(w, mid, apexY) > d) hi = mid; else lo = mid;
    }
    theta = 0.5 * (lo + hi);
  }
  const elevation = cornerElevation(w, theta, apexY);
  const rotation = Math.min(Math.max(angle - elevation, 0), Math.max(Math.PI - elevation, 0));
  const params = { theta, apexY, rotation };
  const c = corner(size, params);
  return { params, t: null, corner: c, reached: reachedAt(size, c, pointer) };
}

/**
 * The rule a pose breaks on a page of `size`, or null (rules 2–4 of a turn, as
 * `pagecurl::turn::check_pose`): 'not-finite', 'theta-range', 'apex-in-page', 'scroll',
 * 'below-book'.
 * @param {PageSize} size @param {CurlParams} p @returns {string | null}
 */
export function checkPose(size, p) {
  if (!(Number.isFinite(p.theta) && Number.isFinite(p.rotation)) || Number.isNaN(p.apexY) || p.apexY === Infinity) return 'not-finite';
  if (!(p.theta > 0 && p.theta <= FLAT_THETA)) return 'theta-range';
  if (p.apexY >= 0) return 'apex-in-page';
  const beta = wrapAngle(size.width, 0, p.theta, p.apexY);
  if (!isFlat(p) && beta > Math.PI + ANGLE_TOLERANCE) return 'scroll';
  const elevation = cornerElevation(size.width, p.theta, p.apexY);
  if (p.rotation < -ANGLE_TOLERANCE || p.rotation + elevation > Math.PI + ANGLE_TOLERANCE) return 'below-book';
  return null;
}
