#!/usr/bin/env node
// Headless check that three.js's GLTFLoader loads and plays a pagecurl .glb, and, given
// the exact turn, that what it shows at a high rate stays within the file's bound.
//
//   npm ci --prefix scripts/threejs_check
//   node scripts/threejs_check/check.mjs out/page.glb [--screenshot out.png]
//        [--frames N] [--fps F] [--interpolation cubic|linear|step] [--size WxH]
//        [--direction ltr|rtl] [--reverse] [--thickness MM] [--prints]
//        [--reference REF.glb [--rate HZ] [--max-error E]] [--no-render] [--timeout S]
//   node scripts/threejs_check/check.mjs --job PAGE.glb [OPTIONS] [--expect-fail REGEX]
//        [--job PAGE.glb [OPTIONS] ...]... | --jobs JOBS.json
//
// With --job, one run checks many pages in one Chromium: each --job is followed by that
// job's arguments, as above (a job's page opens in a browser context of its own), and
// --expect-fail REGEX marks a job that must fail, with a line of its report matching REGEX;
// --jobs reads jobs from a JSON file ([{"args": [...], "expect_fail": "..."}]). See runJobs
// in ../browser/runner.mjs.
//
// What the file must hold (its keys and their times, its interpolation, its layout) is read
// from the file itself: the sampler and mesh.extras.pagecurl. --frames (keys), --fps and
// --interpolation, when given, must agree with it. --size, --direction, --reverse and
// --thickness are what the page was exported with; they default to `pagecurl export`'s
// defaults (0.108x0.175, ltr, not reversed, 0.1 mm), so pass the same values given to the
// export (--size takes pagecurl's units: 0.21x0.297, 210mmx297mm, 8.5inx11in); the file's
// extras must say the same. --prints says the export was printed with `--front
// fixtures/front.png --back fixtures/back.jpg`: the materials must carry those textures, and
// the first and last frames are rendered from straight above and the four quadrant colours
// of each print checked on the screen (without it, no material may have a texture). With
// --screenshot OUT.png the mid-turn view goes to OUT.png and, with --prints, the two views
// from above to OUT-first.png and OUT-last.png.
//
// --reference REF.glb is the exact turn: the same export with a key at every 1/HZ s, read by
// index (`pagecurl export -o REF.glb OPTIONS --frames 241 --fps 240 --interpolation step`
// for a turn of 1 s at the default --rate 240). The file is then played at HZ instants a
// second and halfway between every two keys, and at each what three.js shows (its mixer's
// influences, its own CPU morph) is compared with the exact turn: the paper's stretch (the
// mid-surface's edges against their rest lengths) must stay within E and every vertex within
// E page heights of the exact turn, E being --max-error, else the file's own bound
// (mesh.extras.pagecurl.playback.max_error), else pagecurl's default 1e-3.
//
// Serves index.html (and ../browser/page.mjs, ../browser/gltf.mjs), three's module files, the
// .glb and the reference from a local HTTP server on 127.0.0.1, opens the page in Debian's
// Chromium (headless, --disable-gpu: WebGL, if any, is SwiftShader) through playwright-core,
// and prints one line per check. Any request to another origin is refused. The server, the
// browser and the report are ../browser/runner.mjs, shared with scripts/babylon_check.
// CHROMIUM=/path overrides /usr/bin/chromium.
// Exit status: 0 every check passed (with jobs: every job passed, or failed as it should), 1
// a check failed (or the page broke), 2 usage error.

import path from 'node:path';
import fs from 'node:fs';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { usageFor, parseArgs, requireInstalled, existingFile, fileUnder, startServer, runPage, checksOf, writeScreenshots, runJobs } from '../browser/runner.mjs';

const HERE = path.dirname(fileURLToPath(import.meta.url));
const THREE_DIR = path.join(HERE, 'node_modules', 'three');

const usage = usageFor('usage: node check.mjs PAGE.glb [--screenshot OUT.png] [--frames N] [--fps F] ' +
  '[--interpolation cubic|linear|step] [--size WxH] [--direction ltr|rtl] [--reverse] [--thickness MM] ' +
  '[--prints] [--reference REF.glb [--rate HZ] [--max-error E]] [--no-render] [--timeout SECONDS]');

// pagecurl export's defaults for the page; null: read from the file (and not checked).
const DEFAULTS = { frames: null, fps: null, interpolation: null, timeout: 120, width: 0.108, height: 0.175, direction: 'ltr',
  reverse: false, thickness: 0.1, reference: null, rate: 240, maxError: null };
const OPTIONS = {
  '--reference': (o, value) => { o.reference = value(); },
  '--rate': (o, value) => { o.rate = Number(value()); },
  '--max-error': (o, value) => { o.maxError = Number(value()); },
};

// Reads and checks one job's arguments.
function prepare(argv) {
  const opts = parseArgs(argv, { usage, defaults: DEFAULTS, missing: 'PAGE.glb', options: OPTIONS, validate: (o) => {
    if (o.prints && !o.render) usage('--prints needs rendering (drop --no-render)');
    if (!(o.rate > 0 && o.rate <= 10000)) usage('--rate must be a number of instants a second in (0, 10000]');
    if (o.maxError !== null && !(o.maxError > 0)) usage('--max-error must be a positive number');
    if (o.reference !== null) {
      o.referencePath = existingFile(o.reference, usage);
    }
  } });
  requireInstalled(HERE, ['three']);
  return opts;
}

// Runs one job in the browser; returns its report.
async function run(browser, opts) {
  const started = Date.now();
  // Serves /index.html and /shared/*.mjs, and besides them only /node_modules/three/**, /model.glb
  // and /reference.glb.
  const server = await startServer(HERE, (p) => {
    if (p === '/model.glb') return opts.path;
    if (p === '/reference.glb' && opts.referencePath) return opts.referencePath;
    if (p.startsWith('/node_modules/three/')) return fileUnder(THREE_DIR, '/node_modules/three', p);
    return null;
  });
  const expect = {};
  if (opts.frames !== null) expect.keys = opts.frames;
  if (opts.fps !== null) expect.fps = opts.fps;
  if (opts.interpolation !== null) expect.interpolation = opts.interpolation;
  const q = new URLSearchParams({ glb: '/model.glb', bytes: String(fs.statSync(opts.path).size), expect: JSON.stringify(expect), render: opts.render ? '1' : '0',
    pagew: String(opts.width), pageh: String(opts.height), direction: opts.direction, reverse: opts.reverse ? '1' : '0', thickness: String(opts.thickness / 1000), prints: opts.prints ? '1' : '0',
    rate: String(opts.rate), ...(opts.reference ? { reference: '/reference.glb' } : {}), ...(opts.maxError !== null ? { bound: String(opts.maxError) } : {}) });
  const result = await runPage(browser, server, `/index.html?${q}`, { timeout: opts.timeout, polling: 100, onConsole: (m, problems) => {
    const text = m.text();
    if (m.type() === 'error') problems.push(`console error: ${text}`);
    else if (m.type() === 'warning' && /THREE/.test(text)) problems.push(`three.js warning: ${text}`);
  } });
  const { state, notes } = result;
  const checks = checksOf(result);
  const written = await writeScreenshots(opts.screenshot, state, notes);

  const expected = [...(opts.frames !== null ? [`${opts.frames} keys`] : []), ...(opts.fps !== null ? [`${opts.fps} fps`] : []),
    ...(opts.interpolation !== null ? [opts.interpolation] : []), `${opts.width}x${opts.height} m`, opts.direction,
    ...(opts.reverse ? ['reversed'] : []), ...(opts.thickness > 0 ? [`${opts.thickness} mm thick`] : []), ...(opts.prints ? ['printed'] : [])];
  const info = [], i = state?.info ?? {};
  if (i.file) info.push(`the file: ${i.file}`);
  if (i.vertices !== undefined) info.push(`${i.vertices} vertices, ${i.triangles} triangles, loaded in ${i.loadMs} ms`);
  if (i.boxes) info.push(`middle frame box ${i.boxes.middle}`);
  if (i.playback) info.push(`playback against the exact turn (${opts.reference}): ${i.playback}`);
  info.push(`WebGL: ${i.webgl ?? 'unknown'}`);
  if (i.render) info.push(`rendered frame ${i.render.frame}: page on ${(100 * i.render.pageFraction).toFixed(1)}% of pixels, ${(100 * i.render.paperFraction).toFixed(1)}% paper-coloured, mean luma ${i.render.paperMeanLuma.toFixed(0)}`);
  return { title: `three.js check of ${opts.file} (expect ${expected.join(', ')})`, checks, notes, info, written, started };
}

runJobs(chromium, { page: { prepare, run } }).catch((e) => { console.error(`check.mjs: ${e.stack ?? e}`); process.exit(1); });
