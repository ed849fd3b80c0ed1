#!/usr/bin/python3
"""What Godot 3 shows of glTF files, recorded for the judge (scripts/clients/judge.py).

    python3 scripts/clients/godot/godot_check.py --out DIR FILE.glb... \
        [--settings animation/fps=60 [--settings ...]] [--no-defaults] \
        [--clips turn_0001,open] [--parts moved|all] [--one-folder] \
        [--godot godot3-server] [--keep PROJECT_DIR]

Every file is imported and played in one batch: one Godot editor start imports
them all, one Godot run plays them all.

1. A fresh project in a temporary folder. Each file is copied to a folder of its
   own, once for Godot's default import settings and once for each --settings
   group (comma-separated KEY=VALUE, Godot's .import keys and value syntax, e.g.
   `animation/fps=60,animation/optimizer/enabled=false`), which is written to the
   [params] section of the file's .import file before the import, as the Import
   dock writes it. --one-folder puts the files of a group in one folder, as a user
   who drops them into one folder gets them (material files are named after the
   materials there, so two files' "paper front" meet).
2. `godot3-server -v --path PROJECT -e` with the editor plugin of addon/: the
   editor imports every new file at start-up; the plugin ends the editor when
   every file has been through the importer. The import log is split per file
   (each import ends on its "Saving scene to: res://.import/FILE-MD5.scn" line, or
   on the "Cannot open file" line of the scene a failed import did not write).
3. `godot3-server --path PROJECT -s res://pagecurl_dump.gd` (dump.gd): for every
   file, the imported scene's nodes, meshes (base and blend-shape vertex arrays),
   materials and animation tracks; for every clip asked for (default: all), on a
   fresh instance of the scene, AnimationPlayer.seek(t, true) at every instant at
   240 Hz from 0 to the clip's length and halfway between the file's keys (read
   here from the file), and after each seek every MeshInstance's global transform
   and blend-shape values.
4. Here: every vertex as Godot 3's renderer places it. Godot 3 keeps a glTF
   morph target as a blend shape holding absolute positions and marks the mesh
   BLEND_SHAPE_MODE_NORMALIZED; its renderers (GLES3 transform feedback, GLES2
   on the CPU) blend base x (1 - sum of the weights) + sum of weight x shape, in
   float32; a mesh in RELATIVE mode gets base + sum of weight x shape. Then the
   MeshInstance's global transform. Godot's axes are glTF's (Y up, metres, no
   conversion). Each primitive is a surface of the node's mesh, in order; a
   surface whose vertices are not the accessor's in order is mapped back by each
   vertex's positions in the base and every shape, and a vertex Godot dropped or
   merged fails the run.

Writes per (file, settings): DIR/NAME.SETTINGS.CLIP.shown (notes/SHOWN.md) for
each clip, and DIR/NAME.SETTINGS.godot.json, the record of what Godot made of
the file: the settings Godot stored, import errors and warnings, the node names
Godot gave (`book` renamed `book 2`), material resource names and paths, every
animation's tracks with their key counts and key times. Prints one line per
(file, settings); a file Godot did not import, a clip it did not play or a part it
did not keep prints `FAIL ...` and the exit status is 1.

--parts moved (the default) dumps the parts a clip's channels move (the nodes it
targets and the mesh nodes below them); --parts all every mesh node of the scene.
"""

import argparse
import base64
import hashlib
import json
import math
import os
import re
import shutil
import signal
import struct
import subprocess
import sys
import tempfile
import time

import numpy

HERE = os.path.dirname(os.path.abspath(__file__))
RATE = 240.0
SHOWN_FORMAT = "pagecurl-shown 1"

# Godot 3.2 says these on every start on this machine; they are not about any file.
NOISE = (
    'Condition "p_ptr == __null" is true.',
    "Invalid locale 'C'",
    "Unsupported locale 'C'",
)

COMPONENTS = {5120: "i1", 5121: "u1", 5122: "<i2", 5123: "<u2", 5125: "<u4", 5126: "<f4"}
WIDTHS = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}


class CheckError(Exception):
    pass


# --------------------------------------------------------------------------
# The file, read by the glTF 2.0 spec
# --------------------------------------------------------------------------


class Gltf:
    """A .glb or .gltf: its JSON, its accessors as the spec reads them (a sparse
    accessor without a buffer view starts from zeros) and its node tree."""

    def __init__(self, path):
        self.path = path
        with open(path, "rb") as f:
            data = f.read()
        self.binary = None
        if data[:4] == b"glTF":
            length, kind = struct.unpack_from("<II", data, 12)
            if kind != 0x4E4F534A:
                raise CheckError(f"{path}: the first GLB chunk is not JSON")
            self.doc = json.loads(data[20:20 + length].decode("utf-8"))
            at = 20 + length
            if at + 8 <= len(data):
                size, kind = struct.unpack_from("<II", data, at)
                if kind == 0x004E4942:
                    self.binary = data[at + 8:at + 8 + size]
        else:
            self.doc = json.loads(data.decode("utf-8"))
        self._buffers = {}
        self.nodes = self.doc.get("nodes") or []
        self.parent = {}
        for i, node in enumerate(self.nodes):
            for child in node.get("children") or []:
                self.parent[child] = i
        scenes = self.doc.get("scenes") or []
        scene = scenes[self.doc.get("scene", 0)] if scenes else {}
        self.roots = list(scene.get("nodes") or [i for i in range(len(self.nodes)) if i not in self.parent])

    def uris(self):
        """The relative URIs the file reads (buffers and images), to copy beside it."""
        out = []
        for item in (self.doc.get("buffers") or []) + (self.doc.get("images") or []):
            uri = item.get("uri")
            if uri and not uri.startswith("data:"):
                out.append(uri)
        return out

    def buffer(self, index):
        if index not in self._buffers:
            uri = self.doc["buffers"][index].get("uri")
            if uri is None:
                if self.binary is None:
                    raise CheckError(f"{self.path}: buffer {index} has no data")
                self._buffers[index] = self.binary
            elif uri.startswith("data:"):
                self._buffers[index] = base64.b64decode(uri.split(",", 1)[1])
            else:
                from urllib.parse import unquote
                with open(os.path.join(os.path.dirname(self.path), unquote(uri)), "rb") as f:
                    self._buffers[index] = f.read()
        return self._buffers[index]

    def _view(self, view_index, offset, count, dtype, width):
        view = self.doc["bufferViews"][view_index]
        data = self.buffer(view["buffer"])
        start = view.get("byteOffset", 0) + offset
        item = numpy.dtype(dtype).itemsize
        stride = view.get("byteStride") or item * width
        if count and start + stride * (count - 1) + item * width > len(data):
            raise CheckError(f"{self.path}: buffer view {view_index} is shorter than its accessor")
        return numpy.ndarray((count, width), dtype=dtype, buffer=data, offset=start, strides=(stride, item))

    def accessor(self, index):
        a = self.doc["accessors"][index]
        dtype, width, count = COMPONENTS[a["componentType"]], WIDTHS[a["type"]], a["count"]
        if "bufferView" in a:
            out = self._view(a["bufferView"], a.get("byteOffset", 0), count, dtype, width).astype(numpy.float64)
        else:
            out = numpy.zeros((count, width))
        sparse = a.get("sparse")
        if sparse:
            n = sparse["count"]
            where, what = sparse["indices"], sparse["values"]
            idx = self._view(where["bufferView"], where.get("byteOffset", 0), n,
                             COMPONENTS[where["componentType"]], 1)[:, 0].astype(numpy.int64)
            out[idx] = self._view(what["bufferView"], what.get("byteOffset", 0), n, dtype, width)
        if a.get("normalized"):
            top = {"i1": 127.0, "u1": 255.0, "<i2": 32767.0, "<u2": 65535.0}[dtype]
            out = numpy.maximum(-1.0, out / top)
        return out

    def clip_names(self):
        return [a.get("name") or f"animation_{i}" for i, a in enumerate(self.doc.get("animations") or [])]

    def clip(self, name):
        for i, a in enumerate(self.doc.get("animations") or []):
            if (a.get("name") or f"animation_{i}") == name:
                return a
        raise CheckError(f"{self.path}: no clip {name!r}")

    def descendants(self, node):
        out, todo = [], [node]
        while todo:
            n = todo.pop()
            out.append(n)
            todo.extend(reversed(self.nodes[n].get("children") or []))
        return out

    def mesh_nodes(self, under=None):
        nodes = []
        for root in (under if under is not None else self.roots):
            nodes.extend(n for n in self.descendants(root) if "mesh" in self.nodes[n])
        return sorted(set(nodes))


def instants(gltf, animation):
    """The instants (seconds from the clip's start) a clip is played at, as pagecurl measures
    playback: 240 a second over its duration (n = ceil(240 x duration) even steps, both ends)
    and halfway between every two consecutive keys of each of its samplers; duplicates within
    1e-9 s once. Returns (instants, the clip's first key time)."""
    inputs = [gltf.accessor(s["input"])[:, 0] for s in animation.get("samplers") or []]
    if not inputs:
        return [0.0], 0.0
    start = min(float(i[0]) for i in inputs)
    duration = max(float(i[-1]) for i in inputs) - start
    n = max(1, math.ceil(RATE * duration - 1e-9))
    out = [duration * k / n for k in range(n + 1)]
    for times in {tuple(i) for i in inputs}:
        out.extend(0.5 * (a + b) - start for a, b in zip(times[:-1], times[1:]))
    out.sort()
    return [t for k, t in enumerate(out) if k == 0 or t - out[k - 1] > 1e-9], start


# --------------------------------------------------------------------------
# The project and the two Godot runs
# --------------------------------------------------------------------------


def godot_version(godot):
    out = subprocess.run([godot, "--version"], capture_output=True, text=True, timeout=60).stdout.strip()
    m = re.match(r"(\d+\.\d+(?:\.\d+)?)", out)
    if not m:
        raise CheckError(f"{godot} --version said {out!r}")
    return m.group(1), out


def parse_settings(text):
    pairs = []
    for item in text.split(","):
        item = item.strip()
        if not item:
            continue
        key, eq, value = item.partition("=")
        if not eq or not key.strip():
            raise CheckError(f"--settings: {item!r} is not KEY=VALUE")
        pairs.append((key.strip(), value.strip()))
    return pairs


def settings_slug(pairs):
    """A file-name part for a settings group: "defaults", "fps=60+optimizer-enabled=false"."""
    if not pairs:
        return "defaults"
    words = []
    for key, value in pairs:
        key = key[len("animation/"):] if key.startswith("animation/") else key
        words.append(re.sub(r"[^A-Za-z0-9=.+-]", "-", f"{key.replace('/', '-')}={value.strip(chr(34))}"))
    return "+".join(words)


def env_for(project_home):
    env = dict(os.environ)
    # The editor keeps its settings under the user's config folder: keep it in the temporary one.
    for key, sub in (("HOME", "home"), ("XDG_CONFIG_HOME", "home/.config"),
                     ("XDG_DATA_HOME", "home/.local/share"), ("XDG_CACHE_HOME", "home/.cache")):
        env[key] = os.path.join(project_home, sub)
        os.makedirs(env[key], exist_ok=True)
    return env


def run_godot(cmd, log_path, env, timeout, expect_kill=False):
    start = time.monotonic()
    with open(log_path, "wb") as log:
        proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=env, start_new_session=True)
        try:
            code = proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            raise CheckError(f"{' '.join(cmd)} did not finish in {timeout} s (log: {log_path})")
    elapsed = time.monotonic() - start
    if code != 0 and not (expect_kill and code == -signal.SIGKILL):
        raise CheckError(f"{' '.join(cmd)} exited with {code} (log: {log_path})")
    with open(log_path, "rb") as f:
        return f.read().decode("utf-8", "replace"), elapsed


def messages(lines):
    """(kind, text) for every ERROR / WARNING / SCRIPT ERROR of a Godot log, its
    'At:' line joined; the start-up noise left out."""
    out = []
    for i, line in enumerate(lines):
        m = re.match(r"^(ERROR|WARNING|SCRIPT ERROR): (.*)$", line)
        if not m:
            continue
        text = m.group(2)
        if i + 1 < len(lines) and lines[i + 1].lstrip().startswith("At:"):
            text += " (" + lines[i + 1].strip() + ")"
        if any(n in text for n in NOISE):
            continue
        out.append((i, m.group(1), text))
    return out


def split_import_log(text, jobs):
    """The import log's errors and warnings per job (by res:// path), and those
    that belong to no file."""
    lines = text.splitlines()
    by_hash = {}
    for job in jobs:
        by_hash[(os.path.basename(job["res"]), hashlib.md5(job["res"].encode()).hexdigest())] = job["res"]
    ends = []
    closed = set()
    for i, line in enumerate(lines):
        m = (re.search(r"Saving scene to: res://\.import/(.+)-([0-9a-f]{32})\.scn", line)
             or re.search(r"Cannot open file 'res://\.import/(.+)-([0-9a-f]{32})\.scn'", line))
        if m:
            res = by_hash.get((m.group(1), m.group(2)))
            if res is not None:
                ends.append((i, res, res in closed))
                closed.add(res)
    per = {job["res"]: [] for job in jobs}
    loose = []
    for i, kind, text in messages(lines):
        mine = re.search(r"res://\.import/(.+)-([0-9a-f]{32})\.scn", text)
        if mine and by_hash.get((mine.group(1), mine.group(2))):
            per[by_hash[(mine.group(1), mine.group(2))]].append({"kind": kind, "text": text})
            continue
        owner = next((res for at, res, again in ends if at >= i and not again), None)
        (per[owner] if owner else loose).append({"kind": kind, "text": text})
    return per, loose


def read_import_file(path):
    """The sections of a Godot .import file: {section: {key: value text}}."""
    out, section = {}, None
    if not os.path.exists(path):
        return out
    with open(path, encoding="utf-8") as f:
        for line in f:
            line = line.rstrip("\n")
            m = re.match(r"^\[(.+)\]$", line)
            if m:
                section = out.setdefault(m.group(1), {})
            elif "=" in line and section is not None:
                key, _, value = line.partition("=")
                section[key] = value
    return out


def settings_kept(params):
    """The .import [params], less the unused animation/clip_N slots (Godot writes 256)."""
    try:
        used = int(params.get("animation/clips/amount", "0"))
    except ValueError:
        used = 256
    out = {}
    for key, value in params.items():
        m = re.match(r"animation/clip_(\d+)/", key)
        if m and int(m.group(1)) > used:
            continue
        out[key] = value
    return out


def copy_asset(gltf, src, folder):
    dest = os.path.join(folder, os.path.basename(src))
    if os.path.exists(dest):
        raise CheckError(f"{src}: a file of the same name is already in {folder} (--one-folder needs distinct names)")
    shutil.copyfile(src, dest)
    from urllib.parse import unquote
    for uri in gltf.uris():
        rel = unquote(uri)
        if os.path.isabs(rel) or rel.startswith(".."):
            raise CheckError(f"{src}: reads {uri!r}, outside its folder")
        target = os.path.join(folder, rel)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        if not os.path.exists(target):
            shutil.copyfile(os.path.join(os.path.dirname(src), rel), target)
    return dest


PROJECT = """config_version=4

[application]

config/name="pagecurl client check"

[editor_plugins]

enabled=PoolStringArray( "pagecurl_import" )
"""


# --------------------------------------------------------------------------
# What Godot shows
# --------------------------------------------------------------------------


class Dump:
    def __init__(self, stem):
        with open(stem + ".json", encoding="utf-8") as f:
            self.rec = json.load(f)
        with open(stem + ".bin", "rb") as f:
            self.blob = f.read()

    def array(self, at, count, dtype="<f4", width=1):
        return numpy.frombuffer(self.blob, dtype=dtype, count=count * width, offset=at).reshape(count, width)


def map_nodes(gltf, dump):
    """glTF node index -> Godot node index: the scene root Godot makes holds the
    glTF scene's root nodes in order (then the AnimationPlayer), each node its
    children in the file's order."""
    nodes = dump.rec["nodes"]
    mapping, problems = {}, []

    def kids(i):
        return [c for c in nodes[i]["children"] if nodes[c]["class"] != "AnimationPlayer"]

    def match(gltf_list, godot_list, where):
        if len(gltf_list) != len(godot_list):
            problems.append(f"{where}: the file has {len(gltf_list)} child nodes, Godot {len(godot_list)}")
            by_name = {nodes[g]["name"]: g for g in godot_list}
            pairs = [(n, by_name.get(gltf.nodes[n].get("name"))) for n in gltf_list]
        else:
            pairs = list(zip(gltf_list, godot_list))
        for n, g in pairs:
            if g is None:
                problems.append(f"node {n} ({gltf.nodes[n].get('name')!r}) is not in Godot's scene")
                continue
            mapping[n] = g
            match(gltf.nodes[n].get("children") or [], kids(g), f"node {n}")

    match(gltf.roots, kids(0), "the scene")
    return mapping, problems


def vertex_map(base_file, shapes_file, base_godot, shapes_godot):
    """Index into Godot's surface vertices of each accessor vertex, or raise."""
    n = len(base_file)
    if len(base_godot) == n and numpy.abs(base_godot - base_file).max(initial=0.0) <= 1e-6 and all(
            numpy.abs(sg - sf).max(initial=0.0) <= 1e-6 for sg, sf in zip(shapes_godot, shapes_file)):
        return numpy.arange(n), "identity"
    if len(base_godot) < n:
        raise CheckError(f"Godot keeps {len(base_godot)} of the accessor's {n} vertices (dropped or merged)")
    # Each vertex by its place in the base and in every shape, rounded to 1e-6 m.
    def keys(base, shapes):
        stack = numpy.concatenate([base] + list(shapes), axis=1)
        return [tuple(r) for r in numpy.round(stack / 1e-6).astype(numpy.int64)]
    godot_at = {}
    for i, k in enumerate(keys(base_godot, shapes_godot)):
        godot_at.setdefault(k, i)
    out, missing = numpy.empty(n, dtype=numpy.int64), 0
    for i, k in enumerate(keys(base_file, shapes_file)):
        if k in godot_at:
            out[i] = godot_at[k]
        else:
            missing += 1
    if missing:
        raise CheckError(f"{missing} of {n} accessor vertices are nowhere among Godot's")
    if len(set(out.tolist())) < n:
        raise CheckError("two accessor vertices fall on one of Godot's (merged)")
    return out, "mapped by position"


class Surface:
    def __init__(self, dump, mesh, s):
        surf = mesh["surfaces"][s]
        v = surf["vertices"]
        self.base = dump.array(surf["vertex_at"], v, width=3).astype(numpy.float32)
        self.shapes = numpy.stack([dump.array(at, c, width=3) for at, c in zip(surf["shapes_at"], surf["shape_vertices"])]
                                  ).astype(numpy.float32) if surf["shapes_at"] else numpy.zeros((0, v, 3), numpy.float32)
        self.mode = mesh["mode"]


def compose(surface, weights, transforms, order):
    """(times, vertices, 3) world positions as Godot 3 draws them: NORMALIZED mode
    (0) base x (1 - sum w) + sum w x shape, RELATIVE (1) base + sum w x shape, in
    float32, then the global transform."""
    w = weights.astype(numpy.float32)
    base = surface.base[order]
    if len(surface.shapes):
        shapes = surface.shapes[:, order]
        base_weight = (numpy.float32(1.0) - w.sum(axis=1, dtype=numpy.float32)) if surface.mode == 0 \
            else numpy.ones(len(w), numpy.float32)
        blend = (w @ shapes.reshape(len(shapes), -1)).reshape(len(w), len(order), 3)
        local = base[None] * base_weight[:, None, None] + blend
    else:
        local = numpy.broadcast_to(base, (len(w),) + base.shape)
    m = transforms.astype(numpy.float64)
    basis = m[:, :9].reshape(-1, 3, 3)  # rows: Godot's basis.x, basis.y, basis.z (its columns)
    return numpy.matmul(local.astype(numpy.float64), basis) + m[:, None, 9:12]


def write_shown(path, header, frames):
    with open(path + ".part", "wb") as f:
        f.write(json.dumps(header).encode("utf-8") + b"\n")
        f.write(numpy.ascontiguousarray(frames, dtype="<f4").tobytes())
    os.replace(path + ".part", path)


# --------------------------------------------------------------------------
# The batch
# --------------------------------------------------------------------------


def parse_args(argv):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("files", nargs="+", metavar="FILE")
    p.add_argument("--out", required=True, help="folder for the .shown dumps and records")
    p.add_argument("--settings", action="append", default=[],
                   help="an import of every file with these .import settings (KEY=VALUE,...); repeat for more")
    p.add_argument("--no-defaults", action="store_true", help="leave out the import with Godot's defaults")
    p.add_argument("--clips", default="", help="comma-separated clip names (default: every clip of each file)")
    p.add_argument("--parts", choices=("moved", "all"), default="moved")
    p.add_argument("--one-folder", action="store_true", help="the files of a settings group share one folder")
    p.add_argument("--godot", default="godot3-server")
    p.add_argument("--keep", metavar="DIR", help="build the project in DIR (must not exist) and keep it")
    p.add_argument("--timeout", type=float, default=1800.0, help="seconds for each Godot run")
    return p.parse_args(argv)


def main(argv):
    args = parse_args(argv)
    version, version_text = godot_version(args.godot)
    client = f"godot {version}"
    groups = ([] if args.no_defaults else [[]]) + [parse_settings(s) for s in args.settings]
    if not groups:
        raise CheckError("--no-defaults and no --settings: nothing to import")
    wanted = [c for c in args.clips.split(",") if c]
    os.makedirs(args.out, exist_ok=True)
    out_dir = os.path.abspath(args.out)

    if args.keep:
        os.makedirs(args.keep)
        project = os.path.abspath(args.keep)
    else:
        project = tempfile.mkdtemp(prefix="pagecurl-godot-")
    try:
        return run_batch(args, client, version_text, groups, wanted, project, out_dir)
    finally:
        if not args.keep:
            shutil.rmtree(project, ignore_errors=True)


def run_batch(args, client, version_text, groups, wanted, project, out_dir):
    t0 = time.monotonic()
    files = [os.path.abspath(f) for f in args.files]
    gltfs = [Gltf(f) for f in files]
    stems = []
    for f in files:
        stem = os.path.splitext(os.path.basename(f))[0]
        n, base = 2, stem
        while stem in stems:
            stem, n = f"{base}-{n}", n + 1
        stems.append(stem)

    addon = os.path.join(project, "addons", "pagecurl_import")
    os.makedirs(addon)
    for name in ("plugin.cfg", "plugin.gd"):
        shutil.copyfile(os.path.join(HERE, "addon", name), os.path.join(addon, name))
    shutil.copyfile(os.path.join(HERE, "dump.gd"), os.path.join(project, "pagecurl_dump.gd"))
    with open(os.path.join(project, "project.godot"), "w") as f:
        f.write(PROJECT)
    dumps = os.path.join(project, "dumps")
    os.makedirs(dumps)

    jobs = []
    for g, pairs in enumerate(groups):
        for i, (path, gltf) in enumerate(zip(files, gltfs)):
            folder_name = f"g{g}" if args.one_folder else f"g{g}_f{i}"
            folder = os.path.join(project, folder_name)
            os.makedirs(folder, exist_ok=True)
            dest = copy_asset(gltf, path, folder)
            if pairs:
                with open(dest + ".import", "w") as f:
                    f.write("[params]\n\n" + "".join(f"{k}={v}\n" for k, v in pairs))
            names = gltf.clip_names()
            clips = [c for c in names if not wanted or c in wanted]
            played = []
            for c in clips:
                times, start = instants(gltf, gltf.clip(c))
                played.append({"name": c, "times": times, "seek": [start + t for t in times]})
            jobs.append({"res": f"res://{folder_name}/{os.path.basename(path)}", "out": os.path.join(dumps, f"j{len(jobs)}"),
                         "file": path, "group": g, "index": i,
                         "settings": ",".join(f"{k}={v}" for k, v in pairs) or "defaults",
                         "clips": played})
    with open(os.path.join(project, "pagecurl_jobs.json"), "w") as f:
        json.dump({"jobs": [{"res": j["res"], "out": j["out"],
                             "clips": [{"name": c["name"], "times": c["seek"]} for c in j["clips"]]} for j in jobs]}, f)
    with open(os.path.join(project, "pagecurl_settings.json"), "w") as f:
        json.dump({j["res"]: [j["file"], j["settings"]] for j in jobs}, f)
    env = env_for(os.path.join(project, ".home"))
    t_setup = time.monotonic() - t0

    import_log, t_import = run_godot([args.godot, "-v", "--path", project, "-e"],
                                     os.path.join(project, "import.log"), env, args.timeout, expect_kill=True)
    done_path = os.path.join(project, "pagecurl_imported.json")
    if not os.path.exists(done_path):
        raise CheckError(f"the editor ended before the import plugin was done (log: {project}/import.log)")
    with open(done_path) as f:
        done = json.load(f)
    per_file, loose = split_import_log(import_log, jobs)

    dump_log, t_dump = run_godot([args.godot, "--path", project, "-s", "res://pagecurl_dump.gd"],
                                 os.path.join(project, "dump.log"), env, args.timeout)
    dump_messages = [{"kind": k, "text": t} for _, k, t in messages(dump_log.splitlines())]

    t1 = time.monotonic()
    failures = []
    for job in jobs:
        failures += finish_job(args, client, version_text, job, gltfs[job["index"]], stems[job["index"]],
                               per_file[job["res"]], done, project, out_dir)
    for m in loose:
        print(f"godot import log, not tied to a file: {m['kind']}: {m['text']}")
    for m in dump_messages:
        print(f"godot run log: {m['kind']}: {m['text']}")
        if m["kind"] == "SCRIPT ERROR":
            failures.append(f"FAIL the dump script: {m['text']}")
    for log in ("import.log", "dump.log"):
        shutil.copyfile(os.path.join(project, log), os.path.join(out_dir, f"godot-{log}"))
    t_compose = time.monotonic() - t1
    timing = {"files": len(files), "imports": len(jobs), "setup_s": round(t_setup, 2), "import_s": round(t_import, 2),
              "run_s": round(t_dump, 2), "compose_s": round(t_compose, 2), "total_s": round(time.monotonic() - t0, 2)}
    with open(os.path.join(out_dir, "godot-batch.json"), "w") as f:
        json.dump({"client": client, "version": version_text, "timing": timing,
                   "import_log_loose": loose, "run_log": dump_messages}, f, indent=1)
    print(f"godot batch: {len(files)} files, {len(jobs)} imports: import {t_import:.1f} s, run {t_dump:.1f} s, "
          f"composing {t_compose:.1f} s, total {timing['total_s']:.1f} s")
    for line in failures:
        print(line)
    return 1 if failures else 0


def finish_job(args, client, version_text, job, gltf, stem, import_messages, done, project, out_dir):
    failures = []
    settings = job["settings"]
    slug = settings_slug(parse_settings(settings) if settings != "defaults" else [])
    label = f"{os.path.basename(job['file'])} [{settings}]"
    import_file = read_import_file(os.path.join(project, job["res"][len("res://"):] + ".import"))
    scn = (import_file.get("remap") or {}).get("path", "").strip('"')
    imported = bool(scn) and os.path.exists(os.path.join(project, scn[len("res://"):]))
    record = {"client": client, "version": version_text, "settings": settings, "file": job["file"],
              "res": job["res"], "import": {"imported": imported, "scene": scn or None,
                                            "still_waiting": job["res"] in done.get("waiting", []),
                                            "params": settings_kept(import_file.get("params", {})),
                                            "messages": import_messages}}
    name = f"{stem}.{slug}"
    try:
        dump = Dump(job["out"]) if os.path.exists(job["out"] + ".json") else None
    except (OSError, ValueError) as e:
        dump = None
        record["dump_error"] = str(e)
    if not imported or dump is None or not dump.rec.get("loaded"):
        first = next((m["text"] for m in import_messages if m["kind"] == "ERROR"), "no error in the log")
        failures.append(f"FAIL {label}: Godot did not import it ({first})")
        write_record(out_dir, name, record)
        print(f"{client} {label}: not imported; {len(import_messages)} errors and warnings")
        return failures

    rec = dump.rec
    mapping, problems = map_nodes(gltf, dump)
    nodes = rec["nodes"]
    record["root"] = nodes[0]["name"]
    record["nodes"] = [{"gltf": n, "name": gltf.nodes[n].get("name"), "godot_path": nodes[g]["path"],
                        "godot_name": nodes[g]["name"], "godot_class": nodes[g]["class"]}
                       for n, g in sorted(mapping.items())]
    renamed = [(r["name"], r["godot_name"]) for r in record["nodes"] if r["name"] is not None and r["name"] != r["godot_name"]]
    record["renamed"] = [{"file": a, "godot": b} for a, b in renamed]
    record["node_problems"] = problems
    for p in problems:
        failures.append(f"FAIL {label}: {p}")
    record["meshes"] = [{"name": m["name"], "path": m["path"], "class": m["class"], "blend_shape_mode":
                         {0: "NORMALIZED", 1: "RELATIVE"}.get(m["mode"], m["mode"]), "blend_shapes": len(m["shapes"]),
                         "surfaces": [{"vertices": s["vertices"], "indices": s["indices"], "primitive": s["primitive"],
                                       "format": s["format"], "material": s["material"], "override": s["override"]}
                                      for s in m["surfaces"]]} for m in rec["meshes"]]
    materials = sorted({(s["material"] or {}).get("path") or "(none)" for m in rec["meshes"] for s in m["surfaces"]})
    record["materials"] = materials
    animations = []
    for a in rec["animations"]:
        tracks = []
        for t in a["tracks"]:
            times = dump.array(t["times_at"], t["keys"])[:, 0].astype(float) if t["keys"] else numpy.zeros(0)
            gaps = numpy.diff(times)
            tracks.append({"path": t["path"], "type": {0: "value", 1: "transform", 2: "method", 3: "bezier",
                                                         4: "audio", 5: "animation"}.get(t["type"], t["type"]),
                           "interpolation": {0: "nearest", 1: "linear", 2: "cubic"}.get(t["interpolation"], t["interpolation"]),
                           "keys": t["keys"], "times": [round(float(x), 7) for x in times] if t["keys"] <= 2000 else None,
                           "first": float(times[0]) if len(times) else None, "last": float(times[-1]) if len(times) else None,
                           "smallest_gap": float(gaps.min()) if len(gaps) else None,
                           "largest_gap": float(gaps.max()) if len(gaps) else None})
        animations.append({"name": a["name"], "length": a["length"], "loop": a["loop"], "tracks": tracks,
                           "tracks_without_keys": sum(1 for t in tracks if t["keys"] == 0)})
    record["animations"] = animations
    godot_anims = {a["name"] for a in animations}

    # Parts and how Godot keeps their vertices.
    instance_of = {g: k for k, g in enumerate(rec["instances"])}
    surfaces, part_problems, kept = {}, [], {}
    for n in gltf.mesh_nodes():
        g = mapping.get(n)
        mesh_index = gltf.nodes[n]["mesh"]
        prims = gltf.doc["meshes"][mesh_index]["primitives"]
        if g is None or g not in instance_of or nodes[g].get("mesh", -1) < 0:
            part_problems.append(f"mesh node {n} ({gltf.nodes[n].get('name')!r}) is no MeshInstance with a mesh in Godot")
            continue
        mesh = rec["meshes"][nodes[g]["mesh"]]
        if len(mesh["surfaces"]) != len(prims):
            part_problems.append(f"mesh node {n}: {len(prims)} primitives, Godot {len(mesh['surfaces'])} surfaces")
            continue
        for p, prim in enumerate(prims):
            key = (nodes[g]["mesh"], p)
            if key not in kept:
                kept[key] = Surface(dump, mesh, p)
            surface = kept[key]
            base_file = gltf.accessor(prim["attributes"]["POSITION"])
            shapes_file = [base_file + gltf.accessor(t["POSITION"]) if "POSITION" in t else base_file
                           for t in prim.get("targets") or []]
            if len(shapes_file) != len(surface.shapes):
                part_problems.append(f"mesh node {n} primitive {p}: {len(shapes_file)} targets, "
                                     f"Godot {len(surface.shapes)} blend shapes")
                continue
            try:
                order, how = vertex_map(base_file, shapes_file, surface.base, surface.shapes)
            except CheckError as e:
                part_problems.append(f"mesh node {n} ({gltf.nodes[n].get('name')!r}) primitive {p}: {e}")
                continue
            surfaces[(n, p)] = (surface, order, how, instance_of[g], len(mesh["shapes"]))
    record["part_problems"] = part_problems
    record["vertex_order"] = sorted({v[2] for v in surfaces.values()})
    for p in part_problems:
        failures.append(f"FAIL {label}: {p}")

    # Per-instance layout of a played clip's values: 12 transform floats, then the shapes.
    widths = [12 + (len(rec["meshes"][nodes[g]["mesh"]]["shapes"]) if nodes[g].get("mesh", -1) >= 0 else 0)
              for g in rec["instances"]]
    starts = numpy.concatenate([[0], numpy.cumsum(widths)]).astype(int)
    record["clips"] = []
    for clip, played in zip(job["clips"], rec["clips"]):
        entry = {"clip": clip["name"], "godot": clip["name"] if clip["name"] in godot_anims else None,
                 "times": len(clip["times"]), "played": played.get("played", False)}
        record["clips"].append(entry)
        if not entry["played"]:
            failures.append(f"FAIL {label}: clip {clip['name']!r} is not an animation of Godot's "
                            f"(it has {sorted(godot_anims)[:6]}...)")
            continue
        animation = gltf.clip(clip["name"])
        if args.parts == "all":
            part_nodes = gltf.mesh_nodes()
        else:
            targets = sorted({c["target"]["node"] for c in animation.get("channels") or [] if "node" in c.get("target", {})})
            part_nodes = gltf.mesh_nodes(targets)
        values = dump.array(played["values_at"], played["values"])[:, 0] if played["values"] else numpy.zeros(0)
        per_time = int(starts[-1])
        if len(values) != per_time * len(clip["times"]):
            failures.append(f"FAIL {label}: clip {clip['name']!r}: {len(values)} values, not {per_time} x {len(clip['times'])}")
            continue
        values = values.reshape(len(clip["times"]), per_time)
        parts, frames = [], []
        for n in part_nodes:
            for p, _prim in enumerate(gltf.doc["meshes"][gltf.nodes[n]["mesh"]]["primitives"]):
                if (n, p) not in surfaces:
                    continue
                surface, order, _how, k, shape_count = surfaces[(n, p)]
                block = values[:, starts[k]:starts[k + 1]]
                frames.append(compose(surface, block[:, 12:12 + shape_count], block[:, :12], order))
                parts.append({"node": gltf.nodes[n].get("name"), "mesh": gltf.nodes[n]["mesh"], "primitive": p,
                              "vertices": len(order)})
        if not parts:
            failures.append(f"FAIL {label}: clip {clip['name']!r} moves no part Godot kept")
            continue
        header = {"format": SHOWN_FORMAT, "client": client, "settings": settings, "file": job["file"],
                  "clip": clip["name"], "times": clip["times"], "parts": parts}
        shown = os.path.join(out_dir, f"{name}.{clip['name']}.shown")
        write_shown(shown, header, numpy.concatenate(frames, axis=1))
        entry["shown"] = shown
        entry["position_after_last_seek"] = played.get("position_after")
    write_record(out_dir, name, record)

    clip_words = []
    for a in animations[:3]:
        keys = [t["keys"] for t in a["tracks"]]
        clip_words.append(f"{a['name']}: {len(keys)} tracks, {a['tracks_without_keys']} without keys, "
                          f"keys {min(keys) if keys else 0}..{max(keys) if keys else 0}")
    more = f" (+{len(animations) - 3} more)" if len(animations) > 3 else ""
    errors = sum(1 for m in import_messages if m["kind"] == "ERROR")
    print(f"{client} {label}: root {record['root']!r}; {len(animations)} clips{more}; " + "; ".join(clip_words)
          + f"; renamed {', '.join(f'{a!r}->{b!r}' for a, b in renamed) or 'none'}; materials {', '.join(materials)}; "
          f"{errors} import errors; vertices {'/'.join(record['vertex_order'])}; "
          f"{sum(1 for c in record['clips'] if c.get('shown'))} dumps")
    return failures


def write_record(out_dir, name, record):
    path = os.path.join(out_dir, f"{name}.godot.json")
    with open(path + ".part", "w") as f:
        json.dump(record, f, indent=1)
    os.replace(path + ".part", path)


if __name__ == "__main__":
    try:
        sys.exit(main(sys.argv[1:]))
    except CheckError as e:
        print(f"FAIL {e}", file=sys.stderr)
        sys.exit(1)
