// What the headless browser checks (scripts/threejs_check, scripts/babylon_check,
// scripts/web_check) share on the Node side: the options they take, a local HTTP server on
// 127.0.0.1, Debian's Chromium driven through playwright-core with every request to another
// origin refused, the screenshots, the report (one line per check, then "N passed, N
// failed"), and jobs: many runs of a check, each with its own arguments, in one Chromium.
//
// It imports no package, so that it needs no node_modules of its own: each check passes in
// the `chromium` of the playwright-core installed in its own folder.

import http from 'node:http';
import fs from 'node:fs';
import fsp from 'node:fs/promises';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

// What the check pages import from /shared/: publishing checks (page.mjs), and reading a
// glTF file and measuring its playback without an engine (gltf.mjs).
const SHARED = Object.fromEntries(['page.mjs', 'gltf.mjs'].map((n) => [`/shared/${n}`, fileURLToPath(new URL(n, import.meta.url))]));
const CHROMIUM = process.env.CHROMIUM ?? '/usr/bin/chromium';

// The job whose arguments are being read (its label), for usage errors.
let reading = null;

// usage(msg) for a check: prints the message (naming the job, when there are jobs) and the
// usage line, exits 2.
export function usageFor(line) {
  return (msg) => {
    if (msg) console.error(`check.mjs: ${reading ? `${reading}: ` : ''}${msg}`);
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

// Whether the module of import.meta.url `url` is the script node was started with (and not
// imported by another).
export function isMain(url) {
  return !!process.argv[1] && path.resolve(process.argv[1]) === fileURLToPath(url);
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

// Chromium's command line: headless, WebGL on SwiftShader (--disable-gpu), nothing fetched
// from the network on its own.
const CHROMIUM_ARGS = ['--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
  '--disable-background-networking', '--disable-component-update', '--disable-sync'];

// Resolves to `value` after `ms` milliseconds.
const after = (ms, value) => new Promise((resolve) => { setTimeout(resolve, ms, value); });

// One Chromium for every job of a run: launched when the first job opens its page, and again
// should it have gone (crashed, or been given up) since. Each job's page has a browser
// context of its own (its own cache, storage and WebGL contexts), closed when the job ends,
// so that no job sees what another left behind.
export class Browser {
  constructor(chromium) {
    this.chromium = chromium;
    this.browser = null;
    this.exited = null;
    this.launches = 0;
  }

  // A new browser context (launching Chromium if need be).
  async newContext(options) {
    if (!this.browser?.isConnected()) {
      this.browser = await this.chromium.launch({ executablePath: CHROMIUM, headless: true, args: CHROMIUM_ARGS, timeout: 60_000 });
      this.launches++;
      const browser = this.browser;
      this.exited = new Promise((resolve, reject) => browser.once('disconnected', () => reject(new Error('Chromium exited'))));
      this.exited.catch(() => {});
    }
    return this.whileUp(this.browser.newContext(options));
  }

  // `work`, or a rejection as soon as Chromium exits: some of playwright's calls (newPage,
  // for one) never settle when the browser dies under them.
  whileUp(work) {
    return this.exited ? Promise.race([work, this.exited]) : work;
  }

  // Closes Chromium, waiting at most 10 s for it; the next job launches another.
  async close() {
    if (this.browser) await Promise.race([this.browser.close().catch(() => {}), after(10_000)]);
    this.browser = null;
    this.exited = null;
  }
}

// Opens page (a path with its query) of the server in a fresh context of the browser (a
// Browser), waits until the page sets window.__pagecurlCheck.done and returns what it
// published, with the problems seen on the way (blocked requests, page errors, failed
// requests, HTTP errors, and what onConsole(message, problems, notes) makes of the console)
// and notes. drive(tab), if given, runs once the page has loaded, to work it as a person
// would (pointer, keys, screenshots). Closes the context and the server, and when the page
// did not report (it timed out, or Chromium failed) Chromium too: its GPU process, which every
// context shares, may still be working through what that page asked of it, and would slow
// the next job down.
export async function runPage(browser, server, page, { timeout, polling, onConsole, drive = null }) {
  const origin = `http://127.0.0.1:${server.address().port}`;
  let context, state, failed = false;
  const problems = [], notes = [];
  try {
    context = await browser.newContext({ viewport: { width: 1000, height: 800 } });
    // Nothing leaves the machine: every request not to our server is refused.
    await browser.whileUp(context.route('**/*', (route) => {
      const u = route.request().url();
      if (u.startsWith(origin + '/') || u.startsWith('data:') || u.startsWith('blob:')) return route.continue().catch(() => {});
      problems.push(`blocked request to ${u}`);
      return route.abort().catch(() => {});
    }));
    state = await browser.whileUp(open(context));
  } catch (e) {
    problems.push(`runner: ${e.message.split('\n')[0]}`);
    failed = true;
  } finally {
    if (context) await Promise.race([context.close().catch(() => {}), after(10_000)]);
    server.close();
  }
  if (failed) await browser.close();
  return { state, problems, notes };

  // Opens the page, works it (drive) and waits for its results.
  async function open(context) {
    const tab = await context.newPage();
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
    return tab.evaluate(() => window.__pagecurlCheck);
  }
}

// The page's checks, then one failed check per problem (and one when the page reported nothing).
export function checksOf({ state, problems }) {
  const checks = state?.checks ?? [];
  for (const p of problems) checks.push({ name: p, ok: false, detail: '' });
  if (!state) checks.push({ name: 'page reported results', ok: false, detail: 'no results from the page' });
  return checks;
}

// The page's images (PNG data URLs): the mid-turn view to OUT.png, the views from above of a
// printed page to OUT-first.png and OUT-last.png. Returns "KEY FILE" for each file written;
// when there was none to write, says so in notes.
export async function writeScreenshots(screenshot, state, notes) {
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
  if (!written.length) notes.push(`no screenshot written (WebGL: ${state.info?.webgl ?? 'unknown'})`);
  return written;
}

// A check's report: its title, one line per check, the notes, info and screenshots, the time
// it took, then "N passed, N failed". Returns the lines and how many checks failed.
function reportOf({ title, checks, notes, info, written, started }) {
  const lines = [title];
  for (const c of checks) lines.push(`${c.ok ? 'ok  ' : 'FAIL'} ${c.name}${c.detail ? ` — ${c.detail}` : ''}`);
  for (const n of notes) lines.push(`note: ${n}`);
  for (const line of info) lines.push(`info: ${line}`);
  for (const w of written) lines.push(`info: screenshot ${w}`);
  const failed = checks.filter((c) => !c.ok).length;
  lines.push(`info: took ${((Date.now() - started) / 1000).toFixed(1)} s`);
  lines.push(`${checks.length - failed} passed, ${failed} failed`);
  return { lines, failed };
}

// Prints a check's report and exits: 0 when every check passed, 1 otherwise (for a check
// run without jobs, such as scripts/web_check/js_check.mjs).
export function report(r) {
  const { lines, failed } = reportOf(r);
  for (const line of lines) console.log(line);
  process.exit(failed === 0 ? 0 : 1);
}

// A check's command line as jobs, each { args, expectFail (a RegExp or null), label }:
//   CHECK ARGS...                        one job, ARGS the check's own arguments;
//   --job ARGS... [--job ARGS...]...     a job per --job, ARGS up to the next --job;
//   --jobs FILE.json [--job ...]         the jobs of FILE (before any --job): a JSON array of
//                                        {"args": [ARGS...], "expect_fail": "REGEX"}.
// In any of them `--expect-fail REGEX` among a job's arguments (expect_fail in a file) says
// the job must fail, with a line of its report matching REGEX (a JavaScript regular
// expression, looked for in each line as grep -E does).
function readJobs(argv, usage) {
  const jobs = [];
  const add = (args, expectFail, where) => {
    const own = [];
    for (let i = 0; i < args.length; i++) {
      if (args[i] !== '--expect-fail') own.push(args[i]);
      else if (i + 1 >= args.length) usage(`${where}: --expect-fail needs a value`);
      else expectFail = args[++i];
    }
    let pattern = null;
    if (expectFail !== null) {
      try { pattern = new RegExp(expectFail); } catch (e) { usage(`${where}: --expect-fail ${JSON.stringify(expectFail)} is not a regular expression (${e.message})`); }
    }
    jobs.push({ args: own, expectFail: pattern, label: `job ${jobs.length + 1}` });
  };
  if (!argv.includes('--job') && !argv.includes('--jobs')) {
    add(argv, null, 'the command line');
    return jobs;
  }
  let i = 0;
  for (; i < argv.length && argv[i] !== '--job'; i++) {
    if (argv[i] !== '--jobs' || i + 1 >= argv.length) usage(argv[i] === '--jobs' ? '--jobs needs a file' : `unexpected argument ${argv[i]} before the first --job`);
    const file = argv[++i];
    let list;
    try { list = JSON.parse(fs.readFileSync(file, 'utf8')); } catch (e) { usage(`--jobs ${file}: ${e.message}`); }
    if (!Array.isArray(list)) usage(`--jobs ${file}: not a JSON array of jobs`);
    list.forEach((job, k) => {
      const where = `${file}, job ${k + 1}`;
      const extra = Object.keys(job ?? {}).filter((key) => key !== 'args' && key !== 'expect_fail');
      if (!Array.isArray(job?.args) || !job.args.every((a) => typeof a === 'string')) usage(`${where}: "args" must be an array of strings`);
      if (extra.length) usage(`${where}: unknown key ${extra[0]} (a job has "args" and, to fail, "expect_fail")`);
      if (job.expect_fail !== undefined && typeof job.expect_fail !== 'string') usage(`${where}: "expect_fail" must be a string`);
      add(job.args, job.expect_fail ?? null, where);
    });
  }
  let current = null;
  for (; i <= argv.length; i++) {
    if (i === argv.length || argv[i] === '--job') {
      if (current) add(current, null, `job ${jobs.length + 1}`);
      current = [];
    } else current.push(argv[i]);
  }
  if (!jobs.length) usage('no jobs');
  return jobs;
}

const quoted = (a) => (/^[A-Za-z0-9_@%+=:,./-]+$/.test(a) ? a : `'${a.replace(/'/g, `'\\''`)}'`);

// Runs a command line of jobs (readJobs) in one Chromium, one after the other, prints each
// job's report, and exits. `checks` maps a kind of check to
//   { prepare(args) -> opts: reads and checks the job's arguments (a usage error exits 2),
//     run(browser, opts) -> { title, checks, notes, info, written, started } }
// With one kind, a job's arguments are that check's own; with more, the first names the kind.
// Every job's arguments are read before Chromium starts, so that a mistake in the last is
// told at once.
//
// One job without --expect-fail prints its report as the check always has, and exits 0 when
// every check passed, 1 otherwise. Otherwise each job's report follows a header line, then
// its outcome: "PASS job I/N" when every check passed, or for a job that must fail, when it
// failed with a line matching its pattern (then only those lines are shown, and "(failed as
// it should)"); "FAIL job I/N: why" when not. The run exits 1 if any job's outcome is not the
// one expected, 0 otherwise.
export async function runJobs(chromium, checks, argv = process.argv.slice(2)) {
  // Should node run out of work before the end (a promise that never settles), the run fails.
  process.exitCode = 1;
  const script = path.basename(process.argv[1] ?? 'check.mjs');
  const kinds = Object.keys(checks);
  const usage = usageFor(`usage: node ${script} ${kinds.length > 1 ? `${kinds.join('|')} ARGS` : 'ARGS'} [--expect-fail REGEX]\n` +
    `       node ${script} [--jobs JOBS.json] [--job ${kinds.length > 1 ? 'KIND ' : ''}ARGS [--expect-fail REGEX]]...`);
  const jobs = readJobs(argv, usage);
  for (const [n, job] of jobs.entries()) {
    reading = jobs.length > 1 ? `job ${n + 1} (${job.args.map(quoted).join(' ')})` : null;
    let args = job.args;
    if (kinds.length > 1) {
      if (!kinds.includes(args[0])) usage(`the first argument must name the check: ${kinds.join(' or ')}`);
      job.check = checks[args[0]];
      args = args.slice(1);
    } else job.check = checks[kinds[0]];
    job.opts = job.check.prepare(args);
  }
  reading = null;

  const plain = jobs.length === 1 && !jobs[0].expectFail;
  const browser = new Browser(chromium);
  const started = Date.now();
  const wrong = [];
  try {
    for (const [n, job] of jobs.entries()) {
      const name = `job ${n + 1}/${jobs.length}`;
      if (!plain) console.log(`\n== ${name}: ${script} ${job.args.map(quoted).join(' ')}${job.expectFail ? `  (must fail: /${job.expectFail.source}/)` : ''}`);
      // However a job goes wrong, the next one runs: a job that outlives its own timeout (the
      // page's load and its checks may each take that long) by a minute is given up, with
      // its Chromium.
      const limit = 2 * (job.opts.timeout ?? 300) + 60;
      let report;
      try {
        const result = await Promise.race([job.check.run(browser, job.opts), after(limit * 1000, null)]);
        if (result) report = reportOf(result);
        else {
          report = { lines: [`FAIL the job ended within ${limit} s (twice its timeout, and a minute)`], failed: 1 };
          await browser.close();
        }
      } catch (e) {
        report = { lines: [`${script}: ${e.stack ?? e}`, 'FAIL the check ran to its end'], failed: 1 };
      }
      if (plain) {
        for (const line of report.lines) console.log(line);
        await browser.close();
        process.exit(report.failed === 0 ? 0 : 1);
      }
      const matching = job.expectFail ? report.lines.filter((line) => job.expectFail.test(line)) : [];
      let outcome;
      if (!job.expectFail) outcome = report.failed === 0 ? null : `${report.failed} check(s) failed`;
      else if (report.failed === 0) outcome = `expected to fail with a line matching /${job.expectFail.source}/, but every check passed`;
      else outcome = matching.length ? null : `it failed, but not with a line matching /${job.expectFail.source}/`;
      const shown = job.expectFail && outcome === null ? matching : report.lines;
      for (const line of shown) console.log(line);
      if (outcome === null) console.log(`PASS ${name}${job.expectFail ? ' (failed as it should)' : ''}`);
      else {
        console.log(`FAIL ${name}: ${outcome}`);
        wrong.push(`${name}: ${script} ${job.args.map(quoted).join(' ')}`);
      }
    }
  } finally {
    await browser.close();
  }
  const seconds = ((Date.now() - started) / 1000).toFixed(1);
  console.log(`\n${jobs.length} jobs in ${seconds} s, Chromium launched ${browser.launches} time(s): ` +
    `${jobs.length - wrong.length} as expected, ${wrong.length} not`);
  for (const w of wrong) console.log(`  not as expected: ${w}`);
  process.exit(wrong.length ? 1 : 0);
}
