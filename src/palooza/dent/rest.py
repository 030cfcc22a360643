"""The rest-pose mode of the default pull: the dent goes, the rest pose's detail stays.

In a rig the dent comes from deforming a rest (bind) pose that has none. Per connected
part of the region, the pose's deformation of the rest is split into a polynomial map
(quadratic or cubic) fitted on the undented rings around the part and a remainder; the
remainder, smooth where the pose is, is filled across the part by a k-harmonic fill on
the rest surface.
Where the dent runs past the part into those rings, the remainder is filled from the
rings beyond them instead, and what that misses on the near rings is tapered in.
"""

from functools import cache
from itertools import combinations_with_replacement

import numpy as np
from numpy.typing import ArrayLike

from palooza.dent.arrays import Mask, Points, Triangles
from palooza.dent.fairing import region_parts
from palooza.dent.operators import vertex_normals
from palooza.dent.polyharmonic import PolyharmonicFill, fill_operators
from palooza.errors import PaloozaError
from palooza.polymesh import adjacency, rings

# The near rings that a dent running past the part may reach (see _dented_rings).
_NEAR = 2
# The near rings count as dented where what the fill from beyond them misses there has
# the dent's sign along the normals to this share (the signed sum over the absolute sum)
# and lies along the normals to this share of its RMS (see _dented_rings). On the posed
# family (seed 11, 100 cases) seven of the ten dents running past the part gave 0.89 to
# 1.00 and 0.994 to 1.000: the rest mode from the near rings ended there 0.48 to 1.05 of
# the biharmonic fill's error, up to 3.3 times Delta Mush's, and tapered 0.17 to 0.31.
# The other three (0.15 to 0.87, 0.28 to 0.83) ended at 0.17 to 0.26 untapered. An
# extrapolation's miss there has a part across the normals: of the other 90 cases four
# parts passed both (two pits on a twisted sphere, 1.06 -> 0.80; a crease, 0.157 ->
# 0.126; a pit and a torus trough, unchanged to three digits); the nearest below, 0.90.
# Read on the first ring alone, the same shares caught four dents of posed seed 13 that
# reach only that ring (0.91 to 1.00 and 0.95 to 1.00; over both rings, 0.59 to 0.94
# with the dent's sign), and changed one case of seeds 11 and 12, for the better.
_DENTED_SIGN = 0.85
_DENTED_ALONG = 0.95


class RestFill:
    """Pull dents out of frames of a posed mesh, keeping the detail of its rest pose.

    Built from the rest positions ``rest`` (n, 3), the triangles F, the mask ``free``
    and a first posed frame V; calling it with a frame X returns, for each connected
    part of ``free``,

        A(rest) + fill(X - A(rest))

    where A is the polynomial map of the rest positions of ``degree`` 1 to 3 (by
    default 2, or 3 where :func:`_degree` finds the cubic map better on V) that best
    takes the rest to X on the ``band`` rings
    around the part (least squares) and fill the k-harmonic fill of the
    remainder over the rest surface, factored once (Botsch & Kobbelt 2004; on the
    displacement, as in Botsch & Sorkine 2008, "On linear variational surface
    deformation methods"). An affine pose of an undented region therefore comes back
    to rounding, and so does every wrinkle, crease and bulge of the rest; only the
    smooth remainder of the pose beyond the fitted map (small for a bend or twist over
    the part's size) is interpolated across the part. The order
    (2 or 3) is picked per part by leave-out validation on V, as in
    :func:`palooza.dent.fairing.validated_fill`, with the biharmonic fill as the safe
    candidate, and by the fill's sensitivity to the part's first ring
    (:meth:`_order`). Where the dent runs past the part into its first rings
    (:func:`_dented_rings`, read on V), which the pull does not move, a fill from them
    would carry the dent's slope inward: there the map (quadratic unless ``degree``
    says) is fitted on the rings beyond them, the remainder is filled from there over
    the part and those rings (of the order picked for the part), and what that misses
    on them is filled over the part as a membrane (harmonic), so the part meets them
    where they are without their slope.
    """

    def __init__(self, rest: ArrayLike, F: Triangles, free: Mask, V: Points, band: int = 3,
                 degree: int | None = None) -> None:
        rest = np.asarray(rest, dtype=np.float64)
        A = adjacency(F, len(rest))
        operators = fill_operators(rest, F)
        self.parts: list[tuple[Mask, Mask, Points, PolyharmonicFill, PolyharmonicFill | None]] = []
        for part in region_parts(F, free):
            layers = rings(A, part, 2 * max(band, _NEAR))
            ring = np.any(layers[:band], axis=0)
            fills = _fills(rest, F, operators, {
                "part": part, "first": part | layers[0],
                "near": part | np.any(layers[:_NEAR], axis=0), "band": part | ring})
            chosen = degree or _degree(rest, part, layers, band, V, fills)
            terms = _terms(rest, ring, chosen)
            order = self._order(rest, part, layers, band, V, terms, chosen, fills)
            tapered = self._tapered(rest, F, part, layers, V, degree or 2, order, fills)
            if tapered:
                self.parts.append(tapered)
                continue
            self.parts.append((part, ring, terms, fills("part", order), None))

    def _order(self, rest, part, layers, band, V, terms, degree, fills):
        """The order of the part's fill: 3 where that validates better than order 2 and
        is no more sensitive than it to the first ring, else 2 (``fills``: the part's
        fills, as :func:`_fills`).

        Validation leaves out the part and its ``band`` rings, fills them from the rings
        beyond and scores the fill on the rings. The sensitivity is how far the part
        moves when the first ring, which a dent at the region's edge reaches, is left
        out too (filled from the ``band`` rings after it): a dent there is a fault in
        the fill's data, and order 3, which carries the rings' slope and curvature
        inward, can turn it into a bulge several times deeper (on a large sliver
        region, 3.4 times the dent's own error)."""
        ring = np.any(layers[:band], axis=0)
        beyond = np.any(layers[band:2 * band], axis=0)
        if not beyond.any():  # a small piece of the mesh: nothing to validate on
            return 2
        remainder = _remainder(V, terms, beyond)
        scores = {k: _rms(fills("band", k)(remainder) - remainder, ring) for k in (2, 3)}
        if not (np.isfinite(scores[3]) and scores[3] < scores[2]):
            return 2
        after = np.any(layers[1:band + 1], axis=0)
        near, far = _remainder(V, terms, ring), _remainder(V, _terms(rest, after, degree), after)
        moved = {k: _shift(fills("part", k), fills("first", k), near, far, part) for k in (2, 3)}
        return 3 if moved[3] <= moved[2] else 2

    def _tapered(self, rest, F, part, layers, V, degree, order, fills):
        """The part's tapered fill where its :data:`_NEAR` rings, or its first ring
        alone, are dented (else None): the map fitted on the next :data:`_NEAR` rings,
        the fill of the remainder over the part and its near rings from beyond them (of
        the ``order`` :meth:`_order` picks for the part), and the harmonic fill over the
        part of what that fill misses on the near rings (a membrane, which carries the
        dent's depth there but not its slope: a bi- or triharmonic fill from the near
        rings carries the slope into the part).
        A dent that reaches only the first ring is read on that ring, filled from the
        second: in the test over both rings the second ring's clean miss dilutes it."""
        near = np.any(layers[:_NEAR], axis=0)
        beyond = np.any(layers[_NEAR:2 * _NEAR], axis=0)
        if not beyond.any():  # a small piece of the mesh: nothing beyond the near rings
            return None
        try:
            terms, far, dented = _ring_test(rest, F, fills("near", 3), part, near, beyond, V,
                                            degree)
        except PaloozaError:  # too little is fixed beyond the near rings
            return None
        if not (dented or _ring_test(rest, F, fills("first", 3), part, layers[0], layers[1], V,
                                     degree)[2]):
            return None
        if order != 3:  # the test reads order 3's miss; the fill takes the part's order
            far = fills("near", order)
        return part, beyond, terms, far, fills("part", 1)

    def __call__(self, V: ArrayLike) -> Points:
        """(n, 3) positions with every region part pulled, each over the others."""
        X = np.array(V, dtype=np.float64)
        for part, fit, terms, fill, taper in self.parts:
            remainder = _remainder(X, terms, fit)
            filled = fill(remainder)
            if taper is not None:
                filled = filled + taper(remainder - filled)
            X[part] = (X - remainder + filled)[part]
        return X


def _ring_test(rest, F, fill, part, near, beyond, V, degree):
    """(terms, fill, dented): the map's monomials fitted on ``beyond``, ``fill`` (the
    triharmonic fill over the part and ``near``), and whether what it misses of the
    remainder on ``near``, filled from beyond them, shows the part's dent
    (:func:`_dented_rings`), read along the normals of V with the miss taken out, which
    is undented: a dented frame's normals tilt with the dent's slope, and the test would
    tilt with them."""
    terms = _terms(rest, beyond, degree)
    remainder = _remainder(V, terms, beyond)
    miss = remainder - fill(remainder)
    return terms, fill, _dented_rings(miss, vertex_normals(V - miss, F), part, near)


def _dented_rings(miss, normals, part, near):
    """Whether ``miss``, what the fill from beyond the near rings misses (0 beyond them),
    shows the part's dent running into the ``near`` rings: along the normals there with
    the sign it has in the part, to :data:`_DENTED_SIGN`, and along the normals rather
    than across them, to :data:`_DENTED_ALONG` of its RMS."""
    along = np.einsum("ij,ij->i", miss, normals)
    signed = along[near] * np.sign(np.mean(along[part]))
    total = float(np.sum(np.abs(signed)))
    if total == 0.0:
        return False
    share = float(np.sqrt(np.mean(signed ** 2) / np.mean(np.sum(miss[near] ** 2, axis=1))))
    return float(np.sum(signed)) >= _DENTED_SIGN * total and share >= _DENTED_ALONG


def _fills(rest, F, operators, masks):
    """fill(name, k): the k-harmonic fill over the rest surface of ``masks[name]`` (a part
    with some of its rings), factored the first time it is asked for and then kept: the
    degree's, the order's and the taper's tests ask for the same fills. ``operators``:
    the rest's :func:`palooza.dent.polyharmonic.fill_operators`, built once for all."""
    @cache
    def fill(name, k):
        return PolyharmonicFill(rest, F, masks[name], k, operators)
    return fill


def _degree(rest, part, layers, band, V, fills):
    """The degree of the part's map: 3 where the cubic map validates better than the
    quadratic and is no more sensitive than it to the first ring, else 2.

    Validation, as :meth:`RestFill._order`'s: the map is fitted on the ``band`` rings
    beyond the part's first ``band`` rings, and the biharmonic fill of its remainder
    over the part and those rings is scored on them. The sensitivity is how far the
    part moves when the first ring is left out of the fit and the fill
    (:func:`_shift`): a dent at the region's edge reaches that ring, and the cubic's
    ten more monomials follow it further."""
    ring = np.any(layers[:band], axis=0)
    beyond = np.any(layers[band:2 * band], axis=0)
    if beyond.sum() < 2 * 20:  # too few points to fit the cubic's 20 monomials
        return 2
    fill = fills("band", 2)
    remainders = [_remainder(V, _terms(rest, beyond, d), beyond) for d in (2, 3)]
    misses = [_rms(fill(R) - R, ring) for R in remainders]
    if not misses[1] < misses[0]:
        return 2
    after = np.any(layers[1:band + 1], axis=0)
    inner, wide = fills("part", 2), fills("first", 2)
    moved = [_shift(inner, wide, _remainder(V, _terms(rest, ring, d), ring),
                    _remainder(V, _terms(rest, after, d), after), part) for d in (2, 3)]
    return 3 if moved[1] <= moved[0] else 2


def _shift(inner, wide, near, far, part):
    """How far (RMS) the part moves when its first ring is left out: ``wide``, the fill
    over the part and that ring, of the remainder ``far`` fitted past the ring, against
    ``inner``, the part's own fill, of the remainder ``near`` fitted on it."""
    return _rms(wide(far) - far - inner(near) + near, part)


def _rms(D, mask):
    """RMS length of the rows of D on the mask."""
    return np.sqrt(np.mean(np.sum(D[mask] ** 2, axis=1)))


def _terms(rest, ring, degree):
    """(n, t) monomials of the rest positions up to ``degree`` (1 to 3), centred and
    scaled on the ring so the least-squares fit is well conditioned."""
    Q = rest - rest[ring].mean(axis=0)
    Q /= np.sqrt(np.mean(np.sum(Q[ring] ** 2, axis=1))) or 1.0  # one vertex: no spread
    columns = [np.ones(len(Q))]
    for d in range(1, degree + 1):
        columns += [np.prod(Q[:, list(c)], axis=1)
                    for c in combinations_with_replacement(range(3), d)]
    return np.stack(columns, axis=1)


def _remainder(V, terms, fit):
    """V minus the polynomial map of the rest fitted to V on the mask ``fit``. Directions
    the fit cannot see (a flat ring has no z) get no weight, by the pseudo-inverse."""
    coefficients = np.linalg.lstsq(terms[fit], V[fit], rcond=1e-10)[0]
    return V - terms @ coefficients
