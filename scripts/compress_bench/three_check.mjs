#!/usr/bin/env node
// three.js reads a `pagecurl export --compress` file (or, with --book, a `pagecurl book
// --compress` file) as it reads the uncompressed one: both loaded in Node by three's own
// GLTFLoader (the compressed one through three's MeshoptDecoder), both played by three's
// AnimationMixer, and the vertices three computes compared at every instant.
//
//   npm ci --prefix scripts/compress_bench
//   node scripts/compress_bench/three_check.mjs COMPRESSED.glb PLAIN.glb [--rate HZ] [--tolerance M]
//   node scripts/compress_bench/three_check.mjs --book COMPRESSED.glb PLAIN.glb [--rate HZ] [--tolerance M]
//
// PLAIN.glb is the same export (or book) without --compress. At every instant k / rate
// (default 240 Hz) the mixer sets the nodes' rotations and the morph target influences, and
// the positions are blended on the CPU as three's vertex shader blends them (base + Σ
// influence × target, three's morphTargetsRelative), then placed by the mesh's world matrix.
// Each vertex of the compressed file is matched with the plain file's vertex at the same
// place at rest with the nearest normal, there and half way through (the writer stores
// vertices in another order).
//
// A page: the file holds one animated mesh (its primitives sharing their vertices, or a bare
// sheet's two vertex sets) and no images. Checks, one line each: the file needs
// EXT_meshopt_compression; three loads both with the same vertices, targets and keys; at
// every instant no vertex is more than --tolerance metres (default 1e-5: the default page's
// positions are rounded to 2^-18 m, and the cubic blend weighs a few keys) from the plain
// file's, nor a normal more than 1 degree.
//
// A book (--book): every clip is played alone from the file's rest pose in both files, and
// every vertex of every mesh under a node the clip drives is compared (a leaf's three parts,
// which read the same vertices and hang from the same sheet, once). Checks: the file needs
// EXT_meshopt_compression; three loads both with the same clips, meshes, vertices and
// targets; what the clips move travels (the check sees motion); at every instant of every
// clip no vertex is more than --tolerance metres (default 1e-6: a compressed leaf's positions
// are rounded to 2^-22 m) from the plain book's, nor a normal more than 1 degree.
// Exit status: 0 every check passed, 1 a check failed (or a file could not be read), 2 usage.

import fs from 'node:fs';
import path from 'node:path';
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { MeshoptDecoder } from 'three/examples/jsm/libs/meshopt_decoder.module.js';

const USAGE = 'usage: node three_check.mjs [--book] COMPRESSED.glb PLAIN.glb [--rate HZ] [--tolerance M]';

function usage(message) {
  console.error(`three_check.mjs: ${message}\n${USAGE}`);
  process.exit(2);
}

function parseArgs(argv) {
  const o = { files: [], rate: 240, tolerance: null, book: false };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const value = () => (i + 1 < argv.length ? argv[++i] : usage(`${a} needs a value`));
    if (a === '--rate') o.rate = Number(value());
    else if (a === '--tolerance') o.tolerance = Number(value());
    else if (a === '--book') o.book = true;
    else if (a.startsWith('-')) usage(`unknown option ${a}`);
    else o.files.push(a);
  }
  o.tolerance ??= o.book ? 1e-6 : 1e-5;
  if (o.files.length !== 2) usage('give the compressed file and the plain one');
  if (!(o.rate > 0)) usage('--rate must be a positive number');
  if (!(o.tolerance > 0)) usage('--tolerance must be a positive number of metres');
  return o;
}

let failures = 0;
let tag = 'three_check';
function check(ok, what) {
  console.log(`[${tag}] ${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures += 1;
}

// The file as three loads it: its JSON, its scene (world matrices set), clips and meshes.
async function loadFile(file) {
  const bytes = fs.readFileSync(file);
  const json = JSON.parse(bytes.subarray(20, 20 + bytes.readUInt32LE(12)).toString('utf8'));
  const loader = new GLTFLoader().setMeshoptDecoder(MeshoptDecoder);
  const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
  const gltf = await new Promise((resolve, reject) => loader.parse(buffer, '', resolve, reject));
  gltf.scene.updateMatrixWorld(true);
  const meshes = [];
  gltf.scene.traverse((o) => { if (o.isMesh) meshes.push(o); });
  return { file, json, scene: gltf.scene, clips: gltf.animations, meshes, mixer: new THREE.AnimationMixer(gltf.scene) };
}

const required = (m) => (m.json.extensionsRequired ?? []).includes('EXT_meshopt_compression');

// `mesh`'s vertices as three shows them (world space, unit normals), appended to `pos` and
// `nrm`.
function blend(mesh, pos, nrm) {
  const v = new THREE.Vector3(), n = new THREE.Vector3();
  const g = mesh.geometry, p = g.attributes.position, q = g.attributes.normal;
  const influences = mesh.morphTargetInfluences ?? [];
  const dp = g.morphAttributes.position ?? [], dn = g.morphAttributes.normal ?? [];
  const normalMatrix = new THREE.Matrix3().getNormalMatrix(mesh.matrixWorld);
  const active = influences.map((w, t) => [w, t]).filter(([w]) => w !== 0);
  for (let i = 0; i < p.count; i++) {
    v.fromBufferAttribute(p, i);
    n.fromBufferAttribute(q, i);
    for (const [w, t] of active) {
      v.x += w * dp[t].getX(i); v.y += w * dp[t].getY(i); v.z += w * dp[t].getZ(i);
      if (dn[t]) { n.x += w * dn[t].getX(i); n.y += w * dn[t].getY(i); n.z += w * dn[t].getZ(i); }
    }
    v.applyMatrix4(mesh.matrixWorld);
    n.applyMatrix3(normalMatrix).normalize();
    pos.push(v.x, v.y, v.z);
    nrm.push(n.x, n.y, n.z);
  }
}

// The vertices of `meshes` as three shows them at `time` (only their own world matrices
// brought up to date: a book has thousands of nodes).
function shownAt(m, meshes, time) {
  m.mixer.setTime(time);
  const pos = [], nrm = [];
  for (const mesh of meshes) {
    mesh.updateWorldMatrix(true, false);
    blend(mesh, pos, nrm);
  }
  return { pos, nrm };
}

// The plain file's vertex each of the compressed file's `n` vertices matches: the same place
// at rest (within a tenth of a millimetre), the nearest normal there and half way through
// (the rim's vertices where two of its segments meet are alike at rest, and part as the page
// bends). -1 where none lies there.
function matching(rest, middle, n) {
  const match = [];
  for (let i = 0; i < n; i++) {
    let best = -1, bestScore = Infinity;
    for (let r = 0; r < n; r++) {
      const d = Math.hypot(rest[0].pos[3 * i] - rest[1].pos[3 * r], rest[0].pos[3 * i + 1] - rest[1].pos[3 * r + 1], rest[0].pos[3 * i + 2] - rest[1].pos[3 * r + 2]);
      if (d > 1e-4) continue;
      const dot = (s) => s[0].nrm[3 * i] * s[1].nrm[3 * r] + s[0].nrm[3 * i + 1] * s[1].nrm[3 * r + 1] + s[0].nrm[3 * i + 2] * s[1].nrm[3 * r + 2];
      const score = d + 1e-3 * (2 - dot(rest) - dot(middle));
      if (score < bestScore) [best, bestScore] = [r, score];
    }
    match.push(best);
  }
  return match;
}

// The worst distance and normal angle between what the two files show, vertex `i` of the
// first against its match of the second, folded into `worst` with `where`.
function compare(a, b, match, worst, where) {
  for (let i = 0; i < match.length; i++) {
    const r = match[i];
    if (r < 0) continue;
    const d = Math.hypot(a.pos[3 * i] - b.pos[3 * r], a.pos[3 * i + 1] - b.pos[3 * r + 1], a.pos[3 * i + 2] - b.pos[3 * r + 2]);
    const dot = a.nrm[3 * i] * b.nrm[3 * r] + a.nrm[3 * i + 1] * b.nrm[3 * r + 1] + a.nrm[3 * i + 2] * b.nrm[3 * r + 2];
    const angle = Math.acos(Math.min(1, Math.max(-1, dot))) * 180 / Math.PI;
    if (d > worst.position) Object.assign(worst, { position: d, positionAt: where });
    if (angle > worst.normal) Object.assign(worst, { normal: angle, normalAt: where });
  }
}

// A page: its animated mesh (one vertex set a primitive set that shares them) and its one
// animation.
async function loadPage(file) {
  const m = await loadFile(file);
  // Primitives sharing their vertices share three's attribute objects: one set each.
  m.sets = [];
  for (const mesh of m.meshes) {
    const g = mesh.geometry;
    if (!m.sets.some((s) => s.geometry.attributes.position === g.attributes.position && s.geometry.attributes.normal === g.attributes.normal)) {
      m.sets.push(mesh);
    }
  }
  if (m.clips.length !== 1) throw new Error(`${file}: ${m.clips.length} animations, want 1`);
  m.clip = m.clips[0];
  m.mixer.clipAction(m.clip).play();
  const track = m.clip.tracks.find((t) => t.name.endsWith('.morphTargetInfluences'));
  m.keys = track ? track.times.length : 0;
  return m;
}

async function page(o) {
  const [packed, plain] = [await loadPage(o.files[0]), await loadPage(o.files[1])];
  check(required(packed) && !required(plain), `${path.basename(packed.file)} requires EXT_meshopt_compression and ${path.basename(plain.file)} does not`);
  const count = (m) => m.sets.reduce((s, mesh) => s + mesh.geometry.attributes.position.count, 0);
  const targets = (m) => m.sets[0].morphTargetInfluences?.length ?? 0;
  check(count(packed) === count(plain) && targets(packed) === targets(plain) && packed.keys === plain.keys && packed.keys > 1,
    `three loads both: ${count(packed)} and ${count(plain)} vertices, ${targets(packed)} and ${targets(plain)} morph targets, ${packed.keys} and ${plain.keys} keys`);
  if (failures > 0) return;
  const shown = (m, time) => shownAt(m, m.sets, time);
  const duration = Math.max(packed.clip.duration, plain.clip.duration);
  const match = matching([shown(packed, 0), shown(plain, 0)], [shown(packed, duration / 2), shown(plain, duration / 2)], count(plain));
  const unmatched = match.filter((r) => r < 0).length;
  check(unmatched === 0, `every vertex of the compressed file lies where one of the plain file's does at rest (${unmatched} do not)`);
  if (failures > 0) return;
  const instants = Math.round(duration * o.rate) + 1;
  const worst = { position: 0, positionAt: 0, normal: 0, normalAt: 0 };
  for (let k = 0; k < instants; k++) {
    const time = Math.min(duration, k / o.rate);
    compare(shown(packed, time), shown(plain, time), match, worst, time);
  }
  check(worst.position <= o.tolerance,
    `at ${instants} instants (${o.rate} Hz) three shows every vertex within ${o.tolerance} m of the plain file's: at most ${worst.position.toExponential(2)} m (at ${worst.positionAt.toFixed(4)} s)`);
  check(worst.normal <= 1,
    `and every normal within 1 degree: at most ${worst.normal.toFixed(3)} degrees (at ${worst.normalAt.toFixed(4)} s)`);
}

// A number for each vertex attribute three made (one per accessor: meshes reading the same
// accessors share it).
const ids = new Map();
const id = (attribute) => {
  if (!ids.has(attribute)) ids.set(attribute, ids.size);
  return ids.get(attribute);
};

// The meshes a clip moves: those under a node one of its tracks drives, one per vertex set
// and parent (a leaf's three parts read the same vertices and hang from the same sheet), by
// the key that names that pair.
function moved(m, clip) {
  const out = new Map();
  for (const track of clip.tracks) {
    const { nodeName } = THREE.PropertyBinding.parseTrackName(track.name);
    const node = THREE.PropertyBinding.findNode(m.scene, nodeName);
    if (!node) throw new Error(`${m.file}: ${clip.name}: no node ${nodeName}`);
    node.traverse((x) => {
      if (x.isMesh) out.set(`${x.name}|${x.parent.name}`, x);
    });
  }
  const seen = new Set();
  return [...out.values()].filter((x) => {
    const key = `${id(x.geometry.attributes.position)}|${x.parent.uuid}`;
    return !seen.has(key) && seen.add(key);
  });
}

async function book(o) {
  tag = 'three_check --book';
  const [packed, plain] = [await loadFile(o.files[0]), await loadFile(o.files[1])];
  check(required(packed) && !required(plain), `${path.basename(packed.file)} requires EXT_meshopt_compression and ${path.basename(plain.file)} does not`);
  const names = (m) => m.clips.map((c) => c.name).join(',');
  const count = (m) => m.meshes.reduce((s, x) => s + x.geometry.attributes.position.count, 0);
  const targets = (m) => m.meshes.reduce((s, x) => s + (x.morphTargetInfluences?.length ?? 0), 0);
  check(names(packed) === names(plain) && packed.meshes.length === plain.meshes.length && count(packed) === count(plain) && targets(packed) === targets(plain),
    `three loads both: ${packed.clips.length} and ${plain.clips.length} clips, ${packed.meshes.length} and ${plain.meshes.length} meshes, ${count(packed)} and ${count(plain)} vertices, ${targets(packed)} and ${targets(plain)} morph target influences`);
  if (failures > 0) return;
  // Each vertex set matched once, in the first clip that moves it.
  const matches = new Map();
  let unmatched = 0, instants = 0, travel = 0;
  const worst = { position: 0, positionAt: '', normal: 0, normalAt: '' };
  for (let c = 0; c < packed.clips.length; c++) {
    const clips = [packed.clips[c], plain.clips[c]];
    const meshes = [moved(packed, clips[0]), moved(plain, clips[1])];
    const pairs = meshes[0].map((x) => [x, meshes[1].find((y) => y.name === x.name && y.parent.name === x.parent.name)]);
    if (pairs.some(([, y]) => !y)) {
      check(false, `${clips[0].name}: the plain book moves the same meshes`);
      return;
    }
    const actions = [packed, plain].map((m, k) => m.mixer.clipAction(clips[k]));
    actions.forEach((a) => { a.setLoop(THREE.LoopOnce); a.clampWhenFinished = true; a.play(); });
    const duration = Math.max(clips[0].duration, clips[1].duration);
    const shown = (time, [x, y]) => [shownAt(packed, [x], time), shownAt(plain, [y], time)];
    const rest = pairs.map((pair) => shown(0, pair));
    pairs.forEach((pair, p) => {
      const key = `${id(pair[0].geometry.attributes.position)}|${id(pair[1].geometry.attributes.position)}`;
      if (!matches.has(key)) {
        const match = matching(rest[p], shown(duration / 2, pair), pair[1].geometry.attributes.position.count);
        unmatched += match.filter((r) => r < 0).length;
        matches.set(key, match);
      }
    });
    const steps = Math.ceil(duration * o.rate);
    for (let k = 0; k <= steps; k++) {
      const time = Math.min(duration, k / o.rate);
      pairs.forEach((pair, p) => {
        const [a, b] = shown(time, pair);
        compare(a, b, matches.get(`${id(pair[0].geometry.attributes.position)}|${id(pair[1].geometry.attributes.position)}`), worst, `${clips[0].name} at ${time.toFixed(4)} s`);
        for (let i = 0; i < b.pos.length; i += 3) {
          const s = rest[p][1].pos;
          travel = Math.max(travel, Math.hypot(b.pos[i] - s[i], b.pos[i + 1] - s[i + 1], b.pos[i + 2] - s[i + 2]));
        }
      });
      instants += 1;
    }
    actions.forEach((a) => a.stop());
  }
  check(unmatched === 0, `every vertex of the compressed book lies where one of the plain book's does at rest (${unmatched} do not)`);
  if (failures > 0) return;
  check(travel > 0.05, `what the clips move travels up to ${travel.toFixed(3)} m (the check sees motion)`);
  check(worst.position <= o.tolerance,
    `at ${instants} instants of ${packed.clips.length} clips (${o.rate} Hz) three shows every vertex the clip moves within ${o.tolerance} m of the plain book's: at most ${worst.position.toExponential(2)} m (${worst.positionAt})`);
  check(worst.normal <= 1,
    `and every normal within 1 degree: at most ${worst.normal.toFixed(3)} degrees (${worst.normalAt})`);
}

async function main() {
  const o = parseArgs(process.argv.slice(2));
  await MeshoptDecoder.ready;
  await (o.book ? book(o) : page(o));
  process.exit(failures > 0 ? 1 : 0);
}

main().catch((e) => {
  console.error(`three_check.mjs: ${e.message ?? e}`);
  process.exit(1);
});
