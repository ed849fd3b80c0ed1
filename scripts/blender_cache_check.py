"""Check that Blender plays pagecurl's point caches (.pc2, .mdd) the way pagecurl means them.

Run it with Blender, from the project root, after exporting the same page
turn twice (once as a point cache, once as an OBJ sequence, same options):

    mkdir -p out/cache out/seq   # pagecurl does not create folders
    pagecurl export -o out/cache/page.pc2      # or page.mdd; writes page.obj beside it
    pagecurl export -o out/seq/page.obj
    blender --background --factory-startup --python-exit-code 1 \\
        --python scripts/blender_cache_check.py -- \\
        --cache out/cache/page.pc2 --obj-dir out/seq --obj-stem page \\
        [--frames-to-check 0,15,30] [--expect-prints 64x96]

Everything after the lone `--` belongs to this script. Exit status 0 when
every check passes, 1 when any fails (see scripts/blender_check.py; the
helpers they share are scripts/blender/pagecurl_check.py).

What it checks:
  1. The cache file, read here without Blender: PC2 is `POINTCACHE2\\0`,
     version 1, point count, start frame 0, sample rate 1, sample count and
     exactly that many frames of float32 triples (little-endian); MDD is
     frame count, point count, one time per frame, then the frames
     (big-endian), with frame k's time k/fps. The counts are those of the
     OBJ sequence, the base OBJ (the cache's name with .obj) is the OBJ
     sequence's first frame, and the cache's own frames are the OBJ
     sequence's frames.
  2. Blender's OBJ importer reads the base OBJ as one mesh with one vertex
     per `v` line, in file order and at the file's coordinates (mesh-local:
     Blender 3.4's importer turns OBJ's Y-up into Blender's Z-up with a
     rotation on the object, not by changing the mesh), with material slots
     `paper_front`, `paper_back` (and `paper_rim` for a thick page), and
     with --expect-prints the two prints as Base Color images.
  3. A Mesh Cache modifier on it (cache_format PC2 or MDD, the cache's path,
     its default axes: forward +Y, up +Z, i.e. no conversion, because the
     cache holds the same Y-up coordinates as the mesh data) makes the
     evaluated mesh equal OBJ frame k at Blender frame k, within --tolerance
     metres, mesh-local and in world space (converted back to Y-up), for
     each of:
       - play_mode SCENE, time_mode FRAME, frame_start 0, frame_scale 1:
         cache frame = scene frame (both formats);
       - MDD only: play_mode SCENE, time_mode TIME, scene fps = the export's
         fps: Blender looks scene time frame/fps up in the MDD's time table;
       - play_mode CUSTOM, time_mode FRAME, eval_frame k (both formats), and
         eval_frame k + 0.5, which must be the average of OBJ frames k and
         k + 1 (the modifier's LINEAR interpolation).
     PC2 with time_mode TIME is not checked: Blender 3.4 divides the scene
     time by the fps once more (it reads frame (frame/fps)/fps), so it barely
     moves off the first frame; the script prints what it shows as a note.
  4. With --expect-prints: at the first and the last frame, seen from above
     (Blender's Top view) the face-up side reads the right way round through
     the imported UVs (as in scripts/blender_check.py).

Options:
  --cache PATH            the .pc2 or .mdd (its base OBJ is PATH with .obj)
  --obj-dir DIR           folder of the OBJ sequence of the same export options
  --obj-stem STEM         its file-name stem (default: page)
  --frames-to-check LIST  comma-separated 0-based frames (default: first, middle, last)
  --tolerance METRES      largest allowed position difference (default 1e-4)
  --expect-prints WxH     printed with fixtures/front.png and fixtures/back.jpg (W x H pixels)
"""

import argparse
import json
import os
import struct
import sys
import time

sys.dont_write_bytecode = True  # no __pycache__ left in the checkout
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [os.path.join(HERE, "blender"), HERE]
import pagecurl_check as pc  # noqa: E402  (what the Blender checks share; the numpy.bool shim)

import bpy  # noqa: E402
import numpy  # noqa: E402

say = pc.say


def read_cache(path):
    """(format, header dict, frames as an (n_frames, n_points, 3) float64 array)."""
    with open(path, "rb") as f:
        data = f.read()
    if path.lower().endswith(".pc2"):
        magic, version, points, start, rate, samples = struct.unpack_from("<12siiffi", data, 0)
        header = {"magic": magic, "version": version, "points": points, "start": start,
                  "sample_rate": rate, "samples": samples, "bytes": len(data),
                  "expected_bytes": 32 + samples * points * 12}
        body = numpy.frombuffer(data, dtype="<f4", offset=32)
        return "PC2", header, body[: samples * points * 3].astype(numpy.float64).reshape(samples, points, 3)
    frames, points = struct.unpack_from(">ii", data, 0)
    times = numpy.frombuffer(data, dtype=">f4", count=frames, offset=8).astype(numpy.float64)
    header = {"frames": frames, "points": points, "times": times, "bytes": len(data),
              "expected_bytes": 8 + 4 * frames + frames * points * 12}
    body = numpy.frombuffer(data, dtype=">f4", offset=8 + 4 * frames)
    return "MDD", header, body[: frames * points * 3].astype(numpy.float64).reshape(frames, points, 3)


def parse_args(argv):
    parser = argparse.ArgumentParser(
        prog="blender --background --factory-startup --python-exit-code 1 "
        "--python scripts/blender_cache_check.py --",
        description="Check pagecurl's point caches with Blender's OBJ importer and Mesh Cache modifier.",
    )
    parser.add_argument("--cache", required=True, help="the exported .pc2 or .mdd")
    pc.add_sequence_options(parser)
    args = parser.parse_args(argv)
    if not args.cache.lower().endswith((".pc2", ".mdd")):
        parser.error("--cache must name a .pc2 or .mdd file")
    return args


def run(args, checks):
    # ---- 1. the files, read without Blender ---------------------------------
    fmt, header, cache_frames = read_cache(args.cache)
    base_path = os.path.splitext(args.cache)[0] + ".obj"
    obj_files, sidecar = pc.obj_sequence(args.obj_dir, args.obj_stem)
    say(f"cache: {args.cache} ({fmt}); base OBJ {base_path}")
    say(f"OBJ sequence: {len(obj_files)} files {args.obj_stem}_*.obj in {args.obj_dir}")
    if not checks.record("OBJ sequence found", bool(obj_files), args.obj_dir):
        return
    if not checks.record("base OBJ exists beside the cache", os.path.isfile(base_path), base_path):
        return
    reference = [pc.read_obj_positions(p) for p in obj_files]
    n_frames, n_points = len(obj_files), len(reference[0])
    base = pc.read_obj_positions(base_path)
    cache_sidecar_path = os.path.splitext(args.cache)[0] + ".json"
    cache_sidecar = None
    if os.path.isfile(cache_sidecar_path):
        with open(cache_sidecar_path, "r", encoding="utf-8") as f:
            cache_sidecar = json.load(f)
    fps = float((cache_sidecar or sidecar or {}).get("fps", 0.0))
    say(f"fps {fps:g} (from {'the cache' if cache_sidecar else 'the OBJ'} sidecar)")

    if fmt == "PC2":
        say(f"PC2 header: {header['magic']!r}, version {header['version']}, {header['points']} points, "
            f"start {header['start']:g}, sample rate {header['sample_rate']:g}, {header['samples']} samples")
        checks.record("PC2 header: POINTCACHE2\\0, version 1, start 0, sample rate 1",
                      header["magic"] == b"POINTCACHE2\x00" and header["version"] == 1
                      and header["start"] == 0.0 and header["sample_rate"] == 1.0,
                      f"{header['magic']!r} v{header['version']} start {header['start']:g} rate {header['sample_rate']:g}")
        count = header["samples"]
    else:
        times = header["times"]
        say(f"MDD header: {header['frames']} frames, {header['points']} points, times "
            f"{times[0]:g} .. {times[-1]:g} s")
        count = header["frames"]
        want = numpy.array([numpy.float32(k / fps) for k in range(count)], dtype=numpy.float64) if fps else None
        worst = numpy.abs(times - want).max() if want is not None and len(want) == len(times) else float("inf")
        checks.record("MDD times are k/fps (float32)", worst <= 1e-7 * max(1.0, times[-1]),
                      f"worst |t_k - k/{fps:g}| = {worst:.3e} s")
    checks.record("cache frame count == OBJ files", count == n_frames, f"{count} vs {n_frames}")
    checks.record("cache point count == OBJ v lines", header["points"] == n_points, f"{header['points']} vs {n_points}")
    checks.record("cache file size == header's frames × points", header["bytes"] == header["expected_bytes"],
                  f"{header['bytes']} vs {header['expected_bytes']} bytes")
    if base.shape == reference[0].shape:
        checks.record("base OBJ == OBJ sequence frame 1", numpy.abs(base - reference[0]).max() <= 1e-9,
                      f"max |diff| {numpy.abs(base - reference[0]).max():.3e} m")
    else:
        checks.record("base OBJ == OBJ sequence frame 1", False, f"{len(base)} vs {len(reference[0])} vertices")
    if cache_frames.shape == (n_frames, n_points, 3):
        worst = max(numpy.abs(cache_frames[k] - reference[k]).max() for k in range(n_frames))
        checks.record("every cache frame == its OBJ frame (read here, no Blender)", worst <= args.tolerance,
                      f"max |diff| {worst:.3e} m over {n_frames} frames")
    else:
        checks.record("every cache frame == its OBJ frame (read here, no Blender)", False,
                      f"cache holds {cache_frames.shape}, OBJ sequence {(n_frames, n_points, 3)}")

    if args.frames_to_check:
        frames = sorted({int(s) for s in args.frames_to_check.split(",") if s.strip()})
    else:
        frames = sorted({0, (n_frames - 1) // 2, n_frames - 1})
    bad = [k for k in frames if not 0 <= k < min(n_frames, count)]
    if bad:
        checks.record("frames to check exist", False, f"{bad} not in 0..{min(n_frames, count) - 1}")
        frames = [k for k in frames if k not in bad]

    # ---- 2. the base OBJ in Blender ------------------------------------------
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    op_name, import_obj = pc.obj_import_operator()
    started = time.time()
    new_objects = pc.import_new_objects(lambda: import_obj(base_path))
    mesh_objects = [o for o in new_objects if o.type == "MESH"]
    say(f"{op_name} {os.path.basename(base_path)} took {time.time() - started:.2f} s; new objects: "
        + ", ".join(f"{o.name} ({o.type})" for o in new_objects))
    if not checks.record("base OBJ imports as one mesh object", len(mesh_objects) == 1, f"{len(mesh_objects)} found"):
        return
    obj = mesh_objects[0]
    matrix = numpy.array(obj.matrix_world, dtype=numpy.float64)
    say(f"object '{obj.name}': {len(obj.data.vertices)} vertices, {len(obj.data.polygons)} faces, "
        f"rotation_euler {tuple(round(a, 6) for a in obj.rotation_euler)}, "
        f"matrix_world rows {[[round(x, 6) for x in row] for row in matrix[:3, :3]]}")
    # Blender's OBJ importer (forward -Z, up Y) maps OBJ (x, y, z) to Blender
    # (x, -z, y). Whether it bakes that into the mesh or puts it on the
    # object decides what the cache (OBJ axes) must be compared with.
    y_up_to_z_up = numpy.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])
    on_object = numpy.abs(matrix[:3, :3] - y_up_to_z_up).max() < 1e-6 and numpy.abs(matrix[:3, 3]).max() < 1e-9
    rest_local, rest_world = pc.evaluated_positions(obj)
    same_count = len(rest_local) == len(base)
    local_diff = numpy.abs(rest_local - base).max() if same_count else float("inf")
    checks.record("the importer keeps one vertex per v line, in file order", same_count and local_diff <= 1e-6,
                  f"{len(rest_local)} vertices vs {len(base)} v lines; mesh-local vs file max |diff| {local_diff:.3e} m")
    checks.record("the Y-up to Z-up conversion is on the object (rotation X +90°), the mesh keeps the OBJ's axes",
                  on_object, "object matrix is the conversion" if on_object else f"object matrix {matrix[:3, :3].tolist()}")
    images = pc.check_slots_and_images(
        checks, obj, ["paper_front", "paper_back"] + (["paper_rim"] if len(obj.material_slots) > 2 else []),
        args.expect_prints, os.path.basename(base_path))
    if len(obj.material_slots) > 2:
        say("three material slots: a thick page (front, back, rim)")

    # ---- 3. the Mesh Cache modifier -------------------------------------------
    modifier = obj.modifiers.new("pagecurl cache", "MESH_CACHE")
    modifier.cache_format = fmt
    modifier.filepath = os.path.abspath(args.cache)
    modifier.interpolation = "LINEAR"
    modifier.frame_start = 0.0
    modifier.frame_scale = 1.0
    say(f"Mesh Cache: cache_format {modifier.cache_format}, forward_axis {modifier.forward_axis}, "
        f"up_axis {modifier.up_axis}, deform_mode {modifier.deform_mode}, interpolation {modifier.interpolation}, "
        f"frame_start {modifier.frame_start:g}, frame_scale {modifier.frame_scale:g}")
    # The scene's rate: Blender's FPS is render.fps / render.fps_base.
    if fps > 0:
        if fps == round(fps) and fps <= 32767:
            scene.render.fps, scene.render.fps_base = int(round(fps)), 1.0
        else:
            scene.render.fps, scene.render.fps_base = 1000, 1000.0 / fps
    say(f"scene fps {scene.render.fps}/{scene.render.fps_base:g} = {scene.render.fps / scene.render.fps_base:g}")

    def compare(label, expected):
        local, world = pc.evaluated_positions(obj)
        if local.shape != expected.shape:
            checks.record(label, False, f"Blender {local.shape[0]} vertices, OBJ {expected.shape[0]}")
            return
        d_local = numpy.abs(local - expected).max()
        d_world = numpy.abs(pc.blender_to_gltf(world) - expected).max()
        checks.record(label, max(d_local, d_world) <= args.tolerance,
                      f"max |diff| mesh-local {d_local:.3e} m, world (back to Y-up) {d_world:.3e} m")

    modes = [("SCENE", "FRAME")] + ([("SCENE", "TIME")] if fmt == "MDD" else [])
    for play_mode, time_mode in modes:
        modifier.play_mode, modifier.time_mode = play_mode, time_mode
        for k in frames:
            scene.frame_set(k)
            compare(f"{fmt} {play_mode}/{time_mode}: Blender frame {k} == {os.path.basename(obj_files[k])}",
                    reference[k])
    modifier.play_mode, modifier.time_mode = "CUSTOM", "FRAME"
    scene.frame_set(0)
    for k in frames:
        modifier.eval_frame = float(k)
        compare(f"{fmt} CUSTOM/FRAME: eval_frame {k} == {os.path.basename(obj_files[k])}", reference[k])
    k = frames[len(frames) // 2] if frames[len(frames) // 2] < n_frames - 1 else max(0, n_frames - 2)
    modifier.eval_frame = k + 0.5
    compare(f"{fmt} CUSTOM/FRAME: eval_frame {k + 0.5:g} == mean of OBJ frames {k + 1} and {k + 2}",
            0.5 * (reference[k] + reference[k + 1]))
    if fmt == "PC2":
        # Not a check: report what Blender 3.4 does with PC2 in TIME mode.
        modifier.play_mode, modifier.time_mode = "SCENE", "TIME"
        last = n_frames - 1
        scene.frame_set(last)
        local, _ = pc.evaluated_positions(obj)
        if local.shape == reference[0].shape:
            nearest = min(range(n_frames), key=lambda j: numpy.abs(local - reference[j]).max())
            say(f"note: PC2 with time_mode TIME shows OBJ frame {nearest + 1} at Blender frame {last} "
                f"(FRAME mode shows frame {last + 1}): Blender reads cache frame (frame/fps)/fps")

    # ---- 4. the prints, seen from above -------------------------------------------
    if args.expect_prints:
        modifier.play_mode, modifier.time_mode = "SCENE", "FRAME"
        pc.check_prints_at_ends(checks, fmt, obj, images, bool((cache_sidecar or sidecar or {}).get("reverse", False)),
                                n_frames - 1, scene.frame_set)


if __name__ == "__main__":
    sys.exit(pc.main("[blender_cache_check]", parse_args, run))
