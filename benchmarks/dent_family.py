"""A generated family of dented meshes with known undented ground truth (issue 11).

Seeded and reproducible: ``family(count, seed)`` draws each case's surface (plane, saddle,
sphere, ellipsoid, closed ellipsoid, cylinder, torus, bent tube, skinned elbow, a bumpy
scan-like surface), its tessellation (regular, jittered, Delaunay, anisotropic slivers,
quads, mixed n-gons; 1k to 100k vertices), its dents (pits, troughs along or across the
curvature, creases, several dents in one region, two separate dents, a dent running past
the region's edge, a squeezed band around a limb) and its region (hard or soft). With
``posed=True`` the surface is also bent, twisted or squashed before the dents go in,
and the case carries the undeformed, undented rest pose. Benchmark fixtures only.
"""

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from dent_cases import DentCase, _neck_surface, all_cases, elbow, grid_faces
from scipy.sparse.linalg import spsolve
from scipy.spatial import ConvexHull, Delaunay

from palooza.dent.operators import cotangent_laplacian, mass_matrix, vertex_normals
from palooza.polymesh import adjacency, rings, triangulate


@dataclass
class Surface:
    """A smooth map of (u, v) parameters to 3-D points over a rectangle of parameters.

    periodic: whether u (and v) wrap around; lengths: rough 3-D lengths of the two
    parameter ranges (for even tessellations); limb: whether a region may be a band
    around it (the u direction closes around a limb).
    """

    name: str
    map: object
    u: tuple
    v: tuple
    periodic: tuple
    lengths: tuple
    limb: bool = False
    closed: bool = False


def _normals(surface, uv, h=1e-6):
    P = surface.map(uv)
    du = surface.map(uv + [h, 0.0]) - P
    dv = surface.map(uv + [0.0, h]) - P
    N = np.cross(du, dv)
    with np.errstate(invalid="ignore", divide="ignore"):  # at a closed surface's poles
        return P, N / np.linalg.norm(N, axis=1, keepdims=True), du / h


def _ellipsoid(axes):
    def f(uv):
        u, v = uv[:, 0], uv[:, 1]
        return np.stack((np.sin(v) * np.cos(u), np.sin(v) * np.sin(u), np.cos(v)), -1) * axes
    return f


def _bumps(rng, base, amplitude, wavelength, count=24):
    """A scan-like surface: ``base`` plus a sum of random plane waves along its normal."""
    k = rng.normal(size=(count, 3))
    k *= (2 * np.pi / wavelength) / np.linalg.norm(k, axis=1, keepdims=True)
    k *= rng.uniform(0.7, 1.3, (count, 1))
    phase = rng.uniform(0, 2 * np.pi, count)

    def f(uv):
        P = base.map(uv)
        _, N, _ = _normals(base, uv)
        h = amplitude / np.sqrt(count) * np.sum(np.sin(P @ k.T + phase), axis=1)
        return P + h[:, None] * N
    return f


def surfaces(rng):
    """The family's surfaces (new random bumps each call)."""
    neck_map, neck_range, _ = _neck_surface(0.3, 0.6, np.radians(80.0), 0.6)
    neck_map_points = lambda uv: neck_map(uv)[0]  # noqa: E731
    tau = 2 * np.pi
    out = [
        Surface("plane", lambda uv: np.c_[uv, np.zeros(len(uv))], (-1, 1), (-1, 1),
                (False, False), (2, 2)),
        Surface("saddle", lambda uv: np.c_[uv, 0.35 * (uv[:, 0] ** 2 - uv[:, 1] ** 2)],
                (-1, 1), (-1, 1), (False, False), (2.2, 2.2)),
        Surface("sphere", _ellipsoid(np.ones(3)), (0, tau), (0.4, np.pi - 0.4),
                (True, False), (tau, 2.3)),
        Surface("ellipsoid", _ellipsoid(np.array([1.0, 0.7, 1.3])), (0, tau),
                (0.4, np.pi - 0.4), (True, False), (5.5, 2.8)),
        Surface("closed ellipsoid", _ellipsoid(np.array([1.0, 0.75, 1.25])), (0, tau),
                (0.0, np.pi), (True, False), (5.6, 3.4), closed=True),
        Surface("cylinder", lambda uv: np.c_[0.4 * np.cos(uv[:, 0]), 0.4 * np.sin(uv[:, 0]),
                                             uv[:, 1]],
                (0, tau), (-1, 1), (True, False), (2.5, 2), limb=True),
        Surface("torus", lambda uv: np.c_[(1 + 0.4 * np.cos(uv[:, 0])) * np.cos(uv[:, 1]),
                                          (1 + 0.4 * np.cos(uv[:, 0])) * np.sin(uv[:, 1]),
                                          0.4 * np.sin(uv[:, 0])],
                (0, tau), (0, tau), (True, True), (2.5, tau), limb=True, closed=True),
        Surface("bent tube", neck_map_points, (0, tau), neck_range, (True, False),
                (1.9, neck_range[1] - neck_range[0]), limb=True),
    ]
    plane, sphere = out[0], out[2]
    out.append(Surface("bumpy plane", _bumps(rng, plane, 0.012, 0.12), plane.u, plane.v,
                       plane.periodic, plane.lengths))
    out.append(Surface("bumpy sphere", _bumps(rng, sphere, 0.012, 0.15), sphere.u, sphere.v,
                       sphere.periodic, sphere.lengths))
    return out


def held_out_surfaces(rng):
    """Surfaces no candidate of the default was written for, and none of the family's
    (new random waves each call): a plane and a sphere under four plane waves of 1.5 to
    3 units (a wavy plane, a lumpy sphere), smooth as the family's but of a varying
    curvature that no cubic, quadric or torus follows."""
    plane, sphere = surfaces(rng)[0:3:2]
    return [Surface("wavy plane", _bumps(rng, plane, 0.25, 1.9, count=4), plane.u, plane.v,
                    plane.periodic, plane.lengths),
            Surface("lumpy sphere", _bumps(rng, sphere, 0.12, 2.2, count=4), sphere.u,
                    sphere.v, sphere.periodic, sphere.lengths)]


TESSELLATIONS = ("grid", "jittered", "delaunay", "slivers", "quads", "mixed")


def tessellate(surface, kind, count, rng):
    """(uv, faces, kind) of about ``count`` vertices; faces an (m, 3) array or polygon
    lists; kind as made (Delaunay needs a surface that does not wrap: jittered there)."""
    if surface.closed and not surface.limb:
        return _closed(surface, count, rng) + ("delaunay",)
    aspect = 5.0 if kind == "slivers" else 1.0
    lu, lv = surface.lengths
    nu = max(8, int(round(np.sqrt(count * lu / lv * aspect))))
    nv = max(8, int(round(count / nu)))
    pu, pv = surface.periodic
    u = np.linspace(*surface.u, nu, endpoint=not pu)
    v = np.linspace(*surface.v, nv, endpoint=not pv)
    U, W = np.meshgrid(u, v)
    jitter = {"grid": 0.0, "jittered": 0.3, "delaunay": 0.45, "slivers": 0.2,
              "quads": 0.15, "mixed": 0.15}[kind]
    J = rng.uniform(-jitter, jitter, (2,) + U.shape)
    if not pv:
        J[:, [0, -1], :] = 0.0
    if not pu:
        J[:, :, [0, -1]] = 0.0
    uv = np.stack((U + J[0] * (u[1] - u[0]), W + J[1] * (v[1] - v[0])), -1).reshape(-1, 2)
    if kind == "delaunay":
        if not (pu or pv):
            return uv, Delaunay(uv).simplices, kind
        kind = "jittered"
    if pv:
        # A torus: wrap v too, by gluing the last row to the first.
        F = grid_faces(nu, nv + 1, periodic_u=pu)
        F = np.where(F >= nu * nv, F - nu * nv, F)
        quads = _grid_quads(nu, nv + 1, pu)
        quads = np.where(quads >= nu * nv, quads - nu * nv, quads)
    else:
        F = grid_faces(nu, nv, periodic_u=pu)
        quads = _grid_quads(nu, nv, pu)
    if kind == "quads":
        return uv, quads, kind
    if kind == "mixed":
        return uv, _mixed(quads, nu - (0 if pu else 1), rng), kind
    return uv, F, kind


def _grid_quads(nu, nv, periodic_u):
    cols = nu if periodic_u else nu - 1
    idx = np.arange(nu * nv).reshape(nv, nu)
    a, b = idx[:-1, :cols], idx[:-1, (np.arange(cols) + 1) % nu]
    c, d = idx[1:, (np.arange(cols) + 1) % nu], idx[1:, :cols]
    return np.stack((a, b, c, d), -1).reshape(-1, 4)


def _mixed(quads, cols, rng):
    """Quads, some split into triangles and, in every other row, some pairs merged into
    hexagons (two hexagons never share a long side: fanning both could make the same
    diagonal twice, see the report of issue 11)."""
    faces = []
    rows = quads.reshape(-1, cols, 4)
    for k, row in enumerate(rows):
        j = 0
        while j < cols:
            r = rng.uniform()
            if r < 0.2 and j + 1 < cols and k % 2 == 0:
                a, b = row[j], row[j + 1]
                faces.append([a[0], a[1], b[1], b[2], a[2], a[3]])
                j += 2
                continue
            q = row[j]
            if r < 0.5:
                faces += [[q[0], q[1], q[2]], [q[0], q[2], q[3]]]
            else:
                faces.append(list(q))
            j += 1
    return faces


def _closed(surface, count, rng):
    """A closed ellipsoid: the convex hull of random points on it (its Delaunay mesh)."""
    g = rng.normal(size=(count, 3))
    g /= np.linalg.norm(g, axis=1, keepdims=True)
    # Relax the random directions a little so no triangle is a needle.
    for _ in range(3):
        hull = ConvexHull(g)
        F = hull.simplices
        centroid = np.zeros_like(g)
        np.add.at(centroid, F.ravel(), np.repeat(g[F].mean(axis=1), 3, axis=0))
        g = 0.5 * g + 0.5 * centroid / np.linalg.norm(centroid, axis=1, keepdims=True)
    F = ConvexHull(g).simplices
    uv = np.c_[np.arctan2(g[:, 1], g[:, 0]) % (2 * np.pi), np.arccos(np.clip(g[:, 2], -1, 1))]
    return uv, F


# A trough runs along the u or the v direction of the surface (around or along a limb).
DENTS = ("pit", "trough v", "trough u", "crease", "several", "two separate",
         "past the edge", "soft", "band")


def _profile(kind, x, y, w, length):
    if kind == "crease":
        return np.clip(1 - np.abs(x) / w, 0, None) * np.clip(1 - (y / length) ** 4, 0, None) ** 3
    across = np.clip(1 - (x / w) ** 2, 0, None) ** 3
    return across * np.clip(1 - (y / length) ** 4 if length > w else 1 - (y / w) ** 2, 0,
                            None) ** 3


def make_case(index, rng, posed=False, resolution=None, options=surfaces):
    """Case ``index`` of the family, drawn with ``rng`` (on the surfaces ``options``
    draws)."""
    options = options(rng)
    surface = options[index % len(options)]
    dent = DENTS[(index // len(options)) % len(DENTS)]
    if dent == "band" and not surface.limb:
        dent = "pit"
    if dent == "two separate" and not surface.closed and index % 2:
        dent = "several"
    tessellation = TESSELLATIONS[int(rng.integers(len(TESSELLATIONS)))]
    if surface.closed and tessellation in ("quads", "mixed", "slivers") and not surface.limb:
        tessellation = "delaunay"
    count = resolution or int(rng.choice([1500, 3000, 6000, 12000, 25000],
                                          p=[0.2, 0.3, 0.25, 0.17, 0.08]))
    uv, faces, tessellation = tessellate(surface, tessellation, count, rng)
    F = triangulate(faces, np.c_[uv, np.zeros(len(uv))])
    deform = _pose(rng) if posed else None
    truth, N, _ = _posed_normals(surface, uv, deform)
    rest = surface.map(uv) if posed else None
    # Orient faces outward (as the normals).
    if np.mean(np.sum(vertex_normals(truth, F) * N, axis=1)) < 0:
        F = F[:, ::-1]
        faces = faces[:, ::-1] if isinstance(faces, np.ndarray) else [f[::-1] for f in faces]
    h = _mean_edge(truth, F)
    size = min(surface.lengths) / (2 * np.pi if surface.limb else 3.0)
    width = float(np.clip(rng.uniform(5, 10) * h, 3 * h, 0.45 * size))
    depth = float(rng.uniform(0.2, 0.5) * width)
    # The dent's centre, away from open borders.
    lo = np.array([surface.u[0], surface.v[0]], dtype=float)
    hi = np.array([surface.u[1], surface.v[1]], dtype=float)
    margin = np.where(surface.periodic, 0.0, 0.3 * (hi - lo))
    if surface.closed and not surface.limb:
        margin = np.array([0.0, 0.25 * np.pi])
    centre = lo + margin + rng.uniform(size=2) * (hi - lo - 2 * margin)
    P0, N0, Du = (a[0] for a in _posed_normals(surface, centre[None], deform))
    e1 = Du - np.dot(Du, N0) * N0
    e1 /= np.linalg.norm(e1)
    e2 = np.cross(N0, e1)
    angle = {"trough v": 0.0, "trough u": np.pi / 2}.get(dent, rng.uniform(0, np.pi))
    t1 = np.cos(angle) * e1 + np.sin(angle) * e2
    t2 = np.cross(N0, t1)
    d = truth - P0
    near = (N @ N0 > 0.3) & (np.abs(d @ N0) < 2 * size)
    x, y = d @ t1, d @ t2
    length = width * (rng.uniform(2.0, 3.5) if dent.startswith("trough") or dent == "crease"
                      else 1.0)
    amount = np.zeros(len(uv))
    spread = rng.uniform(1.3, 1.9)
    ex, ey = spread * width, spread * length
    if dent in ("pit", "soft", "past the edge", "trough v", "trough u", "crease"):
        amount = depth * _profile(dent, x, y, width, length)
        if dent == "past the edge":
            ex, ey = 0.85 * width, 1.3 * length
    elif dent == "several":
        for _ in range(int(rng.integers(2, 4))):
            off = rng.uniform(-0.6, 0.6, 2) * width
            amount += rng.uniform(0.5, 1.0) * depth * _profile("pit", x - off[0], y - off[1],
                                                               0.6 * width, 0.6 * width)
        ex = ey = 1.8 * width
    elif dent == "two separate":
        gap = rng.uniform(2.2, 3.0) * width
        amount = depth * (_profile("pit", x - gap, y, width, width)
                          + _profile("pit", x + gap, y, width, width))
        ex = ey = spread * width
        region = near & ((((x - gap) / ex) ** 2 + (y / ey) ** 2 < 1)
                         | (((x + gap) / ex) ** 2 + (y / ey) ** 2 < 1))
    if dent == "band":
        s = d @ _limb_axis(surface, centre, deform)
        phase = rng.uniform(0, 2 * np.pi)
        around = np.arctan2(d @ e2, d @ N0) if surface.name != "torus" else uv[:, 0]
        amount = depth * 0.6 * np.clip(1 - (s / width) ** 2, 0, None) ** 3 \
            * (1 + 0.5 * np.cos(around - phase))
        region = (np.abs(s) < spread * width) & (np.linalg.norm(d, axis=1) < 3 * size)
        if surface.name == "torus":
            region &= np.abs(np.angle(np.exp(1j * (uv[:, 1] - centre[1])))) < 1.0
        amount *= region
    elif dent != "two separate":
        region = near & ((x / ex) ** 2 + (y / ey) ** 2 < 1)
    amount = np.where(near, amount, 0.0)
    weights = None
    if dent == "soft":
        q = np.sqrt((x / ex) ** 2 + (y / ey) ** 2)
        inner = 1.0 / spread
        t = np.clip((1 - q) / (1 - inner), 0, 1)
        weights = np.where(region, t * t * (3 - 2 * t), 0.0)
    dented = truth - amount[:, None] * N
    name = f"{index:03d} {surface.name}, {tessellation}, {dent}"
    if posed:
        name += f", {deform[0]}"
    dense_uv, dense_F = _dense(surface, truth[region], uv[region], count, rng)
    dense, _, _ = _posed_normals(surface, dense_uv, deform)
    case = DentCase(name, f"{surface.name} ({tessellation}, {len(uv)} vertices): {dent}",
                    F, truth, dented, region, dense, vertex_normals(dense, dense_F),
                    np.zeros_like(truth))
    case.faces, case.weights, case.rest = faces, weights, rest
    case.surface, case.tessellation, case.dent = surface.name, tessellation, dent
    return case


def _limb_axis(surface, centre, deform):
    """Unit direction along the limb at ``centre``: the v direction of the surface."""
    h = 1e-5
    a, _, _ = _posed_normals(surface, (centre + [0, -h])[None], deform)
    b, _, _ = _posed_normals(surface, (centre + [0, h])[None], deform)
    t = (b - a)[0]
    return t / np.linalg.norm(t)


def _dense(surface, points, uv, count, rng):
    """A fine parameter grid over the bounding box of the region's parameters."""
    if surface.closed and not surface.limb:
        lo, hi = np.array([0.0, 0.0]), np.array([2 * np.pi, np.pi])
    else:
        lo, hi = uv.min(axis=0), uv.max(axis=0)
        span = hi - lo
        lo, hi = lo - 0.1 * span - 1e-3, hi + 0.1 * span + 1e-3
        if surface.periodic[0] and span[0] > np.pi:
            lo[0], hi[0] = surface.u
        if surface.periodic[1] and span[1] > np.pi:
            lo[1], hi[1] = surface.v
    full = np.array([surface.u[1] - surface.u[0], surface.v[1] - surface.v[0]], float)
    n = np.clip(np.ceil(8 * np.sqrt(count) * (hi - lo) / full * [surface.lengths[0] /
                        np.mean(surface.lengths), surface.lengths[1] / np.mean(surface.lengths)]),
                16, 1500).astype(int)
    u, v = np.linspace(lo[0], hi[0], n[0]), np.linspace(lo[1], hi[1], n[1])
    U, W = np.meshgrid(u, v)
    return np.c_[U.ravel(), W.ravel()], grid_faces(n[0], n[1])


def _mean_edge(V, F):
    e = V[F[:, [1, 2, 0]]] - V[F]
    return float(np.mean(np.linalg.norm(e, axis=2)))


POSES = ("bend", "twist", "squash")


def _pose(rng):
    """A smooth deformation of space: a bend, a twist or a squash of random strength."""
    kind = POSES[int(rng.integers(len(POSES)))]
    axis = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    strength = rng.uniform(0.3, 0.8)

    def f(P):
        Q = P @ axis
        x, y, z = Q[:, 0], Q[:, 1], Q[:, 2]
        if kind == "bend":
            a = strength * z
            c, s = np.cos(a), np.sin(a)
            r = 1.0 / strength
            x2, z2 = (r - (r - x) * c), (r - x) * s
            Q = np.c_[x2, y, z2]
        elif kind == "twist":
            a = strength * z
            c, s = np.cos(a), np.sin(a)
            Q = np.c_[c * x - s * y, s * x + c * y, z]
        else:
            k = 1.0 + 0.5 * strength * np.tanh(z)
            Q = np.c_[x * k, y / np.sqrt(k), z * (1 - 0.2 * strength)]
        return Q @ axis.T
    return kind, f


def _posed_normals(surface, uv, deform):
    if deform is None:
        return _normals(surface, uv)
    posed = Surface(surface.name, lambda q: deform[1](surface.map(q)), surface.u, surface.v,
                    surface.periodic, surface.lengths)
    return _normals(posed, uv)


def family(count=200, seed=11, posed=False):
    """``count`` cases of the family (with ``posed``, posed cases with a rest pose).

    Every 20th case (rest-free only) is the skinned elbow of ``dent_cases`` at a random
    angle and resolution; every 50th is drawn at 100,000 vertices.
    """
    rng = np.random.default_rng(seed)
    cases = []
    for i in range(count):
        if i % 20 == 19 and not posed:
            case = elbow(float(rng.choice([0.5, 1.0, 1.5])), float(rng.uniform(30, 90)),
                         int(rng.integers(1 << 30)))
            case.faces, case.weights, case.rest = case.F, None, None
            case.surface, case.tessellation, case.dent = "skinned elbow", "jittered", "band"
            case.name = f"{i:03d} {case.name}"
        else:
            case = make_case(i, rng, posed=posed, resolution=100_000 if i % 50 == 7 else None)
        cases.append(case)
    return cases


def held_out(count=60, seed=11):
    """``count`` cases as the family's (rest-free) on :func:`held_out_surfaces`, to check
    that what holds on the family holds off it."""
    rng = np.random.default_rng(seed)
    return [make_case(i, rng, options=held_out_surfaces) for i in range(count)]


def legacy_cases(scale=1.0):
    """The five hand-made cases of ``dent_cases`` (what the old benchmark measured)."""
    cases = all_cases(scale)
    for case in cases:
        case.faces, case.weights, case.rest = case.F, None, None
        case.surface, case.tessellation, case.dent = case.name, "jittered", "legacy"
    return cases


def biharmonic_reference(V, F, free):
    """The biharmonic fill of the mask ``free`` over the whole mesh V, F (triangles).

    Solves L M^-1 L X = 0 for the free vertices with every other vertex fixed, L the
    cotangent Laplacian and M the mixed Voronoi mass of the whole mesh: what libigl's
    ``igl.harmonic(V, F, fixed, V[fixed], 2)`` computes (its cotmatrix and default
    massmatrix), written with scipy as the yardstick of the benchmark.
    """
    L = cotangent_laplacian(V, F).tocsr()
    Q = (L @ sp.diags(1.0 / mass_matrix(V, F, "voronoi").diagonal()) @ L).tocsr()[free]
    X = np.array(V, dtype=np.float64)
    X[free] = spsolve(Q[:, free].tocsc(), -(Q[:, ~free] @ X[~free]))
    return X


def knight_cases(path, count=3, seed=7, posed=False):
    """The OpenChessSet knight (usd-wg assets, ``Knight_geom.usd``, 5,592 quads) with a
    Gaussian dent pressed in along the normals at ``count`` random spots; the region is
    the dent and two rings. The truth is the undented cage itself (piecewise linear);
    with ``posed`` the cage is first bent, twisted or squashed (as the family's posed
    cases) and the undented, unposed cage is the rest. Reads USD (needs ``pxr``)."""
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.Open(str(path))
    mesh = next(UsdGeom.Mesh(p) for p in stage.Traverse() if p.IsA(UsdGeom.Mesh))
    rest = np.asarray(mesh.GetPointsAttr().Get(), dtype=np.float64)
    counts = np.asarray(mesh.GetFaceVertexCountsAttr().Get())
    faces = np.asarray(mesh.GetFaceVertexIndicesAttr().Get()).reshape(-1, counts[0])
    F = triangulate(faces, rest)
    rng = np.random.default_rng(seed)
    V, pose = rest, ""
    if posed:
        pose, deform = _pose(rng)
        centre, size = rest.mean(axis=0), np.ptp(rest, axis=0).max()
        V = deform((rest - centre) / size) * size + centre
    N = vertex_normals(V, F)
    # Dense samples of the cage's triangles (barycentric grid) with their face normals.
    b = np.array([(i, j, 6 - i - j) for i in range(7) for j in range(7 - i)]) / 6.0
    dense = np.einsum("sk,fkd->fsd", b, V[F]).reshape(-1, 3)
    fn = np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]])
    fn /= np.linalg.norm(fn, axis=1, keepdims=True)
    dense_normals = np.repeat(fn, len(b), axis=0)
    h = _mean_edge(V, F)
    A = adjacency(F, len(V))
    cases = []
    for k in range(count):
        centre = V[rng.integers(len(V))]
        d = np.linalg.norm(V - centre, axis=1)
        width = 4.0 * h
        amount = 0.5 * width * np.exp(-0.5 * (d / (0.45 * width)) ** 2)
        amount[d > width] = 0.0
        region = amount > 0.0
        for ring in rings(A, region, 2):
            region |= ring
        case = DentCase(f"knight {k}{', ' + pose if pose else ''}",
                        "OpenChessSet knight, Gaussian dent", F, V, V - amount[:, None] * N,
                        region, dense, dense_normals, np.zeros_like(V))
        case.faces, case.weights, case.rest = faces, None, rest if posed else None
        case.surface, case.tessellation, case.dent = "knight", "quads", "pit"
        cases.append(case)
    return cases
