// A printed page turned by dragging its lower outer corner: three.js draws it with
// pagecurl's GLSL library (web/pagecurl.glsl, made by `pagecurl shader --lang glsl`) in a
// ShaderMaterial, and web/pagecurl.js finds the turn's instant (or, with ?mode=free, the
// free pose) that puts the corner under the pointer. Releasing finishes the turn past its
// middle and undoes it before.
//
// Query: ?mode=along (default) or free.
import * as THREE from 'three';
import * as pc from '/web/pagecurl.js';

const params = new URLSearchParams(location.search);
const MODE = params.get('mode') === 'free' ? 'free' : 'along';
const SIZE = pc.DEFAULT_SIZE;
const GRID = { cols: 24, rows: 36 };
const PLACEMENT = { orientation: 'flat', direction: 'ltr', thickness: 1e-4 }; // as web/pagecurl.glsl was made
const GRAB_RADIUS_PX = 40;
const TURNS_PER_SECOND = 1.2; // how fast a released page finishes (or undoes) its turn

const [library, curves] = await Promise.all([
  fetch('/web/pagecurl.glsl').then((r) => r.text()),
  fetch('/web/example/turn.json').then((r) => r.json()),
]);

// --- the page: front and back grids with their page points and the export's UVs ------------
function grid(side) {
  const { cols, rows } = GRID;
  const xy = [], uv = [], rest = [], index = [];
  for (let j = 0; j <= rows; j++) for (let i = 0; i <= cols; i++) {
    const x = Math.fround(SIZE.width * i / cols), y = Math.fround(SIZE.height * j / rows);
    xy.push(x, y);
    rest.push(x, 0, -y);
    // glTF's UV convention (origin top-left, v down); the back reads with the binding on its right.
    uv.push(side > 0 ? i / cols : 1 - i / cols, 1 - j / rows);
  }
  const at = (i, j) => j * (cols + 1) + i;
  for (let j = 0; j < rows; j++) for (let i = 0; i < cols; i++) {
    const a = at(i, j), b = at(i + 1, j), c = at(i + 1, j + 1), d = at(i, j + 1);
    // Split along the (+x, +y) diagonal; counter-clockwise seen from the face's own side.
    index.push(...(side > 0 ? [a, b, c, a, c, d] : [a, c, b, a, d, c]));
  }
  const g = new THREE.BufferGeometry();
  g.setAttribute('position', new THREE.Float32BufferAttribute(rest, 3));
  g.setAttribute('page_xy', new THREE.Float32BufferAttribute(xy, 2));
  g.setAttribute('uv', new THREE.Float32BufferAttribute(uv, 2));
  g.setIndex(index);
  return g;
}

const vertexShader = (side) => `${library}
in vec2 page_xy;
uniform vec3 curl;
out vec2 v_uv;
out vec3 v_normal;
void main() {
  vec3 p = ${side > 0 ? 'pagecurl_position' : 'pagecurl_back_position'}(page_xy, curl);
  v_normal = ${side > 0 ? 'pagecurl_normal' : 'pagecurl_back_normal'}(page_xy, curl);
  v_uv = uv;
  gl_Position = projectionMatrix * modelViewMatrix * vec4(p, 1.0);
}`;

const fragmentShader = `
uniform sampler2D print;
uniform float unlit;
in vec2 v_uv;
in vec3 v_normal;
out vec4 fragment;
void main() {
  vec3 colour = texture(print, v_uv).rgb;
  float light = 0.6 + 0.4 * max(dot(normalize(v_normal), normalize(vec3(0.3, 1.0, 0.6))), 0.0);
  fragment = vec4(colour * mix(light, 1.0, unlit), 1.0);
}`;

const loader = new THREE.TextureLoader();
async function print(url) {
  const t = await loader.loadAsync(url);
  // The print's bytes as they are (no colour conversion), laid on with glTF's UVs.
  t.flipY = false;
  t.colorSpace = THREE.NoColorSpace;
  t.magFilter = THREE.NearestFilter;
  return t;
}
const [frontPrint, backPrint] = await Promise.all([print('/fixtures/front.png'), print('/fixtures/back.jpg')]);
const uniforms = { curl: { value: new THREE.Vector3(pc.FLAT_THETA, -6 * SIZE.height, 0) }, unlit: { value: 0 } };
const material = (side, map) => new THREE.ShaderMaterial({
  glslVersion: THREE.GLSL3, vertexShader: vertexShader(side), fragmentShader,
  uniforms: { ...uniforms, print: { value: map } }, side: THREE.FrontSide,
});
const front = new THREE.Mesh(grid(1), material(1, frontPrint));
const back = new THREE.Mesh(grid(-1), material(-1, backPrint));
for (const m of [front, back]) m.frustumCulled = false; // the shader moves every vertex

// The rest of the book: grey stacks on both sides of the binding, just under the page.
const bed = new THREE.Mesh(new THREE.PlaneGeometry(2 * SIZE.width * 1.04, SIZE.height * 1.04).rotateX(-Math.PI / 2),
  new THREE.MeshBasicMaterial({ color: 0x6b6660 }));
bed.position.set(0, -5e-4, -SIZE.height / 2);

const scene = new THREE.Scene();
scene.background = new THREE.Color(0x202428);
scene.add(front, back, bed);
const canvas = document.getElementById('page');
const renderer = new THREE.WebGLRenderer({ canvas, antialias: true, preserveDrawingBuffer: true });
renderer.setPixelRatio(1);
// The reader's seat: in front of the book, above it.
const camera = new THREE.PerspectiveCamera(35, 1, 0.01, 10);
camera.position.set(0, 0.36, 0.34);
camera.lookAt(0, 0.02, -0.09);

function resize() {
  const w = canvas.clientWidth, h = canvas.clientHeight;
  renderer.setSize(w, h, false);
  camera.aspect = w / h;
  camera.updateProjectionMatrix();
}
window.addEventListener('resize', resize);
resize();

// --- the turn's state --------------------------------------------------------------------
/** The pose shown: curl parameters, and the turn time they are at (null for a free pose). */
let pose = { params: pc.turnParams(curves, 0, SIZE), t: 0 };
let drag = null; // { pointerId } while the corner is held
let release = null; // { from, to, start, t0, target } while a released page settles

function show(p) {
  pose = p;
  uniforms.curl.value.set(p.params.theta, p.params.apexY, p.params.rotation);
}

/** A point (glTF coordinates) on the screen, in CSS pixels. */
function onScreen(v) {
  const q = new THREE.Vector3(...v).project(camera);
  const r = canvas.getBoundingClientRect();
  return [r.left + (q.x + 1) / 2 * r.width, r.top + (1 - q.y) / 2 * r.height];
}
const cornerNow = () => pc.facePosition(SIZE.width, 0, pose.params, PLACEMENT).position;

/**
 * The pointer as a point above the book, page frame: where its ray meets the plane through
 * the page's bottom edge across the binding (glTF z = 0), which the corner starts in.
 */
function pointerOnBook(event) {
  const r = canvas.getBoundingClientRect();
  const ndc = new THREE.Vector2((event.clientX - r.left) / r.width * 2 - 1, 1 - (event.clientY - r.top) / r.height * 2);
  const ray = new THREE.Raycaster();
  ray.setFromCamera(ndc, camera);
  const hit = ray.ray.intersectPlane(new THREE.Plane(new THREE.Vector3(0, 0, 1), 0), new THREE.Vector3());
  // On the plane exactly (rounding would put it a hair off, where the free pose's apex is
  // ill-conditioned).
  return hit && [hit.x, 0, hit.y];
}

// Where the reader's hand holds the page, while it does.
const hand = document.getElementById('hand');
function follow(event) {
  Object.assign(hand.style, { display: 'block', left: `${event.clientX}px`, top: `${event.clientY}px` });
  const pointer = pointerOnBook(event);
  if (!pointer) return;
  const grab = MODE === 'free' ? pc.free(SIZE, pointer) : pc.along(curves, SIZE, pointer);
  show({ params: grab.params, t: grab.t, reached: grab.reached });
}

canvas.addEventListener('pointerdown', (event) => {
  const [cx, cy] = onScreen(cornerNow());
  if (Math.hypot(event.clientX - cx, event.clientY - cy) > GRAB_RADIUS_PX) return;
  drag = { pointerId: event.pointerId };
  release = null;
  canvas.setPointerCapture(event.pointerId);
  follow(event);
});
canvas.addEventListener('pointermove', (event) => { if (drag && event.pointerId === drag.pointerId) follow(event); });
const letGo = (event) => {
  if (!drag || event.pointerId !== drag.pointerId) return;
  drag = null;
  hand.style.display = 'none';
  // Past the middle of the turn it finishes, before it the page falls back.
  const t0 = pose.t ?? pc.along(curves, SIZE, pc.corner(SIZE, pose.params)).t;
  release = { from: pose.params, eased: pose.t === null, t0, target: t0 >= 0.5 ? 1 : 0, start: performance.now() };
};
canvas.addEventListener('pointerup', letGo);
canvas.addEventListener('pointercancel', letGo);

function settle(now) {
  if (!release) return;
  const { from, eased, t0, target, start } = release;
  const elapsed = (now - start) / 1000;
  const t = target > t0 ? Math.min(t0 + elapsed * TURNS_PER_SECOND, target) : Math.max(t0 - elapsed * TURNS_PER_SECOND, target);
  const on = pc.turnParams(curves, t, SIZE);
  // A free pose eases onto the turn over the first 0.15 s.
  const w = eased ? Math.min(elapsed / 0.15, 1) : 1;
  const mix = (a, b) => a + (b - a) * w;
  const params = w >= 1 ? on : { theta: mix(from.theta, on.theta), apexY: mix(from.apexY, on.apexY), rotation: mix(from.rotation, on.rotation) };
  show({ params, t: w >= 1 ? t : null });
  if (t === target && w >= 1) release = null;
}

renderer.setAnimationLoop((now) => {
  settle(now);
  renderer.render(scene, camera);
});

// What scripts/web_check/example.mjs reads and drives.
window.__pagecurlExample = {
  ready: true, mode: MODE, size: SIZE, grid: GRID, placement: PLACEMENT, library, curves,
  /** The pose shown and whether the page is at rest (not held, not settling). */
  state: () => ({ params: { ...pose.params }, t: pose.t, held: !!drag, settled: !drag && !release }),
  /** Where the lower outer corner is on the screen, CSS pixels. */
  cornerOnScreen: () => onScreen(cornerNow()),
  /** Where a point (glTF coordinates) is on the screen, CSS pixels. */
  toScreen: (v) => onScreen(v),
  /** Where a page point (page frame, front face) is on the screen at the pose shown. */
  onScreen: (x, y) => onScreen(pc.facePosition(x, y, pose.params, PLACEMENT).position),
  /**
   * The page drawn from straight above on black, unlit, without the rest of the book:
   * RGBA bytes (row 0 at the bottom) and where page-frame points (front face) land in it.
   */
  renderFromAbove(width = 480, height = 320) {
    const top = new THREE.OrthographicCamera(-0.15, 0.15, 0.15 * height / width, -0.15 * height / width, 0.01, 10);
    top.position.set(0, 1, -SIZE.height / 2);
    top.up.set(0, 0, -1);
    top.lookAt(0, 0, -SIZE.height / 2);
    const target = new THREE.WebGLRenderTarget(width, height);
    const background = scene.background;
    scene.background = new THREE.Color(0, 0, 0);
    bed.visible = false;
    uniforms.unlit.value = 1;
    renderer.setRenderTarget(target);
    renderer.render(scene, top);
    const px = new Uint8Array(width * height * 4);
    renderer.readRenderTargetPixels(target, 0, 0, width, height, px);
    renderer.setRenderTarget(null);
    scene.background = background;
    bed.visible = true;
    uniforms.unlit.value = 0;
    target.dispose();
    const place = (x, y) => {
      const q = new THREE.Vector3(...pc.facePosition(x, y, pose.params, PLACEMENT).position).project(top);
      return [(q.x + 1) / 2 * width, (1 - q.y) / 2 * height];
    };
    return { px, width, height, place };
  },
};
