"""Open a pagecurl turn in Blender: the right frame rate and range, the keys where they belong.

    blender --python scripts/pagecurl_blender.py -- FILE [--start 1] [--fps 30] [--clip NAME] [--save OUT.blend]

Blender 3.4 to 5.0 (checked on 3.4.1, 4.2.23 and 5.0.1, the last two as PyPI's bpy module,
which runs it as `python scripts/pagecurl_blender.py -- FILE --save OUT.blend`).

FILE is any of pagecurl's exports:
  page.glb, page.gltf        the glTF importer, with smooth shading and the
  book.glb                   file's own playback between keys, every clip of
                             a book (--clip turn_0005 plays that one)
  page_0001.obj (any frame)  an OBJ sequence: frame 1 imported, every frame a shape key
  or its sidecar page.json
  page.pc2, page.mdd         a point cache: the base OBJ with a Mesh Cache modifier
  or the base page.obj

Everything after the lone `--` belongs to this script. With `--background` it
runs without a window: add `--save OUT.blend` to keep the result, or let
Blender's own arguments after `--python FILE` render it (`-a`, `-f 16`). It
opens the turn in Blender's startup scene, without its Cube and with its
camera moved to where a reader sits, or adds it to the .blend named before
`--python`. Exit status 1 (in the background) when the file cannot be opened.

What it does:
  1. Reads the frame rate and the keys from the file: for glTF the animation's
     key times (its sampler input) and `mesh.extras.pagecurl.fps`, which only
     files of evenly spaced keys (`--frames`, `--fps`) have; for OBJ sequences
     and point caches the sidecar STEM.json (`fps`, `files`) and the cache
     header.
  2. Sets the scene's rate to exactly the file's rate (render.fps /
     render.fps_base: 29.97 is 30 / 1.001001), or, for a glTF file without one
     (keys placed where the turn needs them, pagecurl's default), to --fps
     (default 30, the rate of pagecurl's OBJ sequences and point caches, so
     that every export of one turn shows the same shape on the same frame).
     The range is frames START .. START + duration x rate (START = 1,
     Blender's default, unless --start says otherwise): time t of the turn is
     Blender frame START + t x rate.
  3. Imports the file so that Blender shows at every instant what the file
     means there:
       - glTF: Blender's importer with Shading "Smooth". Its default shading
         ("Use Normal Data") marks every face flat when the base shape is flat,
         as a page at rest is, so the curled page would look faceted. The
         importer keys glTF time t on frame t * render.fps (a whole rate, from
         frame 0); each key is moved to START + t x rate, exactly: placed keys
         land between whole frames, which Blender's F-curves hold as they are
         (a render of frame 12 shows the turn at (12 - START) / rate seconds,
         as an engine would). LINEAR and STEP keys become LINEAR and CONSTANT
         F-curves. For CUBICSPLINE, Blender 3.4's importer makes Bezier keys
         with automatic, clamped handles, which are flat at every key: the
         weights then ease in and out of each key and the glTF tangents are
         lost (the page moves along straight chords between key shapes, the
         stretch the file's tangents exist to avoid). Blender 4.2 and 5.0's
         importers make the handles automatic and unclamped instead: each
         weight overshoots its neighbours' keys, the weights add up to 1.7
         between keys, and the page is scaled and bent far off the turn (up
         to 0.76 page heights on the default file). The handles are set here
         from the file's tangents instead: a key's right handle a third of the
         way to the next key, at value + (time to the next key) x out-tangent
         / 3, its left handle the same way with the in-tangent, which makes
         each F-curve segment the glTF Hermite cubic itself. Shape-key values
         outside 0 .. 1 (the tangents make them dip below 0 next to a key) are
         clamped by Blender to the key's slider range, which is widened here
         to what the F-curve reaches. A book's every clip is set so: the
         morph weights of each leaf's parts and the rotation of its pivot (each
         quaternion component's F-curve, in the importer's Z-up axes: Blender
         (w, x, y, z) is glTF (w, x, -z, y)), on the NLA track the importer
         names after the clip (from Blender 4.4 one action per clip with a
         slot for each object; 3.4 an action per object). The importer plays
         the first clip; --clip makes every object play its track of another.
       - OBJ sequence: Blender has no importer for sequences and a Mesh Cache
         modifier cannot read OBJ files, so frame 1 is imported and every frame
         file becomes a shape key `frame_NNNN` (read here: the files share one
         vertex order, which Blender's OBJ importer keeps) whose value is 1 on
         its own Blender frame and 0 on its neighbours. Shape keys live in the
         .blend: they play in the viewport, render headless and on a farm, and
         need neither this script nor the OBJ files once saved (a frame-change
         handler would need both, and changes mesh data while rendering).
       - Point cache: the base OBJ, and a Mesh Cache modifier on it reading the
         cache in Frame mode with Frame Start = START (Blender 3.4 misreads
         PC2 files in Time mode), axes left at their defaults.
     OBJ imports get smooth faces and normals computed from the animated shape:
     the files' `s off` and their normals would otherwise be kept as custom
     normals of the flat base page, and the curled page would look faceted.

It is also an add-on: Edit > Preferences > Add-ons > Install..., pick this file
and enable "Import-Export: pagecurl turn"; then File > Import > pagecurl turn
does the same for the current scene.
"""

import argparse
import json
import math
import os
import re
import struct
import sys
import warnings

import numpy

# Blender 3.4's glTF add-on calls `numpy.bool`, an alias that NumPy 1.24
# removed (Debian's Blender runs on the system NumPy). Put the alias back
# before the add-on runs, and only when it is missing.
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    if not hasattr(numpy, "bool"):
        numpy.bool = bool

import bpy  # noqa: E402  (only exists inside Blender)

bl_info = {
    "name": "pagecurl turn",
    "description": "Import a pagecurl page turn (glTF, OBJ sequence, PC2/MDD) at its own frame rate",
    "author": "pagecurl",
    "version": (1, 0, 0),
    "blender": (3, 4, 0),
    "location": "File > Import > pagecurl turn",
    "category": "Import-Export",
}

TAG = "[pagecurl]"


def say(message):
    print(f"{TAG} {message}", flush=True)


class TurnError(Exception):
    """A file this script cannot open as a turn; the message says why."""


# --------------------------------------------------------------------------
# What the files say (read without Blender)
# --------------------------------------------------------------------------


DEFAULT_FPS = 30.0  # pagecurl's own --fps: its OBJ sequences and point caches play at it


class Turn:
    """What to import: kind ('gltf', 'obj-sequence', 'point-cache'), the file
    to import, its frame (or key) count and rate (None when no file says), and
    for glTF the key times (seconds) and the sampler's interpolation, for OBJ
    sequences the frame files, for point caches the cache. `load` adds the
    scene's rate (`rate`) and the Blender frames the turn covers (`frames`)."""

    def __init__(self, kind, path, keys, fps, files=None, cache=None, meta=None, times=None, interpolation=None):
        self.kind, self.path, self.keys, self.fps = kind, path, keys, fps
        self.files, self.cache, self.meta = files, cache, meta or {}
        self.times, self.interpolation = times, interpolation
        self.clip = None  # a glTF file's animation to play, when one is named
        self.rate = fps
        self.frames = keys

    @property
    def duration(self):
        """Seconds from the first frame to the last, when known."""
        if self.times is not None:
            return float(self.times[-1] - self.times[0])
        return (self.keys - 1) / self.fps if self.fps else None

    def describe(self):
        if self.kind == "gltf":
            spacing = f"evenly spaced at {self.fps:g} fps" if self.fps else "placed"
            return (f"{os.path.basename(self.path)} (glTF): {self.keys} {spacing} keys over "
                    f"{self.duration:g} s, {self.interpolation}")
        rate = f"{self.fps:g} fps" if self.fps else "no frame rate in the files"
        return f"{os.path.basename(self.path)} ({self.kind}): {self.keys} frames, {rate}"


def read_gltf_json(path):
    """The JSON document of a .glb (its first chunk) or a .gltf."""
    return GltfFile(path).doc


COMPONENTS = {5120: "i1", 5121: "u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
WIDTHS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}


class GltfFile:
    """A .glb or .gltf: its JSON document and its accessors' data, read
    without Blender (the importer keeps neither the key times in seconds nor
    the CUBICSPLINE tangents)."""

    def __init__(self, path):
        self.path = path
        with open(path, "rb") as f:
            data = f.read()
        self.binary = None
        if data[:4] != b"glTF":
            self.doc = json.loads(data.decode("utf-8"))
        else:
            length, kind = struct.unpack_from("<II", data, 12)
            if kind != 0x4E4F534A:  # b"JSON"
                raise TurnError(f"{path}: the first GLB chunk is not JSON")
            self.doc = json.loads(data[20 : 20 + length].decode("utf-8"))
            at = 20 + length
            if at + 8 <= len(data):
                size, kind = struct.unpack_from("<II", data, at)
                if kind == 0x004E4942:  # b"BIN\0"
                    self.binary = data[at + 8 : at + 8 + size]
        self._buffers = {}

    def buffer(self, index):
        if index not in self._buffers:
            uri = self.doc["buffers"][index].get("uri")
            if uri is None:
                if self.binary is None:
                    raise TurnError(f"{self.path}: buffer {index} has no data")
                self._buffers[index] = self.binary
            elif uri.startswith("data:"):
                import base64

                self._buffers[index] = base64.b64decode(uri.split(",", 1)[1])
            else:
                from urllib.parse import unquote

                with open(os.path.join(os.path.dirname(self.path), unquote(uri)), "rb") as f:
                    self._buffers[index] = f.read()
        return self._buffers[index]

    def _read(self, view_index, offset, count, dtype, width):
        view = self.doc["bufferViews"][view_index]
        data = self.buffer(view["buffer"])
        start = view.get("byteOffset", 0) + offset
        item = numpy.dtype(dtype).itemsize
        stride = view.get("byteStride") or item * width
        if count and start + stride * (count - 1) + item * width > len(data):
            raise TurnError(f"{self.path}: buffer view {view_index} is shorter than its accessor")
        return numpy.ndarray((count, width), dtype=dtype, buffer=data, offset=start, strides=(stride, item))

    def accessor(self, index):
        """Accessor `index` as a (count, components) float64 array, sparse
        substitution applied (a sparse accessor without a buffer view starts
        from zeros, as glTF says)."""
        a = self.doc["accessors"][index]
        dtype, width, count = COMPONENTS[a["componentType"]], WIDTHS[a["type"]], a["count"]
        if "bufferView" in a:
            out = self._read(a["bufferView"], a.get("byteOffset", 0), count, dtype, width).astype(numpy.float64)
        else:
            out = numpy.zeros((count, width), dtype=numpy.float64)
        sparse = a.get("sparse")
        if sparse:
            n = sparse["count"]
            where = sparse["indices"]
            indices = self._read(where["bufferView"], where.get("byteOffset", 0), n,
                                 COMPONENTS[where["componentType"]], 1)[:, 0].astype(numpy.int64)
            what = sparse["values"]
            out[indices] = self._read(what["bufferView"], what.get("byteOffset", 0), n, dtype, width)
        if a.get("normalized"):
            top = {"i1": 127.0, "u1": 255.0, "<i2": 32767.0, "<u2": 65535.0}[dtype]
            out = numpy.maximum(-1.0, out / top)
        return out

    def weights_sampler(self, clip=None):
        """The first animation sampler that drives a node's morph weights (of the animation
        named `clip`, and failing that its first sampler, when given), or None."""
        for animation in self.doc.get("animations") or []:
            if clip is not None and animation.get("name") != clip:
                continue
            for channel in animation.get("channels") or []:
                if (channel.get("target") or {}).get("path") == "weights":
                    return animation["samplers"][channel["sampler"]]
            if clip is not None and animation.get("samplers"):
                return animation["samplers"][0]
        return None


def read_sidecar(path):
    if not os.path.isfile(path):
        return None
    with open(path, "r", encoding="utf-8") as f:
        return json.load(f)


def cache_frame_count(path):
    """Frames held by a PC2 (little-endian sample count at byte 28) or an MDD
    (big-endian frame count at byte 0), and for MDD its frame times."""
    with open(path, "rb") as f:
        head = f.read(32)
        if path.lower().endswith(".pc2"):
            if len(head) < 32 or head[:12] != b"POINTCACHE2\0":
                raise TurnError(f"{path} is not a PC2 point cache")
            return struct.unpack_from("<i", head, 28)[0], None
        if len(head) < 8:
            raise TurnError(f"{path} is too short for an MDD point cache")
        frames = struct.unpack_from(">i", head, 0)[0]
        f.seek(8)
        times = numpy.frombuffer(f.read(4 * max(frames, 0)), dtype=">f4")
        return frames, times


# Extensions a file may require that Blender's importer cannot read (3.4.1 and 5.0.1 refuse it).
UNREADABLE = {"EXT_meshopt_compression": "written with --compress"}


def gltf_turn(path, clip=None):
    gltf = GltfFile(path)
    doc = gltf.doc
    for name in doc.get("extensionsRequired") or []:
        if name in UNREADABLE:
            raise TurnError(f"{path}: {UNREADABLE[name]} ({name}), which Blender's glTF importer cannot "
                            "read; export it without --compress for Blender")
    try:
        mesh = doc["meshes"][0]
    except (KeyError, IndexError):
        raise TurnError(f"{path} holds no mesh") from None
    meta = (mesh.get("extras") or {}).get("pagecurl") or {}
    sampler = gltf.weights_sampler(clip)
    if sampler is None:
        if clip is not None:
            names = [a.get("name") for a in doc.get("animations") or []]
            raise TurnError(f"{path} has no clip {clip!r} (it has {', '.join(map(str, names[:6]))}"
                            f"{' ...' if len(names) > 6 else ''})")
        raise TurnError(f"{path} has no morph-target animation")
    times = gltf.accessor(sampler["input"])[:, 0]
    if len(times) < 2 or not numpy.all(numpy.diff(times) > 0):
        raise TurnError(f"{path}: the animation has {len(times)} key(s), not increasing times")
    fps = meta.get("fps")
    turn = Turn("gltf", path, len(times), float(fps) if fps else None, meta=meta, times=times,
                interpolation=sampler.get("interpolation", "LINEAR"))
    turn.clip = clip
    return turn


def obj_turn(path):
    """An OBJ sequence (a frame file, or its sidecar), or a point cache's base OBJ."""
    folder, name = os.path.split(os.path.abspath(path))
    match = re.fullmatch(r"(.*?)(?:_(\d+))?\.(obj|json)", name, flags=re.IGNORECASE)
    stem = match.group(1) if match else os.path.splitext(name)[0]
    sidecar = read_sidecar(os.path.join(folder, f"{stem}.json"))
    listed = [os.path.join(folder, f) for f in (sidecar or {}).get("files") or []]
    caches = [f for f in listed if f.lower().endswith((".pc2", ".mdd"))]
    numbered = bool(match and match.group(2))
    if sidecar is None and not numbered:
        caches = [p for p in (os.path.join(folder, stem + e) for e in (".pc2", ".mdd")) if os.path.isfile(p)]
    if caches and not numbered:
        return cache_turn(caches[0], sidecar)
    files = [f for f in listed if f.lower().endswith(".obj")]
    if not files:
        frame_file = re.compile(re.escape(stem) + r"_(\d+)\.obj$", flags=re.IGNORECASE)
        found = [(int(m.group(1)), n) for n in os.listdir(folder) for m in [frame_file.match(n)] if m]
        files = [os.path.join(folder, n) for _, n in sorted(found)]
    if len(files) < 2:
        raise TurnError(f"{path}: no OBJ sequence {stem}_0001.obj ... and no point cache beside it")
    missing = [f for f in files if not os.path.isfile(f)]
    if missing:
        raise TurnError(f"{os.path.basename(missing[0])} is missing ({len(missing)} of {len(files)} frame files)")
    fps = (sidecar or {}).get("fps")
    return Turn("obj-sequence", files[0], len(files), float(fps) if fps else None, files=files, meta=sidecar)


def cache_turn(cache, sidecar=None):
    cache = os.path.abspath(cache)
    stem = os.path.splitext(cache)[0]
    base = stem + ".obj"
    if not os.path.isfile(base):
        raise TurnError(f"{cache}: its base OBJ {os.path.basename(base)} is not beside it")
    if sidecar is None:
        sidecar = read_sidecar(stem + ".json")
    frames, times = cache_frame_count(cache)
    fps = (sidecar or {}).get("fps")
    if not fps and times is not None and frames > 1 and times[-1] > 0:
        fps = (frames - 1) / float(times[-1])  # MDD frame k is at time k / fps
    return Turn("point-cache", base, frames, float(fps) if fps else None, cache=cache, meta=sidecar)


def read_turn(path, clip=None):
    """What FILE is and what it holds, from its extension and its sidecar."""
    if not os.path.isfile(path):
        raise TurnError(f"{path}: no such file")
    ext = os.path.splitext(path)[1].lower()
    if ext in (".glb", ".gltf"):
        return gltf_turn(path, clip)
    if ext in (".obj", ".json"):
        return obj_turn(path)
    if ext in (".pc2", ".mdd"):
        return cache_turn(path)
    raise TurnError(f"{path}: not a pagecurl export (.glb, .gltf, .obj, .json, .pc2 or .mdd)")


def read_obj_positions(path):
    """The `v x y z` lines of an OBJ file, in file order, as a flat float32 array."""
    values = []
    with open(path, "r", encoding="utf-8") as f:
        for line in f:
            if line.startswith("v "):
                values.extend(line.split()[1:4])
    return numpy.array(values, dtype=numpy.float32)


# --------------------------------------------------------------------------
# Blender
# --------------------------------------------------------------------------


def fcurves_of(owner):
    """The F-curves that animate `owner` (an object, or a mesh's shape keys)
    through its active action, in any Blender. Up to 4.3 an action is one list
    of F-curves (action.fcurves). From 4.4 actions are layered: an action has
    a slot for each animated ID, and the F-curves of one ID are the
    channelbag of its slot (animation_data.action_slot) in the action's
    keyframe strip; Blender 5 drops action.fcurves. [] without an action."""
    data = owner.animation_data
    if data is None or data.action is None:
        return []
    return action_fcurves(data.action, getattr(data, "action_slot", None))


def action_fcurves(action, slot=None):
    """The F-curves of `action` for `slot` (fcurves_of; slot None: the
    action's only slot, or all of a legacy action's F-curves)."""
    if getattr(action, "is_action_layered", False):
        if slot is None:
            if len(action.slots) != 1:
                raise TurnError(f"action {action.name} has {len(action.slots)} slots: name the one wanted")
            slot = action.slots[0]
        for layer in action.layers:
            for strip in layer.strips:
                bag = strip.channelbag(slot)
                if bag is not None:
                    return list(bag.fcurves)
        return []
    return list(action.fcurves) if hasattr(action, "fcurves") else []


def new_fcurve(owner, data_path, group):
    """A new F-curve on `owner`'s active action (fcurves_of): from Blender 4.4
    the action makes the owner's slot, its layer, strip and channelbag."""
    action = owner.animation_data.action
    if hasattr(action, "fcurve_ensure_for_datablock"):
        return action.fcurve_ensure_for_datablock(owner, data_path, group_name=group)
    return action.fcurves.new(data_path=data_path, action_group=group)


def use_action(owner, action, slot=None):
    """Make `action` (for `slot`, Blender 4.4 and later) the one that plays
    on `owner`, as a user picks it in the Action editor; None: no action."""
    data = owner.animation_data_create()
    data.action = action
    if action is not None and slot is not None and hasattr(data, "action_slot"):
        data.action_slot = slot


def scene_rate(fps):
    """(render.fps, render.fps_base) whose ratio is fps: a whole rate as
    itself, any other as the nearest whole rate (at least 1) over a base."""
    whole = max(1, min(32767, round(fps)))
    return whole, (1.0 if whole == fps else whole / fps)


def set_scene_range(scene, turn, start, fps=None):
    """The scene's rate (the file's, else fps, else DEFAULT_FPS for a glTF
    file and the scene's own for others) and range START .. START + duration x
    rate; keeps them on the turn as `rate` and `frames`."""
    rate = turn.fps or fps or (DEFAULT_FPS if turn.kind == "gltf" else None)
    if rate:
        scene.render.fps, scene.render.fps_base = scene_rate(rate)
    turn.rate = scene.render.fps / scene.render.fps_base
    if turn.kind == "gltf":
        # Whole frames up to the last key's time (a rounding error past one is that one).
        turn.frames = 1 + math.ceil(turn.duration * turn.rate - 1e-6)
    scene.frame_start = start
    scene.frame_end = start + turn.frames - 1
    scene.frame_current = start


def import_new_objects(run_import):
    before = set(bpy.data.objects)
    result = run_import()
    if "FINISHED" not in result:
        raise TurnError(f"Blender's importer returned {result}")
    return [o for o in bpy.data.objects if o not in before]


def the_mesh(objects, path):
    meshes = [o for o in objects if o.type == "MESH"]
    if len(meshes) != 1:
        raise TurnError(f"{path}: Blender's importer made {len(meshes)} mesh objects, expected 1")
    return meshes[0]


# How Blender's glTF importer turns a node's channels from glTF's Y up to its Z up: for each
# component of the Blender property (location, rotation_quaternion w x y z, scale), the glTF
# component it comes from and its sign.
AXES = {"translation": ("location", ((0, 1.0), (2, -1.0), (1, 1.0))),
        "rotation": ("rotation_quaternion", ((3, 1.0), (0, 1.0), (2, -1.0), (1, 1.0))),
        "scale": ("scale", ((0, 1.0), (2, 1.0), (1, 1.0)))}


def import_gltf(turn, scene, start):
    """Blender's importer with smooth shading, then every key of every clip (a page's one,
    a book's turns) on frame START + t x rate and, for CUBICSPLINE, the file's tangents as
    the keys' handles. Returns the page's mesh object, or a book's root object."""
    objects = import_new_objects(lambda: bpy.ops.import_scene.gltf(filepath=turn.path, import_shading="SMOOTH"))
    gltf = GltfFile(turn.path)
    doc = gltf.doc
    by_name = {o.name: o for o in objects}  # the importer names each object after its node
    moved = 0
    for number, animation in enumerate(doc.get("animations") or []):
        clip = animation.get("name") or f"Animation_{number}"
        for channel in animation["channels"]:
            node = doc["nodes"][channel["target"]["node"]]
            obj = by_name.get(node.get("name"))
            if obj is None:
                raise TurnError(f"{turn.path}: Blender made no object named after node {node.get('name')!r}")
            retime_channel(turn, gltf, animation["samplers"][channel["sampler"]], channel["target"]["path"],
                           obj, clip, start)
            moved += 1
    if not moved:
        raise TurnError(f"{turn.path}: Blender imported no animation")
    meshes = [o for o in objects if o.type == "MESH"]
    if len(meshes) == 1:
        return meshes[0]
    roots = [o for o in objects if o.parent is None]
    return roots[0]


def retime_channel(turn, gltf, sampler, path, obj, clip, start):
    """One glTF channel's F-curves in Blender (the action and slot on obj's NLA track named
    after the clip, the importer's stash of it): keys on START + t x rate, the file's values,
    and for CUBICSPLINE handles a third of the way to the neighbouring keys at value +- that
    time x tangent / 3, which makes each Bezier segment the glTF Hermite cubic."""
    owner = obj.data.shape_keys if path == "weights" else obj
    data = owner.animation_data if owner is not None else None
    strips = [s for t in (data.nla_tracks if data else []) if t.name == clip for s in t.strips]
    if len(strips) != 1 or strips[0].action is None:
        raise TurnError(f"{turn.path}: {obj.name} has {len(strips)} NLA strips named {clip!r}, expected 1")
    strip = strips[0]
    action = strip.action
    fcurves = action_fcurves(action, getattr(strip, "action_slot", None))
    times = gltf.accessor(sampler["input"])[:, 0]
    cubic = sampler.get("interpolation", "LINEAR") == "CUBICSPLINE"
    output = gltf.accessor(sampler["output"]).reshape(len(times), 3 if cubic else 1, -1)
    if path == "weights":
        blocks = list(owner.key_blocks)[1:]  # the importer makes them in target order
        if output.shape[2] != len(blocks):
            raise TurnError(f"{turn.path}: {clip} drives {output.shape[2]} weights of {obj.name}, "
                            f"Blender made {len(blocks)} shape keys")
        wanted = {(f'key_blocks["{bpy.utils.escape_identifier(b.name)}"].value', 0): (j, 1.0, b)
                  for j, b in enumerate(blocks)}
    elif path in AXES:
        prop, axes = AXES[path]
        wanted = {(prop, i): (component, sign, None) for i, (component, sign) in enumerate(axes)}
    else:
        raise TurnError(f"{turn.path}: {clip} animates {path!r}, which this script does not retime")
    # Every key at START + t x rate; seconds between keys, and in frames.
    frame = start + (times - turn.times[0]) * turn.rate
    if turn.fps:  # evenly spaced keys: whole frames (the times are float32)
        whole = numpy.round(frame)
        frame = numpy.where(numpy.abs(frame - whole) < 1e-3, whole, frame)
    gap, gap_frames = numpy.diff(times), numpy.diff(frame)
    found = 0
    for fcurve in fcurves:
        if (fcurve.data_path, fcurve.array_index) not in wanted:
            continue
        component, sign, block = wanted[(fcurve.data_path, fcurve.array_index)]
        points = fcurve.keyframe_points
        if len(points) != len(times):
            raise TurnError(f"{turn.path}: Blender's F-curve {fcurve.data_path} of {obj.name} in {clip} has "
                            f"{len(points)} keys, the file {len(times)}")
        v = sign * output[:, 1 if cubic else 0, component]
        had = numpy.empty(2 * len(points))
        points.foreach_get("co", had)
        if numpy.abs(had[1::2] - v).max() > 1e-4:
            raise TurnError(f"{turn.path}: Blender's keys of {fcurve.data_path}[{fcurve.array_index}] of {obj.name} "
                            f"in {clip} are not the file's values")
        points.foreach_set("co", numpy.column_stack([frame, v]).ravel())
        if cubic:
            in_tangent, out_tangent = sign * output[:, 0, component], sign * output[:, 2, component]
            left = numpy.column_stack([frame - numpy.r_[gap_frames[:1], gap_frames] / 3,
                                       v - numpy.r_[0.0, gap * in_tangent[1:]] / 3])
            right = numpy.column_stack([frame + numpy.r_[gap_frames, gap_frames[-1:]] / 3,
                                        v + numpy.r_[gap * out_tangent[:-1], 0.0] / 3])
            for point in points:  # (foreach_set leaves enum properties as they are)
                point.handle_left_type = point.handle_right_type = "FREE"
            points.foreach_set("handle_left", left.ravel())
            points.foreach_set("handle_right", right.ravel())
            low, high = hermite_range(v, in_tangent, out_tangent, gap)
        else:
            for side, shift in (("handle_left", -1.0), ("handle_right", 1.0)):
                points.foreach_set(side, numpy.column_stack([frame + shift, v]).ravel())
            low, high = v.min(), v.max()
        fcurve.update()
        if block is not None:
            # Blender clamps a shape key's value to its slider range (0 .. 1 by default).
            block.slider_min = min(block.slider_min, math.floor(low * 1000) / 1000)
            block.slider_max = max(block.slider_max, math.ceil(high * 1000) / 1000)
        found += 1
    if found != len(wanted):
        raise TurnError(f"{turn.path}: {clip} on {obj.name}: {found} of the {len(wanted)} F-curves of {path}")
    # The strip plays the action's keys: keep its range on the moved keys.
    first, last = action.frame_range
    set_range(strip, "action_frame_start", "action_frame_end", first, last)
    set_range(strip, "frame_start", "frame_end", first, last)


def play_clip(clip):
    """Every object (and shape keys) plays its NLA track named `clip` (the importer's stash
    of that animation, with its slot), or nothing: as the importer sets up its first.
    Returns how many play one."""
    taken = 0
    for obj in bpy.data.objects:
        owners = [obj] + ([obj.data.shape_keys] if obj.type == "MESH" and obj.data.shape_keys else [])
        for owner in owners:
            data = owner.animation_data
            if data is None:
                continue
            strip = next((t.strips[0] for t in data.nla_tracks if t.name == clip and len(t.strips)), None)
            use_action(owner, strip.action if strip else None, getattr(strip, "action_slot", None) if strip else None)
            taken += strip is not None
    return taken


def hermite_range(value, in_tangent, out_tangent, gap):
    """The lowest and highest values of glTF's CUBICSPLINE curve through
    `value` (one weight's keys), with the keys' tangents and the `gap`s (s)
    between them: at the keys, and where a segment's derivative is zero."""
    p0, p1 = value[:-1], value[1:]
    m0, m1 = gap * out_tangent[:-1], gap * in_tangent[1:]
    # p(s) = a s^3 + b s^2 + c s + d on s in [0, 1].
    a = 2 * p0 + m0 - 2 * p1 + m1
    b = -3 * p0 - 2 * m0 + 3 * p1 - m1
    c = m0
    found = [value]
    for k in range(len(p0)):
        for s in numpy.roots([3 * a[k], 2 * b[k], c[k]]) if abs(a[k]) + abs(b[k]) > 0 else []:
            if abs(s.imag) < 1e-12 and 0 < s.real < 1:
                s = s.real
                found.append(numpy.array([((a[k] * s + b[k]) * s + c[k]) * s + p0[k]]))
    every = numpy.concatenate(found)
    return float(every.min()), float(every.max())


def set_range(strip, low, high, first, last):
    """Blender keeps a strip's start at or below its end on every assignment:
    widen the range first, then narrow it."""
    setattr(strip, high, max(getattr(strip, high), last))
    setattr(strip, low, first)
    setattr(strip, high, last)


def obj_import(path):
    try:
        bpy.ops.wm.obj_import.get_rna_type()  # Blender 3.3 and later: the C++ importer
    except (KeyError, AttributeError):
        return import_new_objects(lambda: bpy.ops.import_scene.obj(filepath=path))
    return import_new_objects(lambda: bpy.ops.wm.obj_import(filepath=path))


def shade_from_shape(obj):
    """Smooth faces, normals computed from the (animated) shape: drop the
    custom normals the OBJ importer took from the flat base page. A thick
    page's faces and rim do not share vertices, so its edges stay sharp."""
    mesh = obj.data
    mesh.polygons.foreach_set("use_smooth", [True] * len(mesh.polygons))
    if mesh.has_custom_normals:
        with bpy.context.temp_override(object=obj, active_object=obj, selected_objects=[obj]):
            bpy.ops.mesh.customdata_custom_splitnormals_clear()
    if hasattr(mesh, "use_auto_smooth"):  # Blender 4.0 and older; 4.1 dropped it
        mesh.use_auto_smooth = False
    mesh.update()


def import_obj_base(turn):
    obj = the_mesh(obj_import(turn.path), turn.path)
    count = len(obj.data.vertices)
    lines = len(read_obj_positions(turn.path)) // 3
    if count != lines:
        raise TurnError(f"{turn.path}: Blender made {count} vertices of its {lines} v lines")
    shade_from_shape(obj)
    return obj


def import_obj_sequence(turn, scene, start):
    obj = import_obj_base(turn)
    count = len(obj.data.vertices)
    obj.shape_key_add(name="Basis", from_mix=False)
    keys = obj.data.shape_keys
    keys.use_relative = True
    action = bpy.data.actions.new(f"turn_{obj.name}")
    keys.animation_data_create().action = action
    last = turn.frames - 1
    for k, path in enumerate(turn.files):
        # Blender's OBJ importer keeps the file's v lines, in order, as the
        # mesh's vertices (the Y-up to Z-up turn goes on the object).
        co = read_obj_positions(path)
        if len(co) != 3 * count:
            raise TurnError(f"{os.path.basename(path)} has {len(co) // 3} vertices, frame 1 has {count}")
        name = f"frame_{k + 1:04d}"
        block = obj.shape_key_add(name=name, from_mix=False)
        block.data.foreach_set("co", co)
        fcurve = new_fcurve(keys, f'key_blocks["{name}"].value', "ShapeKeys")
        key_frames = [(j, 1.0 if j == k else 0.0) for j in (k - 1, k, k + 1) if 0 <= j <= last]
        fcurve.keyframe_points.add(len(key_frames))
        fcurve.keyframe_points.foreach_set("co", [v for j, w in key_frames for v in (start + j, w)])
        for point in fcurve.keyframe_points:
            point.interpolation = "LINEAR"
        fcurve.update()
    return obj


def import_point_cache(turn, scene, start):
    obj = import_obj_base(turn)
    modifier = obj.modifiers.new("pagecurl turn", "MESH_CACHE")
    modifier.cache_format = "PC2" if turn.cache.lower().endswith(".pc2") else "MDD"
    modifier.filepath = turn.cache
    modifier.play_mode = "SCENE"
    modifier.time_mode = "FRAME"
    modifier.frame_start = float(start)  # Blender frame START shows the cache's sample 0
    modifier.frame_scale = 1.0
    modifier.interpolation = "LINEAR"
    return obj


IMPORTERS = {"gltf": import_gltf, "obj-sequence": import_obj_sequence, "point-cache": import_point_cache}


def load(path, start=1, scene=None, fps=None, clip=None):
    """Import the turn in FILE into the scene (the current one by default),
    with the scene's rate and range set to it (fps: the rate for a glTF file
    that has none, DEFAULT_FPS when None; clip: the glTF animation to play, a
    book's turn_0005, and the range its; the importer plays the first).
    Returns (object, Turn)."""
    if clip is not None and os.path.splitext(path)[1].lower() not in (".glb", ".gltf"):
        raise TurnError(f"{path}: only a glTF file has clips to pick")
    turn = read_turn(path, clip)
    scene = scene or bpy.context.scene
    if turn.keys < 2:
        raise TurnError(f"{path}: {turn.keys} frame(s); a turn has at least 2")
    set_scene_range(scene, turn, start, fps)
    obj = IMPORTERS[turn.kind](turn, scene, start)
    if clip is not None:
        play_clip(clip)
    scene.frame_set(start)
    say(f"{turn.describe()} -> object '{obj.name}' on Blender frames {scene.frame_start} .. "
        f"{scene.frame_end} at {scene.render.fps}/{scene.render.fps_base:g} = {turn.rate:g} fps")
    if turn.kind == "gltf" and not turn.fps:
        say(f"keys at Blender frames {', '.join(f'{start + t * turn.rate:.4g}' for t in turn.times)}")
    if turn.kind != "gltf" and not turn.fps:
        say(f"note: no file gives the frame rate; the scene keeps {scene.render.fps} fps")
    return obj, turn


# --------------------------------------------------------------------------
# The add-on: File > Import > pagecurl turn
# --------------------------------------------------------------------------

from bpy_extras.io_utils import ImportHelper  # noqa: E402


class IMPORT_SCENE_OT_pagecurl(bpy.types.Operator, ImportHelper):
    """Import a pagecurl turn and set the scene's frame rate and range to it"""

    bl_idname = "import_scene.pagecurl"
    bl_label = "Import pagecurl turn"
    bl_options = {"REGISTER", "UNDO"}

    filter_glob: bpy.props.StringProperty(default="*.glb;*.gltf;*.obj;*.json;*.pc2;*.mdd", options={"HIDDEN"})
    start: bpy.props.IntProperty(name="Start Frame", description="Blender frame of the turn's first frame",
                                 default=1, min=0)
    fps: bpy.props.FloatProperty(name="Frame Rate", description="The scene's rate for a glTF file whose keys "
                                 "are placed (the file has no rate of its own)", default=DEFAULT_FPS,
                                 min=0.001, max=1000.0)
    clip: bpy.props.StringProperty(name="Clip", description="The glTF animation to play (a book's "
                                   "turn_0005); empty: the first, as Blender's importer does", default="")

    def execute(self, context):
        try:
            load(self.filepath, start=self.start, scene=context.scene, fps=self.fps, clip=self.clip or None)
        except (TurnError, OSError, ValueError) as error:
            self.report({"ERROR"}, str(error))
            return {"CANCELLED"}
        return {"FINISHED"}


def menu_import(self, context):
    self.layout.operator(IMPORT_SCENE_OT_pagecurl.bl_idname, text="pagecurl turn (.glb .obj .pc2 .mdd)")


def register():
    bpy.utils.register_class(IMPORT_SCENE_OT_pagecurl)
    bpy.types.TOPBAR_MT_file_import.append(menu_import)


def unregister():
    bpy.types.TOPBAR_MT_file_import.remove(menu_import)
    bpy.utils.unregister_class(IMPORT_SCENE_OT_pagecurl)


# --------------------------------------------------------------------------
# The command line
# --------------------------------------------------------------------------


def aim_camera(scene, camera, obj):
    """Put the camera where a reader sits, at the bottom edge of the book and
    45 degrees up, far enough back that the whole turn (its first, middle and
    last frame) fills the view."""
    from mathutils import Vector

    points = []
    meshes = [o for o in [obj] + list(obj.children_recursive) if o.type == "MESH"]  # a book's parts
    for frame in (scene.frame_start, (scene.frame_start + scene.frame_end) // 2, scene.frame_end):
        scene.frame_set(frame)
        for mesh in meshes:
            evaluated = mesh.evaluated_get(bpy.context.evaluated_depsgraph_get())
            points += [evaluated.matrix_world @ v.co for v in evaluated.data.vertices]
    scene.frame_set(scene.frame_start)
    low = Vector([min(p[i] for p in points) for i in range(3)])
    high = Vector([max(p[i] for p in points) for i in range(3)])
    centre, radius = (low + high) / 2, (high - low).length / 2
    forward = Vector((0.0, 1.0, -1.0)).normalized()  # Blender's Z is up, the page's top is +Y
    distance = 1.1 * radius / math.sin(min(camera.data.angle_x, camera.data.angle_y) / 2)
    camera.location = centre - forward * distance
    camera.rotation_euler = forward.to_track_quat("-Z", "Y").to_euler()
    camera.data.clip_start = min(camera.data.clip_start, distance / 10)


def frame_views_on(obj):
    """In the window, point every 3D view at the page (once the UI is up)."""

    def frame():
        for other in bpy.context.view_layer.objects:
            other.select_set(other == obj)
        bpy.context.view_layer.objects.active = obj
        for window in bpy.context.window_manager.windows:
            for area in window.screen.areas:
                if area.type != "VIEW_3D":
                    continue
                region = next((r for r in area.regions if r.type == "WINDOW"), None)
                with bpy.context.temp_override(window=window, area=area, region=region):
                    bpy.ops.view3d.view_selected()
        return None  # run once

    bpy.app.timers.register(frame, first_interval=0.2)


def main(argv):
    parser = argparse.ArgumentParser(
        prog="blender --python scripts/pagecurl_blender.py --",
        description="Open a pagecurl turn (.glb, .gltf, OBJ sequence, .pc2, .mdd) at its own frame rate.")
    parser.add_argument("file", help="page.glb, page.gltf, page_0001.obj or page.json, page.pc2, page.mdd")
    parser.add_argument("--start", type=int, default=1, help="Blender frame of the turn's first frame (default: 1)")
    parser.add_argument("--fps", type=float, default=DEFAULT_FPS,
                        help="the scene's rate for a glTF file whose keys are placed, which has no rate of "
                        f"its own (default: {DEFAULT_FPS:g}); files with a rate keep theirs")
    parser.add_argument("--clip", help="the glTF animation to play, a book's turn_0005 (default: the first)")
    parser.add_argument("--save", metavar="OUT.blend", help="save the .blend there afterwards")
    try:
        args = parser.parse_args(argv)
    except SystemExit as stop:
        return 0 if stop.code in (0, None) else 2
    scene = bpy.context.scene
    startup = not bpy.data.filepath
    if startup:
        # Blender's startup scene: its Cube would hide a 10 cm page.
        for o in [o for o in scene.objects if o.type == "MESH"]:
            bpy.data.objects.remove(o, do_unlink=True)
    try:
        obj, _ = load(args.file, start=args.start, fps=args.fps, clip=args.clip)
    except (TurnError, OSError, ValueError) as error:
        say(f"error: {error}")
        return 1
    if startup and scene.camera:
        aim_camera(scene, scene.camera, obj)
    if args.save:
        bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(args.save))
        say(f"saved {args.save}")
    if not bpy.app.background:
        frame_views_on(obj)
        if not hasattr(bpy.types, IMPORT_SCENE_OT_pagecurl.__name__):
            register()
    return 0


if __name__ == "__main__":
    status = main(sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else [])
    if bpy.app.background and status:
        sys.exit(status)  # on success Blender goes on with the arguments after --python
