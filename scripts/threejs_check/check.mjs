#!/usr/bin/env node
// Headless check that three.js's GLTFLoader loads and plays a pagecurl .glb.
//
//   npm ci --prefix scripts/threejs_check
//   node scripts/threejs_check/check.mjs out/page.glb [--screenshot out.png]
//        [--frames N] [--fps F] [--interpolation linear|step] [--size WxH]
//        [--direction ltr|rtl] [--reverse] [--thickness MM] [--prints]
//        [--no-render] [--timeout S]
//
// --frames, --fps, --interpolation, --size, --direction, --reverse and --thickness are what
// the file is expected to hold; they default to `pagecurl export`'s defaults (31, 30,
// linear, 0.108x0.175, ltr, not reversed, 0.1 mm), so pass the same values given to the export
// (--size takes pagecurl's units: 0.21x0.297, 210mmx297mm, 8.5inx11in). --prints says the
// export was printed with `--front fixtures/front.png --back fixtures/back.jpg`: the
// materials must carry those textures, and the first and last frames are rendered from
// straight above and the four quadrant colours of each print checked on the screen
// (without it, no material may have a texture). With --screenshot OUT.png the mid-turn
// view goes to OUT.png and, with --prints, the two views from above to OUT-first.png and
// OUT-last.png.
//
// Serves index.html (and ../browser/page.mjs), three's module files and the .glb from a
// local HTTP server on 127.0.0.1, opens the page in Debian's Chromium (headless,
// --disable-gpu: WebGL, if any, is SwiftShader) through playwright-core, and prints one line
// per check. Any request to another origin is refused. The server, the browser and the report
// are ../browser/runner.mjs, shared with scripts/babylon_check. CHROMIUM=/path overrides
// /usr/bin/chromium.
// Exit status: 0 every check passed, 1 a check failed (or the page broke), 2 usage error.

import path from 'node:path';
import fs from 'node:fs';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';
import { usageFor, parseArgs, requireInstalled, fileUnder, startServer, runPage, checksOf, writeScreenshots, report } from '../browser/runner.mjs';

const HERE = path.dirname(fileURLToPath(import.meta.url));
const THREE_DIR = path.join(HERE, 'node_modules', 'three');

const usage = usageFor('usage: node check.mjs PAGE.glb [--screenshot OUT.png] [--frames N] [--fps F] ' +
  '[--interpolation linear|step] [--size WxH] [--direction ltr|rtl] [--reverse] [--thickness MM] ' +
  '[--prints] [--no-render] [--timeout SECONDS]');

// pagecurl export's defaults.
const DEFAULTS = { frames: 31, fps: 30, interpolation: 'linear', timeout: 120, width: 0.108, height: 0.175, direction: 'ltr',
  reverse: false, thickness: 0.1 };

async function main() {
  const opts = parseArgs(process.argv.slice(2), { usage, defaults: DEFAULTS, missing: 'PAGE.glb', validate: (o) => {
    if (o.prints && !o.render) usage('--prints needs rendering (drop --no-render)');
  } });
  requireInstalled(HERE, ['three']);
  const started = Date.now();
  // Serves /index.html and /shared/page.mjs, and besides them only /node_modules/three/** and /model.glb.
  const server = await startServer(HERE, (p) => {
    if (p === '/model.glb') return opts.path;
    if (p.startsWith('/node_modules/three/')) return fileUnder(THREE_DIR, '/node_modules/three', p);
    return null;
  });
  const q = new URLSearchParams({ glb: '/model.glb', bytes: String(fs.statSync(opts.path).size), fps: String(opts.fps), frames: String(opts.frames), interpolation: opts.interpolation, render: opts.render ? '1' : '0',
    pagew: String(opts.width), pageh: String(opts.height), direction: opts.direction, reverse: opts.reverse ? '1' : '0', thickness: String(opts.thickness / 1000), prints: opts.prints ? '1' : '0' });
  const result = await runPage(chromium, server, `/index.html?${q}`, { timeout: opts.timeout, polling: 100, onConsole: (m, problems) => {
    const text = m.text();
    if (m.type() === 'error') problems.push(`console error: ${text}`);
    else if (m.type() === 'warning' && /THREE/.test(text)) problems.push(`three.js warning: ${text}`);
  } });
  const { state, notes } = result;
  const checks = checksOf(result);
  const written = await writeScreenshots(opts.screenshot, state);

  const expect = [`${opts.frames} frames at ${opts.fps} fps`, opts.interpolation, `${opts.width}x${opts.height} m`, opts.direction,
    ...(opts.reverse ? ['reversed'] : []), ...(opts.thickness > 0 ? [`${opts.thickness} mm thick`] : []), ...(opts.prints ? ['printed'] : [])];
  const info = [], i = state?.info ?? {};
  if (i.vertices !== undefined) info.push(`${i.vertices} vertices, ${i.triangles} triangles, loaded in ${i.loadMs} ms`);
  if (i.boxes) info.push(`middle frame box ${i.boxes.middle}`);
  info.push(`WebGL: ${i.webgl ?? 'unknown'}`);
  if (i.render) info.push(`rendered frame ${i.render.frame}: page on ${(100 * i.render.pageFraction).toFixed(1)}% of pixels, ${(100 * i.render.paperFraction).toFixed(1)}% paper-coloured, mean luma ${i.render.paperMeanLuma.toFixed(0)}`);
  report({ title: `three.js check of ${opts.file} (expect ${expect.join(', ')})`, checks, notes, info, written, started });
}

main().catch((e) => { console.error(`check.mjs: ${e.stack ?? e}`); process.exit(1); });
