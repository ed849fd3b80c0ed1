#!/usr/bin/python3
"""How far Godot 3 places the parts a clip moves by their node transforms alone, against
the file's node transforms by the glTF spec: the rotation of a book's leaf pivots and
cover hinges, apart from the curl (which Godot 3 does not play for CUBICSPLINE weights).

    /usr/bin/python3 scripts/clients/godot/godot_check.py --out DIR --keep PROJECT FILE.glb ...
    /usr/bin/python3 scripts/clients/godot/pivots.py PROJECT [--bound 1e-3] [--height H]

For every file and clip godot_check.py played in PROJECT, at every instant it played: each
part the clip's channels move (the mesh nodes at or below the nodes it targets), its shape
by the spec at that instant (the file's morph weights, so the curl is the file's), placed once
by the global transform Godot showed and once by the spec's (scripts/clients/gltf_spec.py:
CUBICSPLINE, LINEAR with slerp, STEP), and the farthest any vertex lies between the two, in
page heights (H: the book's or page's page height from its extras, else --height); also the
largest angle between the two rotations, in degrees. Prints a line per (file, settings, clip);
with --bound, a line `FAIL ...` for each over it and exit status 1.
"""

import argparse
import json
import math
import os
import sys

sys.dont_write_bytecode = True
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.dirname(HERE))
import numpy  # noqa: E402

import godot_check  # noqa: E402

try:
    import gltf_spec  # noqa: E402  (scripts/clients/gltf_spec.py, the judge's reading of the spec)
except ImportError:
    print("pivots.py: needs scripts/clients/gltf_spec.py beside scripts/clients/godot/", file=sys.stderr)
    sys.exit(2)


def page_height(scene, fallback):
    page = (gltf_spec.page_meta(scene).get("page") or {}).get("height")
    if page:
        return float(page)
    for mesh in scene.doc.get("meshes") or []:
        height = (((mesh.get("extras") or {}).get("pagecurl") or {}).get("page") or {}).get("height")
        if height:
            return float(height)
    return fallback


def job_figures(project, job, fallback_height):
    dump = godot_check.Dump(job["out"])
    rec = dump.rec
    path = os.path.join(project, job["res"][len("res://"):])
    scene = gltf_spec.Scene(path)
    gltf = godot_check.Gltf(path)
    mapping, _ = godot_check.map_nodes(gltf, dump)
    nodes = rec["nodes"]
    instance_of = {g: k for k, g in enumerate(rec["instances"])}
    widths = [12 + (len(rec["meshes"][nodes[g]["mesh"]]["shapes"]) if nodes[g].get("mesh", -1) >= 0 else 0)
              for g in rec["instances"]]
    starts = numpy.concatenate([[0], numpy.cumsum(widths)]).astype(int)
    height = page_height(scene, fallback_height)
    settings = godot_check.read_import_file(path + ".import").get("params", {})
    out = []
    for clip, played in zip(job["clips"], rec["clips"]):
        if not played.get("played"):
            continue
        times = clip["times"]
        values = dump.array(played["values_at"], played["values"])[:, 0].reshape(len(times), -1)
        parts = [n for n in gltf.mesh_nodes(sorted(scene.moved(clip["name"]))) if n in mapping]
        worst, angle = (0.0, None, None), (0.0, None)
        for j, t in enumerate(times):
            pose = scene.pose(clip["name"], t)
            for n in parts:
                k = instance_of[mapping[n]]
                m = values[j, starts[k]:starts[k] + 12].astype(numpy.float64)
                shown_rot, shown_at = m[:9].reshape(3, 3).T, m[9:12]
                spec = scene.world(n, pose)
                weights = pose.get(n, {}).get("weights")
                weights = scene.rest_weights(n) if weights is None else weights
                for p in range(len(scene.doc["meshes"][scene.nodes[n]["mesh"]]["primitives"])):
                    base, deltas = scene.base_and_deltas(scene.nodes[n]["mesh"], p)
                    local = base + numpy.tensordot(weights, deltas, axes=1) if len(deltas) else base
                    used = local[scene.used(scene.nodes[n]["mesh"], p)]
                    d = used @ (shown_rot - spec[:3, :3]).T + (shown_at - spec[:3, 3])
                    far = float(numpy.linalg.norm(d, axis=1).max()) / height
                    if far > worst[0]:
                        worst = (far, t, scene.names[n])
                r = shown_rot.T @ spec[:3, :3]
                a = math.degrees(math.acos(max(-1.0, min(1.0, (numpy.trace(r) - 1.0) / 2.0))))
                if a > angle[0]:
                    angle = (a, t)
        animation = next((a for a in rec["animations"] if a["name"] == clip["name"]), {"tracks": []})
        keys = [(t["path"].rsplit("/", 1)[-1], t["keys"]) for t in animation["tracks"] if t["type"] == 1]
        out.append({"file": job["file"], "settings": job.get("settings", "defaults"), "clip": clip["name"],
                    "fps": settings.get("animation/fps"), "optimizer": settings.get("animation/optimizer/enabled"),
                    "error": worst[0], "at": worst[1], "part": worst[2], "angle_deg": angle[0], "angle_at": angle[1],
                    "transform_keys": keys, "height": height})
    return out


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("project", help="a project godot_check.py --keep left")
    p.add_argument("--bound", type=float, help="page heights a part may be off (FAIL over it)")
    p.add_argument("--height", type=float, default=0.175, help="page height when the file states none (m)")
    p.add_argument("--json", metavar="OUT")
    args = p.parse_args(argv)
    with open(os.path.join(args.project, "pagecurl_jobs.json")) as f:
        jobs = json.load(f)["jobs"]
    with open(os.path.join(args.project, "pagecurl_settings.json")) as f:
        labels = json.load(f)
    failures, records = [], []
    for job in jobs:
        job["file"], job["settings"] = labels[job["res"]]
        if not os.path.exists(job["out"] + ".json"):
            continue
        with open(job["out"] + ".json") as f:
            if not json.load(f).get("loaded"):
                continue
        for r in job_figures(args.project, job, args.height):
            records.append(r)
            keys = ", ".join(f"{name} {count}" for name, count in r["transform_keys"])
            at = f" at {r['at']:.4f} s ({r['part']})" if r["at"] is not None else ""
            print(f"{os.path.basename(r['file'])} [{r['settings']}] {r['clip']}: node transforms off by {r['error']:.2e} "
                  f"page heights{at}, {r['angle_deg']:.3f} deg; Godot's transform keys: {keys or 'none'}")
            if args.bound is not None and not r["error"] <= args.bound:
                failures.append(f"FAIL {os.path.basename(r['file'])} [{r['settings']}] {r['clip']}: node transforms off by "
                                f"{r['error']:.2e} page heights{at}, over the bound {args.bound:g}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(records, f, indent=1)
    for line in failures:
        print(line)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
