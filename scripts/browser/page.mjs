// What the check pages (scripts/threejs_check/index.html, scripts/babylon_check/index.html)
// share, served to them by runner.mjs as /shared/page.mjs: running and publishing the checks,
// and reading a printed page off a render seen from above.

const state = window.__pagecurlCheck;

// Runs the page's checks, async run(), and tells the runner when they are done, also when
// run throws (a failed check) or an error escapes it (kept as state.fatal).
export function runChecks(run) {
  window.addEventListener('error', (e) => { state.fatal = state.fatal ?? String(e.message); });
  run().catch((e) => {
    state.fatal = `${e?.name ?? 'Error'}: ${e?.message ?? e}`;
    check('page script ran to the end', false, state.fatal);
  }).finally(() => { state.done = true; });
}

// Publishes one check on window.__pagecurlCheck (and in the page's log); returns ok.
export function check(name, ok, detail = '') {
  state.checks.push({ name, ok: !!ok, detail: String(detail) });
  document.getElementById('log').textContent += `${ok ? 'ok  ' : 'FAIL'} ${name}${detail ? ' — ' + detail : ''}\n`;
  return !!ok;
}

// The quadrant colours of fixtures/front.png and fixtures/back.jpg (sRGB), each read the
// right way round: top-left, top-right, bottom-left, bottom-right.
const PRINT_COLOURS = {
  front: { 'top-left': ['red', [220, 30, 30]], 'top-right': ['green', [30, 180, 30]], 'bottom-left': ['blue', [30, 30, 220]], 'bottom-right': ['yellow', [230, 210, 20]] },
  back: { 'top-left': ['orange', [240, 120, 0]], 'top-right': ['purple', [120, 0, 160]], 'bottom-left': ['teal', [0, 160, 160]], 'bottom-right': ['grey', [90, 90, 90]] },
};
const BACKGROUND = [0, 0, 0];
const TOLERANCE = 40; // sRGB distance from the image's colour

const dist3 = (a, b) => Math.hypot(a[0] - b[0], a[1] - b[1], a[2] - b[2]);
const rgbStr = (c) => `(${c.map((x) => Math.round(x)).join(',')})`;
// The 8 print colours and the background, to name what a pixel shows.
const palette = [['background', BACKGROUND]];
for (const face of ['front', 'back']) for (const [name, rgb] of Object.values(PRINT_COLOURS[face])) palette.push([`${face} ${name}`, rgb]);
const nameOf = (c) => palette.reduce((best, [n, rgb]) => (dist3(c, rgb) < best[1] ? [n, dist3(c, rgb)] : best), ['?', Infinity]);

// A printed page rendered from above on a black background, without lighting that changes
// its colours: px holds the RGBA bytes of the width × height render, row 0 at the bottom (as
// WebGL reads them), and place(fx, fy) is the pixel [column, row from the top] of the point
// of the page's face at fractions fx, fy of its width and height from its top-left corner as
// seen there. Returns
//   placed: { ok, detail }, whether the page is drawn (the pixels that are not the
//     background) within 3 pixels of where its geometry projects;
//   print: { ok, quadrants: [{ text, distance }] }, whether the middle of each quadrant shows
//     that quadrant's colour of the `face` print ('front' or 'back'), and what each shows.
export function readPrintFromAbove(px, width, height, place, face) {
  const at = (col, rowFromTop) => {
    const i = 4 * ((height - 1 - rowFromTop) * width + col);
    return [px[i], px[i + 1], px[i + 2]];
  };
  const patch = (cx, cy, r = 3) => {
    const sum = [0, 0, 0];
    let n = 0;
    for (let dy = -r; dy <= r; dy++) for (let dx = -r; dx <= r; dx++) {
      const c = at(Math.round(cx) + dx, Math.round(cy) + dy);
      sum[0] += c[0]; sum[1] += c[1]; sum[2] += c[2]; n++;
    }
    return sum.map((s) => s / n);
  };
  // Where the page is on the screen, from its geometry ...
  const a = place(0, 0), b = place(1, 1);
  const want = { left: Math.min(a[0], b[0]), right: Math.max(a[0], b[0]), top: Math.min(a[1], b[1]), bottom: Math.max(a[1], b[1]) };
  // ... and where the render put it.
  const got = { left: Infinity, right: -Infinity, top: Infinity, bottom: -Infinity };
  for (let row = 0; row < height; row++) for (let col = 0; col < width; col++) {
    if (dist3(at(col, row), BACKGROUND) > 30) {
      got.left = Math.min(got.left, col); got.right = Math.max(got.right, col + 1);
      got.top = Math.min(got.top, row); got.bottom = Math.max(got.bottom, row + 1);
    }
  }
  const off = Math.max(...['left', 'right', 'top', 'bottom'].map((e) => Math.abs(got[e] - want[e])));
  const r2 = (q) => `[${Math.round(q.left)}, ${Math.round(q.right)}] × [${Math.round(q.top)}, ${Math.round(q.bottom)}]`;
  const placed = { ok: off <= 3, detail: `drawn at columns × rows ${r2(got)}, geometry projects to ${r2(want)} (off by ${off.toFixed(1)} px)` };

  const quadrants = [];
  let ok = true;
  for (const [quadrant, fx, fy] of [['top-left', 0.25, 0.25], ['top-right', 0.75, 0.25], ['bottom-left', 0.25, 0.75], ['bottom-right', 0.75, 0.75]]) {
    const c = patch(...place(fx, fy));
    const [wantName, wantRgb] = PRINT_COLOURS[face][quadrant];
    const [seen] = nameOf(c);
    const distance = dist3(c, wantRgb);
    const good = seen === `${face} ${wantName}` && distance <= TOLERANCE;
    ok = ok && good;
    quadrants.push({ text: `${quadrant} ${rgbStr(c)} = ${seen}${good ? '' : ` (want ${face} ${wantName} ${rgbStr(wantRgb)})`}`, distance });
  }
  return { placed, print: { ok, quadrants } };
}
