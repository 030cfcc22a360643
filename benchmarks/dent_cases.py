"""Dented meshes whose undented surface is known exactly: benchmark fixtures (also used
by the tests; not part of the installed package).

Each case is a smooth surface sampled on a jittered grid (the truth), the same mesh with
dents pressed in (or bent by linear blend skinning), a painted region, and a distance to
the true surface. ``scale`` sets the resolution, so tests use small copies.
"""

from dataclasses import dataclass
from functools import cached_property

import numpy as np
from scipy.spatial import cKDTree

from palooza.dent.operators import mass_matrix, vertex_normals


@dataclass
class DentCase:
    """A dented mesh with its ground truth.

    truth, dented: (n, 3) positions on faces F; region: (n,) bool mask painted over the
    dent; dense, dense_normals: a fine sampling of the true surface with its unit
    normals, for :meth:`distance`; across: (n, 3) unit tangents of the true surface
    pointing across the dent (its narrow direction), to check dent orientations.
    """

    name: str
    description: str
    F: np.ndarray
    truth: np.ndarray
    dented: np.ndarray
    region: np.ndarray
    dense: np.ndarray
    dense_normals: np.ndarray
    across: np.ndarray

    @cached_property
    def _tree(self):
        return cKDTree(self.dense)

    def distance(self, X):
        """(n,) distance of each point to the true surface (to its nearest tangent plane)."""
        _, k = self._tree.query(X)
        return np.abs(np.sum((X - self.dense[k]) * self.dense_normals[k], axis=1))

    def areas(self):
        """(n,) vertex areas of the true surface (for area-weighted measures)."""
        return mass_matrix(self.truth, self.F).diagonal()


def grid_faces(nu, nv, periodic_u=False):
    """Triangles of an nv-by-nu vertex grid (row-major), alternating diagonals."""
    cols = nu if periodic_u else nu - 1
    idx = np.arange(nu * nv).reshape(nv, nu)
    a = idx[:-1, :cols]
    b = idx[:-1, (np.arange(cols) + 1) % nu]
    c = idx[1:, (np.arange(cols) + 1) % nu]
    d = idx[1:, :cols]
    flip = ((np.arange(nv - 1)[:, None] + np.arange(cols)[None, :]) % 2).astype(bool)
    t1 = np.where(flip[..., None], np.stack((a, b, c), -1), np.stack((a, b, d), -1))
    t2 = np.where(flip[..., None], np.stack((a, c, d), -1), np.stack((b, c, d), -1))
    return np.concatenate((t1.reshape(-1, 3), t2.reshape(-1, 3)))


def _grid(nu, nv, u_range, v_range, periodic_u, jitter, rng):
    """Parameters of a jittered grid: (nv * nu, 2) (u, v) and its faces."""
    u = np.linspace(*u_range, nu, endpoint=not periodic_u)
    v = np.linspace(*v_range, nv)
    U, W = np.meshgrid(u, v)
    du, dv = (u[1] - u[0]), (v[1] - v[0])
    J = rng.uniform(-jitter, jitter, (2,) + U.shape)
    J[:, [0, -1], :] = 0.0
    if not periodic_u:
        J[:, :, [0, -1]] = 0.0
    uv = np.stack((U + J[0] * du, W + J[1] * dv), axis=-1).reshape(-1, 2)
    return uv, grid_faces(nu, nv, periodic_u)


def _bump(x, y, width, length):
    """Elongated dent profile with compact support (C2): half-width ``width`` across x,
    half-length ``length`` along y, flat-bottomed along."""
    across = np.clip(1.0 - (x / width) ** 2, 0.0, None) ** 3
    along = np.clip(1.0 - (y / length) ** 4, 0.0, None) ** 3
    return across * along


def _case(name, description, surface, uv, F, dent, region, dense_uv, dense_F, across_uv):
    """Assemble a case; across_uv: (n, 2) or (2,) parameter-space direction across the dent."""
    truth, normals = surface(uv)
    dense, _ = surface(dense_uv)
    if np.mean(np.sum(vertex_normals(truth, F) * normals, axis=1)) < 0.0:
        F, dense_F = F[:, ::-1], dense_F[:, ::-1]
    dented = truth - dent[:, None] * normals
    across = surface(uv + 1e-6 * np.broadcast_to(across_uv, uv.shape))[0] - truth
    across /= np.linalg.norm(across, axis=1, keepdims=True)
    return DentCase(name, description, F, truth, dented, region, dense,
                    vertex_normals(dense, dense_F), across)


def plane_trough(scale=1.0, depth=0.08, seed=0):
    """An elongated trough on a plane, the talk's example of Laplacian widening."""
    rng = np.random.default_rng(seed)
    n = int(round(80 * scale)) + 1

    def surface(uv):
        P = np.c_[uv, np.zeros(len(uv))]
        return P, np.tile([0.0, 0.0, 1.0], (len(uv), 1))

    uv, F = _grid(n, n, (-1.0, 1.0), (-1.0, 1.0), False, 0.25, rng)
    duv, dF = _grid(4 * n, 4 * n, (-1.0, 1.0), (-1.0, 1.0), False, 0.0, rng)
    x, y = uv[:, 1], uv[:, 0]
    dent = depth * _bump(x, y, 0.25, 0.6)
    region = (x / 0.42) ** 2 + (y / 0.8) ** 2 < 1.0
    return _case("plane trough", "elongated trough on a plane", surface, uv, F, dent, region,
                 duv, dF, (0.0, 1.0))


def _neck_surface(radius, bend_radius, bend_angle, straight):
    """A tube of ``radius`` along a centreline: straight, a circular bend, straight."""
    arc = bend_radius * bend_angle

    def centreline(s):
        a = np.clip(s, 0.0, arc) / bend_radius
        c = np.stack((bend_radius * (1.0 - np.cos(a)), np.zeros_like(a),
                      bend_radius * np.sin(a)), axis=-1)
        tangent = np.stack((np.sin(a), np.zeros_like(a), np.cos(a)), axis=-1)
        c += np.minimum(s, 0.0)[:, None] * tangent + np.maximum(s - arc, 0.0)[:, None] * tangent
        normal = np.stack((np.cos(a), np.zeros_like(a), -np.sin(a)), axis=-1)
        return c, normal

    def surface(uv):
        c, n1 = centreline(uv[:, 1])
        n2 = np.tile([0.0, 1.0, 0.0], (len(uv), 1))
        N = np.cos(uv[:, :1]) * n1 + np.sin(uv[:, :1]) * n2
        return c + radius * N, N

    return surface, (-straight, arc + straight), arc


def neck(orientation="across", scale=1.0, depth=0.05, seed=1):
    """A bent tube (a neck) with a dent at the bend, across it or along it.

    The tube (radius 0.3) bends by 80 degrees over a circular arc of radius 0.6; the
    dent sits on the outer side of the bend (where the surface is bent along the tube)
    and runs around the tube ("across") or along it ("along").
    """
    rng = np.random.default_rng(seed)
    radius = 0.3
    surface, s_range, arc = _neck_surface(radius, 0.6, np.radians(80.0), 0.6)
    nu, nv = int(round(64 * scale)), int(round(72 * scale))
    uv, F = _grid(nu, nv, (0.0, 2 * np.pi), s_range, True, 0.25, rng)
    duv, dF = _grid(4 * nu, 4 * nv, (0.0, 2 * np.pi), s_range, True, 0.0, rng)
    # Outer side of the bend: the centreline normal points to the bend's centre, so
    # the outside is at angle pi.
    phi = radius * np.angle(np.exp(1j * (uv[:, 0] - np.pi)))
    s = uv[:, 1] - arc / 2
    if orientation == "across":
        dent = depth * _bump(s, phi, 0.12, 0.35)
        region = (s / 0.24) ** 2 + (phi / 0.5) ** 2 < 1.0
    else:
        dent = depth * _bump(phi, s, 0.12, 0.3)
        region = (phi / 0.24) ** 2 + (s / 0.42) ** 2 < 1.0
    return _case(f"neck {orientation}", f"bent tube, dent {orientation} the bend", surface, uv,
                 F, dent, region, duv, dF, (0.0, 1.0) if orientation == "across" else (1.0, 0.0))


def belly(scale=1.0, depth=0.05, seed=2):
    """An ellipsoid (a belly) with three dents of different orientation."""
    rng = np.random.default_rng(seed)
    axes = np.array([1.0, 0.8, 1.2])

    def surface(uv):
        u, v = uv[:, 0], uv[:, 1]
        S = np.stack((np.sin(v) * np.cos(u), np.sin(v) * np.sin(u), np.cos(v)), axis=-1)
        N = S / axes
        return S * axes, N / np.linalg.norm(N, axis=1, keepdims=True)

    nu, nv = int(round(128 * scale)), int(round(64 * scale))
    v_range = (0.35, np.pi - 0.35)
    uv, F = _grid(nu, nv, (0.0, 2 * np.pi), v_range, True, 0.25, rng)
    duv, dF = _grid(4 * nu, 4 * nv, (0.0, 2 * np.pi), v_range, True, 0.0, rng)
    dent = np.zeros(len(uv))
    region = np.zeros(len(uv), dtype=bool)
    across = np.zeros_like(uv)
    for centre_u, centre_v, angle in ((0.0, np.pi / 2, 0.0), (2.1, 1.3, np.pi / 2),
                                      (4.2, 1.9, np.pi / 4)):
        du = np.angle(np.exp(1j * (uv[:, 0] - centre_u))) * np.sin(centre_v)
        dv = uv[:, 1] - centre_v
        x = np.cos(angle) * du + np.sin(angle) * dv
        y = -np.sin(angle) * du + np.cos(angle) * dv
        dent += depth * _bump(x, y, 0.14, 0.35)
        inside = (x / 0.26) ** 2 + (y / 0.5) ** 2 < 1.0
        region |= inside
        # Across is where x grows fastest on the surface (u is scaled by sin v).
        across[inside] = (np.cos(angle) / np.sin(centre_v), np.sin(angle))
    return _case("belly", "ellipsoid with three dents of different orientation", surface, uv,
                 F, dent, region, duv, dF, np.where(region[:, None], across, (1.0, 0.0)))


def elbow(scale=1.0, degrees=60.0, seed=3):
    """A cylinder bent at a joint by linear blend skinning, against rotation blending.

    Radius 0.25, length 2, joint at the origin, weights blending over |z| < 0.5. The
    truth rotates each point by its weight times the joint angle (no collapse); the dented
    mesh is the linear blend of the two bones' rigid transforms, which pinches the bend.
    """
    rng = np.random.default_rng(seed)
    radius, blend, angle = 0.25, 0.5, np.radians(degrees)

    def weight(z):
        t = np.clip((z + blend) / (2 * blend), 0.0, 1.0)
        return t * t * (3.0 - 2.0 * t)

    def rotate(P, a):
        c, s = np.cos(a), np.sin(a)
        return np.stack((c * P[:, 0] + s * P[:, 2], P[:, 1], -s * P[:, 0] + c * P[:, 2]), -1)

    def rest(uv):
        return np.stack((radius * np.cos(uv[:, 0]), radius * np.sin(uv[:, 0]), uv[:, 1]), -1)

    def surface(uv):
        P = rest(uv)
        w = weight(uv[:, 1])
        X = rotate(P, w * angle)
        # The normal of the blended surface, from its parametric derivatives.
        h = 1e-6
        du = (rotate(rest(uv + [h, 0.0]), w * angle) - X) / h
        dz = (rotate(rest(uv + [0.0, h]), weight(uv[:, 1] + h) * angle) - X) / h
        N = np.cross(du, dz)
        return X, N / np.linalg.norm(N, axis=1, keepdims=True)

    nu, nv = int(round(48 * scale)), int(round(96 * scale))
    uv, F = _grid(nu, nv, (0.0, 2 * np.pi), (-1.0, 1.0), True, 0.25, rng)
    duv, dF = _grid(4 * nu, 4 * nv, (0.0, 2 * np.pi), (-1.0, 1.0), True, 0.0, rng)
    case = _case("elbow", f"cylinder bent {degrees:g} degrees by linear blend skinning", surface,
                 uv, F, np.zeros(len(uv)), np.abs(uv[:, 1]) < 0.62, duv, dF, (0.0, 1.0))
    P, w = rest(uv), weight(uv[:, 1])
    case.dented = (1.0 - w)[:, None] * P + w[:, None] * rotate(P, np.full(len(uv), angle))
    return case


def all_cases(scale=1.0):
    """Every benchmark case at the given resolution scale."""
    return [plane_trough(scale), neck("across", scale), neck("along", scale), belly(scale),
            elbow(scale)]
