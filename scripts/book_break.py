"""Deliberately wrong books, for showing that the client checks of `pagecurl book` can fail.

    python3 scripts/book_break.py IN.glb OUT.glb --retarget turn_0001:weights:sheet_0002
    python3 scripts/book_break.py IN.glb OUT.glb --add-channel turn_0003:rotation:leaf_0005
    python3 scripts/book_break.py IN.glb OUT.glb --output-of turn_0001:weights:back_0001

--retarget CLIP:PATH:NODE  the channel of animation CLIP that drives PATH (rotation or
                           weights) drives node NODE instead
--add-channel CLIP:PATH:NODE  animation CLIP also drives NODE's PATH, with the sampler that
                           drives PATH of the clip's own node
--output-of CLIP:PATH:OTHER  the sampler that drives PATH in animation CLIP reads its values
                           from the output accessor of OTHER's sampler for PATH (turn_0001's
                           weights from back_0001's: the leaf curls as if turning back)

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


def parse_edit(text):
    parts = text.split(":")
    if len(parts) != 3 or parts[1] not in ("rotation", "weights", "translation", "scale"):
        fail(f"{text!r}: give CLIP:PATH:NODE, PATH one of rotation, weights, translation, scale")
    return parts


def find_clip(doc, clip, path):
    animations = [a for a in doc.get("animations", []) if a.get("name") == clip]
    if len(animations) != 1:
        fail(f"the file has {len(animations)} animations named {clip!r}")
    channels = [c for c in animations[0]["channels"] if c["target"].get("path") == path]
    if len(channels) != 1:
        fail(f"{clip} has {len(channels)} channels driving {path}")
    return animations[0]["samplers"][channels[0]["sampler"]]


def find(doc, clip, path, node):
    animations = [a for a in doc.get("animations", []) if a.get("name") == clip]
    if len(animations) != 1:
        fail(f"the file has {len(animations)} animations named {clip!r}")
    nodes = [i for i, n in enumerate(doc.get("nodes", [])) if n.get("name") == node]
    if len(nodes) != 1:
        fail(f"the file has {len(nodes)} nodes named {node!r}")
    channels = [c for c in animations[0]["channels"] if c["target"].get("path") == path]
    if len(channels) != 1:
        fail(f"{clip} has {len(channels)} channels driving {path}")
    return animations[0], channels[0], nodes[0]


def main(argv):
    parser = argparse.ArgumentParser(description="Write a deliberately wrong copy of a pagecurl book (.glb).")
    parser.add_argument("input")
    parser.add_argument("output")
    parser.add_argument("--retarget", action="append", default=[], metavar="CLIP:PATH:NODE")
    parser.add_argument("--add-channel", action="append", default=[], metavar="CLIP:PATH:NODE")
    parser.add_argument("--output-of", action="append", default=[], metavar="CLIP:PATH:OTHER")
    args = parser.parse_args(argv)
    if not (args.retarget or args.add_channel or args.output_of):
        fail("nothing to change: give --retarget, --add-channel or --output-of")
    doc, rest = read_glb(args.input)
    for edit in args.retarget:
        _, channel, node = find(doc, *parse_edit(edit))
        channel["target"]["node"] = node
    for edit in args.add_channel:
        animation, channel, node = find(doc, *parse_edit(edit))
        animation["channels"].append({"sampler": channel["sampler"], "target": {"node": node, "path": channel["target"]["path"]}})
    for edit in args.output_of:
        clip, path, other = parse_edit(edit)
        sampler, source = find_clip(doc, clip, path), find_clip(doc, other, path)
        if doc["accessors"][sampler["output"]]["count"] != doc["accessors"][source["output"]]["count"]:
            fail(f"{clip}'s and {other}'s {path} samplers have outputs of different lengths")
        sampler["output"] = source["output"]
    write_glb(args.output, doc, rest)


if __name__ == "__main__":
    main(sys.argv[1:])
