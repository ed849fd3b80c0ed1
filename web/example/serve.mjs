#!/usr/bin/env node
// Serves the example on http://127.0.0.1:8000/ (PORT=N for another port): the regular files of
// the repository's web/ and fixtures/ folders, read only, and nothing else. No dependencies.
//
//   npm ci --prefix web/example && node web/example/serve.mjs
//
// Whatever a page (or anything else on the machine) sends, the server answers and keeps
// running: only GET and HEAD, only requests whose Host is the loopback address and port it
// listens on (so that a web page on another name, rebound to 127.0.0.1, cannot read it), only
// paths that decode to text without NUL, and only regular files whose real path (links
// followed) lies inside web/ or fixtures/. EXAMPLE_ROOT=DIR serves DIR's web/ and fixtures/
// instead of the repository's (for the tests of this server).
import http from 'node:http';
import fs from 'node:fs/promises';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const ROOT = path.resolve(process.env.EXAMPLE_ROOT ?? path.join(path.dirname(fileURLToPath(import.meta.url)), '..', '..'));
const FOLDERS = ['web', 'fixtures'];
const TYPES = { '.html': 'text/html; charset=utf-8', '.js': 'text/javascript; charset=utf-8', '.mjs': 'text/javascript; charset=utf-8',
  '.json': 'application/json', '.glsl': 'text/plain; charset=utf-8', '.png': 'image/png', '.jpg': 'image/jpeg' };
// The largest file served: the example's own files are far smaller.
const MAX_BYTES = 64 << 20;
const HOST = '127.0.0.1';
const port = Number(process.env.PORT ?? 8000);

/** The real paths of the folders served, each with a separator after it. */
const allowed = Promise.all(FOLDERS.map(async (d) => {
  try { return (await fs.realpath(path.join(ROOT, d))) + path.sep; } catch { return null; }
})).then((dirs) => dirs.filter(Boolean));

/** Sends a short plain-text answer. */
function answer(res, status, text, headers = {}) {
  res.writeHead(status, { 'content-type': 'text/plain; charset=utf-8', 'cache-control': 'no-store', ...headers });
  res.end(text + '\n');
}

/** The file a request path names, or null: decoded, without NUL, inside a folder served. */
async function resolve(urlPath) {
  let p;
  try { p = decodeURIComponent(urlPath); } catch { return null; }
  if (p.includes('\0') || !p.startsWith('/')) return null;
  if (p.endsWith('/')) p += 'index.html';
  let real;
  try { real = await fs.realpath(path.join(ROOT, p)); } catch { return null; }
  return (await allowed).some((dir) => real.startsWith(dir)) ? real : null;
}

async function serve(req, res) {
  const hosts = [`${HOST}:${port}`, `localhost:${port}`];
  if (!hosts.includes((req.headers.host ?? '').toLowerCase())) return answer(res, 421, `only ${hosts.join(' or ')}`);
  if (req.method !== 'GET' && req.method !== 'HEAD') return answer(res, 405, 'only GET and HEAD', { allow: 'GET, HEAD' });
  let url;
  try { url = new URL(req.url, `http://${HOST}:${port}`); } catch { return answer(res, 400, 'bad request'); }
  if (url.pathname === '/') return answer(res, 302, 'see /web/example/', { location: '/web/example/' });
  const file = await resolve(url.pathname);
  if (!file) return answer(res, 404, 'not found');
  let handle;
  try {
    // O_NONBLOCK: a FIFO put in a folder is opened without waiting for a writer, then refused.
    handle = await fs.open(file, fs.constants.O_RDONLY | fs.constants.O_NONBLOCK);
    const stat = await handle.stat();
    if (!stat.isFile() || stat.size > MAX_BYTES) return answer(res, 404, 'not found');
    const body = await handle.readFile();
    res.writeHead(200, { 'content-type': TYPES[path.extname(file)] ?? 'application/octet-stream',
      'content-length': body.length, 'cache-control': 'no-store', 'x-content-type-options': 'nosniff' });
    res.end(req.method === 'HEAD' ? undefined : body);
  } catch {
    if (!res.headersSent) answer(res, 404, 'not found');
    else res.destroy();
  } finally {
    await handle?.close().catch(() => {});
  }
}

const server = http.createServer((req, res) => {
  serve(req, res).catch(() => { if (!res.headersSent) answer(res, 500, 'error'); else res.destroy(); });
});
// A malformed request line or header ends that connection, not the server.
server.on('clientError', (err, socket) => {
  const status = err.code === 'HPE_HEADER_OVERFLOW' ? '431 Request Header Fields Too Large' : '400 Bad Request';
  if (socket.writable) socket.end(`HTTP/1.1 ${status}\r\nconnection: close\r\n\r\n`);
  else socket.destroy();
});
server.listen(port, HOST, () => console.log(`the example is at http://${HOST}:${port}/`));
