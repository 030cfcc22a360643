"""``pull``: one call for every dent-pulling method, on any polygon mesh.

It validates the mesh, triangulates it, cuts out the dent region with the rings of
surroundings the method needs, runs the method there and blends by the region weights.
"""

import numpy as np

from palooza.dent.baselines import biharmonic_fill, curvature_flow, laplacian_smooth, taubin_smooth
from palooza.dent.fairing import polyharmonic_fill
from palooza.dent.geodesic import geodesic_pull
from palooza.dent.topology import adjacency, border_vertices, rings, triangulate, validate
from palooza.errors import PaloozaError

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
    to the method (see each function's docstring).
    """
    if method not in METHODS:
        raise PaloozaError(f"unknown dent method {method!r}; choose from {', '.join(METHODS)}")
    patch = DentPatch(V, F, region)
    if iterations is not None:
        options["iterations"] = int(iterations)
    local = patch.V[patch.vertices]
    return patch.blend(patch.V, METHODS[method](local, patch.faces, patch.free, **options))


class DentPatch:
    """The part of a mesh a pull works on: the region and the rings of fixed surroundings.

    Validates V, F (see :func:`palooza.dent.topology.validate`) and the region; holds
    the patch's global vertex indices ``vertices``, its triangles ``faces`` in local
    indices, the local mask ``free`` of the vertices that may move and their weights.
    """

    def __init__(self, V, F, region):
        self.V = np.asarray(V, dtype=np.float64)
        self.triangles = triangulate(F, self.V)
        validate(self.V, self.triangles)
        n = len(self.V)
        weights = region_weights(region, n)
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

