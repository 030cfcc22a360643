"""A ground mesh object as a surface to query: its Catmull-Clark limit surface
(:class:`palooza.subdiv.mesh.Mesh`) when it has a Subdivision Surface modifier, else
its evaluated mesh (Blender's own BVH tree).
"""

import numpy as np

from palooza.errors import PaloozaError

from . import scene

# Blender's Subdivision Surface "boundary smooth" as UsdGeomMesh interpolateBoundary.
_BOUNDARY = {"ALL": "edgeOnly", "PRESERVE_CORNERS": "edgeAndCorner"}
_REST_ITERATIONS = 16


def subsurf(obj):
    return next((m for m in obj.modifiers if m.type == 'SUBSURF' and m.show_viewport
                 and m.subdivision_type == 'CATMULL_CLARK'), None)


def limit_mesh(obj):
    """The world-space :class:`Mesh` of a ground object's cage, with its edge creases
    (Blender's crease c is OpenSubdiv sharpness 10 c)."""
    from palooza.subdiv.mesh import Mesh  # scipy loads on first use, not at Blender's start

    V, counts, indices = scene.mesh_arrays(obj)
    crease = obj.data.attributes.get("crease_edge")
    options = {}
    if crease is not None:
        values = np.empty(len(obj.data.edges))
        crease.data.foreach_get("value", values)
        edges = np.empty(len(obj.data.edges) * 2, dtype=np.int64)
        obj.data.edges.foreach_get("vertices", edges)
        sharp = values > 0.0
        options = dict(crease_indices=edges.reshape(-1, 2)[sharp].ravel(),
                       crease_lengths=np.full(sharp.sum(), 2),
                       crease_sharpnesses=10.0 * values[sharp])
    return Mesh(V, counts, indices, interpolate_boundary=_BOUNDARY[subsurf(obj).boundary_smooth],
                **options)


class GroundSurface:
    """Closest points on a ground object, in world space.

    ``limit``: whether it is the exact limit surface (a Subdivision Surface modifier
    on the object) or the evaluated mesh. Built once per ground state; cheap to query.
    """

    def __init__(self, obj, depsgraph):
        scene.require_mesh(obj, "ground")
        if len(obj.data.polygons) == 0:
            raise PaloozaError(f"ground '{obj.name}' has no faces")
        self.name = obj.name
        self.limit = subsurf(obj) is not None
        if self.limit:
            self._surface = limit_mesh(obj).limit_surface
        else:
            from mathutils.bvhtree import BVHTree

            self._tree = BVHTree.FromObject(obj, depsgraph)
            m = np.array(obj.matrix_world)
            self._linear, self._offset = m[:3, :3], m[:3, 3]
            self._inverse = np.linalg.inv(self._linear)

    def closest(self, points):
        """(point (n, 3), normal (n, 3), signed distance (n,)) for world ``points``:
        the distance is negative behind the surface's front."""
        points = np.atleast_2d(np.asarray(points, dtype=float))
        if self.limit:
            hit = self._surface.closest_point(points)
            if np.any(hit.face < 0):
                raise PaloozaError(f"ground '{self.name}' has no limit surface")
            point, normal = hit.point, hit.normal
        else:
            local = (points - self._offset) @ self._inverse.T
            found = [self._tree.find_nearest(p) for p in local]
            point = np.array([f[0] for f in found]) @ self._linear.T + self._offset
            normal = np.array([f[1] for f in found]) @ self._inverse
            normal /= np.linalg.norm(normal, axis=1, keepdims=True)
        offset = points - point
        distance = np.linalg.norm(offset, axis=1)
        side = np.einsum("ij,ij->i", offset, normal)
        return point, normal, np.where(side < 0.0, -distance, distance)

    def rest(self, centres, radii):
        """Centres moved along the surface normal until each is ``radii`` from the
        surface (repeated, since the closest point moves with the centre). Returns
        ``(centres, gap before)``; gap is distance minus radius."""
        centres = np.atleast_2d(np.asarray(centres, dtype=float))
        radii = np.broadcast_to(np.asarray(radii, dtype=float), (len(centres),))
        point, normal, distance = self.closest(centres)
        gap = distance - radii
        placed = centres
        for _ in range(_REST_ITERATIONS):
            placed = point + radii[:, None] * normal
            point, normal, distance = self.closest(placed)
            if np.all(np.abs(distance - radii) <= 1e-10 * max(float(radii.max()), 1.0)):
                break
        return placed, gap


def stand_in_heights(obj, surface):
    """Heights of a ground's polygons above its limit surface, sampled at its vertices
    and face centres (world space): ``(points (n, 3), heights (n,))``, positive where
    the stand-in floats above the surface."""
    V, counts, indices = scene.mesh_arrays(obj)
    face = np.repeat(np.arange(len(counts)), counts)
    centres = np.zeros((len(counts), 3))
    np.add.at(centres, face, V[indices])
    points = np.vstack((V, centres / counts[:, None]))
    return points, surface.closest(points)[2]
