// What a glTF viewer must show, read straight from the file: a small reader of pagecurl's
// glTF (binary .glb, or .gltf with its buffers beside it), the glTF 2.0 specification's rules
// for morph target animation, and the playback measure (paper stretch and position error
// against the exact turn), written without any engine's code so that they can judge one.
// Served to the check pages by runner.mjs as /shared/gltf.mjs. Everything is computed in
// float64 from the stored values.
//
// The specification (glTF 2.0, "Accessors", "Animations" and "Morph Targets"; appendix C):
//   - a sparse accessor is its buffer view's elements (zeros when it has none) with the
//     elements its sparse indices name replaced by its sparse values;
//   - the morphed position of a vertex is POSITION + Σ_i w_i · target_i.POSITION (targets
//     hold displacements), and likewise for NORMAL;
//   - an animation sampler's input holds increasing key times t_0 < … < t_{n-1} and its output
//     the weights of every target at each key; before t_0 the first key's weights hold and
//     after t_{n-1} the last key's;
//   - LINEAR: between t_k and t_{k+1}, w = (1 − s) · v_k + s · v_{k+1}, s = (t − t_k) / (t_{k+1} − t_k);
//   - STEP: between t_k and t_{k+1}, w = v_k;
//   - CUBICSPLINE: the output holds, key after key, the in-tangents a_k, the values v_k and the
//     out-tangents b_k; between t_k and t_{k+1}, with Δ = t_{k+1} − t_k,
//     w = (2s³ − 3s² + 1) v_k + Δ (s³ − 2s² + s) b_k + (−2s³ + 3s²) v_{k+1} + Δ (s³ − s²) a_{k+1}.
//
// pagecurl's layout (README, "Output files"): one node "page" with mesh "page"; the base
// shape is the first key's, morph target k is key k + 1 (one-hot values: target k has weight
// 1 at key k + 1, every weight is 0 at key 0). A page with thickness has one vertex set that
// every primitive (front, back, rim) uses; a bare sheet (thickness 0) has two, front and
// back, which share their POSITION accessors (base and targets) and have their own NORMAL and
// TEXCOORD_0 accessors.

const GLB_MAGIC = 0x46546c67, CHUNK_JSON = 0x4e4f534a, CHUNK_BIN = 0x004e4942;
const COMPONENTS = { SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4 };
const COMPONENT_BYTES = { 5121: 1, 5123: 2, 5125: 4, 5126: 4 };
const ARRAYS = { 5121: Uint8Array, 5123: Uint16Array, 5125: Uint32Array, 5126: Float32Array };

// Reads url and returns the page's mesh:
//   { json, bytes, isGlb, node, nodeIndex, mesh, extras (mesh.extras.pagecurl or null),
//     accessor(i) (its elements as a typed array of its component type, cached),
//     primitives: [{ material, mode, indices, attributes, targets (accessor indices), set }],
//     sets: [{ key, vertexCount, base: {position, normal}, targets: [{position, normal}],
//              primitives (indices) }] (the distinct vertex sets, in order of first use),
//     base, targets, vertexCount (those of set 0),
//     times (Float32Array), output (Float32Array, the sampler's whole output), weights (the
//     values v_k alone, one row of targets per key), interpolation, keyCount, targetCount }
export async function readGltf(url) {
  const response = await fetch(url);
  if (!response.ok) throw new Error(`fetching ${url}: HTTP ${response.status}`);
  const bytes = new Uint8Array(await response.arrayBuffer());
  const view = new DataView(bytes.buffer, bytes.byteOffset, bytes.byteLength);
  let json, glbBin = null;
  const isGlb = bytes.length >= 12 && view.getUint32(0, true) === GLB_MAGIC;
  if (isGlb) {
    const declared = view.getUint32(8, true);
    if (declared !== bytes.length) throw new Error(`GLB header says ${declared} bytes, the file has ${bytes.length}`);
    let at = 12;
    while (at + 8 <= bytes.length) {
      const length = view.getUint32(at, true), type = view.getUint32(at + 4, true);
      const chunk = bytes.subarray(at + 8, at + 8 + length);
      if (type === CHUNK_JSON) json = JSON.parse(new TextDecoder().decode(chunk));
      else if (type === CHUNK_BIN && glbBin === null) glbBin = chunk;
      at += 8 + length;
    }
    if (!json) throw new Error('GLB without a JSON chunk');
  } else {
    json = JSON.parse(new TextDecoder().decode(bytes));
  }

  const buffers = await Promise.all((json.buffers ?? []).map(async (b, i) => {
    if (b.uri === undefined) {
      if (!(isGlb && i === 0 && glbBin)) throw new Error(`buffer ${i} has no URI and is not the GLB's BIN chunk`);
      return glbBin;
    }
    if (b.uri.startsWith('data:')) throw new Error(`buffer ${i} is a data: URI, which pagecurl does not write`);
    const r = await fetch(new URL(b.uri, new URL(url, location.href)));
    if (!r.ok) throw new Error(`fetching buffer ${b.uri}: HTTP ${r.status}`);
    const data = new Uint8Array(await r.arrayBuffer());
    if (data.length < b.byteLength) throw new Error(`buffer ${b.uri} has ${data.length} bytes, byteLength says ${b.byteLength}`);
    return data;
  }));

  // `count` elements of `n` components of `componentType` from buffer view `bv` at `offset`,
  // `stride` bytes apart (the view's byteStride, else packed), into `out` from element 0.
  const readElements = (out, bvIndex, offset, count, n, componentType, stride = null) => {
    const bv = json.bufferViews?.[bvIndex];
    if (!bv) throw new Error(`no buffer view ${bvIndex}`);
    const size = COMPONENT_BYTES[componentType];
    const data = buffers[bv.buffer];
    const step = stride ?? bv.byteStride ?? n * size;
    const start = (bv.byteOffset ?? 0) + offset;
    if (count > 0 && start + (count - 1) * step + n * size > (bv.byteOffset ?? 0) + bv.byteLength) {
      throw new Error(`buffer view ${bvIndex} is too short for ${count} elements from byte ${offset}`);
    }
    const dv = new DataView(data.buffer, data.byteOffset, data.byteLength);
    const get = { 5121: (o) => dv.getUint8(o), 5123: (o) => dv.getUint16(o, true), 5125: (o) => dv.getUint32(o, true), 5126: (o) => dv.getFloat32(o, true) }[componentType];
    for (let e = 0; e < count; e++) for (let c = 0; c < n; c++) out[e * n + c] = get(start + e * step + c * size);
    return out;
  };
  const cache = new Map();
  const accessor = (index) => {
    if (cache.has(index)) return cache.get(index);
    const a = json.accessors?.[index];
    if (!a) throw new Error(`no accessor ${index}`);
    if (a.normalized) throw new Error(`accessor ${index} is normalized; this reader reads float and index accessors only`);
    const n = COMPONENTS[a.type], Out = ARRAYS[a.componentType];
    if (!n || !Out) throw new Error(`accessor ${index}: unsupported ${a.type} of component type ${a.componentType}`);
    const out = new Out(a.count * n);
    if (a.bufferView !== undefined) readElements(out, a.bufferView, a.byteOffset ?? 0, a.count, n, a.componentType);
    if (a.sparse) {
      const s = a.sparse, ic = s.indices.componentType;
      if (!ARRAYS[ic] || ic === 5126) throw new Error(`accessor ${index}: sparse indices of component type ${ic}`);
      const idx = readElements(new ARRAYS[ic](s.count), s.indices.bufferView, s.indices.byteOffset ?? 0, s.count, 1, ic, COMPONENT_BYTES[ic]);
      const values = readElements(new Out(s.count * n), s.values.bufferView, s.values.byteOffset ?? 0, s.count, n, a.componentType, n * COMPONENT_BYTES[a.componentType]);
      for (let i = 0; i < s.count; i++) {
        if (!(idx[i] < a.count) || (i > 0 && !(idx[i] > idx[i - 1]))) throw new Error(`accessor ${index}: sparse index ${idx[i]} out of order or range`);
        for (let c = 0; c < n; c++) out[idx[i] * n + c] = values[i * n + c];
      }
    }
    cache.set(index, out);
    return out;
  };

  const nodeIndex = (json.nodes ?? []).findIndex((n) => n.mesh !== undefined);
  if (nodeIndex < 0) throw new Error('no node with a mesh');
  const node = json.nodes[nodeIndex];
  const mesh = json.meshes[node.mesh];
  const prims = mesh.primitives ?? [];
  if (!prims.length) throw new Error('the mesh has no primitives');

  // The distinct vertex sets: primitives with the same attribute and target accessors.
  const sets = [], setOf = new Map();
  const primitives = prims.map((p, i) => {
    const key = JSON.stringify([p.attributes, p.targets ?? []]);
    if (!setOf.has(key)) {
      setOf.set(key, sets.length);
      const position = accessor(p.attributes.POSITION);
      sets.push({
        key, primitives: [], vertexCount: position.length / 3,
        base: { position, normal: p.attributes.NORMAL !== undefined ? accessor(p.attributes.NORMAL) : null },
        targets: (p.targets ?? []).map((t) => ({
          position: t.POSITION !== undefined ? accessor(t.POSITION) : null,
          normal: t.NORMAL !== undefined ? accessor(t.NORMAL) : null,
        })),
      });
    }
    const set = setOf.get(key);
    sets[set].primitives.push(i);
    return {
      material: json.materials?.[p.material]?.name ?? null, mode: p.mode ?? 4,
      indices: p.indices !== undefined ? accessor(p.indices) : null,
      attributes: p.attributes, targets: p.targets ?? [], set,
    };
  });

  const anim = json.animations?.[0];
  const channel = anim?.channels?.find((c) => c.target?.node === nodeIndex && c.target?.path === 'weights');
  const targetCount = sets[0].targets.length;
  let times = null, output = null, weights = null, interpolation = null;
  if (channel) {
    const sampler = anim.samplers[channel.sampler];
    times = accessor(sampler.input);
    output = accessor(sampler.output);
    interpolation = sampler.interpolation ?? 'LINEAR';
    const keys = times.length, per = interpolation === 'CUBICSPLINE' ? 3 : 1;
    if (output.length !== keys * targetCount * per) {
      throw new Error(`the sampler output holds ${output.length} floats, not keys × targets${per > 1 ? ' × 3' : ''} = ${keys * targetCount * per}`);
    }
    weights = new Float32Array(keys * targetCount);
    const at = per > 1 ? targetCount : 0;
    for (let k = 0; k < keys; k++) weights.set(output.subarray(k * per * targetCount + at, k * per * targetCount + at + targetCount), k * targetCount);
  }
  return {
    json, bytes: bytes.length, isGlb, node, nodeIndex, mesh, extras: mesh.extras?.pagecurl ?? null, accessor,
    primitives, sets, base: sets[0].base, targets: sets[0].targets, vertexCount: sets[0].vertexCount,
    times, output, weights, interpolation, keyCount: times?.length ?? 0, targetCount, animation: anim ?? null,
  };
}

// The weights the specification gives at time t (seconds), in float64.
export function weightsAt(ref, t) {
  const { times, output, interpolation } = ref;
  const n = ref.targetCount, keys = times.length;
  const cubic = interpolation === 'CUBICSPLINE';
  const per = cubic ? 3 * n : n;
  // Block b of key k: 0 the in-tangents, 1 the values, 2 the out-tangents (the values alone
  // for LINEAR and STEP).
  const at = (k, b, j) => output[k * per + (cubic ? b * n : 0) + j];
  const value = (k) => Float64Array.from({ length: n }, (_, j) => at(k, 1, j));
  if (t <= times[0]) return value(0);
  if (t >= times[keys - 1]) return value(keys - 1);
  let lo = 0, hi = keys - 1; // times[lo] <= t < times[hi]
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (times[mid] <= t) lo = mid; else hi = mid;
  }
  if (interpolation === 'STEP') return value(lo);
  const d = times[hi] - times[lo], s = (t - times[lo]) / d, out = new Float64Array(n);
  if (interpolation === 'LINEAR') {
    for (let j = 0; j < n; j++) out[j] = (1 - s) * at(lo, 1, j) + s * at(hi, 1, j);
    return out;
  }
  if (!cubic) throw new Error(`interpolation ${interpolation} is not LINEAR, STEP or CUBICSPLINE`);
  const s2 = s * s, s3 = s2 * s;
  const h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
  for (let j = 0; j < n; j++) out[j] = h00 * at(lo, 1, j) + d * h10 * at(lo, 2, j) + h01 * at(hi, 1, j) + d * h11 * at(hi, 0, j);
  return out;
}

// set.base.ATTR + Σ w_i · set.targets[i].ATTR for every vertex of a vertex set (ATTR
// 'position' or 'normal'), float64.
export function morph(set, w, attr = 'position') {
  const out = Float64Array.from(set.base[attr]);
  for (let i = 0; i < w.length; i++) {
    if (w[i] === 0) continue;
    const d = set.targets[i][attr];
    for (let c = 0; c < out.length; c++) out[c] += w[i] * d[c];
  }
  return out;
}

// Key k's shape of a vertex set: the base for key 0, base + target k − 1 after it, float64.
export function keyShape(set, k, attr = 'position', weights = null) {
  const out = Float64Array.from(set.base[attr]);
  if (weights) {
    // A key that mixes targets (a basis): the base plus each target times its weight.
    weights.forEach((w, j) => {
      if (w === 0) return;
      const d = set.targets[j][attr];
      for (let c = 0; c < out.length; c++) out[c] += w * d[c];
    });
  } else if (k > 0) {
    const d = set.targets[k - 1][attr];
    for (let c = 0; c < out.length; c++) out[c] += d[c];
  }
  return out;
}

// --- the exact turn and the playback measure --------------------------------------------------

// The exact turn from a reference export with a key at every 1/rate s (`pagecurl export
// --frames N --fps RATE --interpolation step`: key k is the exact turn at k / RATE s, stored
// in float32). Between its keys (at the instants halfway between the checked file's keys)
// the shape is the cubic through the four nearest keys: at 240 Hz its error is far below
// the bounds checked (referenceError measures it). Returns { rate, duration, at(t) → one
// Float64Array of positions per vertex set }.
export function exactTurn(ref, rate) {
  const keys = ref.keyCount, duration = (keys - 1) / rate;
  const shapes = new Map();
  const shape = (k) => {
    if (!shapes.has(k)) shapes.set(k, ref.sets.map((s) => keyShape(s, k)));
    return shapes.get(k);
  };
  const at = (t) => {
    const x = Math.min(Math.max(t * rate, 0), keys - 1), k = Math.round(x);
    if (Math.abs(x - k) <= 1e-9) return shape(k);
    // The four keys around x (fewer apart from the ends), Lagrange weights.
    const first = Math.min(Math.max(Math.floor(x) - 1, 0), keys - 4);
    const nodes = [first, first + 1, first + 2, first + 3];
    const lw = nodes.map((i) => nodes.reduce((p, m) => (m === i ? p : p * (x - m) / (i - m)), 1));
    return ref.sets.map((s, si) => {
      const out = new Float64Array(s.vertexCount * 3);
      nodes.forEach((i, j) => { const p = shape(i)[si]; for (let c = 0; c < out.length; c++) out[c] += lw[j] * p[c]; });
      return out;
    });
  };
  return { rate, duration, keys, at, shape };
}

// How well exactTurn's cubic stands in for the turn between the reference's keys: odd keys of
// the reference predicted by the cubic through the four nearest even keys (keys at half the
// rate), the largest distance in page heights. The cubic's error falls with the fourth power
// of the spacing, so between the keys at the full rate it is about a sixteenth of this.
export function referenceError(ref, pageHeight) {
  const full = exactTurn(ref, 1);
  const evens = Math.floor((ref.keyCount - 1) / 2) + 1;
  let worst = 0;
  for (let k = 0; 2 * k + 1 < ref.keyCount; k++) {
    const x = k + 0.5, first = Math.min(Math.max(Math.floor(x) - 1, 0), evens - 4);
    const nodes = [first, first + 1, first + 2, first + 3];
    const lw = nodes.map((i) => nodes.reduce((p, m) => (m === i ? p : p * (x - m) / (i - m)), 1));
    const shapes = nodes.map((i) => full.shape(2 * i)), want = full.shape(2 * k + 1);
    ref.sets.forEach((s, si) => {
      for (let v = 0; v < 3 * s.vertexCount; v += 3) {
        let d2 = 0;
        for (let c = 0; c < 3; c++) {
          let p = 0;
          for (let j = 0; j < 4; j++) p += lw[j] * shapes[j][si][v + c];
          d2 += (p - want[si][v + c]) ** 2;
        }
        if (d2 > worst) worst = d2;
      }
    });
  }
  return Math.sqrt(worst) / pageHeight;
}

// Whether `name` is the material of a page's `part` (front, back or rim): plain paper's is
// `paper front`; a printed side's also names its image by a fingerprint of its bytes, eight
// hex digits (`paper front 3fa2c91e`). `printed`: true for the printed name only, false for
// the plain one only, null for either.
export function isPartMaterial(name, part, printed = null) {
  const plain = name === `paper ${part}`;
  const print = typeof name === 'string' && name.startsWith(`paper ${part} `) && /^[0-9a-f]{8}$/.test(name.slice(`paper ${part} `.length));
  return printed === null ? plain || print : printed ? print : plain;
}

// How a check names the material it wants for `part`: `"paper front"`, or for a printed side
// `"paper front" and its print's fingerprint`.
export function partMaterialWanted(part, printed) {
  return printed ? `"paper ${part}" and its print's fingerprint` : `"paper ${part}"`;
}

// The page's paper (mid-surface) and its edges, from the file's layout: the grid has
// G = (cols + 1)(rows + 1) vertices; a page with thickness has the front face's G vertices
// first and the back face's next, vertex G + i behind vertex i, and its paper is halfway
// between them; a bare sheet is its front face's vertex set. The edges are those of the front
// face's triangles, each once; their rest lengths are the base shape's (the first key: a
// page at rest). Returns { grid, mid(positionsPerSet) → Float64Array (3 per grid vertex),
// edges: Uint32Array pairs, rest: Float64Array, problems: [text] }.
export function paperOf(ref) {
  const page = ref.extras?.page ?? {};
  const problems = [];
  const grid = (page.cols + 1) * (page.rows + 1);
  const front = ref.primitives.findIndex((p) => isPartMaterial(p.material, 'front'));
  const back = ref.primitives.findIndex((p) => isPartMaterial(p.material, 'back'));
  if (!(grid > 0) || front < 0 || back < 0) {
    problems.push(`no grid size in extras.pagecurl.page or no front and back primitives`);
    return { grid: 0, problems };
  }
  const fs = ref.primitives[front].set, bs = ref.primitives[back].set;
  const sheet = fs !== bs;
  const fset = ref.sets[fs];
  const idx = ref.primitives[front].indices;
  if (sheet && fset.vertexCount !== grid) problems.push(`the sheet's front vertex set has ${fset.vertexCount} vertices, the grid ${grid}`);
  if (!sheet && fset.vertexCount < 2 * grid) problems.push(`the vertex set has ${fset.vertexCount} vertices, fewer than two faces of ${grid}`);
  for (let i = 0; i < idx.length; i++) if (idx[i] >= grid) { problems.push(`the front face uses vertex ${idx[i]}, past the grid's ${grid}`); break; }
  const mid = (sets) => {
    const p = sets[fs], out = new Float64Array(3 * grid);
    if (sheet) out.set(p.subarray(0, 3 * grid));
    else for (let c = 0; c < 3 * grid; c++) out[c] = 0.5 * (p[c] + p[3 * grid + c]);
    return out;
  };
  // Behind every front vertex, at rest, its back vertex: the same x and z.
  if (!sheet && !problems.length) {
    const b = fset.base.position;
    let worst = 0;
    for (let i = 0; i < grid; i++) worst = Math.max(worst, Math.abs(b[3 * i] - b[3 * (grid + i)]), Math.abs(b[3 * i + 2] - b[3 * (grid + i) + 2]));
    if (worst > 1e-7) problems.push(`at rest, back vertex G + i is not behind front vertex i (off by ${worst} m)`);
  }
  const seen = new Set(), pairs = [];
  for (let t = 0; t + 2 < idx.length; t += 3) {
    for (const [a, b] of [[idx[t], idx[t + 1]], [idx[t + 1], idx[t + 2]], [idx[t + 2], idx[t]]]) {
      const lo = Math.min(a, b), hi = Math.max(a, b), key = lo * grid + hi;
      if (!seen.has(key)) { seen.add(key); pairs.push(lo, hi); }
    }
  }
  const edges = Uint32Array.from(pairs);
  const base = mid(ref.sets.map((s) => s.base.position));
  const rest = new Float64Array(edges.length / 2);
  for (let e = 0; e < rest.length; e++) rest[e] = dist(base, edges[2 * e], edges[2 * e + 1]);
  return { grid, sheet, mid, edges, rest, problems };
}

const dist = (p, a, b) => Math.hypot(p[3 * a] - p[3 * b], p[3 * a + 1] - p[3 * b + 1], p[3 * a + 2] - p[3 * b + 2]);

// The largest relative change of a paper edge's length from its rest length.
export function stretchOf(paper, mid) {
  let worst = 0;
  for (let e = 0; e < paper.rest.length; e++) {
    const d = Math.abs(dist(mid, paper.edges[2 * e], paper.edges[2 * e + 1]) - paper.rest[e]) / paper.rest[e];
    if (d > worst) worst = d;
  }
  return worst;
}

// The largest distance between two shapes (one Float64Array per vertex set, vertex by vertex).
export function distanceOf(shown, exact) {
  let worst = 0;
  for (let s = 0; s < shown.length; s++) {
    const a = shown[s], b = exact[s];
    for (let v = 0; v < a.length; v += 3) {
      const d = Math.hypot(a[v] - b[v], a[v + 1] - b[v + 1], a[v + 2] - b[v + 2]);
      if (d > worst) worst = d;
    }
  }
  return worst;
}

// The instants the playback is measured at, as pagecurl measures it: rate a second over the
// duration (both ends included) and halfway between every two keys. [{ t, halfway }]
export function playbackInstants(times, duration, rate) {
  const n = Math.max(1, Math.ceil(rate * duration - 1e-9));
  const out = [];
  for (let i = 0; i <= n; i++) out.push({ t: duration * i / n, halfway: false });
  for (let k = 0; k + 1 < times.length; k++) out.push({ t: 0.5 * (times[k] + times[k + 1]), halfway: true });
  return out;
}
