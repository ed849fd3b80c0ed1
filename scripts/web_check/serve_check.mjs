// The web example's server (web/example/serve.mjs) against what a careless or hostile client
// sends: it answers every request, serves only the regular files of web/ and fixtures/ (no link
// out of them, no FIFO, no folder), answers only requests for its own loopback Host, and is
// still serving afterwards. It runs the server on a folder of its own (EXAMPLE_ROOT) holding a
// link to a file outside, a link to a folder outside, a FIFO and a folder.
//
//   node scripts/web_check/serve_check.mjs [--server PATH]
//
// Prints `PASS`/`FAIL <what>` a case and exits 1 if any case fails.
import { spawn, execFileSync } from 'node:child_process';
import fs from 'node:fs';
import net from 'node:net';
import os from 'node:os';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const args = process.argv.slice(2);
const server = path.resolve(args[args.indexOf('--server') + 1] && args.includes('--server')
  ? args[args.indexOf('--server') + 1] : path.join(here, '..', '..', 'web', 'example', 'serve.mjs'));

const root = fs.mkdtempSync(path.join(os.tmpdir(), 'serve-check-'));
const outside = fs.mkdtempSync(path.join(os.tmpdir(), 'serve-outside-'));
fs.writeFileSync(path.join(outside, 'private.txt'), 'secret\n');
for (const d of ['web/example', 'fixtures', 'other']) fs.mkdirSync(path.join(root, d), { recursive: true });
fs.writeFileSync(path.join(root, 'web/example/index.html'), '<p>example</p>\n');
fs.writeFileSync(path.join(root, 'fixtures/front.png'), 'png');
fs.writeFileSync(path.join(root, 'other/not-served.txt'), 'no\n');
fs.symlinkSync(path.join(outside, 'private.txt'), path.join(root, 'web/private.txt'));
fs.symlinkSync(outside, path.join(root, 'web/outside'));
fs.symlinkSync(path.join(root, 'web/example/index.html'), path.join(root, 'web/inside-link.html'));
execFileSync('mkfifo', [path.join(root, 'web/fifo.js')]);
fs.mkdirSync(path.join(root, 'web/folder.js'));

const port = 20000 + Math.floor(Math.random() * 20000);
const child = spawn(process.execPath, [server], { env: { ...process.env, PORT: String(port), EXAMPLE_ROOT: root },
  stdio: ['ignore', 'pipe', 'pipe'] });
let log = '';
child.stdout.on('data', (d) => { log += d; });
child.stderr.on('data', (d) => { log += d; });
let exited = null;
child.on('exit', (code, signal) => { exited = signal ?? code; });

/** Sends `raw` bytes, returns the status code answered (0: none, the connection closed). */
function send(raw, timeoutMs = 5000) {
  return new Promise((resolve) => {
    const socket = net.connect(port, '127.0.0.1');
    let data = '';
    const done = () => { socket.destroy(); const m = /^HTTP\/1\.[01] (\d{3})/.exec(data); resolve(m ? Number(m[1]) : 0); };
    socket.setTimeout(timeoutMs, done);
    socket.on('data', (d) => { data += d; });
    socket.on('end', done);
    socket.on('error', done);
    socket.on('connect', () => socket.write(raw));
  });
}
const get = (target, host = `127.0.0.1:${port}`, method = 'GET') =>
  send(`${method} ${target} HTTP/1.1\r\nHost: ${host}\r\nConnection: close\r\n\r\n`);

async function waitUp() {
  for (let i = 0; i < 100; i++) {
    if (await get('/web/example/index.html') === 200) return true;
    await new Promise((r) => setTimeout(r, 100));
  }
  return false;
}

let failed = 0;
function check(what, ok) {
  console.log(`${ok ? 'PASS' : 'FAIL'} ${what}`);
  if (!ok) failed++;
}

try {
  check('the server starts and serves web/example/index.html', await waitUp());
  const cases = [
    ['a file of web/', () => get('/web/example/index.html'), 200],
    ['a file of fixtures/', () => get('/fixtures/front.png'), 200],
    ['a link inside web/ to a file inside it', () => get('/web/inside-link.html'), 200],
    ['HEAD of a file', () => get('/web/example/index.html', undefined, 'HEAD'), 200],
    ['/ (redirect to the example)', () => get('/'), 302],
    ['a NUL in the path (%00)', () => get('/web/example/index.html%00'), 404],
    ['a malformed escape (%ZZ)', () => get('/web/%ZZ'), 404],
    ['an escaped climb out (%2e%2e/)', () => get('/web/%2e%2e/other/not-served.txt'), 404],
    ['a climb out (../)', () => get('/web/../other/not-served.txt'), 404],
    ['a folder not served', () => get('/other/not-served.txt'), 404],
    ['a link to a file outside', () => get('/web/private.txt'), 404],
    ['a link to a folder outside', () => get('/web/outside/private.txt'), 404],
    ['a FIFO', () => get('/web/fifo.js'), 404],
    ['a folder named like a file', () => get('/web/folder.js'), 404],
    ['a missing file', () => get('/web/nothing.js'), 404],
    ['another Host (a rebound name)', () => get('/web/example/index.html', `evil.example:${port}`), 421],
    ['another port in Host', () => get('/web/example/index.html', `127.0.0.1:${port + 1}`), 421],
    ['no Host', () => send('GET /web/example/index.html HTTP/1.0\r\n\r\n'), 421],
    ['POST', () => get('/web/example/index.html', undefined, 'POST'), 405],
    ['a request line that is not HTTP', () => send('\u0000\u0001garbage\r\n\r\n'), 400],
    ['an absolute-form target to another host', () => get('http://evil.example/web/example/index.html'), 200],
    ['a header too long', () => send(`GET / HTTP/1.1\r\nHost: 127.0.0.1:${port}\r\nX: ${'a'.repeat(70000)}\r\n\r\n`), 431],
  ];
  for (const [what, request, expected] of cases) {
    const status = await request();
    check(`${what}: ${expected} (got ${status})`, status === expected);
  }
  check('still serving after all of them', await get('/web/example/index.html') === 200 && exited === null);
} finally {
  child.kill();
  fs.rmSync(root, { recursive: true, force: true });
  fs.rmSync(outside, { recursive: true, force: true });
}
if (failed) {
  console.log(log.trim());
  console.log(`FAIL ${failed} case(s) of the example server`);
  process.exit(1);
}
console.log('the example server answered every case');
