"""What the viewer is sent: stitching tables, per-patch bounds that really bound their
patches, and contact gaps measured on the limit surface."""

import numpy as np
import pytest
from scipy.spatial import cKDTree
from viewer_support import (
    SHOT_PRIMS,
    grid_mesh,
    quad_split,
    rolling_hills,
    terrain_with_triangles,
    triangulated,
    write_shot,
)

from palooza.apps.viewer.scene import drawing_table, export_scene
from palooza.apps.viewer.stitching import edge_tables
from palooza.errors import PaloozaError
from palooza.subdiv.basis import patch_weights
from palooza.subdiv.bounds import (
    bounding_spheres,
    curvature_bounds,
    normal_cones,
    patch_controls,
)
from palooza.subdiv.mesh import Mesh

TERRAINS = {
    "quads-with-extraordinary-vertices": lambda: quad_split(*terrain_with_triangles(8)),
    "triangles": lambda: triangulated(*grid_mesh(3, height=rolling_hills)),
}


@pytest.fixture(scope="module", params=sorted(TERRAINS))
def terrain(request):
    points, counts, indices = TERRAINS[request.param]()
    mesh = Mesh(points, counts, indices)
    return mesh, drawing_table(mesh), counts, indices


def sample_patches(table, cv, k):
    """Positions and unnormalised normals of the drawn patches on a k x k grid in (s, t)."""
    g = np.linspace(0, 1, k)
    s, t = (a.reshape(-1) for a in np.meshgrid(g, g))
    w, ws, wt = patch_weights(s, t)
    ctrl = cv[table.cvs]
    p = np.einsum("sk,pkc->psc", w, ctrl)
    n = np.cross(np.einsum("sk,pkc->psc", ws, ctrl), np.einsum("sk,pkc->psc", wt, ctrl))
    return p, n, s, t


def test_drawn_patches_are_within_1e4_of_the_diagonal_of_the_exact_limit(terrain):
    mesh, table, _, _ = terrain
    p, _, s, t = sample_patches(table, table.control_vertices(mesh.points), 5)
    u = table.origin[:, None, 0] + table.size[:, None] * s
    v = table.origin[:, None, 1] + table.size[:, None] * t
    exact = mesh.evaluate(np.repeat(table.face, len(s)), u.reshape(-1), v.reshape(-1))[0]
    diagonal = np.linalg.norm(np.ptp(mesh.points, axis=0))
    assert np.linalg.norm(p.reshape(-1, 3) - exact, axis=1).max() < 1e-4 * diagonal
    assert len(np.unique(table.size)) > 1, "the terrain should need isolation"


def test_stitching_keys_join_patch_edges_that_meet_on_the_surface(terrain):
    mesh, table, counts, indices = terrain
    key, shift, n_keys = edge_tables(table, counts, indices)
    assert key.min() == 0 and key.max() == n_keys - 1
    assert len(np.unique(shift)) > 1, "the terrain should have T-junctions or n-gon half edges"
    # Sample each patch edge on a key at the lattice of its finest patch edge: the edges
    # from the key's two polygons must give the same points (end caps, which only
    # approximate the limit, within twice the drawing tolerance).
    polygon = np.searchsorted(mesh.ptex_start, table.face, side="right") - 1
    cv = table.control_vertices(mesh.points)
    tolerance = 2e-4 * np.linalg.norm(np.ptp(mesh.points, axis=0))
    ends = np.array([[0, 0], [1, 0], [1, 1], [0, 1], [0, 0]], dtype=float)
    pairs = 0
    for k in range(n_keys):
        patches, sides = np.nonzero(key == k)
        if len(np.unique(polygon[patches])) < 2:
            continue
        finest = shift[patches, sides].max()
        clouds = {}
        for p, e in zip(patches, sides, strict=True):
            x = np.linspace(0, 1, 2 ** (finest - shift[p, e]) + 1)[:, None]
            st = ends[e] + x * (ends[e + 1] - ends[e])
            clouds.setdefault(polygon[p], []).append(
                patch_weights(st[:, 0], st[:, 1])[0] @ cv[table.cvs[p]]
            )
        assert len(clouds) == 2, f"key {k} joins {len(clouds)} polygons"
        a, b = (np.concatenate(c) for c in clouds.values())
        assert cKDTree(a).query(b)[0].max() < tolerance and cKDTree(b).query(a)[0].max() < tolerance
        pairs += 1
    assert pairs >= interior_edge_count(counts, indices)


def interior_edge_count(counts, indices):
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    edges = [
        tuple(sorted((indices[s + k], indices[s + (k + 1) % c])))
        for s, c in zip(start, counts, strict=True)
        for k in range(c)
    ]
    return int((np.unique(np.array(edges), axis=0, return_counts=True)[1] == 2).sum())


def test_bounding_spheres_and_normal_cones_hold_their_patches(terrain):
    mesh, table, _, _ = terrain
    cv = table.control_vertices(mesh.points)
    ctrl = patch_controls(table.cvs, cv)
    spheres, cones = bounding_spheres(ctrl), normal_cones(ctrl)
    p, n, _, _ = sample_patches(table, cv, 9)
    assert (np.linalg.norm(p - spheres[:, None, :3], axis=-1) <= spheres[:, None, 3] + 1e-9).all()
    unit = n / np.linalg.norm(n, axis=-1, keepdims=True)
    angle = np.arccos(np.clip(np.einsum("psc,pc->ps", unit, cones[:, :3]), -1, 1))
    assert (angle <= cones[:, None, 3] + 1e-9).all()
    assert np.median(cones[:, 3]) < np.radians(45), "cones of a gentle terrain should be narrow"
    flipped = normal_cones(ctrl, normal_sign=-1.0)
    np.testing.assert_allclose(flipped[:, :3], -cones[:, :3])


def test_curvature_bound_bounds_the_error_of_an_n_grid(terrain):
    mesh, table, _, _ = terrain
    ctrl = patch_controls(table.cvs, table.control_vertices(mesh.points))
    bound = curvature_bounds(ctrl)
    for n in (1, 2, 5):
        # Points inside the triangles (a, b, d) and (a, d, c) of every grid cell, where
        # the drawn surface is the linear interpolation of the cell's corners.
        i, j = (a.reshape(-1) for a in np.meshgrid(np.arange(n), np.arange(n)))
        bary = np.array([[1 / 3, 2 / 3], [2 / 3, 1 / 3], [0.5, 0.5], [0.25, 0.5]])
        fs, ft = bary[None, :, 0], bary[None, :, 1]
        s = ((i[:, None] + fs) / n).reshape(-1)
        t = ((j[:, None] + ft) / n).reshape(-1)
        corners = [
            (i[:, None] + di + 0 * fs, j[:, None] + dj + 0 * ft)
            for di, dj in ((0, 0), (1, 0), (0, 1), (1, 1))
        ]
        wc = [patch_weights((ci / n).reshape(-1), (cj / n).reshape(-1))[0] for ci, cj in corners]
        flat = ctrl.reshape(len(ctrl), 16, 3)
        pa, pb, pc, pd = (np.einsum("sk,pkc->psc", w, flat) for w in wc)
        upper = (fs >= ft).repeat(len(i), 0).reshape(-1)[None, :, None]
        fsr, ftr = (
            fs.repeat(len(i), 0).reshape(-1)[None, :, None],
            ft.repeat(len(i), 0).reshape(-1)[None, :, None],
        )
        linear = np.where(
            upper, pa + fsr * (pb - pa) + ftr * (pd - pb), pa + ftr * (pc - pa) + fsr * (pd - pc)
        )
        exact = np.einsum("sk,pkc->psc", patch_weights(s, t)[0], flat)
        error = np.linalg.norm(exact - linear, axis=-1).max(axis=1)
        assert (error <= bound / (8 * n**2) + 1e-12).all()
        assert (error > 0.05 * bound / (8 * n**2)).any(), "the bound should not be loose everywhere"


def test_ball_gap_is_its_height_above_the_limit_surface(tmp_path):
    points, counts, indices = grid_mesh(12, height=rolling_hills)
    mesh = Mesh(points, counts, indices)
    face, u, v = np.array([40, 41, 77]), np.array([0.3, 0.8, 0.5]), np.array([0.6, 0.1, 0.5])
    p, du, dv = mesh.evaluate(face, u, v)
    normal = np.cross(du, dv)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    radius, heights = 0.5, np.array([0.25, 0.0, -0.1])
    centres = p + (radius + heights)[:, None] * normal
    shot = write_shot(
        tmp_path / "ball.usda", points, counts, indices, ball=(radius, centres), frames=(1, 3)
    )
    pkg = export_scene(shot, **SHOT_PRIMS)
    gap = np.frombuffer(
        pkg.files()["scene.bin"],
        dtype="<f4",
        count=3,
        offset=pkg.meta["arrays"]["contact.0.gap"]["offset"],
    )
    np.testing.assert_allclose(gap, heights, atol=1e-5)


def test_animated_ground_sends_control_vertices_per_frame_and_one_topology(tmp_path):
    points, counts, indices = grid_mesh(6, height=rolling_hills)

    def wave(frame):
        return points + np.array([0.0, 0.1 * frame, 0.0])

    shot = write_shot(
        tmp_path / "wave.usda", points, counts, indices, frames=(1, 4), animate_ground=wave
    )
    pkg = export_scene(shot, **SHOT_PRIMS)
    arrays = pkg.meta["arrays"]
    assert pkg.meta["ground"]["animated"] is True
    assert arrays["ground.cvFrames"]["shape"][0] == 4
    assert arrays["ground.bounds"]["shape"][0] == 4
    assert len(arrays["ground.cvIndex"]["shape"]) == 2
    data = pkg.files()["scene.bin"]
    spec = arrays["ground.cvFrames"]
    cv = np.frombuffer(data, "<f4", int(np.prod(spec["shape"])), spec["offset"]).reshape(
        spec["shape"]
    )
    np.testing.assert_allclose(cv[3, :, 1] - cv[0, :, 1], 0.3, atol=1e-5)


def test_export_refuses_a_ground_that_is_not_a_mesh(tmp_path):
    points, counts, indices = grid_mesh(4)
    shot = write_shot(tmp_path / "s.usda", points, counts, indices)
    with pytest.raises(PaloozaError, match="not a UsdGeom.Mesh|no prim"):
        export_scene(shot, ground="/World")
    with pytest.raises(PaloozaError, match="no prim"):
        export_scene(shot, ground="/World/Nothing")
