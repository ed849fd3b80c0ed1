"""Deliberately wrong books, for showing that the client checks of `pagecurl book` can fail.

    python3 scripts/book_break.py IN.glb OUT.glb --retarget "turn_0006:sheet_0006 front:sheet_0001 front"
    python3 scripts/book_break.py IN.glb OUT.glb --add-channel turn_0003:rotation:leaf_0005
    python3 scripts/book_break.py IN.glb OUT.glb --add-channel "turn_0003:weights:sheet_0005 rim"
    python3 scripts/book_break.py IN.glb OUT.glb --output-of turn_0001:weights:back_0001
    python3 scripts/book_break.py IN.glb OUT.glb --input-of "riffle:sheet_0004 front:sheet_0003 front"

A leaf's clip drives its pivot's rotation (one channel) and the morph weights of its three
parts, `sheet_NNNN front`, `back` and `rim` (three channels sharing one sampler).

--retarget CLIP:NODE:OTHER  the channels of animation CLIP that drive node NODE drive node
                           OTHER instead (turn_0006's front curling leaf 1's front, as
                           three.js did when the plain leaves shared one mesh)
--add-channel CLIP:PATH:NODE  animation CLIP also drives NODE's PATH (rotation or weights),
                           with the sampler that drives PATH of the clip's own nodes
--output-of CLIP:PATH:OTHER  the sampler that drives PATH in animation CLIP reads its values
                           from the output accessor of OTHER's sampler for PATH (turn_0001's
                           weights from back_0001's: the leaf curls as if turning back)
--input-of CLIP:NODE:OTHER  in animation CLIP, the samplers that drive node NODE read their
                           times from the input accessor of the sampler that drives OTHER's
                           same property (riffle leaf 4's curl keyed at leaf 3's times: it
                           curls a spacing early, while its pivot turns on time)

Only the GLB's JSON chunk changes (its binary chunk is copied as it is); the edit is
repeatable. Exit status 0 on success, 2 when the file or the edit does not fit.
"""

import argparse
import json
import struct
import sys

JSON_CHUNK, BIN_CHUNK = 0x4E4F534A, 0x004E4942


def fail(message):
    print(f"book_break.py: {message}", file=sys.stderr)
    sys.exit(2)


def read_glb(path):
    with open(path, "rb") as f:
        data = f.read()
    if len(data) < 20 or data[:4] != b"glTF":
        fail(f"{path}: not a .glb")
    length, kind = struct.unpack_from("<II", data, 12)
    if kind != JSON_CHUNK:
        fail(f"{path}: the first chunk is not JSON")
    return json.loads(data[20:20 + length].decode("utf-8")), data[20 + length:]


def write_glb(path, doc, rest):
    text = json.dumps(doc, separators=(",", ":")).encode("utf-8")
    text += b" " * (-len(text) % 4)  # chunks are 4-byte aligned; JSON pads with spaces
    total = 12 + 8 + len(text) + len(rest)
    with open(path, "wb") as f:
        f.write(struct.pack("<4sII", b"glTF", 2, total))
        f.write(struct.pack("<II", len(text), JSON_CHUNK))
        f.write(text)
        f.write(rest)


PATHS = ("rotation", "weights", "translation", "scale")


def parse_edit(text, paths=True):
    """CLIP:PATH:NODE (paths) or CLIP:NODE:OTHER; node names may hold spaces, not colons."""
    parts = text.split(":")
    if len(parts) != 3 or (paths and parts[1] not in PATHS):
        fail(f"{text!r}: give " + (f"CLIP:PATH:NODE, PATH one of {', '.join(PATHS)}" if paths else "CLIP:NODE:OTHER"))
    return parts


def animation_named(doc, clip):
    animations = [a for a in doc.get("animations", []) if a.get("name") == clip]
    if len(animations) != 1:
        fail(f"the file has {len(animations)} animations named {clip!r}")
    return animations[0]


def node_named(doc, name):
    nodes = [i for i, n in enumerate(doc.get("nodes", [])) if n.get("name") == name]
    if len(nodes) != 1:
        fail(f"the file has {len(nodes)} nodes named {name!r}")
    return nodes[0]


def sampler_of(animation, path):
    """The one sampler that drives PATH in the animation (a leaf's three parts share theirs)."""
    samplers = {c["sampler"] for c in animation["channels"] if c["target"].get("path") == path}
    if len(samplers) != 1:
        fail(f"{animation.get('name')} drives {path} with {len(samplers)} samplers")
    return samplers.pop()


def channels_on(animation, clip, node, name):
    """The channels of `animation` (clip `clip`) on node `node` (named `name`); fails if none."""
    channels = [c for c in animation["channels"] if c["target"].get("node") == node]
    if not channels:
        fail(f"{clip} drives nothing of {name!r}")
    return channels


def main(argv):
    parser = argparse.ArgumentParser(description="Write a deliberately wrong copy of a pagecurl book (.glb).")
    parser.add_argument("input")
    parser.add_argument("output")
    parser.add_argument("--retarget", action="append", default=[], metavar="CLIP:NODE:OTHER")
    parser.add_argument("--add-channel", action="append", default=[], metavar="CLIP:PATH:NODE")
    parser.add_argument("--output-of", action="append", default=[], metavar="CLIP:PATH:OTHER")
    parser.add_argument("--input-of", action="append", default=[], metavar="CLIP:NODE:OTHER")
    args = parser.parse_args(argv)
    if not (args.retarget or args.add_channel or args.output_of or args.input_of):
        fail("nothing to change: give --retarget, --add-channel, --output-of or --input-of")
    doc, rest = read_glb(args.input)
    for edit in args.retarget:
        clip, name, other = parse_edit(edit, paths=False)
        animation, node, to = animation_named(doc, clip), node_named(doc, name), node_named(doc, other)
        for channel in channels_on(animation, clip, node, name):
            channel["target"]["node"] = to
    for edit in args.add_channel:
        clip, path, name = parse_edit(edit)
        animation, node = animation_named(doc, clip), node_named(doc, name)
        animation["channels"].append({"sampler": sampler_of(animation, path), "target": {"node": node, "path": path}})
    for edit in args.output_of:
        clip, path, other = parse_edit(edit)
        mine, theirs = animation_named(doc, clip), animation_named(doc, other)
        sampler = mine["samplers"][sampler_of(mine, path)]
        source = theirs["samplers"][sampler_of(theirs, path)]
        if doc["accessors"][sampler["output"]]["count"] != doc["accessors"][source["output"]]["count"]:
            fail(f"{clip}'s and {other}'s {path} samplers have outputs of different lengths")
        sampler["output"] = source["output"]
    for edit in args.input_of:
        clip, name, other = parse_edit(edit, paths=False)
        animation, node, source = animation_named(doc, clip), node_named(doc, name), node_named(doc, other)
        for channel in channels_on(animation, clip, node, name):
            path = channel["target"].get("path")
            theirs = {c["sampler"] for c in animation["channels"]
                      if c["target"].get("node") == source and c["target"].get("path") == path}
            if len(theirs) != 1:
                fail(f"{clip} drives {path} of {other!r} with {len(theirs)} samplers")
            given = animation["samplers"][theirs.pop()]["input"]
            sampler = animation["samplers"][channel["sampler"]]
            if doc["accessors"][sampler["input"]]["count"] != doc["accessors"][given]["count"]:
                fail(f"{clip}'s samplers for {name!r} and {other!r} have inputs of different lengths")
            sampler["input"] = given
    write_glb(args.output, doc, rest)


if __name__ == "__main__":
    main(sys.argv[1:])
