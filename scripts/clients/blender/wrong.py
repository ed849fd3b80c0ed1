"""Write a deliberately wrong copy of a .glb, for showing that a client check fails on it.

    /usr/bin/python3 scripts/clients/blender/wrong.py IN.glb OUT.glb --scale-weights 1.01
    /usr/bin/python3 scripts/clients/blender/wrong.py IN.glb OUT.glb --early CLIP:PATH:FACTOR

--scale-weights F multiplies every morph-weight output value of every animation (the values
a sparse accessor substitutes, or its dense data) by F: at every key the page shows F times
the key's deltas.
--early CLIP:PATH:FACTOR makes the samplers of clip CLIP that drive PATH (weights or
rotation) read key times of their own (an accessor added to the binary chunk): every key
but the first and the last at FACTOR times its time (below 1: early), so the clip keeps its
length; the other samplers (and clips) keep theirs.
Only what is named changes; the rest of the file is copied as it is.
"""

import argparse
import json
import struct
import sys

import numpy


def read_glb(path):
    with open(path, "rb") as f:
        data = f.read()
    if data[:4] != b"glTF":
        raise SystemExit(f"{path}: not a .glb")
    length, kind = struct.unpack_from("<II", data, 12)
    if kind != 0x4E4F534A:
        raise SystemExit(f"{path}: the first chunk is not JSON")
    doc = json.loads(data[20:20 + length])
    at = 20 + length
    size, kind = struct.unpack_from("<II", data, at)
    if kind != 0x004E4942:
        raise SystemExit(f"{path}: no binary chunk")
    return doc, bytearray(data[at + 8:at + 8 + size])


def write_glb(path, doc, binary):
    text = json.dumps(doc, separators=(",", ":")).encode("utf-8")
    text += b" " * (-len(text) % 4)
    binary = bytes(binary) + b"\0" * (-len(binary) % 4)
    total = 12 + 8 + len(text) + 8 + len(binary)
    with open(path, "wb") as f:
        f.write(struct.pack("<III", 0x46546C67, 2, total))
        f.write(struct.pack("<II", len(text), 0x4E4F534A) + text)
        f.write(struct.pack("<II", len(binary), 0x004E4942) + binary)


def float_view(doc, binary, view, offset, count):
    """A writable float32 numpy view of `count` floats of buffer view `view` (tightly packed)."""
    v = doc["bufferViews"][view]
    if v.get("byteStride") not in (None, 4):
        raise SystemExit(f"buffer view {view} is strided")
    start = v.get("byteOffset", 0) + offset
    return numpy.frombuffer(binary, dtype="<f4", count=count, offset=start)


def scale_weights(doc, binary, factor):
    done = set()
    for animation in doc.get("animations") or []:
        for channel in animation["channels"]:
            if channel["target"].get("path") != "weights":
                continue
            index = animation["samplers"][channel["sampler"]]["output"]
            if index in done:
                continue
            done.add(index)
            a = doc["accessors"][index]
            if a["componentType"] != 5126:
                raise SystemExit(f"accessor {index}: weights not float")
            if "bufferView" in a:
                values = float_view(doc, binary, a["bufferView"], a.get("byteOffset", 0), a["count"])
                values *= numpy.float32(factor)
            sparse = a.get("sparse")
            if sparse:
                what = sparse["values"]
                values = float_view(doc, binary, what["bufferView"], what.get("byteOffset", 0), sparse["count"])
                values *= numpy.float32(factor)
            print(f"accessor {index}: weights x {factor:g}")
    if not done:
        raise SystemExit("no animation drives morph weights")


def early(doc, binary, clip, path, factor):
    animations = [a for a in doc.get("animations") or [] if a.get("name") == clip]
    if not animations:
        raise SystemExit(f"no clip {clip!r}")
    animation = animations[0]
    samplers = sorted({c["sampler"] for c in animation["channels"] if c["target"].get("path") == path})
    if not samplers:
        raise SystemExit(f"clip {clip!r} drives no {path}")
    for s in samplers:
        sampler = animation["samplers"][s]
        old = doc["accessors"][sampler["input"]]
        if old["componentType"] != 5126 or "sparse" in old:
            raise SystemExit(f"accessor {sampler['input']}: key times not plain float")
        times = float_view(doc, binary, old["bufferView"], old.get("byteOffset", 0), old["count"]).copy()
        times[1:-1] *= numpy.float32(factor)
        binary.extend(b"\0" * (-len(binary) % 4))
        doc["bufferViews"].append({"buffer": 0, "byteOffset": len(binary), "byteLength": 4 * len(times)})
        binary.extend(times.astype("<f4").tobytes())
        doc["accessors"].append({"bufferView": len(doc["bufferViews"]) - 1, "componentType": 5126,
                                 "count": len(times), "type": "SCALAR",
                                 "min": [float(times.min())], "max": [float(times.max())]})
        sampler["input"] = len(doc["accessors"]) - 1
        print(f"{clip} sampler {s} ({path}): keys 2 .. {len(times) - 1} at {factor:g} x their times")
    doc["buffers"][0]["byteLength"] = len(binary) + (-len(binary) % 4)


def main():
    parser = argparse.ArgumentParser(description="Write a deliberately wrong copy of a .glb.")
    parser.add_argument("input", metavar="IN.glb")
    parser.add_argument("output", metavar="OUT.glb")
    parser.add_argument("--scale-weights", type=float, metavar="F")
    parser.add_argument("--early", metavar="CLIP:PATH:FACTOR")
    args = parser.parse_args()
    if (args.scale_weights is None) == (args.early is None):
        parser.error("give one of --scale-weights and --early")
    doc, binary = read_glb(args.input)
    if args.scale_weights is not None:
        scale_weights(doc, binary, args.scale_weights)
    else:
        clip, path, factor = args.early.rsplit(":", 2)
        early(doc, binary, clip, path, float(factor))
    write_glb(args.output, doc, binary)
    return 0


if __name__ == "__main__":
    sys.exit(main())
