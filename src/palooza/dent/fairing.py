"""Polyharmonic fairing of a dent region over fixed surroundings: palooza's default pull.

The region is filled with a bi- or triharmonic surface, either directly or as an offset
from a base fitted to the rim (a cubic height field, an implicit quadric, a torus; for
a band around a limb, a lofted generalized cylinder), or filled to the surroundings'
mean curvature; rim validation picks it per connected region. The region's own
vertices on the mesh's open border, which no fill can move, go onto a winning base
where they are dented (:func:`border_fill`).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import NamedTuple, TypeAlias

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import connected_components

from palooza.dent.arrays import Candidate, Mask, Operators, Points, Triangles
from palooza.dent.curvature import CurvatureBase
from palooza.dent.loft import LoftBase
from palooza.dent.operators import vertex_normals
from palooza.dent.polyharmonic import PolyharmonicFill, fill_operators
from palooza.dent.quadric import QuadricBase
from palooza.dent.torus import TorusBase
from palooza.errors import PaloozaError
from palooza.polymesh import adjacency, border_vertices, rings

# How much better than the safe biharmonic fill another candidate must validate to win.
MARGIN = 0.35
# The curvature fill's own margin: on the benchmark family its leave-out scores of 0.4
# to 0.6 came with errors of 0.1 to 0.5 of the safe fill's (its hole is larger there, so
# the curvature it carries across is extrapolated farther), and its base applies only
# where the surroundings' curvature is smooth (see CurvatureBase). At 0.62 to 0.68 (the
# second-best of its sizes) five family cases came with 0.53, 0.63, 0.66, 1.45 and 1.50
# (seed 28's coarse bent tube: 0.67 and 0.68, 1.45; seed 25's grid tube: 0.67 and 0.48,
# 0.53) and the tests' torus with 0.42: scores there do not tell, and the safe fill
# stands.
MARGINS = {"curvature": 0.6}
# Surroundings whose median distance off their own (trimmed) plane is at most this share
# of the safe fill's RMS move in the region count as flat (see flat_surroundings). On
# the benchmark family's planes the share was 0 to 0.002 (a dent running into the
# rings); on bumpy planes 0.087 at least, on every curved surface 0.38 at least.
FLAT = 0.05
# A winning base's RMS offset on the open border next to the region, as a share of the
# safe fill's RMS move, from which the border counts as dented (see dented_border): a
# tenth of the dent, as in the benchmark's width. On the family, parts at 0.33 to 1.25
# ended 1.02 to 1.37 times the safe fill's error, parts at 0.13 to 0.43 0.48 to 0.97
# times it, and parts under 0.1 0.80 times it or less.
DENTED_BORDER = 0.1
# How far the region's open-border vertices must lie off a base, over the RMS offset of
# the rings it is fitted on, to count as dented where the base would move them (see
# border_fill): off a base that does not fit its own rings either, they are where the
# surface is and the base is not. On the family the border vertices a base moved lay
# 18 to 10^14 times farther off it than its rings. On the held-out lumpy spheres: 0.55
# times (the quadric's rings lay 0.019 off it; moved, the case ended 1.5 times the
# biharmonic fill's error) and 2.0 times (0.37 times it).
OFF_FIT = 1.5
# The left-out holes' sizes, in rings around the region (see validated_fill). A base
# fitted on rings farther out extrapolates inward, and the rings a hole leaves out are
# only its outer part: the one-ring hole, whose ring lies next to the region, comes
# nearest the region's own fill. (On a wavy plane whose dent ran past the region's edge
# the fills over a cubic, a quadric and a torus scored 0.06 to 0.35 of the safe fill at
# two to four rings, 1.5 to 1.6 at one ring, and ended 1.6 times its error.)
BANDS = (1, 2, 3, 4)
# The default's candidates, (base or None, order); the first is the safe one. Order 0:
# the base alone, for a base that fills the region itself (its offset around it is 0).
CANDIDATES: tuple[Candidate, ...] = ((None, 2), ("cubic", 2), ("cubic", 3), ("loft", 2),
                                    ("curvature", 0), ("quadric", 2), ("quadric", 3),
                                    ("torus", 2), ("torus", 3))


class Score(NamedTuple):
    """A candidate's leave-out score (:func:`validation_scores`): its fill's RMS distance
    from the left-out rings' positions, and the RMS of that offset along their normals."""

    distance: float
    along: float


def polyharmonic_fill(V: Points, F: Triangles, free: Mask, order: int | None = None,
                      iterations: int = 1, edge: Mask | None = None) -> Points:
    """Replace the free vertices by the solution of (L M^-1)^(k-1) L X = 0, k = ``order``.

    The discrete k-harmonic surface over fixed surroundings (Botsch & Kobbelt 2004, "An
    intuitive framework for real-time freeform modeling"; Jacobson et al. 2010): with
    every vertex outside ``free`` fixed, the fill matches the first k rings around the
    region, which gives continuity of position (k = 1), tangent plane (k = 2) and
    curvature (k = 3). With k = 3 the surroundings' bending carries across the dent, so
    bent slopes stay bent; where the surface's curvature itself varies across the
    region, k = 2 can predict it better.

    order: k, 1 (membrane) to 4; None (the default) runs :class:`ValidatedFill`, which
    picks the order and the base per connected region by rim validation.
    iterations: how many times L (cotangent) and M (mass) are built and the fill
    solved, each time from the previous result; 1 uses the dented input's operators.
    edge: the region's vertices on the mesh's open border, which only the default moves,
    onto the base it fills their part from, where they are dented (:func:`border_fill`).
    """
    X = V.copy()
    for _ in range(iterations):
        X = fill_operator(X, F, free, order, edge)(X)
    return X


def fill_operator(V: Points, F: Triangles, free: Mask, order: int | None = None,
                  edge: Mask | None = None) -> ValidatedFill | PolyharmonicFill:
    """The fill of :func:`polyharmonic_fill` factored on V, F for any positions of the mesh:
    a :class:`ValidatedFill` (order None) or a :class:`PolyharmonicFill` of that order."""
    if order is None:
        return ValidatedFill(V, F, free, edge=edge)
    return PolyharmonicFill(V, F, free, order)


def validated_fill(V: Points, F: Triangles, free: Mask, bands: Sequence[int] = BANDS,
                   margin: float = MARGIN, operators: Operators | None = None,
                   fill: PolyharmonicFill | None = None,
                   edge: Mask | None = None) -> Candidate:
    """The fill, (base or None, order), that best predicts the region's undented rim.

    Candidates (:data:`CANDIDATES`): the biharmonic fill of the positions (Botsch &
    Kobbelt 2004), and the bi- or triharmonic fill of their offset from a base surface
    fitted to the surroundings, one of :data:`BASES`: ``"cubic"``, the least-squares
    cubic height field of the surroundings (:class:`CubicBase`, an osculating jet fit as
    in Cazals & Pouget 2003, "Estimating differential quantities using polynomial
    fitting of osculating jets"), which takes the surface's varying curvature across the
    region (an ellipsoid's) from the whole rim rather than from the k rings a fill sees;
    ``"loft"``, for a band around a limb, the generalized cylinder swept along the
    band's own centreline with the rims' cross-section
    (:class:`palooza.dent.loft.LoftBase`), which keeps the limb round where a fill
    shrinks it like a soap film; ``"curvature"``, the region filled to the
    surroundings' mean curvature (:class:`palooza.dent.curvature.CurvatureBase`, after
    Schneider & Kobbelt 2001), which keeps spheres, cylinders and tubes round where the
    fills flatten them (its candidate has order 0: the base alone, as it fills the
    region itself); ``"quadric"``, the implicit quadric fitted to the surroundings'
    points and normals (:class:`palooza.dent.quadric.QuadricBase`), exact on planes,
    spheres, cylinders, ellipsoids and saddles whatever their tessellation, where the
    curvature fill reads noise; and ``"torus"``, the torus fitted to the surroundings'
    points (:class:`palooza.dent.torus.TorusBase`), exact on a bent tube's bend (a limb
    at a joint), which no quadric is and the fills flatten, and on spheres (R = 0),
    from the points alone where the quadric reads the mesh's normals.
    Leave-out validation (:func:`validation_scores`): the region and b rings around it
    (which are not dented) are filled from what lies beyond, and each candidate is
    scored by how far its fill lands from those rings' actual positions.

    The plain biharmonic fill (None, 2) is the safe candidate, the one a selection
    falls back to: another wins only where it scores below ``margin`` (or its base's
    own, :data:`MARGINS`) times the safe one, and its offset along the rings' normals
    below the safe one's (on a finely jittered mesh most of the safe fill's score can
    be its slide along the surface, which costs nothing in distance to it), at every b
    in ``bands`` (:data:`BANDS`: left-out holes of several sizes must agree; a cubic
    that is no height field any more around a larger hole is near its limit, and the
    one-ring hole sees a dent that runs past the region into its rings), except that a
    base whose fit needs rings beyond the hole (the loft, the curvature fill) needs to
    win at two b only (:func:`_wins`); the best at the largest b then wins, except that
    a winning loft is taken over the others (the left-out rings are not dented, so no
    score sees where along the surface a base puts a dented vertex; on a band the
    loft's move is skinning's own), but a winner gives way to the next where its base does not apply
    around the region itself (the scores fit it around the larger holes) or the open
    border next to the region is off it (:func:`dented_border`: no score sees a dent
    that reaches the border).
    Where validation cannot tell, the result is the biharmonic fill's, and so it is
    where the surroundings are flat (:func:`flat_surroundings`): the biharmonic fill
    restores a plane exactly, so no base can do better there, and a base fitted to
    rings that are flat but for the dent's own reach into them bends with it; and so
    it is where the open border is off every winning base. (The
    triharmonic fill of the positions is no candidate: on the benchmark family its
    scores did not predict its error.) operators: :func:`fill_operators` of V, F, and
    fill: the region's biharmonic fill, if already built. edge: the region's own
    open-border vertices next to it, which the selection takes as moved onto the
    winning base (see :func:`border_fill`): the bases are fitted without them, their
    fills take them at offset 0, and they are not part of the dented border.
    """
    operators = operators or fill_operators(V, F)
    ranked = ranked_winners(V, F, free, bands, margin, operators, fill, edge)
    return _first_usable(V, F, free, ranked, operators, fill, edge)


def ranked_winners(V: Points, F: Triangles, free: Mask, bands: Sequence[int] = BANDS,
                   margin: float = MARGIN, operators: Operators | None = None,
                   fill: PolyharmonicFill | None = None,
                   edge: Mask | None = None) -> list[Candidate]:
    """The candidates that win :func:`validated_fill`'s validation, in its order of
    preference (a loft first, then by the score at the largest hole); none where the
    surroundings are flat."""
    operators = operators or fill_operators(V, F)
    if flat_surroundings(V, F, free, operators=operators, fill=fill):
        return []
    ratios: dict[Candidate, list[float]] = {}
    along: dict[Candidate, list[float]] = {}
    for band in bands:
        scores = validation_scores(V, F, free, band, operators, edge)
        if (None, 2) not in scores:
            continue  # this hole leaves nothing to fill it from: no candidate scores
        safe = scores[None, 2]
        for candidate, score in scores.items():
            ratios.setdefault(candidate, []).append(score.distance / safe.distance)
            along.setdefault(candidate, []).append(score.along / safe.along)
    winners = {c: r[-1] for c, r in ratios.items()
               if _wins(c, r, along[c], margin, len(bands))}
    # The left-out rings are not dented, so their scores cannot tell where along the
    # surface a base puts a dented vertex. On a band the loft moves it toward the limb's
    # axis, as skinning collapsed it (the quadric's normals differ on an elliptic limb).
    return sorted(winners, key=lambda c: (c[0] != "loft", winners[c]))


def _first_usable(V: Points, F: Triangles, free: Mask, ranked: list[Candidate],
                  operators: Operators, fill: PolyharmonicFill | None,
                  edge: Mask | None, band: int = 3) -> Candidate:
    """The first of the ranked winners whose base applies around ``free`` itself (the
    scores fit it around the larger holes: on a near-cylinder the torus of a hole's
    rings was within its bound and that of the region's past it) and is not off the
    open border next to it (:func:`dented_border`); else the safe fill."""
    for name, order in ranked:
        if not name:
            continue
        kind = BASES[name]
        if kind(V, F, _fitted_around(kind, free, edge), band, fill=fill).applies \
                and not dented_border(V, F, free, name, band, operators, fill, edge):
            return name, order
    return None, 2


def _wins(candidate: Candidate, ratios: list[float], along: list[float], margin: float,
          sizes: int) -> bool:
    """Whether a candidate's scores over the safe one's, at the hole sizes where it was
    scored, beat its margin, and its offsets along the rings' normals the safe one's
    (``along``, their ratios): at every one of the ``sizes``, or, for a base whose fit
    needs rings beyond the hole (the loft, the curvature fill), at two sizes at least.
    Such a base is the one whose score depends most on the hole's size: the loft's fit
    on the smallest holes' one or two rings (the pull's fit has three) can miss a fine
    limb's centreline, and the curvature fill carries the rings' curvature across a
    larger hole farther than across the region (on tori: 0.5 to 0.65 of the safe fill
    at b = 2 and 3, 0.7 to 1.2 at b = 4, for errors of 0.15 to 0.32 of the safe
    fill's). Along the normals, because a slide costs nothing in distance to the
    surface: on seed 25's 100,000-vertex jittered bent tube nearly all of the safe
    fill's scores was its slide along the tube, and bases at 0.06 to 0.3 of them ended
    1.08 to 3.6 times its error."""
    name = candidate[0]
    limit = MARGINS.get(name, margin) if name else margin
    won = [r < limit and a < 1.0 for r, a in zip(ratios, along, strict=True)]
    if name and BASES[name].needs_room:
        return sum(won) >= 2
    return len(ratios) >= sizes and all(won)


def flat_surroundings(V: Points, F: Triangles, free: Mask, band: int = 3,
                      operators: Operators | None = None,
                      fill: PolyharmonicFill | None = None) -> bool:
    """Whether the ``band`` rings around ``free`` lie in a plane, next to the dent.

    The discrete biharmonic fill reproduces a plane exactly (the cotangent Laplacian's
    linear precision), so where the rings are flat it is the answer. Flat here means
    that the rings' median distance from their plane (:func:`_trimmed_plane_distances`)
    is at most :data:`FLAT` times the RMS distance the region's biharmonic fill
    (``fill``, built here if not given) moves its vertices: the dent's size, as the
    rings alone cannot tell a plane from a gently curved surface at any absolute scale.
    The plane is fitted to the half of the rings nearest it, so a dent that runs into
    the rings on a plane does not count as curvature.
    """
    ring = np.any(rings(adjacency(F, len(V)), free, band), axis=0)
    if ring.sum() < 3:
        return False
    fill = _region_fill(V, F, free, operators, fill)
    return fill is not None and bool(np.median(_trimmed_plane_distances(V[ring]))
                                     <= FLAT * _move(V, free, fill))


def dented_border(V: Points, F: Triangles, free: Mask, name: str, band: int = 3,
                  operators: Operators | None = None, fill: PolyharmonicFill | None = None,
                  moved: Mask | None = None) -> bool:
    """Whether the open border next to ``free`` (the border vertices of its first ring,
    but those in ``moved``, which the fill moves onto the base) lies off the base
    ``name`` fitted on ``band`` rings, by an RMS of at least :data:`DENTED_BORDER` times
    the safe fill's RMS move in the region.

    The pull never moves the open border outside the region (nor in it, but onto a
    winning base: see :class:`ValidatedFill`), and no left-out ring lies beyond it, so a
    dent that reaches it is seen by no validation score; the offset fill over the base
    and the safe fill both carry it into the region, and which carries it better is
    not known. On the family, parts of sliver spheres and ellipsoids next to a dented
    border validated a quadric at 0.03 to 0.2 of the safe fill and ended 1.02 to 1.37
    times its error there (the base alone was 15 times closer to the surface than
    either next to the border).
    """
    first = rings(adjacency(F, len(V)), free, 1)[0] & border_vertices(F, len(V))
    if moved is not None and not BASES[name].fills_region:
        first &= ~moved
    return bool(first.any()) and _off_base(V, F, free, name, first, band, operators, fill,
                                           moved)


def _off_base(V: Points, F: Triangles, free: Mask, name: str, vertices: Mask, band: int,
              operators: Operators | None, fill: PolyharmonicFill | None,
              edge: Mask | None, beyond_fit: bool = False) -> bool:
    """Whether ``vertices`` lie off the base ``name`` (fitted around ``free`` and
    ``edge``, :func:`_fitted_around`) by an RMS of :data:`DENTED_BORDER` times the safe
    fill's RMS move in the region or more; with ``beyond_fit``, also by :data:`OFF_FIT`
    times the RMS offset of the rings it is fitted on (which are not dented)."""
    # The region's own fill (a base fitted around its border vertices too reuses it).
    fill = _region_fill(V, F, free, operators, fill)
    if fill is None:
        return False
    fitted = _fitted_around(BASES[name], free, edge)
    base = BASES[name](V, F, fitted, band, fill=fill)
    offset = np.linalg.norm(V - base(V), axis=1)
    off = float(np.sqrt(np.mean(offset[vertices] ** 2)))
    dented = off >= DENTED_BORDER * _move(V, free, fill)
    if not (dented and beyond_fit):
        return dented
    ring = np.any(rings(adjacency(F, len(V)), fitted, band), axis=0) \
        & ~border_vertices(F, len(V))
    return not ring.any() or off >= OFF_FIT * float(np.sqrt(np.mean(offset[ring] ** 2)))


def border_fill(V: Points, F: Triangles, free: Mask, edge: Mask, band: int = 3,
                operators: Operators | None = None,
                fill: PolyharmonicFill | None = None) -> tuple[Candidate, Mask]:
    """The fill for the region ``free`` (see :func:`validated_fill`) and the mask of its
    open-border vertices ``edge`` (the region's, next to it) that the fill moves onto
    its base: none, or all of them.

    First the fill with them held, as the rest of the border. Where the best winner
    there cannot be used (off the dented border, or its base not applying around the
    region: :func:`validated_fill`), the selection is made again as if the winning base
    moved them (fitted without them, its offset fill taking them at offset 0): a winner
    there is taken, and moves them, where they are dented (off its base by
    :data:`DENTED_BORDER` of the dent or more, and by :data:`OFF_FIT` times the offset
    of the rings it is fitted on: :func:`_off_base`); elsewhere the first
    selection stands (the next usable winner or the safe fill). Held, the dent there
    stays, the fill carries it inward, and no score sees it (:func:`dented_border`);
    moved where they are not dented, they would trade their own positions, which are
    right, for the base's, which is extrapolated: on the family, wins of 0.01 to 0.06
    times the biharmonic fill's error went to 0.02 to 0.17.
    """
    held = np.zeros(len(V), dtype=bool)
    operators = operators or fill_operators(V, F)
    ranked = ranked_winners(V, F, free, operators=operators, fill=fill)
    candidate = _first_usable(V, F, free, ranked, operators, fill, None)
    if not edge.any() or (ranked and candidate == ranked[0]):
        return candidate, held
    name, order = validated_fill(V, F, free, operators=operators, fill=fill, edge=edge)
    if name is None or BASES[name].fills_region \
            or not _off_base(V, F, free, name, edge, band, operators, fill, edge, True):
        return candidate, held
    return (name, order), edge


def _fitted_around(kind: type[Base], free: Mask, edge: Mask | None) -> Mask:
    """The mask a base is fitted around: the region ``free`` and its open-border vertices
    ``edge``, which are dented as it is (no base may fit on them), but for a base that
    fills the region itself (whose offset is 0 around it anyway)."""
    return free if edge is None or kind.fills_region else free | edge


def _region_fill(V: Points, F: Triangles, free: Mask, operators: Operators | None,
                 fill: PolyharmonicFill | None) -> PolyharmonicFill | None:
    """The region's biharmonic fill (``fill``, built here if not given); None where too
    little is fixed around the region to fill it."""
    try:
        return fill or PolyharmonicFill(V, F, free, 2, operators)
    except PaloozaError:
        return None


def _move(V: Points, free: Mask, fill: PolyharmonicFill) -> float:
    """The RMS distance the region's biharmonic ``fill`` moves its vertices: the dent's
    size, the scale of the selection's limits."""
    return float(np.sqrt(np.mean(np.sum((fill(V) - V)[free] ** 2, axis=1))))


def _trimmed_plane_distances(P: Points, refits: int = 3) -> NDArray[np.float64]:
    """(n,) distances of the points P from the plane fitted (PCA) to the half of them
    nearest it: a least-trimmed-squares fit (Rousseeuw 1984), refitted ``refits``
    times from the least-squares plane of all of them.

    On the family's planes whose dent runs into the rings, the rings' RMS distance
    from their least-squares plane was up to 0.36 of the dent's move (a curved
    surface's lowest: 0.53), and a base fitted to the bent rings won and ended up to
    1.08 times the biharmonic error; the median distance from the trimmed plane is at
    most 0.002 of it there, and 0.38 or more on every curved surface.
    """
    keep = np.ones(len(P), dtype=bool)
    for _ in range(refits + 1):
        centre = P[keep].mean(axis=0)
        normal = np.linalg.svd(P[keep] - centre, full_matrices=False)[2][-1]
        distance = np.abs((P - centre) @ normal)
        keep = distance <= np.median(distance)
    return distance


def validation_scores(V: Points, F: Triangles, free: Mask, band: int = 3,
                      operators: Operators | None = None,
                      edge: Mask | None = None) -> dict[Candidate, Score]:
    """{candidate: :class:`Score` on the left-out rings} for the :data:`CANDIDATES`
    that apply.

    The region and the ``band`` rings around it are filled from what lies beyond (a
    base fitted on the next ``band`` rings); a base is a candidate only where it
    ``applies`` to both the region and the region with its rings: the cubic where the
    rings of both its fits are a height field over the fit's frame (not on a band
    around a limb, nor across most of a tube's girth), the loft where both are bands.
    The left-out rings stop at the mesh's open border, and short of it they keep the
    region's own distance from it, up to the three rings the triharmonic fill reads
    (:func:`_nearer_border`): a hole nearer the border than the region leaves its fills
    fewer fixed rings there than the region's have, and each candidate is then scored on
    a fill it will not make. The score is the RMS distance of the fill from the rings'
    positions (and the RMS of that offset along the rings' vertex normals), except for
    a base that ``slides`` vertices along the surface (the curvature fill, on operators
    of its own): its offsets along the normals are compared with the safe fill's, and
    the score is the safe one's times that ratio (a slide costs nothing in distance to
    the surface, and counting it would hide the gain). A candidate whose fill is not
    finite is left out, and nothing is scored where the hole leaves too little fixed to
    fill it or no left-out vertex off the border. Scores are floored at 1e-12 of the
    rings' size, so candidates that all restore the rings exactly (a plane) tie and the
    first (the safe one) is kept.
    ``edge``: the region's open-border vertices that a base's fill moves onto the base
    (see :class:`ValidatedFill`); the bases are fitted without them and their fills
    take them at offset 0, as the region's fill will.
    """
    A = adjacency(F, len(V))
    ring = np.any(rings(A, free, band), axis=0) & ~_nearer_border(A, F, free)
    if not ring.any():
        return {}  # every left-out vertex is on the border: nothing to score on
    test = free | ring
    floor = 1e-12 * float(np.ptp(V[ring], axis=0).max())
    operators = operators or fill_operators(V, F)
    fills: dict[int, PolyharmonicFill] = {}
    try:
        fills[2] = PolyharmonicFill(V, F, test, 2, operators)
    except PaloozaError:  # too little is fixed around this hole
        return {}
    offsets: dict[str | None, Points] = {None: np.zeros_like(V)}
    for base_name, Base in BASES.items():
        base = Base(V, F, _fitted_around(Base, test, edge), band, fill=fills[2])
        if base.applies and Base(V, F, _fitted_around(Base, free, edge), band,
                                 fit=False).applies:
            offsets[base_name] = V - base(V)
            if edge is not None and not Base.fills_region:
                offsets[base_name][edge] = 0.0
    scores: dict[Candidate, Score] = {}
    normals = vertex_normals(V, F)[ring]
    safe_along = 0.0  # the safe fill's RMS offset along the normals (the first candidate)
    for name, k in CANDIDATES:
        if name not in offsets:
            continue
        if k and k not in fills:
            try:
                fills[k] = PolyharmonicFill(V, F, test, k, operators)
            except PaloozaError:  # too little is fixed around this hole
                return {}
        offset = offsets[name]
        if name is None:
            X = fills[k](V)
        else:
            X = (V - offset) + fills[k](offset) if k else V - offset
        D = (X - V)[ring]
        error = float(np.sqrt(np.mean(np.sum(D * D, axis=1))))
        along = float(np.sqrt(np.mean(np.sum(D * normals, axis=1) ** 2)))
        if name is None:
            safe_along = max(along, floor)
        elif BASES[name].slides and (None, 2) in scores:
            error = scores[None, 2].distance * along / safe_along
        if np.isfinite(error) and np.isfinite(X[test]).all():
            scores[name, k] = Score(max(error, floor), max(along, floor))
    return scores


def _nearer_border(A: csr_matrix, F: Triangles, free: Mask, reach: int = 3) -> Mask:
    """The vertices on the mesh's open border (which no fill moves) and those
    nearer it than the region ``free`` is, up to ``reach`` - 1 rings from it.

    On a saddle whose region lay two rings from the border, left-out rings that ran up
    to the border left the safe fill a single fixed ring there, where the region's fill
    has two; it validated 150 to 1000 times worse than the bases, and the triharmonic
    fill over the cubic that won ended 2.4 times its error.
    """
    near = border_vertices(F, len(free))
    for _ in range(reach - 1):
        grown = near | (A @ near.astype(np.float64) > 0)
        if (grown & free).any():
            break
        near = grown
    return near


def region_parts(F: Triangles, free: Mask, reach: int = 0) -> list[Mask]:
    """Boolean masks of the connected parts of the region ``free`` (largest first).

    With ``reach``, parts whose ``reach`` rings around them meet are one part: a base
    fitted to the rings around one part, and its validation, would otherwise read the
    other's dented vertices as surroundings.
    """
    A = adjacency(F, len(free))
    near = free | np.any(rings(A, free, reach), axis=0) if reach else free
    idx = np.flatnonzero(near)
    count, label = connected_components(A[idx][:, idx], directed=False)
    idx, label = idx[free[idx]], label[free[idx]]
    parts = []
    for k in np.argsort(-np.bincount(label, minlength=count), kind="stable"):
        mask = np.zeros(len(free), dtype=bool)
        mask[idx[label == k]] = True
        parts.append(mask)
    return parts


class ValidatedFill:
    """The default fill: per connected region, the candidate :func:`validated_fill` picks.

    Built once from the surface V, F and the mask ``free`` (validation, base frames and
    factorizations); calling it with positions of the same mesh (an animated frame)
    refits the bases and back-substitutes. Parts whose ``band`` rings meet are validated
    and filled as one (:func:`region_parts`). The parts that fill from a base go first,
    one after another, each over the others as they are; then every part left to the
    safe fill is filled in one solve over them all, so that where validation cannot
    tell anywhere the result is the whole region's biharmonic fill (parts two rings
    apart or less are coupled by it, and filling them in turn would differ).

    ``edge``: the region's vertices on the mesh's open border. No fill can move them
    (nothing lies beyond them to fill them from), but a part filled from a base may move
    those in its first ring onto the base, its offset fill taking them at offset 0
    (:func:`border_fill`): a dent that reaches the border then goes there too, where
    held it would stay and be carried inward by the fill.
    """

    def __init__(self, V: Points, F: Triangles, free: Mask, band: int = 3,
                 edge: Mask | None = None) -> None:
        self.parts: list[tuple[Mask, Base, PolyharmonicFill | None, Mask]] = []
        operators = fill_operators(V, F)
        A = adjacency(F, len(V))
        edge = np.zeros(len(V), dtype=bool) if edge is None else edge
        safe: list[PolyharmonicFill] = []
        for part in region_parts(F, free, band):
            biharmonic = PolyharmonicFill(V, F, part, 2, operators)
            (name, order), moved = border_fill(V, F, part, rings(A, part, 1)[0] & edge,
                                               band, operators, biharmonic)
            filled = part | moved  # what the part's fill writes
            base = BASES[name](V, F, filled, band, fill=biharmonic) if name else None
            if base is None or not np.isfinite(base(V)[part]).all():
                safe.append(biharmonic)
                continue
            fill = biharmonic if order == 2 else \
                PolyharmonicFill(V, F, part, order, operators) if order else None
            self.parts.append((filled, base, fill, moved))
        # One safe part's own fill is the fill over them all.
        self.safe = safe[0] if len(safe) == 1 else PolyharmonicFill(
            V, F, np.any([f.free for f in safe], axis=0), 2, operators) if safe else None

    def __call__(self, V: ArrayLike) -> Points:
        """(n, 3) positions with every region part filled from the others in ``V``."""
        X = np.array(V, dtype=np.float64)
        for filled, base, fill, moved in self.parts:
            B = base(X)
            offset = X - B
            offset[moved] = 0.0
            X[filled] = (B + fill(offset) if fill else B)[filled]
        return self.safe(X) if self.safe else X


class CubicBase:
    """Projection onto the cubic height field fitted to the rings around a region.

    The frame is the principal axes (PCA) of the ``band`` rings around ``free`` in V,
    fixed at construction; calling it with positions fits z = p(x, y), a polynomial of
    degree 3, to those rings by least squares in that frame and moves every vertex along
    the frame's z onto it, so V - base(V) is the height off the fit (0 on the rings
    wherever the surroundings are such a height field, e.g. a plane). ``applies``
    says whether the rings are a height field over the frame at all: every ring
    vertex normal on the same side of the frame's plane. ``fit`` and ``fill`` are there
    for the interface of :data:`BASES` (a base asked only whether it applies; the
    region's biharmonic fill, which bases that start from it reuse): the frame is all
    this base sets up.
    """

    # Whether its fit needs rings beyond the region (see fairing._wins).
    needs_room = False
    # Whether it moves vertices along the surface as well as onto it (validation_scores).
    slides = False
    # Whether it fills the region itself, so that its offset around it is 0.
    fills_region = False

    def __init__(self, V: Points, F: Triangles, free: Mask, band: int, fit: bool = True,
                 fill: PolyharmonicFill | None = None) -> None:
        self.ring = np.any(rings(adjacency(F, len(V)), free, band), axis=0)
        # A cubic has 10 coefficients: fewer ring vertices cannot fit one.
        self.applies = int(self.ring.sum()) >= 10
        if not self.applies:
            return
        P = V[self.ring]
        if len(P) < 3:
            raise PaloozaError(f"the region leaves {len(P)} vertices around it: at least 3 "
                               "are needed to fit the surface it is pulled toward")
        self.origin = P.mean(axis=0)
        self.frame = np.linalg.svd(P - self.origin, full_matrices=False)[2]
        up = vertex_normals(V, F)[self.ring] @ self.frame[2]
        self.applies = bool(np.all(up > 0.0) or np.all(up < 0.0))

    def __call__(self, V: ArrayLike) -> Points:
        """(n, 3): ``V`` moved along the frame's z onto the cubic fitted to its rings."""
        Q = (np.asarray(V, dtype=np.float64) - self.origin) @ self.frame.T
        coefficients = np.linalg.lstsq(_cubic_terms(Q[self.ring]), Q[self.ring, 2],
                                       rcond=None)[0]
        Q[:, 2] = _cubic_terms(Q) @ coefficients
        return Q @ self.frame + self.origin


def _cubic_terms(Q: Points) -> Points:
    """(n, 10) monomials x^i y^j, i + j <= 3, of the frame coordinates Q (powers by
    products: a float power per term was most of a frame's refit)."""
    x, y = Q[:, 0], Q[:, 1]
    xs, ys = [np.ones_like(x), x], [np.ones_like(y), y]
    for _ in range(2):
        xs.append(xs[-1] * x)
        ys.append(ys[-1] * y)
    return np.stack([xs[i] * ys[d - i] for d in range(4) for i in range(d + 1)], axis=1)


# The bases a validated fill may fill the offset from, by name (see validated_fill).
Base: TypeAlias = CubicBase | LoftBase | CurvatureBase | QuadricBase | TorusBase
BASES: dict[str, type[Base]] = {
    "cubic": CubicBase, "loft": LoftBase, "curvature": CurvatureBase, "quadric": QuadricBase,
    "torus": TorusBase}
