"""Check that Blender (3.4 to 5.0) imports a whole book (`pagecurl book`) with every clip an
action, and shows each clip's leaf as the exact turn at the clip's keys.

Run it with Blender, from the project root, after writing a book and the exact turn of
one of its leaves (the same page, a key every 1/240 s, held):

    pagecurl book -o out/book.glb --pages 12 --open-at 5
    pagecurl export -o out/exact.glb --frames 241 --fps 240 --interpolation step
    blender --background --factory-startup --python-exit-code 1 \
        --python scripts/blender/book_check.py -- --glb out/book.glb --reference out/exact.glb
    python scripts/blender/book_check.py -- --glb out/book.glb --reference out/exact.glb   # bpy

The export takes the book's --turn, --grid, --size/--paper, --thickness, --direction and
--orientation, and --frames/--fps that cover the book's --duration (241 at 240 fps for one
second). Everything after the lone `--` belongs to this script. It exits 0 when every
check passes and 1 when any fails (scripts/blender/pagecurl_check.py main(), which also
runs many checks in one launch: `-- --jobs FILE`).

The book is opened as a user would: Blender's factory scene is emptied and the file goes
through Blender's own glTF importer (File > Import > glTF 2.0) with its default settings,
at the factory scene's 24 fps. That importer makes one object per glTF node, named after
it, and for every animation and every node the animation moves, one action named
`<animation>_<object>`: `turn_0001_leaf_0001` (the pivot's rotation, an object action)
and `turn_0001_sheet_0001 front`, `... back`, `... rim` (the morph weights of the leaf's
three parts, each an action on its part mesh's shape keys). A leaf is the three part
objects under its sheet (an empty): `sheet_0001 front`, `sheet_0001 back` and
`sheet_0001 rim`, each a mesh of one primitive (the plain leaves' parts share three meshes
in the file, a printed side has its own); every node the file animates gets its own copy
of its mesh, so each part's shape keys are its own. Each action sits on a muted NLA track
named after its animation on its object (or shape keys); the first animation's actions are
left active. Key time t is Blender frame t x 24. That is Blender 3.4's importer (and
4.2's); from 4.4 actions are layered, and 5.0's importer makes one action per animation,
named after it (`turn_0001`), with a slot for each object it moves, named after the
object (`leaf_0001`, `sheet_0001 front`, ...): each NLA track holds that action and the
object's slot. Check 3 expects what the running Blender's importer makes.

What it checks:
  1. The import: one object per node, named after it; every sheet an empty holding its
     leaf's three parts, sheet_NNNN front, back and rim, each a mesh with one vertex per
     position its primitive uses and one shape key per morph target (the Basis aside),
     together every position of the leaf's vertex set, each with shape keys of its own.
  2. The clips: the file's animations are exactly turn_0001 ... turn_N, back_0001 ...
     back_N and, with covers, open and close, and with a riffle riffle, in that order (N
     from scene.extras.pagecurl.leaves; the riffle from scene.extras.pagecurl.riffle, its
     first leaf, its leaves and the spacing between their starts).
  3. Every clip is an action: for each animation and each node it moves, the node's object
     (its shape keys, for weights) has an NLA track named after the animation holding the
     action `<animation>_<object>`, whose F-curves are that channel's (rotation_quaternion
     0-3, or one key_blocks[...].value a shape key) with a key at every key of the
     channel's sampler on frame t x 24; no other action exists; the first animation's
     actions are the active ones. A leaf's clip drives its pivot's rotation and its three
     parts' weights, from one sampler, and nothing else.
  4. For the clips of --clips (default: turn_0001, a middle turn, back_0001, open,
     close, riffle), each played as the importer itself restores
     one (every object takes the action of the clip's track, or none): at every key of the
     curl (the weights' sampler), and at every key of open and close, the evaluated mesh
     of every object the clip moves (each of the leaf's parts; the depsgraph's copy, in
     world space, turned back to glTF axes) is
       a. what the file says there: each morph target's weight from the glTF
          sampler (LINEAR or CUBICSPLINE, as glTF defines it) times its target plus the base, through the node
          hierarchy's transforms with the clip's rotations, computed here from the JSON
          and the binary chunk with numpy (glTF 2.0's rules, not Blender's); and
       b. for a leaf (its three parts together), the exact turn: the --reference export at
          that instant (its 240 Hz
          keys, and the cubic through the four nearest between them), placed where the
          README's book model puts leaf i, with the binding edge (g/2, a_i) from the axle,
          a_i = ((N + 1)/2 - i) h, turned by the exact rotation rho(t) about the axle
          (back_NNNN: the turn at duration - t);
     both within --tolerance metres. A riffle turns several leaves, leaf j of them
     (0-based) on the turn's outputs with its times j x spacing later, and is checked as
     the turns are, each leaf at its own keys (and before and after its turn), against the
     exact turn at t - j x spacing held within 0 ... duration: at another leaf's key a
     leaf is between its own, where Blender is not glTF's sampler (below). The pivots'
     rotation likewise, each at its own keys. At the rotation's keys (evenly spaced, most between
     the curl's; one in four of them), each turning pivot's world rotation is the
     file's key, within 1e-6 rad. Between the
     curl's keys Blender's importer blends LINEAR keys as glTF does but drops CUBICSPLINE
     tangents (README: In Blender), so there the mesh of a cubic book is not the file's;
     the largest difference at the rotation's keys is printed, not checked.

Options:
  --glb PATH          the book (.glb or .gltf)
  --reference PATH    the exact turn of the book's page (see above)
  --clips LIST        comma-separated clip names to play (default: see 4)
  --tolerance METRES  4's bound (default 1e-5)
"""

import argparse
import math
import re
import os
import sys

sys.dont_write_bytecode = True  # no __pycache__ left in the checkout
HERE = os.path.dirname(os.path.abspath(__file__))
sys.path[:0] = [HERE, os.path.dirname(HERE), os.path.join(os.path.dirname(HERE), "clients")]
import pagecurl_check as pc  # noqa: E402  (what the Blender checks share; the numpy.bool shim)
import pagecurl_blender  # noqa: E402  (its glTF reader, which needs no Blender)
# The glTF sampler and the exact turn, shared with the client judge (scripts/clients/).
from gltf_spec import Channel, quaternion_matrix  # noqa: E402
from exact_turn import REFERENCE_RATE, Exact  # noqa: E402

import bpy  # noqa: E402  (only exists inside Blender)
import numpy  # noqa: E402

say = pc.say
# Every Blender frame change re-evaluates the whole book (about 0.1 s for 12 leaves), so the
# rotation's keys are checked one in this many (the first among them).
ROTATION_STRIDE = 4
# A leaf's parts, the child nodes of its sheet: `sheet_NNNN front` ...
PARTS = ("front", "back", "rim")


# --------------------------------------------------------------------------
# What the file says, read without Blender (glTF 2.0's rules)
# --------------------------------------------------------------------------


class Book:
    """The book's nodes, meshes and clips as glTF defines them."""

    def __init__(self, path):
        self.gltf = gltf = pagecurl_blender.GltfFile(path)
        doc = self.doc = gltf.doc
        self.nodes = doc["nodes"]
        self.name_of = [n.get("name") for n in self.nodes]
        self.index_of = {name: i for i, name in enumerate(self.name_of)}
        self.parent = {}
        for i, node in enumerate(self.nodes):
            for child in node.get("children", []):
                self.parent[child] = i
        self.extras = ((doc.get("scenes") or [{}])[doc.get("scene", 0)].get("extras") or {}).get("pagecurl") or {}
        self.clips = {}
        self.clip_names = []
        for animation in doc.get("animations") or []:
            name = animation.get("name")
            self.clip_names.append(name)
            self.clips[name] = [Channel(gltf, animation, c) for c in animation["channels"]]
        self._meshes = {}

    def mesh(self, index):
        """Mesh `index` per Blender vertex (primitives in order, each with the positions its
        indices use, ascending): (base (n, 3), deltas (targets, n, 3), order: the glTF vertex
        index of each Blender vertex, when every primitive reads one POSITION accessor, else
        None)."""
        if index not in self._meshes:
            base, deltas, order = [], [], []
            primitives = self.doc["meshes"][index]["primitives"]
            for prim in primitives:
                used = numpy.unique(self.gltf.accessor(prim["indices"])[:, 0].astype(numpy.int64))
                base.append(self.gltf.accessor(prim["attributes"]["POSITION"])[used])
                targets = prim.get("targets") or []
                deltas.append(numpy.stack([self.gltf.accessor(t["POSITION"])[used] for t in targets])
                              if targets else numpy.zeros((0, len(used), 3)))
                order.append(used)
            one_set = len({p["attributes"]["POSITION"] for p in primitives}) == 1
            self._meshes[index] = (numpy.concatenate(base), numpy.concatenate(deltas, axis=1),
                                   numpy.concatenate(order) if one_set else None)
        return self._meshes[index]

    def sheet_of(self, leaf):
        """The node index of sheet_NNNN of leaf `leaf` (1-based), or None."""
        return self.index_of.get(f"sheet_{leaf:04d}")

    def parts(self, sheet):
        """The part nodes (front, back, rim: a mesh each) the sheet holds, in the file's order."""
        return [c for c in self.nodes[sheet].get("children", []) if "mesh" in self.nodes[c]]

    def leaf_mesh(self, sheet):
        """The leaf's parts as Blender shows them one after the other: (base, order: the glTF
        vertex index of each of their vertices, or None when a part reads another vertex set)."""
        meshes = [self.mesh(self.nodes[p]["mesh"]) for p in self.parts(sheet)]
        sets = {prim["attributes"]["POSITION"] for p in self.parts(sheet)
                for prim in self.doc["meshes"][self.nodes[p]["mesh"]]["primitives"]}
        if not meshes or len(sets) != 1 or any(m[2] is None for m in meshes):
            return None, None
        return numpy.concatenate([m[0] for m in meshes]), numpy.concatenate([m[2] for m in meshes])

    def local(self, node, pose):
        """Node's local matrix, its rotation from pose (node -> quaternion) when the clip
        moves it."""
        n = self.nodes[node]
        m = numpy.eye(4)
        if "matrix" in n:
            return numpy.array(n["matrix"], dtype=numpy.float64).reshape(4, 4).T
        m[:3, :3] = quaternion_matrix(pose.get(node, n.get("rotation", [0.0, 0.0, 0.0, 1.0])))
        m[:3, :3] = m[:3, :3] * numpy.asarray(n.get("scale", [1.0, 1.0, 1.0]))
        m[:3, 3] = n.get("translation", [0.0, 0.0, 0.0])
        return m

    def world(self, node, pose):
        m = numpy.eye(4)
        while node is not None:
            m = self.local(node, pose) @ m
            node = self.parent.get(node)
        return m

    def pose(self, clip, t):
        """The clip at time t: (node -> rotation, node -> weights)."""
        rotations, weights = {}, {}
        for c in self.clips[clip]:
            (rotations if c.path == "rotation" else weights)[c.node] = c.at(t)
        return rotations, weights

    def shown(self, clip, t, node):
        """World positions (glTF axes, Blender vertex order) of mesh node `node` at time t of
        `clip`, as glTF defines them."""
        rotations, weights = self.pose(clip, t)
        base, deltas, _ = self.mesh(self.nodes[node]["mesh"])
        w = weights.get(node, numpy.asarray(self.nodes[node].get("weights", numpy.zeros(len(deltas)))))
        local = base + numpy.tensordot(w, deltas, axes=1) if len(deltas) else base
        m = self.world(node, rotations)
        return local @ m[:3, :3].T + m[:3, 3]


def expected_clips(leaves, covers, riffle=False):
    names = [f"{kind}_{i:04d}" for i in range(1, leaves + 1) for kind in ("turn", "back")]
    return names + (["open", "close"] if covers else []) + (["riffle"] if riffle else [])


def riffle_of(extras):
    """The riffle of scene.extras.pagecurl as [(leaf, shift in seconds)], leaf j (0-based)
    of them starting j x spacing after the first; [] without one."""
    riffle = extras.get("riffle") or {}
    first, count, spacing = riffle.get("first"), riffle.get("leaves"), riffle.get("spacing")
    if not (isinstance(first, int) and isinstance(count, int) and isinstance(spacing, (int, float))):
        return []
    return [(first + j, j * float(spacing)) for j in range(count)]


# --------------------------------------------------------------------------
# Blender
# --------------------------------------------------------------------------


def animated_ids(obj):
    """The object and, for a mesh with shape keys, its shape keys: what actions go on."""
    ids = [obj]
    if obj.type == "MESH" and obj.data.shape_keys is not None:
        ids.append(obj.data.shape_keys)
    return ids


# Blender 4.4 and later key layered actions: their glTF importer (measured on 5.0.1) makes
# one action per clip, named after it, with a slot for each object (or shape keys) the clip
# moves, named after the object; Blender 3.4's makes an action per object, <clip>_<object>.
LAYERED = hasattr(bpy.types, "ActionSlot")


def clip_action(clip, obj):
    """(action name, slot name or None) that Blender's importer gives the clip on obj."""
    return (clip, obj.name) if LAYERED else (f"{clip}_{obj.name}", None)


def playing(owner):
    """(action name, slot name or None) of what plays on owner."""
    data = owner.animation_data
    slot = getattr(data, "action_slot", None) if LAYERED else None
    return data.action.name, (slot.name_display if slot is not None else None) if LAYERED else None


def show(scene, seconds):
    frame = seconds * scene.render.fps / scene.render.fps_base
    whole = math.floor(frame)
    scene.frame_set(int(whole), subframe=frame - whole)


def worst(a, b):
    return float(numpy.linalg.norm(a - b, axis=1).max()) if len(a) else 0.0


def parse_args(argv):
    parser = argparse.ArgumentParser(
        prog="blender --background --factory-startup --python-exit-code 1 "
        "--python scripts/blender/book_check.py --",
        description="Check that Blender imports a pagecurl book with every clip an action, "
        "and shows the exact turn at each clip's keys.")
    parser.add_argument("--glb", required=True, help="the book (.glb or .gltf)")
    parser.add_argument("--reference", required=True,
                        help="the exact turn: pagecurl export -o REF.glb --frames 241 --fps 240 "
                        "--interpolation step with the book's page options")
    parser.add_argument("--clips", default=None, help="comma-separated clips to play (default: a few)")
    parser.add_argument("--tolerance", type=float, default=1e-5, help="metres (default: 1e-5)")
    return parser.parse_args(argv)


def run(args, checks):
    book = Book(args.glb)
    extras = book.extras
    leaves = int(extras.get("leaves", 0))
    covers = extras.get("cover", "none") != "none"
    fps = bpy.context.scene.render.fps / bpy.context.scene.render.fps_base
    say(f"book: {args.glb}: {leaves} leaves, cover {extras.get('cover')}, {extras.get('direction')}, "
        f"{extras.get('orientation')}, turn {extras.get('turn')!r}, {len(book.clip_names)} clips, "
        f"{len(book.nodes)} nodes")

    # ---- 2. the clips' names ----------------------------------------------
    riffle = riffle_of(extras)
    if "riffle" in extras:
        checks.record("scene.extras.pagecurl.riffle names its first leaf, its leaves (2 or more) and the spacing "
                      "between their starts, within the book",
                      len(riffle) >= 2 and riffle[0][0] >= 1 and riffle[-1][0] <= leaves and riffle[1][1] > 0,
                      f"{extras.get('riffle')}")
    want = expected_clips(leaves, covers, bool(riffle))
    checks.record(f"the file's animations are turn_0001 ... turn_{leaves:04d}, back_0001 ... back_{leaves:04d}"
                  + (", open, close" if covers else "") + (", riffle" if riffle else "") + " in that order",
                  book.clip_names == want,
                  f"{len(book.clip_names)} animations: {', '.join(book.clip_names[:4])} ... "
                  f"{', '.join(book.clip_names[-3:])}")

    # ---- 1. the import ----------------------------------------------------
    scene = bpy.context.scene
    for obj in list(bpy.data.objects):
        bpy.data.objects.remove(obj)
    for action in list(bpy.data.actions):
        bpy.data.actions.remove(action)
    objects = pc.import_new_objects(lambda: bpy.ops.import_scene.gltf(filepath=os.path.abspath(args.glb)))
    by_name = {o.name: o for o in objects}
    missing = [n for n in book.name_of if n not in by_name]
    checks.record("Blender's glTF importer (its defaults) makes one object per node, named after it",
                  len(objects) == len(book.nodes) and not missing,
                  f"{len(objects)} objects for {len(book.nodes)} nodes" + (f"; none named {missing[:4]}" if missing else ""))
    if missing:
        return
    obj_of = [by_name[n] for n in book.name_of]
    sheets = [i for i, n in enumerate(book.name_of) if re.fullmatch(r"sheet_\d{4,}", n or "")]
    bad, part_objects = [], []
    for i in sheets:
        sheet = obj_of[i]
        parts = book.parts(i)
        names = [book.name_of[p] for p in parts]
        want = [f"{book.name_of[i]} {part}" for part in PARTS]
        if sheet.type != "EMPTY" or "mesh" in book.nodes[i] or names != want:
            bad.append(f"{sheet.name}: {sheet.type}, {'a mesh, ' if 'mesh' in book.nodes[i] else ''}parts {names} (want {want})")
            continue
        for p in parts:
            obj = obj_of[p]
            part_objects.append(obj)
            base, deltas, _ = book.mesh(book.nodes[p]["mesh"])
            keys = obj.data.shape_keys.key_blocks if obj.type == "MESH" and obj.data.shape_keys else []
            if obj.type != "MESH" or obj.parent != sheet or len(obj.data.vertices) != len(base) or len(keys) != len(deltas) + 1:
                bad.append(f"{obj.name}: {obj.type} under {obj.parent.name if obj.parent else None}, "
                           f"{len(obj.data.vertices) if obj.type == 'MESH' else 0} vertices (file {len(base)}), "
                           f"{len(keys)} shape keys (file {len(deltas)} targets + Basis)")
        _, order = book.leaf_mesh(i)
        count = book.gltf.doc["accessors"][book.doc["meshes"][book.nodes[parts[0]]["mesh"]]["primitives"][0]
                                           ["attributes"]["POSITION"]]["count"]
        if order is None or set(order.tolist()) != set(range(count)):
            bad.append(f"{sheet.name}: its parts do not show every position of one vertex set ({count})")
    checks.record(f"every sheet ({len(sheets)}) is an empty holding its leaf's parts {', '.join(PARTS)}, each a mesh "
                  "with the file's vertices and a shape key per target, together the leaf's whole vertex set",
                  len(sheets) == leaves and not bad, "; ".join(bad[:3]) or f"{len(sheets)} sheets, {len(part_objects)} parts")
    meshes = {o.data.name for o in part_objects if o.type == "MESH" and o.data.shape_keys}
    checks.record("every part has shape keys of its own (the importer copies a mesh whose weights are animated)",
                  len(meshes) == len(part_objects), f"{len(meshes)} meshes with shape keys for {len(part_objects)} parts")

    # ---- 3. every clip an action -------------------------------------------
    problems, wanted = [], set()
    for clip in book.clip_names:
        for c in book.clips[clip]:
            obj = obj_of[c.node]
            owner = obj.data.shape_keys if c.path == "weights" else obj
            if c.path == "weights" and owner is None:
                problems.append(f"{clip}: {obj.name} has no shape keys")
                continue
            name, slot_name = clip_action(clip, obj)
            wanted.add(name)
            tracks = [t for t in (owner.animation_data.nla_tracks if owner.animation_data else []) if t.name == clip]
            strips = [s for t in tracks for s in t.strips]
            slot = getattr(strips[0], "action_slot", None) if len(strips) == 1 else None
            if (len(tracks) != 1 or len(strips) != 1 or strips[0].action is None or strips[0].action.name != name
                    or (slot_name is not None and (slot is None or slot.name_display != slot_name))):
                problems.append(f"{clip} on {obj.name}{' shape keys' if c.path == 'weights' else ''}: tracks "
                                f"{[t.name for t in tracks]}, actions {[s.action.name if s.action else None for s in strips]}"
                                + (f", slot {slot.name_display if slot else None!r}" if slot_name else "")
                                + f" (want one track {clip!r} with action {name!r}"
                                + (f", slot {slot_name!r})" if slot_name else ")"))
                continue
            action = strips[0].action
            if c.path == "rotation":
                paths = {("rotation_quaternion", i) for i in range(4)}
            else:
                blocks = list(obj.data.shape_keys.key_blocks)[1:]
                paths = {(f'key_blocks["{bpy.utils.escape_identifier(b.name)}"].value', 0) for b in blocks}
            curves = [f for f in pagecurl_blender.action_fcurves(action, slot) if (f.data_path, f.array_index) in paths]
            frames = c.times * fps
            off = [f.data_path for f in curves if len(f.keyframe_points) != len(frames) or max(
                abs(p.co[0] - x) for p, x in zip(f.keyframe_points, frames)) > 1e-3]
            if len(curves) != len(paths) or off:
                problems.append(f"{name}: {len(curves)} of {len(paths)} F-curves for {c.path}"
                                + (f", keys not on the sampler's frames: {off[:2]}" if off else ""))
    extra = sorted(a.name for a in bpy.data.actions if a.name not in wanted)
    naming = ("one action per clip, named after it, with a slot for each node it moves, on an NLA track named "
              "after the clip" if LAYERED else
              "an action per node it moves, named <clip>_<object> on an NLA track named after the clip")
    checks.record(f"every clip is {naming}, keyed on frame t x {fps:g} ({len(wanted)} actions)",
                  not problems and not extra and len(bpy.data.actions) == len(wanted),
                  "; ".join(problems[:3] + ([f"actions of no clip: {extra[:4]}"] if extra else []))
                  or f"{len(bpy.data.actions)} actions in Blender, e.g. {', '.join(sorted(wanted)[:2])}")
    first = book.clip_names[0] if book.clip_names else None
    active = sorted({playing(owner) for o in objects for owner in animated_ids(o)
                     if owner.animation_data and owner.animation_data.action})
    want_active = sorted({clip_action(first, obj_of[c.node]) for c in book.clips.get(first, [])})
    checks.record(f"after the import the first clip's actions ({first}) are the active ones", active == want_active,
                  f"active: {[a if s is None else f'{a} slot {s}' for a, s in active][:6]}")

    # ---- 4. clips played against the file and the exact turn ---------------
    exact = Exact(args.reference)
    meta = exact.meta
    duration = float(extras.get("duration", 0.0))
    leaf_base, leaf_order = book.leaf_mesh(sheets[0]) if sheets else (None, None)
    same_page = (exact.same_layout and leaf_order is not None and len(exact.base) > int(leaf_order.max())
                 and worst(exact.base[leaf_order], leaf_base) <= 1e-7)
    ref_ok = (meta.get("turn") == extras.get("turn") and meta.get("direction") == extras.get("direction")
              and meta.get("orientation") == extras.get("orientation") and not meta.get("reverse")
              and exact.interpolation == "STEP" and meta.get("fps") == REFERENCE_RATE
              and abs((exact.keys - 1) / REFERENCE_RATE - duration) <= 1e-9 and len(exact.rho) == exact.keys)
    checks.record(f"the reference is the book's turn and page, a key every 1/{REFERENCE_RATE:g} s over the clips' "
                  f"{duration:g} s", ref_ok and same_page,
                  f"reference: turn {meta.get('turn')!r}, {meta.get('direction')}, {meta.get('orientation')}, "
                  f"{exact.keys} {exact.interpolation} keys at {meta.get('fps')} fps; its base shape is the leaf's: {same_page}")
    if not (ref_ok and same_page):
        return
    cubic = exact.cubic_error()
    checks.record("the exact turn between the reference's keys is known to a tenth of the tolerance",
                  cubic <= 0.1 * args.tolerance, f"to {cubic:.1e} m")

    middle = max(1, (leaves + 1) // 2)
    chosen = (args.clips.split(",") if args.clips else
              ["turn_0001", f"turn_{middle:04d}", "back_0001"]
              + (["open", "close"] if covers else []) + (["riffle"] if riffle else []))
    chosen = list(dict.fromkeys(c for c in chosen if c))
    for clip in chosen:
        if not checks.record(f"{clip}: the file has it", clip in book.clips):
            continue
        channels = book.clips[clip]
        moved = {c.node for c in channels}
        kind, _, number = clip.partition("_")
        # The leaves the clip turns, each with the turn's time at clip time t: a turn_ clip's
        # leaf at t, a back_ clip's at duration - t, riffle leaf j at t - j x spacing (held at
        # the turn's ends before it starts and after it lands).
        if kind in ("turn", "back") and number.isdigit():
            turning = [(int(number), (lambda t: t) if kind == "turn" else (lambda t: duration - t))]
        elif clip == "riffle":
            turning = [(leaf, lambda t, s=shift: min(max(t - s, 0.0), duration)) for leaf, shift in riffle]
        else:
            turning = []
        entries = []
        for leaf, turn_time in turning:
            sheet = book.sheet_of(leaf)
            parts = book.parts(sheet) if sheet is not None else []
            pivot = book.index_of.get(f"leaf_{leaf:04d}")
            own = [c for c in channels if c.node == pivot or c.node in parts]
            entries.append({"leaf": leaf, "at": turn_time, "sheet": sheet, "parts": parts, "channels": own,
                            "curl": sorted({float(x) for c in own if c.path == "weights" for x in c.times}),
                            "spin": sorted({float(x) for c in own if c.path == "rotation" for x in c.times})})
        leaf_parts = [p for e in entries for p in e["parts"]]
        # Every mesh the clip moves (a leaf's parts; the covers under open's and close's
        # hinges) and, for a leaf's clip, that leaf's parts.
        mesh_nodes = sorted(i for i, n in enumerate(book.nodes) if "mesh" in n and (
            any(m in moved for m in ancestors(book, i)) or i in leaf_parts))
        part_of = {p: e for e in entries for p in e["parts"]}

        def owns(entry, t, times):
            """Whether t is one of the leaf's own keys (of `times`) or outside them, where
            Blender holds its end keys: with several leaves (a riffle), one leaf's key falls
            between another's, where Blender drops a CUBICSPLINE sampler's tangents."""
            if len(entries) <= 1 or not times:
                return True
            return t <= times[0] or t >= times[-1] or any(abs(t - x) <= 1e-7 for x in times)

        if len(entries) == 1:
            leaf = entries[0]["leaf"]
            drives = sorted((book.name_of[c.node], c.path) for c in channels)
            want = sorted([(f"leaf_{leaf:04d}", "rotation")] + [(f"sheet_{leaf:04d} {p}", "weights") for p in PARTS])
            curls = {c.sampler for c in channels if c.path == "weights"}
            checks.record(f"{clip}: the clip drives leaf_{leaf:04d}'s rotation and the weights of sheet_{leaf:04d}'s "
                          f"{', '.join(PARTS)} from one sampler, nothing else", drives == want and len(curls) == 1,
                          f"it drives {drives} from {len(curls)} weights samplers")
        elif entries:
            drives = sorted((book.name_of[c.node], c.path) for c in channels)
            want = sorted((f"leaf_{e['leaf']:04d}", "rotation") for e in entries) + sorted(
                (f"sheet_{e['leaf']:04d} {p}", "weights") for e in entries for p in PARTS)
            shared = [len({c.sampler for c in e["channels"] if c.path == "weights"}) for e in entries]
            checks.record(f"{clip}: the clip drives leaves {entries[0]['leaf']} ... {entries[-1]['leaf']}: each one's "
                          f"rotation and the weights of its {', '.join(PARTS)} from one sampler, nothing else",
                          drives == sorted(want) and shared == [1] * len(entries),
                          f"it drives {len(drives)} channels ({len(want)} wanted), weights samplers per leaf {shared}"
                          + (f"; not wanted {sorted(set(drives) - set(want))[:3]}, missing {sorted(set(want) - set(drives))[:3]}"
                             if set(drives) != set(want) else ""))
        weights = [c for c in channels if c.path == "weights"]
        rotations = [c for c in channels if c.path == "rotation"]
        key_times = sorted({float(x) for c in (weights or rotations) for x in c.times})
        pagecurl_blender.play_clip(clip)
        file_worst = exact_worst = 0.0
        file_at = exact_at = None
        checked = 0
        for t in key_times:
            show(scene, t)
            seen = {}
            for n in mesh_nodes:
                if n in part_of and not owns(part_of[n], t, part_of[n]["curl"]):
                    continue
                _, shown = pc.evaluated_positions(obj_of[n])
                shown = seen[n] = pc.blender_to_gltf(shown)
                want = book.shown(clip, t, n)
                d = worst(shown, want) if len(shown) == len(want) else math.inf
                if d > file_worst:
                    file_worst, file_at = d, f"{obj_of[n].name} at {t:.4f} s"
            for e in entries:
                if not owns(e, t, e["curl"]):
                    continue
                # The leaf: its three parts one after the other, against the exact turn at
                # the vertices each part shows.
                checked += 1
                shown = numpy.concatenate([seen[p] for p in e["parts"]]) if e["parts"] else numpy.zeros((0, 3))
                _, order = book.leaf_mesh(e["sheet"]) if e["sheet"] is not None else (None, None)
                got = (worst(shown, exact.leaf(e["at"](t), e["leaf"], extras)[order])
                       if order is not None and len(shown) == len(order) else math.inf)
                if got > exact_worst:
                    exact_worst = got
                    exact_at = f"{t:.4f} s" + (f" (leaf {e['leaf']})" if len(entries) > 1 else "")
        what = "the curl's keys (the weights' sampler)" if weights else "its keys"
        names = ", ".join(obj_of[n].name for n in mesh_nodes)
        if len(entries) > 1:
            what = "each leaf's own curl keys (its weights' sampler; before and after its turn, every key)"
            names = f"sheet_{entries[0]['leaf']:04d} ... sheet_{entries[-1]['leaf']:04d} {', '.join(PARTS)}"
        checks.record(f"{clip}: at {what}, Blender's evaluated {names} {'are' if len(mesh_nodes) > 1 else 'is'} what the file says (glTF's sampler "
                      f"and node transforms) within {args.tolerance:g} m", file_worst <= args.tolerance
                      and mesh_nodes, f"{len(key_times)} keys, worst {file_worst:.2e} m" + (f" ({file_at})" if file_at else ""))
        if len(entries) == 1:
            leaf = entries[0]["leaf"]
            checks.record(f"{clip}: at the curl's keys, Blender's leaf {leaf} is the exact turn placed about the axle "
                          f"(its {', '.join(PARTS)}) within {args.tolerance:g} m",
                          exact_worst <= args.tolerance and bool(weights) and len(leaf_parts) == len(PARTS),
                          f"{len(key_times)} keys, worst {exact_worst:.2e} m" + (f" at {exact_at}" if exact_at else ""))
        elif entries:
            spacing = riffle[1][1] if len(riffle) > 1 else 0.0
            checks.record(f"{clip}: at each leaf's curl keys, Blender's leaves {entries[0]['leaf']} ... {entries[-1]['leaf']} "
                          f"are the exact turn placed about the axle, leaf j of them at t - j x {spacing:g} s "
                          f"(their {', '.join(PARTS)}) within {args.tolerance:g} m",
                          exact_worst <= args.tolerance and bool(weights) and len(leaf_parts) == len(PARTS) * len(entries)
                          and checked >= len(entries),
                          f"{len(key_times)} keys, {checked} leaf poses, worst {exact_worst:.2e} m"
                          + (f" at {exact_at}" if exact_at else ""))
        if weights and rotations:
            # At the rotation's keys: the pivots' rotation is the file's key; the mesh is between
            # the curl's keys, where Blender has dropped the tangents (printed only).
            angle, between, pivots = 0.0, 0.0, 0
            spin_times = sorted({float(x) for c in rotations for x in c.times})[::ROTATION_STRIDE]
            for t in spin_times:
                show(scene, t)
                for c in rotations:
                    mine = [e for e in entries if c in e["channels"]]
                    if mine and not owns(mine[0], t, mine[0]["spin"]):
                        continue
                    pivots += 1
                    m = book.world(c.node, book.pose(clip, t)[0])[:3, :3]
                    shown = numpy.array(obj_of[c.node].evaluated_get(bpy.context.evaluated_depsgraph_get()).matrix_world)
                    # Blender's world is glTF's turned to Z up: undo that (x, y, z) -> (x, z, -y).
                    axes = numpy.array([[1.0, 0, 0], [0, 0, 1.0], [0, -1.0, 0]])
                    r = axes @ shown[:3, :3] @ axes.T
                    # The angle of r m^T, from its distance to the identity (||R - I|| = 2 sqrt 2
                    # sin(angle / 2)), which float32 matrices keep to about 1e-7 rad where the
                    # trace would not.
                    d = float(numpy.linalg.norm(r @ m.T - numpy.eye(3)))
                    angle = max(angle, 2 * math.asin(min(1.0, d / (2 * math.sqrt(2)))))
                for n in mesh_nodes:
                    if n in part_of and not owns(part_of[n], t, part_of[n]["spin"]):
                        continue
                    _, shown = pc.evaluated_positions(obj_of[n])
                    between = max(between, worst(pc.blender_to_gltf(shown), book.shown(clip, t, n)))
            if len(entries) > 1:
                checks.record(f"{clip}: at each leaf's own rotation keys every turning pivot is the file's key "
                              "(within 1e-6 rad)", angle <= 1e-6 and pivots > 0,
                              f"{len(spin_times)} of {len(rotations[0].times) * len(rotations)} keys "
                              f"({pivots} pivot poses), worst {angle:.1e} rad")
            else:
                checks.record(f"{clip}: at the rotation's keys every turning pivot is the file's key (within 1e-6 rad)",
                              angle <= 1e-6, f"{len(spin_times)} of {len(rotations[0].times)} keys, worst {angle:.1e} rad")
            say(f"note {clip}: at the rotation's keys, between the curl's, Blender shows the leaf {between:.2e} m from "
                "glTF's sampler (LINEAR: blended as glTF does; CUBICSPLINE: its importer drops the tangents; not checked)")


def ancestors(book, node):
    out = []
    while node is not None:
        out.append(node)
        node = book.parent.get(node)
    return out


if __name__ == "__main__":
    sys.exit(pc.main("[book_check]", parse_args, run))
