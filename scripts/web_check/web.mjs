#!/usr/bin/env node
// The web checks that need a browser, in one Chromium: the GLSL shader library on the GPU
// (gpu.mjs) and the web example dragged by its corner (example.mjs), as many jobs of each as
// given. A job's first argument names its check, the rest are that check's own arguments:
//
//   npm ci --prefix web/example && npm ci --prefix scripts/web_check
//   node scripts/web_check/web.mjs --job gpu --pagecurl target/release/pagecurl \
//        --job gpu --pagecurl target/release/pagecurl --break sign --expect-fail 'FAIL default turn' \
//        --job example --mode free
//
// --expect-fail REGEX marks a job that must fail, with a line of its report matching REGEX;
// --jobs FILE.json reads jobs from a file ([{"args": ["gpu", ...], "expect_fail": "..."}]).
// Each job's page opens in a browser context of its own. See runJobs in ../browser/runner.mjs.
// Exit status: 0 every job passed (or failed as it should), 1 one did not, 2 usage error.

import { chromium } from 'playwright-core';
import { runJobs } from '../browser/runner.mjs';
import { gpuCheck } from './gpu.mjs';
import { exampleCheck } from './example.mjs';

runJobs(chromium, { gpu: gpuCheck, example: exampleCheck }).catch((e) => { console.error(`web.mjs: ${e.stack ?? e}`); process.exit(1); });
