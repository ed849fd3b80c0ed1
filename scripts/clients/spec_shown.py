"""Write the .shown dumps (notes/SHOWN.md) that a client following the glTF 2.0 spec to the
letter would write: what the file says, computed in float64 by scripts/clients/gltf_spec.py,
at the instants every client check plays (240 Hz over the clip, both ends included, and
halfway between every two consecutive keys of each of the clip's samplers). A harness can
compare its own dump with these; scripts/clients/judge.py must find no gap between them and
the file.

    /usr/bin/python3 scripts/clients/spec_shown.py FILE.glb... -o OUTDIR
        [--clip NAME]... [--parts near|all] [--wrong weights|early|linear-rotations]

  -o OUTDIR      where OUTDIR/<file stem>.<clip>.spec.shown go (created if missing)
  --clip NAME    a clip to write (repeatable; `all` for every clip). Default: a page's every
                 clip; a book's turn_0001, its middle leaf's turn, back_0001 and riffle.
  --parts        `near` (default): a page's every part; a book's turning leaves, the leaves
                 beside them and what is outside the text block (covers, spine); `all`
                 every part of the scene (63 in a 20-leaf book: 0.5 GB a clip).
  --wrong KIND   a deliberately wrong client, to see the judge fail: `weights` shows every
                 morph weight times 1.01; `early` plays the clip's rotation keys (a page,
                 which has none: its weights keys) one key spacing early;
                 `linear-rotations` plays CUBICSPLINE rotations as the slerp between their
                 key values, tangents dropped (what assimp gives an engine). Written as
                 <stem>.<clip>.spec-wrong-KIND.shown.
"""

import argparse
import os
import sys

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import numpy  # noqa: E402

import gltf_spec  # noqa: E402
import shown  # noqa: E402

CLIENT = "spec (scripts/clients/spec_shown.py)"


def default_clips(scene):
    if not gltf_spec.is_book(scene):
        return list(scene.clip_names)
    leaves = int(scene.extras["leaves"])
    want = ["turn_0001", f"turn_{max(1, (leaves + 1) // 2):04d}", "back_0001", "riffle"]
    return [c for c in dict.fromkeys(want) if c in scene.clips]


def pose_at(scene, clip, t, wrong=None):
    """The clip's pose at t; `early`: its rotation channels (else its weights channels) at
    t + their first key spacing, as if every key came one spacing early; `linear-rotations`:
    its CUBICSPLINE rotations slerped between their key values."""
    pose = scene.pose(clip, t)
    if wrong == "linear-rotations":
        at = scene.start(clip) + t
        for c in scene.clips[clip]:
            if c.path == "rotation" and c.interpolation == "CUBICSPLINE":
                times, v = c.times, c.values[:, 1]
                k = min(max(int(numpy.searchsorted(times, at, side="right")) - 1, 0), len(times) - 2)
                s = min(max((at - times[k]) / (times[k + 1] - times[k]), 0.0), 1.0)
                pose[c.node]["rotation"] = gltf_spec.slerp(v[k], v[k + 1], s)
    if wrong == "early":
        channels = scene.clips[clip]
        path = "rotation" if any(c.path == "rotation" for c in channels) else "weights"
        start = scene.start(clip)
        for c in channels:
            if c.path == path and len(c.times) > 1:
                pose[c.node][path] = c.at(start + t + float(c.times[1] - c.times[0]))
    return pose


def positions(scene, clip, times, parts, wrong=None):
    """(times, sum of the parts' vertices, 3): every part's vertices at every time, float64."""
    scale = 1.01 if wrong == "weights" else 1.0
    out = []
    for t in times:
        pose = pose_at(scene, clip, t, wrong)
        out.append(numpy.concatenate([scene.shown(node, prim, pose, scale) for node, _, prim in parts]))
    return numpy.stack(out)


def part_rows(scene, parts):
    return [{"node": scene.names[n], "mesh": m, "primitive": p, "vertices": scene.vertex_count(m, p)}
            for n, m, p in parts]


def write_clip(scene, clip, path, parts="near", wrong=None):
    chosen = scene.mesh_parts() if parts == "all" else gltf_spec.near_parts(scene, clip)
    times = gltf_spec.instants(scene, clip)
    shown.write(path, client=CLIENT + (f", wrong: {wrong}" if wrong else ""), settings="defaults",
                file=scene.path, clip=clip, times=times, parts=part_rows(scene, chosen),
                positions=positions(scene, clip, times, chosen, wrong))
    return path, len(times), len(chosen)


def main(argv):
    parser = argparse.ArgumentParser(prog="spec_shown.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("files", nargs="+", metavar="FILE.glb")
    parser.add_argument("-o", "--out", required=True, metavar="OUTDIR")
    parser.add_argument("--clip", action="append", default=[])
    parser.add_argument("--parts", choices=("near", "all"), default="near")
    parser.add_argument("--wrong", choices=("weights", "early", "linear-rotations"))
    args = parser.parse_args(argv)
    os.makedirs(args.out, exist_ok=True)
    for path in args.files:
        scene = gltf_spec.Scene(path)
        clips = (scene.clip_names if "all" in args.clip else args.clip) or default_clips(scene)
        stem = os.path.splitext(os.path.basename(path))[0]
        for clip in clips:
            if clip not in scene.clips:
                print(f"spec_shown: {path} has no clip {clip!r}", file=sys.stderr)
                return 1
            tag = f"spec-wrong-{args.wrong}" if args.wrong else "spec"
            out, n, k = write_clip(scene, clip, os.path.join(args.out, f"{stem}.{clip}.{tag}.shown"),
                                   args.parts, args.wrong)
            print(f"wrote {out}: {n} instants, {k} parts")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
