"""Rewrite how a .glb stores its animations' outputs, to see what importers make of each
storage. The animation means the same in every variant (same values by the glTF spec).

    /usr/bin/python3 scripts/clients/variants.py IN.glb OUT.glb --dense-weights
    /usr/bin/python3 scripts/clients/variants.py IN.glb OUT.glb --sparse-zero-view

  --dense-weights     every sparse accessor an animation sampler outputs (pagecurl's weights:
                      sparse, without a buffer view) becomes a plain accessor of its values in
                      a buffer view of its own
  --sparse-zero-view  every such sparse accessor without a buffer view gets one, filled with
                      zeros, as its base (the sparse values still replace their elements)

Buffer views nothing uses any more are dropped and the binary chunk is packed again (4-byte
aligned), so the file stays valid: check it with `npm ci --prefix scripts/validator` and
`node scripts/validator/validate.mjs OUT.glb`. Only a .glb with one buffer (its binary chunk)
and no compression extension is taken. Prints what it changed.
"""

import argparse
import json
import os
import struct
import sys

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import numpy  # noqa: E402

from gltf_spec import COMPONENTS, WIDTHS, GltfFile  # noqa: E402


def sampled_sparse(doc):
    """Indices of the sparse accessors some animation sampler outputs."""
    return sorted({s["output"] for a in doc.get("animations") or [] for s in a.get("samplers") or []
                   if "sparse" in doc["accessors"][s["output"]]})


def rewrite(gltf, mode):
    """The new JSON document and binary chunk, and lines saying what changed."""
    doc = json.loads(json.dumps(gltf.doc))
    if len(doc.get("buffers") or []) != 1 or "uri" in doc["buffers"][0] or gltf.binary is None:
        raise ValueError("only a .glb whose one buffer is its binary chunk is taken")
    if doc.get("extensionsUsed"):
        raise ValueError(f"extensions {doc['extensionsUsed']} are not rewritten")
    views = doc.setdefault("bufferViews", [])
    extra = []  # (view index, bytes) of new views, appended after the existing data
    said = []
    for index in sampled_sparse(doc):
        a = doc["accessors"][index]
        dtype, width = COMPONENTS[a["componentType"]], WIDTHS[a["type"]]
        size = numpy.dtype(dtype).itemsize * width * a["count"]
        if a["componentType"] != 5126:
            raise ValueError(f"accessor {index} is not float: not rewritten")
        if mode == "dense":
            values = gltf.accessor(index).astype(dtype)  # the spec's values, in the accessor's type
            data = values.tobytes()
            del a["sparse"]
            a.pop("byteOffset", None)
            said.append(f"accessor {index}: sparse ({'with' if 'bufferView' in gltf.doc['accessors'][index] else 'without'} "
                        f"a buffer view, {gltf.doc['accessors'][index]['sparse']['count']} values) -> dense, {a['count']} values")
        elif "bufferView" not in a:
            data = bytes(size)
            said.append(f"accessor {index}: sparse without a buffer view -> sparse over a zero-filled buffer view "
                        f"of {size} bytes")
        else:
            continue
        views.append({"buffer": 0, "byteLength": len(data)})
        a["bufferView"] = len(views) - 1
        extra.append((len(views) - 1, data))
    # Keep the views something uses, renumbered, packed in their order.
    used = set()
    for a in doc.get("accessors") or []:
        used.add(a.get("bufferView"))
        for part in ("indices", "values"):
            used.add((a.get("sparse") or {}).get(part, {}).get("bufferView"))
    used |= {i.get("bufferView") for i in doc.get("images") or []}
    used.discard(None)
    new_of, out, blob = {}, [], bytearray()
    extra = dict(extra)
    for i, view in enumerate(views):
        if i not in used:
            said.append(f"buffer view {i} (unused now) dropped")
            continue
        data = extra[i] if i in extra else gltf.binary[view.get("byteOffset", 0): view.get("byteOffset", 0) + view["byteLength"]]
        blob += bytes(-len(blob) % 4)
        view = dict(view, byteOffset=len(blob), byteLength=len(data))
        if view["byteOffset"] == 0:
            del view["byteOffset"]
        blob += data
        new_of[i] = len(out)
        out.append(view)
    blob += bytes(-len(blob) % 4)
    doc["bufferViews"] = out
    for a in doc.get("accessors") or []:
        if "bufferView" in a:
            a["bufferView"] = new_of[a["bufferView"]]
        for part in ("indices", "values"):
            if "sparse" in a:
                a["sparse"][part]["bufferView"] = new_of[a["sparse"][part]["bufferView"]]
    for image in doc.get("images") or []:
        if "bufferView" in image:
            image["bufferView"] = new_of[image["bufferView"]]
    doc["buffers"][0]["byteLength"] = len(blob)
    return doc, bytes(blob), said


def write_glb(path, doc, blob):
    text = json.dumps(doc, separators=(",", ":")).encode("utf-8")
    text += b" " * (-len(text) % 4)
    total = 12 + 8 + len(text) + 8 + len(blob)
    part = f"{path}.part"
    with open(part, "wb") as f:
        f.write(struct.pack("<III", 0x46546C67, 2, total))
        f.write(struct.pack("<II", len(text), 0x4E4F534A) + text)
        f.write(struct.pack("<II", len(blob), 0x004E4942) + blob)
    os.replace(part, path)


def main(argv):
    parser = argparse.ArgumentParser(prog="variants.py", description=__doc__.split("\n\n")[0])
    parser.add_argument("input", metavar="IN.glb")
    parser.add_argument("output", metavar="OUT.glb")
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--dense-weights", dest="mode", action="store_const", const="dense")
    mode.add_argument("--sparse-zero-view", dest="mode", action="store_const", const="zero-view")
    args = parser.parse_args(argv)
    gltf = GltfFile(args.input)
    try:
        doc, blob, said = rewrite(gltf, args.mode)
    except ValueError as error:
        print(f"variants.py: {args.input}: {error}", file=sys.stderr)
        return 1
    if not said:
        print(f"variants.py: {args.input}: no sparse animation output to rewrite", file=sys.stderr)
        return 1
    write_glb(args.output, doc, blob)
    for line in said:
        print(f"{args.output}: {line}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
