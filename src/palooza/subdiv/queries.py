"""Closest-point and ray queries on the limit surface of a :class:`PatchTable`.

A BVH over the patches' Bezier hulls culls, then Newton's method on each candidate
patch refines; results are ptex locations, so they feed straight back into evaluation.
"""

from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike
from scipy.spatial import cKDTree

from palooza.errors import PaloozaError
from palooza.subdiv.basis import (
    DERIVATIVES,
    evaluate_power,
    power_basis,
    power_coefficients,
    power_to_bezier,
)
from palooza.subdiv.bvh import (
    BVH,
    inverse_directions,
    morton_codes,
    ray_box_interval,
)
from palooza.subdiv.patches import PatchTable

_SAMPLES = 5        # samples per patch side, for seeds and distance bounds
_CELLS = 4          # sub-patches per patch side whose hulls seed the ray solver
_CHUNK = 1 << 13    # queries per batch: keeps its candidate arrays small (cache-sized)
_PACKET = 16        # consecutive queries that traverse the BVH together
_SEED_EPS = 1.0     # seeds: a sample within (1 + this) times the nearest sample's distance
_RAY_PACKET = 4     # rays in a packet: their segments' box grows fast with more
_ITERATIONS = 12
_STEP_TOL = 1e-5    # Newton stops after a step below this (quadratic: error ~ its square)


class Hit(NamedTuple):
    """Query results, one row per query.

    point: (n, 3) limit-surface point; face: (n,) ptex face, -1 for a miss; u, v: (n,)
    ptex coordinates in that face; distance: (n,) from the query point or ray origin
    (inf for a miss); normal: (n, 3) unit ``dP/du x dP/dv`` (NaN for a miss).
    """

    point: np.ndarray
    face: np.ndarray
    u: np.ndarray
    v: np.ndarray
    distance: np.ndarray
    normal: np.ndarray


def closest_point(table: PatchTable, cv: ArrayLike, points: ArrayLike) -> Hit:
    """Closest points on the limit surface of ``table`` with control vertices ``cv``.

    table: a :class:`palooza.subdiv.patches.PatchTable`; cv: (n_cv, 3) its control
    vertices (``table.control_vertices(mesh_points)``); points: (n, 3) query points.
    Builds a :class:`LimitSurface`; keep one to query the same surface repeatedly.
    """
    return LimitSurface(table, cv).closest_point(points)


def raycast(table: PatchTable, cv: ArrayLike, origins: ArrayLike, directions: ArrayLike) -> Hit:
    """First hits of rays on the limit surface of ``table`` (see :func:`closest_point`).

    origins, directions: (n, 3); directions need not be unit length. Rays start at
    their origin (parameter 0), hit either side of the surface, and report the
    Euclidean distance from the origin.
    """
    return LimitSurface(table, cv).raycast(origins, directions)


class LimitSurface:
    """Query structure for one set of control vertices: patch polynomials, hulls, a BVH.

    Each patch is converted once to power-basis coefficients (fast evaluation of P and
    its first and second derivatives) and, cut into 4 x 4 cells, to the cells' Bezier
    control points, whose boxes bound the patch (convex-hull property) far more
    tightly than its B-spline control points do; the BVH is built over the union of
    each patch's cell boxes. Also kept: oriented boxes per patch and per 2 x 2 cell
    (finer lower bounds for tilted and curved patches) and a 5 x 5 grid of limit samples
    with their first and second derivatives, the samples in a k-d tree (seeds, first
    distance bounds and Newton's first step). Building costs a few vectorised passes
    over the patches; rebuild it for every new frame of an animated surface.

    table: the :class:`PatchTable`; cv: (n_cv, 3) control vertices; flip: reverse the
    reported normals (a left-handed mesh's front side is ``dP/dv x dP/du``).
    """

    def __init__(self, table: PatchTable, cv: ArrayLike, flip: bool = False) -> None:
        cv = np.asarray(cv, dtype=float)
        if cv.ndim != 2 or cv.shape[1] != 3:
            raise PaloozaError(f"control vertices have shape {cv.shape}, expected (n, 3)")
        if not np.all(np.isfinite(cv)):
            raise PaloozaError("control vertices are not finite (NaN or inf points)")
        self.table = table
        self.flip = flip
        self.coeffs = power_coefficients(cv[table.cvs])
        self.cell_lo, self.cell_hi = _cell_boxes(self.coeffs)
        self.lo, self.hi = self.cell_lo.min(axis=1), self.cell_hi.max(axis=1)
        self.oriented = _oriented_boxes(self.coeffs)
        self.oriented_cells = _oriented_boxes(self.coeffs, 2)
        self.samples, self.sample_jets = _sample_jets(self.coeffs)
        self.sample_norm2 = _norm2(self.samples)
        knots = np.linspace(0.0, 1.0, _SAMPLES)
        self.sample_s, self.sample_t = np.tile(knots, _SAMPLES), np.repeat(knots, _SAMPLES)
        self.bvh = BVH(self.lo, self.hi)
        # Median-of-extent splits: a quicker build than the default's, as good a tree here.
        self.sample_tree = cKDTree(self.samples.reshape(-1, 3), balanced_tree=False)
        self.diagonal = float(np.linalg.norm(self.hi.max(0) - self.lo.min(0))) if len(
            table) else 0.0

    def closest_point(self, points: ArrayLike) -> Hit:
        """Closest limit-surface point to each of ``points`` (n, 3), as a :class:`Hit`.

        Branch and bound: Newton's method on ``|P(s, t) - x|^2`` over the unit square
        (exact Hessian, active set at the edges) refines the patch of the nearest
        sample first; its exact distance then bounds a BVH search for every other
        patch whose box (then oriented boxes) could hold a closer point, each refined
        the same way from its nearest sample. The smallest distance wins.
        """
        x = _points(points, "points")
        return self._batched(x, None, self._closest_chunk)

    def raycast(self, origins: ArrayLike, directions: ArrayLike) -> Hit:
        """First intersection of each ray with the limit surface, as a :class:`Hit`.

        Rays are culled with the BVH's slab test, then with the patches' cell boxes;
        the centre of every cell the ray meets seeds Newton's method on the ray written
        as two planes, ``n_i . (P(s, t) - o) = 0`` (Kajiya 1982; Martin et al. 2000,
        "Practical ray tracing of trimmed NURBS surfaces"). The nearest root inside a
        patch's domain and in front of the origin wins.
        """
        o = _points(origins, "ray origins")
        d = _points(directions, "ray directions")
        if len(o) != len(d):
            raise PaloozaError(f"{len(o)} ray origins but {len(d)} directions")
        length = np.linalg.norm(d, axis=1)
        if np.any(length == 0.0):
            raise PaloozaError("ray directions must be non-zero")
        return self._batched(o, d / length[:, None], self._ray_chunk)

    def _batched(self, x, d, solve):
        n = len(x)
        patch = np.full(n, -1, dtype=np.int64)
        s, t = np.zeros(n), np.zeros(n)
        if n and len(self.table):
            order = np.argsort(morton_codes(x, self.lo.min(0), self.hi.max(0)), kind="stable")
            for start in range(0, n, _CHUNK):
                idx = order[start:start + _CHUNK]
                patch[idx], s[idx], t[idx] = solve(x[idx], None if d is None else d[idx])
        return self._hit(x, patch, s, t)

    def _closest_chunk(self, x, _):
        # Any sample makes a valid seed, so an approximate nearest one will do: eps=1 finds
        # one at most twice as far as the nearest, in practice nearly always the nearest
        # itself, in about half the time.
        near = self.sample_tree.query(x, eps=_SEED_EPS)[1]
        patch0 = near // (_SAMPLES * _SAMPLES)
        k0 = near % (_SAMPLES * _SAMPLES)
        s0, t0, f0 = self._newton_closest(patch0, x, k0)
        q, p = self._closest_candidates(x, f0)
        other = p != patch0[q]
        q, p = q[other], p[other]
        # Two finer lower bounds, each on the survivors of the one before: the patch's
        # oriented box, then those of its 2 x 2 cells.
        for frame, lo, hi in (self.oriented, self.oriented_cells):
            inside = _oriented_distance2(frame[p], lo[p], hi[p], x[q]) <= f0[q] * (1.0 + 1e-9)
            q, p = q[inside], p[inside]
        # Nearest sample of each candidate patch: |y - x|^2 less the common |x|^2.
        k = np.argmin(self.sample_norm2[p] - 2.0 * np.einsum("mkj,mj->mk", self.samples[p],
                                                             x[q]), axis=1)
        s, t, f = self._newton_closest(p, x[q], k)
        win = _first_per_group(q, f)
        win = win[f[win] < f0[q[win]]]  # ties keep the seed's patch
        patch0[q[win]], s0[q[win]], t0[q[win]] = p[win], s[win], t[win]
        return patch0, s0, t0

    def _closest_candidates(self, x, bound2):
        """(query, patch) pairs whose patch box is within ``sqrt(bound2)`` of the query.

        Packet traversal: runs of consecutive (Morton-sorted, so nearby) queries go down
        the BVH together as the box around their balls ``|y - x| <= bound`` (any patch box
        that meets a ball meets it); the patches that survive are then tested query by
        query. The ball box, not the box of the points grown by the largest bound, keeps
        a packet tight where its bounds differ, as they do above a ground.
        """
        bound2 = bound2 * (1.0 + 1e-9)
        pad = -len(x) % _PACKET  # padding queries have a negative bound: they meet nothing
        x = np.concatenate((x, np.repeat(x[-1:], pad, axis=0)))
        bound2 = np.concatenate((bound2, np.full(pad, -1.0)))
        radius = np.sqrt(np.maximum(bound2, 0.0))[:, None]
        g_lo = (x - radius).reshape(-1, _PACKET, 3).min(axis=1)
        g_hi = (x + radius).reshape(-1, _PACKET, 3).max(axis=1)
        g, node = self.bvh.overlaps(g_lo, g_hi)
        p = self.bvh.order[node]
        # Each surviving (packet, patch) pair tests its packet's queries at once, one axis
        # at a time: rows of _PACKET lanes are far quicker in numpy than rows of 3.
        gap2 = np.zeros((len(g), _PACKET))
        for axis in range(3):
            xa = x[:, axis].reshape(-1, _PACKET)[g]
            gap = np.maximum(self.lo[p, axis][:, None] - xa, xa - self.hi[p, axis][:, None])
            gap2 += np.maximum(gap, 0.0) ** 2
        pair, lane = np.nonzero(gap2 <= bound2.reshape(-1, _PACKET)[g])
        return _PACKET * g[pair] + lane, p[pair]

    def _newton_closest(self, patch, x, k):
        """Minimise ``|P(s, t) - x|^2`` on each patch over the unit square, from sample k.

        Newton steps on the exact Hessian, replaced by the Gauss-Newton matrix
        ``J^T J`` where it is not positive definite; a coordinate on its bound whose
        gradient points outward is held there (the active set). The first step uses the
        sample's stored derivatives, so it costs no evaluation. Returns the best
        (s, t, squared distance) seen, so a result is never worse than its seed.

        A step below ``_STEP_TOL`` lands within about its square of the minimum
        (Newton's quadratic convergence): it is taken and valued by the quadratic model,
        exact to third order in the step, instead of by one more evaluation.
        """
        s, t = self.sample_s[k], self.sample_t[k]
        best_s, best_t = s.copy(), t.copy()
        best_f = np.full(len(s), np.inf)
        live = np.arange(len(s))
        for step in range(_ITERATIONS):
            if not len(live):
                break
            cs, ct = s[live], t[live]
            if step:
                P, Ps, Pt, Pss, Pst, Ptt = evaluate_power(self.coeffs[patch[live]], cs, ct,
                                                          order=2)
            else:
                P, (Ps, Pt, Pss, Pst, Ptt) = self.samples[patch, k], np.moveaxis(
                    self.sample_jets[patch, k], 1, 0)
            r = P - x[live]
            f = _norm2(r)
            gs, gt = _dot(Ps, r), _dot(Pt, r)
            a, b, c = _dot(Ps, Ps), _dot(Ps, Pt), _dot(Pt, Pt)
            ha, hb, hc = a + _dot(Pss, r), b + _dot(Pst, r), c + _dot(Ptt, r)
            indefinite = (ha <= 0.0) | (ha * hc - hb * hb <= 0.0)
            hold_s = ((cs <= 0.0) & (gs > 0.0)) | ((cs >= 1.0) & (gs < 0.0))
            hold_t = ((ct <= 0.0) & (gt > 0.0)) | ((ct >= 1.0) & (gt < 0.0))
            ds, dt = _solve2(np.where(indefinite, a, ha), np.where(indefinite, b, hb),
                             np.where(indefinite, c, hc), -gs, -gt, hold_s, hold_t)
            ns, nt = np.clip(cs + ds, 0.0, 1.0), np.clip(ct + dt, 0.0, 1.0)
            ds, dt = ns - cs, nt - ct
            moved = np.maximum(np.abs(ds), np.abs(dt)) > _STEP_TOL
            model = f + 2.0 * (gs * ds + gt * dt) + ha * ds * ds + 2.0 * hb * ds * dt + (
                hc * dt * dt)
            value = np.where(moved, f, np.maximum(model, 0.0))
            better = value < best_f[live]
            rows = live[better]
            best_f[rows] = value[better]
            best_s[rows] = np.where(moved, cs, ns)[better]
            best_t[rows] = np.where(moved, ct, nt)[better]
            s[live], t[live] = ns, nt
            live = live[moved]
        return best_s, best_t, best_f

    def _ray_chunk(self, o, d):
        q, p = self._ray_candidates(o, d)
        sq, sp, ss, st = self._ray_seeds(q, p, o, d)
        s, t, lam, ok = self._newton_ray(sp, o[sq], d[sq], ss, st)
        return _pick(len(o), sq[ok], sp[ok], s[ok], t[ok], lam[ok])

    def _ray_candidates(self, o, d):
        """(ray, patch) pairs whose rays meet the patch's box (the slab test).

        Packet traversal as for closest points: each ray is cut to the segment inside
        the surface's bounding box, and runs of consecutive (Morton-sorted) rays go down
        the BVH as the box around their segments, which holds every point of theirs that
        can meet a patch; the patches that survive are then tested ray by ray.
        """
        pad = -len(o) % _RAY_PACKET
        o = np.concatenate((o, np.repeat(o[-1:], pad, axis=0)))
        d = np.concatenate((d, np.repeat(d[-1:], pad, axis=0)))
        inv = inverse_directions(d)
        root_lo, root_hi = self.bvh.levels_lo[0], self.bvh.levels_hi[0]
        entry, exit_ = ray_box_interval(o, inv, root_lo, root_hi)
        entry = np.maximum(entry, 0.0)
        empty = ~(entry <= exit_)  # misses the bounding box (or padding): meets nothing
        empty[len(o) - pad:] = True
        entry, exit_ = np.where(empty, 0.0, entry), np.where(empty, 0.0, exit_)
        a, b = o + entry[:, None] * d, o + exit_[:, None] * d
        # Rounding in o + t d: grow each segment's box by far more than it can be off.
        slack = 1e-12 * (np.abs(o).max(axis=1) + exit_) + self._eps()
        seg_lo = np.minimum(a, b) - slack[:, None]
        seg_hi = np.maximum(a, b) + slack[:, None]
        seg_lo[empty], seg_hi[empty] = np.inf, -np.inf
        g_lo = seg_lo.reshape(-1, _RAY_PACKET, 3).min(axis=1)
        g_hi = seg_hi.reshape(-1, _RAY_PACKET, 3).max(axis=1)
        g, node = self.bvh.overlaps(g_lo, g_hi)
        p = self.bvh.order[node]
        entry, exit_ = ray_box_interval(o.reshape(-1, _RAY_PACKET, 3)[g],
                                        inv.reshape(-1, _RAY_PACKET, 3)[g],
                                        self.lo[p][:, None], self.hi[p][:, None])
        pair, lane = np.nonzero((entry <= exit_) & (exit_ >= 0.0) & ~empty.reshape(
            -1, _RAY_PACKET)[g])
        return _RAY_PACKET * g[pair] + lane, p[pair]

    def _ray_seeds(self, q, p, o, d):
        """(query, patch, s, t) seeds: the centres of the patch's cells the ray meets.

        A cell's Bezier hull contains its piece of surface, so every hit has a seed
        in its own cell.
        """
        entry, exit_ = ray_box_interval(o[q][:, None, :], inverse_directions(d[q])[:, None, :],
                                        self.cell_lo[p], self.cell_hi[p])
        pair, cell = np.nonzero((entry <= exit_) & (exit_ >= 0.0))
        centre = (np.arange(_CELLS) + 0.5) / _CELLS
        return q[pair], p[pair], centre[cell % _CELLS], centre[cell // _CELLS]

    def _newton_ray(self, patch, o, d, s, t):
        """Solve ``n1 . (P - o) = n2 . (P - o) = 0`` for (s, t); the ray as two planes.

        Returns (s, t, distance along the ray, converged inside the patch and in front).
        """
        n1 = np.cross(d, np.eye(3)[np.argmin(np.abs(d), axis=1)])
        n1 /= np.linalg.norm(n1, axis=1)[:, None]
        n2 = np.cross(d, n1)
        s, t = s.copy(), t.copy()
        live = np.arange(len(s))
        coeffs = self.coeffs[patch]
        for _ in range(_ITERATIONS):
            if not len(live):
                break
            cs, ct = s[live], t[live]
            P, Ps, Pt = evaluate_power(coeffs[live], cs, ct)
            r = P - o[live]
            f1, f2 = _dot(n1[live], r), _dot(n2[live], r)
            a, b = _dot(n1[live], Ps), _dot(n1[live], Pt)
            c, e = _dot(n2[live], Ps), _dot(n2[live], Pt)
            det = a * e - b * c
            with np.errstate(divide="ignore", invalid="ignore"):
                ds = (-f1 * e + f2 * b) / det
                dt = (-a * f2 + c * f1) / det
            stuck = ~(np.isfinite(ds) & np.isfinite(dt))
            ds, dt = np.where(stuck, 0.0, ds), np.where(stuck, 0.0, dt)
            # Stay near the patch: a root far outside it belongs to another patch.
            s[live] = np.clip(cs + ds, -0.5, 1.5)
            t[live] = np.clip(ct + dt, -0.5, 1.5)
            moved = np.maximum(np.abs(ds), np.abs(dt)) > _STEP_TOL
            live = live[moved & ~stuck]
        (P,) = evaluate_power(coeffs, s, t, order=0)
        r = P - o
        off = np.sqrt(_dot(n1, r) ** 2 + _dot(n2, r) ** 2)
        lam = _dot(d, r)
        eps = self._eps()
        inside = (s >= -1e-12) & (s <= 1 + 1e-12) & (t >= -1e-12) & (t <= 1 + 1e-12)
        ok = inside & (off <= eps) & (lam >= -eps)
        return np.clip(s, 0.0, 1.0), np.clip(t, 0.0, 1.0), lam, ok

    def _eps(self):
        """Geometric tolerance: far below the 1e-7-of-the-diagonal accuracy target."""
        return 1e-10 * max(self.diagonal, 1e-300)

    def _hit(self, x, patch, s, t):
        """Assemble a :class:`Hit` from winning (patch, s, t) per query (-1: none)."""
        n = len(x)
        found = patch >= 0
        point = np.full((n, 3), np.nan)
        normal = np.full((n, 3), np.nan)
        face = np.full(n, -1, dtype=np.int64)
        u, v = np.full(n, np.nan), np.full(n, np.nan)
        distance = np.full(n, np.inf)
        if found.any():
            p = patch[found]
            P, Ps, Pt = evaluate_power(self.coeffs[p], s[found], t[found])
            cross = np.cross(Pt, Ps) if self.flip else np.cross(Ps, Pt)
            with np.errstate(invalid="ignore", divide="ignore"):
                normal[found] = cross / np.linalg.norm(cross, axis=1)[:, None]
            point[found] = P
            face[found] = self.table.face[p]
            size = self.table.size[p]
            u[found] = self.table.origin[p, 0] + size * s[found]
            v[found] = self.table.origin[p, 1] + size * t[found]
            distance[found] = np.linalg.norm(P - x[found], axis=1)
        return Hit(point, face, u, v, distance, normal)


def _points(value, name):
    arr = np.asarray(value, dtype=float)
    if arr.ndim == 1 and arr.shape == (3,):
        arr = arr[None, :]
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise PaloozaError(f"{name} have shape {arr.shape}, expected (n, 3)")
    if not np.all(np.isfinite(arr)):
        raise PaloozaError(f"{name} are not finite (NaN or inf at row "
                           f"{int(np.argmax(~np.isfinite(arr).all(axis=1)))})")
    return arr


def _bezier_nets(coeffs, starts, h):
    """(16, n, k, k, 3) Bezier control points of each patch's pieces
    ``[s0, s0 + h] x [t0, t0 + h]`` for s0 and t0 in ``starts`` (k values): [point,
    patch, t piece, s piece, xyz]. One matrix product per direction over all patches
    (the power index leading), rather than one small product per patch; the points
    lead so that reducing over them (boxes) runs over contiguous blocks."""
    k, n = len(starts), len(coeffs)
    rs = np.concatenate([power_to_bezier(x0, h) for x0 in starts])  # (4k, 4)
    along_s = rs @ coeffs.transpose(1, 0, 2, 3).reshape(4, -1)  # [(si, i), (n, b, xyz)]
    along_s = along_s.reshape(4 * k, n, 4, 3).transpose(2, 1, 0, 3).reshape(4, -1)
    nets = (rs @ along_s).reshape(k, 4, n, k, 4, 3)  # [tj, j, n, si, i, xyz]
    return nets.transpose(1, 4, 2, 0, 3, 5).reshape(16, n, k, k, 3)


def _cell_boxes(coeffs):
    """(n, cells, 3) lo and hi corners of the Bezier hulls of each patch's
    ``_CELLS x _CELLS`` cells (cell ``c`` spans s-cell ``c % _CELLS``, t-cell
    ``c // _CELLS``); together they bound the patch far tighter than its own hull."""
    nets = _bezier_nets(coeffs, np.arange(_CELLS) / _CELLS, 1.0 / _CELLS)
    nets = nets.reshape(16, len(coeffs), _CELLS * _CELLS, 3)
    return nets.min(axis=0), nets.max(axis=0)


def _oriented_boxes(coeffs, k=1):
    """Per patch and per cell of its ``k x k`` cells a frame (n, k*k, 3, 3) (rows:
    dP/ds, its normal complement, the normal at the cell's centre) and the box (lo, hi)
    (n, k*k, 3) of the cell's Bezier control points in that frame.

    Tighter than the axis-aligned box for a tilted patch: it bounds only the patch's
    bending, not its slope; halving the cells quarters that bending.
    """
    n = len(coeffs)
    centre = (np.arange(k) + 0.5) / k
    _, Ps, Pt = evaluate_power(np.repeat(coeffs, k * k, axis=0), np.tile(centre, k * n),
                               np.tile(np.repeat(centre, k), n))
    normal = _unit(np.cross(Ps, Pt))
    e1 = _unit(Ps)
    frame = np.stack((e1, np.cross(normal, e1), normal), axis=1).reshape(n, k * k, 3, 3)
    nets = _bezier_nets(coeffs, np.arange(k) / k, 1.0 / k).reshape(16, n, k * k, 3)
    local = np.einsum("ncij,pncj->pnci", frame, nets)
    return frame, local.min(axis=0), local.max(axis=0)


def _oriented_distance2(frame, lo, hi, x):
    """Squared distance from points x (m, 3) to the nearest of each row's oriented boxes
    (frame (m, c, 3, 3), lo and hi (m, c, 3) from :func:`_oriented_boxes`): a lower
    bound on the distance to the surface they hold."""
    local = np.einsum("mcij,mj->mci", frame, x)
    return _norm2(np.maximum(np.maximum(lo - local, local - hi), 0.0)).min(axis=1)


def _sample_jets(coeffs):
    """Each patch's ``_SAMPLES x _SAMPLES`` grid of limit points (n, k, 3), sample k at
    (``sample_s[k]``, ``sample_t[k]``), and their derivatives (n, k, 5, 3): ``dP/ds,
    dP/dt, d2P/ds2, d2P/dsdt, d2P/dt2``, one matrix product for all patches, for
    Newton's first step from a sample."""
    knots = np.linspace(0.0, 1.0, _SAMPLES)
    basis = power_basis(knots, 2)  # [knot, derivative, power]
    weights = np.stack([np.einsum("ia,jb->jiab", basis[:, i], basis[:, j])
                        for i, j in DERIVATIVES], axis=2).reshape(_SAMPLES**2 * 6, 16)
    jets = (weights @ coeffs.reshape(len(coeffs), 16, 3)).reshape(len(coeffs), _SAMPLES**2, 6, 3)
    return np.ascontiguousarray(jets[:, :, 0]), np.ascontiguousarray(jets[:, :, 1:])


def _unit(v):
    length = np.linalg.norm(v, axis=1)
    return v / np.where(length > 0.0, length, 1.0)[:, None]


def _solve2(a, b, c, ra, rb, hold_s, hold_t):
    """Solve ``[[a, b], [b, c]] (x, y) = (ra, rb)`` with held coordinates fixed at 0."""
    det = a * c - b * b
    with np.errstate(divide="ignore", invalid="ignore"):
        x = np.where(hold_t, ra / a, (ra * c - b * rb) / det)
        y = np.where(hold_s, rb / c, (a * rb - b * ra) / det)
    x = np.where(hold_s | ~np.isfinite(x), 0.0, x)
    y = np.where(hold_t | ~np.isfinite(y), 0.0, y)
    return x, y


def _first_per_group(group, key):
    """Index of the row with the smallest ``key`` in each group."""
    order = np.lexsort((key, group))
    head = np.ones(len(order), dtype=bool)
    head[1:] = group[order[1:]] != group[order[:-1]]
    return order[head]


def _pick(n, q, p, s, t, key):
    """Per query the (patch, s, t) of the smallest ``key``; patch -1 where none."""
    patch = np.full(n, -1, dtype=np.int64)
    ss, tt = np.zeros(n), np.zeros(n)
    win = _first_per_group(q, key)
    patch[q[win]], ss[q[win]], tt[q[win]] = p[win], s[win], t[win]
    return patch, ss, tt


def _dot(a, b):
    return np.einsum("ij,ij->i", a, b)


def _norm2(a):
    return np.einsum("...k,...k->...", a, a)
