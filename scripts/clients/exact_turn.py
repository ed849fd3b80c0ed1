"""The exact turn of a page, from pagecurl's 240 Hz reference export, and the paper of a page
(its mid-surface and edges): what the client checks measure against.

The reference: `pagecurl export -o exact.glb --frames 241 --fps 240 --interpolation step` with
the page's options (turn, grid, size, thickness, direction, orientation; --frames covering
the turn's --duration at 240 fps): key k is the exact turn at k / 240 s, and between keys the
cubic through the four nearest (`lagrange`) stands in for it (`Exact.cubic_error` says how
well). A book's leaf i is that page placed about the book's axle (`Exact.leaf`).

Shared by scripts/blender/book_check.py (inside Blender) and scripts/clients/judge.py.
"""

import math

import numpy

from gltf_spec import GltfFile

REFERENCE_RATE = 240.0  # the reference's keys a second


def lagrange(x, keys):
    """The reference keys and weights that give instant x (in keys): the key itself when x is
    one, else the cubic through the four nearest."""
    k = round(x)
    if abs(x - k) <= 1e-9:
        return [int(k)], [1.0]
    first = min(max(int(math.floor(x)) - 1, 0), keys - 4)
    nodes = list(range(first, first + 4))
    return nodes, [math.prod((x - m) / (i - m) for m in nodes if m != i) for i in nodes]


class Exact:
    """The exact turn of one page (a pagecurl export with a key every 1/240 s, held): its
    shapes (glTF vertex order) and its rotation rho at any instant, and leaf i of a book
    placed about the book's axle."""

    def __init__(self, path):
        self.path = path
        self.gltf = gltf = GltfFile(path)
        doc = gltf.doc
        mesh = doc["meshes"][0]
        self.meta = (mesh.get("extras") or {}).get("pagecurl") or {}
        prim = mesh["primitives"][0]
        self.base = gltf.accessor(prim["attributes"]["POSITION"])
        self.targets = [gltf.accessor(t["POSITION"]) for t in prim.get("targets") or []]
        self.keys = len(self.targets) + 1
        self.rho = numpy.array(self.meta.get("frames", {}).get("rotation", []), dtype=numpy.float64)
        sampler = gltf.weights_sampler() or {}
        self.interpolation = sampler.get("interpolation")
        self.fps = self.meta.get("fps")
        self.same_layout = all(p["attributes"]["POSITION"] == prim["attributes"]["POSITION"]
                               for p in mesh["primitives"])

    def shape(self, k):
        return self.base if k == 0 else self.base + self.targets[k - 1]

    def at(self, t):
        """(positions, rho) of the turn at t seconds."""
        nodes, weights = lagrange(t * REFERENCE_RATE, self.keys)
        shape = sum(w * self.shape(k) for k, w in zip(nodes, weights))
        return shape, float(sum(w * self.rho[k] for k, w in zip(nodes, weights)))

    def cubic_error(self):
        """How well the cubic through four keys stands in for the turn: the odd keys predicted
        from the even ones (keys at half the rate), the largest distance in metres, over 16
        (the cubic's error falls with the fourth power of the spacing)."""
        evens = (self.keys - 1) // 2 + 1
        worst = 0.0
        for k in range(0, self.keys - 1, 2):
            nodes, weights = lagrange(k / 2 + 0.5, evens)
            guess = sum(w * self.shape(2 * n) for n, w in zip(nodes, weights))
            worst = max(worst, float(numpy.linalg.norm(guess - self.shape(k + 1), axis=1).max()))
        return worst / 16

    def leaf(self, t, i, book):
        """Leaf i (1-based) of `book` (scene.extras.pagecurl) at turn time t: this page at t,
        moved from turning about its own binding (at half the paper's height) to turning about
        the axle: + (0, c - h/2) + R(rho) (g/2, a_i) in the page frame (x across, z up),
        a_i = ((N + 1)/2 - i) h; mirrored for rtl, in glTF axes for the orientation."""
        shape, rho = self.at(t)
        n, h, c, g = book["leaves"], book["paper"], book["axle"], book["spine"]
        a = ((n + 1) / 2 - i) * h
        x = 0.5 * g * math.cos(rho) - a * math.sin(rho)
        z = c - 0.5 * h + 0.5 * g * math.sin(rho) + a * math.cos(rho)
        if book.get("direction") == "rtl":
            x = -x
        offset = (x, z, 0.0) if book.get("orientation", "flat") == "flat" else (x, 0.0, z)
        return shape + numpy.asarray(offset)



class Paper:
    """The paper of a page laid out as pagecurl writes it (README: Conventions, Mesh): a grid
    of G = (cols + 1)(rows + 1) vertices; with thickness, the front face's G vertices first
    in the POSITION accessor and the back face's next (vertex G + i behind vertex i), the
    paper halfway between them; a bare sheet (thickness 0) is its front. Its edges are the
    front face's triangles' edges, each once, at their rest lengths on the flat page (the
    reference's first key, its mid-surface)."""

    def __init__(self, exact):
        page = exact.meta.get("page") or {}
        self.grid = (int(page["cols"]) + 1) * (int(page["rows"]) + 1)
        self.sheet = float(page.get("thickness", 0.0)) == 0.0
        self.height = float(page["height"])
        doc = exact.gltf.doc
        mesh = doc["meshes"][0]
        names = [(doc.get("materials") or [])[p["material"]].get("name") if "material" in p else None
                 for p in mesh["primitives"]]
        # A part's material is `paper front`, or `paper front 3fa2c91e` under a print.
        fronts = [i for i, n in enumerate(names) if n and (n == "paper front" or n.startswith("paper front "))]
        front = mesh["primitives"][fronts[0] if fronts else 0]
        tri = exact.gltf.accessor(front["indices"])[:, 0].astype(numpy.int64).reshape(-1, 3)
        if tri.max() >= self.grid:
            raise ValueError(f"the reference's front face uses vertex {tri.max()}, past its grid's {self.grid}")
        pairs = numpy.sort(numpy.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]]), axis=1)
        self.edges = numpy.unique(pairs, axis=0)
        self.rest = self.lengths(self.mid(exact.base, exact.base))

    def mid(self, front, back):
        """The paper from the positions of the front face's and the back face's vertex sets
        (one POSITION accessor's vertices each, as its part shows them)."""
        g = self.grid
        return front[:g] if self.sheet else 0.5 * (front[:g] + back[g:2 * g])

    def lengths(self, mid):
        return numpy.linalg.norm(mid[self.edges[:, 0]] - mid[self.edges[:, 1]], axis=1)

    def stretch(self, mid):
        """The largest relative change of a paper edge's length from its rest length."""
        return float(numpy.max(numpy.abs(self.lengths(mid) - self.rest) / self.rest))
