"""Contact gaps for the viewer: how far the ball and the character's feet are from the
ground's Catmull-Clark limit surface on every frame (positive: floating above it).
"""

import re
from dataclasses import dataclass

import numpy as np
from pxr import Usd, UsdGeom
from scipy.spatial import cKDTree

from palooza.usd.stage import require_prim, sphere_radii, world_positions

FOOT_NAME = re.compile(r"foot|feet|toe|paw|hoof|sole", re.IGNORECASE)
SAMPLES = 9  # per patch side, for the dense-sampling closest point


@dataclass(frozen=True)
class Contact:
    """A sphere (the ball) or a point (radius 0: a foot's lowest point) per frame."""

    name: str
    centre: np.ndarray
    radius: np.ndarray


def contact_targets(stage, frames, ball, character, paths, up):
    """The shot's contacts: the ball (a UsdGeom.Sphere) and each foot prim.

    paths: explicit prim paths whose lowest point touches the ground; default: the
    character's descendants named like feet (foot, toe, paw, ...).
    """
    out = []
    if ball and ball.IsA(UsdGeom.Sphere):
        out.append(
            Contact(ball.GetName(), world_positions(ball, frames), sphere_radii(ball, frames))
        )
    if paths:
        feet = [require_prim(stage, p, UsdGeom.Imageable, "an Imageable") for p in paths]
    elif character:
        feet = [
            p
            for p in Usd.PrimRange(character)
            if p != character
            and FOOT_NAME.search(p.GetName())
            and p.IsA(UsdGeom.Imageable)
            and not any(FOOT_NAME.search(a.GetName()) for a in _ancestors(p, character))
        ]
    else:
        feet = []
    axis = int(np.argmax(up))
    for foot in feet:
        out.append(
            Contact(foot.GetName(), _lowest_points(foot, frames, axis), np.zeros(len(frames)))
        )
    return out


def _ancestors(prim, stop):
    p = prim.GetParent()
    while p and p != stop:
        yield p
        p = p.GetParent()


def _lowest_points(prim, frames, axis):
    """(F, 3) centre of the bottom of the prim's world bounding box."""
    out = np.empty((len(frames), 3))
    for i, t in enumerate(frames):
        cache = UsdGeom.BBoxCache(
            Usd.TimeCode(float(t)), [UsdGeom.Tokens.default_, UsdGeom.Tokens.render]
        )
        box = cache.ComputeWorldBound(prim).ComputeAlignedRange()
        lo, hi = np.array(box.GetMin()), np.array(box.GetMax())
        out[i] = 0.5 * (lo + hi)
        out[i, axis] = lo[axis]
    return out


def dense_closest_point(mesh, table, points, iterations=10):
    """Closest limit-surface points by dense sampling, then Gauss-Newton in ptex (u, v).

    A stand-in for the engine's ``Mesh.closest_point`` when it is absent: the nearest of
    SAMPLES x SAMPLES evaluations per patch seeds a few steps of the least-squares
    projection onto the tangent plane, staying on the seed's ptex face.
    Returns (point, normal): (n, 3) each, the normal unit.
    """
    g = (np.arange(SAMPLES) + 0.5) / SAMPLES
    s, t = (a.reshape(-1) for a in np.meshgrid(g, g))
    face = np.repeat(table.face, len(s))
    u = (table.origin[:, None, 0] + table.size[:, None] * s).reshape(-1)
    v = (table.origin[:, None, 1] + table.size[:, None] * t).reshape(-1)
    positions = mesh.evaluate(face, u, v)[0]
    nearest = cKDTree(positions).query(points)[1]
    face, u, v = face[nearest], u[nearest], v[nearest]
    for _ in range(iterations):
        p, du, dv = mesh.evaluate(face, u, v)
        r = points - p
        a = np.stack(
            [
                np.stack([(du * du).sum(1), (du * dv).sum(1)], -1),
                np.stack([(du * dv).sum(1), (dv * dv).sum(1)], -1),
            ],
            -2,
        )
        b = np.stack([(du * r).sum(1), (dv * r).sum(1)], -1)
        step = np.linalg.solve(a, b[..., None])[..., 0]
        u = np.clip(u + step[:, 0], 0.0, 1.0)
        v = np.clip(v + step[:, 1], 0.0, 1.0)
    p, du, dv = mesh.evaluate(face, u, v)
    n = np.cross(du, dv)
    return p, n / np.linalg.norm(n, axis=1, keepdims=True)


def limit_closest_point(mesh, table, points):
    """(point, unit normal) of the limit surface nearest ``points``: the engine's query
    (``Mesh.closest_point``) where it exists, else :func:`dense_closest_point`."""
    if hasattr(mesh, "closest_point"):
        hit = mesh.closest_point(points)
        n = np.asarray(hit.normal, dtype=float)
        return np.asarray(hit.point, dtype=float), n / np.linalg.norm(n, axis=1, keepdims=True)
    return dense_closest_point(mesh, table, points)


def limit_gaps(meshes, table, ground_matrices, contact, up):
    """Per frame: the contact's point nearest the ground, its closest limit point, the gap.

    meshes: one engine Mesh (static ground) or one per frame; ground_matrices: (F, 4, 4)
    the ground's local-to-world (row-vector) matrices, assumed rigid. The gap is the
    signed distance from the centre to the surface (positive on the side of ``up``)
    minus the radius: positive means floating, negative means sinking in.
    """
    frames = len(contact.centre)
    surface = np.empty((frames, 3))
    normal = np.empty((frames, 3))
    local = np.einsum(
        "fj,fjk->fk", np.c_[contact.centre, np.ones(frames)], np.linalg.inv(ground_matrices)
    )[:, :3]
    groups = (
        [(meshes[0], np.arange(frames))]
        if len(meshes) == 1
        else [(m, np.array([f])) for f, m in enumerate(meshes)]
    )
    for mesh, rows in groups:
        surface[rows], normal[rows] = limit_closest_point(mesh, table, local[rows])
    surface = np.einsum("fj,fjk->fk", np.c_[surface, np.ones(frames)], ground_matrices)[:, :3]
    normal = np.einsum("fj,fjk->fk", normal, ground_matrices[:, :3, :3])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    normal *= np.where((normal @ up) < 0, -1.0, 1.0)[:, None]
    offset = contact.centre - surface
    distance = np.linalg.norm(offset, axis=1)
    side = np.where((offset * normal).sum(1) < 0, -1.0, 1.0)
    gap = side * distance - contact.radius
    return contact.centre - contact.radius[:, None] * normal, surface, gap
