"""A rigidly moving ground keeps one query structure: real USD shots, exact references.

References share no code with the placed queries: the world-space mesh (the stage's
points moved by the stage's matrix) evaluated at the reported ptex locations
(``Mesh.evaluate``), and the nearest samples of a dense tessellation of it.
"""

import numpy as np
import pytest
from pxr import Gf, Usd, UsdGeom
from scipy.spatial import cKDTree
from test_shot_contact import define_ground, hills

from palooza.subdiv.mesh import Mesh
from palooza.subdiv.queries import LimitSurface
from palooza.usd import stage as usd_stage
from palooza.usd.ground import Ground, PlacedSurface, is_similarity

FRAMES = (1.0, 4.0, 9.0)
N = 8  # grid faces per side


def moving_ground(path, scale, left_handed=False):
    """/World/Ground: a Catmull-Clark grid with static points under a keyed translate,
    rotateXYZ and scale (``scale(frame)``, a 3-vector). Returns (stage, Ground): the
    stage must outlive the Ground's prim."""
    stage = Usd.Stage.CreateNew(str(path))
    ground, _ = define_ground(stage, N, hills, left_handed)
    translate, rotate, scale_op = ground.AddTranslateOp(), ground.AddRotateXYZOp(), \
        ground.AddScaleOp()
    for f in FRAMES:
        translate.Set(Gf.Vec3d(0.3 * f, -0.2 * f, 0.1 * f), f)
        rotate.Set(Gf.Vec3f(4.0 * f, -3.0 * f, 12.0 * f), f)
        scale_op.Set(Gf.Vec3f(*map(float, scale(f))), f)
    stage.GetRootLayer().Save()
    stage = Usd.Stage.Open(str(path))
    return stage, Ground(stage, "/World/Ground")


def world_mesh(ground, frame):
    """The ground at ``frame`` as a world-space Mesh, wound as the stage winds it."""
    prim = ground.prim
    m = usd_stage.world_matrices(prim, [frame])[0]
    geom = UsdGeom.Mesh(prim)
    points = np.array(geom.GetPointsAttr().Get(frame), dtype=float)
    return Mesh(points @ m[:3, :3] + m[3, :3], geom.GetFaceVertexCountsAttr().Get(),
                geom.GetFaceVertexIndicesAttr().Get()), m


def check_against_world_mesh(ground, frame, left_handed):
    mesh, m = world_mesh(ground, frame)
    lo, hi = mesh.points.min(0), mesh.points.max(0)
    diag = np.linalg.norm(hi - lo)
    x = np.random.default_rng(int(frame)).uniform(lo - 1.0, hi + 1.0, size=(400, 3))
    hit = ground.closest_point(np.full(len(x), frame), x)
    P, du, dv = mesh.evaluate(hit.face, hit.u, hit.v)
    np.testing.assert_allclose(hit.point, P, rtol=0, atol=1e-9 * diag)
    np.testing.assert_allclose(hit.distance, np.linalg.norm(x - P, axis=1), rtol=1e-12,
                               atol=1e-12 * diag)
    dense = mesh.tessellate(5)[0]
    sampled = cKDTree(dense).query(x)[0]
    assert np.all(sampled >= hit.distance - 1e-9 * diag)  # no sample is closer
    assert np.all(sampled <= hit.distance + 0.02 * diag)
    # Unit normals along the world mesh's du x dv, facing the ground's front: reversed
    # for leftHanded and for a mirroring transform.
    cross = np.cross(du, dv)
    cross /= np.linalg.norm(cross, axis=1)[:, None]
    np.testing.assert_allclose(np.linalg.norm(hit.normal, axis=1), 1.0, atol=1e-12)
    front = (-1.0 if left_handed else 1.0) * np.sign(np.linalg.det(m[:3, :3]))
    np.testing.assert_allclose(np.einsum("ij,ij->i", hit.normal, cross), front, atol=1e-9)


@pytest.mark.parametrize(("scale", "left_handed"), [
    (lambda f: np.full(3, 1.0 + 0.1 * f), False),  # growing uniform scale
    (lambda f: np.full(3, -1.5), True),  # a mirror, on a leftHanded mesh
])
def test_a_ground_moved_by_similarities_is_built_once_and_queried_in_place(
        tmp_path, scale, left_handed):
    _stage, ground = moving_ground(tmp_path / "shot.usda", scale, left_handed)
    surfaces = [ground.surface(f)[0] for f in FRAMES]
    assert all(isinstance(s, PlacedSurface) for s in surfaces)
    assert all(s.surface is surfaces[0].surface for s in surfaces)
    for f in FRAMES:
        check_against_world_mesh(ground, f, left_handed)


def test_an_unevenly_scaled_ground_is_rebuilt_in_world_space(tmp_path):
    _stage, ground = moving_ground(tmp_path / "shot.usda", lambda f: (1.0, 1.0 + 0.2 * f, 0.7))
    assert all(isinstance(ground.surface(f)[0], LimitSurface) for f in FRAMES)
    for f in FRAMES:
        check_against_world_mesh(ground, f, False)


def test_similarity_means_rotation_or_mirror_times_uniform_scale():
    c, s = np.cos(0.3), np.sin(0.3)
    rotation = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    assert is_similarity(2.5 * rotation)
    assert is_similarity(-0.5 * rotation)
    assert not is_similarity(np.diag([1.0, 1.0 + 1e-6, 1.0]) @ rotation)
    assert not is_similarity(np.array([[1.0, 0.1, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]]))
    assert not is_similarity(np.zeros((3, 3)))
