#!/usr/bin/env node
// three.js reads a `pagecurl export --compress` file as it reads the uncompressed one: both
// loaded in Node by three's own GLTFLoader (the compressed one through three's
// MeshoptDecoder), both played by three's AnimationMixer, and the vertices three computes
// compared at every instant.
//
//   npm ci --prefix scripts/compress_bench
//   node scripts/compress_bench/three_check.mjs COMPRESSED.glb PLAIN.glb [--rate HZ] [--tolerance M]
//
// PLAIN.glb is the same export without --compress. Both must hold one animated mesh (its
// primitives sharing their vertices, or a bare sheet's two vertex sets) and no images. At
// every instant k / rate (default 240 Hz) the mixer sets the morph target influences, and the
// positions are blended on the CPU as three's vertex shader blends them (base + Σ influence ×
// target, three's morphTargetsRelative), then placed by the mesh's world matrix. Each vertex
// of the compressed file is matched with the plain file's vertex at the same place at rest
// with the nearest normal, there and half way through the turn (the writer stores vertices in
// another order). Checks, one line each: the file needs
// EXT_meshopt_compression; three loads both with the same vertices, targets and keys; at
// every instant no vertex is more than --tolerance metres (default 1e-5: the default page's
// positions are rounded to 2^-18 m, and the cubic blend weighs a few keys) from the plain
// file's, nor a normal more than 1 degree.
// Exit status: 0 every check passed, 1 a check failed (or a file could not be read), 2 usage.

import fs from 'node:fs';
import path from 'node:path';
import * as THREE from 'three';
import { GLTFLoader } from 'three/examples/jsm/loaders/GLTFLoader.js';
import { MeshoptDecoder } from 'three/examples/jsm/libs/meshopt_decoder.module.js';

const USAGE = 'usage: node three_check.mjs COMPRESSED.glb PLAIN.glb [--rate HZ] [--tolerance M]';

function usage(message) {
  console.error(`three_check.mjs: ${message}\n${USAGE}`);
  process.exit(2);
}

function parseArgs(argv) {
  const o = { files: [], rate: 240, tolerance: 1e-5 };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const value = () => (i + 1 < argv.length ? argv[++i] : usage(`${a} needs a value`));
    if (a === '--rate') o.rate = Number(value());
    else if (a === '--tolerance') o.tolerance = Number(value());
    else if (a.startsWith('-')) usage(`unknown option ${a}`);
    else o.files.push(a);
  }
  if (o.files.length !== 2) usage('give the compressed file and the plain one');
  if (!(o.rate > 0)) usage('--rate must be a positive number');
  if (!(o.tolerance > 0)) usage('--tolerance must be a positive number of metres');
  return o;
}

let failures = 0;
function check(ok, what) {
  console.log(`[three_check] ${ok ? 'ok  ' : 'FAIL'} ${what}`);
  if (!ok) failures += 1;
}

// The file as three loads it: its JSON's extensions, the animated meshes (with their vertex
// sets, each counted once) and the mixer playing its one animation.
async function load(file) {
  const bytes = fs.readFileSync(file);
  const json = JSON.parse(bytes.subarray(20, 20 + bytes.readUInt32LE(12)).toString('utf8'));
  const loader = new GLTFLoader().setMeshoptDecoder(MeshoptDecoder);
  const buffer = bytes.buffer.slice(bytes.byteOffset, bytes.byteOffset + bytes.byteLength);
  const gltf = await new Promise((resolve, reject) => loader.parse(buffer, '', resolve, reject));
  gltf.scene.updateMatrixWorld(true);
  const meshes = [];
  gltf.scene.traverse((o) => { if (o.isMesh) meshes.push(o); });
  // Primitives sharing their vertices share three's attribute objects: one set each.
  const sets = [];
  for (const mesh of meshes) {
    const g = mesh.geometry;
    if (!sets.some((s) => s.geometry.attributes.position === g.attributes.position && s.geometry.attributes.normal === g.attributes.normal)) {
      sets.push(mesh);
    }
  }
  if (gltf.animations.length !== 1) throw new Error(`${file}: ${gltf.animations.length} animations, want 1`);
  const mixer = new THREE.AnimationMixer(gltf.scene);
  const clip = gltf.animations[0];
  mixer.clipAction(clip).play();
  const track = clip.tracks.find((t) => t.name.endsWith('.morphTargetInfluences'));
  return { file, json, sets, mixer, clip, keys: track ? track.times.length : 0 };
}

// Every vertex's position and unit normal at `time`, world space, set after set.
function shownAt(m, time) {
  m.mixer.setTime(time);
  const pos = [], nrm = [];
  const v = new THREE.Vector3(), n = new THREE.Vector3();
  for (const mesh of m.sets) {
    const g = mesh.geometry, p = g.attributes.position, q = g.attributes.normal;
    const influences = mesh.morphTargetInfluences;
    const dp = g.morphAttributes.position ?? [], dn = g.morphAttributes.normal ?? [];
    const normalMatrix = new THREE.Matrix3().getNormalMatrix(mesh.matrixWorld);
    for (let i = 0; i < p.count; i++) {
      v.fromBufferAttribute(p, i);
      n.fromBufferAttribute(q, i);
      influences.forEach((w, t) => {
        if (w === 0) return;
        v.x += w * dp[t].getX(i); v.y += w * dp[t].getY(i); v.z += w * dp[t].getZ(i);
        if (dn[t]) { n.x += w * dn[t].getX(i); n.y += w * dn[t].getY(i); n.z += w * dn[t].getZ(i); }
      });
      v.applyMatrix4(mesh.matrixWorld);
      n.applyMatrix3(normalMatrix).normalize();
      pos.push(v.x, v.y, v.z);
      nrm.push(n.x, n.y, n.z);
    }
  }
  return { pos, nrm };
}

async function main() {
  const o = parseArgs(process.argv.slice(2));
  await MeshoptDecoder.ready;
  const [packed, plain] = [await load(o.files[0]), await load(o.files[1])];
  const required = (m) => (m.json.extensionsRequired ?? []).includes('EXT_meshopt_compression');
  check(required(packed) && !required(plain), `${path.basename(packed.file)} requires EXT_meshopt_compression and ${path.basename(plain.file)} does not`);
  const count = (m) => m.sets.reduce((s, mesh) => s + mesh.geometry.attributes.position.count, 0);
  const targets = (m) => m.sets[0].morphTargetInfluences?.length ?? 0;
  check(count(packed) === count(plain) && targets(packed) === targets(plain) && packed.keys === plain.keys && packed.keys > 1,
    `three loads both: ${count(packed)} and ${count(plain)} vertices, ${targets(packed)} and ${targets(plain)} morph targets, ${packed.keys} and ${plain.keys} keys`);
  if (failures > 0) process.exit(1);
  // Match every vertex at rest: the same place (within a tenth of a millimetre), the
  // nearest normal there and half way through the turn (the rim's vertices where two of its
  // segments meet are alike at rest, and part as the page bends).
  const rest = [shownAt(packed, 0), shownAt(plain, 0)];
  const half = Math.max(packed.clip.duration, plain.clip.duration) / 2;
  const middle = [shownAt(packed, half), shownAt(plain, half)];
  const n = count(plain);
  const match = [];
  let unmatched = 0;
  for (let i = 0; i < n; i++) {
    let best = -1, bestScore = Infinity;
    for (let r = 0; r < n; r++) {
      const d = Math.hypot(rest[0].pos[3 * i] - rest[1].pos[3 * r], rest[0].pos[3 * i + 1] - rest[1].pos[3 * r + 1], rest[0].pos[3 * i + 2] - rest[1].pos[3 * r + 2]);
      if (d > 1e-4) continue;
      const dot = (s) => s[0].nrm[3 * i] * s[1].nrm[3 * r] + s[0].nrm[3 * i + 1] * s[1].nrm[3 * r + 1] + s[0].nrm[3 * i + 2] * s[1].nrm[3 * r + 2];
      const score = d + 1e-3 * (2 - dot(rest) - dot(middle));
      if (score < bestScore) [best, bestScore] = [r, score];
    }
    if (best < 0) unmatched += 1;
    match.push(Math.max(best, 0));
  }
  check(unmatched === 0, `every vertex of the compressed file lies where one of the plain file's does at rest (${unmatched} do not)`);
  if (failures > 0) process.exit(1);
  const duration = Math.max(packed.clip.duration, plain.clip.duration);
  const instants = Math.round(duration * o.rate) + 1;
  let worst = { position: 0, positionAt: 0, normal: 0, normalAt: 0 };
  for (let k = 0; k < instants; k++) {
    const time = Math.min(duration, k / o.rate);
    const [a, b] = [shownAt(packed, time), shownAt(plain, time)];
    for (let i = 0; i < n; i++) {
      const r = match[i];
      const d = Math.hypot(a.pos[3 * i] - b.pos[3 * r], a.pos[3 * i + 1] - b.pos[3 * r + 1], a.pos[3 * i + 2] - b.pos[3 * r + 2]);
      const dot = a.nrm[3 * i] * b.nrm[3 * r] + a.nrm[3 * i + 1] * b.nrm[3 * r + 1] + a.nrm[3 * i + 2] * b.nrm[3 * r + 2];
      const angle = Math.acos(Math.min(1, Math.max(-1, dot))) * 180 / Math.PI;
      if (d > worst.position) worst = { ...worst, position: d, positionAt: time };
      if (angle > worst.normal) worst = { ...worst, normal: angle, normalAt: time };
    }
  }
  check(worst.position <= o.tolerance,
    `at ${instants} instants (${o.rate} Hz) three shows every vertex within ${o.tolerance} m of the plain file's: at most ${worst.position.toExponential(2)} m (at ${worst.positionAt.toFixed(4)} s)`);
  check(worst.normal <= 1,
    `and every normal within 1 degree: at most ${worst.normal.toFixed(3)} degrees (at ${worst.normalAt.toFixed(4)} s)`);
  process.exit(failures > 0 ? 1 : 0);
}

main().catch((e) => {
  console.error(`three_check.mjs: ${e.message ?? e}`);
  process.exit(1);
});
