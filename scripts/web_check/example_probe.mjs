// Loaded into the example page (web/example/) by example.mjs, as /probe.mjs: reads back what
// the page's own GLSL library computes on the GPU for the pose shown, and reads the print off
// a render from above.
import * as pc from '/web/pagecurl.js';
import { readPrintFromAbove } from '/shared/page.mjs';

const ex = window.__pagecurlExample;

const VERTEX = (library) => `#version 300 es
precision highp float;
precision highp int;
${library}
in vec2 xy;
in float side;
uniform vec3 curl;
out vec3 out_position;
out vec3 out_normal;
void main() {
  out_position = side > 0.0 ? pagecurl_position(xy, curl) : pagecurl_back_position(xy, curl);
  out_normal = side > 0.0 ? pagecurl_normal(xy, curl) : pagecurl_back_normal(xy, curl);
  gl_Position = vec4(0.0, 0.0, 0.0, 1.0);
}`;

let gpu = null;
// A WebGL 2 program of the example's library with transform feedback over the page's grid
// (front and back faces), on a canvas of its own.
function setUp() {
  const gl = document.createElement('canvas').getContext('webgl2');
  const shader = (type, text) => {
    const s = gl.createShader(type);
    gl.shaderSource(s, text);
    gl.compileShader(s);
    if (!gl.getShaderParameter(s, gl.COMPILE_STATUS)) throw new Error(gl.getShaderInfoLog(s));
    return s;
  };
  const p = gl.createProgram();
  gl.attachShader(p, shader(gl.VERTEX_SHADER, VERTEX(ex.library)));
  gl.attachShader(p, shader(gl.FRAGMENT_SHADER, '#version 300 es\nprecision highp float;\nout vec4 c;\nvoid main() { c = vec4(1.0); }'));
  gl.transformFeedbackVaryings(p, ['out_position', 'out_normal'], gl.INTERLEAVED_ATTRIBS);
  gl.linkProgram(p);
  if (!gl.getProgramParameter(p, gl.LINK_STATUS)) throw new Error(gl.getProgramInfoLog(p));
  const { cols, rows } = ex.grid;
  const xy = [], side = [];
  for (const s of [1, -1]) for (let j = 0; j <= rows; j++) for (let i = 0; i <= cols; i++) {
    xy.push(Math.fround(ex.size.width * i / cols), Math.fround(ex.size.height * j / rows));
    side.push(s);
  }
  gl.useProgram(p);
  gl.bindVertexArray(gl.createVertexArray());
  for (const [name, values, size] of [['xy', xy, 2], ['side', side, 1]]) {
    const buf = gl.createBuffer();
    gl.bindBuffer(gl.ARRAY_BUFFER, buf);
    gl.bufferData(gl.ARRAY_BUFFER, new Float32Array(values), gl.STATIC_DRAW);
    const loc = gl.getAttribLocation(p, name);
    gl.enableVertexAttribArray(loc);
    gl.vertexAttribPointer(loc, size, gl.FLOAT, false, 0, 0);
  }
  const count = side.length;
  const out = gl.createBuffer();
  gl.bindBuffer(gl.TRANSFORM_FEEDBACK_BUFFER, out);
  gl.bufferData(gl.TRANSFORM_FEEDBACK_BUFFER, count * 24, gl.STREAM_READ);
  gl.bindTransformFeedback(gl.TRANSFORM_FEEDBACK, gl.createTransformFeedback());
  gl.bindBufferBase(gl.TRANSFORM_FEEDBACK_BUFFER, 0, out);
  gl.enable(gl.RASTERIZER_DISCARD);
  return { gl, curl: gl.getUniformLocation(p, 'curl'), xy, side, count };
}

/**
 * The pose shown, and the largest difference between the GPU's vertices (the example's
 * library) and pagecurl.js's (float64) for it: positions in page heights, normals.
 */
export function measure() {
  gpu ??= setUp();
  const { gl, count } = gpu;
  const state = ex.state();
  const p = state.params;
  gl.uniform3f(gpu.curl, p.theta, p.apexY, p.rotation);
  gl.beginTransformFeedback(gl.POINTS);
  gl.drawArrays(gl.POINTS, 0, count);
  gl.endTransformFeedback();
  const got = new Float32Array(count * 6);
  gl.getBufferSubData(gl.TRANSFORM_FEEDBACK_BUFFER, 0, got);
  let pos = 0, nrm = 0;
  for (let v = 0; v < count; v++) {
    const want = pc.facePosition(gpu.xy[2 * v], gpu.xy[2 * v + 1], p, ex.placement, gpu.side[v]);
    const o = 6 * v;
    const dp = Math.hypot(got[o] - want.position[0], got[o + 1] - want.position[1], got[o + 2] - want.position[2]) / ex.size.height;
    const dn = Math.hypot(got[o + 3] - want.normal[0], got[o + 4] - want.normal[1], got[o + 5] - want.normal[2]);
    pos = Math.max(pos, Number.isNaN(dp) ? Infinity : dp);
    nrm = Math.max(nrm, Number.isNaN(dn) ? Infinity : dn);
  }
  return { state, pos, nrm, rule: pc.checkPose(ex.size, p) };
}

/**
 * The print the page shows from above: the front where it lies at the start (binding on its
 * left: its top-left is page point (0, H)), the back where it lands (binding on its right:
 * top-left (W, H)).
 */
export function printFromAbove(face) {
  const { px, width, height, place } = ex.renderFromAbove();
  const { width: w, height: h } = ex.size;
  const at = face === 'front' ? (fx, fy) => place(fx * w, h * (1 - fy)) : (fx, fy) => place(w * (1 - fx), h * (1 - fy));
  const seen = readPrintFromAbove(px, width, height, at, face);
  return { placed: seen.placed, ok: seen.print.ok, quadrants: seen.print.quadrants.map((q) => q.text).join('; ') };
}
