"""Read and write the "shown" dump of notes/SHOWN.md: what a client shows of one clip of one
glTF file, one file NAME.shown per (glTF file, clip, settings).

  line 1: a JSON object and '\\n': format "pagecurl-shown 1", client, settings, file (absolute
          path), clip (the file's animation name, or animation_<i>), times (seconds from the
          clip's start, ascending), parts [{node, mesh, primitive, vertices}];
  then:   little-endian float32 x y z, for each time, for each part, for each vertex of the
          part's POSITION accessor in accessor order: its world position as shown (glTF axes).

A vertex the part's primitive does not use (its indices do not name it) is not shown by any
client; the judge reads only the vertices a primitive uses, so write NaN (or anything) there.

    from shown import write, read
    write("page.turn.shown", client="assimp 5.2.5", settings="defaults", file=path, clip="turn",
          times=times, parts=parts, positions=array)   # array (times, sum of vertices, 3)
    header, positions = read("page.turn.shown")        # positions as written, float32
"""

import json
import os

import numpy

FORMAT = "pagecurl-shown 1"


def write(path, *, client, settings, file, clip, times, parts, positions):
    """Write a dump; positions is (len(times), sum of the parts' vertices, 3). Written to a
    temporary name beside `path`, then renamed."""
    total = sum(int(p["vertices"]) for p in parts)
    positions = numpy.asarray(positions, dtype="<f4")
    if positions.shape != (len(times), total, 3):
        raise ValueError(f"{path}: positions are {positions.shape}, the header says {(len(times), total, 3)}")
    header = {"format": FORMAT, "client": client, "settings": settings, "file": os.path.abspath(file),
              "clip": clip, "times": [float(t) for t in times],
              "parts": [{"node": p["node"], "mesh": int(p["mesh"]), "primitive": int(p["primitive"]),
                         "vertices": int(p["vertices"])} for p in parts]}
    part = f"{path}.part"
    with open(part, "wb") as f:
        f.write(json.dumps(header).encode("utf-8") + b"\n")
        f.write(positions.tobytes())
    os.replace(part, path)


def read(path):
    """(header, positions (times, vertices, 3) float32), checked against each other."""
    with open(path, "rb") as f:
        data = f.read()
    end = data.find(b"\n")
    if end < 0:
        raise ValueError(f"{path}: no header line")
    header = json.loads(data[:end].decode("utf-8"))
    if header.get("format") != FORMAT:
        raise ValueError(f"{path}: format {header.get('format')!r}, not {FORMAT!r}")
    for key in ("client", "settings", "file", "clip", "times", "parts"):
        if key not in header:
            raise ValueError(f"{path}: the header has no {key!r}")
    times, parts = header["times"], header["parts"]
    if any(b <= a for a, b in zip(times, times[1:])):
        raise ValueError(f"{path}: the times are not ascending")
    total = sum(int(p["vertices"]) for p in parts)
    body = len(data) - end - 1
    if body != 12 * total * len(times):
        raise ValueError(f"{path}: {body} bytes of positions, {len(times)} times x {total} vertices need "
                         f"{12 * total * len(times)}")
    positions = numpy.frombuffer(data, dtype="<f4", offset=end + 1).reshape(len(times), total, 3)
    return header, positions


def slices(parts):
    """Each part's rows in a time's positions: [slice, ...]."""
    out, at = [], 0
    for p in parts:
        out.append(slice(at, at + int(p["vertices"])))
        at += int(p["vertices"])
    return out
