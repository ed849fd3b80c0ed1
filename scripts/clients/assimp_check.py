"""Play pagecurl's glTF files the way an engine built on assimp does, and write what it shows
as .shown dumps (notes/SHOWN.md) for scripts/clients/judge.py.

    /usr/bin/python3 scripts/clients/assimp_check.py -o OUTDIR FILE.glb...
        [--flags none] [--flags Triangulate] ... [--clip NAME]... [--parts near|all]
        [--build DIR]

Needs gcc and Debian's libassimp-dev (assimp 5.2.5 on bookworm). pyassimp (python3-pyassimp
5.2.5) cannot be used: its load() crashes (a segmentation fault in its structure walker) on
every pagecurl file, whatever the flags. So assimp_dump.c, beside this script, is built
against the installed headers (into --build, default /tmp/pagecurl-assimp-<user>; rebuilt
when the source is newer) and writes what assimp's C API gives, as it gives it.

For each FILE and each --flags (post-processing steps by their postprocess.h names without
aiProcess_, joined by '|', or a preset such as TargetRealtime_MaxQuality; default: `none`
and `Triangulate`), it prints what assimp read:
  - meshes (one per glTF primitive), their vertices, anim meshes (morph targets) and
    morphing method; whether assimp kept the POSITION accessor's vertex order;
  - each animation: ticks a second, duration; node channels (position, rotation, scaling
    keys); morph channels (name, keys, targets and weights per key); and against the file:
    whether its keys are the sampler's keys and its weights the sampler's values at them
    (so whether it reads CUBICSPLINE as values without tangents, tangents as values, or
    sparse accessors right);
and writes OUTDIR/<stem>.<clip>.assimp-<flags>.shown for the clips asked (--clip, default:
a page's every clip; a book's turn_0001, its middle leaf's turn, back_0001 and riffle).

How it plays a clip, as an engine using assimp does (assimp has no evaluator of its own for
animations): at each instant a client plays (240 Hz and halfway between the file's keys,
gltf_spec.instants), seconds x mTicksPerSecond ticks; a node channel's position and scaling
linear between its two keys around the instant and its rotation their slerp (aiQuaternion::
Interpolate's rule: the shorter arc), the end keys held outside them; the node's local
transform T R S of them, else its mTransformation; a morph channel's weight of each target
linear between the two keys around the instant (a target a key does not list has weight 0
there); the mesh shown base + sum_k w_k (anim_k - base), anim meshes holding whole positions
(assimp's glTF importer adds the target's displacement to the base); world = the product of
the transformations up the node tree. A morph channel is applied to the node it names (the
glTF importer names it after the node), not to every node sharing its mesh.

Parts: glTF node N's primitive p is assimp node N's p-th mesh. Its vertices are mapped back
to the POSITION accessor's order: kept as they are when assimp kept them (same count, same
positions in order), else by equal position, normal and texture coordinates; a used vertex
assimp dropped or merged fails loudly. A vertex the primitive does not use is written NaN.
"""

import argparse
import os
import struct
import subprocess
import sys

sys.dont_write_bytecode = True
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
import numpy  # noqa: E402

import gltf_spec  # noqa: E402
import shown  # noqa: E402
from spec_shown import default_clips  # noqa: E402

SOURCE = os.path.join(HERE, "assimp_dump.c")


class CheckError(Exception):
    pass


# --------------------------------------------------------------------------
# The dump assimp_dump.c writes
# --------------------------------------------------------------------------


class Reader:
    def __init__(self, data):
        self.data, self.at = data, 0

    def take(self, fmt, n=1):
        size = struct.calcsize("<" + fmt) * n
        out = struct.unpack_from("<" + fmt * n, self.data, self.at)
        self.at += size
        return out

    def u32(self):
        return self.take("I")[0]

    def f64(self):
        return self.take("d")[0]

    def str(self):
        n = self.u32()
        self.at += n
        return self.data[self.at - n:self.at].decode("utf-8", "replace")

    def array(self, dtype, count, width=1):
        a = numpy.frombuffer(self.data, dtype=dtype, count=count * width, offset=self.at).reshape(count, width)
        self.at += a.nbytes
        return a


class Node:
    def __init__(self, r, parent):
        self.name = r.str()
        self.matrix = r.array("<f4", 16).reshape(4, 4).astype(numpy.float64)
        self.meshes = [r.u32() for _ in range(r.u32())]
        self.parent = parent
        self.children = [Node(r, self) for _ in range(r.u32())]

    def walk(self):
        yield self
        for c in self.children:
            yield from c.walk()


def read_dump(path):
    r = Reader(open(path, "rb").read())
    if r.data[:8] != b"AIDUMP1\0":
        raise CheckError(f"{path}: not an assimp_dump file")
    r.at = 8
    out = {"version": "%d.%d.%d" % r.take("I", 3), "flags": r.u32(), "meshes": []}
    for _ in range(r.u32()):
        m = {"name": r.str(), "material": r.u32(), "types": r.u32()}
        n = r.u32()
        m["vertices"] = r.array("<f4", n, 3).astype(numpy.float64)
        m["normals"] = r.array("<f4", n, 3).astype(numpy.float64) if r.u32() else None
        m["uvs"] = r.array("<f4", n, 3).astype(numpy.float64) if r.u32() else None
        faces = []
        for _ in range(r.u32()):
            faces.append(r.array("<u4", r.u32())[:, 0])
        m["faces"] = faces
        m["method"] = r.u32()
        m["anim"] = []
        for _ in range(r.u32()):
            a = {"name": r.str(), "weight": r.take("f")[0]}
            count = r.u32()
            a["vertices"] = r.array("<f4", count, 3).astype(numpy.float64) if r.u32() else None
            m["anim"].append(a)
        out["meshes"].append(m)
    out["materials"] = [r.str() for _ in range(r.u32())]
    out["root"] = Node(r, None)
    out["animations"] = []
    for _ in range(r.u32()):
        a = {"name": r.str(), "duration": r.f64(), "ticks": r.f64(), "nodes": {}, "morphs": []}
        for _ in range(r.u32()):
            name = r.str()
            ch = {}
            for kind, width in (("position", 3), ("rotation", 4), ("scaling", 3)):
                n = r.u32()
                keys = [r.take("d" + "f" * width) for _ in range(n)]
                ch[kind] = (numpy.array([k[0] for k in keys]), numpy.array([k[1:] for k in keys]).reshape(n, width))
            ch["pre"], ch["post"] = r.u32(), r.u32()
            a["nodes"][name] = ch
        a["mesh_channels"] = r.u32()
        for _ in range(r.u32()):
            name = r.str()
            keys = []
            for _ in range(r.u32()):
                time = r.f64()
                n = r.u32()
                values = r.array("<u4", n)[:, 0].copy()
                weights = r.array("<f8", n)[:, 0].copy()
                keys.append((time, values, weights))
            a["morphs"].append((name, keys))
        out["animations"].append(a)
    return out


def build(folder):
    """assimp_dump built from assimp_dump.c into `folder` (again when the source is newer)."""
    os.makedirs(folder, exist_ok=True)
    exe = os.path.join(folder, "assimp_dump")
    if not os.path.exists(exe) or os.path.getmtime(exe) < os.path.getmtime(SOURCE):
        subprocess.run(["gcc", "-O2", "-Wall", "-o", exe, SOURCE, "-lassimp"], check=True)
    return exe


def load(exe, flags, path, folder):
    """assimp's scene of `path` with `flags`, and assimp's log lines that are not Info."""
    out = os.path.join(folder, "scene.dump")
    run = subprocess.run([exe, flags, path, out], capture_output=True, text=True)
    log = [line for line in (run.stderr or "").splitlines() if line and not line.startswith("Info")]
    if run.returncode != 0:
        raise CheckError(f"assimp did not load {path} with {flags}: {' / '.join(log[-3:])}")
    return read_dump(out), log


# --------------------------------------------------------------------------
# Playing it as an engine using assimp does
# --------------------------------------------------------------------------


def wxyz_matrix(q):
    w, x, y, z = q
    return gltf_spec.quaternion_matrix([x, y, z, w])


def lerp_keys(times, values, tick, rotation=False):
    """A node channel's value at `tick`: linear (rotations: slerp) between the two keys around
    it, the end keys held outside them."""
    if len(times) == 1 or tick <= times[0]:
        return values[0]
    if tick >= times[-1]:
        return values[-1]
    k = int(numpy.searchsorted(times, tick, side="right")) - 1
    s = (tick - times[k]) / (times[k + 1] - times[k])
    if rotation:  # (w, x, y, z): slerp on (x, y, z, w)
        q = gltf_spec.slerp(values[k][[1, 2, 3, 0]], values[k + 1][[1, 2, 3, 0]], s)
        return q[[3, 0, 1, 2]]
    return (1 - s) * values[k] + s * values[k + 1]


def morph_weights(keys, tick, targets):
    """A morph channel's weight of each of `targets` anim meshes at `tick`: linear between
    the keys around it (a target a key does not list: 0 there); listed targets past the
    anim meshes are ignored."""
    def at(k):
        w = numpy.zeros(targets)
        _, values, weights = keys[k]
        inside = values < targets
        w[values[inside]] = weights[inside]
        return w
    times = [k[0] for k in keys]
    if tick <= times[0]:
        return at(0)
    if tick >= times[-1]:
        return at(len(keys) - 1)
    k = int(numpy.searchsorted(times, tick, side="right")) - 1
    s = (tick - times[k]) / (times[k + 1] - times[k])
    return (1 - s) * at(k) + s * at(k + 1)


class Player:
    """assimp's scene played at any instant of one of its animations."""

    def __init__(self, scene):
        self.scene = scene
        self.nodes = {}
        for n in scene["root"].walk():
            self.nodes.setdefault(n.name, n)

    def animation(self, name):
        return next((a for a in self.scene["animations"] if a["name"] == name), None)

    def local(self, node, animation, tick):
        ch = animation["nodes"].get(node.name) if animation else None
        if ch is None:
            return node.matrix
        m = numpy.eye(4)
        m[:3, :3] = wxyz_matrix(lerp_keys(*ch["rotation"], tick, rotation=True)) * lerp_keys(*ch["scaling"], tick)
        m[:3, 3] = lerp_keys(*ch["position"], tick)
        return m

    def world(self, node, animation, tick):
        m = numpy.eye(4)
        while node is not None:
            m = self.local(node, animation, tick) @ m
            node = node.parent
        return m

    def shown(self, node, mesh_index, animation, tick):
        """World positions of assimp mesh `mesh_index` under `node`, in assimp's vertex order."""
        mesh = self.scene["meshes"][mesh_index]
        base = mesh["vertices"]
        local = base
        morph = next((keys for name, keys in (animation or {}).get("morphs", []) if name == node.name), None)
        if morph is not None and mesh["anim"]:
            w = morph_weights(morph, tick, len(mesh["anim"]))
            local = base + sum(wk * (a["vertices"] - base) for wk, a in zip(w, mesh["anim"]) if wk != 0)
        m = self.world(node, animation, tick)
        return local @ m[:3, :3].T + m[:3, 3]


def drawn(ai_mesh):
    """The vertices an assimp mesh's faces use, ascending: what it draws."""
    faces = ai_mesh["faces"]
    return numpy.unique(numpy.concatenate(faces)) if faces else numpy.zeros(0, dtype=int)


def vertex_map(gltf_scene, mesh, prim, ai_node, ai_meshes):
    """Where glTF primitive `prim`'s vertices are among the assimp meshes of its node:
    ([(assimp mesh, its vertex indices, the glTF vertex indices they are)], order kept).
    Kept: the node's prim-th mesh holds the POSITION accessor's vertices in order. Else
    (post-processing joined vertices, reordered, merged or split meshes) matched by equal
    position and normal (float32), over the vertices the faces of the node's meshes use
    (a merged mesh also carries the other primitives' vertices, unused): an assimp vertex goes to
    every glTF vertex the primitive uses that it equals (the rim's vertices where neighbouring
    segments meet are equal at rest: 480 used, 248 distinct on the default page; joined, they
    still move alike, or the judge sees it). Fails when a used glTF vertex has none."""
    base, _ = gltf_scene.base_and_deltas(mesh, prim)
    used = gltf_scene.used(mesh, prim)
    if prim < len(ai_node.meshes):
        ai = ai_meshes[ai_node.meshes[prim]]
        if (len(ai["vertices"]) == len(base) and numpy.abs(ai["vertices"] - base).max() <= 1e-7
                and numpy.array_equal(drawn(ai), used)):
            every = numpy.arange(len(base))
            return [(ai_node.meshes[prim], every, every)], True
    p = gltf_scene.primitive(mesh, prim)
    normals = gltf_scene.gltf.accessor(p["attributes"]["NORMAL"]) if "NORMAL" in p["attributes"] else None

    def key(position, normal):
        return numpy.float32(position).tobytes() + (numpy.float32(normal).tobytes() if normal is not None else b"")

    out, found = [], []
    for m in ai_node.meshes:
        ai = ai_meshes[m]
        with_normals = normals is not None and ai["normals"] is not None
        index = {}
        for i in used:
            index.setdefault(key(base[i], normals[i] if with_normals else None), []).append(int(i))
        pairs = [(j, i) for j in drawn(ai)
                 for i in index.get(key(ai["vertices"][j], ai["normals"][j] if with_normals else None), [])]
        if pairs:
            ai_side, gltf_side = (numpy.array(x) for x in zip(*pairs))
            out.append((m, ai_side, gltf_side))
            found.append(gltf_side)
    missing = numpy.setdiff1d(used, numpy.concatenate(found) if found else [])
    if len(missing):
        raise CheckError(f"assimp's meshes of node {ai_node.name!r} have no vertex for {len(missing)} of the {len(used)} "
                         f"vertices primitive {prim} uses (dropped, or changed)")
    return out, False


# --------------------------------------------------------------------------
# What assimp read, against the file
# --------------------------------------------------------------------------


def describe(gltf_scene, ai, clips):
    """Lines saying what assimp made of the file's meshes and of the clips' channels."""
    lines = []
    meshes = ai["meshes"]
    targets = sorted({len(m["anim"]) for m in meshes})
    method = sorted({m["method"] for m in meshes if m["anim"]})
    lines.append(f"  {len(meshes)} meshes ({sum(len(m['vertices']) for m in meshes)} vertices), anim meshes per "
                 f"mesh {targets}, morphing method {method} (0: not set, 3: MORPH_RELATIVE)")
    for clip in clips:
        a = Player(ai).animation(clip)
        if a is None:
            lines.append(f"  clip {clip}: assimp has no animation of that name")
            continue
        tps = a["ticks"] or 25.0
        lines.append(f"  clip {clip}: {a['ticks']:g} ticks a second, duration {a['duration']:g} ticks, "
                     f"{len(a['nodes'])} node channels, {len(a['morphs'])} morph channels, {a['mesh_channels']} mesh channels")
        for c in gltf_scene.clips[clip]:
            name = gltf_scene.names[c.node]
            values = c.values[:, 1] if c.interpolation == "CUBICSPLINE" else c.values
            if c.path == "weights":
                keys = next((k for n, k in a["morphs"] if n == name), None)
                if keys is None:
                    lines.append(f"    {name} weights ({c.interpolation}, {len(c.times)} keys): no morph channel named so "
                                 f"(assimp's: {[n for n, _ in a['morphs']][:4]})")
                    continue
                t = numpy.array([k[0] for k in keys]) / tps
                listed = sorted({len(k[1]) for k in keys})
                n_t = values.shape[1]
                got = numpy.array([morph_weights(keys, k[0], n_t) for k in keys]) if len(keys) == len(values) else None
                off = float(numpy.abs(got - values).max()) if got is not None else float("nan")
                lines.append(f"    {name} weights ({c.interpolation}, {len(c.times)} keys, {n_t} targets): {len(keys)} keys"
                             f"{' at the same times' if len(t) == len(c.times) and numpy.abs(t - c.times).max() < 1e-6 else ' at other times'}"
                             f", {listed} targets listed a key, weights at the keys off the file's values by {off:.3g}")
            else:
                ch = a["nodes"].get(name)
                if ch is None:
                    lines.append(f"    {name} {c.path} ({c.interpolation}, {len(c.times)} keys): no node channel")
                    continue
                kind = {"translation": "position", "rotation": "rotation", "scale": "scaling"}[c.path]
                t, v = ch[kind]
                if c.path == "rotation":
                    v = v[:, [1, 2, 3, 0]]
                same = len(t) == len(c.times) and numpy.abs(t / tps - c.times).max() < 1e-6
                off = float(min(numpy.abs(v - values).max(), numpy.abs(v + values).max()) if c.path == "rotation"
                            else numpy.abs(v - values).max()) if same else float("nan")
                lines.append(f"    {name} {c.path} ({c.interpolation}, {len(c.times)} keys): {len(t)} {kind} keys"
                             f"{' at the same times' if same else ''}, values off the file's by {off:.3g}"
                             f" (position keys {len(ch['position'][0])}, scaling keys {len(ch['scaling'][0])})")
    return lines


# --------------------------------------------------------------------------
# The dumps
# --------------------------------------------------------------------------


def shown_clip(gltf_scene, ai, clip, parts, flags, path):
    """Write what assimp shows of `clip` (the instants a client plays) to `path`."""
    player = Player(ai)
    animation = player.animation(clip)
    if animation is None:
        raise CheckError(f"assimp has no animation {clip!r}")
    tps = animation["ticks"] or 25.0
    times = gltf_spec.instants(gltf_scene, clip)
    rows, plan, kept = [], [], True
    for node, mesh, prim in parts:
        name = gltf_scene.names[node]
        ai_node = player.nodes.get(name)
        if ai_node is None:
            raise CheckError(f"assimp has no node {name!r}")
        pieces, same = vertex_map(gltf_scene, mesh, prim, ai_node, ai["meshes"])
        kept &= same
        count = gltf_scene.vertex_count(mesh, prim)
        rows.append({"node": name, "mesh": mesh, "primitive": prim, "vertices": count})
        plan.append((ai_node, pieces, count))
    frames = []
    for t in times:
        out, seen = [], {}
        for ai_node, pieces, count in plan:
            part = numpy.full((count, 3), numpy.nan)
            for m, ai_side, gltf_side in pieces:
                if (ai_node.name, m) not in seen:
                    seen[(ai_node.name, m)] = player.shown(ai_node, m, animation, t * tps)
                part[gltf_side] = seen[(ai_node.name, m)][ai_side]
            out.append(part)
        frames.append(numpy.concatenate(out))
    settings = "aiImportFile flags: " + ("none" if flags == "none" else " | ".join(
        ("aiProcessPreset_" if f.startswith("TargetRealtime") else "aiProcess_") + f for f in flags.split("|")))
    shown.write(path, client=f"assimp {ai['version']}", settings=settings, file=gltf_scene.path, clip=clip,
                times=times, parts=rows, positions=numpy.stack(frames))
    return len(times), len(rows), kept


def main(argv):
    parser = argparse.ArgumentParser(prog="assimp_check.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("files", nargs="+", metavar="FILE.glb")
    parser.add_argument("-o", "--out", required=True, metavar="OUTDIR")
    parser.add_argument("--flags", action="append", default=[])
    parser.add_argument("--clip", action="append", default=[])
    parser.add_argument("--parts", choices=("near", "all"), default="near")
    parser.add_argument("--build", default=os.path.join("/tmp", f"pagecurl-assimp-{os.getuid()}"))
    args = parser.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    exe = build(args.build)
    failed = 0
    for path in args.files:
        scene = gltf_spec.Scene(path)
        clips = (scene.clip_names if "all" in args.clip else args.clip) or default_clips(scene)
        absent = [c for c in clips if c not in scene.clips]
        if absent:
            print(f"{path}: no clip {', '.join(absent)} (not played)")
        clips = [c for c in clips if c in scene.clips]
        stem = os.path.splitext(os.path.basename(path))[0]
        for flags in args.flags or ["none", "Triangulate"]:
            try:
                ai, log = load(exe, flags, scene.path, args.build)
                print(f"{path} through assimp {ai['version']}, flags {flags}:")
                for line in describe(scene, ai, clips) + [f"  assimp says: {line}" for line in log[:5]]:
                    print(line)
                for clip in clips:
                    parts = scene.mesh_parts() if args.parts == "all" else gltf_spec.near_parts(scene, clip)
                    out = os.path.join(args.out, f"{stem}.{clip}.assimp-{flags.replace('|', '+')}.shown")
                    n, k, kept = shown_clip(scene, ai, clip, parts, flags, out)
                    print(f"  wrote {out}: {n} instants, {k} parts, vertex order "
                          f"{'kept' if kept else 'changed (mapped back by position and normal)'}")
            except CheckError as error:
                print(f"FAIL {path} {flags}: {error}")
                failed += 1
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
