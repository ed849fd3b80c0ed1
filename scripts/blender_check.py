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
Blender's factory-startup scene (Cube, Camera, Light) is emptied first. What
the Blender checks share is in scripts/blender/pagecurl_check.py.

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
import math
import os
import re
import sys
import time

sys.dont_write_bytecode = True  # no __pycache__ left in the checkout
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(HERE, "blender"), HERE]
import pagecurl_check as pc  # noqa: E402  (what the Blender checks share; the numpy.bool shim)

import bpy  # noqa: E402  (only exists inside Blender)
import mathutils.kdtree  # noqa: E402
import numpy  # noqa: E402

say = pc.say


# --------------------------------------------------------------------------
# Reading the files ourselves (independently of Blender)
# --------------------------------------------------------------------------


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
    pc.add_sequence_options(parser)
    return parser.parse_args(argv)


def run(args, checks):
    # ---- What the files say, read without Blender --------------------------
    doc = pc.read_gltf_json(args.glb)
    meshes = doc.get("meshes", [])
    target_names = (meshes[0].get("extras") or {}).get("targetNames") if meshes else None
    obj_files, sidecar = pc.obj_sequence(args.obj_dir, args.obj_stem)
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
    new_objects = pc.import_new_objects(lambda: bpy.ops.import_scene.gltf(filepath=args.glb))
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
    images = pc.check_slots_and_images(checks, obj, material_names, args.expect_prints, "glb")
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
        return pc.blender_to_gltf(pc.evaluated_positions(obj)[1])

    rest_obj = pc.read_obj_positions(obj_files[0])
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
        expected = pc.read_obj_positions(path)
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
        pc.check_prints_at_ends(checks, "glb", obj, images, bool(extras.get("reverse", False)), frame_count - 1,
                                lambda k: set_scene_time(scene, blender_frame_of(k) + nudge))

    # ---- 4. OBJ import -------------------------------------------------------
    op_name, import_obj = pc.obj_import_operator()
    to_import = sorted(set(frames) | {0, (len(obj_files) - 1) // 2, len(obj_files) - 1})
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
            # The same parts as material groups (names with '_'), and the
            # prints through map_Kd; checked on the first file only, because
            # later imports reuse or suffix the materials already loaded.
            pc.check_slots_and_images(checks, meshes_in[0], [m.replace(" ", "_") for m in material_names],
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
