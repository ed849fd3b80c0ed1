#!/usr/bin/env node
// Serves the example on http://127.0.0.1:8000/ (PORT=N for another port): the repository's
// web/ and fixtures/ folders, read only, and nothing else. No dependencies.
//
//   npm ci --prefix web/example && node web/example/serve.mjs
import http from 'node:http';
import fs from 'node:fs';
import path from 'node:path';
import { fileURLToPath } from 'node:url';

const ROOT = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');
const TYPES = { '.html': 'text/html; charset=utf-8', '.js': 'text/javascript; charset=utf-8', '.json': 'application/json',
  '.glsl': 'text/plain; charset=utf-8', '.png': 'image/png', '.jpg': 'image/jpeg' };
const port = Number(process.env.PORT ?? 8000);

http.createServer((req, res) => {
  let p;
  try { p = decodeURIComponent(new URL(req.url, 'http://127.0.0.1').pathname); } catch { p = ''; }
  if (p === '/') { res.writeHead(302, { location: '/web/example/' }); return res.end(); }
  if (p.endsWith('/')) p += 'index.html';
  const file = path.resolve(ROOT, '.' + p);
  const allowed = ['web', 'fixtures'].some((d) => file.startsWith(path.join(ROOT, d) + path.sep));
  fs.readFile(allowed ? file : '', (err, body) => {
    if (err) { res.writeHead(404, { 'content-type': 'text/plain' }); return res.end('not found'); }
    res.writeHead(200, { 'content-type': TYPES[path.extname(file)] ?? 'application/octet-stream' });
    res.end(body);
  });
}).listen(port, '127.0.0.1', () => console.log(`the example is at http://127.0.0.1:${port}/`));
