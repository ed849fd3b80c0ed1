#!/usr/bin/env node
// Headless check that pagecurl's GLSL shader library computes on the GPU what the CPU kernel
// exports: every vertex (front, back and rim) of every frame of every built-in turn, and of a
// keyframed turn and other placements, against pagecurl's own OBJ frames.
//
//   npm ci --prefix scripts/web_check
//   node scripts/web_check/gpu.mjs --pagecurl target/release/pagecurl [--break sign|builtin-trig]
//        [--timeout S]
//   node scripts/web_check/gpu.mjs --job --pagecurl BIN [--break ...] [--expect-fail REGEX]
//        [--job ...]...
//
// For each case it exports an OBJ sequence (positions and normals in their shortest
// round-trip form, so the CPU kernel's float32 values exactly; the curl parameters from the
// sidecar) and emits the GLSL library with the same placement (`pagecurl shader --lang
// glsl`). The page (gpu.html) builds a WebGL 2 program from the library, runs every frame's
// curl through it with transform feedback (rasterizer off) and compares what comes back with
// the OBJ frames: positions must be within 1e-6 page heights and normals within 1e-5. The
// figures are printed as info lines.
//
// --break makes the check fail on purpose, to show that it can: `sign` flips one sign in the
// library (the apex's offset, y − Ay becomes y + Ay), `builtin-trig` replaces the library's
// own sine, cosine and arctangent by GLSL's built-in ones.
//
// Serves gpu.html (and ../browser/page.mjs) and the cases from a local HTTP server on
// 127.0.0.1, in Debian's Chromium (headless, --disable-gpu: WebGL 2 is SwiftShader) through
// playwright-core. With --job, one Chromium runs every job (see runJobs in
// ../browser/runner.mjs; scripts/web_check/web.mjs runs them beside the web example's).
// Exit status: 0 every check passed (with jobs: every job passed, or failed as it should),
// 1 a check failed, 2 usage error.

import path from 'node:path';
import fs from 'node:fs';
import os from 'node:os';
import { execFileSync } from 'node:child_process';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { usageFor, requireInstalled, startServer, runPage, checksOf, runJobs, isMain } from '../browser/runner.mjs';

const HERE = path.dirname(fileURLToPath(import.meta.url));
const REPO = path.resolve(HERE, '..', '..');
const usage = usageFor('usage: node gpu.mjs --pagecurl BIN [--break sign|builtin-trig] [--timeout SECONDS]');

// name | export options (the shader takes the placement ones: --orientation, --direction,
// --thickness).
const CASES = [
  ['default turn', []],
  ['flick', ['--turn', 'flick']],
  ['lazy', ['--turn', 'lazy']],
  ['keyframed turn', ['--turn', path.join(REPO, 'fixtures', 'turn-example.toml')]],
  ['right to left, upright, 1.5 mm', ['--direction', 'rtl', '--orientation', 'upright', '--thickness', '1.5']],
  ['bare sheet on A4', ['--thickness', '0', '--paper', 'a4']],
];
const PLACEMENT = new Set(['--direction', '--orientation', '--thickness']);

// One sign flipped, or the built-in functions: each must make the check fail.
const BREAKS = {
  sign: (glsl) => replaceOnce(glsl, 'float dy = (page_xy.y - curl.y);', 'float dy = (page_xy.y + curl.y);'),
  'builtin-trig': (glsl) => replaceOnce(
    replaceOnce(glsl, 'vec2 pagecurl_sin_cos(float v) {', 'vec2 pagecurl_sin_cos(float v) {\n    return vec2(sin(v), cos(v));'),
    'float pagecurl_atan(float y, float x) {', 'float pagecurl_atan(float y, float x) {\n    return atan(y, x);'),
};

function replaceOnce(text, from, to) {
  const at = text.indexOf(from);
  if (at < 0 || text.indexOf(from, at + 1) >= 0) throw new Error(`the library does not hold exactly one ${JSON.stringify(from)}`);
  return text.slice(0, at) + to + text.slice(at + from.length);
}

function parseArgs(argv) {
  const opts = { pagecurl: null, break: null, timeout: 300 };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const value = () => { if (i + 1 >= argv.length) usage(`${a} needs a value`); return argv[++i]; };
    if (a === '--pagecurl') opts.pagecurl = value();
    else if (a === '--break') opts.break = value();
    else if (a === '--timeout') opts.timeout = Number(value());
    else if (a === '-h' || a === '--help') usage();
    else usage(`unexpected argument ${a}`);
  }
  if (!opts.pagecurl) usage('missing --pagecurl BIN');
  if (opts.break !== null && !Object.hasOwn(BREAKS, opts.break)) usage('--break must be sign or builtin-trig');
  if (!(opts.timeout > 0)) usage('--timeout must be positive');
  return opts;
}

// The positions and normals of one OBJ frame, in file order.
function readObj(file) {
  const v = [], vn = [];
  for (const line of fs.readFileSync(file, 'utf8').split('\n')) {
    if (line.startsWith('v ')) v.push(line.slice(2).trim().split(/\s+/).map(Number));
    else if (line.startsWith('vn ')) vn.push(line.slice(3).trim().split(/\s+/).map(Number));
  }
  return { v, vn };
}

// Exports a case and emits its shader: the page, the frames' curl parameters and the CPU
// kernel's vertices (float32: frame-major, then vertex, then x y z nx ny nz).
function prepare(bin, dir, [name, options], breakWith) {
  fs.mkdirSync(dir, { recursive: true });
  execFileSync(bin, ['export', '-o', path.join(dir, 'page.obj'), '--quiet', ...options]);
  const sidecar = JSON.parse(fs.readFileSync(path.join(dir, 'page.json'), 'utf8'));
  const placement = [];
  for (let i = 0; i < options.length; i += 2) if (PLACEMENT.has(options[i])) placement.push(options[i], options[i + 1]);
  let glsl = execFileSync(bin, ['shader', '--lang', 'glsl', ...placement], { encoding: 'utf8' });
  if (breakWith) glsl = breakWith(glsl);
  const f = sidecar.frames;
  const frames = sidecar.files.map((file, k) => readObj(path.join(dir, file)));
  const vertices = frames[0].v.length;
  const expected = new Float32Array(frames.length * vertices * 6);
  frames.forEach(({ v, vn }, k) => {
    if (v.length !== vertices || vn.length !== vertices) throw new Error(`${name}: frame ${k + 1} has ${v.length} positions and ${vn.length} normals`);
    for (let i = 0; i < vertices; i++) expected.set([...v[i], ...vn[i]], (k * vertices + i) * 6);
  });
  return {
    meta: {
      name, options: options.join(' '), page: sidecar.page, direction: sidecar.direction, orientation: sidecar.orientation,
      vertices, curls: f.theta.map((theta, k) => [theta, f.apex_y[k], f.rotation[k]]),
    },
    glsl, expected,
  };
}

// Reads and checks one job's arguments.
function readJob(argv) {
  const opts = parseArgs(argv);
  requireInstalled(HERE, ['playwright-core']);
  return opts;
}

// Runs one job in the browser; returns its report.
async function run(browser, opts) {
  const started = Date.now();
  const tmp = fs.mkdtempSync(path.join(os.tmpdir(), 'pagecurl-gpu-'));
  let result;
  try {
    const cases = CASES.map((c, i) => prepare(opts.pagecurl, path.join(tmp, `case-${i}`), c, opts.break && BREAKS[opts.break]));
    // What the page reads: the cases' shaders, their CPU frames and what they are.
    const files = new Map([['/cases.json', JSON.stringify(cases.map((c) => c.meta))]]);
    cases.forEach((c, i) => {
      files.set(`/case-${i}.glsl`, c.glsl);
      files.set(`/case-${i}.bin`, Buffer.from(c.expected.buffer));
    });
    for (const [p, body] of files) fs.writeFileSync(path.join(tmp, p.slice(1)), body);
    const server = await startServer(HERE, (p) => {
      if (p === '/gpu.html') return path.join(HERE, 'gpu.html');
      return files.has(p) ? path.join(tmp, p.slice(1)) : null;
    });
    result = await runPage(browser, server, '/gpu.html', { timeout: opts.timeout, polling: 200, onConsole: (m, problems) => {
      if (m.type() === 'error') problems.push(`console error: ${m.text()}`);
    } });
  } finally {
    fs.rmSync(tmp, { recursive: true, force: true });
  }
  const checks = checksOf(result);
  const info = [...(result.state?.info?.lines ?? []), `WebGL: ${result.state?.info?.webgl ?? 'unknown'}`];
  const broken = opts.break ? ` (broken on purpose: ${opts.break})` : '';
  return { title: `GPU check of the GLSL shader library against the CPU kernel${broken}`, checks, notes: result.notes, info, written: [], started };
}

// The check, for scripts/web_check/web.mjs to run beside the example's.
export const gpuCheck = { prepare: readJob, run };

if (isMain(import.meta.url)) runJobs(chromium, { gpu: gpuCheck }).catch((e) => { console.error(`gpu.mjs: ${e.stack ?? e}`); process.exit(1); });
