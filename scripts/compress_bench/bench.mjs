#!/usr/bin/env node
// BENCHMARKS.md's `--compress` figures, in one run: pagecurl's default export plain and with
// --compress, the former default (31 evenly spaced keys, LINEAR), and gltfpack -cc of both
// plain files, each measured by measure.mjs against the same reference (size, playback stretch,
// position and normal error at 240 Hz); then the budget checked: the compressed default must
// be no larger than gltfpack -cc makes the former default, with at most half its stretch and
// position error.
//
//   npm ci --prefix scripts/compress_bench
//   node scripts/compress_bench/bench.mjs [--pagecurl PATH] [--out DIR]
//
// --pagecurl defaults to target/release/pagecurl (or $CARGO_TARGET_DIR/release/pagecurl);
// --out keeps the files (default: a temporary folder, removed). Prints pagecurl's own summary
// of the compressed export, then a Markdown table.
// Exit status: 0 within the budget, 1 over it (or a step failed), 2 usage error.

import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { execFileSync } from 'node:child_process';
import { fileURLToPath } from 'node:url';

const HERE = path.dirname(fileURLToPath(import.meta.url));
const USAGE = 'usage: node bench.mjs [--pagecurl PATH] [--out DIR]';

function usage(message) {
  console.error(`bench.mjs: ${message}\n${USAGE}`);
  process.exit(2);
}

const o = { pagecurl: path.join(process.env.CARGO_TARGET_DIR ?? 'target', 'release', 'pagecurl'), out: null };
const argv = process.argv.slice(2);
for (let i = 0; i < argv.length; i++) {
  const value = () => (i + 1 < argv.length ? argv[++i] : usage(`${argv[i]} needs a value`));
  if (argv[i] === '--pagecurl') o.pagecurl = value();
  else if (argv[i] === '--out') o.out = value();
  else usage(`unknown argument ${argv[i]}`);
}
if (!fs.existsSync(o.pagecurl)) usage(`no pagecurl binary at ${o.pagecurl}: build it (cargo build --release) or give --pagecurl`);
const out = o.out ?? fs.mkdtempSync(path.join(os.tmpdir(), 'compress-bench-'));
fs.mkdirSync(out, { recursive: true });
const at = (name) => path.join(out, name);

const run = (cmd, args) => execFileSync(cmd, args, { encoding: 'utf8', stdio: ['ignore', 'pipe', 'inherit'] });
const pagecurl = (name, ...args) => run(o.pagecurl, ['export', '-o', at(name), ...args]);
const gltfpack = (from, to) => run(process.execPath, [path.join(HERE, 'node_modules', 'gltfpack', 'cli.js'), '-cc', '-i', at(from), '-o', at(to)]);

try {
  // A key at every instant measured: the exact turn there, whatever the interpolation.
  pagecurl('reference.glb', '--frames', '241', '--fps', '240', '--interpolation', 'step');
  pagecurl('default.glb');
  const summary = pagecurl('default-compress.glb', '--compress');
  pagecurl('former.glb', '--frames', '31', '--interpolation', 'linear');
  gltfpack('default.glb', 'default-gltfpack.glb');
  gltfpack('former.glb', 'former-gltfpack.glb');
  console.log(`pagecurl export -o default-compress.glb --compress\n  ${summary.trim()}`);
  const files = ['default.glb', 'default-compress.glb', 'default-gltfpack.glb', 'former.glb', 'former-gltfpack.glb'];
  const measured = JSON.parse(run(process.execPath, [path.join(HERE, 'measure.mjs'), '--reference', at('reference.glb'), ...files.map(at), '--json']));
  const rows = Object.fromEntries(measured.rows.map((r) => [r.file, r]));
  const what = {
    'default.glb': '`pagecurl export` (default)',
    'default-compress.glb': '`pagecurl export --compress`',
    'default-gltfpack.glb': '`gltfpack -cc` of the default',
    'former.glb': '`--frames 31 --interpolation linear` (the former default)',
    'former-gltfpack.glb': '`gltfpack -cc` of the former default',
  };
  console.log(`\n| file | bytes | targets | interpolation | playback stretch | position error (page heights) | normal error |`);
  console.log('|---|---:|---:|---|---:|---:|---:|');
  for (const f of files) {
    const r = rows[f];
    console.log(`| ${what[f]} | ${r.bytes} | ${r.targets} | ${r.interpolation} | ${r.stretch.toExponential(2)} | ${r.position.toExponential(2)} | ${r.normal.toFixed(2)}° |`);
  }
  console.log(`\nplayed at ${measured.rate} Hz (${measured.instants} instants) against a key at every instant; the exact turn's own chord stretch is ${rows['default.glb'].reference.toExponential(2)}`);
  const [mine, theirs] = [rows['default-compress.glb'], rows['former-gltfpack.glb']];
  const budget = [
    [mine.bytes <= theirs.bytes, `size ${mine.bytes} <= ${theirs.bytes} bytes`],
    [mine.stretch <= theirs.stretch / 2, `stretch ${mine.stretch.toExponential(2)} <= ${(theirs.stretch / 2).toExponential(2)}`],
    [mine.position <= theirs.position / 2, `position ${mine.position.toExponential(2)} <= ${(theirs.position / 2).toExponential(2)} page heights`],
  ];
  for (const [ok, text] of budget) console.log(`[bench] ${ok ? 'ok  ' : 'FAIL'} --compress against gltfpack -cc of the former default: ${text}`);
  process.exitCode = budget.every(([ok]) => ok) ? 0 : 1;
} catch (e) {
  console.error(`bench.mjs: ${e.message ?? e}`);
  process.exitCode = 1;
} finally {
  if (!o.out) fs.rmSync(out, { recursive: true, force: true });
}
