"""What a glTF file shows by the glTF 2.0 specification's own rules, in float64, without any
engine: the scene's nodes, each animation's channels sampled as the spec says, and the
world positions of every mesh primitive at any instant of any clip.

The spec (glTF 2.0, "Animations", "Morph Targets", "Transformations" and Appendix C):
  - a sampler's input holds increasing key times; before the first key the first value
    holds, after the last the last value;
  - STEP holds key k's value until key k + 1; LINEAR blends v_k and v_{k+1} by
    s = (t - t_k) / (t_{k+1} - t_k), and for rotations takes the spherical blend (slerp,
    along the shorter arc); CUBICSPLINE stores, key after key, in-tangent a_k, value v_k and
    out-tangent b_k, and gives the Hermite cubic
      (2s^3 - 3s^2 + 1) v_k + d (s^3 - 2s^2 + s) b_k + (-2s^3 + 3s^2) v_{k+1} + d (s^3 - s^2) a_{k+1},
    d = t_{k+1} - t_k, a rotation normalised afterwards;
  - a node's local matrix is T R S (or its `matrix`); a node's world matrix is its
    parents' times its own; an animated path replaces that path of the node's TRS;
  - a morphed position is POSITION + sum_i w_i target_i.POSITION, the weights being the
    animated ones, else node.weights, else mesh.weights, else zeros.

The file is read with GltfFile of scripts/pagecurl_blender.py (sparse accessors, with or
without a buffer view, as the spec defines them). That script is also a single-file Blender
add-on (README: In Blender), so its reader stays in it; outside Blender it is imported here
with stand-ins for the few bpy names its add-on class touches when the module loads.
"""

import math
import os
import sys
import types

import numpy

HERE = os.path.dirname(os.path.abspath(__file__))
SCRIPTS = os.path.dirname(HERE)
if SCRIPTS not in sys.path:
    sys.path.append(SCRIPTS)


def _import_pagecurl_blender():
    try:
        import bpy  # noqa: F401  (inside Blender: the real one)
    except ImportError:
        def prop(**_):
            return None

        bpy = types.ModuleType("bpy")
        bpy.types = types.SimpleNamespace(Operator=type("Operator", (), {}))
        bpy.props = types.SimpleNamespace(StringProperty=prop, IntProperty=prop, FloatProperty=prop)
        extras = types.ModuleType("bpy_extras")
        extras.io_utils = types.ModuleType("bpy_extras.io_utils")
        extras.io_utils.ImportHelper = type("ImportHelper", (), {})
        stand_ins = {"bpy": bpy, "bpy_extras": extras, "bpy_extras.io_utils": extras.io_utils}
        sys.modules.update(stand_ins)
        try:
            import pagecurl_blender
        finally:
            for name in stand_ins:
                del sys.modules[name]
        return pagecurl_blender
    import pagecurl_blender
    return pagecurl_blender


pagecurl_blender = _import_pagecurl_blender()
GltfFile = pagecurl_blender.GltfFile
TurnError = pagecurl_blender.TurnError
COMPONENTS, WIDTHS = pagecurl_blender.COMPONENTS, pagecurl_blender.WIDTHS  # numpy types, widths of accessors


# --------------------------------------------------------------------------
# Samplers
# --------------------------------------------------------------------------


def quaternion_matrix(q):
    """The rotation matrix of the (x, y, z, w) quaternion q, normalised first (glTF
    normalises a CUBICSPLINE rotation after the blend)."""
    x, y, z, w = numpy.asarray(q, dtype=numpy.float64) / numpy.linalg.norm(q)
    return numpy.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def cubic_spline(times, output, t):
    """glTF's CUBICSPLINE sampler at time t: output is (keys, 3, width) in-tangents, values,
    out-tangents; before the first key and after the last the end values hold."""
    if t <= times[0]:
        return output[0, 1]
    if t >= times[-1]:
        return output[-1, 1]
    k = int(numpy.searchsorted(times, t, side="right")) - 1
    dt = times[k + 1] - times[k]
    s = (t - times[k]) / dt
    s2, s3 = s * s, s * s * s
    return ((2 * s3 - 3 * s2 + 1) * output[k, 1] + dt * (s3 - 2 * s2 + s) * output[k, 2]
            + (-2 * s3 + 3 * s2) * output[k + 1, 1] + dt * (s3 - s2) * output[k + 1, 0])


def slerp(a, b, s):
    """The spherical blend of unit quaternions a and b (x, y, z, w), along the shorter arc."""
    d = float(numpy.dot(a, b))
    if d < 0:
        b, d = -b, -d
    if d > 1 - 1e-12:  # (nearly) the same rotation: the chord is the arc
        q = (1 - s) * a + s * b
        return q / numpy.linalg.norm(q)
    angle = math.acos(d)
    return (math.sin((1 - s) * angle) * a + math.sin(s * angle) * b) / math.sin(angle)


class Channel:
    """One animation channel: node, path ('translation', 'rotation', 'scale', 'weights'),
    interpolation, key times (seconds) and values ((keys, 3, width) for CUBICSPLINE, else
    (keys, width))."""

    def __init__(self, gltf, animation, channel):
        sampler = animation["samplers"][channel["sampler"]]
        self.sampler = channel["sampler"]
        self.node = channel["target"].get("node")
        self.path = channel["target"]["path"]
        self.interpolation = sampler.get("interpolation", "LINEAR")
        self.times = gltf.accessor(sampler["input"])[:, 0]
        flat = gltf.accessor(sampler["output"])
        if self.interpolation == "CUBICSPLINE":
            self.values = flat.reshape(len(self.times), 3, -1)
        else:
            self.values = flat.reshape(len(self.times), -1)

    def at(self, t):
        times, v = self.times, self.values
        if self.interpolation == "CUBICSPLINE":
            out = cubic_spline(times, v, t)
            return out / numpy.linalg.norm(out) if self.path == "rotation" else out
        if t <= times[0]:
            return v[0]
        if t >= times[-1]:
            return v[-1]
        k = int(numpy.searchsorted(times, t, side="right")) - 1
        if self.interpolation == "STEP":
            return v[k]
        s = (t - times[k]) / (times[k + 1] - times[k])
        if self.path == "rotation":
            return slerp(v[k], v[k + 1], s)
        return (1 - s) * v[k] + s * v[k + 1]


# --------------------------------------------------------------------------
# The scene
# --------------------------------------------------------------------------


class Scene:
    """A glTF file's default scene as the spec defines it: nodes, parents, clips, and the
    world positions of mesh primitives at any instant of a clip (or at rest)."""

    def __init__(self, path):
        self.path = os.path.abspath(path)
        self.gltf = gltf = GltfFile(path)
        doc = self.doc = gltf.doc
        self.nodes = doc.get("nodes") or []
        self.names = [n.get("name") for n in self.nodes]
        self.index_of = {name: i for i, name in enumerate(self.names) if name is not None}
        self.parent = {c: i for i, n in enumerate(self.nodes) for c in n.get("children", [])}
        scenes = doc.get("scenes") or [{}]
        scene = scenes[doc.get("scene", 0)]
        self.extras = (scene.get("extras") or {}).get("pagecurl") or {}
        self.roots = scene.get("nodes", [])
        self.clips = {}
        self.clip_names = []
        for i, animation in enumerate(doc.get("animations") or []):
            name = animation.get("name") or f"animation_{i}"
            self.clip_names.append(name)
            self.clips[name] = [Channel(gltf, animation, c) for c in animation.get("channels", [])]
        self._shapes = {}

    # ---- what the scene holds -------------------------------------------

    def in_scene(self):
        """Node indices of the default scene, parents before children."""
        out, todo = [], list(reversed(self.roots))
        while todo:
            n = todo.pop()
            out.append(n)
            todo.extend(reversed(self.nodes[n].get("children", [])))
        return out

    def mesh_parts(self):
        """Every (node, mesh, primitive) the default scene shows, in scene order."""
        return [(n, self.nodes[n]["mesh"], p) for n in self.in_scene() if "mesh" in self.nodes[n]
                for p in range(len(self.doc["meshes"][self.nodes[n]["mesh"]]["primitives"]))]

    def primitive(self, mesh, prim):
        return self.doc["meshes"][mesh]["primitives"][prim]

    def vertex_count(self, mesh, prim):
        return int(self.doc["accessors"][self.primitive(mesh, prim)["attributes"]["POSITION"]]["count"])

    def used(self, mesh, prim):
        """The vertices (of its POSITION accessor) a primitive's indices use, ascending."""
        key = ("used", mesh, prim)
        if key not in self._shapes:
            p = self.primitive(mesh, prim)
            if "indices" in p:
                self._shapes[key] = numpy.unique(self.gltf.accessor(p["indices"])[:, 0].astype(numpy.int64))
            else:
                self._shapes[key] = numpy.arange(self.vertex_count(mesh, prim))
        return self._shapes[key]

    def material_name(self, mesh, prim):
        m = self.primitive(mesh, prim).get("material")
        return (self.doc.get("materials") or [{}] * (m + 1))[m].get("name") if m is not None else None

    def base_and_deltas(self, mesh, prim):
        """(POSITION (n, 3), the targets' POSITION displacements (targets, n, 3)), float64."""
        key = ("shape", mesh, prim)
        if key not in self._shapes:
            p = self.primitive(mesh, prim)
            base = self.gltf.accessor(p["attributes"]["POSITION"])
            targets = [self.gltf.accessor(t["POSITION"]) if "POSITION" in t else numpy.zeros_like(base)
                       for t in p.get("targets") or []]
            deltas = numpy.stack(targets) if targets else numpy.zeros((0,) + base.shape)
            self._shapes[key] = (base, deltas)
        return self._shapes[key]

    def rest_weights(self, node):
        n = self.nodes[node]
        mesh = self.doc["meshes"][n["mesh"]]
        count = len(mesh["primitives"][0].get("targets") or [])
        return numpy.asarray(n.get("weights", mesh.get("weights", [0.0] * count)), dtype=numpy.float64)

    # ---- clips -------------------------------------------------------------

    def start(self, clip):
        """The clip's first key time: its time 0."""
        return min(float(c.times[0]) for c in self.clips[clip]) if self.clips[clip] else 0.0

    def duration(self, clip):
        channels = self.clips[clip]
        return max(float(c.times[-1]) for c in channels) - self.start(clip) if channels else 0.0

    def moved(self, clip):
        """Node indices the clip animates."""
        return {c.node for c in self.clips[clip]}

    def pose(self, clip, t):
        """The clip at t seconds from its start: {node: {path: value}} ({} for clip None)."""
        out = {}
        if clip is None:
            return out
        at = self.start(clip) + t
        for c in self.clips[clip]:
            out.setdefault(c.node, {})[c.path] = c.at(at)
        return out

    def local(self, node, pose):
        n = self.nodes[node]
        mine = pose.get(node, {})
        if "matrix" in n and not mine:
            return numpy.array(n["matrix"], dtype=numpy.float64).reshape(4, 4).T
        m = numpy.eye(4)
        m[:3, :3] = quaternion_matrix(mine.get("rotation", n.get("rotation", [0.0, 0.0, 0.0, 1.0])))
        m[:3, :3] = m[:3, :3] * numpy.asarray(mine.get("scale", n.get("scale", [1.0, 1.0, 1.0])))
        m[:3, 3] = mine.get("translation", n.get("translation", [0.0, 0.0, 0.0]))
        return m

    def world(self, node, pose):
        m = numpy.eye(4)
        while node is not None:
            m = self.local(node, pose) @ m
            node = self.parent.get(node)
        return m

    def ancestors(self, node):
        out = []
        while node is not None:
            out.append(node)
            node = self.parent.get(node)
        return out

    def shown(self, node, prim, pose, scale_weights=1.0):
        """World positions (n, 3) of primitive `prim` of node `node`'s mesh in `pose`, every
        vertex of its POSITION accessor, as the spec defines them (weights times
        `scale_weights`: 1 but for a deliberately wrong client)."""
        base, deltas = self.base_and_deltas(self.nodes[node]["mesh"], prim)
        w = pose.get(node, {}).get("weights")
        w = self.rest_weights(node) if w is None else w
        local = base + numpy.tensordot(scale_weights * w, deltas, axes=1) if len(deltas) else base
        m = self.world(node, pose)
        return local @ m[:3, :3].T + m[:3, 3]


# --------------------------------------------------------------------------
# pagecurl's layouts: a page or a book, which parts turn in a clip
# --------------------------------------------------------------------------

RATE_HZ = 240.0  # the instants a second a client plays (pagecurl's own measure)


def instants(scene, clip, rate=RATE_HZ):
    """The instants (seconds from the clip's start) a client plays a clip at, as pagecurl
    measures playback: `rate` a second over its duration, both ends included, and halfway
    between every two consecutive keys of each of its samplers. Sorted, duplicates
    (within 1e-9 s) once."""
    duration = scene.duration(clip)
    n = max(1, math.ceil(rate * duration - 1e-9))
    out = [duration * i / n for i in range(n + 1)]
    start = scene.start(clip)
    for sampler in {c.sampler: c for c in scene.clips[clip]}.values():
        out.extend(0.5 * (a + b) - start for a, b in zip(sampler.times[:-1], sampler.times[1:]))
    out.sort()
    return [t for i, t in enumerate(out) if i == 0 or t - out[i - 1] > 1e-9]


def is_book(scene):
    return "leaves" in scene.extras


def page_meta(scene):
    """mesh.extras.pagecurl of a page export (its first mesh), or {}."""
    meshes = scene.doc.get("meshes") or [{}]
    return (meshes[0].get("extras") or {}).get("pagecurl") or {}


def turning(scene, clip):
    """The leaves a clip turns, each as (label, parts [(node, prim)], turn time of clip time
    t as a function, leaf number or None): a page's clip turns the page (its node's
    primitives, turn time t); a book's turn_NNNN leaf N at t, back_NNNN leaf N at
    duration - t, riffle leaf j (0-based) of scene.extras.pagecurl.riffle at t - j x spacing
    held within 0 ... duration; open and close no leaf."""
    if not is_book(scene):
        node = next((c.node for c in scene.clips[clip] if c.path == "weights"), None)
        if node is None:
            return []
        parts = [(node, p) for p in range(len(scene.doc["meshes"][scene.nodes[node]["mesh"]]["primitives"]))]
        return [(scene.names[node] or f"node {node}", parts, lambda t: t, None)]
    duration = float(scene.extras.get("duration", scene.duration(clip)))
    kind, _, number = clip.partition("_")
    if kind in ("turn", "back") and number.isdigit():
        leaves = [(int(number), (lambda t: t) if kind == "turn" else (lambda t: duration - t))]
    elif clip == "riffle":
        r = scene.extras.get("riffle") or {}
        leaves = [(r["first"] + j, lambda t, s=j * float(r["spacing"]): min(max(t - s, 0.0), duration))
                  for j in range(int(r.get("leaves", 0)))]
    else:
        leaves = []
    out = []
    for leaf, at in leaves:
        sheet = scene.index_of.get(f"sheet_{leaf:04d}")
        parts = [(c, p) for c in (scene.nodes[sheet].get("children", []) if sheet is not None else [])
                 if "mesh" in scene.nodes[c] for p in range(len(scene.doc["meshes"][scene.nodes[c]["mesh"]]["primitives"]))]
        out.append((f"leaf {leaf}", parts, at, leaf))
    return out


def near_parts(scene, clip):
    """The parts worth recording for a clip: every part of a page; in a book, the leaves
    the clip turns and the leaves beside them, and every part outside the text block
    (covers, spine). (`all` parts of a 20-leaf book is 63 of them.)"""
    parts = scene.mesh_parts()
    if not is_book(scene):
        return parts
    leaves = {leaf for *_, leaf in turning(scene, clip) if leaf is not None}
    wanted = {leaf + d for leaf in leaves for d in (-1, 0, 1)}
    keep = []
    for node, mesh, prim in parts:
        leaf = next((int(scene.names[a][5:]) for a in scene.ancestors(node)
                     if (scene.names[a] or "").startswith("leaf_") and scene.names[a][5:].isdigit()), None)
        if leaf is None or leaf in wanted:
            keep.append((node, mesh, prim))
    return keep
