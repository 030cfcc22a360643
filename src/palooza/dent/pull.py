"""``pull`` and ``Puller``: one call for every dent-pulling method, on any polygon mesh.

A :class:`Puller` validates the mesh, triangulates it, cuts out the dent region with the
rings of surroundings the method needs and, where the method allows, factors it once;
each frame then runs the method there and blends by the region weights. ``pull`` is a
Puller used on one frame.
"""

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.sparse.csgraph import connected_components

from palooza.dent.arrays import Faces, Points
from palooza.dent.baselines import (
    DeltaMush,
    biharmonic_fill,
    curvature_flow,
    delta_mush,
    laplacian_smooth,
    taubin_smooth,
)
from palooza.dent.fairing import fill_operator, polyharmonic_fill
from palooza.dent.geodesic import geodesic_pull
from palooza.dent.rest import RestFill
from palooza.errors import PaloozaError
from palooza.polymesh import (
    adjacency,
    border_vertices,
    check_degenerate,
    orient,
    rings,
    triangulate,
    validate_triangles,
)

METHODS: dict[str, Callable[..., Points]] = {
    "fair": polyharmonic_fill,
    "geodesic": geodesic_pull,
    "biharmonic": biharmonic_fill,
    "laplacian": laplacian_smooth,
    "taubin": taubin_smooth,
    "flow": curvature_flow,
    "deltamush": delta_mush,
}
DEFAULT = "fair"
# Surrounding rings each method reads: a k-harmonic fill sees k rings out, the
# operators of the outermost ring read one more, and the default's validation leaves
# out up to 4 more rings and fits its base on the 4 beyond them (up to order 4: 4 + 4
# + 1); the loft base of a band reaches 2 rings past those and fixes its coordinate on
# the ring beyond (4 + 4 + 2 + 1), so a band's loft is scored at every hole size.
_MARGIN = 11


def pull(V: ArrayLike, F: Faces, region: ArrayLike, method: str = DEFAULT,
         iterations: int | None = None, rest: ArrayLike | None = None,
         **options: Any) -> Points:
    """Pull the dents out of ``region`` of the mesh V, F; returns the new (n, 3) positions.

    V: (n, 3) vertex positions. F: faces, an (m, k) index array or a sequence of index
    sequences of any sizes (n-gons are fanned into triangles internally; the vertices
    are the same). region: integer vertex indices (weight 1), or (n,) floats in [0, 1]
    (a soft falloff: each vertex moves that fraction of the way to the pulled surface),
    or an (n,) boolean mask. Vertices with weight 0 never move, and neither do those on
    an open border of the mesh, but the region's own ones there: the rest-free default
    moves them onto the base it fills their part from where they are dented
    (:func:`palooza.dent.fairing.border_fill`), and the rest-pose modes fill them with
    the rest of the region. method: one of :data:`METHODS`
    ("fair", the default, measured on ``benchmarks/bench_dent_family.py``; "geodesic",
    the talk's method; and the baselines). iterations: the method's own count (None:
    its default); options go to the method (see each function's docstring). rest: the
    (n, 3) rest pose V was deformed from, for "fair" (the rest-pose mode,
    :class:`palooza.dent.rest.RestFill`: the rest's detail in the region survives) and
    "deltamush" (which needs it). The same as
    ``Puller(V, F, region, method, iterations, rest, **options)(V)``.
    """
    return Puller(V, F, region, method, iterations, rest, **options)(V)


class Puller:
    """Dent pulling set up once on a first frame and applied to any number of frames.

    Takes the arguments of :func:`pull`. Construction validates and triangulates the
    mesh and cuts out the region's patch; for the methods that are a fixed operator on
    the positions it also sets that up on V: the default "fair" with one iteration (its
    validated fill, factored), "fair" with a rest pose and "deltamush". Calling
    ``puller(V_frame)`` with positions of the same mesh (an animated frame) then costs a
    back-substitution (and the refit of the fill's bases), so the result changes only as
    much as the surroundings do; a frame is checked for its size, finite values and
    degenerate triangles in the patch where the method reads them (the mesh's topology
    was checked once). The other methods run on each frame's patch (polygons fanned
    again where a frame needs another fan, as :func:`pull` would). ``patch`` is the
    :class:`DentPatch` worked on.
    """

    def __init__(self, V: ArrayLike, F: Faces, region: ArrayLike, method: str = DEFAULT,
                 iterations: int | None = None, rest: ArrayLike | None = None,
                 **options: Any) -> None:
        if method not in METHODS:
            raise PaloozaError(f"unknown dent method {method!r}; choose from {', '.join(METHODS)}")
        self.patch = patch = DentPatch(V, F, region)
        self.method, self.options = method, dict(options)
        if iterations is not None:
            self.options["iterations"] = int(iterations)
        if rest is not None:
            rest = np.asarray(rest, dtype=np.float64)
            if rest.shape != patch.V.shape or not np.isfinite(rest).all():
                raise PaloozaError(f"the rest pose must be finite and shaped like the mesh's "
                                   f"vertices {patch.V.shape} (got {rest.shape})")
            rest = rest[patch.vertices]
        if method == "fair" and rest is None:
            self.options["edge"] = patch.edge
        local = patch.V[patch.vertices]
        self._fill = _operator(method, local, patch, rest, self.options)
        # Polygons are fanned from corners chosen on the positions, so a frame may fan
        # them differently; triangles fan one way only.
        self._faces = F
        self._fanned = not (isinstance(F, np.ndarray) and F.ndim == 2 and F.shape[1] == 3)

    def __call__(self, V: ArrayLike) -> Points:
        """(n, 3) positions of the frame ``V`` (same mesh) with its dents pulled."""
        V = np.asarray(V, dtype=np.float64)
        patch = self.patch
        if self._fill is None and self._fanned \
                and not np.array_equal(triangulate(self._faces, V), patch.triangles):
            patch = DentPatch(V, self._faces, patch.region)
        elif V is not patch.V:
            # A set-up operator never reads a frame's triangles, only its positions.
            patch.check_frame(V, triangles=self._fill is None)
        local = V[patch.vertices]
        if self._fill is not None:
            return patch.blend(V, self._fill(local))
        return patch.blend(V, METHODS[self.method](local, patch.faces, patch.free,
                                                   **self.options))


def _operator(method, V, patch, rest, options):
    """The set-up-once operator of ``method`` on the patch's positions V, or None (per
    frame). The rest-pose modes fill the region's vertices on the mesh's open border
    with the rest of it, as Blender's Corrective Smooth smooths them unless its boundary
    is pinned (``use_pin_boundary``, off by default): held, they kept a dent that runs
    to the border (on posed plane cases, 20 times the rest mode's error with them
    moved)."""
    F, free = patch.faces, patch.free
    if rest is not None:
        if method == "fair":
            return RestFill(rest, F, free | patch.edge, V)
        if method == "deltamush":
            return DeltaMush(rest, F, free | patch.edge, **options)
        raise PaloozaError(f"method {method!r} takes no rest pose (fair and deltamush do)")
    if method == "deltamush":
        raise PaloozaError("delta mush needs the rest pose: rest=V_rest")
    if method == "fair" and options.get("iterations", 1) == 1:
        return fill_operator(V, F, free, options.get("order"), options.get("edge"))
    return None


class DentPatch:
    """The part of a mesh a pull works on: the region and the rings of fixed surroundings.

    Validates V, F (see :func:`palooza.polymesh.validate_triangles`) and the region; holds
    the mesh's triangles, the (n,) ``region`` weights, the patch's global vertex indices
    ``vertices``, its triangles ``faces`` in local indices (oriented alike, see
    :func:`palooza.polymesh.orient`: the input's winding may vary), the local mask ``free`` of
    the vertices a fill moves, the mask ``edge`` of the region's vertices on the mesh's
    open border (which only the default and the rest-pose modes move) and the
    ``weights`` of both.
    """

    def __init__(self, V: ArrayLike, F: Faces, region: ArrayLike) -> None:
        self.V = np.asarray(V, dtype=np.float64)
        self.triangles = triangulate(F, self.V)
        validate_triangles(self.V, self.triangles)
        n = len(self.V)
        self.region = weights = region_weights(region, n)
        border = border_vertices(self.triangles, n)
        free = (weights > 0.0) & ~border
        if not free.any():
            raise PaloozaError("the region has no vertex that may move (all on the mesh border)")
        near = free.copy()
        for ring in rings(adjacency(self.triangles, n), free, _MARGIN):
            near |= ring
        faces = self.triangles[near[self.triangles].any(axis=1)]
        self.vertices = np.unique(faces)
        local = np.full(n, -1)
        local[self.vertices] = np.arange(len(self.vertices))
        # Normals (the bases' fits, the rest pose's frames) need one orientation.
        self.faces = orient(local[faces], len(self.vertices))
        self.free = free[self.vertices]
        self.edge = ((weights > 0.0) & border)[self.vertices]
        count, label = connected_components(adjacency(self.faces, len(self.vertices)),
                                            directed=False)
        if np.bincount(label[~self.free], minlength=count).min() == 0:
            raise PaloozaError("the region covers a whole closed piece of the mesh: there is "
                               "nothing around it to pull it from")
        self.weights = np.where(self.free | self.edge, weights[self.vertices], 0.0)

    def check_frame(self, V: Points, triangles: bool = True, tol: float = 1e-12) -> None:
        """Raise :class:`PaloozaError` unless ``V`` is a finite frame of this mesh and,
        with ``triangles``, its patch triangles are not degenerate
        (:func:`palooza.polymesh.check_degenerate`, for the patch alone)."""
        if V.shape != self.V.shape:
            raise PaloozaError(f"a frame has {V.shape} positions for the mesh's {self.V.shape}")
        if not np.isfinite(V).all():
            bad = np.flatnonzero(~np.isfinite(V).all(axis=1))
            raise PaloozaError(f"{len(bad)} vertices of a frame have NaN or infinite "
                               f"coordinates (first: {int(bad[0])})")
        if not triangles:
            return
        check_degenerate(V[self.vertices], self.faces, tol)

    def blend(self, V: ArrayLike, moved: Points) -> Points:
        """Full (n, 3) positions: ``V`` with the patch moved toward ``moved`` by the weights."""
        out = np.array(V, dtype=np.float64)
        base = out[self.vertices]
        out[self.vertices] = base + self.weights[:, None] * (moved - base)
        return out


def region_weights(region: ArrayLike, n: int) -> NDArray[np.float64]:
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

