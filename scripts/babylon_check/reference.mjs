// What a glTF viewer must show, read straight from the file: a small reader of pagecurl's
// glTF (binary .glb, or .gltf with its buffers beside it) and the glTF 2.0 specification's
// rules for morph target animation, written without any engine's code so that it can judge
// one. Everything is computed in float64 from the stored float32 values.
//
// The specification (glTF 2.0, "Animations" and "Morph Targets"; appendix C, interpolation):
//   - the morphed position of a vertex is POSITION + Σ_i w_i · target_i.POSITION (targets
//     hold displacements), and likewise for NORMAL;
//   - an animation sampler's input holds increasing key times t_0 < … < t_{n-1} and its output
//     one weight per target per key; before t_0 the first key's weights hold and after t_{n-1}
//     the last key's;
//   - LINEAR: between t_k and t_{k+1}, w = (1 − s) · w_k + s · w_{k+1}, s = (t − t_k) / (t_{k+1} − t_k);
//   - STEP: between t_k and t_{k+1}, w = w_k (from t_k on, key k's values).

const GLB_MAGIC = 0x46546c67, CHUNK_JSON = 0x4e4f534a, CHUNK_BIN = 0x004e4942;
const COMPONENTS = { SCALAR: 1, VEC2: 2, VEC3: 3, VEC4: 4 };
const COMPONENT_BYTES = { 5121: 1, 5123: 2, 5125: 4, 5126: 4 };

// Reads url (a .glb, or a .gltf whose relative URIs are fetched next to it) and returns the
// page's mesh as plain arrays:
//   { json, mesh, node, vertexCount, base: {position, normal} (Float32Array, 3 per vertex),
//     targets: [{position, normal}] (deltas), primitives: [{material, indices}],
//     times (Float32Array), weights (Float32Array, one row of targets per key), interpolation,
//     bytes, isGlb }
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

  // An accessor's elements as a typed array of its component type, one element after another.
  const accessor = (index) => {
    const a = json.accessors?.[index];
    if (!a) throw new Error(`no accessor ${index}`);
    if (a.sparse) throw new Error(`accessor ${index} is sparse; this reader does not read sparse accessors`);
    if (a.normalized) throw new Error(`accessor ${index} is normalized; this reader reads float and index accessors only`);
    const n = COMPONENTS[a.type], size = COMPONENT_BYTES[a.componentType];
    if (!n || !size) throw new Error(`accessor ${index}: unsupported ${a.type} of component type ${a.componentType}`);
    const bv = json.bufferViews[a.bufferView];
    const data = buffers[bv.buffer];
    const stride = bv.byteStride ?? n * size;
    const start = (bv.byteOffset ?? 0) + (a.byteOffset ?? 0);
    const dv = new DataView(data.buffer, data.byteOffset, data.byteLength);
    const Out = { 5121: Uint8Array, 5123: Uint16Array, 5125: Uint32Array, 5126: Float32Array }[a.componentType];
    const out = new Out(a.count * n);
    const get = { 5121: (o) => dv.getUint8(o), 5123: (o) => dv.getUint16(o, true), 5125: (o) => dv.getUint32(o, true), 5126: (o) => dv.getFloat32(o, true) }[a.componentType];
    for (let e = 0; e < a.count; e++) for (let c = 0; c < n; c++) out[e * n + c] = get(start + e * stride + c * size);
    return out;
  };

  const nodeIndex = (json.nodes ?? []).findIndex((n) => n.mesh !== undefined);
  if (nodeIndex < 0) throw new Error('no node with a mesh');
  const node = json.nodes[nodeIndex];
  const mesh = json.meshes[node.mesh];
  const prims = mesh.primitives ?? [];
  if (!prims.length) throw new Error('the mesh has no primitives');
  const same = (a, b) => JSON.stringify(a) === JSON.stringify(b);
  if (!prims.every((p) => same(p.attributes, prims[0].attributes) && same(p.targets, prims[0].targets))) {
    throw new Error('the primitives do not share their attribute and target accessors (pagecurl\'s layout)');
  }
  const attrs = prims[0].attributes;
  const base = { position: accessor(attrs.POSITION), normal: attrs.NORMAL !== undefined ? accessor(attrs.NORMAL) : null };
  const vertexCount = base.position.length / 3;
  const targets = (prims[0].targets ?? []).map((t) => ({
    position: t.POSITION !== undefined ? accessor(t.POSITION) : null,
    normal: t.NORMAL !== undefined ? accessor(t.NORMAL) : null,
  }));
  const primitives = prims.map((p) => ({
    material: json.materials?.[p.material]?.name ?? null,
    indices: p.indices !== undefined ? accessor(p.indices) : null,
    mode: p.mode ?? 4,
  }));

  const anim = json.animations?.[0];
  const channel = anim?.channels?.find((c) => c.target?.node === nodeIndex && c.target?.path === 'weights');
  let times = null, weights = null, interpolation = null;
  if (channel) {
    const sampler = anim.samplers[channel.sampler];
    times = accessor(sampler.input);
    weights = accessor(sampler.output);
    interpolation = sampler.interpolation ?? 'LINEAR';
  }
  return { json, node, nodeIndex, mesh, vertexCount, base, targets, primitives, times, weights, interpolation, animation: anim ?? null, bytes: bytes.length, isGlb };
}

// The weights the specification gives at time t (seconds), in float64.
export function weightsAt(ref, t) {
  const { times, weights, interpolation } = ref;
  const n = ref.targets.length, keys = times.length;
  const row = (k) => Float64Array.from(weights.subarray(k * n, (k + 1) * n));
  if (t <= times[0]) return row(0);
  if (t >= times[keys - 1]) return row(keys - 1);
  let lo = 0, hi = keys - 1; // times[lo] <= t < times[hi]
  while (hi - lo > 1) {
    const mid = (lo + hi) >> 1;
    if (times[mid] <= t) lo = mid; else hi = mid;
  }
  if (interpolation === 'STEP') return row(lo);
  if (interpolation !== 'LINEAR') throw new Error(`interpolation ${interpolation} is not LINEAR or STEP`);
  const s = (t - times[lo]) / (times[hi] - times[lo]);
  const a = row(lo), b = row(hi), out = new Float64Array(n);
  for (let j = 0; j < n; j++) out[j] = (1 - s) * a[j] + s * b[j];
  return out;
}

// base.ATTR + Σ w_i · targets[i].ATTR for every vertex (ATTR 'position' or 'normal'), float64.
export function morph(ref, w, attr = 'position') {
  const out = Float64Array.from(ref.base[attr]);
  for (let i = 0; i < w.length; i++) {
    if (w[i] === 0) continue;
    const d = ref.targets[i][attr];
    for (let c = 0; c < out.length; c++) out[c] += w[i] * d[c];
  }
  return out;
}
