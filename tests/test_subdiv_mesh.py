"""The subdivision Mesh: known limit masks, evaluators, tessellation, schemes, bad input."""

import numpy as np
import pytest
from pxr import Sdf, Usd, UsdGeom

from palooza.errors import PaloozaError
from palooza.subdiv.mesh import Mesh
from palooza.usd.mesh import subdiv_mesh
from tests.reference import meshes


def _limit_mask(points, faces, v):
    """(n^2 v + 4 sum e_j + sum f_j) / (n (n + 5)) over the quads around vertex v."""
    ring_e, ring_f = set(), []
    for f in faces:
        if v in f:
            k = f.index(v)
            ring_e |= {f[(k + 1) % 4], f[(k + 3) % 4]}
            ring_f.append(f[(k + 2) % 4])
    n = len(ring_f)
    e = points[sorted(ring_e)].sum(0)
    f = points[ring_f].sum(0)
    return (n * n * points[v] + 4 * e + f) / (n * (n + 5))


@pytest.mark.parametrize("valence", [3, 4, 5, 8])
def test_smooth_vertex_limit_is_the_catmull_clark_limit_mask(valence):
    if valence == 3:
        kw = meshes.cube()
        vertex = 0
    elif valence == 4:
        kw = meshes.torus()
        vertex = 9
    else:
        points, faces = meshes.capsule(valence)
        kw = dict(points=points, face_vertex_counts=np.full(len(faces), 4),
                  face_vertex_indices=np.ravel(faces))
        vertex = len(points) - 1
    kw["points"] = kw["points"] + np.random.default_rng(valence).normal(0, 0.05, kw["points"].shape)
    mesh = Mesh(**kw)
    faces = kw["face_vertex_indices"].reshape(-1, 4).tolist()
    # a ptex corner at the vertex: the quad that lists it first
    face = next(i for i, f in enumerate(faces) if f[0] == vertex)
    p = mesh.evaluate([face], [0.0], [0.0])[0][0]
    np.testing.assert_allclose(p, _limit_mask(kw["points"], faces, vertex), atol=1e-12)


def test_boundary_curve_limit_and_pinned_corner():
    kw = meshes.terrain(4, 3)
    mesh = Mesh(**kw)
    pts = kw["points"]
    # vertex 2 on the bottom boundary: crease mask (e_a + 4 v + e_b) / 6
    p = mesh.evaluate([2], [0.0], [0.0])[0][0]
    np.testing.assert_allclose(p, (pts[1] + 4 * pts[2] + pts[3]) / 6, atol=1e-12)
    # edgeAndCorner keeps the corner; edgeOnly pulls it in
    corner = mesh.evaluate([0], [0.0], [0.0])[0][0]
    np.testing.assert_allclose(corner, pts[0], atol=1e-12)
    soft = Mesh(**kw, interpolate_boundary="edgeOnly").evaluate([0], [0.0], [0.0])[0][0]
    assert np.linalg.norm(soft - pts[0]) > 0.05


def test_sharper_creases_approach_the_crease_curve_limit():
    # the inf-sharp limit at a crease vertex is the B-spline curve mask (a + 4 v + b) / 6
    distances = []
    for s in (0.0, 0.5, 1.0, 2.7, 10.0):
        kw = meshes.creased(s)
        mesh = Mesh(**kw)
        pts = kw["points"]
        v = 3 * 7 + 3  # middle of the crease chain
        face = next(i for i, q in enumerate(kw["face_vertex_indices"].reshape(-1, 4)) if q[0] == v)
        p = mesh.evaluate([face], [0.0], [0.0])[0][0]
        distances.append(np.linalg.norm(p - (pts[v - 1] + 4 * pts[v] + pts[v + 1]) / 6))
    assert all(a > b for a, b in zip(distances, distances[1:], strict=False))
    assert distances[-1] < 1e-12 < distances[0]


def test_derivatives_are_d_du_and_d_dv_of_the_position():
    kw = meshes.polygons()
    mesh = Mesh(**kw)
    rng = np.random.default_rng(1)
    face = rng.integers(0, mesh.n_ptex_faces, 200)
    u, v = rng.uniform(0.05, 0.95, (2, 200))
    h = 1e-6
    _, du, dv = mesh.evaluate(face, u, v)
    fd_u = (mesh.evaluate(face, u + h, v)[0] - mesh.evaluate(face, u - h, v)[0]) / (2 * h)
    fd_v = (mesh.evaluate(face, u, v + h)[0] - mesh.evaluate(face, u, v - h)[0]) / (2 * h)
    np.testing.assert_allclose(du, fd_u, atol=1e-6)
    np.testing.assert_allclose(dv, fd_v, atol=1e-6)


@pytest.mark.parametrize("grid", [True, False])
def test_evaluator_on_new_points_equals_evaluate(grid):
    kw = meshes.cases()["L boundary" if grid else "valence 3/5/6/8"]
    mesh = Mesh(**kw)
    rng = np.random.default_rng(2)
    if grid:
        g = (np.arange(8) + 0.5) / 8
        uu, vv = np.meshgrid(g, g)
        face = np.repeat(np.arange(mesh.n_ptex_faces), 64)
        u, v = np.tile(uu.ravel(), mesh.n_ptex_faces), np.tile(vv.ravel(), mesh.n_ptex_faces)
    else:
        face = rng.integers(0, mesh.n_ptex_faces, 500)
        u, v = rng.uniform(0, 1, (2, 500))
    ev = mesh.evaluator(face, u, v)
    buffer = ev.empty()
    for frame in range(2):
        points = kw["points"] + rng.normal(0, 0.1, kw["points"].shape) * frame
        got = ev(points, out=buffer if frame else None)
        want = mesh.evaluate(face, u, v, points=points)
        for a, b in zip(got, want, strict=True):
            np.testing.assert_allclose(a, b, atol=1e-12)
    assert grid == (ev._grid is not None)
    if grid:
        assert 0 < sum(len(c[0]) for c in ev._grid.classes) < mesh.n_ptex_faces


@pytest.mark.parametrize("name, repeated", [("quads meeting triangles", True),
                                            ("crease 0.5", True), ("crease 2.7", True),
                                            ("boundary edgeOnly", False), ("corners", False)])
def test_grid_evaluator_shares_stencils_only_between_equal_faces(name, repeated):
    """Faces near extraordinary vertices and sharp features share one stencil matrix
    per configuration (meshes with repeated configurations need fewer matrices than
    faces), and each face still gets its own exact limit, for points that move every
    vertex independently."""
    kw = meshes.cases()[name]
    mesh = Mesh(**kw)
    g = np.array([0.0, 0.03, 0.5, 0.97, 1.0])
    uu, vv = np.meshgrid(g, g)
    n = mesh.n_ptex_faces
    face = np.repeat(np.arange(n), uu.size)
    u, v = np.tile(uu.ravel(), n), np.tile(vv.ravel(), n)
    keep = ~np.repeat(mesh.ptex_hole, uu.size)
    face, u, v = face[keep], u[keep], v[keep]
    ev = mesh.evaluator(face, u, v)
    assert ev._grid is not None
    points = kw["points"] + np.random.default_rng(5).normal(0, 0.2, kw["points"].shape)
    for a, b in zip(ev(points), mesh.evaluate(face, u, v, points=points), strict=True):
        np.testing.assert_allclose(a, b, atol=1e-12)
    irregular = sum(len(c[0]) for c in ev._grid.classes)
    assert 0 < len(ev._grid.classes) <= irregular
    if repeated:
        assert len(ev._grid.classes) < irregular


def test_two_thread_evaluator_equals_one_thread_on_every_output():
    kw = meshes.cases()["valence 3/5/6/8"]
    mesh = Mesh(**kw)
    g = (np.arange(8) + 0.5) / 8
    uu, vv = np.meshgrid(g, g)
    face = np.repeat(np.arange(mesh.n_ptex_faces), 64)
    u, v = np.tile(uu.ravel(), mesh.n_ptex_faces), np.tile(vv.ravel(), mesh.n_ptex_faces)
    points = kw["points"] + np.random.default_rng(3).normal(0, 0.1, kw["points"].shape)
    one = mesh.evaluator(face, u, v)(points)
    two = mesh.evaluator(face, u, v, threads=2)(points)
    for a, b in zip(one, two, strict=True):
        np.testing.assert_array_equal(a, b)


def test_evaluator_rejects_points_of_another_mesh():
    mesh = Mesh(**meshes.terrain())
    ev = mesh.evaluator([0, 1], [0.5, 0.5], [0.5, 0.5])
    with pytest.raises(PaloozaError, match="points must have shape"):
        ev(np.zeros((len(mesh.points) + 1, 3)))


def test_float32_evaluator_is_within_single_precision():
    kw = meshes.terrain()
    mesh = Mesh(**kw)
    face = np.repeat(np.arange(mesh.n_ptex_faces), 16)
    g = np.linspace(0, 1, 4)
    u, v = (np.tile(a.ravel(), mesh.n_ptex_faces) for a in np.meshgrid(g, g))
    p32 = mesh.evaluator(face, u, v, dtype=np.float32)(kw["points"])[0]
    assert p32.dtype == np.float32
    np.testing.assert_allclose(p32, mesh.evaluate(face, u, v)[0], atol=1e-5)


def _edge_use(triangles):
    e = np.sort(np.concatenate([triangles[:, [0, 1]], triangles[:, [1, 2]],
                                triangles[:, [2, 0]]]), 1)
    _, counts = np.unique(e, axis=0, return_counts=True)
    return counts


@pytest.mark.parametrize("name", ["cube", "torus", "valence 3/5/6/8"])
def test_tessellation_of_closed_meshes_is_watertight(name):
    mesh = Mesh(**meshes.cases()[name])
    verts, tris, face, u, v = mesh.tessellate(3)
    assert np.all(_edge_use(tris) == 2)
    rounded = np.round(verts, 9)
    assert len(np.unique(rounded, axis=0)) == len(verts)
    np.testing.assert_allclose(verts, mesh.evaluate(face, u, v)[0])


def test_tessellation_with_holes_and_polygons_has_only_boundary_gaps():
    mesh = Mesh(**meshes.holed())
    verts, tris, *_ = mesh.tessellate(2)
    use = _edge_use(tris)
    assert set(np.unique(use)) == {1, 2}
    assert len(tris) == 2 * 16 * (mesh.n_ptex_faces - 2)
    closed = Mesh(**dict(meshes.polygons()))
    assert np.all(_edge_use(closed.tessellate(2)[1]) <= 2)


def test_bilinear_scheme_is_the_polygons_themselves():
    kw = meshes.polygons()
    mesh = Mesh(**kw, subdivision_scheme="bilinear")
    pts = kw["points"]
    # quad ptex face 10 is face 2 = [0, 1, 6, 5]
    p, du, dv = mesh.evaluate([10], [0.25], [0.5])
    want = 0.75 * 0.5 * pts[0] + 0.25 * 0.5 * pts[1] + 0.25 * 0.5 * pts[6] + 0.75 * 0.5 * pts[5]
    np.testing.assert_allclose(p[0], want, atol=1e-12)
    np.testing.assert_allclose(du[0], 0.5 * (pts[1] - pts[0]) + 0.5 * (pts[6] - pts[5]), atol=1e-12)
    # a pentagon's sub-face corner (1, 1) is its centroid
    centre = mesh.evaluate([0], [1.0], [1.0])[0][0]
    np.testing.assert_allclose(centre, pts[[4, 3, 2, 1, 0]].mean(0), atol=1e-12)
    same = Mesh(**kw, subdivision_scheme="none").evaluate([10], [0.25], [0.5])[0]
    np.testing.assert_allclose(same, p)


def test_viewer_level_patch_table_is_consistent_and_close_to_exact():
    kw = meshes.valences()
    mesh = Mesh(**kw)
    table = mesh.patch_table(4)
    assert table.cvs.shape == (len(table), 16)
    assert table.cvs.min() >= 0 and table.cvs.max() < table.stencils.shape[0]
    assert set(np.log2(table.size)) <= {0.0, -1.0, -2.0, -3.0, -4.0}
    from palooza.subdiv.evaluate import evaluate_patches, locate

    rng = np.random.default_rng(3)
    face = rng.integers(0, mesh.n_ptex_faces, 300)
    u, v = rng.uniform(0, 1, (2, 300))
    patch, s, t = locate(table, face, u, v)
    approx = evaluate_patches(table.__class__(table.stencils, table.cvs, table.face, table.origin,
                                              table.size), table.control_vertices(kw["points"]),
                              patch, s, t)[0]
    exact = mesh.evaluate(face, u, v)[0]
    diag = np.linalg.norm(np.ptp(kw["points"], axis=0))
    assert np.abs(approx - exact).max() < 1e-3 * diag


def test_boundary_none_faces_have_no_surface():
    mesh = Mesh(**meshes.terrain(5, 5), interpolate_boundary="none")
    assert mesh.hole.sum() == 25 - 9
    mesh.evaluate([12], [0.5], [0.5])
    with pytest.raises(PaloozaError, match="no limit surface"):
        mesh.evaluate([0], [0.5], [0.5])


@pytest.mark.parametrize("face, u, message", [
    (-1, 0.5, "ptex face -1 has no limit surface"),
    (10**6, 0.5, "ptex face 1000000 has no limit surface"),
    (0, 1.5, r"outside \[0, 1\]"),
    (0, np.nan, r"outside \[0, 1\]"),
])
def test_locations_off_the_surface_are_named(face, u, message):
    mesh = Mesh(**meshes.cases()["holes"])
    good = np.flatnonzero(~mesh.ptex_hole)[:3]
    with pytest.raises(PaloozaError, match=message):
        mesh.evaluator(np.r_[good, face], np.r_[0.5, 0.5, 0.5, u], np.full(4, 0.5))


def test_a_location_in_a_hole_is_named():
    mesh = Mesh(**meshes.cases()["holes"])
    hole = int(np.flatnonzero(mesh.ptex_hole)[0])
    with pytest.raises(PaloozaError, match=f"location 1: ptex face {hole} has no limit"):
        mesh.evaluate([0, hole], [0.2, 0.2], [0.7, 0.7])


@pytest.mark.parametrize("change, message", [
    (dict(face_vertex_indices=[0, 1, 2, 3, 0, 1, 4, 5, 0, 1, 6, 7]),
     "shared by more than two faces"),
    (dict(face_vertex_indices=[0, 1, 1, 3, 4, 5, 6, 7, 0, 2, 6, 4]), "uses vertex 1 more"),
    (dict(face_vertex_indices=[0, 1, 2, 3, 4, 5, 6, 9, 0, 2, 6, 4]), "out of range"),
    (dict(face_vertex_counts=[4, 4, 3]), "sum to 11"),
    (dict(crease_indices=[0, 1], crease_lengths=[3], crease_sharpnesses=[1.0]), "creaseLengths"),
    (dict(crease_indices=[0, 1, 2], crease_lengths=[3], crease_sharpnesses=[1, 2, 3]),
     "creaseSharpnesses has 3"),
    (dict(crease_indices=[0, 5], crease_lengths=[2], crease_sharpnesses=[1.0]), "not an edge"),
    (dict(corner_indices=[0, 1], corner_sharpnesses=[1.0]), "differ in length"),
    (dict(hole_indices=[7]), "holeIndices"),
    (dict(subdivision_scheme="loop"), "loop is unsupported"),
    (dict(interpolate_boundary="sideways"), "interpolateBoundary"),
])
def test_bad_input_is_a_clear_error(change, message):
    points = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                       [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
    kw = dict(points=points, face_vertex_counts=[4, 4, 4],
              face_vertex_indices=[0, 1, 2, 3, 1, 5, 6, 2, 3, 2, 6, 7])
    kw.update(change)
    with pytest.raises(PaloozaError, match=message):
        Mesh(**kw)


def test_nan_points_and_bad_locations_are_clear_errors():
    kw = meshes.cube()
    bad = kw["points"].copy()
    bad[3, 1] = np.nan
    with pytest.raises(PaloozaError, match=r"NaN or infinite coordinates \(first: 3\)"):
        Mesh(**dict(kw, points=bad))
    mesh = Mesh(**kw)
    with pytest.raises(PaloozaError, match="outside"):
        mesh.evaluate([0], [1.5], [0.5])
    with pytest.raises(PaloozaError, match="NaN"):
        mesh.evaluate([0], [0.5], [0.5], points=bad)
    flipped = kw["face_vertex_indices"].copy()
    flipped[:4] = flipped[:4][::-1]
    with pytest.raises(PaloozaError, match="orientation"):
        Mesh(**dict(kw, face_vertex_indices=flipped))


def test_from_usd_reads_topology_tags_and_animated_points(tmp_path):
    kw = meshes.creased(2.0)
    stage = Usd.Stage.CreateNew(str(tmp_path / "ground.usda"))
    prim = UsdGeom.Mesh.Define(stage, "/Ground")
    prim.CreateFaceVertexCountsAttr(list(map(int, kw["face_vertex_counts"])))
    prim.CreateFaceVertexIndicesAttr(list(map(int, kw["face_vertex_indices"])))
    points = prim.CreatePointsAttr()
    lifted = kw["points"] + [0.0, 0.0, 1.0]
    points.Set([tuple(p) for p in kw["points"]], 1.0)
    points.Set([tuple(p) for p in lifted], 2.0)
    prim.CreateCreaseIndicesAttr(list(map(int, kw["crease_indices"])))
    prim.CreateCreaseLengthsAttr(list(map(int, kw["crease_lengths"])))
    prim.CreateCreaseSharpnessesAttr(list(map(float, kw["crease_sharpnesses"])))
    prim.CreateHoleIndicesAttr([3])
    prim.CreateInterpolateBoundaryAttr(UsdGeom.Tokens.edgeOnly)
    stage.GetRootLayer().Save()

    reopened = Usd.Stage.Open(str(tmp_path / "ground.usda"))
    mesh = subdiv_mesh(reopened.GetPrimAtPath("/Ground"), 2.0)
    want = Mesh(**dict(kw, points=lifted, hole_indices=[3], interpolate_boundary="edgeOnly"))
    face, u, v = [5, 20, 30], [0.2, 0.5, 0.9], [0.7, 0.5, 0.1]
    np.testing.assert_allclose(mesh.evaluate(face, u, v)[0], want.evaluate(face, u, v)[0])
    assert mesh.hole[3] and mesh.interpolate_boundary == "edgeOnly"
    first = subdiv_mesh(reopened.GetPrimAtPath("/Ground"), 1.0)
    np.testing.assert_allclose(first.points, kw["points"])


def test_from_usd_rejects_prims_that_are_not_meshes(tmp_path):
    layer = Sdf.Layer.CreateAnonymous(".usda")
    stage = Usd.Stage.Open(layer)
    xform = UsdGeom.Xform.Define(stage, "/NotAMesh").GetPrim()
    with pytest.raises(PaloozaError, match="not a UsdGeomMesh"):
        subdiv_mesh(xform)
