#!/usr/bin/env node
// Headless check that Babylon.js's glTF loader loads and plays a pagecurl glTF export the way
// the glTF specification says it must.
//
//   npm ci --prefix scripts/babylon_check
//   node scripts/babylon_check/check.mjs out/page.glb|out/page.gltf [--screenshot OUT.png]
//        [--frames N] [--fps F] [--interpolation cubic|linear|step] [--size WxH]
//        [--direction ltr|rtl] [--reverse] [--thickness MM] [--orientation flat|upright]
//        [--prints] [--obj-dir DIR [--obj-stem STEM]] [--rate HZ] [--tolerance H]
//        [--reference REF.glb [--max-error E]]
//        [--morph-storage texture|attributes] [--no-render] [--timeout S]
//   node scripts/babylon_check/check.mjs --job PAGE.glb [OPTIONS] [--expect-fail REGEX]
//        [--job PAGE.glb [OPTIONS] ...]... | --jobs JOBS.json
//
// With --job, one run checks many exports in one Chromium: each --job is followed by that
// job's arguments, as above (a job's page opens in a browser context of its own, with its
// own --timeout), and --expect-fail REGEX marks a job that must fail, with a line of its
// report matching REGEX; --jobs reads jobs from a JSON file ([{"args": [...],
// "expect_fail": "..."}]). See runJobs in ../browser/runner.mjs.
//
// --frames (keys), --fps, --interpolation, --size, --direction, --reverse, --thickness and
// --orientation are what the file is expected to hold; each one left out is taken from the
// file itself (its keys and interpolation from its sampler, the rest from its
// mesh.extras.pagecurl), and each one given must agree with it (--size takes pagecurl's
// units: 0.21x0.297, 210mmx297mm). --prints says the export was printed with
// `--front fixtures/front.png --back fixtures/back.jpg` (64 × 96 images); without it no
// material may have a texture. --obj-dir names the folder of an OBJ sequence exported with
// the same options (STEM_0001.obj …, STEM defaults to page): Babylon's frames are then also
// compared with pagecurl's own frames (for a file of evenly spaced keys, one a frame).
// --reference REF.glb is the exact turn, the same export with a key every 1/HZ s (`pagecurl
// export -o REF.glb OPTIONS --frames 241 --fps 240 --interpolation step` for a turn of 1 s):
// what Babylon's GPU shows at HZ instants a second and halfway between every two keys must
// then stay within E of it, in the paper's stretch and in page heights (E: --max-error, else
// the file's own bound, else 1e-3). --rate (default 240) is how many times per second of
// playback the animation is sampled between keys; --tolerance (default 1e-6) the largest
// position difference allowed, in page heights. --morph-storage attributes makes Babylon keep
// the targets as vertex attributes, as it does on a device with fewer array texture layers
// than targets (default: texture, its choice on WebGL2). With --screenshot OUT.png Babylon's
// render of the middle of the turn goes to OUT.png.
//
// Serves index.html (and ../browser/page.mjs, ../browser/gltf.mjs), Babylon (babylon.mjs and the
// modules it imports, bundled once by esbuild into node_modules/.cache), the export (and, for
// a .gltf, exactly the buffers and images it names), the reference and the OBJ frames from a local HTTP
// server on 127.0.0.1, opens the page in Debian's Chromium (headless, --disable-gpu: WebGL2
// is SwiftShader) through playwright-core, and prints one line per check. Any request to
// another origin is refused. The server, the browser and the report are
// ../browser/runner.mjs, shared with scripts/threejs_check. CHROMIUM=/path overrides
// /usr/bin/chromium.
// Exit status: 0 every check passed (with jobs: every job passed, or failed as it should), 1
// a check failed (or the page broke), 2 usage error.

import fs from 'node:fs';
import fsp from 'node:fs/promises';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import crypto from 'node:crypto';
import { chromium } from 'playwright-core';
import { usageFor, parseArgs, requireInstalled, existingFile, startServer, runPage, checksOf, writeScreenshots, runJobs } from '../browser/runner.mjs';

const HERE = path.dirname(fileURLToPath(import.meta.url));
const MODULES = ['@babylonjs/core', '@babylonjs/loaders', 'esbuild', 'playwright-core'];

const usage = usageFor('usage: node check.mjs PAGE.glb|PAGE.gltf [--screenshot OUT.png] [--frames N] [--fps F] ' +
  '[--interpolation linear|step] [--size WxH] [--direction ltr|rtl] [--reverse] [--thickness MM] ' +
  '[--orientation flat|upright] [--prints] [--obj-dir DIR [--obj-stem STEM]] [--rate HZ] [--tolerance H] [--reference REF.glb [--max-error E]] ' +
  '[--morph-storage texture|attributes] [--no-render] [--timeout SECONDS]');

// null: take it from the file's extras.
const DEFAULTS = { frames: null, fps: null, interpolation: null, width: null, height: null, direction: null, reverse: null,
  thickness: null, orientation: null, objDir: null, objStem: 'page', rate: 240, tolerance: 1e-6, storage: 'texture', timeout: 180,
  reference: null, maxError: null };
const OPTIONS = {
  '--orientation': (o, value) => { o.orientation = value().toLowerCase(); },
  '--obj-dir': (o, value) => { o.objDir = value(); },
  '--obj-stem': (o, value) => { o.objStem = value(); },
  '--rate': (o, value) => { o.rate = Number(value()); },
  '--tolerance': (o, value) => { o.tolerance = Number(value()); },
  '--morph-storage': (o, value) => { o.storage = value().toLowerCase(); },
  '--reference': (o, value) => { o.reference = value(); },
  '--max-error': (o, value) => { o.maxError = Number(value()); },
};
function validate(opts) {
  if (!/\.(glb|gltf)$/i.test(opts.file)) usage('the file must be a .glb or a .gltf');
  if (opts.orientation !== null && !['flat', 'upright'].includes(opts.orientation)) usage('--orientation must be flat or upright');
  if (!(opts.rate > 0 && opts.rate <= 10000)) usage('--rate must be a number of samples per second in (0, 10000]');
  if (!(opts.tolerance > 0)) usage('--tolerance must be a positive number of page heights');
  if (!['texture', 'attributes'].includes(opts.storage)) usage('--morph-storage must be texture or attributes');
  if (!/^[A-Za-z0-9._-]+$/.test(opts.objStem)) usage('--obj-stem must be a plain file-name stem');
  if (opts.maxError !== null && !(opts.maxError > 0)) usage('--max-error must be a positive number');
  if (opts.reference !== null) {
    if (!/\.glb$/i.test(opts.reference)) usage('--reference must be a .glb');
    opts.referencePath = existingFile(opts.reference, usage);
  }
}

// The files a .gltf names (buffers and images, relative URIs only), each resolved in its folder.
function gltfCompanions(file) {
  const json = JSON.parse(fs.readFileSync(file, 'utf8'));
  const dir = path.dirname(file), out = new Map();
  for (const item of [...(json.buffers ?? []), ...(json.images ?? [])]) {
    if (typeof item.uri !== 'string' || item.uri.startsWith('data:')) continue;
    if (/^[a-z][a-z0-9+.-]*:/i.test(item.uri)) usage(`${file} names a file by an absolute URI (${item.uri}); only relative URIs are served`);
    const name = decodeURIComponent(item.uri);
    const resolved = path.resolve(dir, name);
    if (path.dirname(resolved) !== path.resolve(dir)) usage(`${file} names ${item.uri}, outside its own folder`);
    out.set(name, resolved);
  }
  return out;
}

// Serves (beside index.html and /shared/*.mjs) /babylon.mjs (the bundle), /model/NAME (the
// export, and for a .gltf the files it names), /reference.glb, and /obj/K (the OBJ frame K,
// 0-based).
function route(bundle, modelPath, companions, objFiles, referencePath) {
  const modelName = path.basename(modelPath);
  return (p) => {
    if (p === '/babylon.mjs') return bundle;
    if (p === '/reference.glb' && referencePath) return referencePath;
    if (p === `/model/${modelName}`) return modelPath;
    if (p.startsWith('/model/') && companions.has(p.slice('/model/'.length))) return companions.get(p.slice('/model/'.length));
    const obj = /^\/obj\/([0-9]+)$/.exec(p);
    if (obj && Number(obj[1]) < objFiles.length) return objFiles[Number(obj[1])];
    return null;
  };
}

// babylon.mjs and the Babylon modules it imports as one module, bundled by esbuild and kept
// in node_modules/.cache (named by a hash of the lock file and babylon.mjs) for later runs.
async function babylonBundle() {
  const entry = path.join(HERE, 'babylon.mjs');
  const hash = crypto.createHash('sha256').update(fs.readFileSync(path.join(HERE, 'package-lock.json'))).update(fs.readFileSync(entry)).digest('hex').slice(0, 16);
  const cached = path.join(HERE, 'node_modules', '.cache', `pagecurl-babylon-${hash}.mjs`);
  if (fs.existsSync(cached)) return cached;
  const { build } = await import('esbuild');
  const result = await build({ entryPoints: [entry], bundle: true, format: 'esm', platform: 'browser', write: false, logLevel: 'silent', absWorkingDir: HERE });
  await fsp.mkdir(path.dirname(cached), { recursive: true });
  const temporary = `${cached}.${process.pid}.tmp`;
  await fsp.writeFile(temporary, result.outputFiles[0].contents);
  await fsp.rename(temporary, cached);
  return cached;
}

// STEM_0001.obj, STEM_0002.obj, … in DIR (four digits at least, as pagecurl names them).
function objSequence(dir, stem) {
  const names = fs.readdirSync(dir).filter((n) => n.startsWith(`${stem}_`) && /^[0-9]{4,}\.obj$/.test(n.slice(stem.length + 1)));
  const byIndex = new Map(names.map((n) => [Number(n.slice(stem.length + 1, -4)), n]));
  const files = [];
  for (let k = 1; byIndex.has(k); k++) files.push(path.join(dir, byIndex.get(k)));
  if (!files.length) usage(`no ${stem}_0001.obj in ${dir}`);
  if (files.length !== byIndex.size) usage(`the OBJ sequence in ${dir} has gaps (${byIndex.size} files, ${files.length} in a row from 1)`);
  return files;
}

// Reads and checks one job's arguments (and the files they name).
function prepare(argv) {
  const opts = parseArgs(argv, { usage, defaults: DEFAULTS, missing: 'PAGE.glb or PAGE.gltf', options: OPTIONS, validate });
  requireInstalled(HERE, MODULES);
  opts.companions = /\.gltf$/i.test(opts.path) ? gltfCompanions(opts.path) : new Map();
  opts.objFiles = opts.objDir ? objSequence(path.resolve(opts.objDir), opts.objStem) : [];
  return opts;
}

// The bundle, built (or found) once for every job of the run.
let bundled = null;

// Runs one job in the browser; returns its report.
async function run(browser, opts) {
  const modelPath = opts.path, objFiles = opts.objFiles;
  const started = Date.now();
  bundled ??= babylonBundle();
  const bundle = await bundled;
  const server = await startServer(HERE, route(bundle, modelPath, opts.companions, objFiles, opts.referencePath));
  const expect = {};
  for (const k of ['frames', 'fps', 'interpolation', 'width', 'height', 'direction', 'reverse', 'thickness', 'orientation']) {
    if (opts[k] !== null) expect[k] = k === 'thickness' ? opts[k] / 1000 : opts[k];
  }
  const q = new URLSearchParams({ model: `/model/${encodeURIComponent(path.basename(modelPath))}`, expect: JSON.stringify(expect),
    prints: opts.prints ? '1' : '0', objFrames: String(objFiles.length), rate: String(opts.rate), tolerance: String(opts.tolerance),
    storage: opts.storage, render: opts.render ? '1' : '0',
    ...(opts.reference ? { reference: '/reference.glb' } : {}), ...(opts.maxError !== null ? { bound: String(opts.maxError) } : {}) });
  const result = await runPage(browser, server, `/index.html?${q}`, { timeout: opts.timeout, polling: 200, onConsole: (m, problems, notes) => {
    const text = m.text();
    // Babylon reports shader compile and link errors, and loader errors, as console errors.
    if (m.type() === 'error') problems.push(`console error: ${text.split('\n').slice(0, 6).join(' | ')}`);
    else if (m.type() === 'warning' && /BJS/.test(text)) notes.push(`Babylon warning: ${text.split('\n')[0]}`);
  } });
  const { state, notes } = result;
  const checks = checksOf(result);
  const written = await writeScreenshots(opts.screenshot, state, notes);
  return { title: `Babylon.js ${state?.info?.babylon ?? ''} check of ${opts.file} (expect ${state?.info?.expect ?? '?'})`,
    checks, notes, info: state?.info?.lines ?? [], written, started };
}

runJobs(chromium, { babylon: { prepare, run } }).catch((e) => { console.error(`check.mjs: ${e.stack ?? e}`); process.exit(1); });
