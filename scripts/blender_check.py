"""Check that Blender reads pagecurl's exports the way pagecurl means them.

Run it with Blender, from the project root, after exporting the same page turn
twice (once as .glb, once as an .obj sequence, with the same options):

    mkdir -p out   # pagecurl does not create the folder
    pagecurl export -o out/page.glb
    pagecurl export -o out/page.obj
    blender --background --factory-startup --python-exit-code 1 \
        --python scripts/blender_check.py -- \
        --glb out/page.glb --obj-dir out --obj-stem page [--frames-to-check 0,15,30] \
        [--expect-prints 64x96]

Everything after the lone `--` belongs to this script; Blender ignores it.
The script exits 0 when every check passes and 1 when any fails. It catches
its own errors and calls sys.exit itself (Blender passes that status on), so
the same line without `--python-exit-code 1` gives the same exit codes; the
flag is a safety net, because without it an exception that escaped a
--python script would only be printed and Blender would still exit 0.
Blender's factory-startup scene (Cube, Camera, Light) is emptied first.

What it checks:
  1. The .glb imports as exactly one mesh object (Blender merges the glTF
     mesh's primitives, one per part of the page, into one mesh) with every
     vertex of the glb's POSITION accessor, one material slot per primitive
     in order (`paper front`, `paper back`, and `paper rim` when the file's
     extras give a thickness above 0), each slot on as many faces as its
     primitive has triangles; with --expect-prints WxH the front and back
     materials take their Base Color from an image of that size and the rim
     from none, without it no material has an image. Its non-basis shape
     keys are the glTF morph targets (same count as frames, same names as
     the mesh's extras.targetNames), animated by an action on the shape keys.
  2. At the Blender frame that corresponds to glTF time k/fps, the evaluated
     mesh (world space, converted back to glTF's Y-up axes) matches the
     vertices of OBJ frame file k+1 to within --tolerance metres.
  3. With --expect-prints: at the first and the last frame, seen from above
     as Blender's Top view shows it (X to the right, Y up the screen), the
     side facing up reads the right way round through Blender's UVs: the
     image pixel under the face nearest each quadrant centre has the colour
     of that quadrant of fixtures/front.png (front) or fixtures/back.jpg
     (back). The front faces up at the first frame and the back at the last
     (the other way round when extras.pagecurl.reverse is true).
  4. The OBJ frame files (first, middle, last and the checked ones) import
     with Blender's OBJ importer and all have the same vertex count.

Options:
  --glb PATH              the animated glTF binary (.glb; a .gltf also works)
  --obj-dir DIR           folder holding STEM_0001.obj ... (and STEM.json)
  --obj-stem STEM         file-name stem of the OBJ sequence (default: page)
  --frames-to-check LIST  comma-separated 0-based frame indices
                          (default: first, middle and last)
  --tolerance METRES      largest allowed position difference (default 1e-4)
  --expect-prints WxH     the export was printed with --front fixtures/front.png
                          --back fixtures/back.jpg, whose size is W x H pixels
"""

import argparse
import json
import math
import os
import re
import struct
import sys
import time
import traceback
import warnings

import numpy

# Blender 3.4's glTF add-on calls `numpy.bool`, an alias that NumPy 1.24
# removed (Debian's Blender runs on the system NumPy). Put the alias back
# before the add-on runs, and only when it is missing. `hasattr` itself makes
# NumPy 1.24 print a FutureWarning, so silence that one look-up.
with warnings.catch_warnings():
    warnings.simplefilter("ignore")
    if not hasattr(numpy, "bool"):
        numpy.bool = bool

import bpy  # noqa: E402  (only exists inside Blender)
import mathutils.kdtree  # noqa: E402

TAG = "[blender_check]"


def say(message=""):
    # Blender prints a lot of its own; a prefix makes our lines easy to grep.
    print(f"{TAG} {message}", flush=True)


class Checks:
    """Collects named pass/fail results so the summary can list them all."""

    def __init__(self):
        self.results = []

    def record(self, name, ok, detail=""):
        self.results.append((name, bool(ok), detail))
        say(f"{'ok  ' if ok else 'FAIL'} {name}" + (f": {detail}" if detail else ""))
        return bool(ok)

    @property
    def failures(self):
        return [r for r in self.results if not r[1]]


# --------------------------------------------------------------------------
# Reading the files ourselves (independently of Blender)
# --------------------------------------------------------------------------


def read_gltf_json(path):
    """Return the JSON document of a .glb (first chunk) or a .gltf file."""
    with open(path, "rb") as f:
        data = f.read()
    if data[:4] != b"glTF":
        return json.loads(data.decode("utf-8"))
    # GLB: 12-byte header (magic, version, length), then chunks of
    # (length, type, payload). The first chunk must be JSON.
    chunk_length, chunk_type = struct.unpack_from("<II", data, 12)
    if chunk_type != 0x4E4F534A:  # b"JSON" little-endian
        raise ValueError(f"{path}: first GLB chunk is not JSON")
    return json.loads(data[20 : 20 + chunk_length].decode("utf-8"))


def read_obj_positions(path):
    """The `v x y z` lines of an OBJ file, in file order, as an (n, 3) array."""
    rows = []
    with open(path, "r", encoding="utf-8") as f:
        for line in f:
            if line.startswith("v "):
                parts = line.split()
                # A `v` line may carry a 4th (w) or colour values; keep x y z.
                rows.append((float(parts[1]), float(parts[2]), float(parts[3])))
    return numpy.array(rows, dtype=numpy.float64).reshape(-1, 3)


def obj_sequence(obj_dir, stem):
    """The frame files in order: from STEM.json's `files` when present
    (pagecurl writes it), otherwise every STEM_<number>.obj sorted by number."""
    sidecar_path = os.path.join(obj_dir, f"{stem}.json")
    sidecar = None
    if os.path.isfile(sidecar_path):
        with open(sidecar_path, "r", encoding="utf-8") as f:
            sidecar = json.load(f)
        files = sidecar.get("files")
        if files:
            return [os.path.join(obj_dir, name) for name in files], sidecar
    pattern = re.compile(re.escape(stem) + r"_(\d+)\.obj$")
    numbered = []
    for name in os.listdir(obj_dir):
        match = pattern.match(name)
        if match:
            numbered.append((int(match.group(1)), name))
    numbered.sort()
    return [os.path.join(obj_dir, name) for _, name in numbered], sidecar


def gltf_fps(doc, sidecar, frame_count):
    """The playback rate: pagecurl's own extras, else the OBJ sidecar, else
    derived from the animation's time accessor (last key at (n-1)/fps)."""
    try:
        return float(doc["meshes"][0]["extras"]["pagecurl"]["fps"]), "glb extras.pagecurl.fps"
    except (KeyError, IndexError, TypeError):
        pass
    if sidecar and "fps" in sidecar:
        return float(sidecar["fps"]), "OBJ sidecar fps"
    try:
        sampler = doc["animations"][0]["samplers"][0]
        last_time = float(doc["accessors"][sampler["input"]]["max"][0])
        if last_time > 0 and frame_count > 1:
            return (frame_count - 1) / last_time, "glb animation input max"
    except (KeyError, IndexError, TypeError):
        pass
    raise ValueError("cannot tell the frame rate from the glb or the OBJ sidecar")


# --------------------------------------------------------------------------
# Blender helpers
# --------------------------------------------------------------------------


def import_new_objects(run_import):
    """Run an import operator and return the objects it added."""
    before = set(bpy.data.objects)
    result = run_import()
    if "FINISHED" not in result:
        raise RuntimeError(f"importer returned {result}")
    return [o for o in bpy.data.objects if o not in before]


def blender_to_gltf(points):
    """Blender's glTF importer maps glTF (x, y, z) to Blender (x, -z, y);
    undo that: Blender (x, y, z) -> glTF (x, z, -y)."""
    return numpy.stack([points[:, 0], points[:, 2], -points[:, 1]], axis=1)


def evaluated_world_positions(obj):
    """Vertex positions after shape keys/animation, in world space, as (n, 3)
    Blender coordinates. Reads the depsgraph's evaluated copy, not obj.data."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    try:
        flat = numpy.empty(len(mesh.vertices) * 3, dtype=numpy.float64)
        mesh.vertices.foreach_get("co", flat)
        local = flat.reshape(-1, 3)
        matrix = numpy.array(evaluated.matrix_world, dtype=numpy.float64)
        return local @ matrix[:3, :3].T + matrix[:3, 3]
    finally:
        evaluated.to_mesh_clear()


def set_scene_time(scene, blender_frame):
    """frame_set takes an integer frame plus a subframe in [0, 1)."""
    whole = math.floor(blender_frame)
    sub = blender_frame - whole
    if sub > 1.0 - 1e-9:  # 14.9999999999 is frame 15
        whole, sub = whole + 1, 0.0
    scene.frame_set(int(whole), subframe=sub)


def nearest_map(from_points, to_points):
    """For each row of from_points, the index of and distance to the nearest
    row of to_points (a KD-tree from Blender's mathutils, so no SciPy)."""
    tree = mathutils.kdtree.KDTree(len(to_points))
    for i, p in enumerate(to_points):
        tree.insert(p, i)
    tree.balance()
    index = numpy.empty(len(from_points), dtype=numpy.int64)
    dist = numpy.empty(len(from_points), dtype=numpy.float64)
    for i, p in enumerate(from_points):
        _, j, d = tree.find(p)
        index[i], dist[i] = j, d
    return index, dist


# The quadrant colours of the test prints (sRGB bytes), each read the right
# way round: fixtures/front.png and fixtures/back.jpg.
PRINT_COLOURS = {
    "front": {"top-left": ("red", (220, 30, 30)), "top-right": ("green", (30, 180, 30)),
              "bottom-left": ("blue", (30, 30, 220)), "bottom-right": ("yellow", (230, 210, 20))},
    "back": {"top-left": ("orange", (240, 120, 0)), "top-right": ("purple", (120, 0, 160)),
             "bottom-left": ("teal", (0, 160, 160)), "bottom-right": ("grey", (90, 90, 90))},
}
PRINT_TOLERANCE = 40.0  # sRGB distance (0..255 per channel); JPEG and filtering stay far below


def parse_size(text):
    """'64x96' -> (64, 96)."""
    w, h = text.lower().split("x")
    return int(w), int(h)


def base_color_image(material):
    """The image of an Image Texture node upstream of a Principled BSDF's Base
    Color input (both importers link it directly), or None."""
    if material is None or not material.use_nodes or material.node_tree is None:
        return None
    for node in material.node_tree.nodes:
        if node.type != "BSDF_PRINCIPLED":
            continue
        stack = [link.from_node for link in node.inputs["Base Color"].links]
        seen = set()
        while stack:
            upstream = stack.pop()
            if upstream.name in seen:
                continue
            seen.add(upstream.name)
            if upstream.type == "TEX_IMAGE" and upstream.image is not None:
                return upstream.image
            for socket in upstream.inputs:
                stack.extend(link.from_node for link in socket.links)
    return None


def check_slots_and_images(checks, obj, want_slots, expect_prints, where):
    """Material slot names in order; printed slots (the first two) have a
    Base Color image of expect_prints size, the others (and all of them when
    expect_prints is None) none. Returns {slot index: image}."""
    slots = [s.material.name if s.material else None for s in obj.material_slots]
    checks.record(f"{where}: material slots {want_slots}", slots == list(want_slots), f"Blender has {slots}")
    images = {i: base_color_image(s.material) for i, s in enumerate(obj.material_slots)}
    described = "; ".join(
        f"{slots[i]}: " + (f"image '{im.name}' {im.size[0]}x{im.size[1]}" if im else "no image")
        for i, im in images.items())
    if expect_prints:
        printed_ok = all(images.get(i) is not None and tuple(images[i].size) == tuple(expect_prints)
                         for i in (0, 1))
        rest_ok = all(im is None for i, im in images.items() if i > 1)
        checks.record(f"{where}: front and back take Base Color from a {expect_prints[0]}x{expect_prints[1]} "
                      "image, the rim from none", printed_ok and rest_ok, described)
    else:
        checks.record(f"{where}: no material has an image (plain paper)",
                      all(im is None for im in images.values()), described)
    return images


def evaluated_faces(obj):
    """The evaluated mesh in world space (Blender axes): per face its material
    index, centre, unit normal and mean UV (active UV map), as numpy arrays."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    try:
        n_v, n_p, n_l = len(mesh.vertices), len(mesh.polygons), len(mesh.loops)
        co = numpy.empty(n_v * 3)
        mesh.vertices.foreach_get("co", co)
        matrix = numpy.array(evaluated.matrix_world, dtype=numpy.float64)
        world = co.reshape(-1, 3) @ matrix[:3, :3].T + matrix[:3, 3]
        loop_vertex = numpy.empty(n_l, dtype=numpy.int64)
        mesh.loops.foreach_get("vertex_index", loop_vertex)
        uv = numpy.zeros(n_l * 2)
        if mesh.uv_layers.active is not None:
            mesh.uv_layers.active.data.foreach_get("uv", uv)
        uv = uv.reshape(-1, 2)
        start = numpy.empty(n_p, dtype=numpy.int64)
        total = numpy.empty(n_p, dtype=numpy.int64)
        material = numpy.empty(n_p, dtype=numpy.int64)
        mesh.polygons.foreach_get("loop_start", start)
        mesh.polygons.foreach_get("loop_total", total)
        mesh.polygons.foreach_get("material_index", material)
        centre = numpy.empty((n_p, 3))
        normal = numpy.empty((n_p, 3))
        uv_centre = numpy.empty((n_p, 2))
        for p in range(n_p):
            loops = range(start[p], start[p] + total[p])
            pts = world[loop_vertex[start[p]:start[p] + total[p]]]
            centre[p] = pts.mean(axis=0)
            # Newell's normal of the (possibly non-planar) polygon, in world space.
            nx = ny = nz = 0.0
            for i in range(len(pts)):
                a, b = pts[i], pts[(i + 1) % len(pts)]
                nx += (a[1] - b[1]) * (a[2] + b[2])
                ny += (a[2] - b[2]) * (a[0] + b[0])
                nz += (a[0] - b[0]) * (a[1] + b[1])
            length = math.sqrt(nx * nx + ny * ny + nz * nz) or 1.0
            normal[p] = (nx / length, ny / length, nz / length)
            uv_centre[p] = uv[list(loops)].mean(axis=0)
        return {"material": material, "centre": centre, "normal": normal, "uv": uv_centre}
    finally:
        evaluated.to_mesh_clear()


def check_print_from_above(checks, label, faces, slot, image, face):
    """Seen from above (Blender's Top view: X right, Y up the screen), the
    faces of material `slot` must face up (+Z) and show the `face` print the
    right way round: at each quadrant centre of the page on the screen, the
    image pixel under the nearest face's mean UV has that quadrant's colour."""
    mine = faces["material"] == slot
    up = mine & (faces["normal"][:, 2] > 0.999)
    checks.record(f"{label}: every '{face}' face faces up (+Z)", mine.any() and up.sum() == mine.sum(),
                  f"{int(up.sum())} of {int(mine.sum())} faces have normal z > 0.999")
    if not up.any() or image is None:
        return
    width, height = image.size
    pixels = numpy.empty(width * height * 4, dtype=numpy.float32)
    image.pixels.foreach_get(pixels)  # byte images: value / 255, row 0 at the bottom
    pixels = pixels.reshape(height, width, 4)
    centres, uvs = faces["centre"][up], faces["uv"][up]
    x0, y0 = centres[:, 0].min(), centres[:, 1].min()
    x1, y1 = centres[:, 0].max(), centres[:, 1].max()
    palette = [(f"{f} {name}", rgb) for f in ("front", "back") for name, rgb in PRINT_COLOURS[f].values()]
    results, ok = [], True
    for quadrant, fx, fy in (("top-left", 0.25, 0.75), ("top-right", 0.75, 0.75),
                             ("bottom-left", 0.25, 0.25), ("bottom-right", 0.75, 0.25)):
        target = numpy.array([x0 + fx * (x1 - x0), y0 + fy * (y1 - y0)])
        nearest = int(numpy.argmin(((centres[:, :2] - target) ** 2).sum(axis=1)))
        u, v = uvs[nearest]
        col = min(width - 1, max(0, int(u * width)))
        row = min(height - 1, max(0, int(v * height)))
        rgb = pixels[row, col, :3] * 255.0
        want_name, want_rgb = PRINT_COLOURS[face][quadrant]
        seen = min(palette, key=lambda entry: numpy.linalg.norm(rgb - numpy.array(entry[1])))[0]
        d = float(numpy.linalg.norm(rgb - numpy.array(want_rgb)))
        good = seen == f"{face} {want_name}" and d <= PRINT_TOLERANCE
        ok = ok and good
        results.append(f"{quadrant} uv ({u:.3f}, {v:.3f}) ({', '.join(str(int(round(c))) for c in rgb)}) = {seen}"
                       + ("" if good else f" (want {face} {want_name})"))
    checks.record(f"{label}: seen from above the {face} print reads the right way round", ok, "; ".join(results))


def obj_import_operator():
    """Blender 3.4's C++ OBJ importer (wm.obj_import) or, on older Blenders,
    the Python add-on's import_scene.obj. Both convert OBJ's Y-up to Z-up."""
    try:
        bpy.ops.wm.obj_import.get_rna_type()  # KeyError when it does not exist
        return "wm.obj_import", lambda path: bpy.ops.wm.obj_import(filepath=path)
    except (KeyError, AttributeError):
        return "import_scene.obj", lambda path: bpy.ops.import_scene.obj(filepath=path)


# --------------------------------------------------------------------------
# The checks
# --------------------------------------------------------------------------


def parse_args(argv):
    parser = argparse.ArgumentParser(
        prog="blender --background --factory-startup --python-exit-code 1 "
        "--python scripts/blender_check.py --",
        description="Check pagecurl's glTF and OBJ exports inside Blender.",
    )
    parser.add_argument("--glb", required=True, help="the exported .glb")
    parser.add_argument("--obj-dir", required=True, help="folder of the OBJ sequence")
    parser.add_argument("--obj-stem", default="page", help="OBJ file-name stem (default: page)")
    parser.add_argument(
        "--frames-to-check",
        default=None,
        help="comma-separated 0-based frame indices (default: first,middle,last)",
    )
    parser.add_argument("--tolerance", type=float, default=1e-4, help="metres (default: 1e-4)")
    parser.add_argument("--expect-prints", type=parse_size, default=None, metavar="WxH",
                        help="printed with fixtures/front.png and back.jpg of W x H pixels")
    return parser.parse_args(argv)


def run(args, checks):
    # ---- What the files say, read without Blender --------------------------
    doc = read_gltf_json(args.glb)
    meshes = doc.get("meshes", [])
    target_names = (meshes[0].get("extras") or {}).get("targetNames") if meshes else None
    obj_files, sidecar = obj_sequence(args.obj_dir, args.obj_stem)
    say(f"glb: {args.glb}")
    say(f"OBJ sequence: {len(obj_files)} files {args.obj_stem}_*.obj in {args.obj_dir}")
    if not obj_files:
        checks.record("OBJ sequence found", False, f"no {args.obj_stem}_*.obj in {args.obj_dir}")
        return
    if target_names:
        frame_count = len(target_names)
        say(f"glb mesh.extras.targetNames: {frame_count} names")
    else:
        frame_count = len(obj_files)
        say(f"glb has no mesh.extras.targetNames; taking {frame_count} frames from the OBJ sequence")
    checks.record(
        "glb frames == OBJ files",
        frame_count == len(obj_files),
        f"{frame_count} vs {len(obj_files)}",
    )
    fps, fps_source = gltf_fps(doc, sidecar, frame_count)
    say(f"fps {fps:g} (from {fps_source})")

    if args.frames_to_check:
        frames = [int(s) for s in args.frames_to_check.split(",") if s.strip()]
    else:
        frames = [0, (frame_count - 1) // 2, frame_count - 1]
    # A frame can only be compared when both the glb and the OBJ sequence
    # have it; report the others as failures but still check the rest.
    available = min(frame_count, len(obj_files))
    wanted = sorted(set(frames))
    frames = [k for k in wanted if 0 <= k < available]
    if len(frames) != len(wanted) or not frames:
        checks.record("frames to check exist in both exports", False,
                      f"{[k for k in wanted if k not in frames]} not in 0..{available - 1}")

    # ---- Clean scene and frame rate ----------------------------------------
    # --factory-startup still loads the default Cube, Camera and Light; start
    # from an empty scene so "exactly one mesh" means the glb's mesh.
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    # The glTF importer puts a key at glTF time t on Blender frame
    # t * scene.render.fps (frame 0 for t = 0, no +1 shift; fps_base is
    # ignored). render.fps is an integer, so match it to the file when the
    # file's rate is a whole number: keys then land on whole frames. For any
    # other rate keep Blender's 24 and evaluate on subframes.
    if fps == round(fps) and 1 <= fps <= 32767:
        scene.render.fps = int(round(fps))
    scene.render.fps_base = 1.0
    scene_fps = scene.render.fps
    say(f"scene.render.fps = {scene_fps} during import")

    def blender_frame_of(k):
        return (k / fps) * scene_fps

    # ---- 1. glTF import ----------------------------------------------------
    started = time.time()
    new_objects = import_new_objects(lambda: bpy.ops.import_scene.gltf(filepath=args.glb))
    say(f"glTF import took {time.time() - started:.2f} s; new objects: "
        + ", ".join(f"{o.name} ({o.type})" for o in new_objects))
    mesh_objects = [o for o in new_objects if o.type == "MESH"]
    if not checks.record("exactly one mesh object", len(mesh_objects) == 1, f"{len(mesh_objects)} found"):
        return
    obj = mesh_objects[0]
    say(f"mesh '{obj.name}': {len(obj.data.vertices)} vertices, {len(obj.data.polygons)} faces")

    # One primitive per part of the page, sharing one POSITION accessor:
    # Blender merges them into one mesh with one material slot per primitive.
    primitives = meshes[0].get("primitives", []) if meshes else []
    position_count = doc["accessors"][primitives[0]["attributes"]["POSITION"]]["count"] if primitives else -1
    checks.record("Blender mesh has every vertex of the glb (POSITION count)",
                  len(obj.data.vertices) == position_count,
                  f"{len(obj.data.vertices)} vs {position_count} in the glb")
    material_names = [doc["materials"][p["material"]]["name"] for p in primitives]
    extras = (meshes[0].get("extras") or {}).get("pagecurl") or {}
    thickness = float((extras.get("page") or {}).get("thickness", 0.0))
    want_slots = ["paper front", "paper back"] + (["paper rim"] if thickness > 0 else [])
    checks.record("glb primitives' materials are the parts of the page", material_names == want_slots,
                  f"{material_names} (extras thickness {thickness:g} m)")
    images = check_slots_and_images(checks, obj, material_names, args.expect_prints, "glb")
    counts = numpy.bincount([p.material_index for p in obj.data.polygons], minlength=len(primitives))
    want_counts = [doc["accessors"][p["indices"]]["count"] // 3 for p in primitives]
    checks.record("each slot is on as many faces as its primitive has triangles",
                  list(counts) == want_counts, f"Blender {list(counts)} vs glb {want_counts}")

    shape_keys = obj.data.shape_keys
    if not checks.record("mesh has shape keys", shape_keys is not None):
        return
    blocks = list(shape_keys.key_blocks)
    basis, morphs = blocks[0], blocks[1:]
    say(f"shape keys: basis '{basis.name}' + {len(morphs)} ({morphs[0].name if morphs else '-'} ... "
        f"{morphs[-1].name if morphs else '-'})")
    checks.record("non-basis shape keys == frames", len(morphs) == frame_count,
                  f"{len(morphs)} vs {frame_count}")
    if target_names:
        names = [b.name for b in morphs]
        mismatched = [(a, b) for a, b in zip(names, target_names) if a != b]
        checks.record("shape key names == targetNames",
                      names == list(target_names),
                      "" if names == list(target_names) else f"first mismatches {mismatched[:3]}")

    anim = shape_keys.animation_data
    action = anim.action if anim else None
    if not checks.record("action on the shape keys", action is not None,
                         action.name if action else "none"):
        return
    animated = {}
    for fcurve in action.fcurves:
        match = re.fullmatch(r'key_blocks\["(.*)"\]\.value', fcurve.data_path)
        if match:
            animated[match.group(1)] = fcurve
    missing = [b.name for b in morphs if b.name not in animated]
    checks.record("every shape key value has an fcurve", morphs and not missing,
                  f"{len(animated)} fcurves on key_blocks[...].value"
                  + (f"; missing {missing[:3]}" if missing else ""))
    if missing:
        return

    # Where did the importer put frame k? The key where morph k's weight is 1.
    step = False
    worst_offset = 0.0
    for k, block in enumerate(morphs):
        points = animated[block.name].keyframe_points
        peaks = [p for p in points if abs(p.co[1] - 1.0) < 1e-6]
        if len(peaks) != 1:
            checks.record(f"one weight-1 key for {block.name}", False, f"{len(peaks)} found")
            return
        worst_offset = max(worst_offset, abs(peaks[0].co[0] - blender_frame_of(k)))
        step = step or peaks[0].interpolation == "CONSTANT"
    first_points = animated[morphs[0].name].keyframe_points
    say(f"fcurve keys: {len(first_points)} per shape key, interpolation "
        f"{first_points[0].interpolation}; glTF time k/{fps:g} s -> Blender frame "
        f"k*{scene_fps}/{fps:g} (last frame {blender_frame_of(frame_count - 1):g})")
    checks.record("key of frame k sits at Blender frame k/fps*scene_fps",
                  worst_offset < 1e-3, f"worst offset {worst_offset:.2e} frames")

    # ---- 2. evaluated glTF mesh vs the OBJ frames ---------------------------
    # STEP keys become CONSTANT fcurves, which switch exactly at the key (in
    # Blender 3.4, 14.999 still shows the previous value). Keys are float32
    # (time * fps), so a key meant for frame 2.4024 may sit a rounding error
    # after the time we compute. For STEP only, evaluate a hair past the key:
    # far less than a frame's spacing, so it still shows the same frame.
    nudge = min(1e-3, 0.01 * scene_fps / fps) if step else 0.0

    def glb_positions_at(k):
        set_scene_time(scene, blender_frame_of(k) + nudge)
        return blender_to_gltf(evaluated_world_positions(obj))

    rest_obj = read_obj_positions(obj_files[0])
    rest_glb = glb_positions_at(0)
    say(f"vertices: Blender mesh {len(rest_glb)}, OBJ file {len(rest_obj)} (v lines)")
    mapping = None  # None: compare by index; else Blender vertex i <-> OBJ vertex mapping[i]
    if len(rest_glb) == len(rest_obj):
        rest_diff = numpy.abs(rest_glb - rest_obj).max() if len(rest_obj) else 0.0
        if rest_diff > args.tolerance:
            say(f"same vertex count but rest pose differs by {rest_diff:.3e} m by index; "
                "trying a nearest-neighbour vertex mapping in case Blender reordered them")
            mapping = "nearest"
        else:
            say("same vertex count: comparing by index")
    else:
        say("vertex counts differ (importer merged or dropped vertices): "
            "matching by nearest neighbour on the rest pose (frame 0)")
        mapping = "nearest"
    if mapping == "nearest":
        mapping, there = nearest_map(rest_glb, rest_obj)
        _, back = nearest_map(rest_obj, rest_glb)  # every OBJ vertex must be covered too
        worst = max(there.max(), back.max())
        if worst > args.tolerance and len(rest_glb) == len(rest_obj):
            # No reordering explains the difference either: the meshes really
            # differ, so report the frames by index as first intended.
            say(f"nearest-neighbour mapping does not fit either (worst {worst:.3e} m); "
                "comparing by index")
            mapping = None
        else:
            checks.record("rest-pose nearest-neighbour mapping (both ways)",
                          worst <= args.tolerance, f"worst {worst:.3e} m")

    for k in frames:
        path = obj_files[k]
        expected = read_obj_positions(path)
        actual = glb_positions_at(k)
        if mapping is None:
            if len(expected) != len(actual):
                checks.record(f"frame {k} vertex count", False,
                              f"Blender {len(actual)} vs {os.path.basename(path)} {len(expected)}")
                continue
            diff = numpy.abs(actual - expected).max()
        else:
            if len(expected) != len(rest_obj):
                checks.record(f"frame {k} vertex count", False,
                              f"{os.path.basename(path)} has {len(expected)}, frame 1 has {len(rest_obj)}")
                continue
            diff = numpy.abs(actual - expected[mapping]).max()
        checks.record(
            f"frame {k} (glTF t={k / fps:.6g} s, Blender frame {blender_frame_of(k):.6g}) "
            f"vs {os.path.basename(path)}",
            diff <= args.tolerance,
            f"max |diff| {diff:.3e} m (tolerance {args.tolerance:g})",
        )

    # ---- 3. the prints, seen from above ---------------------------------------
    if args.expect_prints:
        reverse = bool(extras.get("reverse", False))
        first_face, last_face = ("back", "front") if reverse else ("front", "back")
        slot_of = {"front": 0, "back": 1}
        for label, k, face in (("first frame", 0, first_face), ("last frame", frame_count - 1, last_face)):
            set_scene_time(scene, blender_frame_of(k) + nudge)
            check_print_from_above(checks, f"glb {label}", evaluated_faces(obj), slot_of[face],
                                   images.get(slot_of[face]), face)

    # ---- 4. OBJ import -------------------------------------------------------
    op_name, import_obj = obj_import_operator()
    to_import = sorted(set(frames) | {0, (len(obj_files) - 1) // 2, len(obj_files) - 1})
    counts = {}
    for k in to_import:
        path = obj_files[k]
        started = time.time()
        objs = import_new_objects(lambda: import_obj(path))
        meshes_in = [o for o in objs if o.type == "MESH"]
        count = sum(len(o.data.vertices) for o in meshes_in)
        counts[k] = count
        say(f"{op_name} {os.path.basename(path)}: {len(meshes_in)} mesh object(s), "
            f"{count} vertices, {sum(len(o.data.polygons) for o in meshes_in)} faces "
            f"({time.time() - started:.2f} s)")
        if not meshes_in:
            checks.record(f"{os.path.basename(path)} imports a mesh", False)
        elif k == to_import[0]:
            # The same parts as material groups (names with '_'), and the
            # prints through map_Kd; checked on the first file only, because
            # later imports reuse or suffix the materials already loaded.
            check_slots_and_images(checks, meshes_in[0], [m.replace(" ", "_") for m in material_names],
                                   args.expect_prints, os.path.basename(path))
        # Leave the scene as it was for the next file.
        for o in objs:
            bpy.data.objects.remove(o, do_unlink=True)
    distinct = sorted(set(counts.values()))
    checks.record(f"imported OBJ frames {[k + 1 for k in to_import]} share one vertex count",
                  len(distinct) == 1 and distinct[0] > 0,
                  ", ".join(str(c) for c in distinct) + " vertices")


def main():
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    try:
        args = parse_args(argv)
    except SystemExit as stop:  # --help (0) or a usage error (argparse's 2)
        return 0 if stop.code in (0, None) else 1
    checks = Checks()
    started = time.time()
    try:
        run(args, checks)
    except Exception:  # any crash is a failure, with its traceback shown
        traceback.print_exc()
        checks.record("script ran to the end", False, "exception above")
    failures = checks.failures
    say()
    if not checks.results:
        failures = [("no checks ran", False, "")]
    if failures:
        say(f"FAIL: {len(failures)} of {len(checks.results)} checks failed "
            f"({time.time() - started:.1f} s):")
        for name, _, detail in failures:
            say(f"  - {name}" + (f": {detail}" if detail else ""))
        return 1
    say(f"PASS: all {len(checks.results)} checks passed ({time.time() - started:.1f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
