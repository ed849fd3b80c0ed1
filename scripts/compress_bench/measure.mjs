#!/usr/bin/env node
// What a player shows of a page-turn .glb, against the exact turn: the size of the file and
// its playback error, measured the same way whoever wrote it (pagecurl, with or without
// --compress, or gltfpack).
//
//   npm ci --prefix scripts/compress_bench
//   node scripts/compress_bench/measure.mjs --reference REF.glb FILE.glb [FILE.glb ...]
//        [--rate HZ] [--grid COLSxROWS] [--size WxH] [--json]
//
// REF.glb is an uncompressed pagecurl export of the same turn with a key at every instant
// measured (e.g. `pagecurl export -o ref.glb --frames 241 --fps 240 --interpolation step`
// for --rate 240 over a one-second turn): at a key every sampler shows that key's shape, so
// the reference plays the exact turn at those instants (to f32 rounding). --grid and --size
// are the export's (default 24x36 and 0.108x0.175 m, pagecurl's); the page must lie flat
// (the default orientation), left to right.
//
// Each file is read with glTF-Transform (KHR_mesh_quantization, EXT_meshopt_compression
// through meshoptimizer's decoder, sparse accessors), its weights animation is evaluated at
// every instant k / rate as the glTF specification defines STEP, LINEAR and CUBICSPLINE, the
// targets are blended by those weights and the node's world transform applied, as an engine
// does. Every vertex is matched with the reference's vertex at the same rest position and
// rest normal (writers may reorder, merge primitives or drop attributes). Then, at every
// instant:
//   position error: the largest distance of a vertex from its reference, in page heights;
//   stretch: the largest relative change of a paper edge's length from its rest length,
//     the paper being the mid-surface of the page (the mean of the vertices over each grid
//     point: front, back and rim) and its edges those of the grid (along x, along y and the
//     (+x, +y) diagonal), as `pagecurl inspect` defines its paper edge error;
//   normal error: the largest angle between a vertex's shown normal (normalised, as a shader
//     does) and its reference, in degrees.
// The reference's own stretch (the chord error of flat triangles) is printed beside.
// Exit status: 0 measured, 1 a file cannot be read or matched, 2 usage error.

import fs from 'node:fs';
import path from 'node:path';
import { NodeIO } from '@gltf-transform/core';
import { ALL_EXTENSIONS } from '@gltf-transform/extensions';
import { MeshoptDecoder } from 'meshoptimizer';

const USAGE = 'usage: node measure.mjs --reference REF.glb FILE.glb [FILE.glb ...] [--rate HZ] [--grid COLSxROWS] [--size WxH] [--json]';

function usage(message) {
  console.error(`measure.mjs: ${message}\n${USAGE}`);
  process.exit(2);
}

function parseArgs(argv) {
  const o = { files: [], rate: 240, cols: 24, rows: 36, width: 0.108, height: 0.175, json: false, reference: null };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const value = () => (i + 1 < argv.length ? argv[++i] : usage(`${a} needs a value`));
    if (a === '--reference') o.reference = value();
    else if (a === '--rate') o.rate = Number(value());
    else if (a === '--grid') [o.cols, o.rows] = value().split('x').map(Number);
    else if (a === '--size') [o.width, o.height] = value().split('x').map(Number);
    else if (a === '--json') o.json = true;
    else if (a.startsWith('-')) usage(`unknown option ${a}`);
    else o.files.push(a);
  }
  if (!o.reference) usage('--reference is required');
  if (o.files.length === 0) usage('no file to measure');
  if (!(o.rate > 0)) usage('--rate must be a positive number');
  if (![o.cols, o.rows].every((n) => Number.isInteger(n) && n > 0)) usage('--grid must be COLSxROWS, like 24x36');
  if (![o.width, o.height].every((x) => x > 0)) usage('--size must be WxH in metres, like 0.108x0.175');
  return o;
}

const io = new NodeIO().registerExtensions(ALL_EXTENSIONS).registerDependencies({ 'meshopt.decoder': MeshoptDecoder });

// The one animated mesh of a file, as flat arrays: for every vertex of every primitive its
// base position and normal, each target's deltas (in the mesh's own space), the node's world
// matrix, and the weights sampler.
async function load(file) {
  const doc = await io.read(file);
  const root = doc.getRoot();
  const nodes = root.listNodes().filter((n) => n.getMesh());
  if (nodes.length !== 1) throw new Error(`${file}: ${nodes.length} nodes with a mesh, want 1`);
  const node = nodes[0];
  const mesh = node.getMesh();
  const read = (accessor, count, out, offset) => {
    if (!accessor) return;
    if (accessor.getCount() !== count) throw new Error(`${file}: an accessor of ${accessor.getCount()} elements on ${count} vertices`);
    const e = [0, 0, 0];
    for (let i = 0; i < count; i++) {
      accessor.getElement(i, e);
      out.set(e, 3 * (offset + i));
    }
  };
  const prims = mesh.listPrimitives();
  const vertices = prims.reduce((n, p) => n + p.getAttribute('POSITION').getCount(), 0);
  const targetCount = prims[0].listTargets().length;
  const base = new Float64Array(3 * vertices), normals = new Float64Array(3 * vertices);
  const deltas = [], normalDeltas = [];
  for (let t = 0; t < targetCount; t++) {
    deltas.push(new Float64Array(3 * vertices));
    normalDeltas.push(new Float64Array(3 * vertices));
  }
  let offset = 0;
  for (const p of prims) {
    const count = p.getAttribute('POSITION').getCount();
    if (p.listTargets().length !== targetCount) throw new Error(`${file}: primitives with different target counts`);
    read(p.getAttribute('POSITION'), count, base, offset);
    read(p.getAttribute('NORMAL'), count, normals, offset);
    p.listTargets().forEach((target, t) => {
      read(target.getAttribute('POSITION'), count, deltas[t], offset);
      read(target.getAttribute('NORMAL'), count, normalDeltas[t], offset);
    });
    offset += count;
  }
  const channels = root.listAnimations().flatMap((a) => a.listChannels()).filter((c) => c.getTargetPath() === 'weights');
  if (channels.length !== 1) throw new Error(`${file}: ${channels.length} weights channels, want 1`);
  const sampler = channels[0].getSampler();
  const input = sampler.getInput(), output = sampler.getOutput();
  const times = Array.from({ length: input.getCount() }, (_, i) => input.getScalar(i));
  const values = new Float64Array(output.getCount() * output.getElementSize());
  const e = [];
  for (let i = 0; i < output.getCount(); i++) {
    output.getElement(i, e);
    values.set(e, i * e.length);
  }
  return {
    file, bytes: fs.statSync(file).size, vertices, targetCount, base, normals, deltas, normalDeltas,
    matrix: node.getWorldMatrix(), times, values, interpolation: sampler.getInterpolation(),
  };
}

// The morph weights at `time`, as the glTF specification defines the sampler (appendix C):
// STEP holds a key, LINEAR blends neighbours, CUBICSPLINE is the Hermite curve whose keys
// store (in-tangent, value, out-tangent); before the first key and after the last, the end
// key's value.
function weightsAt(m, time) {
  const { times, values, targetCount: n, interpolation } = m;
  const cubic = interpolation === 'CUBICSPLINE';
  const stride = cubic ? 3 * n : n;
  const value = (k) => values.subarray(k * stride + (cubic ? n : 0), k * stride + (cubic ? 2 * n : n));
  const last = times.length - 1;
  if (time <= times[0]) return value(0);
  if (time >= times[last]) return value(last);
  let k = 0;
  while (times[k + 1] <= time) k++;
  const dt = times[k + 1] - times[k];
  const s = (time - times[k]) / dt;
  if (interpolation === 'STEP') return value(k);
  const a = value(k), b = value(k + 1);
  if (interpolation === 'LINEAR') return a.map((v, j) => (1 - s) * v + s * b[j]);
  if (!cubic) throw new Error(`${m.file}: interpolation ${interpolation}`);
  const out = values.subarray(k * stride + 2 * n, k * stride + 3 * n);
  const inNext = values.subarray((k + 1) * stride, (k + 1) * stride + n);
  const s2 = s * s, s3 = s2 * s;
  const h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
  return a.map((v, j) => h00 * v + dt * h10 * out[j] + h01 * b[j] + dt * h11 * inNext[j]);
}

// Positions and unit normals shown at `time`, in world space.
function shownAt(m, time) {
  const w = weightsAt(m, time);
  const p = Float64Array.from(m.base), nrm = Float64Array.from(m.normals);
  w.forEach((wt, t) => {
    if (wt === 0) return;
    const d = m.deltas[t], dn = m.normalDeltas[t];
    for (let i = 0; i < p.length; i++) {
      p[i] += wt * d[i];
      nrm[i] += wt * dn[i];
    }
  });
  const M = m.matrix;
  const pos = new Float64Array(p.length), normals = new Float64Array(p.length);
  for (let i = 0; i < p.length; i += 3) {
    const [x, y, z] = [p[i], p[i + 1], p[i + 2]];
    pos[i] = M[0] * x + M[4] * y + M[8] * z + M[12];
    pos[i + 1] = M[1] * x + M[5] * y + M[9] * z + M[13];
    pos[i + 2] = M[2] * x + M[6] * y + M[10] * z + M[14];
    // Normals by the inverse transpose; for the uniform scales and rotations writers use,
    // the matrix itself up to a factor, which normalising removes.
    const [a, b, c] = [nrm[i], nrm[i + 1], nrm[i + 2]];
    const nx = M[0] * a + M[4] * b + M[8] * c, ny = M[1] * a + M[5] * b + M[9] * c, nz = M[2] * a + M[6] * b + M[10] * c;
    const len = Math.hypot(nx, ny, nz) || 1;
    normals[i] = nx / len; normals[i + 1] = ny / len; normals[i + 2] = nz / len;
  }
  return { pos, normals };
}

// Where each vertex sits on the page at rest: its grid point (i, j) and a key that tells
// apart the copies there (front, back, rim sides) by rest height and normal.
function restKeys(m, o) {
  const { pos, normals } = shownAt(m, m.times[0]);
  const dx = o.width / o.cols, dy = o.height / o.rows;
  const keys = [], points = new Int32Array(m.vertices);
  for (let v = 0; v < m.vertices; v++) {
    const [x, y, z] = [pos[3 * v], pos[3 * v + 1], pos[3 * v + 2]];
    const i = Math.round(x / dx), j = Math.round(-z / dy);
    if (Math.abs(x - i * dx) > dx / 4 || Math.abs(-z - j * dy) > dy / 4 || i < 0 || i > o.cols || j < 0 || j > o.rows) {
      throw new Error(`${m.file}: vertex ${v} at rest (${x}, ${y}, ${z}) is not on the ${o.cols}x${o.rows} grid of a ${o.width} x ${o.height} m page lying flat`);
    }
    const side = [0, 1, 2].map((c) => Math.round(normals[3 * v + c])).join(',');
    points[v] = j * (o.cols + 1) + i;
    keys.push(`${i},${j},${Math.round(y * 2e4)},${side}`);
  }
  return { keys, points };
}

// The paper's edges: grid point pairs along x, along y and the (+x, +y) diagonal, with
// their rest lengths.
function paperEdges(o) {
  const dx = o.width / o.cols, dy = o.height / o.rows, at = (i, j) => j * (o.cols + 1) + i;
  const edges = [];
  for (let j = 0; j <= o.rows; j++) for (let i = 0; i <= o.cols; i++) {
    if (i < o.cols) edges.push([at(i, j), at(i + 1, j), dx]);
    if (j < o.rows) edges.push([at(i, j), at(i, j + 1), dy]);
    if (i < o.cols && j < o.rows) edges.push([at(i, j), at(i + 1, j + 1), Math.hypot(dx, dy)]);
  }
  return edges;
}

// The mean position of the vertices over each grid point.
function paper(pos, points, gridPoints) {
  const sum = new Float64Array(3 * gridPoints), n = new Float64Array(gridPoints);
  for (let v = 0; v < points.length; v++) {
    const g = points[v];
    for (let c = 0; c < 3; c++) sum[3 * g + c] += pos[3 * v + c];
    n[g] += 1;
  }
  for (let g = 0; g < gridPoints; g++) for (let c = 0; c < 3; c++) sum[3 * g + c] /= n[g];
  return sum;
}

function stretchOf(mid, edges) {
  let worst = 0;
  for (const [a, b, rest] of edges) {
    const len = Math.hypot(mid[3 * a] - mid[3 * b], mid[3 * a + 1] - mid[3 * b + 1], mid[3 * a + 2] - mid[3 * b + 2]);
    worst = Math.max(worst, Math.abs(len - rest) / rest);
  }
  return worst;
}

function measure(m, ref, refFrames, o) {
  const gridPoints = (o.cols + 1) * (o.rows + 1);
  const edges = paperEdges(o);
  const mine = restKeys(m, o), theirs = restKeys(ref, o);
  const byKey = new Map();
  theirs.keys.forEach((k, v) => byKey.set(k, [...(byKey.get(k) ?? []), v]));
  // Copies at one rest place with one rest normal (the rim's vertices where two of its
  // segments meet in line) part ways as the page bends: the one whose normal is closest
  // midway through the turn.
  const middle = (m.times[0] + m.times[m.times.length - 1]) / 2;
  const mineMid = shownAt(m, middle), theirsMid = refFrames.reduce((a, f) => (Math.abs(f.time - middle) < Math.abs(a.time - middle) ? f : a));
  const match = mine.keys.map((k, v) => {
    const candidates = byKey.get(k);
    if (candidates === undefined) throw new Error(`${m.file}: vertex ${v} (${k}) has no vertex of the reference at the same rest place and normal`);
    const dot = (r) => [0, 1, 2].reduce((s, c) => s + mineMid.normals[3 * v + c] * theirsMid.normals[3 * r + c], 0);
    return candidates.reduce((best, r) => (dot(r) > dot(best) ? r : best));
  });
  const covered = new Set(mine.points);
  if (covered.size !== gridPoints) throw new Error(`${m.file}: ${gridPoints - covered.size} grid points have no vertex`);
  const worst = { position: 0, positionAt: 0, stretch: 0, stretchAt: 0, normal: 0, normalAt: 0, reference: 0 };
  refFrames.forEach(({ time, pos: refPos, normals: refNormals }) => {
    const { pos, normals } = shownAt(m, time);
    let position = 0, normal = 0;
    for (let v = 0; v < m.vertices; v++) {
      const r = match[v];
      position = Math.max(position, Math.hypot(pos[3 * v] - refPos[3 * r], pos[3 * v + 1] - refPos[3 * r + 1], pos[3 * v + 2] - refPos[3 * r + 2]));
      const dot = normals[3 * v] * refNormals[3 * r] + normals[3 * v + 1] * refNormals[3 * r + 1] + normals[3 * v + 2] * refNormals[3 * r + 2];
      normal = Math.max(normal, Math.acos(Math.min(1, Math.max(-1, dot))));
    }
    position /= o.height;
    const stretch = stretchOf(paper(pos, mine.points, gridPoints), edges);
    if (position > worst.position) Object.assign(worst, { position, positionAt: time });
    if (stretch > worst.stretch) Object.assign(worst, { stretch, stretchAt: time });
    if (normal > worst.normal) Object.assign(worst, { normal, normalAt: time });
    worst.reference = Math.max(worst.reference, stretchOf(paper(refPos, theirs.points, gridPoints), edges));
  });
  worst.normal *= 180 / Math.PI;
  return worst;
}

async function main() {
  const o = parseArgs(process.argv.slice(2));
  await MeshoptDecoder.ready;
  const ref = await load(o.reference);
  const duration = ref.times[ref.times.length - 1] - ref.times[0];
  const instants = Math.round(duration * o.rate) + 1;
  const refFrames = [];
  for (let k = 0; k < instants; k++) {
    const time = ref.times[0] + k / o.rate;
    // Within a microsecond of a reference key (keys are stored as f32 seconds).
    if (!ref.times.some((t) => Math.abs(t - time) < 1e-6)) {
      throw new Error(`${o.reference}: no key at ${time} s; export it with a key every 1/${o.rate} s`);
    }
    // At the key itself, shown whatever the interpolation.
    const key = ref.times.reduce((best, t) => (Math.abs(t - time) < Math.abs(best - time) ? t : best));
    refFrames.push({ time, ...shownAt(ref, key) });
  }
  const rows = [];
  for (const file of o.files) {
    const m = await load(file);
    rows.push({ file: path.basename(file), bytes: m.bytes, targets: m.targetCount, interpolation: m.interpolation, ...measure(m, ref, refFrames, o) });
  }
  if (o.json) {
    console.log(JSON.stringify({ rate: o.rate, instants, rows }, null, 2));
    return;
  }
  console.log(`played at ${o.rate} Hz (${instants} instants) against ${path.basename(o.reference)}`);
  for (const r of rows) {
    console.log(`${r.file}: ${r.bytes} bytes, ${r.targets} targets, ${r.interpolation}; stretch ${r.stretch.toExponential(2)} (at ${r.stretchAt.toFixed(4)} s), ` +
      `position ${r.position.toExponential(2)} page heights (at ${r.positionAt.toFixed(4)} s), normal ${r.normal.toFixed(3)}° (at ${r.normalAt.toFixed(4)} s); ` +
      `exact turn's chord stretch ${r.reference.toExponential(2)}`);
  }
}

main().catch((e) => {
  console.error(`measure.mjs: ${e.message ?? e}`);
  process.exit(1);
});
