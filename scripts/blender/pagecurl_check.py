"""What the Blender checks (scripts/blender_check.py, scripts/blender_cache_check.py and
scripts/blender_render_check.py) share: the list of checks and its summary, reading
pagecurl's OBJ sequences without Blender, evaluated meshes, material slots and prints, and
the prints seen from above.

The checks run as `blender --python scripts/NAME.py`, which puts no folder on sys.path:
each puts this folder and scripts/ there (for pagecurl_blender, whose import also gives
Blender 3.4's glTF add-on back the `numpy.bool` that NumPy 1.24 removed) before importing
this module.
"""

import json
import math
import os
import re
import sys
import time
import traceback

# For the checks too; the import also brings the numpy.bool shim.
from pagecurl_blender import import_new_objects, read_gltf_json  # noqa: F401

import bpy
import numpy

TAG = "[pagecurl_check]"  # each check's main() names its own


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


def exact_faces(meta, k):
    """The two faces' grid vertices (front grid, then back grid: the first
    2 (cols + 1) (rows + 1) vertices of every export, in glTF/OBJ axes) of the
    exact turn at key or frame k of `meta` (mesh.extras.pagecurl or an OBJ
    sidecar), computed here from its curl parameters in float64 with the cone
    curl of Hong, Card and Chen (README "Curl parameters in the files"),
    independently of pagecurl's own code: the mid-surface lifted by half the
    thickness and rotated about the binding at that height, each face half
    the thickness along its normal, mirrored for right to left, placed flat
    or upright."""
    page, frames = meta["page"], meta["frames"]
    width, height, half = float(page["width"]), float(page["height"]), 0.5 * float(page.get("thickness", 0.0))
    cols, rows = int(page["cols"]), int(page["rows"])
    theta, apex, rho = (float(frames[name][k]) for name in ("theta", "apex_y", "rotation"))
    j, i = numpy.meshgrid(numpy.arange(rows + 1), numpy.arange(cols + 1), indexing="ij")
    x, y = (width * i / cols).ravel(), (height * j / rows).ravel()
    if theta == math.pi / 2 or apex == -math.inf:
        point = numpy.stack([x, y, numpy.zeros_like(x)], axis=1)
        normal = numpy.tile([0.0, 0.0, 1.0], (len(x), 1))
    else:
        st, ct = math.sin(theta), math.cos(theta)
        radius = numpy.hypot(x, y - apex)
        beta = numpy.arctan2(x, y - apex) / st
        r, bend = radius * st, 1.0 - numpy.cos(beta)
        point = numpy.stack([r * numpy.sin(beta), radius + apex - r * bend * st, r * bend * ct], axis=1)
        normal = numpy.stack([-ct * numpy.sin(beta), st * ct * bend, 1.0 - ct * ct * bend], axis=1)
    sr, cr = math.sin(rho), math.cos(rho)

    def rotate(v):
        return numpy.stack([v[:, 0] * cr - v[:, 2] * sr, v[:, 1], v[:, 0] * sr + v[:, 2] * cr], axis=1)

    mid, normal = rotate(point) + [0.0, 0.0, half], rotate(normal)
    faces = numpy.concatenate([mid + half * normal, mid - half * normal])
    if meta.get("direction", "ltr") == "rtl":
        faces[:, 0] = -faces[:, 0]
    if meta.get("orientation", "flat") == "flat":
        faces = numpy.stack([faces[:, 0], faces[:, 2], -faces[:, 1]], axis=1)
    return faces


# --------------------------------------------------------------------------
# Blender
# --------------------------------------------------------------------------


def blender_to_gltf(points):
    """Blender's glTF importer maps glTF (x, y, z) to Blender (x, -z, y);
    undo that: Blender (x, y, z) -> glTF (x, z, -y)."""
    return numpy.stack([points[:, 0], points[:, 2], -points[:, 1]], axis=1)


def evaluated_positions(obj):
    """Vertex positions after shape keys, modifiers and animation, as (n, 3) Blender
    coordinates: (mesh-local, world). Reads the depsgraph's evaluated copy, not obj.data."""
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = obj.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    try:
        flat = numpy.empty(len(mesh.vertices) * 3, dtype=numpy.float64)
        mesh.vertices.foreach_get("co", flat)
        local = flat.reshape(-1, 3)
        matrix = numpy.array(evaluated.matrix_world, dtype=numpy.float64)
        return local, local @ matrix[:3, :3].T + matrix[:3, 3]
    finally:
        evaluated.to_mesh_clear()


def obj_import_operator():
    """Blender 3.4's C++ OBJ importer (wm.obj_import) or, on older Blenders,
    the Python add-on's import_scene.obj. Both convert OBJ's Y-up to Z-up."""
    try:
        bpy.ops.wm.obj_import.get_rna_type()  # KeyError when it does not exist
        return "wm.obj_import", lambda path: bpy.ops.wm.obj_import(filepath=path)
    except (KeyError, AttributeError):
        return "import_scene.obj", lambda path: bpy.ops.import_scene.obj(filepath=path)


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


def check_prints_at_ends(checks, label, obj, images, reverse, last, show_frame):
    """check_print_from_above at the turn's first frame (0) and its last: the front faces
    up at the first and the back at the last, the other way round when reverse.
    show_frame(k) shows frame k; material slots 0 and 1 are the front and the back."""
    first_face, last_face = ("back", "front") if reverse else ("front", "back")
    slot_of = {"front": 0, "back": 1}
    for which, k, face in (("first frame", 0, first_face), ("last frame", last, last_face)):
        show_frame(k)
        check_print_from_above(checks, f"{label} {which}", evaluated_faces(obj), slot_of[face],
                               images.get(slot_of[face]), face)


# --------------------------------------------------------------------------
# The command line
# --------------------------------------------------------------------------


def add_sequence_options(parser):
    """--obj-dir, --obj-stem, --frames-to-check, --tolerance and --expect-prints: the OBJ
    sequence a check compares Blender with, and what the export was printed with."""
    parser.add_argument("--obj-dir", required=True, help="folder of the OBJ sequence (same export options)")
    parser.add_argument("--obj-stem", default="page", help="OBJ file-name stem (default: page)")
    parser.add_argument("--frames-to-check", default=None,
                        help="comma-separated 0-based frame indices (default: first,middle,last)")
    parser.add_argument("--tolerance", type=float, default=1e-4, help="metres (default: 1e-4)")
    parser.add_argument("--expect-prints", type=parse_size, default=None, metavar="WxH",
                        help="printed with fixtures/front.png and back.jpg of W x H pixels")


def main(tag, parse_args, run):
    """Runs a check: parse_args(the arguments after the lone `--`), then run(args, checks),
    every line prefixed with tag, and a summary. Returns the exit status: 0 when every check
    passed (or for --help), 1 when any failed, the script crashed, no check ran or the
    arguments were wrong (argparse has said why). `-- --jobs FILE` runs the jobs FILE lists
    instead, in this one launch (run_jobs)."""
    argv = sys.argv[sys.argv.index("--") + 1 :] if "--" in sys.argv else []
    if argv[:1] == ["--jobs"]:
        if len(argv) != 2:
            print(f"{tag} usage: -- --jobs FILE (and nothing else)", flush=True)
            return 1
        return run_jobs(argv[1])
    return run_one(tag, parse_args, run, argv)[0]


def run_one(tag, parse_args, run, argv):
    """One check on its arguments: (exit status, Checks)."""
    global TAG
    TAG = tag
    checks = Checks()
    try:
        args = parse_args(argv)
    except SystemExit as stop:  # --help (0) or a usage error (argparse's 2)
        return (0 if stop.code in (0, None) else 1), checks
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
        return 1, checks
    say(f"PASS: all {len(checks.results)} checks passed ({time.time() - started:.1f} s)")
    return 0, checks


# The checks a jobs file can name: module (scripts/ or scripts/blender/) and the tag of its lines.
CHECKS = {"blender_check": "[blender_check]", "blender_cache_check": "[blender_cache_check]",
          "blender_render_check": "[blender_render_check]", "book_check": "[book_check]"}


def run_jobs(path):
    """Run every job of the jobs file `path` in this launch, each in Blender's factory startup
    scene (as a launch with --factory-startup starts), one after the other. A line is a job:

        CHECK ARGS...                          the check must pass
        expect-fail PATTERN CHECK ARGS...      the check must fail, with a line FAIL ... that
                                               PATTERN (a Python regular expression) matches

    CHECK is blender_check, blender_cache_check, blender_render_check or book_check, ARGS what
    its own launch takes after `--`; words are split as a shell splits them (quotes), and
    blank lines and lines starting with # are skipped. Every job's lines carry its check's
    tag; each job ends with `[jobs] ok` or `[jobs] FAIL` and the last line sums them up.
    Returns 0 when every job did what its line expects, else 1."""
    import importlib
    import shlex

    with open(path, "r", encoding="utf-8") as f:
        lines = [(n, line.strip()) for n, line in enumerate(f, 1)]
    jobs = [(n, shlex.split(line)) for n, line in lines if line and not line.startswith("#")]
    started, bad = time.time(), []

    def report(ok, message):
        print(f"[jobs] {'ok  ' if ok else 'FAIL'} {message}", flush=True)
        return ok

    for number, (line, words) in enumerate(jobs, 1):
        pattern = None
        if words[:1] == ["expect-fail"]:
            if len(words) < 3:
                report(False, f"{path}:{line}: expect-fail takes a pattern and a check")
                bad.append(line)
                continue
            pattern, words = words[1], words[2:]
        check, argv = words[0], words[1:]
        if check not in CHECKS:
            report(False, f"{path}:{line}: no check {check!r} (one of {', '.join(CHECKS)})")
            bad.append(line)
            continue
        print(f"[jobs] job {number}/{len(jobs)} ({path}:{line}): {' '.join(words)}", flush=True)
        bpy.ops.wm.read_factory_settings()
        module = importlib.import_module(check)
        began = time.time()
        status, checks = run_one(CHECKS[check], module.parse_args, module.run, argv)
        took = f"{time.time() - began:.1f} s"
        if pattern is None:
            ok = report(status == 0, f"job {number} {check}: {'passed' if status == 0 else 'failed'} ({took})")
        else:
            failed = [f"FAIL {name}" + (f": {detail}" if detail else "") for name, _, detail in checks.failures]
            meant = [f for f in failed if re.search(pattern, f)]
            if status == 0:
                ok = report(False, f"job {number} {check}: expected to fail with /{pattern}/, but it passed ({took})")
            elif not meant:
                ok = report(False, f"job {number} {check}: failed, but not with /{pattern}/ ({took})")
            else:
                ok = report(True, f"job {number} {check}: failed as it should, {meant[0][:160]} ({took})")
        if not ok:
            bad.append(line)
    total = f"{time.time() - started:.1f} s"
    if bad:
        print(f"[jobs] FAIL: {len(bad)} of {len(jobs)} jobs did not do what {path} expects, at lines "
              f"{', '.join(str(n) for n in bad)} ({total})", flush=True)
        return 1
    print(f"[jobs] PASS: all {len(jobs)} jobs of {path} did what it expects ({total})", flush=True)
    return 0
