"""Record what Blender shows of glTF files, as .shown dumps for scripts/clients/judge.py.

    blender --background --factory-startup --python-exit-code 1 \\
        --python scripts/clients/blender/shown.py -- --out DIR [FILE.glb[@CLIP,CLIP] ...] \\
        [--with-script FILE.glb ...] [--script | --set OPTION=VALUE ...]
    python scripts/clients/blender/shown.py --out DIR FILE.glb ...   # Blender as a module (PyPI bpy)

One launch records many files: each is opened in an empty scene and, for each of its clips
(all of them, or those named after `@`), Blender's evaluated meshes are written at every key
of the clip's samplers, at 240 instants a second (--rate) and halfway between every two keys
of each sampler, as DIR/STEM.CLIP.blender-VERSION[-script | -OPTION=VALUE].shown (one JSON
line, then float32 positions: notes/SHOWN.md, scripts/clients/shown.py). Exit status 0 when
every file and clip was recorded, 1 when any could not be (each says why, in a line
starting `[shown] FAIL`).

How a file is opened:
  - by default, as a user opens it without pagecurl's script: File > Import > glTF 2.0 with
    every setting at its default, into a scene at Blender's default 24 fps. The importer keys
    glTF time t on frame t x the scene's rate (checked here on every F-curve it made for a
    clip's morph weights), so time t is shown by evaluating frame t x 24: a whole frame and
    a subframe, which Blender's F-curves and the depsgraph evaluate exactly (no need to set
    the scene's rate, which only decides which instants a user's playback lands on).
    Blender 3.4's glTF add-on needs NumPy's old `numpy.bool` alias, which Debian's NumPy 1.24
    no longer has (without it the import stops with an AttributeError); importing
    scripts/pagecurl_blender.py puts the alias back, and nothing else.
  - with --set OPTION=VALUE (any number of them), the same with those import settings
    changed (the dump's settings and its name say which: "import_shading=SMOOTH").
  - with --script (every file) or --with-script FILE (that one), as
    scripts/pagecurl_blender.py opens it (its load(): smooth shading, the
    scene at the file's rate or 30 fps, every key on frame 1 + t x rate, the CUBICSPLINE
    tangents put back as handles, for a book every clip's).

A clip is made the one that plays as the importer itself makes the first one: every object
(and a mesh's shape keys) takes the action of its NLA track named after the clip, with that
strip's slot in Blender 4.4 and later (layered actions: one action a clip, a slot for each
object it moves), or no action. Blender 3.4's importer instead makes an action for each
object a clip moves, `<clip>_<object>`, each on a track named after the clip.

Vertices. Blender's importer makes one object per glTF node (named after it) and, per mesh,
one vertex for each position a primitive's indices use, primitive after primitive, in
ascending index order (two primitives reading one POSITION accessor get a copy each). That
order is mapped back to each primitive's POSITION accessor here, and checked: the object's
vertex count, its Basis against POSITION and each shape key against POSITION + its target's
deltas (within 1e-6 m), or the file fails. A position the primitive's indices do not use is
not shown through that primitive: it is written as NaN. Positions are world positions of the
evaluated mesh, turned back from Blender's Z up to glTF's Y up: Blender (x, y, z) is glTF
(x, z, -y).
"""

import argparse
import json
import math
import os
import sys
import time

sys.dont_write_bytecode = True  # no __pycache__ left in the checkout
SCRIPTS = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
sys.path.insert(0, SCRIPTS)
import pagecurl_blender  # noqa: E402  (its glTF reader; its import restores numpy.bool for 3.4's add-on)

import bpy  # noqa: E402
import numpy  # noqa: E402

TAG = "[shown]"
RATE_HZ = 240.0


def say(message):
    print(f"{TAG} {message}", flush=True)


class Refused(Exception):
    """A file or clip that cannot be recorded faithfully; the message says why."""


def client_name():
    return "blender " + ".".join(str(n) for n in bpy.app.version)


# --------------------------------------------------------------------------
# What the file says (read without Blender)
# --------------------------------------------------------------------------


def clip_names(doc):
    return [a.get("name") or f"animation_{i}" for i, a in enumerate(doc.get("animations") or [])]


def clip_times(gltf, animation, rate):
    """The instants to record: every key of the clip's samplers, every 1/rate s from 0 to the
    last key, and halfway between every two keys of each sampler."""
    found = []
    for sampler in animation["samplers"]:
        keys = gltf.accessor(sampler["input"])[:, 0]
        found += [keys, 0.5 * (keys[:-1] + keys[1:])]
    every = numpy.concatenate(found)
    end = float(every.max())
    found.append(numpy.arange(int(math.floor(end * rate + 1e-9)) + 1) / rate)
    every = numpy.sort(numpy.concatenate(found))
    kept = [every[0]]
    for t in every[1:]:
        if t - kept[-1] > 1e-9:
            kept.append(t)
    return numpy.array(kept)


def moved_mesh_nodes(doc, animation):
    """Mesh nodes the clip moves: driven themselves (weights) or under a node it drives."""
    parent = {}
    for i, node in enumerate(doc["nodes"]):
        for child in node.get("children", []):
            parent[child] = i
    driven = {c["target"]["node"] for c in animation["channels"] if "node" in c["target"]}
    out = []
    for i, node in enumerate(doc["nodes"]):
        if "mesh" not in node:
            continue
        up = i
        while up is not None and up not in driven:
            up = parent.get(up)
        if up is not None:
            out.append(i)
    return out


# --------------------------------------------------------------------------
# Blender
# --------------------------------------------------------------------------


class Part:
    """One primitive of a mesh node as Blender shows it: its object, the slice of the
    object's vertices that are this primitive's, and the accessor index of each."""

    def __init__(self, node, mesh, primitive, count, obj, start, used):
        self.node, self.mesh, self.primitive, self.count = node, mesh, primitive, count
        self.obj, self.start, self.used = obj, start, used


def parts_of(gltf, node_index, obj):
    """The node's primitives mapped onto obj's vertices (see the module's docstring), checked
    against the object's Basis and shape keys."""
    doc = gltf.doc
    node = doc["nodes"][node_index]
    mesh = doc["meshes"][node["mesh"]]
    if obj.type != "MESH":
        raise Refused(f"node {node.get('name')!r} is a mesh in the file, Blender made a {obj.type}")
    data = obj.data
    parts, start = [], 0
    co = numpy.empty(3 * len(data.vertices))
    data.vertices.foreach_get("co", co)
    local = gltf_axes(co.reshape(-1, 3))
    blocks = list(data.shape_keys.key_blocks) if data.shape_keys else []
    shapes = []
    for block in blocks:
        b = numpy.empty(3 * len(block.data))
        block.data.foreach_get("co", b)
        shapes.append(gltf_axes(b.reshape(-1, 3)))
    uses = []
    for prim in mesh["primitives"]:
        if "indices" in prim:
            uses.append(numpy.unique(gltf.accessor(prim["indices"])[:, 0].astype(numpy.int64)))
        else:
            uses.append(numpy.arange(doc["accessors"][prim["attributes"]["POSITION"]]["count"]))
    if sum(len(u) for u in uses) != len(local):
        raise Refused(f"{obj.name}: Blender made {len(local)} vertices, the primitives use "
                      f"{' + '.join(str(len(u)) for u in uses)}: it merged or dropped some")
    for p, (prim, used) in enumerate(zip(mesh["primitives"], uses)):
        position = gltf.accessor(prim["attributes"]["POSITION"])
        end = start + len(used)
        off = float(numpy.abs(local[start:end] - position[used]).max()) if len(used) else 0.0
        if off > 1e-6:
            raise Refused(f"{obj.name}: vertices {start}..{end - 1} are not primitive {p}'s positions in index "
                          f"order (off by {off:.2e} m): the importer's vertex order is not the one assumed")
        targets = prim.get("targets") or []
        if blocks and len(blocks) != len(targets) + 1:
            raise Refused(f"{obj.name}: {len(blocks) - 1} shape keys, primitive {p} has {len(targets)} targets")
        for j, target in enumerate(targets):
            want = position[used] + gltf.accessor(target["POSITION"])[used]
            off = float(numpy.abs(shapes[j + 1][start:end] - want).max()) if len(used) else 0.0
            if off > 1e-6:
                raise Refused(f"{obj.name}: shape key {blocks[j + 1].name} is not primitive {p}'s target {j} "
                              f"(off by {off:.2e} m)")
        parts.append(Part(node.get("name"), node["mesh"], p, len(position), obj, start, used))
        start = end
    return parts


def gltf_axes(points):
    """Blender (x, y, z) -> glTF (x, z, -y): the importer's Y-up to Z-up turn undone."""
    return numpy.stack([points[:, 0], points[:, 2], -points[:, 1]], axis=1)


def world_positions(obj):
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    try:
        co = numpy.empty(3 * len(mesh.vertices))
        mesh.vertices.foreach_get("co", co)
        matrix = numpy.array(evaluated.matrix_world, dtype=numpy.float64)
        return gltf_axes(co.reshape(-1, 3) @ matrix[:3, :3].T + matrix[:3, 3])
    finally:
        evaluated.to_mesh_clear()


def show(scene, frame):
    whole = math.floor(frame)
    sub = frame - whole
    if sub > 1.0 - 1e-9:
        whole, sub = whole + 1, 0.0
    scene.frame_set(int(whole), subframe=sub)


def check_key_frames(gltf, animation, objects, frame_of):
    """The importer's (or the script's) rule for where time t is: every F-curve that drives a
    clip's morph weights has a key on frame_of(t) of each of its sampler's keys."""
    worst, curves = 0.0, 0
    for channel in animation["channels"]:
        target = channel["target"]
        if target.get("path") != "weights" or "node" not in target:
            continue
        keys = gltf.accessor(animation["samplers"][channel["sampler"]]["input"])[:, 0]
        obj = objects[target["node"]]
        owner = obj.data.shape_keys if obj.type == "MESH" else None
        fcurves = pagecurl_blender.fcurves_of(owner) if owner else []
        fcurves = [f for f in fcurves if f.data_path.startswith("key_blocks")]
        if not fcurves:
            raise Refused(f"{obj.name}: no F-curve drives its shape keys in this clip")
        for fcurve in fcurves:
            x = numpy.array([p.co[0] for p in fcurve.keyframe_points])
            if len(x) != len(keys):
                raise Refused(f"{obj.name}: F-curve {fcurve.data_path} has {len(x)} keys, the sampler {len(keys)}")
            worst = max(worst, float(numpy.abs(x - frame_of(keys)).max()))
            curves += 1
    if worst > 1e-3:
        raise Refused(f"the weights' F-curve keys are up to {worst:.3g} frames from where time t is assumed to be")
    return curves


def record_file(path, clips_wanted, args, script):
    gltf = pagecurl_blender.GltfFile(path)
    doc = gltf.doc
    names = clip_names(doc)
    chosen = clips_wanted or names
    unknown = [c for c in chosen if c not in names]
    if unknown:
        raise Refused(f"{path}: no clip {unknown[0]!r} (it has {', '.join(names[:6])}{' ...' if len(names) > 6 else ''})")
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    before = set(bpy.data.objects)
    started = time.time()
    if script:
        _, turn = pagecurl_blender.load(path)
        rate, offset, t0 = turn.rate, float(scene.frame_start), float(turn.times[0])
        settings = "scripts/pagecurl_blender.py"

        def frame_of(t):
            return offset + (numpy.asarray(t) - t0) * rate
    else:
        result = bpy.ops.import_scene.gltf(filepath=os.path.abspath(path), **dict(args.set))
        if "FINISHED" not in result:
            raise Refused(f"{path}: Blender's glTF importer returned {result}")
        rate = scene.render.fps / scene.render.fps_base
        settings = ",".join(f"{k}={v}" for k, v in args.set) or "defaults"

        def frame_of(t):
            return numpy.asarray(t) * rate
    made = [o for o in bpy.data.objects if o not in before]
    by_name = {}
    for o in made:
        by_name.setdefault(o.name, o)
    objects = {}
    for i, node in enumerate(doc["nodes"]):
        name = node.get("name")
        if name is None or name not in by_name:
            continue
        objects[i] = by_name[name]
    say(f"{path}: {settings}, {len(made)} objects for {len(doc['nodes'])} nodes, {len(names)} clips, "
        f"{time.time() - started:.2f} s; time t is Blender frame {frame_of(0.0):g} + t x {rate:g}")
    tag = client_name().replace(" ", "-") + ("-script" if script else "".join(f"-{k}={v}" for k, v in args.set))
    stem = os.path.splitext(os.path.basename(path))[0]
    written = []
    for clip in chosen:
        animation = doc["animations"][names.index(clip)]
        nodes = moved_mesh_nodes(doc, animation)
        missing = [doc["nodes"][n].get("name") for n in nodes if n not in objects]
        if missing:
            raise Refused(f"{path} {clip}: no Blender object named after node {missing[0]!r}")
        if not pagecurl_blender.play_clip(clip):
            raise Refused(f"{path} {clip}: no NLA track named {clip!r} holds an action")
        curves = check_key_frames(gltf, animation, objects, frame_of)
        parts = [part for n in nodes for part in parts_of(gltf, n, objects[n])]
        times = clip_times(gltf, animation, args.rate)
        header = {"format": "pagecurl-shown 1", "client": client_name(), "settings": settings,
                  "file": os.path.abspath(path), "clip": clip, "times": [float(t) for t in times],
                  "parts": [{"node": p.node, "mesh": p.mesh, "primitive": p.primitive, "vertices": p.count}
                            for p in parts]}
        out = os.path.join(args.out, f"{stem}.{clip}.{tag}.shown")
        started = time.time()
        with open(out + ".tmp", "wb") as f:
            f.write(json.dumps(header).encode("utf-8") + b"\n")
            frames = frame_of(times)
            for frame in frames:
                show(scene, float(frame))
                shown = {}
                for p in parts:
                    if p.obj.name not in shown:
                        shown[p.obj.name] = world_positions(p.obj)
                    block = numpy.full((p.count, 3), numpy.nan, dtype="<f4")
                    block[p.used] = shown[p.obj.name][p.start:p.start + len(p.used)]
                    f.write(block.tobytes())
        os.replace(out + ".tmp", out)
        written.append(out)
        say(f"ok   {os.path.basename(out)}: {len(times)} instants (Blender frames {frames[0]:.4g} .. "
            f"{frames[-1]:.4g}), {len(parts)} parts of {len(nodes)} objects, {curves} weight F-curves on the "
            f"file's keys, {time.time() - started:.1f} s")
    return written


def parse_args(argv):
    parser = argparse.ArgumentParser(prog="shown.py", description="Record what Blender shows of glTF files.")
    parser.add_argument("files", nargs="*", metavar="FILE[@CLIP,CLIP]",
                        help=".glb or .gltf; after @ the clips to record (default: all)")
    parser.add_argument("--with-script", action="append", default=[], metavar="FILE",
                        help="also FILE, opened with scripts/pagecurl_blender.py (any number of them)")
    parser.add_argument("--out", required=True, help="folder for the .shown files")
    parser.add_argument("--script", action="store_true", help="open with scripts/pagecurl_blender.py")
    parser.add_argument("--rate", type=float, default=RATE_HZ, help="instants a second (default: 240)")
    parser.add_argument("--set", action="append", default=[], type=setting, metavar="OPTION=VALUE",
                        help="an import setting other than its default (import_shading=SMOOTH, "
                        "merge_vertices=True); the dump's settings name them")
    args = parser.parse_args(argv)
    if args.script and args.set:
        parser.error("--set changes the importer's settings, --script uses the script's")
    if not args.files and not args.with_script:
        parser.error("no file to record")
    return args


def setting(text):
    """'merge_vertices=True' -> ('merge_vertices', True): True/False, numbers, else the text."""
    key, _, value = text.partition("=")
    if not key or not _:
        raise argparse.ArgumentTypeError(f"{text!r}: give OPTION=VALUE")
    for kind in (int, float):
        try:
            return key, kind(value)
        except ValueError:
            pass
    return key, {"True": True, "False": False}.get(value, value)


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else sys.argv[1:]
    try:
        args = parse_args(argv)
    except SystemExit as stop:
        return 0 if stop.code in (0, None) else 1
    os.makedirs(args.out, exist_ok=True)
    items = [(f, args.script) for f in args.files] + [(f, True) for f in args.with_script]
    say(f"{client_name()} ({bpy.app.version_string}), {len(items)} files")
    failed, written, started = 0, 0, time.time()
    for item, script in items:
        path, _, clips = item.partition("@") if not os.path.isfile(item) else (item, "", "")
        try:
            written += len(record_file(path, [c for c in clips.split(",") if c], args, script))
        except (Refused, pagecurl_blender.TurnError, OSError, ValueError, KeyError) as error:
            failed += 1
            say(f"FAIL {path}: {error}")
    say(f"{'FAIL' if failed else 'PASS'}: {written} dumps written, {failed} of {len(items)} files "
        f"failed ({time.time() - started:.1f} s)")
    return 1 if failed or not written else 0


if __name__ == "__main__":
    status = main()
    sys.exit(status)
