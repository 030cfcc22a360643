"""A shot's ground: its Catmull-Clark limit surface in world space, frame by frame.

Shared by the contact, float-report and rolling jobs and by the viewer's export.
The stand-in polygons are what the animator sees; the limit surface is what renders.
"""

from __future__ import annotations

from collections.abc import Iterator

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pxr import Usd

from palooza import limits
from palooza.errors import PaloozaError
from palooza.io import progress
from palooza.polymesh import fan_faces, fan_triangles
from palooza.subdiv.mesh import Mesh
from palooza.subdiv.queries import Hit, LimitSurface
from palooza.usd import stage
from palooza.usd.mesh import is_deforming, subdiv_mesh

_REST_ITERATIONS = 16
# A generous bound on a closest-point query's working memory per point (the point, its
# candidate patches, Newton iterates and the hit), for the float report's estimate.
BYTES_PER_SAMPLE = 4096
Floats = NDArray[np.float64]


class Ground:
    """The limit surface of a UsdGeomMesh ground prim, in world space, at any frame.

    The mesh (topology and patch table) is read once, or per frame if its points or
    topology are animated. The query structure is built once for a static ground and
    per frame for a deforming one; a rigid ground (static points) that only moves
    keeps one structure in its own space and carries queries in and results out
    (:class:`PlacedSurface`) on every frame whose transform is a similarity, rebuilding
    only on frames that shear or scale unevenly. Normals face the mesh's front:
    ``dP/du x dP/dv`` for USD's default rightHanded orientation, reversed for
    leftHanded and for a mirroring transform.
    """

    def __init__(self, shot_stage: Usd.Stage, path: str) -> None:
        self.prim = stage.require_prim(shot_stage, path, "Mesh", "a UsdGeom.Mesh")
        self.deforming = is_deforming(self.prim)
        self.moving = len(stage.transform_times(self.prim)) > 1
        self._mesh: Mesh | None = None
        self._surface: tuple[LimitSurface | PlacedSurface, Mesh, Floats] | None = None
        self._key: float | None = None
        self._local: LimitSurface | None = None

    def _key_of(self, frame: float) -> float | None:
        return float(frame) if (self.deforming or self.moving) else None

    def mesh(self, frame: float) -> Mesh:
        """The :class:`Mesh` at ``frame`` (object space)."""
        if self._mesh is None or self.deforming:
            self._mesh = subdiv_mesh(self.prim, float(frame))
        return self._mesh

    def surface(self, frame: float) -> tuple[LimitSurface | PlacedSurface, Mesh, Floats]:
        """(surface, mesh, world points) at ``frame``; cached while valid. The surface
        is a world-space :class:`LimitSurface` or, for a rigid ground moved by a
        similarity, a :class:`PlacedSurface`; both answer ``closest_point``."""
        key = self._key_of(frame)
        if self._surface is None or self._key != key:
            mesh = self.mesh(frame)
            m = stage.world_matrices(self.prim, [float(frame)])[0]
            world = mesh.points @ m[:3, :3] + m[3, :3]
            table = mesh.patch_table()
            if not self.deforming and is_similarity(m[:3, :3]):
                if self._local is None:
                    self._local = LimitSurface(table, table.control_vertices(mesh.points),
                                               flip=mesh.left_handed)
                surface: LimitSurface | PlacedSurface = PlacedSurface(self._local, m)
            else:
                flip = mesh.left_handed != bool(np.linalg.det(m[:3, :3]) < 0.0)
                surface = LimitSurface(table, table.control_vertices(world), flip=flip)
            self._surface = (surface, mesh, world)
            self._key = key
        return self._surface

    def groups(self, frames: ArrayLike
               ) -> Iterator[tuple[NDArray[np.intp], LimitSurface | PlacedSurface]]:
        """(rows, surface) for each distinct surface over ``frames`` (one if static)."""
        frames = np.asarray(frames, dtype=float)
        keys = frames if (self.deforming or self.moving) else np.zeros(len(frames))
        # A deforming ground rebuilds its query structure per frame, about 0.1 s each.
        for key in progress.bar(np.unique(keys), f"limit surface of {self.prim.GetPath()}",
                                min_items=10):
            rows = np.flatnonzero(keys == key)
            yield rows, self.surface(frames[rows[0]])[0]

    def closest_point(self, frames: ArrayLike, points: ArrayLike) -> Hit:
        """Closest limit-surface points to ``points`` (n, 3), row i at ``frames[i]``.

        One batched query per distinct surface (a single one for a static ground).
        """
        points = np.asarray(points, dtype=float)
        frames = np.broadcast_to(np.asarray(frames, dtype=float), (len(points),))
        n = len(points)
        out = Hit(np.empty((n, 3)), np.empty(n, dtype=np.int64), np.empty(n), np.empty(n),
                  np.empty(n), np.empty((n, 3)))
        for rows, surface in self.groups(frames):
            for field, value in zip(out, self._closest(surface, points[rows]), strict=True):
                field[rows] = value
        return out

    def _closest(self, surface: LimitSurface | PlacedSurface, points: ArrayLike) -> Hit:
        hit = surface.closest_point(points)
        if np.any(hit.face < 0):
            raise PaloozaError(f"{self.prim.GetPath()} has no limit surface (every face is "
                               "a hole)")
        return hit

    def stand_in_heights(self, frame: float, density: int = 3
                         ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Signed heights of the stand-in polygons above the limit surface at ``frame``.

        Each (non-hole) polygon is fanned into triangles, each sampled on a barycentric
        grid of ``density`` steps per side (corners and edges included); a sample's
        height is its distance to the closest limit point, signed by the limit normal
        (positive: the stand-in floats above the surface). Returns ``(points (n, 3),
        heights (n,), face (n,) USD face index, weight (n,) area share)``.
        """
        _, mesh, world = self.surface(frame)
        fan = fan_faces(mesh.topology.counts)
        keep = ~mesh.hole[fan]
        corners = world[fan_triangles(mesh.topology.counts, mesh.topology.vert)[keep]]
        fan = fan[keep]
        samples = len(fan) * (density + 1) * (density + 2) // 2
        limits.require(samples * BYTES_PER_SAMPLE,
                       f"density {density} ({samples:,} samples on {len(fan):,} triangles)")
        i, j = np.meshgrid(np.arange(density + 1), np.arange(density + 1), indexing="ij")
        keep = (i + j) <= density
        bary = np.stack((density - i[keep] - j[keep], i[keep], j[keep]), 1) / density
        points = np.einsum("bk,tkx->tbx", bary, corners).reshape(-1, 3)
        area = 0.5 * np.linalg.norm(np.cross(corners[:, 1] - corners[:, 0],
                                             corners[:, 2] - corners[:, 0]), axis=1)
        weight = np.repeat(area / len(bary), len(bary))
        hit = self.closest_point(np.full(len(points), float(frame)), points)
        return points, signed_distance(hit, points), np.repeat(fan, len(bary)), weight

    def stand_in_float(self, frame: float, density: int = 2) -> float:
        """The stand-in's largest height above the limit surface (0 if nowhere above)."""
        return max(float(self.stand_in_heights(frame, density)[1].max()), 0.0)

    def air_tolerance(self, frame: float) -> float:
        """Default air-time gap: the stand-in's largest float, sampled, with a margin
        of half of it for the float between samples, so anything resting on the
        polygons counts as touching the ground."""
        return 1.5 * self.stand_in_float(frame) + 1e-9


def is_similarity(linear: Floats, tol: float = 1e-9) -> bool:
    """Whether a (3, 3) linear map is a rotation or mirror times a uniform scale:
    ``A A^T = s^2 I`` to ``tol`` relative to ``s^2``."""
    gram = linear @ linear.T
    s2 = np.trace(gram) / 3.0
    return bool(s2 > 0.0 and np.all(np.abs(gram - s2 * np.eye(3)) <= tol * s2))


class PlacedSurface:
    """A :class:`LimitSurface` built in an object's space, queried in world space.

    ``matrix`` (4, 4; USD's row-vector convention, ``world = p @ M``) must be a
    similarity (:func:`is_similarity`): it scales every distance alike, so the closest
    point of the moved surface is the moved closest point. Queries go in by the
    inverse map; points come out by the matrix, distances times its scale and normals
    by the inverse transpose, ``n @ A / s`` for ``A = s R``. The object-space normals
    face the mesh's front, and so do these, mirror or not (for a world-space build
    the mirror has to reverse ``dP/du x dP/dv``).
    """

    def __init__(self, surface: LimitSurface, matrix: Floats) -> None:
        self.surface = surface
        self.linear, self.offset = matrix[:3, :3], matrix[3, :3]
        self.scale = float(np.sqrt(np.trace(self.linear @ self.linear.T) / 3.0))
        self.inverse = np.linalg.inv(self.linear)

    def closest_point(self, points: ArrayLike) -> Hit:
        """:meth:`LimitSurface.closest_point` for world-space ``points`` (n, 3)."""
        points = np.asarray(points, dtype=float)
        hit = self.surface.closest_point((points - self.offset) @ self.inverse)
        return Hit(hit.point @ self.linear + self.offset, hit.face, hit.u, hit.v,
                   hit.distance * self.scale, hit.normal @ self.linear / self.scale)


def signed_distance(hit: Hit, points: ArrayLike) -> Floats:
    """Distance from ``points`` to their hits, negative behind the surface's front."""
    points = np.asarray(points, dtype=float)
    side = np.einsum("ij,ij->i", points - hit.point, hit.normal)
    return np.where(side < 0.0, -hit.distance, hit.distance)


def check_tolerance(tolerance: float | None) -> float | None:
    """``tolerance`` as a float; bad input unless finite and non-negative (None stays)."""
    if tolerance is not None and not (np.isfinite(tolerance) and tolerance >= 0):
        raise PaloozaError(f"tolerance must be finite and non-negative (got {tolerance})")
    return tolerance


def rest_ball(ground: Ground, frames: ArrayLike, centres: ArrayLike, radii: ArrayLike,
              tolerance: float | None = None) -> tuple[Floats, Floats, NDArray[np.bool_]]:
    """Ball centres moved along the limit normal until each touches the ground.

    The centre goes to ``p + r n`` (p the closest limit point, n its normal), repeated
    because the closest point moves with the centre, until its distance to the surface
    is the radius. frames (N,), centres (N, 3), radii (N,); tolerance: frames whose gap
    (distance minus radius; negative when the ball sinks in) exceeds it are in the air
    and keep their centre (None: every frame is placed). Returns ``(centres, gap,
    contact)``.
    """
    check_tolerance(tolerance)
    centres = np.asarray(centres, dtype=float)
    radii = np.broadcast_to(np.asarray(radii, dtype=float), (len(centres),))
    placed, gap = centres.copy(), np.empty(len(centres))
    for rows, surface in ground.groups(frames):
        placed[rows], gap[rows] = _rest(ground, surface, centres[rows], radii[rows],
                                        tolerance)
    contact = np.ones(len(gap), dtype=bool) if tolerance is None else gap <= tolerance
    return placed, gap, contact


def _rest(ground: Ground, surface: LimitSurface | PlacedSurface, centres: Floats, radii: Floats,
          tolerance: float | None) -> tuple[Floats, Floats]:
    hit = ground._closest(surface, centres)
    gap = signed_distance(hit, centres) - radii
    on = np.ones(len(gap), dtype=bool) if tolerance is None else gap <= tolerance
    placed = centres.copy()
    eps = 1e-10 * max(float(radii.max()), 1.0)
    for _ in range(_REST_ITERATIONS):
        if not on.any():
            break
        placed[on] = hit.point[on] + radii[on, None] * hit.normal[on]
        hit = ground._closest(surface, placed)
        if np.all(np.abs(signed_distance(hit, placed) - radii)[on] <= eps):
            break
    return placed, gap


def ball_contact(ground: Ground, frames: ArrayLike, centres: ArrayLike, radii: ArrayLike,
                 tolerance: float | None = None) -> tuple[Floats, NDArray[np.bool_], Floats]:
    """Limit normals under a ball and whether it touches: inputs of the rolling solver.

    The normal is the limit normal at the closest point to each centre; the ball is on
    the ground where its gap (distance minus radius) is at most ``tolerance``, by
    default :meth:`Ground.air_tolerance` (a ball resting on the polygons is that close).
    Returns ``(normals (N, 3), contact (N,), gap (N,))``.
    """
    frames = np.asarray(frames, dtype=float)
    tolerance = check_tolerance(tolerance)
    if tolerance is None:
        tolerance = ground.air_tolerance(frames[0])
    hit = ground.closest_point(frames, centres)
    gap = signed_distance(hit, centres) - np.asarray(radii, dtype=float)
    return hit.normal, gap <= tolerance, gap
