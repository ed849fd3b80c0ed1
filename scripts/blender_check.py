"""Check that Blender shows pagecurl's glTF exports the way pagecurl means them.

Run it with Blender, from the project root, after exporting the same page turn
twice (once as .glb, once as an .obj sequence, with the same options):

    mkdir -p out   # pagecurl does not create the folder
    pagecurl export -o out/page.glb
    pagecurl export -o out/page.obj
    blender --background --factory-startup --python-exit-code 1 \
        --python scripts/blender_check.py -- \
        --glb out/page.glb --obj-dir out --obj-stem page [--expect-prints 64x96] [--plain]

or, with Blender as a Python module (PyPI bpy; 5.0.1 checked):

    python scripts/blender_check.py -- --glb out/page.glb --obj-dir out --obj-stem page

Everything after the lone `--` belongs to this script; Blender ignores it. `-- --jobs FILE`
runs many checks of this and the other Blender check scripts in one launch, each line of
FILE one of them (scripts/blender/pagecurl_check.py run_jobs).
The script exits 0 when every check passes and 1 when any fails. It catches
its own errors and calls sys.exit itself (Blender passes that status on), so
the same line without `--python-exit-code 1` gives the same exit codes; the
flag is a safety net, because without it an exception that escaped a
--python script would only be printed and Blender would still exit 0.
Blender's factory-startup scene (Cube, Camera, Light) is emptied first. What
the Blender checks share is in scripts/blender/pagecurl_check.py.

The .glb is opened with scripts/pagecurl_blender.py, as the README tells
users to (--plain: with Blender's own glTF importer and its defaults, the
scene at Blender's 24 fps). The file's keys (its sampler input, any spacing)
are read here, and time t of the turn is Blender frame START + t x rate
(pagecurl_blender.py: START 1, the scene's rate; --plain: frame t x 24, the
importer's rule).

What it checks:
  1. The .glb imports as exactly one mesh object (Blender merges the glTF
     mesh's primitives, one per part of the page, into one mesh) with one
     vertex per position each primitive uses (primitives that share a
     POSITION accessor, the two faces of a bare sheet, get a vertex set each,
     in primitive order: the OBJ's vertex order), one material slot per
     primitive in order (`paper front`, `paper back`, and `paper rim` when the
     file's extras give a thickness above 0), each slot on as many faces as
     its primitive has triangles; with --expect-prints WxH the front and back
     materials take their Base Color from an image of that size and the rim
     from none, without it no material has an image.
  2. Shape keys: the Basis is the first key's shape (the file's base
     positions), and one shape key per morph target, keys - 1 of them, named
     as extras.targetNames, each holding its key's shape (base + deltas).
  3. The action on the shape keys: one F-curve per shape key, each with a
     key at every glTF key, on Blender frame START + t x rate; the value 1 at
     its own key and 0 at the others; the interpolation the sampler's
     (CUBICSPLINE: Bezier, LINEAR: linear, STEP: constant).
  4. At every glTF key, the evaluated mesh (world space, converted back to
     glTF's Y-up axes) is the exact turn at that key, computed here from
     extras.pagecurl.frames (scripts/blender/pagecurl_check.py exact_faces:
     the faces' vertices, and each rim vertex, which sits on a face vertex),
     within --tolerance metres.
  5. Between keys, at 240 instants a second and halfway between every two
     keys, the evaluated mesh is what glTF's sampler gives there, from the
     file's own key shapes, key times and weights (the glTF specification's
     STEP, LINEAR and CUBICSPLINE formulas), within --sampler-tolerance
     metres. (Blender's own importer fails this on CUBICSPLINE files: it
     drops the tangents; see scripts/pagecurl_blender.py.)
  6. At every frame of the OBJ sequence (its sidecar's frames.time, evenly
     spaced, mostly between keys), the evaluated mesh is within the file's
     own playback position error (extras.pagecurl.playback.position, in page
     heights, + 1e-6 m; --tolerance when the file gives none) of that OBJ
     frame, the exact turn at that instant.
  7. With --expect-prints: at the first and the last key, seen from above
     as Blender's Top view shows it (X to the right, Y up the screen), the
     side facing up reads the right way round through Blender's UVs: the
     image pixel under the face nearest each quadrant centre has the colour
     of that quadrant of fixtures/front.png (front) or fixtures/back.jpg
     (back). The front faces up at the first key and the back at the last
     (the other way round when extras.pagecurl.reverse is true).
  8. The OBJ frame files (first, middle, last and the checked ones) import
     with Blender's OBJ importer and all have the same vertex count.

Options:
  --glb PATH                 the animated glTF binary (.glb; a .gltf also works)
  --obj-dir DIR              folder holding STEM_0001.obj ... (and STEM.json)
  --obj-stem STEM            file-name stem of the OBJ sequence (default: page)
  --frames-to-check LIST     comma-separated 0-based OBJ frames for step 6
                             (default: all)
  --tolerance METRES         step 4's bound, and step 6's without a playback
                             block (default 1e-6)
  --sampler-tolerance METRES step 5's bound (default 1e-6)
  --expect-prints WxH        the export was printed with --front fixtures/front.png
                             --back fixtures/back.jpg, whose size is W x H pixels
  --plain                    open the file with Blender's glTF importer and its
                             defaults instead of scripts/pagecurl_blender.py
"""

import argparse
import math
import os
import re
import sys
import time

sys.dont_write_bytecode = True  # no __pycache__ left in the checkout
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(HERE, "blender"), HERE]
import pagecurl_check as pc  # noqa: E402  (what the Blender checks share; the numpy.bool shim)
import pagecurl_blender  # noqa: E402  (how a user opens the file)

import bpy  # noqa: E402  (only exists inside Blender)
import numpy  # noqa: E402

say = pc.say

RATE_HZ = 240.0  # instants a second of step 5, as pagecurl measures playback


# --------------------------------------------------------------------------
# What the file means, read without Blender
# --------------------------------------------------------------------------


class Animated:
    """The file's mesh as glTF defines it: per Blender vertex (primitives in
    order, each with the positions its indices use, ascending), the base
    position and each target's delta; and the weights' sampler."""

    def __init__(self, gltf):
        doc = gltf.doc
        primitives = doc["meshes"][0]["primitives"]
        base, deltas = [], []
        for prim in primitives:
            used = numpy.unique(gltf.accessor(prim["indices"])[:, 0].astype(numpy.int64))
            base.append(gltf.accessor(prim["attributes"]["POSITION"])[used])
            deltas.append(numpy.stack([gltf.accessor(t["POSITION"])[used] for t in prim.get("targets", [])])
                          if prim.get("targets") else numpy.zeros((0, len(used), 3)))
        self.base = numpy.concatenate(base)
        self.deltas = numpy.concatenate(deltas, axis=1)  # (targets, vertices, 3)
        self.targets = len(self.deltas)
        sampler = gltf.weights_sampler()
        self.interpolation = sampler.get("interpolation", "LINEAR")
        self.times = gltf.accessor(sampler["input"])[:, 0]
        cubic = self.interpolation == "CUBICSPLINE"
        self.output = gltf.accessor(sampler["output"])[:, 0].reshape(len(self.times), 3 if cubic else 1, -1)

    def weights(self, t):
        """The weights glTF's sampler gives at time t (the specification's formulas)."""
        times, out = self.times, self.output
        value = out[:, 1] if self.interpolation == "CUBICSPLINE" else out[:, 0]
        if t <= times[0]:
            return value[0]
        if t >= times[-1]:
            return value[-1]
        k = int(numpy.searchsorted(times, t, side="right")) - 1
        dt = times[k + 1] - times[k]
        s = (t - times[k]) / dt
        if self.interpolation == "STEP":
            return value[k]
        if self.interpolation == "LINEAR":
            return (1 - s) * value[k] + s * value[k + 1]
        s2, s3 = s * s, s * s * s
        return ((2 * s3 - 3 * s2 + 1) * value[k] + dt * (s3 - 2 * s2 + s) * out[k, 2]
                + (-2 * s3 + 3 * s2) * value[k + 1] + dt * (s3 - s2) * out[k + 1, 0])

    def shape(self, weights):
        return self.base + numpy.tensordot(weights, self.deltas, axes=1)


# --------------------------------------------------------------------------
# The checks
# --------------------------------------------------------------------------


def parse_args(argv):
    parser = argparse.ArgumentParser(
        prog="blender --background --factory-startup --python-exit-code 1 "
        "--python scripts/blender_check.py --",
        description="Check pagecurl's glTF exports inside Blender against the exact turn and glTF's sampler.",
    )
    parser.add_argument("--glb", required=True, help="the exported .glb")
    parser.add_argument("--sampler-tolerance", type=float, default=1e-6, help="metres (default: 1e-6)")
    parser.add_argument("--plain", action="store_true",
                        help="Blender's own glTF importer and its defaults instead of pagecurl_blender.py")
    pc.add_sequence_options(parser)
    parser.set_defaults(tolerance=1e-6)
    return parser.parse_args(argv)


def worst(a, b):
    return float(numpy.linalg.norm(a - b, axis=1).max()) if len(a) else 0.0


def run(args, checks):
    # ---- What the files say, read without Blender --------------------------
    gltf = pagecurl_blender.GltfFile(args.glb)
    doc = gltf.doc
    mesh_doc = doc["meshes"][0]
    target_names = list((mesh_doc.get("extras") or {}).get("targetNames") or [])
    meta = (mesh_doc.get("extras") or {}).get("pagecurl") or {}
    file = Animated(gltf)
    keys = len(file.times)
    obj_files, sidecar = pc.obj_sequence(args.obj_dir, args.obj_stem)
    say(f"glb: {args.glb}: {keys} keys at {', '.join(f'{t:.4g}' for t in file.times)} s, {file.interpolation}, "
        f"{file.targets} morph targets, {len(file.base)} vertices")
    say(f"OBJ sequence: {len(obj_files)} files {args.obj_stem}_*.obj in {args.obj_dir}")
    if not checks.record("OBJ sequence found", bool(obj_files), args.obj_dir):
        return
    checks.record("morph targets == keys - 1 == targetNames", file.targets == keys - 1 == len(target_names),
                  f"{file.targets} targets, {keys} keys, {len(target_names)} names")
    frame_times = (meta.get("frames") or {}).get("time") or []
    checks.record("extras.pagecurl.frames.time holds each key's time",
                  len(frame_times) == keys and numpy.abs(numpy.array(frame_times) - file.times).max() <= 1e-6,
                  f"{len(frame_times)} times")
    obj_times = (sidecar or {}).get("frames", {}).get("time") or [k / float(sidecar["fps"]) for k in
                                                                   range(len(obj_files))]
    playback = meta.get("playback") or {}
    height = float(meta["page"]["height"])

    # ---- 1. glTF import ----------------------------------------------------
    # --factory-startup still loads the default Cube, Camera and Light; start
    # from an empty scene so "exactly one mesh" means the glb's mesh.
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    started = time.time()
    if args.plain:
        new_objects = pc.import_new_objects(lambda: bpy.ops.import_scene.gltf(filepath=args.glb))
        offset, rate = 0.0, float(scene.render.fps)
        how = f"Blender's glTF importer, its defaults ({scene.render.fps} fps)"
    else:
        before = set(bpy.data.objects)
        _, turn = pagecurl_blender.load(args.glb)
        new_objects = [o for o in bpy.data.objects if o not in before]
        offset, rate = float(scene.frame_start), turn.rate
        how = f"scripts/pagecurl_blender.py ({turn.rate:g} fps, frames {scene.frame_start} .. {scene.frame_end})"
    say(f"opened with {how} in {time.time() - started:.2f} s; time t is Blender frame {offset:g} + t x {rate:g}")
    mesh_objects = [o for o in new_objects if o.type == "MESH"]
    if not checks.record("exactly one mesh object", len(mesh_objects) == 1, f"{len(mesh_objects)} found"):
        return
    obj = mesh_objects[0]
    say(f"mesh '{obj.name}': {len(obj.data.vertices)} vertices, {len(obj.data.polygons)} faces")

    def frame_of(t):
        return offset + (t - file.times[0]) * rate

    step = file.interpolation == "STEP"
    # STEP keys become CONSTANT F-curves, which switch exactly at the key; a key
    # meant for frame 2.4024 may sit a float32 rounding error after the time
    # we compute. For STEP only, evaluate a hair past a key.
    nudge = 1e-3 if step else 0.0

    def shown_at(t):
        frame = frame_of(t)
        whole = math.floor(frame)
        sub = frame - whole
        if sub > 1.0 - 1e-9:  # 14.9999999999 is frame 15
            whole, sub = whole + 1, 0.0
        scene.frame_set(int(whole), subframe=sub)
        return pc.blender_to_gltf(pc.evaluated_positions(obj)[1])

    primitives = mesh_doc.get("primitives", [])
    checks.record("Blender mesh has a vertex per position each primitive uses",
                  len(obj.data.vertices) == len(file.base) == len(pc.read_obj_positions(obj_files[0])),
                  f"{len(obj.data.vertices)} vs {len(file.base)} in the glb's primitives, "
                  f"{len(pc.read_obj_positions(obj_files[0]))} in the OBJ")
    material_names = [doc["materials"][p["material"]]["name"] for p in primitives]
    thickness = float((meta.get("page") or {}).get("thickness", 0.0))
    want_slots = ["paper front", "paper back"] + (["paper rim"] if thickness > 0 else [])
    # Under a print a part's material also names its image: `paper front 3fa2c91e`.
    parts = [" ".join(n.split(" ")[:2]) for n in material_names]
    checks.record("glb primitives' materials are the parts of the page", parts == want_slots,
                  f"{material_names} (extras thickness {thickness:g} m)")
    images = pc.check_slots_and_images(checks, obj, material_names, args.expect_prints, "glb")
    counts = numpy.bincount([p.material_index for p in obj.data.polygons], minlength=len(primitives))
    want_counts = [doc["accessors"][p["indices"]]["count"] // 3 for p in primitives]
    checks.record("each slot is on as many faces as its primitive has triangles",
                  list(counts) == want_counts, f"Blender {list(counts)} vs glb {want_counts}")
    if len(obj.data.vertices) != len(file.base):
        return

    # ---- 2. shape keys --------------------------------------------------------
    shape_keys = obj.data.shape_keys
    if not checks.record("mesh has shape keys", shape_keys is not None):
        return
    blocks = list(shape_keys.key_blocks)
    basis, morphs = blocks[0], blocks[1:]
    say(f"shape keys: '{basis.name}' + {len(morphs)} ({morphs[0].name if morphs else '-'} ... "
        f"{morphs[-1].name if morphs else '-'})")
    checks.record("shape keys: Basis + one per morph target (keys - 1)", len(morphs) == keys - 1,
                  f"{len(morphs)} + Basis, {keys} keys")
    names = [b.name for b in morphs]
    checks.record("shape key names == targetNames", names == target_names,
                  "" if names == target_names else f"first {names[:2]} vs {target_names[:2]}")
    matrix = numpy.array(obj.matrix_world, dtype=numpy.float64)

    def block_world(block):
        co = numpy.empty(3 * len(block.data))
        block.data.foreach_get("co", co)
        return pc.blender_to_gltf(co.reshape(-1, 3) @ matrix[:3, :3].T + matrix[:3, 3])

    off = worst(block_world(basis), file.base)
    checks.record("Basis is the first key's shape (the glb's base positions)", off <= 1e-7,
                  f"max distance {off:.2e} m")
    off = max((worst(block_world(b), file.base + file.deltas[j]) for j, b in enumerate(morphs[:file.targets])),
              default=0.0)
    checks.record("shape key j holds key j + 1's shape (base + target j's deltas)", off <= 1e-7,
                  f"max distance {off:.2e} m over {len(morphs)} shape keys")

    # ---- 3. the action ----------------------------------------------------------
    anim = shape_keys.animation_data
    action = anim.action if anim else None
    if not checks.record("action on the shape keys", action is not None, action.name if action else "none"):
        return
    curves = {}
    for fcurve in pagecurl_blender.fcurves_of(shape_keys):
        match = re.fullmatch(r'key_blocks\["(.*)"\]\.value', fcurve.data_path)
        if match:
            curves[match.group(1)] = fcurve
    missing = [b.name for b in morphs if b.name not in curves]
    checks.record("every shape key value has an F-curve", morphs and not missing,
                  f"{len(curves)} F-curves on key_blocks[...].value" + (f"; missing {missing[:3]}" if missing else ""))
    if missing:
        return
    want_x = numpy.array([frame_of(t) for t in file.times])
    want_ipo = {"CUBICSPLINE": "BEZIER", "LINEAR": "LINEAR", "STEP": "CONSTANT"}[file.interpolation]
    x_off, bad_values, ipos = 0.0, [], set()
    for j, block in enumerate(morphs):
        points = curves[block.name].keyframe_points
        co = numpy.empty(2 * len(points))
        points.foreach_get("co", co)
        if len(points) != keys:
            checks.record(f"{block.name}: a key per glTF key", False, f"{len(points)} vs {keys}")
            return
        x_off = max(x_off, float(numpy.abs(co[0::2] - want_x).max()))
        one_hot = numpy.zeros(keys)
        one_hot[j + 1] = 1.0
        if numpy.abs(co[1::2] - one_hot).max() > 1e-6:
            bad_values.append(block.name)
        ipos |= {p.interpolation for p in points}
    say(f"F-curve keys on Blender frames {', '.join(f'{x:.4g}' for x in want_x)}")
    checks.record("every F-curve has its keys at Blender frame START + t x rate of the glTF keys", x_off <= 1e-4,
                  f"worst offset {x_off:.2e} frames")
    checks.record("each shape key is 1 at its own key and 0 at the others", not bad_values,
                  f"wrong on {bad_values[:3]}" if bad_values else f"{len(morphs)} F-curves")
    checks.record(f"F-curves interpolate as {file.interpolation} does ({want_ipo})", ipos == {want_ipo},
                  f"{sorted(ipos)}")

    # ---- 4. at every key: the exact turn ------------------------------------------
    grid = 2 * (int(meta["page"]["cols"]) + 1) * (int(meta["page"]["rows"]) + 1)
    rest = pc.exact_faces(meta, 0)
    rim = file.base[grid:]
    on_face = numpy.argmin(((rim[:, None, :] - rest[None, :, :]) ** 2).sum(axis=2), axis=1) if len(rim) else []
    key_error, key_where = 0.0, 0
    for k in range(keys):
        faces = pc.exact_faces(meta, k)
        exact = numpy.concatenate([faces, faces[on_face]]) if len(rim) else faces
        error = worst(shown_at(file.times[k] + (nudge / rate if k else 0.0)), exact)
        if error > key_error:
            key_error, key_where = error, k
    checks.record(f"at every key Blender shows the exact turn (from extras.pagecurl.frames), {keys} keys",
                  key_error <= args.tolerance,
                  f"max distance {key_error:.2e} m (key {key_where + 1}; tolerance {args.tolerance:g})")

    # ---- 5. between keys: glTF's sampler ----------------------------------------------
    span = file.times[-1] - file.times[0]
    instants = numpy.concatenate([file.times[0] + numpy.arange(1, int(span * RATE_HZ)) / RATE_HZ,
                                  0.5 * (file.times[:-1] + file.times[1:])])
    if step:  # a STEP file switches at its keys: no instant a rounding error from one
        near = numpy.abs(instants[:, None] - file.times[None, :]).min(axis=1)
        instants = instants[near > 1e-4]
    sampler_error, sampler_at = 0.0, 0.0
    for t in numpy.sort(instants):
        error = worst(shown_at(t), file.shape(file.weights(t)))
        if error > sampler_error:
            sampler_error, sampler_at = error, t
    checks.record(f"between keys Blender shows the glTF sampler ({file.interpolation}), {len(instants)} instants",
                  sampler_error <= args.sampler_tolerance,
                  f"max distance {sampler_error:.2e} m at t = {sampler_at:.4g} s, Blender frame "
                  f"{frame_of(sampler_at):.4g} (tolerance {args.sampler_tolerance:g})")

    # ---- 6. at the OBJ frames: within the file's playback error of the exact turn ----
    wanted = (sorted({int(s) for s in args.frames_to_check.split(",") if s.strip()}) if args.frames_to_check
              else list(range(len(obj_files))))
    wanted = [k for k in wanted if 0 <= k < len(obj_files)]
    if "position" in playback:
        bound = float(playback["position"]) * height + 1e-6
        said = f"the file's playback position error {float(playback['position']):.3g} page heights + 1e-6 m"
    else:
        bound, said = args.tolerance, "--tolerance, the file gives no playback error"
    obj_error, obj_at = 0.0, 0
    for k in wanted:
        t = obj_times[k]
        near_key = numpy.abs(file.times - t).min() < 1e-6
        error = worst(shown_at(t + (nudge / rate if near_key else 0.0)), pc.read_obj_positions(obj_files[k]))
        if error > obj_error:
            obj_error, obj_at = error, k
    checks.record(f"at {len(wanted)} OBJ frames Blender is within {bound:.3g} m of the exact turn ({said})",
                  obj_error <= bound,
                  f"max distance {obj_error:.2e} m = {obj_error / height:.2e} page heights at "
                  f"{os.path.basename(obj_files[obj_at])} (t = {obj_times[obj_at]:.4g} s)")

    # ---- 7. the prints, seen from above ---------------------------------------
    if args.expect_prints:
        pc.check_prints_at_ends(checks, "glb", obj, images, bool(meta.get("reverse", False)), keys - 1,
                                lambda k: shown_at(file.times[k] + (nudge / rate if k else 0.0)))

    # ---- 8. OBJ import -------------------------------------------------------
    op_name, import_obj = pc.obj_import_operator()
    to_import = sorted(({0, (len(obj_files) - 1) // 2, len(obj_files) - 1}
                        | (set(wanted) if args.frames_to_check else set())))
    counts = {}
    for k in to_import:
        path = obj_files[k]
        started = time.time()
        objs = pc.import_new_objects(lambda: import_obj(path))
        meshes_in = [o for o in objs if o.type == "MESH"]
        count = sum(len(o.data.vertices) for o in meshes_in)
        counts[k] = count
        say(f"{op_name} {os.path.basename(path)}: {len(meshes_in)} mesh object(s), "
            f"{count} vertices, {sum(len(o.data.polygons) for o in meshes_in)} faces "
            f"({time.time() - started:.2f} s)")
        if not meshes_in:
            checks.record(f"{os.path.basename(path)} imports a mesh", False)
        elif k == to_import[0]:
            # The same parts as material groups (the parts' names with '_', without
            # the glTF's print fingerprint), and the prints through map_Kd; checked on
            # the first file only, because later imports reuse or suffix the materials
            # already loaded.
            pc.check_slots_and_images(checks, meshes_in[0], [p.replace(" ", "_") for p in parts],
                                      args.expect_prints, os.path.basename(path))
        # Leave the scene as it was for the next file.
        for o in objs:
            bpy.data.objects.remove(o, do_unlink=True)
    distinct = sorted(set(counts.values()))
    checks.record(f"imported OBJ frames {[k + 1 for k in to_import]} share one vertex count",
                  len(distinct) == 1 and distinct[0] > 0,
                  ", ".join(str(c) for c in distinct) + " vertices")


if __name__ == "__main__":
    sys.exit(pc.main("[blender_check]", parse_args, run))
