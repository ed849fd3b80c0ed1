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
// Serves index.html, three's module files and the .glb from a local HTTP server on
// 127.0.0.1, opens the page in Debian's Chromium (headless, --disable-gpu: WebGL, if any,
// is SwiftShader) through playwright-core, and prints one line per check. Any request to
// another origin is refused. CHROMIUM=/path overrides /usr/bin/chromium.
// Exit status: 0 every check passed, 1 a check failed (or the page broke), 2 usage error.

import http from 'node:http';
import fs from 'node:fs';
import fsp from 'node:fs/promises';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const HERE = path.dirname(fileURLToPath(import.meta.url));
const THREE_DIR = path.join(HERE, 'node_modules', 'three');
const CHROMIUM = process.env.CHROMIUM ?? '/usr/bin/chromium';

function usage(msg) {
  if (msg) console.error(`check.mjs: ${msg}`);
  console.error('usage: node check.mjs PAGE.glb [--screenshot OUT.png] [--frames N] [--fps F] ' +
    '[--interpolation linear|step] [--size WxH] [--direction ltr|rtl] [--reverse] [--thickness MM] ' +
    '[--prints] [--no-render] [--timeout SECONDS]');
  process.exit(2);
}

// A length as pagecurl's --size takes it: a number with an optional unit (metres when none).
function parseLength(text) {
  const m = /^([0-9]*\.?[0-9]+(?:e[-+]?[0-9]+)?)(mm|cm|m|in)?$/i.exec(text.trim());
  if (!m) return NaN;
  return Number(m[1]) * { mm: 1e-3, cm: 1e-2, m: 1, in: 0.0254 }[(m[2] ?? 'm').toLowerCase()];
}

function parseArgs(argv) {
  const opts = { glb: null, screenshot: null, frames: 31, fps: 30, interpolation: 'linear', render: true, timeout: 120,
    width: 0.108, height: 0.175, direction: 'ltr', reverse: false, thickness: 0.1, prints: false };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const value = () => { if (i + 1 >= argv.length) usage(`${a} needs a value`); return argv[++i]; };
    if (a === '--screenshot') opts.screenshot = value();
    else if (a === '--frames') opts.frames = Number(value());
    else if (a === '--fps') opts.fps = Number(value());
    else if (a === '--interpolation') opts.interpolation = value().toLowerCase();
    else if (a === '--size') {
      const parts = value().split('x');
      if (parts.length !== 2) usage('--size must be WxH, like 0.108x0.175 or 210mmx297mm');
      [opts.width, opts.height] = parts.map(parseLength);
      if (!(opts.width > 0 && opts.height > 0)) usage('--size must be WxH, like 0.108x0.175 or 210mmx297mm');
    } else if (a === '--direction') opts.direction = value().toLowerCase();
    else if (a === '--reverse') opts.reverse = true;
    else if (a === '--thickness') opts.thickness = Number(value());
    else if (a === '--prints') opts.prints = true;
    else if (a === '--no-render') opts.render = false;
    else if (a === '--timeout') opts.timeout = Number(value());
    else if (a === '-h' || a === '--help') usage();
    else if (a.startsWith('-')) usage(`unknown option ${a}`);
    else if (opts.glb === null) opts.glb = a;
    else usage(`unexpected argument ${a}`);
  }
  if (!opts.glb) usage('missing PAGE.glb');
  if (!Number.isInteger(opts.frames) || opts.frames < 2) usage('--frames must be a whole number >= 2');
  if (!(opts.fps > 0)) usage('--fps must be a positive number');
  if (!['linear', 'step'].includes(opts.interpolation)) usage('--interpolation must be linear or step');
  if (!(opts.timeout > 0)) usage('--timeout must be positive');
  if (!['ltr', 'rtl'].includes(opts.direction)) usage('--direction must be ltr or rtl');
  if (!(opts.thickness >= 0)) usage('--thickness must be a number of millimetres >= 0');
  if (opts.prints && !opts.render) usage('--prints needs rendering (drop --no-render)');
  if (opts.screenshot && !opts.render) usage('--screenshot needs rendering (drop --no-render)');
  return opts;
}

const TYPES = { '.html': 'text/html; charset=utf-8', '.js': 'text/javascript; charset=utf-8', '.mjs': 'text/javascript; charset=utf-8', '.json': 'application/json', '.glb': 'model/gltf-binary', '.png': 'image/png' };

// Serves exactly three things: /index.html, /node_modules/three/** and /model.glb.
function startServer(glbPath) {
  const send = (res, status, type, body) => { res.writeHead(status, { 'content-type': type, 'cache-control': 'no-store' }); res.end(body); };
  const sendFile = (res, file) => {
    fs.readFile(file, (err, body) => {
      if (err) return send(res, err.code === 'ENOENT' || err.code === 'EISDIR' ? 404 : 500, 'text/plain', 'not found');
      send(res, 200, TYPES[path.extname(file)] ?? 'application/octet-stream', body);
    });
  };
  const server = http.createServer((req, res) => {
    const url = new URL(req.url, 'http://127.0.0.1');
    const p = decodeURIComponent(url.pathname);
    if (req.method !== 'GET' && req.method !== 'HEAD') return send(res, 405, 'text/plain', 'method not allowed');
    if (p === '/' || p === '/index.html') return sendFile(res, path.join(HERE, 'index.html'));
    if (p === '/model.glb') return sendFile(res, glbPath);
    if (p.startsWith('/node_modules/three/')) {
      const file = path.resolve(THREE_DIR, '.' + p.slice('/node_modules/three'.length));
      if (!file.startsWith(THREE_DIR + path.sep)) return send(res, 403, 'text/plain', 'forbidden');
      return sendFile(res, file);
    }
    if (p === '/favicon.ico') return send(res, 204, 'text/plain', '');
    send(res, 404, 'text/plain', 'not found');
  });
  return new Promise((resolve, reject) => {
    server.once('error', reject);
    server.listen(0, '127.0.0.1', () => resolve(server));
  });
}

async function main() {
  const opts = parseArgs(process.argv.slice(2));
  const glbPath = path.resolve(opts.glb);
  if (!fs.existsSync(glbPath) || !fs.statSync(glbPath).isFile()) usage(`no such file: ${opts.glb}`);
  if (!fs.existsSync(path.join(THREE_DIR, 'build', 'three.module.js'))) {
    console.error(`check.mjs: three is not installed in ${HERE}; run: npm ci --prefix ${path.relative(process.cwd(), HERE) || '.'}`);
    process.exit(2);
  }
  const started = Date.now();
  const server = await startServer(glbPath);
  const origin = `http://127.0.0.1:${server.address().port}`;
  const userDataDir = await fsp.mkdtemp(path.join(os.tmpdir(), 'pagecurl-chromium-'));
  let context;
  const problems = [], notes = [];
  let state;
  try {
    context = await chromium.launchPersistentContext(userDataDir, {
      executablePath: CHROMIUM,
      headless: true,
      args: ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
        '--disable-background-networking', '--disable-component-update', '--disable-sync'],
      viewport: { width: 1000, height: 800 },
      timeout: 60_000,
    });
    // Nothing leaves the machine: every request not to our server is refused.
    await context.route('**/*', (route) => {
      const u = route.request().url();
      if (u.startsWith(origin + '/') || u.startsWith('data:') || u.startsWith('blob:')) return route.continue();
      problems.push(`blocked request to ${u}`);
      return route.abort();
    });
    const page = context.pages()[0] ?? await context.newPage();
    page.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
    page.on('console', (m) => {
      const text = m.text();
      if (m.type() === 'error') problems.push(`console error: ${text}`);
      else if (m.type() === 'warning' && /THREE/.test(text)) problems.push(`three.js warning: ${text}`);
    });
    page.on('requestfailed', (r) => {
      const why = r.failure()?.errorText ?? '';
      // Chromium now and then reports the .glb fetch as ERR_ABORTED after three.js has read
      // the whole body; the page's own checks tell whether the file really loaded.
      if (why === 'net::ERR_ABORTED' && r.url().startsWith(origin)) notes.push(`Chromium reported ${r.url()} as ${why}`);
      else problems.push(`request failed: ${r.url()} (${why})`);
    });
    page.on('response', (r) => { if (r.status() >= 400 && !r.url().endsWith('/favicon.ico')) problems.push(`HTTP ${r.status()} for ${r.url()}`); });

    const q = new URLSearchParams({ glb: '/model.glb', bytes: String(fs.statSync(glbPath).size), fps: String(opts.fps), frames: String(opts.frames), interpolation: opts.interpolation, render: opts.render ? '1' : '0',
      pagew: String(opts.width), pageh: String(opts.height), direction: opts.direction, reverse: opts.reverse ? '1' : '0', thickness: String(opts.thickness / 1000), prints: opts.prints ? '1' : '0' });
    await page.goto(`${origin}/index.html?${q}`, { waitUntil: 'load', timeout: opts.timeout * 1000 });
    await page.waitForFunction(() => window.__pagecurlCheck?.done === true, null, { timeout: opts.timeout * 1000, polling: 100 });
    state = await page.evaluate(() => window.__pagecurlCheck);
  } catch (e) {
    problems.push(`runner: ${e.message.split('\n')[0]}`);
  } finally {
    if (context) await context.close().catch(() => {});
    server.close();
    await fsp.rm(userDataDir, { recursive: true, force: true }).catch(() => {});
  }

  const checks = state?.checks ?? [];
  for (const p of problems) checks.push({ name: p, ok: false, detail: '' });
  if (!state) checks.push({ name: 'page reported results', ok: false, detail: 'no results from the page' });

  // The mid-turn view to OUT.png; the printed page from above to OUT-first.png, OUT-last.png.
  const written = [];
  if (opts.screenshot && state) {
    const ext = path.extname(opts.screenshot);
    const stem = opts.screenshot.slice(0, opts.screenshot.length - ext.length);
    const names = { mid: opts.screenshot, first: `${stem}-first${ext || '.png'}`, last: `${stem}-last${ext || '.png'}` };
    for (const [key, file] of Object.entries(names)) {
      const data = state.images?.[key];
      if (!data) continue;
      await fsp.mkdir(path.dirname(path.resolve(file)), { recursive: true });
      await fsp.writeFile(file, Buffer.from(data.replace(/^data:image\/png;base64,/, ''), 'base64'));
      written.push(`${key} ${file}`);
    }
    if (!written.length) console.log(`note: no screenshot written (WebGL: ${state.info?.webgl ?? 'unknown'})`);
  }

  const expect = [`${opts.frames} frames at ${opts.fps} fps`, opts.interpolation, `${opts.width}x${opts.height} m`, opts.direction,
    ...(opts.reverse ? ['reversed'] : []), ...(opts.thickness > 0 ? [`${opts.thickness} mm thick`] : []), ...(opts.prints ? ['printed'] : [])];
  console.log(`three.js check of ${opts.glb} (expect ${expect.join(', ')})`);
  for (const c of checks) console.log(`${c.ok ? 'ok  ' : 'FAIL'} ${c.name}${c.detail ? ` — ${c.detail}` : ''}`);
  for (const n of notes) console.log(`note: ${n}`);
  const info = state?.info ?? {};
  if (info.vertices !== undefined) console.log(`info: ${info.vertices} vertices, ${info.triangles} triangles, loaded in ${info.loadMs} ms`);
  if (info.boxes) console.log(`info: middle frame box ${info.boxes.middle}`);
  console.log(`info: WebGL: ${info.webgl ?? 'unknown'}`);
  if (info.render) console.log(`info: rendered frame ${info.render.frame}: page on ${(100 * info.render.pageFraction).toFixed(1)}% of pixels, ${(100 * info.render.paperFraction).toFixed(1)}% paper-coloured, mean luma ${info.render.paperMeanLuma.toFixed(0)}`);
  for (const w of written) console.log(`info: screenshot ${w}`);
  const failed = checks.filter((c) => !c.ok).length;
  console.log(`info: took ${((Date.now() - started) / 1000).toFixed(1)} s`);
  console.log(`${checks.length - failed} passed, ${failed} failed`);
  process.exit(failed === 0 ? 0 : 1);
}

main().catch((e) => { console.error(`check.mjs: ${e.stack ?? e}`); process.exit(1); });
