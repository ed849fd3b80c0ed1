#!/usr/bin/python3
"""Deliberately wrong copies of a .glb, for showing that a client check can fail.

    /usr/bin/python3 scripts/clients/godot/wrong.py IN.glb OUT.glb --scale-weights 1.01
    /usr/bin/python3 scripts/clients/godot/wrong.py IN.glb OUT.glb --early weights
    /usr/bin/python3 scripts/clients/godot/wrong.py IN.glb OUT.glb --early rotation

--scale-weights F   every morph weight an animation sampler outputs is F times the file's
                    (the plain values of a dense output, the sparse values of a sparse one)
--early PATH        every sampler that drives PATH (weights, rotation, translation, scale)
                    shows each key's value one key early: key k holds key k + 1's value
                    (and tangents), the last key keeps its own

The key times and everything else stay; only the values in the binary chunk change, in
place, so the file stays as valid as it was. Prints what it changed; exit status 2 when the
file has nothing to change or is not a .glb whose one buffer is its binary chunk.
"""

import argparse
import json
import struct
import sys

import numpy

WIDTHS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4}


def fail(message):
    print(f"wrong.py: {message}", file=sys.stderr)
    sys.exit(2)


def read_glb(path):
    with open(path, "rb") as f:
        data = bytearray(f.read())
    if data[:4] != b"glTF":
        fail(f"{path}: not a .glb")
    length, kind = struct.unpack_from("<II", data, 12)
    if kind != 0x4E4F534A:
        fail(f"{path}: the first chunk is not JSON")
    doc = json.loads(bytes(data[20:20 + length]).decode("utf-8"))
    at = 20 + length
    size, kind = struct.unpack_from("<II", data, at)
    if kind != 0x004E4942 or len(doc.get("buffers") or []) != 1 or "uri" in doc["buffers"][0]:
        fail(f"{path}: only a .glb whose one buffer is its binary chunk is taken")
    return doc, data, at + 8


def floats(doc, data, bin_at, view, offset, count, width):
    """A writable (count, width) float32 view of the file's bytes."""
    v = doc["bufferViews"][view]
    start = bin_at + v.get("byteOffset", 0) + offset
    stride = v.get("byteStride") or 4 * width
    return numpy.ndarray((count, width), dtype="<f4", buffer=data, offset=start, strides=(stride, 4))


def outputs(doc, path):
    """The output accessors of the samplers that drive `path`, once each."""
    found = []
    for animation in doc.get("animations") or []:
        for channel in animation.get("channels") or []:
            if channel.get("target", {}).get("path") == path:
                sampler = animation["samplers"][channel["sampler"]]
                item = (sampler["output"], sampler.get("interpolation", "LINEAR"), sampler["input"])
                if item not in found:
                    found.append(item)
    return found


def scale_weights(doc, data, bin_at, factor):
    said = []
    for index, _, _ in outputs(doc, "weights"):
        a = doc["accessors"][index]
        if a["componentType"] != 5126:
            fail(f"accessor {index} is not float")
        if "bufferView" in a:
            values = floats(doc, data, bin_at, a["bufferView"], a.get("byteOffset", 0), a["count"], 1)
            values *= numpy.float32(factor)
        if "sparse" in a:
            s = a["sparse"]["values"]
            values = floats(doc, data, bin_at, s["bufferView"], s.get("byteOffset", 0), a["sparse"]["count"], 1)
            values *= numpy.float32(factor)
        said.append(f"accessor {index}: weights x {factor:g}")
    return said


def early(doc, data, bin_at, path):
    said = []
    for index, interpolation, times in outputs(doc, path):
        a = doc["accessors"][index]
        if "bufferView" not in a or "sparse" in a or a["componentType"] != 5126:
            fail(f"accessor {index}: only a dense float output is shifted")
        keys = doc["accessors"][times]["count"]
        per_key = a["count"] // keys * WIDTHS[a["type"]]
        values = floats(doc, data, bin_at, a["bufferView"], a.get("byteOffset", 0), a["count"], WIDTHS[a["type"]])
        flat = values.reshape(keys, -1) if values.flags["C_CONTIGUOUS"] else None
        if flat is None or flat.shape[1] != per_key:
            fail(f"accessor {index}: interleaved outputs are not shifted")
        flat[:-1] = flat[1:].copy()
        said.append(f"accessor {index} ({interpolation}, {keys} keys): each key holds the next key's {path}")
    return said


def main(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("input")
    p.add_argument("output")
    p.add_argument("--scale-weights", type=float)
    p.add_argument("--early", choices=("weights", "rotation", "translation", "scale"))
    args = p.parse_args(argv)
    doc, data, bin_at = read_glb(args.input)
    said = []
    if args.scale_weights is not None:
        said += scale_weights(doc, data, bin_at, args.scale_weights)
    if args.early:
        said += early(doc, data, bin_at, args.early)
    if not said:
        fail(f"{args.input}: nothing to change")
    with open(args.output, "wb") as f:
        f.write(data)
    for line in said:
        print(f"{args.output}: {line}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
