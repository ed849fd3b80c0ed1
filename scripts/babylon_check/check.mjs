#!/usr/bin/env node
// Headless check that Babylon.js's glTF loader loads and plays a pagecurl glTF export the way
// the glTF specification says it must.
//
//   npm ci --prefix scripts/babylon_check
//   node scripts/babylon_check/check.mjs out/page.glb|out/page.gltf [--screenshot OUT.png]
//        [--frames N] [--fps F] [--interpolation linear|step] [--size WxH]
//        [--direction ltr|rtl] [--reverse] [--thickness MM] [--orientation flat|upright]
//        [--prints] [--obj-dir DIR [--obj-stem STEM]] [--rate HZ] [--tolerance H]
//        [--morph-storage texture|attributes] [--no-render] [--timeout S]
//
// --frames, --fps, --interpolation, --size, --direction, --reverse, --thickness and
// --orientation are what the file is expected to hold; each one left out is taken from the
// file's own mesh.extras.pagecurl, and each one given must agree with it (--size takes
// pagecurl's units: 0.21x0.297, 210mmx297mm). --prints says the export was printed with
// `--front fixtures/front.png --back fixtures/back.jpg` (64 × 96 images); without it no
// material may have a texture. --obj-dir names the folder of an OBJ sequence exported with
// the same options (STEM_0001.obj …, STEM defaults to page): Babylon's frames are then also
// compared with pagecurl's own frames. --rate (default 240) is how many times per second of
// playback the animation is sampled between keys; --tolerance (default 1e-6) the largest
// position difference allowed, in page heights. --morph-storage attributes makes Babylon keep
// the targets as vertex attributes, as it does on a device with fewer array texture layers
// than targets (default: texture, its choice on WebGL2). With --screenshot OUT.png Babylon's
// render of the middle of the turn goes to OUT.png.
//
// Serves index.html, reference.mjs, Babylon (babylon.mjs and the modules it imports, bundled
// once by esbuild into node_modules/.cache), the export (and, for a .gltf, exactly the
// buffers and images it names) and the OBJ frames from a local HTTP server on
// 127.0.0.1, opens the page in Debian's Chromium (headless, --disable-gpu: WebGL2 is
// SwiftShader) through playwright-core, and prints one line per check. Any request to
// another origin is refused. CHROMIUM=/path overrides /usr/bin/chromium.
// Exit status: 0 every check passed, 1 a check failed (or the page broke), 2 usage error.

import http from 'node:http';
import fs from 'node:fs';
import fsp from 'node:fs/promises';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';
import crypto from 'node:crypto';
import { chromium } from 'playwright-core';

const HERE = path.dirname(fileURLToPath(import.meta.url));
const MODULES = ['@babylonjs/core', '@babylonjs/loaders', 'esbuild', 'playwright-core'];
const CHROMIUM = process.env.CHROMIUM ?? '/usr/bin/chromium';

function usage(msg) {
  if (msg) console.error(`check.mjs: ${msg}`);
  console.error('usage: node check.mjs PAGE.glb|PAGE.gltf [--screenshot OUT.png] [--frames N] [--fps F] ' +
    '[--interpolation linear|step] [--size WxH] [--direction ltr|rtl] [--reverse] [--thickness MM] ' +
    '[--orientation flat|upright] [--prints] [--obj-dir DIR [--obj-stem STEM]] [--rate HZ] [--tolerance H] ' +
    '[--morph-storage texture|attributes] [--no-render] [--timeout SECONDS]');
  process.exit(2);
}

// A length as pagecurl's --size takes it: a number with an optional unit (metres when none).
function parseLength(text) {
  const m = /^([0-9]*\.?[0-9]+(?:e[-+]?[0-9]+)?)(mm|cm|m|in)?$/i.exec(text.trim());
  if (!m) return NaN;
  return Number(m[1]) * { mm: 1e-3, cm: 1e-2, m: 1, in: 0.0254 }[(m[2] ?? 'm').toLowerCase()];
}

function parseArgs(argv) {
  // null: take it from the file's extras.
  const opts = { file: null, screenshot: null, frames: null, fps: null, interpolation: null, width: null, height: null,
    direction: null, reverse: null, thickness: null, orientation: null, prints: false, objDir: null, objStem: 'page',
    rate: 240, tolerance: 1e-6, storage: 'texture', render: true, timeout: 180 };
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
    else if (a === '--orientation') opts.orientation = value().toLowerCase();
    else if (a === '--prints') opts.prints = true;
    else if (a === '--obj-dir') opts.objDir = value();
    else if (a === '--obj-stem') opts.objStem = value();
    else if (a === '--rate') opts.rate = Number(value());
    else if (a === '--tolerance') opts.tolerance = Number(value());
    else if (a === '--morph-storage') opts.storage = value().toLowerCase();
    else if (a === '--no-render') opts.render = false;
    else if (a === '--timeout') opts.timeout = Number(value());
    else if (a === '-h' || a === '--help') usage();
    else if (a.startsWith('-')) usage(`unknown option ${a}`);
    else if (opts.file === null) opts.file = a;
    else usage(`unexpected argument ${a}`);
  }
  if (!opts.file) usage('missing PAGE.glb or PAGE.gltf');
  if (!/\.(glb|gltf)$/i.test(opts.file)) usage('the file must be a .glb or a .gltf');
  if (opts.frames !== null && !(Number.isInteger(opts.frames) && opts.frames >= 2)) usage('--frames must be a whole number >= 2');
  if (opts.fps !== null && !(opts.fps > 0)) usage('--fps must be a positive number');
  if (opts.interpolation !== null && !['linear', 'step'].includes(opts.interpolation)) usage('--interpolation must be linear or step');
  if (opts.direction !== null && !['ltr', 'rtl'].includes(opts.direction)) usage('--direction must be ltr or rtl');
  if (opts.thickness !== null && !(opts.thickness >= 0)) usage('--thickness must be a number of millimetres >= 0');
  if (opts.orientation !== null && !['flat', 'upright'].includes(opts.orientation)) usage('--orientation must be flat or upright');
  if (!(opts.rate > 0 && opts.rate <= 10000)) usage('--rate must be a number of samples per second in (0, 10000]');
  if (!(opts.tolerance > 0)) usage('--tolerance must be a positive number of page heights');
  if (!(opts.timeout > 0)) usage('--timeout must be positive');
  if (!['texture', 'attributes'].includes(opts.storage)) usage('--morph-storage must be texture or attributes');
  if (!/^[A-Za-z0-9._-]+$/.test(opts.objStem)) usage('--obj-stem must be a plain file-name stem');
  if (opts.screenshot && !opts.render) usage('--screenshot needs rendering (drop --no-render)');
  return opts;
}

const TYPES = { '.html': 'text/html; charset=utf-8', '.js': 'text/javascript; charset=utf-8', '.mjs': 'text/javascript; charset=utf-8',
  '.json': 'application/json', '.glb': 'model/gltf-binary', '.gltf': 'model/gltf+json', '.bin': 'application/octet-stream',
  '.png': 'image/png', '.jpg': 'image/jpeg', '.jpeg': 'image/jpeg', '.obj': 'text/plain; charset=utf-8', '.wasm': 'application/wasm' };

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

// Serves index.html, reference.mjs, /babylon.mjs (the bundle), /model/NAME (the export, and
// for a .gltf the files it names), and /obj/K (the OBJ frame K, 0-based).
function startServer(bundle, modelPath, companions, objFiles) {
  const send = (res, status, type, body) => { res.writeHead(status, { 'content-type': type, 'cache-control': 'no-store' }); res.end(body); };
  const sendFile = (res, file) => {
    fs.readFile(file, (err, body) => {
      if (err) return send(res, err.code === 'ENOENT' || err.code === 'EISDIR' ? 404 : 500, 'text/plain', 'not found');
      send(res, 200, TYPES[path.extname(file).toLowerCase()] ?? 'application/octet-stream', body);
    });
  };
  const modelName = path.basename(modelPath);
  const server = http.createServer((req, res) => {
    const url = new URL(req.url, 'http://127.0.0.1');
    let p;
    try { p = decodeURIComponent(url.pathname); } catch { return send(res, 400, 'text/plain', 'bad path'); }
    if (req.method !== 'GET' && req.method !== 'HEAD') return send(res, 405, 'text/plain', 'method not allowed');
    if (p === '/' || p === '/index.html') return sendFile(res, path.join(HERE, 'index.html'));
    if (p === '/reference.mjs') return sendFile(res, path.join(HERE, 'reference.mjs'));
    if (p === '/babylon.mjs') return sendFile(res, bundle);
    if (p === `/model/${modelName}`) return sendFile(res, modelPath);
    if (p.startsWith('/model/') && companions.has(p.slice('/model/'.length))) return sendFile(res, companions.get(p.slice('/model/'.length)));
    const obj = /^\/obj\/([0-9]+)$/.exec(p);
    if (obj && Number(obj[1]) < objFiles.length) return sendFile(res, objFiles[Number(obj[1])]);
    if (p === '/favicon.ico') return send(res, 204, 'text/plain', '');
    send(res, 404, 'text/plain', 'not found');
  });
  return new Promise((resolve, reject) => {
    server.once('error', reject);
    server.listen(0, '127.0.0.1', () => resolve(server));
  });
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

async function main() {
  const opts = parseArgs(process.argv.slice(2));
  const modelPath = path.resolve(opts.file);
  if (!fs.existsSync(modelPath) || !fs.statSync(modelPath).isFile()) usage(`no such file: ${opts.file}`);
  for (const m of MODULES) {
    if (!fs.existsSync(path.join(HERE, 'node_modules', m, 'package.json'))) {
      console.error(`check.mjs: ${m} is not installed in ${HERE}; run: npm ci --prefix ${path.relative(process.cwd(), HERE) || '.'}`);
      process.exit(2);
    }
  }
  const companions = /\.gltf$/i.test(modelPath) ? gltfCompanions(modelPath) : new Map();
  const objFiles = opts.objDir ? objSequence(path.resolve(opts.objDir), opts.objStem) : [];

  const started = Date.now();
  const bundle = await babylonBundle();
  const server = await startServer(bundle, modelPath, companions, objFiles);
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
      // Babylon reports shader compile and link errors, and loader errors, as console errors.
      if (m.type() === 'error') problems.push(`console error: ${text.split('\n').slice(0, 6).join(' | ')}`);
      else if (m.type() === 'warning' && /BJS/.test(text)) notes.push(`Babylon warning: ${text.split('\n')[0]}`);
    });
    page.on('requestfailed', (r) => {
      const why = r.failure()?.errorText ?? '';
      if (why === 'net::ERR_ABORTED' && r.url().startsWith(origin)) notes.push(`Chromium reported ${r.url()} as ${why}`);
      else problems.push(`request failed: ${r.url()} (${why})`);
    });
    page.on('response', (r) => { if (r.status() >= 400 && !r.url().endsWith('/favicon.ico')) problems.push(`HTTP ${r.status()} for ${r.url()}`); });

    const expect = {};
    for (const k of ['frames', 'fps', 'interpolation', 'width', 'height', 'direction', 'reverse', 'thickness', 'orientation']) {
      if (opts[k] !== null) expect[k] = k === 'thickness' ? opts[k] / 1000 : opts[k];
    }
    const q = new URLSearchParams({ model: `/model/${encodeURIComponent(path.basename(modelPath))}`, expect: JSON.stringify(expect),
      prints: opts.prints ? '1' : '0', objFrames: String(objFiles.length), rate: String(opts.rate), tolerance: String(opts.tolerance),
      storage: opts.storage, render: opts.render ? '1' : '0' });
    await page.goto(`${origin}/index.html?${q}`, { waitUntil: 'load', timeout: opts.timeout * 1000 });
    await page.waitForFunction(() => window.__pagecurlCheck?.done === true, null, { timeout: opts.timeout * 1000, polling: 200 });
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

  // The mid-turn view to OUT.png; a printed page from above to OUT-first.png, OUT-last.png.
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

  console.log(`Babylon.js ${state?.info?.babylon ?? ''} check of ${opts.file} (expect ${state?.info?.expect ?? '?'})`);
  for (const c of checks) console.log(`${c.ok ? 'ok  ' : 'FAIL'} ${c.name}${c.detail ? ` — ${c.detail}` : ''}`);
  for (const n of notes) console.log(`note: ${n}`);
  for (const line of state?.info?.lines ?? []) console.log(`info: ${line}`);
  for (const w of written) console.log(`info: screenshot ${w}`);
  const failed = checks.filter((c) => !c.ok).length;
  console.log(`info: took ${((Date.now() - started) / 1000).toFixed(1)} s`);
  console.log(`${checks.length - failed} passed, ${failed} failed`);
  process.exit(failed === 0 ? 0 : 1);
}

main().catch((e) => { console.error(`check.mjs: ${e.stack ?? e}`); process.exit(1); });
