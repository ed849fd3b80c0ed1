// What the headless browser checks (scripts/threejs_check, scripts/babylon_check) share on
// the Node side: the options they both take, a local HTTP server on 127.0.0.1, Debian's
// Chromium driven through playwright-core with every request to another origin refused, the
// screenshots, and the report (one line per check, then "N passed, N failed").
//
// It imports no package, so that it needs no node_modules of its own: each check passes in
// the `chromium` of the playwright-core installed in its own folder.

import http from 'node:http';
import fs from 'node:fs';
import fsp from 'node:fs/promises';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

// What the check pages import from /shared/: publishing checks (page.mjs), and reading a
// glTF file and measuring its playback without an engine (gltf.mjs).
const SHARED = Object.fromEntries(['page.mjs', 'gltf.mjs'].map((n) => [`/shared/${n}`, fileURLToPath(new URL(n, import.meta.url))]));
const CHROMIUM = process.env.CHROMIUM ?? '/usr/bin/chromium';

// usage(msg) for a check: prints the message and the usage line, exits 2.
export function usageFor(line) {
  return (msg) => {
    if (msg) console.error(`check.mjs: ${msg}`);
    console.error(line);
    process.exit(2);
  };
}

// A length as pagecurl's --size takes it: a number with an optional unit (metres when none).
function parseLength(text) {
  const m = /^([0-9]*\.?[0-9]+(?:e[-+]?[0-9]+)?)(mm|cm|m|in)?$/i.exec(text.trim());
  if (!m) return NaN;
  return Number(m[1]) * { mm: 1e-3, cm: 1e-2, m: 1, in: 0.0254 }[(m[2] ?? 'm').toLowerCase()];
}

// The command line of a check: FILE and the options both checks take (--screenshot, --frames,
// --fps, --interpolation, --size, --direction, --reverse, --thickness, --prints, --no-render,
// --timeout), into `defaults` (a null value is one the check takes from elsewhere). `options`
// maps a check's own flags to (opts, value) => void; `validate(opts)` checks them. FILE must
// exist; opts.path is it resolved.
export function parseArgs(argv, { usage, defaults, missing, options = {}, validate = () => {} }) {
  const opts = { file: null, screenshot: null, prints: false, render: true, ...defaults };
  for (let i = 0; i < argv.length; i++) {
    const a = argv[i];
    const value = () => { if (i + 1 >= argv.length) usage(`${a} needs a value`); return argv[++i]; };
    if (Object.hasOwn(options, a)) options[a](opts, value);
    else if (a === '--screenshot') opts.screenshot = value();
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
    else if (opts.file === null) opts.file = a;
    else usage(`unexpected argument ${a}`);
  }
  if (!opts.file) usage(`missing ${missing}`);
  if (opts.frames !== null && !(Number.isInteger(opts.frames) && opts.frames >= 2)) usage('--frames must be a whole number >= 2');
  if (opts.fps !== null && !(opts.fps > 0)) usage('--fps must be a positive number');
  if (opts.interpolation !== null && !['cubic', 'linear', 'step'].includes(opts.interpolation)) usage('--interpolation must be cubic, linear or step');
  if (opts.direction !== null && !['ltr', 'rtl'].includes(opts.direction)) usage('--direction must be ltr or rtl');
  if (opts.thickness !== null && !(opts.thickness >= 0)) usage('--thickness must be a number of millimetres >= 0');
  if (!(opts.timeout > 0)) usage('--timeout must be positive');
  validate(opts);
  if (opts.screenshot && !opts.render) usage('--screenshot needs rendering (drop --no-render)');
  opts.path = path.resolve(opts.file);
  if (!fs.existsSync(opts.path) || !fs.statSync(opts.path).isFile()) usage(`no such file: ${opts.file}`);
  return opts;
}

// The absolute path of `file`, an option's value that must name a regular file (or a usage
// error saying it does not).
export function existingFile(file, usage) {
  const resolved = path.resolve(file);
  if (!fs.existsSync(resolved) || !fs.statSync(resolved).isFile()) usage(`no such file: ${file}`);
  return resolved;
}

// Exits 2, naming the command that installs them, unless every package is in dir/node_modules.
export function requireInstalled(dir, packages) {
  for (const m of packages) {
    if (!fs.existsSync(path.join(dir, 'node_modules', m, 'package.json'))) {
      console.error(`check.mjs: ${m} is not installed in ${dir}; run: npm ci --prefix ${path.relative(process.cwd(), dir) || '.'}`);
      process.exit(2);
    }
  }
}

const TYPES = { '.html': 'text/html; charset=utf-8', '.js': 'text/javascript; charset=utf-8', '.mjs': 'text/javascript; charset=utf-8',
  '.json': 'application/json', '.glb': 'model/gltf-binary', '.gltf': 'model/gltf+json', '.bin': 'application/octet-stream',
  '.png': 'image/png', '.jpg': 'image/jpeg', '.jpeg': 'image/jpeg', '.obj': 'text/plain; charset=utf-8', '.wasm': 'application/wasm' };

// The file under dir that URL path p names below prefix, or 403 when it would lie outside dir.
export function fileUnder(dir, prefix, p) {
  const file = path.resolve(dir, '.' + p.slice(prefix.length));
  return file.startsWith(dir + path.sep) ? file : 403;
}

// Serves GET and HEAD on 127.0.0.1 (a free port): / and /index.html (dir's index.html),
// /shared/page.mjs and /shared/gltf.mjs (of this folder), and whatever route(pathname) names: a file, or
// a status (403); null is 404.
export function startServer(dir, route) {
  const send = (res, status, type, body) => { res.writeHead(status, { 'content-type': type, 'cache-control': 'no-store' }); res.end(body); };
  const sendFile = (res, file) => {
    fs.readFile(file, (err, body) => {
      if (err) return send(res, err.code === 'ENOENT' || err.code === 'EISDIR' ? 404 : 500, 'text/plain', 'not found');
      send(res, 200, TYPES[path.extname(file).toLowerCase()] ?? 'application/octet-stream', body);
    });
  };
  const server = http.createServer((req, res) => {
    const url = new URL(req.url, 'http://127.0.0.1');
    let p;
    try { p = decodeURIComponent(url.pathname); } catch { return send(res, 400, 'text/plain', 'bad path'); }
    if (req.method !== 'GET' && req.method !== 'HEAD') return send(res, 405, 'text/plain', 'method not allowed');
    if (p === '/' || p === '/index.html') return sendFile(res, path.join(dir, 'index.html'));
    if (Object.hasOwn(SHARED, p)) return sendFile(res, SHARED[p]);
    if (p === '/favicon.ico') return send(res, 204, 'text/plain', '');
    const found = route(p);
    if (typeof found === 'string') return sendFile(res, found);
    if (found === 403) return send(res, 403, 'text/plain', 'forbidden');
    send(res, 404, 'text/plain', 'not found');
  });
  return new Promise((resolve, reject) => {
    server.once('error', reject);
    server.listen(0, '127.0.0.1', () => resolve(server));
  });
}

// Opens page (a path with its query) of the server in headless Chromium (--disable-gpu: WebGL
// is SwiftShader), waits until the page sets window.__pagecurlCheck.done and returns what it
// published, with the problems seen on the way (blocked requests, page errors, failed
// requests, HTTP errors, and what onConsole(message, problems, notes) makes of the console)
// and notes. drive(tab), if given, runs once the page has loaded, to work it as a person
// would (pointer, keys, screenshots). Closes the browser and the server.
export async function runPage(chromium, server, page, { timeout, polling, onConsole, drive = null }) {
  const origin = `http://127.0.0.1:${server.address().port}`;
  const userDataDir = await fsp.mkdtemp(path.join(os.tmpdir(), 'pagecurl-chromium-'));
  let context, state;
  const problems = [], notes = [];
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
    const tab = context.pages()[0] ?? await context.newPage();
    tab.on('pageerror', (e) => problems.push(`page error: ${e.message}`));
    tab.on('console', (m) => onConsole(m, problems, notes));
    tab.on('requestfailed', (r) => {
      const why = r.failure()?.errorText ?? '';
      // Chromium now and then reports a model fetch as ERR_ABORTED after the page has read
      // the whole body; the page's own checks tell whether the file really loaded.
      if (why === 'net::ERR_ABORTED' && r.url().startsWith(origin)) notes.push(`Chromium reported ${r.url()} as ${why}`);
      else problems.push(`request failed: ${r.url()} (${why})`);
    });
    tab.on('response', (r) => { if (r.status() >= 400 && !r.url().endsWith('/favicon.ico')) problems.push(`HTTP ${r.status()} for ${r.url()}`); });

    await tab.goto(`${origin}${page}`, { waitUntil: 'load', timeout: timeout * 1000 });
    if (drive) await drive(tab);
    await tab.waitForFunction(() => window.__pagecurlCheck?.done === true, null, { timeout: timeout * 1000, polling });
    state = await tab.evaluate(() => window.__pagecurlCheck);
  } catch (e) {
    problems.push(`runner: ${e.message.split('\n')[0]}`);
  } finally {
    if (context) await context.close().catch(() => {});
    server.close();
    await fsp.rm(userDataDir, { recursive: true, force: true }).catch(() => {});
  }
  return { state, problems, notes };
}

// The page's checks, then one failed check per problem (and one when the page reported nothing).
export function checksOf({ state, problems }) {
  const checks = state?.checks ?? [];
  for (const p of problems) checks.push({ name: p, ok: false, detail: '' });
  if (!state) checks.push({ name: 'page reported results', ok: false, detail: 'no results from the page' });
  return checks;
}

// The page's images (PNG data URLs): the mid-turn view to OUT.png, the views from above of a
// printed page to OUT-first.png and OUT-last.png. Returns "KEY FILE" for each file written.
export async function writeScreenshots(screenshot, state) {
  const written = [];
  if (!screenshot || !state) return written;
  const ext = path.extname(screenshot);
  const stem = screenshot.slice(0, screenshot.length - ext.length);
  const names = { mid: screenshot, first: `${stem}-first${ext || '.png'}`, last: `${stem}-last${ext || '.png'}` };
  for (const [key, file] of Object.entries(names)) {
    const data = state.images?.[key];
    if (!data) continue;
    await fsp.mkdir(path.dirname(path.resolve(file)), { recursive: true });
    await fsp.writeFile(file, Buffer.from(data.replace(/^data:image\/png;base64,/, ''), 'base64'));
    written.push(`${key} ${file}`);
  }
  if (!written.length) console.log(`note: no screenshot written (WebGL: ${state.info?.webgl ?? 'unknown'})`);
  return written;
}

// Prints the report and exits: 0 when every check passed, 1 otherwise.
export function report({ title, checks, notes, info, written, started }) {
  console.log(title);
  for (const c of checks) console.log(`${c.ok ? 'ok  ' : 'FAIL'} ${c.name}${c.detail ? ` — ${c.detail}` : ''}`);
  for (const n of notes) console.log(`note: ${n}`);
  for (const line of info) console.log(`info: ${line}`);
  for (const w of written) console.log(`info: screenshot ${w}`);
  const failed = checks.filter((c) => !c.ok).length;
  console.log(`info: took ${((Date.now() - started) / 1000).toFixed(1)} s`);
  console.log(`${checks.length - failed} passed, ${failed} failed`);
  process.exit(failed === 0 ? 0 : 1);
}
