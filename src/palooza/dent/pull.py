"""``pull`` and ``Puller``: one call for every dent-pulling method, on any polygon mesh.

A :class:`Puller` validates the mesh, triangulates it, cuts out the dent region with the
rings of surroundings the method needs and, where the method allows, factors it once;
each frame then runs the method there and blends by the region weights. ``pull`` is a
Puller used on one frame.
"""

import numpy as np

from palooza.dent.baselines import biharmonic_fill, curvature_flow, laplacian_smooth, taubin_smooth
from palooza.dent.fairing import fill_operator, polyharmonic_fill
from palooza.dent.geodesic import geodesic_pull
from palooza.errors import PaloozaError
from palooza.polymesh import adjacency, border_vertices, rings, triangulate, validate_triangles

METHODS = {
    "fair": polyharmonic_fill,
    "geodesic": geodesic_pull,
    "biharmonic": biharmonic_fill,
    "laplacian": laplacian_smooth,
    "taubin": taubin_smooth,
    "flow": curvature_flow,
}
DEFAULT = "fair"
# Surrounding rings each method reads: a k-harmonic fill sees k rings out, the
# operators of the outermost ring read one more, and the default's validation fills 3
# more rings and fits its base on the 3 beyond them (up to order 4: 3 + 4 + 1); the
# loft base of a band reaches 2 rings past those and fixes its coordinate on the ring
# beyond (3 + 3 + 2 + 1: ring 9 comes with ring 8's faces).
_MARGIN = 8


def pull(V, F, region, method=DEFAULT, iterations=None, **options):
    """Pull the dents out of ``region`` of the mesh V, F; returns the new (n, 3) positions.

    V: (n, 3) vertex positions. F: faces, an (m, k) index array or a sequence of index
    sequences of any sizes (n-gons are fanned into triangles internally; the vertices
    are the same). region: integer vertex indices (weight 1), or (n,) floats in [0, 1]
    (a soft falloff: each vertex moves that fraction of the way to the pulled surface),
    or an (n,) boolean mask. Vertices with weight 0 never move, and neither do those on
    an open border of the mesh. method: one of :data:`METHODS` ("fair", the default,
    measured best on ``benchmarks/bench_dent.py``; "geodesic", the talk's method; and
    the baselines). iterations: the method's own count (None: its default); options go
    to the method (see each function's docstring). The same as
    ``Puller(V, F, region, method, iterations, **options)(V)``.
    """
    return Puller(V, F, region, method, iterations, **options)(V)


class Puller:
    """Dent pulling set up once on a first frame and applied to any number of frames.

    Takes the arguments of :func:`pull`. Construction validates and triangulates the
    mesh, cuts out the region's patch and, for the default "fair" with one iteration
    (a fill linear in the positions), validates and factors the fill on V; calling
    ``puller(V_frame)`` with positions of the same mesh (an animated frame) then costs a
    back-substitution (and the refit of the fill's bases), so the result changes only as
    much as the surroundings do. The other methods run on each frame's patch (polygons
    fanned again where a frame needs another fan, as :func:`pull` would). ``patch`` is
    the :class:`DentPatch` worked on.
    """

    def __init__(self, V, F, region, method=DEFAULT, iterations=None, **options):
        if method not in METHODS:
            raise PaloozaError(f"unknown dent method {method!r}; choose from {', '.join(METHODS)}")
        self.patch = DentPatch(V, F, region)
        self.method, self.options = method, dict(options)
        if iterations is not None:
            self.options["iterations"] = int(iterations)
        self._fill = None
        if method == "fair" and self.options.get("iterations", 1) == 1:
            patch = self.patch
            self._fill = fill_operator(patch.V[patch.vertices], patch.faces, patch.free,
                                       self.options.get("order"))
        # Polygons are fanned from corners chosen on the positions, so a frame may fan
        # them differently; triangles fan one way only.
        self._faces = F
        self._fanned = not (isinstance(F, np.ndarray) and F.ndim == 2 and F.shape[1] == 3)

    def __call__(self, V):
        """(n, 3) positions of the frame ``V`` (same mesh) with its dents pulled."""
        V = np.asarray(V, dtype=np.float64)
        patch = self.patch
        if self._fill is None and self._fanned \
                and not np.array_equal(triangulate(self._faces, V), patch.triangles):
            patch = DentPatch(V, self._faces, patch.region)
        elif V is not patch.V:
            validate_triangles(V, patch.triangles)
        local = V[patch.vertices]
        if self._fill is not None:
            return patch.blend(V, self._fill(local))
        return patch.blend(V, METHODS[self.method](local, patch.faces, patch.free,
                                                   **self.options))


class DentPatch:
    """The part of a mesh a pull works on: the region and the rings of fixed surroundings.

    Validates V, F (see :func:`palooza.polymesh.validate_triangles`) and the region; holds
    the mesh's triangles, the (n,) ``region`` weights, the patch's global vertex indices
    ``vertices``, its triangles ``faces`` in local indices, the local mask ``free`` of
    the vertices that may move and their ``weights``.
    """

    def __init__(self, V, F, region):
        self.V = np.asarray(V, dtype=np.float64)
        self.triangles = triangulate(F, self.V)
        validate_triangles(self.V, self.triangles)
        n = len(self.V)
        self.region = weights = region_weights(region, n)
        free = (weights > 0.0) & ~border_vertices(self.triangles, n)
        if not free.any():
            raise PaloozaError("the region has no vertex that may move (all on the mesh border)")
        near = free.copy()
        for ring in rings(adjacency(self.triangles, n), free, _MARGIN):
            near |= ring
        faces = self.triangles[near[self.triangles].any(axis=1)]
        self.vertices = np.unique(faces)
        local = np.full(n, -1)
        local[self.vertices] = np.arange(len(self.vertices))
        self.faces = local[faces]
        self.free = free[self.vertices]
        self.weights = np.where(self.free, weights[self.vertices], 0.0)

    def blend(self, V, moved):
        """Full (n, 3) positions: ``V`` with the patch moved toward ``moved`` by the weights."""
        out = np.array(V, dtype=np.float64)
        base = out[self.vertices]
        out[self.vertices] = base + self.weights[:, None] * (moved - base)
        return out


def region_weights(region, n):
    """(n,) weights in [0, 1] from vertex indices, a boolean mask or per-vertex weights."""
    region = np.asarray(region)
    if region.dtype == bool:
        if region.shape != (n,):
            raise PaloozaError(f"region mask has {region.size} entries for {n} vertices")
        weights = region.astype(np.float64)
    elif np.issubdtype(region.dtype, np.integer):
        region = region.ravel()
        bad = region[(region < 0) | (region >= n)]
        if len(bad):
            raise PaloozaError(f"region indices out of range 0..{n - 1}: {bad[:5].tolist()}")
        weights = np.zeros(n)
        weights[region] = 1.0
    elif np.issubdtype(region.dtype, np.floating):
        if region.shape != (n,):
            raise PaloozaError(f"region weights have {region.size} entries for {n} vertices")
        if not np.all(np.isfinite(region)) or region.min() < 0.0 or region.max() > 1.0:
            raise PaloozaError("region weights must be finite numbers in [0, 1]")
        weights = region.astype(np.float64)
    else:
        raise PaloozaError(f"region must be vertex indices or weights (got {region.dtype})")
    if not np.any(weights > 0.0):
        raise PaloozaError("the region is empty: no vertex has a weight above 0")
    if np.all(weights > 0.0):
        raise PaloozaError("the region covers every vertex: a dent is pulled toward the "
                           "surface around it, and none is left")
    return weights

