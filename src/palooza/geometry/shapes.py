"""Triangle meshes of USD's implicit gprims (sphere, cube, cylinder, cone, capsule).

Each returns ``(points (n, 3), triangles (m, 3))`` in the gprim's own space, with the
dimensions and axis conventions of the UsdGeom schema (centred at the origin; a
cylinder's and cone's ``height`` is their whole length, a capsule's excludes its caps;
the cone's apex is at +height/2 along ``axis``). Used by the software renderer.
"""

import numpy as np
from numpy.typing import ArrayLike

_AXES = {"X": (2, 0, 1), "Y": (1, 2, 0), "Z": (0, 1, 2)}
Mesh = tuple[np.ndarray, np.ndarray]  # (points (n, 3), triangles (m, 3))


def lathe(profile: ArrayLike, segments: int = 24, axis: str = "Z") -> Mesh:
    """Surface of revolution of ``profile`` ((k, 2) rows of (radius, height), from one
    end to the other) about ``axis``; rows of radius 0 become single poles."""
    profile = np.asarray(profile, dtype=float)
    angle = 2 * np.pi * np.arange(segments) / segments
    ring = np.stack((np.cos(angle), np.sin(angle)), axis=1)
    points = np.concatenate([
        np.column_stack((r * ring, np.full(segments, h))) for r, h in profile])
    k = len(profile)
    i, j = np.meshgrid(np.arange(k - 1), np.arange(segments), indexing="ij")
    a = i * segments + j
    b = i * segments + (j + 1) % segments
    c, d = a + segments, b + segments
    triangles = np.concatenate([np.stack((a, b, d), -1).reshape(-1, 3),
                                np.stack((a, d, c), -1).reshape(-1, 3)])
    # Triangles with two corners on a pole (a ring of radius 0) have no area.
    pts = points[triangles]
    area = np.linalg.norm(np.cross(pts[:, 1] - pts[:, 0], pts[:, 2] - pts[:, 0]), axis=1)
    triangles = triangles[area > 1e-14 * max(1.0, float(np.abs(profile).max()) ** 2)]
    return points[:, _AXES[axis]], triangles


def sphere(radius: float = 1.0, rings: int = 16, segments: int = 24) -> Mesh:
    """UV sphere; its local axes stay visible in the rings and segments (poles on Z)."""
    theta = np.linspace(np.pi, 0.0, rings + 1)
    return lathe(np.stack((radius * np.sin(theta), radius * np.cos(theta)), 1), segments)


def capsule(radius: float = 0.5, height: float = 1.0, axis: str = "Z", rings: int = 8,
            segments: int = 24) -> Mesh:
    """A cylinder of ``height`` with hemispherical caps of ``radius``."""
    theta = np.linspace(np.pi, np.pi / 2, rings + 1)
    bottom = np.stack((radius * np.sin(theta), radius * np.cos(theta) - height / 2), 1)
    top = (bottom * [1, -1])[::-1]
    return lathe(np.vstack((bottom, top)), segments, axis)


def cylinder(radius: float = 1.0, height: float = 2.0, axis: str = "Z",
             segments: int = 24) -> Mesh:
    h = height / 2
    return lathe([(0, -h), (radius, -h), (radius, h), (0, h)], segments, axis)


def cone(radius: float = 1.0, height: float = 2.0, axis: str = "Z", segments: int = 24) -> Mesh:
    h = height / 2
    return lathe([(0, -h), (radius, -h), (0, h)], segments, axis)


def cube(size: float = 2.0) -> Mesh:
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
    quads = np.array([[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1],
                      [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]])
    return size / 2 * corners, np.concatenate([quads[:, [0, 1, 2]], quads[:, [0, 2, 3]]])
