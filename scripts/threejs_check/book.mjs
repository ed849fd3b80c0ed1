#!/usr/bin/env node
// Headless check that three.js plays any one clip of a pagecurl book by name, with every
// other leaf at rest, and that the turning leaf follows the exact turn.
//
//   npm ci --prefix scripts/threejs_check
//   pagecurl book -o out/book.glb --pages 12 --open-at 5
//   pagecurl export -o out/exact.glb --frames 241 --fps 240 --interpolation step
//   node scripts/threejs_check/book.mjs out/book.glb --reference out/exact.glb [--clips a,b,...]
//        [--rate HZ] [--halfway curl|all] [--timeout S]
//   node scripts/threejs_check/book.mjs --job BOOK.glb [OPTIONS] [--expect-fail REGEX]
//        [--job BOOK.glb [OPTIONS] ...]... | --jobs JOBS.json
//
// With --job, one run checks many books (or clips) in one Chromium: each --job is followed
// by that job's arguments, as above (a job's page opens in a browser context of its own),
// and --expect-fail REGEX marks a job that must fail, with a line of its report matching
// REGEX; --jobs reads jobs from a JSON file ([{"args": [...], "expect_fail": "..."}]). See
// runJobs in ../browser/runner.mjs.
//
// The reference is the exact turn of the book's page: `pagecurl export` with the book's
// --turn, --grid, --size/--paper, --thickness, --direction and --orientation, a key every
// 1/240 s over the book's --duration, held. Without --reference the leaves are checked
// against the file alone.
//
// In book.html, from the file alone (no three.js): the book's figures (scene.extras.pagecurl),
// its clips, and glTF's rules (CUBICSPLINE samplers, node transforms, morph targets). Then
// three.js's GLTFLoader loads the book and:
//   1. its clips are turn_0001 … turn_N, back_0001 … back_N and, with covers, open and
//      close, and with a riffle (scene.extras.pagecurl.riffle) riffle last, in the file's
//      order; THREE.AnimationClip.findByName finds every one, and each clip's tracks bind to
//      its leaf's pivot and three parts only (the nodes sheet_NNNN front, back and rim, a
//      Mesh each; open and close: the hinges; riffle: the pivots and parts of its leaves,
//      riffle.first … riffle.first + riffle.leaves − 1);
//   2. each clip of --clips (default turn_0001, a middle turn, back_0001, the last back,
//      open, close, riffle) is played alone in a freshly loaded scene with an AnimationMixer
//      (LoopOnce, clampWhenFinished), advanced 1/HZ s a step (--rate, default 240) through
//      its end and three steps past it, and seeked halfway between every two of the curl's
//      keys (the weights' sampler; open and close: their keys; --halfway all: between every
//      two keys of any of the clip's samplers);
//      at each instant every mesh's vertices are read as three.js shows them (its CPU morph,
//      Mesh.getVertexPosition, through matrixWorld):
//        - every mesh the clip does not move (every other leaf, the covers, the spine) is
//          exactly where it was in the scene as loaded, with no clip playing;
//        - what it moves is what the file says at that instant, within 1e-6 m, and holds
//          its last pose after the end;
//        - the turning leaf (its three parts together: they show every vertex of the leaf's
//          one vertex set) against the exact turn (the reference at that instant, the cubic
//          through its four nearest keys between them, placed where the README's book model
//          puts leaf i about the axle; back_NNNN: the turn at duration - t; riffle: each of
//          its leaves, leaf j of them (0-based) the turn at t - j × riffle.spacing held
//          within 0 … duration, the clip lasting (leaves - 1) spacings longer): its paper's
//          stretch within the book's stated playback stretch and every vertex within its
//          stated position error (scene.extras.pagecurl.playback, in page heights), plus
//          5%: those are pagecurl's largest at its own instants, and at others three.js may
//          find a little more (the same allowance as check.mjs's for one page).
// CHROMIUM=/path overrides /usr/bin/chromium. Exit status: 0 every check passed (with jobs:
// every job passed, or failed as it should), 1 a check failed, 2 usage error.

import path from 'node:path';
import fs from 'node:fs';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { usageFor, parseArgs, requireInstalled, existingFile, fileUnder, startServer, runPage, checksOf, runJobs } from '../browser/runner.mjs';

const HERE = path.dirname(fileURLToPath(import.meta.url));
const THREE_DIR = path.join(HERE, 'node_modules', 'three');
const usage = usageFor('usage: node book.mjs BOOK.glb [--reference EXACT.glb] [--clips NAME,NAME,...] [--rate HZ] [--halfway curl|all] [--timeout SECONDS]');

// Reads and checks one job's arguments.
function prepare(argv) {
  const opts = parseArgs(argv, {
    usage, missing: 'BOOK.glb', defaults: { timeout: 300, reference: null, clips: '', rate: 240, halfway: 'curl', render: false, frames: null, fps: null, interpolation: null, direction: null, thickness: null },
    options: {
      '--reference': (o, value) => { o.reference = value(); },
      '--clips': (o, value) => { o.clips = value(); },
      '--rate': (o, value) => { o.rate = Number(value()); },
      '--halfway': (o, value) => { o.halfway = value(); },
    },
    validate: (o) => {
      if (!(o.rate > 0 && o.rate <= 10000)) usage('--rate must be a number of instants a second in (0, 10000]');
      if (!/^[A-Za-z0-9_,]*$/.test(o.clips)) usage('--clips must be clip names separated by commas');
      if (!['curl', 'all'].includes(o.halfway)) usage('--halfway must be curl or all');
      if (o.reference !== null) {
        o.referencePath = existingFile(o.reference, usage);
      }
    },
  });
  requireInstalled(HERE, ['three']);
  return opts;
}

// Runs one job in the browser; returns its report.
async function run(browser, opts) {
  const started = Date.now();
  const server = await startServer(HERE, (p) => {
    if (p === '/book.html') return path.join(HERE, 'book.html');
    if (p === '/book.glb') return opts.path;
    if (p === '/reference.glb' && opts.referencePath) return opts.referencePath;
    if (p.startsWith('/node_modules/three/')) return fileUnder(THREE_DIR, '/node_modules/three', p);
    return null;
  });
  const q = new URLSearchParams({ glb: '/book.glb', rate: String(opts.rate), clips: opts.clips, halfway: opts.halfway, ...(opts.reference ? { reference: '/reference.glb' } : {}) });
  const result = await runPage(browser, server, `/book.html?${q}`, { timeout: opts.timeout, polling: 200, onConsole: (m, problems) => {
    if (m.type() === 'error') problems.push(`console error: ${m.text()}`);
    else if (m.type() === 'warning' && /THREE/.test(m.text())) problems.push(`three.js warning: ${m.text()}`);
  } });
  const i = result.state?.info ?? {};
  const info = [];
  if (i.file) info.push(`the file: ${i.file}, loaded in ${i.loadMs} ms`);
  if (i.playback) info.push(`against the exact turn (${opts.reference}): ${i.playback}`);
  return { title: `three.js book check of ${opts.file}`, checks: checksOf(result), notes: result.notes, info, written: [], started };
}

runJobs(chromium, { book: { prepare, run } }).catch((e) => { console.error(`book.mjs: ${e.stack ?? e}`); process.exit(1); });
