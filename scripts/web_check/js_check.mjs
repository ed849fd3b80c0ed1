#!/usr/bin/env node
// Checks web/pagecurl.js against pagecurl itself, in Node (no browser, no packages):
//
//   node scripts/web_check/js_check.mjs --pagecurl target/release/pagecurl [--break slope]
//
// - the curves: for each built-in turn and the example keyframe files, on two page sizes,
//   turnParams() on the curves `pagecurl curves --json` prints must give the curl parameters
//   an export of that turn writes in its sidecar (101 frames), within 1e-12;
// - the curl: facePosition() (float64) must give the front and back vertices of the OBJ
//   frames (the CPU kernel, float32) within 1e-6 page heights, normals within 1e-5;
// - the drag solver, as src/motion/drag.rs is tested: along() and free() give back every frame of
//   every built-in turn from its corner (free() the same θ, Ay and ρ where the page is
//   curled), and free() keeps every rule for 1000 random poses and 1000 random pointers,
//   including ones below the book and out of reach, which it flags.
//
// --break slope makes it fail on purpose: the keyframed turn's θ curve has its slope at the
// second key changed by 1% before it is evaluated.
// Exit status: 0 every check passed, 1 a check failed, 2 usage error.

import path from 'node:path';
import fs from 'node:fs';
import os from 'node:os';
import { execFileSync } from 'node:child_process';
import { fileURLToPath } from 'node:url';
import { usageFor, report } from '../browser/runner.mjs';
import * as pc from '../../web/pagecurl.js';

const HERE = path.dirname(fileURLToPath(import.meta.url));
const REPO = path.resolve(HERE, '..', '..');
const usage = usageFor('usage: node js_check.mjs --pagecurl BIN [--break slope]');

const TURNS = ['default', 'flick', 'lazy', path.join(REPO, 'fixtures', 'turn-example.toml'), path.join(REPO, 'fixtures', 'turn-example.json')];
const SIZES = [[], ['--paper', 'a4']];

function parseArgs(argv) {
  const opts = { pagecurl: null, break: null };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const value = () => { if (i + 1 >= argv.length) usage(`${a} needs a value`); return argv[++i]; };
    if (a === '--pagecurl') opts.pagecurl = value();
    else if (a === '--break') opts.break = value();
    else if (a === '-h' || a === '--help') usage();
    else usage(`unexpected argument ${a}`);
  }
  if (!opts.pagecurl) usage('missing --pagecurl BIN');
  if (opts.break !== null && opts.break !== 'slope') usage('--break must be slope');
  return opts;
}

function readObj(file) {
  const v = [], vn = [];
  for (const line of fs.readFileSync(file, 'utf8').split('\n')) {
    if (line.startsWith('v ')) v.push(line.slice(2).trim().split(/\s+/).map(Number));
    else if (line.startsWith('vn ')) vn.push(line.slice(3).trim().split(/\s+/).map(Number));
  }
  return { v, vn };
}

const exp = (x) => x.toExponential(2);
const short = (turn) => path.basename(turn);

function main() {
  const opts = parseArgs(process.argv.slice(2));
  const started = Date.now();
  const checks = [], info = [];
  const check = (name, ok, detail = '') => { checks.push({ name, ok: !!ok, detail }); return !!ok; };
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'pagecurl-js-'));
  try {
    const run = (...args) => execFileSync(opts.pagecurl, args, { encoding: 'utf8' });
    for (const turn of TURNS) {
      const curves = JSON.parse(run('curves', '--turn', turn, '--json'));
      if (opts.break === 'slope' && curves.kind === 'keyframes') curves.slopes.theta_deg[1] *= 1.01;
      for (const sizeArgs of SIZES) {
        const name = `${short(turn)}${sizeArgs.length ? ` on ${sizeArgs[1]}` : ''}`;
        // The curves at 101 instants, as the export's sidecar has them.
        const dir = path.join(tmp, `${TURNS.indexOf(turn)}-${sizeArgs.length}`);
        fs.mkdirSync(dir);
        run('export', '-o', path.join(dir, 'page.obj'), '--quiet', '--turn', turn, '--grid', '1x1', '--frames', '101', ...sizeArgs);
        const side = JSON.parse(fs.readFileSync(path.join(dir, 'page.json'), 'utf8'));
        const size = { width: side.page.width, height: side.page.height };
        const f = side.frames;
        let worst = { e: -1 }, exact = 0;
        f.t.forEach((t, k) => {
          const p = pc.turnParams(curves, t, size);
          const e = Math.max(Math.abs(p.theta - f.theta[k]), Math.abs(p.apexY - f.apex_y[k]) / size.height, Math.abs(p.rotation - f.rotation[k]));
          if (p.theta === f.theta[k] && p.apexY === f.apex_y[k] && p.rotation === f.rotation[k]) exact++;
          if (!(e <= worst.e)) worst = { e: Number.isNaN(e) ? Infinity : e, t };
        });
        check(`${name}: turnParams() gives the export's θ, Ay and ρ at all ${f.t.length} frames, within 1e-12`, worst.e <= 1e-12,
          `largest difference ${exp(worst.e)} (θ, ρ in radians, Ay in page heights) at t = ${worst.t}; ${exact} frames bit for bit`);
        if (sizeArgs.length === 0 && !turn.endsWith('.json')) {
          // The curl: JS in float64 against the CPU kernel's float32 frames.
          const seq = path.join(dir, 'seq');
          fs.mkdirSync(seq);
          run('export', '-o', path.join(seq, 'page.obj'), '--quiet', '--turn', turn);
          const s = JSON.parse(fs.readFileSync(path.join(seq, 'page.json'), 'utf8'));
          const { cols, rows, thickness } = s.page;
          let pos = 0, nrm = 0;
          s.files.forEach((file, k) => {
            const { v, vn } = readObj(path.join(seq, file));
            const params = { theta: s.frames.theta[k], apexY: s.frames.apex_y[k], rotation: s.frames.rotation[k] };
            [1, -1].forEach((sd, face) => {
              for (let j = 0; j <= rows; j++) for (let i = 0; i <= cols; i++) {
                const idx = face * (cols + 1) * (rows + 1) + j * (cols + 1) + i;
                const x = Math.fround(size.width * i / cols), y = Math.fround(size.height * j / rows);
                const { position, normal } = pc.facePosition(x, y, params, { thickness }, sd);
                pos = Math.max(pos, Math.hypot(...position.map((c, a) => c - v[idx][a])) / size.height);
                nrm = Math.max(nrm, Math.hypot(...normal.map((c, a) => c - vn[idx][a])));
              }
            });
          });
          check(`${name}: facePosition() gives the OBJ frames' front and back vertices within 1e-6 page heights, normals within 1e-5`,
            pos <= 1e-6 && nrm <= 1e-5, `largest ${exp(pos)} page heights, normals ${exp(nrm)}, over ${s.files.length} frames`);
          info.push(`${name}: curves ${exp(worst.e)}, curl ${exp(pos)} page heights (normals ${exp(nrm)}) against the CPU kernel`);
        }
        if (curves.kind === 'built-in' && sizeArgs.length === 0) dragRoundTrip(name, curves, size, f, check);
      }
    }
    dragProperties(check);
  } finally {
    fs.rmSync(tmp, { recursive: true, force: true });
  }
  const broken = opts.break ? ` (broken on purpose: ${opts.break})` : '';
  report({ title: `web/pagecurl.js against pagecurl${broken}`, checks, notes: [], info, written: [], started });
}

// Parameters → corner → parameters, on every frame pagecurl wrote.
function dragRoundTrip(name, curves, size, f, check) {
  let alongT = 0, missed = [], broke = [], offAngle = 0, offApex = 0;
  f.t.forEach((t, k) => {
    const params = { theta: f.theta[k], apexY: f.apex_y[k], rotation: f.rotation[k] };
    const c = pc.corner(size, params);
    const a = pc.along(curves, size, c);
    if (!a.reached) missed.push(`along at t = ${t}`);
    alongT = Math.max(alongT, Math.abs(a.t - t));
    const g = pc.free(size, c);
    if (!g.reached) missed.push(`free at t = ${t}`);
    const rule = pc.checkPose(size, g.params);
    if (rule) broke.push(`t = ${t}: ${rule}`);
    if (!pc.isFlat(params) && params.theta < pc.FLAT_THETA - 0.01) {
      offAngle = Math.max(offAngle, Math.abs(g.params.theta - params.theta), Math.abs(g.params.rotation - params.rotation));
      offApex = Math.max(offApex, Math.abs(g.params.apexY - params.apexY) / size.height);
    }
  });
  check(`${name}: along() and free() reach the corner of every frame, along() at its own t (within 1e-6)`, missed.length === 0 && alongT <= 1e-6,
    `${missed.length ? `missed: ${missed.slice(0, 3).join(', ')}; ` : ''}largest |Δt| ${exp(alongT)}`);
  check(`${name}: free() gives back the frame's θ and ρ within 1e-7 and Ay within 1e-6 page heights where the page is curled, keeping every rule`,
    broke.length === 0 && offAngle <= 1e-7 && offApex <= 1e-6,
    `${broke.length ? `broke: ${broke.slice(0, 3).join(', ')}; ` : ''}largest difference θ, ρ ${exp(offAngle)} rad, Ay ${exp(offApex)} page heights`);
}

// free() keeps every rule wherever the pointer is, and says when it is out of reach.
function dragProperties(check) {
  const size = pc.DEFAULT_SIZE, w = size.width, h = size.height;
  let state = 0x9e3779b97f4a7c15n;
  const random = () => {
    state ^= (state << 13n) & 0xffffffffffffffffn;
    state ^= state >> 7n;
    state ^= (state << 17n) & 0xffffffffffffffffn;
    return Number(state >> 11n) / 2 ** 53;
  };
  let missed = 0, broke = [];
  for (let i = 0; i < 1000; i++) {
    const apexY = -(0.05 + 10 * random()) * h;
    const lo = pc.halfTurnTheta(w, apexY);
    const theta = lo + (pc.FLAT_THETA - lo) * (0.02 + 0.98 * random());
    const rotation = (Math.PI - pc.cornerElevation(w, theta, apexY)) * random();
    const g = pc.free(size, pc.corner(size, { theta, apexY, rotation }));
    if (!g.reached) missed++;
    const rule = pc.checkPose(size, g.params);
    if (rule) broke.push(rule);
  }
  check('free() reaches the corner of 1000 random poses that keep the rules, keeping them', missed === 0 && broke.length === 0,
    `${missed} missed, ${broke.length} broke a rule`);
  let wrongFlag = 0, outside = 0;
  broke = [];
  for (let i = 0; i < 1000; i++) {
    const pointer = [(random() * 2 - 1) * 1.5 * w, (random() * 1.5 - 0.25) * h, (random() * 1.25 - 0.25) * 1.5 * w];
    const g = pc.free(size, pointer);
    const rule = pc.checkPose(size, g.params);
    if (rule) broke.push(`${pointer.map(exp)}: ${rule}`);
    const at = Math.hypot(g.corner[0] - pointer[0], g.corner[1] - pointer[1], g.corner[2] - pointer[2]) <= 1e-9 * h;
    if (g.reached !== at || ((pointer[2] < -1e-9 || Math.hypot(...pointer) > w + 1e-9) && g.reached)) wrongFlag++;
    if (!g.reached) outside++;
  }
  check('free() keeps every rule for 1000 random pointers (below the book and out of reach too) and flags those it cannot reach',
    broke.length === 0 && wrongFlag === 0 && outside > 500, `${broke.length} broke a rule${broke.length ? ` (${broke[0]})` : ''}, ${wrongFlag} flagged wrongly, ${outside} out of reach`);
}

main();
