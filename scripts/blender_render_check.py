"""Render a pagecurl turn in Blender with its default settings and check the pixels.

    blender --background --factory-startup --python-exit-code 1 \\
        --python scripts/blender_render_check.py -- FILE \\
        [--expect-prints] [--reference-dir DIR] [--fps F] \\
        [--engines cycles,eevee,workbench] [--out DIR] [--size 240x200] [--samples 8]

FILE is any export scripts/pagecurl_blender.py opens (.glb, .gltf, an OBJ
sequence's frame or sidecar, a .pc2 or .mdd), and it is opened with that
script, as a user would. Everything after the lone `--` belongs to this
script. Exit status 0 when every check passes, 1 when any fails.

The scene is Blender's factory startup scene with its Cube deleted: its
Camera (made orthographic and put straight above or below the book), its
Light (a 1000 W point light above the book, mirrored below it for the view
from below, which the light above leaves in the dark) and its world. Each
engine keeps its defaults but for:
  - Cycles: --samples samples and no denoising (Debian's Blender is built
    without OpenImageDenoise and refuses to render with it);
  - Eevee: --samples render samples;
  - Workbench: colour "Texture", the Solid view's choice for seeing prints
    (its default, "Material", shows each material's flat viewport colour);
  - every engine: a transparent film, so the alpha channel tells the page
    from the background (the page's own pixels do not change).
Back-face culling stays as each engine has it (off in Cycles and Workbench,
as the importers set it per material in Eevee).

What it checks, for each engine, at the first, middle and last frame, seen
from above (Blender's Top view: X to the right, Y up the image) and from
below (the camera under the book looking up, Y up the image, so X runs to
the left):
  1. The scene: frames 1 .. N at the file's rate, or for a glTF file of
     placed keys (no rate of its own) at 30 fps, pagecurl_blender.py's
     choice (and with --fps, that rate is the one given); smooth faces whose
     normals follow the animated shape (not the flat base page's); with
     --reference-dir (the OBJ sequence of the same export options) the mesh
     at Blender frame 1 + k is OBJ frame k + 1, for the first, second, middle
     and last frame: within 1e-6 m, and for a glTF file within its own
     playback position error (extras.pagecurl.playback) more, since its
     frames fall between its keys.
  2. The page is drawn where its geometry is (the alpha channel's bounding
     box against the evaluated mesh's, projected: within 2 pixels).
  3. Not black: the page's mean brightness (Rec. 709 luma of the sRGB
     pixels, 0..255) is at least 40 at the first and last frame and at
     least 15 at mid-turn (the page then stands edge-on to the light).
  4. At the first and last frame, the side facing the camera reads the right
     way round, with no stray pixels of the other side (z-fighting, rays
     hitting the other sheet): in the middle of each quadrant of the page on
     the screen, at least 90% of the pixels have the hue of that quadrant of
     fixtures/front.png or fixtures/back.jpg (--expect-prints), or are plain
     paper (no prints), and are not dark. Seen from above the side facing up
     shows (the front at the start, the back at the end; the other way round
     for --reverse exports), from below the side facing down.
The renders are written to --out as ENGINE-VIEW-FRAME.png.

Options:
  --expect-prints        the export was printed with --front fixtures/front.png
                         --back fixtures/back.jpg
  --reference-dir DIR    folder of the OBJ sequence (STEM_0001.obj ...) of the same
                         options; --reference-stem STEM (default: page)
  --fps F                the rate the export's frames were made at (its OBJ sequence's)
  --plain                open a glTF file the way Blender does without pagecurl_blender.py
                         (its importer's defaults, the scene's 24 fps and frames 1 .. 250):
                         the checks of step 1 then fail, as they should
  --engines LIST         comma-separated cycles, eevee, workbench (default: all three),
                         or none (only the scene and --reference-dir checks)
  --out DIR              where the PNGs go (default: a folder in the system's temp)
  --size WxH             render size in pixels (default: 240x200)
  --samples N            Cycles and Eevee samples (default: 8)
"""

import argparse
import math
import os
import sys
import tempfile
import time

sys.dont_write_bytecode = True  # no __pycache__ left in the checkout
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(HERE, "blender"), HERE]
import pagecurl_check as pc  # noqa: E402  (what the Blender checks share; the numpy.bool shim)
import pagecurl_blender  # noqa: E402  (how a user opens the file)

import bpy  # noqa: E402
import numpy  # noqa: E402
from bpy_extras.object_utils import world_to_camera_view  # noqa: E402

say = pc.say

ENGINES = {"cycles": "CYCLES", "eevee": "BLENDER_EEVEE", "workbench": "BLENDER_WORKBENCH"}
FLAT_MIN_LUMA = 40.0  # first and last frame, lit from the camera's side
MID_MIN_LUMA = 15.0  # mid-turn, the page stands edge-on to the light
PIXEL_MIN_LUMA = 25.0  # a pixel darker than this counts as black, whatever its hue
MIN_SHARE = 0.90  # of a quadrant's middle pixels that must show the right colour
NEUTRAL = 0.2  # saturation (max - min) / max below which a pixel has no hue


def parse_args(argv):
    parser = argparse.ArgumentParser(
        prog="blender --background --factory-startup --python-exit-code 1 "
        "--python scripts/blender_render_check.py --",
        description="Render a pagecurl turn in Cycles, Eevee and Workbench and check the pixels.")
    parser.add_argument("file", help="the export (.glb, .gltf, OBJ frame or sidecar, .pc2, .mdd)")
    parser.add_argument("--expect-prints", action="store_true",
                        help="printed with fixtures/front.png and fixtures/back.jpg")
    parser.add_argument("--reference-dir", help="the OBJ sequence of the same export options")
    parser.add_argument("--reference-stem", default="page")
    parser.add_argument("--fps", type=float, help="the export's rate")
    parser.add_argument("--plain", action="store_true",
                        help="open a glTF file with Blender's importer and its defaults instead")
    parser.add_argument("--engines", default="cycles,eevee,workbench")
    parser.add_argument("--out", help="folder for the renders")
    parser.add_argument("--size", type=pc.parse_size, default=(240, 200), metavar="WxH")
    parser.add_argument("--samples", type=int, default=8)
    args = parser.parse_args(argv)
    names = [] if args.engines == "none" else [e.strip() for e in args.engines.split(",") if e.strip()]
    unknown = [e for e in names if e not in ENGINES]
    if unknown:
        parser.error(f"--engines: unknown {unknown}; pick from {', '.join(ENGINES)} or none")
    args.engines = names
    return args


# --------------------------------------------------------------------------
# Pixels
# --------------------------------------------------------------------------


def hue_of(rgb):
    """Hue in degrees (0..360) of sRGB triples (..., 3), and their saturation."""
    rgb = numpy.asarray(rgb, dtype=numpy.float64)
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    high, low = rgb.max(axis=-1), rgb.min(axis=-1)
    span = numpy.where(high > low, high - low, 1.0)
    hue = numpy.where(high == r, (g - b) / span % 6.0,
                      numpy.where(high == g, (b - r) / span + 2.0, (r - g) / span + 4.0)) * 60.0
    return hue, numpy.where(high > 0, (high - low) / numpy.where(high > 0, high, 1.0), 0.0)


def luma(rgb):
    return rgb[..., 0] * 0.2126 + rgb[..., 1] * 0.7152 + rgb[..., 2] * 0.0722


# The colours a pixel can be named: the eight quadrants of the two prints by
# hue (lighting, Filmic and Workbench's shading change brightness and
# saturation, not hue), grey, and paper for unprinted pages (both neutral).
PALETTE = [(f"{face} {name}", rgb) for face in ("front", "back")
           for name, rgb in pc.PRINT_COLOURS[face].values()]
HUED = [(name, float(hue_of(rgb)[0])) for name, rgb in PALETTE if hue_of(rgb)[1] >= NEUTRAL]


def name_pixels(rgb):
    """One name per pixel: 'dark', 'neutral' (grey, paper, a white glyph) or
    the print colour of the nearest hue."""
    hue, saturation = hue_of(rgb)
    names = numpy.array([n for n, _ in HUED] + ["neutral", "dark"], dtype=object)
    distance = numpy.stack([numpy.abs((hue - h + 180.0) % 360.0 - 180.0) for _, h in HUED], axis=-1)
    index = numpy.argmin(distance, axis=-1)
    index = numpy.where(saturation < NEUTRAL, len(HUED), index)
    index = numpy.where(luma(rgb) < PIXEL_MIN_LUMA, len(HUED) + 1, index)
    return names[index]


def read_png(path):
    """(height, width, 4) array of 0..255 values, row 0 at the top."""
    image = bpy.data.images.load(path, check_existing=False)
    try:
        width, height = image.size
        pixels = numpy.empty(width * height * 4, dtype=numpy.float32)
        image.pixels.foreach_get(pixels)  # byte images: value / 255, row 0 at the bottom
        return pixels.reshape(height, width, 4)[::-1] * 255.0
    finally:
        bpy.data.images.remove(image)


# --------------------------------------------------------------------------
# The scene
# --------------------------------------------------------------------------


def place_camera(scene, camera, light, light_above, view, box, size):
    """An orthographic camera straight above (or below) the middle of box,
    seeing all of it; the light above the book, or its mirror image below."""
    (x0, y0, _), (x1, y1, _) = box
    width, height = size
    camera.data.type = "ORTHO"
    camera.data.ortho_scale = 1.15 * max(x1 - x0, (y1 - y0) * width / height)
    centre = ((x0 + x1) / 2, (y0 + y1) / 2)
    lx, ly, lz = light_above
    if view == "above":
        camera.location = (centre[0], centre[1], 1.0)
        camera.rotation_euler = (0.0, 0.0, 0.0)  # looks down -Z, Y up the image
        light.location = (lx, ly, lz)
    else:
        camera.location = (centre[0], centre[1], -1.0)
        camera.rotation_euler = (math.pi, 0.0, math.pi)  # looks up +Z, Y up the image, X to the left
        light.location = (lx, ly, -lz)
    scene.camera = camera


def screen_box(scene, camera, points, size):
    """Pixel bounding box (left, top, right, bottom) of world points."""
    width, height = size
    from mathutils import Vector
    xs, ys = [], []
    for p in points:
        v = world_to_camera_view(scene, camera, Vector(p))
        xs.append(v.x * width)
        ys.append((1.0 - v.y) * height)
    return min(xs), min(ys), max(xs), max(ys)


def set_engine(scene, engine, samples):
    # Blender 4.2 to 4.5 name Eevee BLENDER_EEVEE_NEXT; 3.4 and 5 BLENDER_EEVEE.
    known = {item.identifier for item in scene.render.bl_rna.properties["engine"].enum_items}
    name = ENGINES[engine]
    scene.render.engine = name if name in known or name + "_NEXT" not in known else name + "_NEXT"
    if engine == "cycles":
        scene.cycles.samples = samples
        scene.cycles.use_denoising = False
    elif engine == "eevee":
        scene.eevee.taa_render_samples = samples
    else:
        scene.display.shading.color_type = "TEXTURE"


# --------------------------------------------------------------------------
# The checks
# --------------------------------------------------------------------------


def check_scene(checks, scene, turn, args, obj):
    start, end = scene.frame_start, scene.frame_end
    rate = scene.render.fps / scene.render.fps_base
    checks.record("scene range is the turn's frames from frame 1", (start, end) == (1, turn.frames),
                  f"frames {start} .. {end}, {turn.frames} at the turn's rate")
    if turn.fps:
        checks.record("scene rate is the file's", abs(rate - turn.fps) <= 1e-6 * turn.fps,
                      f"{scene.render.fps}/{scene.render.fps_base:.9g} = {rate:.9g} fps, file {turn.fps:g}")
    elif turn.kind == "gltf":
        # Placed keys: the file has no rate; pagecurl_blender.py takes pagecurl's own.
        default = pagecurl_blender.DEFAULT_FPS
        checks.record(f"scene rate is {default:g} fps (the file's keys are placed, it has no rate)",
                      abs(rate - default) <= 1e-9, f"{rate:.9g} fps")
    else:
        checks.record("the file gives its rate", False, "no fps in the file or its sidecar")
    if args.fps is not None:
        checks.record("the scene's rate is the export's", abs(rate - args.fps) <= 1e-6 * args.fps,
                      f"{rate:.9g} fps vs --fps {args.fps:g}")
    mesh = obj.data
    smooth = sum(p.use_smooth for p in mesh.polygons)
    checks.record("faces are smooth, their normals follow the animated shape",
                  smooth == len(mesh.polygons) and not mesh.has_custom_normals,
                  f"{smooth} of {len(mesh.polygons)} faces smooth, "
                  f"{'custom normals (kept from the flat base page)' if mesh.has_custom_normals else 'no custom normals'}")
    if not args.reference_dir:
        return
    files, _ = pc.obj_sequence(args.reference_dir, args.reference_stem)
    checks.record("reference OBJ sequence has the turn's frames", len(files) == turn.frames,
                  f"{len(files)} files, {turn.frames} frames")
    # A glTF file's frames between its keys are what its playback shows there: within the
    # file's own playback position error of the exact turn (the OBJ frame).
    tolerance = 1e-6
    playback = turn.meta.get("playback") or {}
    if turn.kind == "gltf" and "position" in playback:
        tolerance += float(playback["position"]) * float(turn.meta["page"]["height"])
    for k in sorted({0, 1, (turn.frames - 1) // 2, turn.frames - 1}):
        if k >= len(files):
            continue
        scene.frame_set(start + k)
        got = pc.blender_to_gltf(pc.evaluated_positions(obj)[1])
        want = pc.read_obj_positions(files[k])
        if got.shape != want.shape:
            checks.record(f"Blender frame {start + k} is {os.path.basename(files[k])}", False,
                          f"{len(got)} vertices vs {len(want)}")
            continue
        diff = float(numpy.linalg.norm(got - want, axis=1).max())
        checks.record(f"Blender frame {start + k} is {os.path.basename(files[k])}", diff <= tolerance,
                      f"max distance {diff:.2e} m (tolerance {tolerance:.2g})")


def check_render(checks, label, pixels, drawn_box, frame_kind, face):
    """The pixel checks of one render (see the module's docstring)."""
    alpha = pixels[..., 3] > 127.5
    rows, cols = numpy.nonzero(alpha)
    if not checks.record(f"{label}: the page is drawn", len(rows) > 0, f"{len(rows)} page pixels"):
        return
    got = (cols.min(), rows.min(), cols.max() + 1, rows.max() + 1)
    off = max(abs(a - b) for a, b in zip(got, drawn_box))
    checks.record(f"{label}: the page is drawn where its geometry is", off <= 2.0,
                  f"pixels [{got[0]}, {got[2]}] x [{got[1]}, {got[3]}], geometry "
                  f"[{drawn_box[0]:.0f}, {drawn_box[2]:.0f}] x [{drawn_box[1]:.0f}, {drawn_box[3]:.0f}]")
    rgb = pixels[..., :3]
    mean = float(luma(rgb[alpha]).mean())
    floor = MID_MIN_LUMA if frame_kind == "mid" else FLAT_MIN_LUMA
    checks.record(f"{label}: the page is not black", mean >= floor, f"mean luma {mean:.0f} (at least {floor:g})")
    if frame_kind == "mid":
        return
    # The middle of each quadrant of the page as drawn (flat: its box).
    left, top, right, bottom = got
    results, ok = [], True
    for quadrant, fx, fy in (("top-left", 0.25, 0.25), ("top-right", 0.75, 0.25),
                             ("bottom-left", 0.25, 0.75), ("bottom-right", 0.75, 0.75)):
        cx, cy = left + fx * (right - left), top + fy * (bottom - top)
        rx, ry = 0.125 * (right - left), 0.125 * (bottom - top)
        patch = rgb[int(cy - ry):int(cy + ry) + 1, int(cx - rx):int(cx + rx) + 1].reshape(-1, 3)
        names = name_pixels(patch)
        if face is None:
            want = "neutral"
        else:
            want_name, want_rgb = pc.PRINT_COLOURS[face][quadrant]
            want = "neutral" if hue_of(want_rgb)[1] < NEUTRAL else f"{face} {want_name}"
        share = float((names == want).mean())
        good = share >= MIN_SHARE
        ok = ok and good
        wrong = ""
        if share < 0.995:  # name the commonest wrong colour
            values, counts = numpy.unique(names[names != want], return_counts=True)
            wrong = f", {100 * counts.max() / len(names):.0f}% {values[numpy.argmax(counts)]}"
        mean_rgb = patch.mean(axis=0)
        results.append(f"{quadrant} {100 * share:.0f}% {want}{wrong} ({', '.join(f'{c:.0f}' for c in mean_rgb)})")
    what = f"the {face} print reads the right way round" if face else "plain paper"
    checks.record(f"{label}: {what}, no stray pixels", ok, "; ".join(results))


def run(args, checks):
    # Blender's factory scene, its Cube gone: Camera, Light and world stay.
    scene = bpy.context.scene
    for obj in [o for o in scene.objects if o.type == "MESH"]:
        bpy.data.objects.remove(obj, do_unlink=True)
    camera = next(o for o in scene.objects if o.type == "CAMERA")
    light = next(o for o in scene.objects if o.type == "LIGHT")
    light_above = tuple(light.location)

    if args.plain:
        # As without pagecurl_blender.py: Blender's own glTF importer, its
        # defaults, the scene as it was (24 fps, frames 1 .. 250).
        turn = pagecurl_blender.read_turn(args.file)
        if turn.kind != "gltf":
            checks.record("--plain opens glTF files", False, turn.kind)
            return
        obj = pagecurl_blender.the_mesh(
            pagecurl_blender.import_new_objects(lambda: bpy.ops.import_scene.gltf(filepath=args.file)), args.file)
        say(f"opened {turn.describe()} as '{obj.name}' with Blender's glTF importer and its defaults")
    else:
        obj, turn = pagecurl_blender.load(args.file)
        say(f"opened {turn.describe()} as '{obj.name}' with scripts/pagecurl_blender.py")
    check_scene(checks, scene, turn, args, obj)
    if not args.engines:
        return
    if turn.meta.get("orientation", "flat") != "flat":
        checks.record("the export lies flat (--orientation flat)", False, turn.meta.get("orientation"))
        return

    first, last = scene.frame_start, scene.frame_end
    frames = [("first", first), ("mid", first + (turn.frames - 1) // 2), ("last", last)]
    boxes = {}
    for _, frame in frames:
        scene.frame_set(frame)
        boxes[frame] = pc.evaluated_positions(obj)[1]
    spread = numpy.concatenate([boxes[first], boxes[last]])
    box = (spread.min(axis=0), spread.max(axis=0))

    reverse = bool(turn.meta.get("reverse", False))
    up_face = {"first": "back" if reverse else "front", "last": "front" if reverse else "back"}
    other = {"front": "back", "back": "front"}
    out = args.out or tempfile.mkdtemp(prefix="pagecurl-renders-")
    os.makedirs(out, exist_ok=True)
    scene.render.resolution_x, scene.render.resolution_y = args.size
    scene.render.resolution_percentage = 100
    scene.render.film_transparent = True
    scene.render.image_settings.file_format = "PNG"
    scene.render.image_settings.color_mode = "RGBA"
    for engine in args.engines:
        set_engine(scene, engine, args.samples)
        started = time.time()
        for view in ("above", "below"):
            place_camera(scene, camera, light, light_above, view, box, args.size)
            for kind, frame in frames:
                scene.frame_set(frame)
                path = os.path.join(out, f"{engine}-{view}-{frame:04d}.png")
                scene.render.filepath = path
                bpy.ops.render.render(write_still=True)
                face = None
                if args.expect_prints and kind != "mid":
                    face = up_face[kind] if view == "above" else other[up_face[kind]]
                drawn = screen_box(scene, camera, boxes[frame], args.size)
                check_render(checks, f"{engine} {view} frame {frame} ({kind})", read_png(path), drawn, kind, face)
        say(f"{engine}: 6 renders in {time.time() - started:.1f} s, in {out}")


if __name__ == "__main__":
    sys.exit(pc.main("[blender_render_check]", parse_args, run))
