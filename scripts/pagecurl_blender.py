"""Open a pagecurl turn in Blender: the right frame rate and range, one Blender frame per frame.

    blender --python scripts/pagecurl_blender.py -- FILE [--start 1] [--save OUT.blend]

FILE is any of pagecurl's exports:
  page.glb, page.gltf        the glTF importer, with smooth shading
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
  1. Reads the frame rate and frame count from the file: glTF
     `mesh.extras.pagecurl.fps` and its `targetNames`; for OBJ sequences and
     point caches the sidecar STEM.json (`fps`, `files`) and the cache header.
  2. Sets the scene's rate to exactly that rate (render.fps / render.fps_base:
     29.97 is 30 / 1.001001) and its range to frames START .. START + N - 1
     (START = 1, Blender's default, unless --start says otherwise), so frame k
     of the turn (0-based) is Blender frame START + k.
  3. Imports the file so that Blender frame START + k shows frame k exactly and
     frames in between blend the two neighbours linearly (STEP glTF files hold
     each frame instead):
       - glTF: Blender's importer with Shading "Smooth". Its default shading
         ("Use Normal Data") marks every face flat when the base shape is flat,
         as a page at rest is, so the curled page would look faceted. The
         importer keys glTF time t on frame t * render.fps (an integer rate);
         the keys are then moved to START + k.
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


class Turn:
    """What to import: kind ('gltf', 'obj-sequence', 'point-cache'), the file
    to import, the frame count and rate (None when no file says), and for
    OBJ sequences the frame files, for point caches the cache."""

    def __init__(self, kind, path, frames, fps, files=None, cache=None, meta=None):
        self.kind, self.path, self.frames, self.fps = kind, path, frames, fps
        self.files, self.cache, self.meta = files, cache, meta or {}

    def describe(self):
        rate = f"{self.fps:g} fps" if self.fps else "no frame rate in the files"
        return f"{os.path.basename(self.path)} ({self.kind}): {self.frames} frames, {rate}"


def read_gltf_json(path):
    """The JSON document of a .glb (its first chunk) or a .gltf."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:4] != b"glTF":
        return json.loads(data.decode("utf-8"))
    length, kind = struct.unpack_from("<II", data, 12)
    if kind != 0x4E4F534A:  # b"JSON"
        raise TurnError(f"{path}: the first GLB chunk is not JSON")
    return json.loads(data[20 : 20 + length].decode("utf-8"))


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


def gltf_turn(path):
    doc = read_gltf_json(path)
    try:
        mesh = doc["meshes"][0]
    except (KeyError, IndexError):
        raise TurnError(f"{path} holds no mesh") from None
    extras = mesh.get("extras") or {}
    meta = extras.get("pagecurl") or {}
    names = extras.get("targetNames") or []
    frames = len(names) or len((meta.get("frames") or {}).get("time") or [])
    fps = meta.get("fps")
    if not frames or not fps:
        # Not written by pagecurl: the animation's keys say both.
        try:
            times = doc["accessors"][doc["animations"][0]["samplers"][0]["input"]]
            frames = frames or times["count"]
            if fps is None and times["count"] > 1 and times["max"][0] > 0:
                fps = (times["count"] - 1) / times["max"][0]
        except (KeyError, IndexError):
            raise TurnError(f"{path} has no morph-target animation") from None
    return Turn("gltf", path, frames, float(fps) if fps else None, meta=meta)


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


def read_turn(path):
    """What FILE is and what it holds, from its extension and its sidecar."""
    if not os.path.isfile(path):
        raise TurnError(f"{path}: no such file")
    ext = os.path.splitext(path)[1].lower()
    if ext in (".glb", ".gltf"):
        return gltf_turn(path)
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


def scene_rate(fps):
    """(render.fps, render.fps_base) whose ratio is fps: a whole rate as
    itself, any other as the nearest whole rate (at least 1) over a base."""
    whole = max(1, min(32767, round(fps)))
    return whole, (1.0 if whole == fps else whole / fps)


def set_scene_range(scene, turn, start):
    if turn.fps:
        scene.render.fps, scene.render.fps_base = scene_rate(turn.fps)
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


def import_gltf(turn, scene, start):
    # The importer keys glTF time t on frame t * render.fps (a whole rate);
    # each key then moves to START + t * fps, which is START + k for frame k.
    rate_at_import = scene.render.fps
    objects = import_new_objects(lambda: bpy.ops.import_scene.gltf(filepath=turn.path, import_shading="SMOOTH"))
    obj = the_mesh(objects, turn.path)
    keys = obj.data.shape_keys
    action = keys.animation_data.action if keys and keys.animation_data else None
    if action is None:
        raise TurnError(f"{turn.path}: Blender imported no shape-key animation")
    fps = turn.fps or rate_at_import
    for fcurve in action.fcurves:
        points = fcurve.keyframe_points
        co = numpy.empty(2 * len(points), dtype=numpy.float64)
        points.foreach_get("co", co)
        frame = co[0::2] * (fps / rate_at_import)  # the turn's frame number k (float32 times)
        whole = numpy.round(frame)
        frame = numpy.where(numpy.abs(frame - whole) < 1e-3, whole, frame) + start
        shift = frame - co[0::2]
        co[0::2] = frame
        points.foreach_set("co", co)
        for side in ("handle_left", "handle_right"):
            handles = numpy.empty(2 * len(points), dtype=numpy.float64)
            points.foreach_get(side, handles)
            handles[0::2] += shift
            points.foreach_set(side, handles)
        fcurve.update()
    # The importer also keeps the action on a muted NLA strip (a stash); keep
    # its range on the moved keys.
    first, last = action.frame_range
    for track in keys.animation_data.nla_tracks:
        for strip in track.strips:
            if strip.action == action:
                set_range(strip, "action_frame_start", "action_frame_end", first, last)
                set_range(strip, "frame_start", "frame_end", first, last)
    return obj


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
        fcurve = action.fcurves.new(data_path=f'key_blocks["{name}"].value', action_group="ShapeKeys")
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


def load(path, start=1, scene=None):
    """Import the turn in FILE into the scene (the current one by default),
    with the scene's rate and range set to it. Returns (object, Turn)."""
    turn = read_turn(path)
    scene = scene or bpy.context.scene
    if turn.frames < 2:
        raise TurnError(f"{path}: {turn.frames} frame(s); a turn has at least 2")
    set_scene_range(scene, turn, start)
    obj = IMPORTERS[turn.kind](turn, scene, start)
    scene.frame_set(start)
    say(f"{turn.describe()} -> object '{obj.name}' on Blender frames {scene.frame_start} .. "
        f"{scene.frame_end} at {scene.render.fps}/{scene.render.fps_base:g} = "
        f"{scene.render.fps / scene.render.fps_base:g} fps")
    if not turn.fps:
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

    def execute(self, context):
        try:
            load(self.filepath, start=self.start, scene=context.scene)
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
    for frame in (scene.frame_start, (scene.frame_start + scene.frame_end) // 2, scene.frame_end):
        scene.frame_set(frame)
        evaluated = obj.evaluated_get(bpy.context.evaluated_depsgraph_get())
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
        obj, _ = load(args.file, start=args.start)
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
