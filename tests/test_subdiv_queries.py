"""Closest points and ray hits on the limit surface, checked against independent references.

The reference for each query starts from the nearest samples of a dense watertight
tessellation (``Mesh.tessellate``) and refines with scipy's bounded least squares on
the engine's own ``Mesh.evaluate``, so it shares no code with the BVH or the Newton
solver under test.
"""

import numpy as np
import pytest
from reference.meshes import cube, terrain, torus, valences
from scipy.optimize import least_squares
from scipy.spatial import cKDTree

from palooza import PaloozaError
from palooza.subdiv.evaluate import evaluate_patches, locate
from palooza.subdiv.mesh import Mesh
from palooza.subdiv.queries import LimitSurface, closest_point, raycast
from palooza.usd.mesh import subdiv_mesh

MESHES = {"terrain": terrain(8, 8), "cube": cube(), "torus": torus(),
          "valence 3/5/6/8": valences()}
ACCURACY = 1e-7  # of the bounding-box diagonal, the target


def diagonal(mesh):
    return float(np.linalg.norm(np.ptp(mesh.points, axis=0)))


class Reference:
    """Brute-force answers from a dense tessellation, refined with scipy's least squares."""

    def __init__(self, mesh):
        self.mesh = mesh
        self.table = mesh.patch_table()
        self.cv = self.table.control_vertices(mesh.points)
        self.verts, self.tris, self.face, self.u, self.v = mesh.tessellate(5)
        self.tree = cKDTree(self.verts)

    def evaluate(self, face, u, v):
        """(P, dP/du, dP/dv) at one ptex location, through the engine's own evaluation."""
        patch, s, t = locate(self.table, [face], [u], [v])
        P, du, dv = evaluate_patches(self.table, self.cv, patch, s, t)
        return P[0], du[0], dv[0]

    def closest(self, x, starts=4):
        """(distance, point): best least-squares (u, v) fit from the nearest samples."""
        best = (np.inf, None)
        for k in self.tree.query(x, k=starts)[1]:
            f = self.face[k]
            fit = least_squares(lambda uv, f=f: self.evaluate(f, *uv)[0] - x,
                                [self.u[k], self.v[k]],
                                jac=lambda uv, f=f: np.stack(self.evaluate(f, *uv)[1:], 1),
                                bounds=([0, 0], [1, 1]), xtol=1e-15, ftol=1e-15, gtol=1e-15)
            if np.linalg.norm(fit.fun) < best[0]:
                best = (np.linalg.norm(fit.fun), x + fit.fun)
        return best

    def ray(self, o, d):
        """Distance to the nearest tessellation hit, refined on (u, v, distance)."""
        a, b, c = (self.verts[self.tris[:, i]] for i in range(3))
        system = np.stack((b - a, c - a, np.broadcast_to(-d, a.shape)), axis=2)
        ok = np.abs(np.linalg.det(system)) > 1e-14
        w = np.full((len(a), 3), np.nan)
        w[ok] = np.linalg.solve(system[ok], (o - a[ok])[:, :, None])[:, :, 0]
        hit = ok & (w[:, 0] >= 0) & (w[:, 1] >= 0) & (w[:, 0] + w[:, 1] <= 1) & (w[:, 2] >= 0)
        if not hit.any():
            return np.inf
        i = np.flatnonzero(hit)[np.argmin(w[hit, 2])]
        corners = self.tris[i]
        best = (np.inf, np.inf)
        for f in np.unique(self.face[corners]):  # shared samples name one face only
            mine = corners[self.face[corners] == f]
            start = [self.u[mine].mean(), self.v[mine].mean(), w[i, 2]]
            fit = least_squares(lambda p, f=f: self.evaluate(f, p[0], p[1])[0] - (o + p[2] * d),
                                start, bounds=([0, 0, 0], [1, 1, np.inf]), xtol=1e-15,
                                ftol=1e-15, gtol=1e-15)
            best = min(best, (np.linalg.norm(fit.fun), fit.x[2]))
        assert best[0] < 1e-12, "the reference refinement did not reach the surface"
        return best[1]


@pytest.mark.parametrize("name", MESHES)
def test_closest_point_matches_the_refined_dense_reference_to_1e7_of_the_diagonal(name):
    mesh = Mesh(**MESHES[name])
    diag = diagonal(mesh)
    rng = np.random.default_rng(7)
    lo, hi = mesh.points.min(0) - 0.2 * diag, mesh.points.max(0) + 0.2 * diag
    x = rng.uniform(lo, hi, size=(12, 3))
    hit = mesh.closest_point(x)
    ref = Reference(mesh)
    for i in range(len(x)):
        ref_d, ref_p = ref.closest(x[i])
        assert abs(hit.distance[i] - ref_d) <= ACCURACY * diag, (i, hit.distance[i], ref_d)
        # The closest point is unique for these random queries: positions agree too.
        assert np.linalg.norm(hit.point[i] - ref_p) <= 1e3 * ACCURACY * diag


@pytest.mark.parametrize("name", MESHES)
def test_closest_point_is_never_beaten_by_any_sample_of_a_dense_tessellation(name):
    mesh = Mesh(**MESHES[name])
    diag = diagonal(mesh)
    rng = np.random.default_rng(3)
    x = rng.uniform(mesh.points.min(0) - 0.3 * diag, mesh.points.max(0) + 0.3 * diag,
                    size=(3000, 3))
    hit = mesh.closest_point(x)
    dense, _ = cKDTree(mesh.tessellate(5)[0]).query(x)
    assert np.all(hit.distance <= dense + 1e-12 * diag)
    # ... and the tessellation's samples (1/32 of a face apart) come close behind.
    assert np.max(dense - hit.distance) < 0.02 * diag


@pytest.mark.parametrize("name", MESHES)
def test_hits_lie_on_the_limit_surface_at_their_ptex_location(name):
    mesh = Mesh(**MESHES[name])
    rng = np.random.default_rng(1)
    x = rng.normal(size=(500, 3)) * np.ptp(mesh.points, axis=0) + mesh.points.mean(0)
    hit = mesh.closest_point(x)
    P, du, dv = mesh.evaluate(hit.face, hit.u, hit.v)
    np.testing.assert_allclose(hit.point, P, atol=1e-12 * diagonal(mesh))
    n = np.cross(du, dv)
    np.testing.assert_allclose(hit.normal, n / np.linalg.norm(n, axis=1)[:, None], atol=1e-9)
    np.testing.assert_allclose(hit.distance, np.linalg.norm(P - x, axis=1), rtol=1e-12)


def test_normals_of_a_closed_right_handed_mesh_point_outward():
    mesh = Mesh(**cube())
    rng = np.random.default_rng(2)
    x = rng.normal(size=(400, 3)) * 2 + 0.5
    hit = mesh.closest_point(x)
    outward = np.einsum("ij,ij->i", hit.normal, hit.point - 0.5)
    assert np.all(outward > 0)


def test_left_handed_meshes_from_usd_face_the_other_way(tmp_path):
    from pxr import Usd, UsdGeom

    stage = Usd.Stage.CreateNew(str(tmp_path / "cube.usda"))
    usd_mesh = UsdGeom.Mesh.Define(stage, "/Cube")
    kw = cube()
    usd_mesh.CreatePointsAttr(kw["points"].tolist())
    usd_mesh.CreateFaceVertexCountsAttr([4] * 6)
    usd_mesh.CreateFaceVertexIndicesAttr(np.ravel(kw["face_vertex_indices"]).tolist())
    outside = np.array([[0.5, 0.5, 3.0], [-2.0, 0.5, 0.5]])
    right = subdiv_mesh(usd_mesh.GetPrim()).closest_point(outside)
    usd_mesh.CreateOrientationAttr(UsdGeom.Tokens.leftHanded)
    left = subdiv_mesh(usd_mesh.GetPrim()).closest_point(outside)
    np.testing.assert_allclose(left.point, right.point)
    np.testing.assert_allclose(left.normal, -right.normal)
    with pytest.raises(PaloozaError, match="orientation"):
        Mesh(**kw, orientation="sideways")


def test_points_on_the_surface_are_their_own_closest_points():
    mesh = Mesh(**torus())
    verts, _, face, u, v = mesh.tessellate(3)
    hit = mesh.closest_point(verts)
    assert np.max(hit.distance) < 1e-9 * diagonal(mesh)


@pytest.mark.parametrize("name", MESHES)
def test_raycast_matches_the_refined_dense_reference(name):
    mesh = Mesh(**MESHES[name])
    diag = diagonal(mesh)
    rng = np.random.default_rng(11)
    face = rng.integers(0, mesh.n_ptex_faces, 20)
    target = mesh.evaluate(face, rng.uniform(size=20), rng.uniform(size=20))[0]
    origin = mesh.points.mean(0) + rng.normal(size=(20, 3)) * diag
    d = target - origin
    hit = mesh.raycast(origin, d)
    unit = d / np.linalg.norm(d, axis=1)[:, None]
    ref = Reference(mesh)
    for i in range(20):
        ref_t = ref.ray(origin[i], unit[i])
        assert abs(hit.distance[i] - ref_t) <= ACCURACY * diag, (i, hit.distance[i], ref_t)
    # Hits are on the ray and on the surface at their ptex location.
    along = origin + hit.distance[:, None] * unit
    np.testing.assert_allclose(hit.point, along, atol=1e-9 * diag)
    np.testing.assert_allclose(mesh.evaluate(hit.face, hit.u, hit.v)[0], hit.point,
                               atol=1e-12 * diag)


def test_rays_that_miss_report_face_minus_one_nan_point_and_infinite_distance():
    mesh = Mesh(**terrain(8, 8))
    origin = np.array([[4.0, 4.0, 5.0], [4.0, 4.0, 5.0], [-50.0, 4.0, 0.0], [4.0, 4.0, 5.0]])
    direction = np.array([[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, 0.0, -1.0]])
    hit = mesh.raycast(origin, direction)
    np.testing.assert_array_equal(hit.face[:3], -1)
    assert np.all(np.isnan(hit.point[:3])) and np.all(np.isnan(hit.normal[:3]))
    assert np.all(np.isinf(hit.distance[:3]))
    assert hit.face[3] >= 0 and np.isfinite(hit.distance[3])


def test_rays_from_behind_a_ground_hit_its_underside():
    mesh = Mesh(**terrain(8, 8))
    below = mesh.raycast([[4.2, 3.7, -5.0]], [[0.0, 0.0, 1.0]])
    above = mesh.raycast([[4.2, 3.7, 5.0]], [[0.0, 0.0, -1.0]])
    np.testing.assert_allclose(below.point, above.point, atol=1e-12)
    assert below.normal[0, 2] > 0  # the normal is the surface's, not flipped to the ray


def test_rays_from_inside_a_closed_mesh_hit_it_from_inside():
    mesh = Mesh(**cube())
    rng = np.random.default_rng(5)
    d = rng.normal(size=(200, 3))
    hit = mesh.raycast(np.full((200, 3), 0.5), d)
    assert np.all(hit.face >= 0)
    assert np.all(np.einsum("ij,ij->i", hit.normal, d) > 0)  # leaving through the front
    # The limit surface of the unit cube lies inside it and around its centre.
    assert np.all((hit.distance > 0.2) & (hit.distance < 0.5 * np.sqrt(3)))


def test_functions_over_a_patch_table_equal_the_mesh_methods():
    mesh = Mesh(**valences())
    table = mesh.patch_table()
    cv = table.control_vertices(mesh.points)
    rng = np.random.default_rng(4)
    x = rng.normal(size=(300, 3)) * 3 + [3, 0, 0.5]
    for a, b in zip(closest_point(table, cv, x), mesh.closest_point(x), strict=True):
        np.testing.assert_array_equal(a, b)
    d = rng.normal(size=(300, 3))
    for a, b in zip(raycast(table, cv, x, d), mesh.raycast(x, d), strict=True):
        np.testing.assert_array_equal(a, b)


def test_flip_reverses_normals_only():
    mesh = Mesh(**torus())
    table = mesh.patch_table()
    cv = table.control_vertices(mesh.points)
    x = np.random.default_rng(0).normal(size=(100, 3)) * 2
    a = LimitSurface(table, cv).closest_point(x)
    b = LimitSurface(table, cv, flip=True).closest_point(x)
    np.testing.assert_array_equal(a.point, b.point)
    np.testing.assert_array_equal(a.normal, -b.normal)


def test_bad_queries_raise_palooza_error():
    mesh = Mesh(**terrain(4, 4))
    with pytest.raises(PaloozaError, match="not finite"):
        mesh.closest_point([[0.0, np.nan, 1.0]])
    with pytest.raises(PaloozaError, match="shape"):
        mesh.closest_point(np.zeros((3, 2)))
    with pytest.raises(PaloozaError, match="non-zero"):
        mesh.raycast([[0.0, 0.0, 1.0]], [[0.0, 0.0, 0.0]])
    with pytest.raises(PaloozaError, match="origins but"):
        mesh.raycast(np.zeros((2, 3)), np.ones((3, 3)))
    table = mesh.patch_table()
    cv = table.control_vertices(mesh.points)
    cv[3, 1] = np.inf
    with pytest.raises(PaloozaError, match="not finite"):
        LimitSurface(table, cv)


def test_no_queries_and_no_patches_give_empty_or_missing_results():
    mesh = Mesh(**terrain(4, 4))
    assert len(mesh.closest_point(np.zeros((0, 3))).face) == 0
    holes = Mesh(**dict(terrain(2, 1), hole_indices=[0, 1]))
    hit = holes.closest_point([[0.0, 0.0, 0.0]])
    assert hit.face[0] == -1 and np.isinf(hit.distance[0])
