// Validates glTF files with the Khronos glTF-Validator and prints every message.
//
//   node scripts/validator/validate.mjs FILE.glb FILE.gltf ...
//
// Exits 1 if any file has an error or a warning; infos and hints are listed but allowed.
import { readFile } from 'node:fs/promises';
import path from 'node:path';
import validator from 'gltf-validator';

const severities = ['error', 'warning', 'info', 'hint'];
let failed = 0;
for (const file of process.argv.slice(2)) {
  const data = new Uint8Array(await readFile(file));
  const report = await validator.validateBytes(data, {
    uri: path.basename(file),
    maxIssues: 0,
    // .gltf files name their .bin (and images) by relative URI.
    externalResourceFunction: async (uri) =>
      new Uint8Array(await readFile(path.resolve(path.dirname(file), decodeURIComponent(uri)))),
  });
  const n = report.issues;
  console.log(`${file}: ${n.numErrors} errors, ${n.numWarnings} warnings, ${n.numInfos} infos, ${n.numHints} hints`);
  for (const m of n.messages) {
    console.log(`  ${severities[m.severity]} ${m.code} ${m.pointer ?? ''}: ${m.message}`);
  }
  if (n.numErrors > 0 || n.numWarnings > 0) failed += 1;
}
if (failed > 0) {
  console.log(`${failed} file(s) failed validation`);
  process.exit(1);
}
