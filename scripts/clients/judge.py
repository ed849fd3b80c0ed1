"""Judge what glTF clients show of pagecurl's files: their .shown dumps (notes/SHOWN.md)
against the exact turn, and against what the file says by the glTF 2.0 spec, so that a
report can tell an importer's fault from the file's.

    /usr/bin/python3 scripts/clients/judge.py --reference EXACT.glb [--reference ...]
        [--bound E] [--rest-tolerance R] [--spec-bound M] [--any-times] [--json OUT]
        FILE.shown...
    /usr/bin/python3 scripts/clients/judge.py --selftest --reference EXACT.glb... FILE.glb...

--reference is the exact turn of the page (CONTEXT: `pagecurl export -o exact.glb --frames
241 --fps 240 --interpolation step` with the page's turn, grid, size, thickness, direction,
orientation and reverse); give one per page kind, and each .shown is judged against the one
whose page and turn are its file's (same turn name, page, direction, orientation, reversal;
a book's: the same turn, direction and orientation, and its leaves' rest shape the
reference's first key), 240 keys a second over the file's duration.

For each .shown (one clip of one file as one client showed it), at each of its instants:
  - the turning leaves: a page's clip turns the page (all its primitives); a book's
    turn_NNNN leaf N at clip time t, back_NNNN leaf N at duration - t, riffle leaf j
    (0-based, of scene.extras.pagecurl.riffle) at t - j x spacing held in 0 ... duration;
    open and close no leaf. Each turning leaf is held to the exact turn (a book's leaf i
    placed about the axle as scripts/clients/exact_turn.py Exact.leaf does):
      paper stretch  the largest relative change of a paper edge's length against the flat
                     page (mid-surface (front_i + back_i) / 2; a bare sheet's front);
      position error the largest distance of a shown vertex from the exact turn, in page
                     heights;
    both within the bound: --bound E, else the file's stated playback figures
    (mesh.extras.pagecurl.playback, or scene.extras.pagecurl.playback for a book) x 1.05 and
    never above 1e-3.
  - every other part: parts under a node the clip animates (the covers of open and close)
    within the position bound of what the file says by the spec; parts the clip does not
    move must stay where the file's rest pose has them (its nodes' TRS, weights as
    node.weights / mesh.weights / zeros), within --rest-tolerance page heights (default
    1e-5). "At rest" is the file's rest pose, the pose a clip played alone starts from:
    not the spread the clip belongs to (turn_0005 alone turns leaf 5 under leaves 1 to 4,
    which rest on the right-hand stack). What the client shows of them is reported.
  - the gap: the largest distance between what the client shows and what the file says
    by the spec's samplers (STEP, LINEAR, CUBICSPLINE; weights and node TRS, slerp for
    LINEAR rotations; the node hierarchy), reported for every part, and with --spec-bound
    M (metres) held to it. The file by the spec is held to the exact turn too ("spec"):
    within the bound but the client not, the importer is at fault; both over, the file.
  - the instants: every instant a client must play (scripts/clients/gltf_spec.py instants:
    240 Hz over the clip, both ends, and halfway between every two keys of each sampler)
    must be among the dump's times, within 1e-6 s (--any-times: not checked).
Only the vertices a primitive's indices use are read; a NaN among them fails.

Prints a few lines per dump and, for each figure over its bound, a line
`FAIL <.shown> <clip>: <figure> <value> at <time> s over the bound <bound> (...)`; exit 1
when any fails, 2 on a usage error. --json OUT writes every figure.

--selftest: for each FILE.glb, writes (in a temporary folder) the dumps of a client that
follows the spec (scripts/clients/spec_shown.py), and two deliberately wrong ones (weights x
1.01; rotation keys, for a page weights keys, one spacing early), judges them, and
passes when the spec's dumps show no gap (1e-6 m) and pass exactly when the file's stated
figures are within 1e-3, and every wrong dump fails.
"""

import argparse
import json
import math
import os
import sys
import tempfile

sys.dont_write_bytecode = True
sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import numpy  # noqa: E402

import gltf_spec  # noqa: E402
import shown  # noqa: E402
from exact_turn import REFERENCE_RATE, Exact, Paper  # noqa: E402

LIMIT = 1e-3  # the contract's bound (README: What is measured)
MARGIN = 1.05  # over the file's stated figures
TIME_TOLERANCE = 1e-6  # seconds: an instant a client played


def fmt(x):
    return f"{x:.2e}" if math.isfinite(x) else str(x)


class Reference:
    def __init__(self, path):
        self.path = path
        self.exact = Exact(path)
        self.paper = Paper(self.exact)
        self.height = self.paper.height
        self._cubic = None

    @property
    def cubic(self):
        if self._cubic is None:
            self._cubic = self.exact.cubic_error() / self.height
        return self._cubic

    def mismatch(self, scene, clip, units):
        """Why this reference is not the exact turn of the scene's page, or None."""
        meta, e = self.exact.meta, self.exact
        if e.interpolation != "STEP" or meta.get("fps") != REFERENCE_RATE:
            return f"not {REFERENCE_RATE:g} fps STEP keys"
        if gltf_spec.is_book(scene):
            want = {k: scene.extras.get(k) for k in ("turn", "direction", "orientation")}
            want["reverse"] = False
            duration = float(scene.extras.get("duration", 1.0))
        else:
            page = gltf_spec.page_meta(scene)
            want = {k: page.get(k) for k in ("turn", "direction", "orientation", "reverse", "page")}
            duration = scene.duration(clip)
        for key, value in want.items():
            if meta.get(key) != value:
                return f"its {key} is {meta.get(key)!r}, the file's {value!r}"
        if abs((e.keys - 1) / REFERENCE_RATE - duration) > 1e-6:
            return f"it lasts {(e.keys - 1) / REFERENCE_RATE:g} s, the file {duration:g} s"
        for _, parts, _, _ in units:
            for node, prim in parts:
                mesh = scene.nodes[node]["mesh"]
                base, _ = scene.base_and_deltas(mesh, prim)
                used = scene.used(mesh, prim)
                if len(base) != len(e.base) or numpy.abs(base[used] - e.base[used]).max() > 1e-6:
                    return f"its rest shape is not {scene.names[node]!r}'s"
        return None


def roles(scene, parts):
    """(front, back) part of a leaf's or page's parts: by material name `paper front`/`paper
    back`, a book part's node name ending in ` front`/` back`, else their order."""
    def role(node, prim):
        name = scene.material_name(scene.nodes[node]["mesh"], prim) or ""
        node_name = scene.names[node] or ""
        for r in ("front", "back", "rim"):
            # `paper front`, or `paper front 3fa2c91e` under a print.
            if name == f"paper {r}" or name.startswith(f"paper {r} ") or node_name.endswith(f" {r}"):
                return r
        return None
    named = {role(*p): p for p in parts}
    front = named.get("front", parts[0] if parts else None)
    back = named.get("back", parts[1] if len(parts) > 1 else None)
    return front, back


def judge(path, references, args):
    """Judge one dump: (lines to print, FAIL lines, record for --json)."""
    lines, fails = [], []
    record = {"shown": path}

    def fail(clip, text):
        fails.append(f"FAIL {path} {clip}: {text}")

    try:
        header, data = shown.read(path)
    except (OSError, ValueError) as error:
        fail("-", f"cannot read the dump: {error}")
        return lines, fails, record
    clip = header["clip"]
    record.update({k: header[k] for k in ("client", "settings", "file", "clip")})
    try:
        scene = SCENES.get(header["file"]) or SCENES.setdefault(header["file"], gltf_spec.Scene(header["file"]))
    except (OSError, ValueError, KeyError, gltf_spec.TurnError) as error:
        fail(clip, f"cannot read {header['file']}: {error}")
        return lines, fails, record
    if clip not in scene.clips:
        fail(clip, f"{header['file']} has no clip {clip!r} (it has {', '.join(scene.clip_names[:6])} ...)")
        return lines, fails, record

    # ---- the parts -------------------------------------------------------
    parts, problems = [], []
    for row, rows in zip(header["parts"], shown.slices(header["parts"])):
        node = scene.index_of.get(row["node"])
        mesh, prim = row["mesh"], row["primitive"]
        if node is None or scene.nodes[node].get("mesh") != mesh:
            problems.append(f"no node {row['node']!r} showing mesh {mesh}")
        elif not 0 <= prim < len(scene.doc["meshes"][mesh]["primitives"]):
            problems.append(f"mesh {mesh} has no primitive {prim}")
        elif row["vertices"] != scene.vertex_count(mesh, prim):
            problems.append(f"{row['node']!r} primitive {prim}: {row['vertices']} vertices, its POSITION accessor "
                            f"{scene.vertex_count(mesh, prim)}")
        else:
            parts.append((node, mesh, prim, rows))
    units = gltf_spec.turning(scene, clip)
    listed = {(n, p) for n, _, p, _ in parts}
    missing = [f"{scene.names[n]!r} primitive {p}" for _, ps, _, _ in units for n, p in ps if (n, p) not in listed]
    if missing:
        problems.append(f"the turning parts {', '.join(missing[:3])} are not in the dump")
    if problems:
        fail(clip, "; ".join(problems[:3]))
        return lines, fails, record

    # ---- the reference and the bounds ---------------------------------------
    ref, why = None, []
    if units:
        for r in references:
            reason = r.mismatch(scene, clip, units)
            if reason is None:
                ref = r
                break
            why.append(f"{r.path}: {reason}")
        if ref is None:
            fail(clip, "no --reference is this file's exact turn (" + ("; ".join(why) or "none given") + ")")
            return lines, fails, record
    # Page heights: the reference's (a clip that turns no leaf: the first reference's, else metres).
    height = ref.height if ref else (references[0].height if references else 1.0)
    stated = (scene.extras if gltf_spec.is_book(scene) else gltf_spec.page_meta(scene)).get("playback") or {}
    if args.bound is not None:
        bound = {"stretch": args.bound, "position": args.bound}
        said = f"--bound {fmt(args.bound)}"
    else:
        bound = {k: min(MARGIN * float(stated.get(k, LIMIT)), LIMIT) for k in ("stretch", "position")}
        said = (f"the file states {fmt(stated['stretch'])} and {fmt(stated['position'])}, x {MARGIN:g}, at most {LIMIT:g}"
                if "stretch" in stated and "position" in stated else f"the file states none: {LIMIT:g}")
    record.update({"bound": bound, "stated": {k: stated.get(k) for k in ("stretch", "position")},
                   "reference": ref.path if ref else None})

    # ---- the instants ------------------------------------------------------
    times = numpy.asarray(header["times"], dtype=numpy.float64)
    want = numpy.asarray(gltf_spec.instants(scene, clip))
    near = numpy.searchsorted(times, want)
    off = [t for t, i in zip(want, near) if not any(0 <= j < len(times) and abs(times[j] - t) <= TIME_TOLERANCE
                                                    for j in (i - 1, i))]
    record.update({"instants": len(times), "expected": len(want), "missing": len(off)})
    head = (f"{path}: {header['client']} ({header['settings']}), {os.path.basename(header['file'])} clip {clip}: "
            f"{len(times)} instants, {len(want) - len(off)} of the {len(want)} a client plays")
    lines.append(head + (f"; reference {os.path.basename(ref.path)}" if ref else "; no turning leaf (no exact turn)"))
    if off and not args.any_times:
        fail(clip, f"instants: {len(off)} of the {len(want)} a client plays (240 Hz and halfway between keys) are "
             f"not in the dump, the first at {off[0]:.6f} s")

    # ---- every instant ------------------------------------------------------
    moved = scene.moved(clip)
    unit_of = {(n, p): u for u, (_, ps, _, _) in enumerate(units) for n, p in ps}
    kind = {}
    for n, m, p, _ in parts:
        kind[(n, p)] = "turning" if (n, p) in unit_of else (
            "moved" if any(a in moved for a in scene.ancestors(n)) else "rest")
    resting = {}  # the rest pose's positions of parts the clip does not move
    worst = {k: (0.0, None, None) for k in ("stretch", "position", "spec_stretch", "spec_position", "gap", "rest", "moved")}

    def keep(key, value, t, where):
        if not math.isnan(worst[key][0]) and not value <= worst[key][0]:  # the first NaN stays
            worst[key] = (value, t, where)

    if ref:
        paper_roles = [roles(scene, ps) for _, ps, _, _ in units]
        for (front, back), (label, ps, _, _) in zip(paper_roles, units):
            g = ref.paper.grid
            fu = scene.used(scene.nodes[front[0]]["mesh"], front[1])
            bu = scene.used(scene.nodes[back[0]]["mesh"], back[1]) if back else None
            if not (len(fu) == g and fu[-1] == g - 1 and (ref.paper.sheet or (bu is not None and len(bu) == g
                                                                               and bu[0] == g and bu[-1] == 2 * g - 1))):
                fail(clip, f"{label}: its front and back parts do not use the paper's grid as pagecurl lays it out")
                return lines, fails, record
    for j, t in enumerate(times):
        pose = scene.pose(clip, t)
        spec, seen = {}, {}
        for n, m, p, rows in parts:
            used = scene.used(m, p)
            s = data[j, rows].astype(numpy.float64)
            if kind[(n, p)] == "rest":
                if (n, p) not in resting:
                    resting[(n, p)] = scene.shown(n, p, {})
                want_here = resting[(n, p)]
            else:
                want_here = scene.shown(n, p, pose)
            seen[(n, p)], spec[(n, p)] = s, want_here
            d = float(numpy.linalg.norm(s[used] - want_here[used], axis=1).max()) if len(used) else 0.0
            where = f"{scene.names[n]!r} primitive {p}"
            keep("gap", d, t, where)
            if kind[(n, p)] == "rest":
                keep("rest", d / height, t, where)
            elif kind[(n, p)] == "moved":
                keep("moved", d / height, t, where)
        for (label, ps, at, leaf), (front, back) in zip(units, paper_roles if ref else []):
            tt = min(max(at(t), 0.0), (ref.exact.keys - 1) / REFERENCE_RATE)
            if leaf is None:
                exact = ref.exact.at(tt)[0]
            else:
                exact = ref.exact.leaf(tt, leaf, scene.extras)
            for source, (skey, pkey) in ((seen, ("stretch", "position")), (spec, ("spec_stretch", "spec_position"))):
                position = []
                for n, p in ps:
                    used = scene.used(scene.nodes[n]["mesh"], p)
                    e = exact
                    if leaf is None:  # a page: its node's rest placement (pagecurl writes none)
                        w = scene.world(n, {})
                        e = exact @ w[:3, :3].T + w[:3, 3]
                    position.append(numpy.linalg.norm(source[(n, p)][used] - e[used], axis=1).max())
                keep(pkey, float(numpy.max(position)) / height, t, label)  # (a NaN stays)
                mid = ref.paper.mid(source[front], source[back] if back else source[front])
                keep(skey, ref.paper.stretch(mid), t, label)

    def said_at(key, unit="", scale=1.0):
        value, t, where = worst[key]
        if t is None:
            return f"{fmt(0.0)}{unit}"
        return f"{fmt(value * scale)}{unit} at {t:.4f} s" + (f" ({where})" if where and len(units) > 1 else "")

    for key in worst:
        record[key], record[key + "_at"], record[key + "_where"] = worst[key]
    if ref:
        lines.append(f"  shown vs the exact turn: paper stretch {said_at('stretch')}, position error "
                     f"{said_at('position', ' page heights')} (bounds {fmt(bound['stretch'])}, {fmt(bound['position'])}: "
                     f"{said})")
        lines.append(f"  the file by the spec vs the exact turn: paper stretch {said_at('spec_stretch')}, position error "
                     f"{said_at('spec_position', ' page heights')}; the exact turn between the "
                     f"reference's keys to {fmt(ref.cubic)} page heights")
    value, t, where = worst["gap"]
    lines.append(f"  shown vs the file by the spec: {fmt(value)} m ({fmt(value / height)} page heights)"
                 + (f" at {t:.4f} s, {where}" if t is not None else ""))
    rest = [k for k, v in kind.items() if v == "rest"]
    if rest:
        value, t, where = worst["rest"]
        lines.append(f"  {len(rest)} parts the clip does not move: farthest from the file's rest pose {fmt(value)} "
                     f"page heights" + (f" ({where} at {t:.4f} s)" if t is not None and value > 0 else ""))
    if any(v == "moved" for v in kind.values()):
        lines.append(f"  parts the clip moves that no leaf turns: {said_at('moved', ' page heights')} from the file")
    if ref:
        for key, name, unit in (("stretch", "paper stretch", ""), ("position", "position error", " page heights")):
            value, t, where = worst[key]
            if not value <= bound[key]:
                spec_value = worst["spec_" + key][0]
                fault = ("the file by the spec is within it: the client's fault" if spec_value <= bound[key]
                         else f"the file by the spec shows {fmt(spec_value)}: the file's fault too")
                fail(clip, f"{name} {fmt(value)}{unit} at {t:.4f} s ({where}) over the bound {fmt(bound[key])} "
                     f"({said}; {fault})")
    value, t, where = worst["rest"]
    if not value <= args.rest_tolerance:
        fail(clip, f"a part the clip does not move, {where}, is {fmt(value)} page heights from the file's rest pose at "
             f"{t:.4f} s, over the bound {fmt(args.rest_tolerance)}")
    value, t, where = worst["moved"]
    if not value <= bound["position"]:
        fail(clip, f"{where} is {fmt(value)} page heights from what the file says at {t:.4f} s, over the bound "
             f"{fmt(bound['position'])}")
    value, t, where = worst["gap"]
    if args.spec_bound is not None and not value <= args.spec_bound:
        fail(clip, f"gap {fmt(value)} m from what the file says at {t:.4f} s ({where}) over the bound "
             f"{fmt(args.spec_bound)} m (--spec-bound)")
    record["failures"] = fails
    return lines, fails, record


SCENES = {}


def run(paths, references, args, out=print):
    failures, records = [], []
    for path in paths:
        lines, fails, record = judge(path, references, args)
        for line in lines + fails:
            out(line)
        failures += fails
        records.append(record)
    return failures, records


def selftest(files, references, args):
    """Spec dumps must show no gap and pass as the file's stated figures allow; wrong ones
    must fail."""
    import spec_shown

    bad = []
    with tempfile.TemporaryDirectory(prefix="judge-selftest-") as folder:
        for path in files:
            scene = gltf_spec.Scene(path)
            stated = (scene.extras if gltf_spec.is_book(scene) else gltf_spec.page_meta(scene)).get("playback") or {}
            within = max(float(stated.get("stretch", 1.0)), float(stated.get("position", 1.0))) <= LIMIT
            stem = os.path.splitext(os.path.basename(path))[0]
            for clip in spec_shown.default_clips(scene):
                for wrong in (None, "weights", "early"):
                    dump = os.path.join(folder, f"{stem}.{clip}.{wrong or 'spec'}.shown")
                    spec_shown.write_clip(scene, clip, dump, wrong=wrong)
                    quiet = []
                    failures, (record,) = run([dump], references, args, out=quiet.append)
                    if wrong is None:
                        ok = (record.get("gap", math.inf) <= 1e-6) and (not failures) == within
                        want = f"no gap and {'a pass' if within else 'a FAIL (the file states over 1e-3)'}"
                    else:
                        ok = bool(failures)
                        want = "a FAIL"
                    got = (f"gap {fmt(record.get('gap', math.nan))} m, stretch {fmt(record.get('stretch', math.nan))}, "
                           f"position {fmt(record.get('position', math.nan))}; "
                           + (failures[0].split(': ', 1)[1] if failures else "passes"))
                    print(f"selftest {'ok  ' if ok else 'FAIL'} {stem} {clip} {wrong or 'spec'} (want {want}): {got}")
                    if not ok:
                        bad.append(dump)
                        for line in quiet:
                            print("    " + line)
    return 1 if bad else 0


def main(argv):
    parser = argparse.ArgumentParser(prog="judge.py", description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("files", nargs="+", metavar="FILE.shown")
    parser.add_argument("--reference", action="append", default=[], metavar="EXACT.glb")
    parser.add_argument("--bound", type=float, help="the bound for stretch and position (default: the file's)")
    parser.add_argument("--rest-tolerance", type=float, default=1e-5, metavar="R",
                        help="page heights a part the clip does not move may be off its rest pose (1e-5)")
    parser.add_argument("--spec-bound", type=float, metavar="M", help="metres the client may be off the file's spec")
    parser.add_argument("--any-times", action="store_true", help="do not require the instants a client plays")
    parser.add_argument("--json", metavar="OUT", help="write every figure there")
    parser.add_argument("--selftest", action="store_true", help="FILE... are .glb files: see the module's doc")
    try:
        args = parser.parse_args(argv)
    except SystemExit as stop:
        return 0 if stop.code in (0, None) else 2
    try:
        references = [Reference(r) for r in args.reference]
    except (OSError, ValueError, KeyError, gltf_spec.TurnError) as error:
        print(f"judge.py: cannot read a reference: {error}", file=sys.stderr)
        return 2
    if args.selftest:
        return selftest(args.files, references, args)
    failures, records = run(args.files, references, args)
    if args.json:
        with open(args.json, "w", encoding="utf-8") as f:
            json.dump(records, f, indent=1, default=float)
    print(f"judge: {len(args.files)} dumps, {len({f.split(' ')[1] for f in failures})} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
