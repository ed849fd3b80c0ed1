#!/usr/bin/env node
// Drives the web example (web/example/: three.js drawing a printed page with pagecurl's GLSL
// library, turned by dragging its corner) in headless Chromium with a scripted drag, as a
// reader would: the mouse takes the page's lower outer corner and carries it over the binding.
//
//   npm ci --prefix web/example && npm ci --prefix scripts/web_check
//   node scripts/web_check/example.mjs [--mode along|free] [--screenshot OUT.png] [--break upside-down]
//        [--timeout S]
//   node scripts/web_check/example.mjs --job [OPTIONS] [--expect-fail REGEX] [--job ...]...
//
// Checks: grabbing the corner holds the page; the page follows the pointer (the turn's time
// rises with it, in along mode; every pose keeps the rules of a turn, in free mode); let go
// before the middle, it falls back flat where it was; carried over and let go, the turn
// finishes; at every step of the drag the GPU's vertices (read back with transform feedback
// from the page's own GLSL library) are within 1e-6 page heights of pagecurl.js's (normals
// 1e-5); and the print reads the right way round from above, the front before the turn and
// the back after it. --screenshot writes the view mid-drag; --break upside-down swaps the two
// prints in the page, which the print check must catch.
// With --job, one Chromium runs every job (see runJobs in ../browser/runner.mjs;
// scripts/web_check/web.mjs runs them beside the GPU check's).
// Exit status: 0 every check passed (with jobs: every job passed, or failed as it should),
// 1 a check failed, 2 usage error.

import path from 'node:path';
import fs from 'node:fs';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { usageFor, requireInstalled, startServer, fileUnder, runPage, checksOf, runJobs, isMain } from '../browser/runner.mjs';
import * as pc from '../../web/pagecurl.js';

const HERE = path.dirname(fileURLToPath(import.meta.url));
const REPO = path.resolve(HERE, '..', '..');
const usage = usageFor('usage: node example.mjs [--mode along|free] [--screenshot OUT.png] [--break upside-down] [--timeout SECONDS]');

function parseArgs(argv) {
  const opts = { mode: 'along', screenshot: null, break: null, timeout: 120 };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const value = () => { if (i + 1 >= argv.length) usage(`${a} needs a value`); return argv[++i]; };
    if (a === '--mode') opts.mode = value();
    else if (a === '--screenshot') opts.screenshot = value();
    else if (a === '--break') opts.break = value();
    else if (a === '--timeout') opts.timeout = Number(value());
    else if (a === '-h' || a === '--help') usage();
    else usage(`unexpected argument ${a}`);
  }
  if (!['along', 'free'].includes(opts.mode)) usage('--mode must be along or free');
  if (opts.break !== null && opts.break !== 'upside-down') usage('--break must be upside-down');
  if (!(opts.timeout > 0)) usage('--timeout must be positive');
  return opts;
}

const exp = (x) => x.toExponential(2);

// Reads and checks one job's arguments.
function readJob(argv) {
  const opts = parseArgs(argv);
  requireInstalled(path.join(REPO, 'web', 'example'), ['three']);
  requireInstalled(HERE, ['playwright-core']);
  return opts;
}

// Runs one job in the browser; returns its report.
async function run(browser, opts) {
  const started = Date.now();
  const checks = [], info = [];
  const check = (name, ok, detail = '') => { checks.push({ name, ok: !!ok, detail }); return !!ok; };
  // The example as web/example/serve.mjs serves it (web/ and fixtures/), and the probe.
  const server = await startServer(path.join(REPO, 'web', 'example'), (p) => {
    if (p === '/probe.mjs') return path.join(HERE, 'example_probe.mjs');
    if (opts.break === 'upside-down' && p === '/fixtures/front.png') return path.join(REPO, 'fixtures', 'back.jpg');
    if (opts.break === 'upside-down' && p === '/fixtures/back.jpg') return path.join(REPO, 'fixtures', 'front.png');
    if (p.startsWith('/web/') || p.startsWith('/fixtures/')) return fileUnder(REPO, '', p);
    return null;
  });

  const drive = async (tab) => {
    await tab.waitForFunction(() => window.__pagecurlExample?.ready === true, null, { timeout: opts.timeout * 1000 });
    await tab.evaluate(() => { window.__pagecurlCheck = { done: false, checks: [], info: {}, images: {} }; });
    const probe = (fn, arg) => tab.evaluate(async ([f, a]) => (await import('/probe.mjs'))[f](a), [fn, arg]);
    const state = () => tab.evaluate(() => window.__pagecurlExample.state());
    const settle = async () => {
      await tab.waitForFunction(() => window.__pagecurlExample.state().settled, null, { timeout: 20_000 });
      return state();
    };
    // A point above the book in the plane of the page's bottom edge (glTF z = 0), on the
    // screen: s = 0 is the corner at rest, 1 where it lands, in between a half circle over
    // the binding.
    const W = 0.108;
    const along = (s) => tab.evaluate(([x, y]) => window.__pagecurlExample.toScreen([x, y, 0]),
      [W * Math.cos(Math.PI * s), 0.8 * W * Math.sin(Math.PI * s)]);
    let worstPos = 0, worstNrm = 0, steps = 0;
    const broke = [];
    const measure = async () => {
      const m = await probe('measure');
      worstPos = Math.max(worstPos, m.pos);
      worstNrm = Math.max(worstNrm, m.nrm);
      steps++;
      if (m.rule) broke.push(`${m.rule} at ${JSON.stringify(m.state.params)}`);
      return m;
    };

    const rest = await state();
    const frontSeen = await probe('printFromAbove', 'front');
    check('at rest, seen from above, the page lies where its geometry projects', frontSeen.placed.ok, frontSeen.placed.detail);
    check('at rest, seen from above, the front print reads the right way round', frontSeen.ok, frontSeen.quadrants);

    // 1. Take the corner, lift it a little, let go: the page falls back.
    const [cx, cy] = await tab.evaluate(() => window.__pagecurlExample.cornerOnScreen());
    await tab.mouse.move(cx, cy);
    await tab.mouse.down();
    const held = await state();
    check('pressing on the lower outer corner takes hold of the page', held.held, `corner at (${cx.toFixed(0)}, ${cy.toFixed(0)}) px`);
    for (let k = 1; k <= 8; k++) {
      const [x, y] = await along(0.3 * k / 8);
      await tab.mouse.move(x, y);
      await measure();
    }
    const lifted = await state();
    await tab.mouse.up();
    const back = await settle();
    const height = pc.corner(pc.DEFAULT_SIZE, lifted.params)[2];
    check('carried a little way, the corner lifts', height > 0.02,
      `corner ${(height * 1000).toFixed(1)} mm above the book, ρ = ${lifted.params.rotation.toFixed(3)} rad${lifted.t === null ? '' : `, t = ${lifted.t.toFixed(3)}`}`);
    check('let go before the middle of the turn, the page falls back flat where it lay',
      back.t === 0 && back.params.theta === rest.params.theta && back.params.rotation === 0,
      `t = ${back.t}, θ = ${back.params.theta}, ρ = ${back.params.rotation}`);

    // 2. Carry the corner over the binding and let go: the turn finishes.
    const [sx, sy] = await tab.evaluate(() => window.__pagecurlExample.cornerOnScreen());
    await tab.mouse.move(sx, sy);
    await tab.mouse.down();
    const times = [];
    const N = 24;
    for (let k = 1; k <= N; k++) {
      const [x, y] = await along(k / N);
      await tab.mouse.move(x, y);
      const m = await measure();
      times.push(m.state.t ?? NaN);
      if (k === Math.round(0.3 * N) && opts.screenshot) {
        await tab.waitForTimeout(100);
        const box = await tab.evaluate(() => { const r = document.getElementById('page').getBoundingClientRect(); return [r.width, r.height]; });
        const clip = { x: Math.round(box[0] / 2 - 320), y: Math.round(box[1] / 2 - 250), width: 640, height: 440 };
        await fs.promises.mkdir(path.dirname(path.resolve(opts.screenshot)), { recursive: true });
        await tab.screenshot({ path: opts.screenshot, clip });
        info.push(`screenshot mid-drag ${opts.screenshot}`);
      }
    }
    const carried = await state();
    await tab.mouse.up();
    const done = await settle();
    if (opts.mode === 'along') {
      const falls = times.filter((t, k) => k > 0 && t < times[k - 1] - 0.02).length;
      check('the turn follows the pointer: its time rises as the corner is carried over', times.every(Number.isFinite) && falls === 0 && times[N - 1] > 0.9,
        `t = ${times.map((t) => t.toFixed(2)).join(' ')}`);
    } else {
      check('every pose of the drag keeps the rules of a turn', broke.length === 0, broke.slice(0, 2).join('; ') || `${steps} poses`);
      check('carried over, the page is over on the left', carried.params.rotation > 2.5, `ρ = ${carried.params.rotation.toFixed(3)} rad`);
    }
    check('let go past the middle, the turn finishes: flat on the left (t = 1)',
      done.t === 1 && done.params.theta === Math.PI / 2 && Math.abs(done.params.rotation - Math.PI) < 1e-12,
      `t = ${done.t}, θ = ${done.params.theta}, ρ = ${done.params.rotation}`);
    const backSeen = await probe('printFromAbove', 'back');
    check('turned, seen from above, the page lies where its geometry projects', backSeen.placed.ok, backSeen.placed.detail);
    check('turned, seen from above, the back print reads the right way round', backSeen.ok, backSeen.quadrants);
    check(`at every step of the drag (${steps}) the GPU's vertices are within 1e-6 page heights of pagecurl.js's, normals within 1e-5`,
      worstPos <= 1e-6 && worstNrm <= 1e-5, `largest ${exp(worstPos)} page heights, normals ${exp(worstNrm)}`);
    info.push(`${opts.mode} drag: ${steps} steps, GPU − pagecurl.js: positions ${exp(worstPos)} page heights, normals ${exp(worstNrm)}`);
    await tab.evaluate(() => { window.__pagecurlCheck.done = true; });
  };

  const result = await runPage(browser, server, `/web/example/index.html?mode=${opts.mode}`, { timeout: opts.timeout, polling: 100, drive, onConsole: (m, problems) => {
    if (m.type() === 'error') problems.push(`console error: ${m.text()}`);
    else if (m.type() === 'warning' && /THREE/.test(m.text())) problems.push(`three.js warning: ${m.text()}`);
  } });
  result.state = { checks, info: {}, ...result.state, checks };
  const broken = opts.break ? ` (broken on purpose: ${opts.break})` : '';
  return { title: `the web example, ${opts.mode} mode, dragged by its corner${broken}`, checks: checksOf(result), notes: result.notes, info, written: [], started };
}

// The check, for scripts/web_check/web.mjs to run beside the GPU check.
export const exampleCheck = { prepare: readJob, run };

if (isMain(import.meta.url)) runJobs(chromium, { example: exampleCheck }).catch((e) => { console.error(`example.mjs: ${e.stack ?? e}`); process.exit(1); });
