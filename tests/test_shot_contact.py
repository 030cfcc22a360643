"""Ground contact on real USD shots: ``palooza contact``, ``float-report``, ``roll --ground``.

References are independent of the queries under test: distances to a dense
tessellation of the limit surface (``Mesh.tessellate``), and the vertex limit mask.
"""

import numpy as np
import pytest
from conftest import error_line, run_cli
from pxr import Gf, Usd, UsdGeom
from scipy.spatial import cKDTree

from palooza import PaloozaError
from palooza.geometry import quaternion as quat
from palooza.rolling import roll
from palooza.shot.contact import contact_shot
from palooza.shot.float_report import float_report
from palooza.subdiv.mesh import Mesh
from palooza.usd import stage as usd_stage
from palooza.usd.mesh import subdiv_mesh
from palooza.usd.stage import world_rotations

FRAMES = range(1, 21)


def grid(n, height):
    x, y = np.meshgrid(np.arange(n + 1.0), np.arange(n + 1.0))
    points = np.stack((x.ravel(), y.ravel(), height(x, y).ravel()), axis=1)
    i, j = np.meshgrid(np.arange(n), np.arange(n))
    v0 = (j * (n + 1) + i).ravel()
    quads = np.stack((v0, v0 + 1, v0 + n + 2, v0 + n + 1), axis=1)
    return points, quads


def hills(x, y):
    return 0.8 * np.sin(0.6 * x) * np.cos(0.5 * y)


def define_ground(stage, n, height, left_handed=False):
    """/World/Ground in a Z-up ``stage``: an n x n Catmull-Clark grid of ``height``, its
    faces wound the other way and said so with ``orientation`` when ``left_handed`` (the
    same surface, the same front). Returns (UsdGeom.Mesh, its points)."""
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z)
    UsdGeom.Xform.Define(stage, "/World")
    ground = UsdGeom.Mesh.Define(stage, "/World/Ground")
    points, quads = grid(n, height)
    if left_handed:
        quads = quads[:, ::-1]
        ground.CreateOrientationAttr(UsdGeom.Tokens.leftHanded)
    ground.CreatePointsAttr([Gf.Vec3f(*map(float, p)) for p in points])
    ground.CreateFaceVertexCountsAttr([4] * len(quads))
    ground.CreateFaceVertexIndicesAttr([int(i) for i in quads.ravel()])
    ground.CreateSubdivisionSchemeAttr("catmullClark")
    return ground, points


def write_shot(path, height=hills, ball=None, feet=None, n=12, rise=0.0, left_handed=False):
    """Z-up shot: /World/Ground (a moved, turned Catmull-Clark grid, its points rising
    by ``rise`` per frame if non-zero), a ball keyed at ``ball`` (N, 3) world centres
    and feet keyed at ``feet`` {name: (N, 3)}. ``left_handed`` winds the faces the
    other way and says so with ``orientation``: the same surface, the same front."""
    stage = Usd.Stage.CreateNew(str(path))
    ground, points = define_ground(stage, n, height, left_handed)
    for f in FRAMES if rise else ():
        ground.GetPointsAttr().Set([Gf.Vec3f(*map(float, p + [0, 0, rise * f]))
                                    for p in points], f)
    ground.AddTranslateOp().Set(Gf.Vec3d(-0.5, 0.3, -0.2))
    ground.AddRotateZOp().Set(10.0)
    if ball is not None:
        sphere = UsdGeom.Sphere.Define(stage, "/World/Ball")
        sphere.CreateRadiusAttr(0.5)
        op = sphere.AddTranslateOp()
        for f, p in zip(FRAMES, ball, strict=True):
            op.Set(Gf.Vec3d(*map(float, p)), Usd.TimeCode(f))
    for name, track in (feet or {}).items():
        foot = UsdGeom.Xform.Define(stage, f"/World/{name}")
        op = foot.AddTranslateOp()
        foot.AddRotateXOp().Set(20.0)
        for f, p in zip(FRAMES, track, strict=True):
            op.Set(Gf.Vec3d(*map(float, p)), Usd.TimeCode(f))
    stage.GetRootLayer().Save()
    return path


def world_ground(path, frame=1.0):
    """The ground as a Mesh in world space, read straight from the shot."""
    stage = Usd.Stage.Open(str(path))
    prim = stage.GetPrimAtPath("/World/Ground")
    m = usd_stage.world_matrices(prim, [frame])[0]
    mesh = subdiv_mesh(prim, frame)
    world = mesh.points @ m[:3, :3] + m[3, :3]
    points, quads = grid(12, hills)
    return Mesh(world, [4] * len(quads), quads.ravel())


def stand_in_height(x, y):
    """World height of the ground's control polygons (bilinear) under (x, y): the
    ground's transform (translate, then rotateZ 10) inverted by hand."""
    c, s = np.cos(np.radians(10.0)), np.sin(np.radians(10.0))
    lx, ly = x + 0.5, y - 0.3
    gx, gy = c * lx + s * ly, -s * lx + c * ly
    i, j = np.floor(gx).astype(int), np.floor(gy).astype(int)
    fx, fy = gx - i, gy - j
    z = hills(np.arange(13.0)[None, :], np.arange(13.0)[:, None])
    h = ((1 - fx) * (1 - fy) * z[j, i] + fx * (1 - fy) * z[j, i + 1]
         + (1 - fx) * fy * z[j + 1, i] + fx * fy * z[j + 1, i + 1])
    return h - 0.2


def path_over_ground():
    t = np.linspace(0.0, 1.0, len(FRAMES))
    x, y = 2.5 + 6.0 * t, 3.0 + 4.0 * t
    return np.stack((x, y, stand_in_height(x, y) + 0.5), axis=1)


@pytest.fixture
def contact_case(tmp_path):
    shot = tmp_path / "shot.usda"
    ball = path_over_ground()
    t = np.linspace(0.0, 1.0, len(FRAMES))
    fx, fy = 4.0 + 3.0 * t, 6.0 - 2.0 * t
    planted = np.stack((fx, fy, stand_in_height(fx, fy)), axis=1)
    lifted = planted.copy()
    lifted[5:10, 2] += 1.0  # a step: five frames well off the ground
    write_shot(shot, ball=ball, feet={"FootL": planted, "FootR": lifted})
    return shot, ball, planted, lifted


def test_contact_puts_the_ball_exactly_a_radius_from_the_limit_surface(tmp_path, contact_case):
    shot, ball, _, _ = contact_case
    before = shot.read_bytes()
    out = tmp_path / "contact.usda"
    result = run_cli("contact", shot, "--ground", "/World/Ground", "--ball", "/World/Ball",
                     "--feet", "/World/FootL,/World/FootR", "-o", out)
    assert result.returncode == 0, result.stderr
    assert shot.read_bytes() == before
    assert "largest float" in result.stdout
    result_stage = Usd.Stage.Open(str(out))
    placed = usd_stage.world_positions(result_stage.GetPrimAtPath("/World/Ball"),
                                       np.array(FRAMES, dtype=float))
    mesh = world_ground(shot)
    dense = mesh.tessellate(6)[0]
    exact = mesh.closest_point(placed).distance
    np.testing.assert_allclose(exact, 0.5, atol=1e-9)
    sampled = cKDTree(dense).query(placed)[0]
    np.testing.assert_allclose(sampled, 0.5, atol=2e-3)  # tessellation (1/64 face) error
    # The ball moved along the ground's normal only, by its float.
    before_gap = cKDTree(dense).query(ball)[0] - 0.5
    np.testing.assert_allclose(np.linalg.norm(placed - ball, axis=1), np.abs(before_gap),
                               atol=5e-3)


def test_contact_reports_the_float_it_corrected(contact_case, tmp_path):
    shot, ball, _, _ = contact_case
    corrections = contact_shot(shot, "/World/Ground", tmp_path / "c.usda",
                               ball_path="/World/Ball")
    (ball_fix,) = corrections
    dense = world_ground(shot).tessellate(6)[0]
    gap = cKDTree(dense).query(ball)[0] - 0.5
    np.testing.assert_allclose(ball_fix.gap, gap, atol=2e-3)
    # This path both floats (over hills) and sinks (in hollows): both are reported.
    assert gap.max() > 0 > gap.min()
    value, frame = ball_fix.largest_float
    assert value == ball_fix.gap.max() and frame == FRAMES[int(np.argmax(ball_fix.gap))]
    value, frame = ball_fix.largest_sink
    assert value == ball_fix.gap.min() and frame == FRAMES[int(np.argmin(ball_fix.gap))]
    assert np.all(ball_fix.moved)


def test_contact_plants_feet_on_the_limit_surface_and_leaves_steps_in_the_air(
        tmp_path, contact_case):
    shot, _, planted, lifted = contact_case
    out = tmp_path / "feet.usda"
    corrections = contact_shot(shot, "/World/Ground", out, feet=["/World/FootL", "/World/FootR"])
    result = Usd.Stage.Open(str(out))
    frames = np.array(FRAMES, dtype=float)
    mesh = world_ground(shot)
    left = usd_stage.world_matrices(result.GetPrimAtPath("/World/FootL"), frames)
    right = usd_stage.world_matrices(result.GetPrimAtPath("/World/FootR"), frames)
    assert np.max(mesh.closest_point(left[:, 3, :3]).distance) < 1e-6
    air = np.zeros(len(frames), dtype=bool)
    air[5:10] = True
    assert np.max(mesh.closest_point(right[~air, 3, :3]).distance) < 1e-6
    np.testing.assert_allclose(right[air, 3, :3], lifted[air], atol=1e-9)
    assert not corrections[1].moved[air].any() and corrections[1].moved[~air].all()
    # The feet keep their rotation (rotateX 20 degrees).
    source = Usd.Stage.Open(str(shot))
    original = usd_stage.world_matrices(source.GetPrimAtPath("/World/FootL"), frames)
    np.testing.assert_allclose(left[:, :3, :3], original[:, :3, :3], atol=1e-6)


def test_contact_follows_an_animated_ground_frame_by_frame(tmp_path):
    shot = write_shot(tmp_path / "rising.usda", ball=path_over_ground(), rise=0.05)
    out = tmp_path / "contact.usda"
    (ball,) = contact_shot(shot, "/World/Ground", out, ball_path="/World/Ball")
    result = Usd.Stage.Open(str(out))
    frames = np.array(FRAMES, dtype=float)
    placed = usd_stage.world_positions(result.GetPrimAtPath("/World/Ball"), frames)
    for i, f in enumerate(frames):
        mesh = world_ground(shot, f)
        assert mesh.closest_point(placed[i:i + 1]).distance[0] == pytest.approx(0.5, abs=1e-9)
    # The ground rises under a ball keyed over its first frame: it sinks more and more.
    assert np.all(np.diff(ball.gap) < 0)


def test_a_left_handed_ground_has_the_same_front(tmp_path):
    ball = path_over_ground()
    placed = []
    for left in (False, True):
        shot = write_shot(tmp_path / f"ground{left}.usda", ball=ball, left_handed=left)
        out = tmp_path / f"contact{left}.usda"
        contact_shot(shot, "/World/Ground", out, ball_path="/World/Ball")
        result = Usd.Stage.Open(str(out))
        placed.append(usd_stage.world_positions(result.GetPrimAtPath("/World/Ball"),
                                                np.array(FRAMES, dtype=float)))
    # Reversed winding re-orders the ptex faces but not the surface or its front.
    np.testing.assert_allclose(placed[0], placed[1], atol=1e-9)
    assert np.all(placed[0][:, 2] > ball[:, 2] - 0.1)  # still on top, not below


def test_float_report_of_a_raised_vertex_is_five_ninths_of_its_height(tmp_path):
    h = float(np.float32(0.3))  # as USD stores the points (float3)

    def bump(x, y):
        return np.where((x == 4) & (y == 4), h, 0.0)

    shot = write_shot(tmp_path / "bump.usda", height=bump, n=8)
    png = tmp_path / "map" / "height.png"
    result = run_cli("float-report", shot, "--ground", "/World/Ground", "--png", png)
    assert result.returncode == 0, result.stderr
    report = float_report(shot, "/World/Ground")
    # Catmull-Clark's vertex limit mask (16 centre, 4 per edge neighbour, 1 per diagonal,
    # over 36) puts the raised vertex's limit at 4h/9: the stand-in is 5h/9 above it.
    assert report.heights[report.highest] == pytest.approx(5 * h / 9, rel=1e-9)
    source = Usd.Stage.Open(str(shot))
    m = usd_stage.world_matrices(source.GetPrimAtPath("/World/Ground"), [1.0])[0]
    np.testing.assert_allclose(report.points[report.highest],
                               np.array([4.0, 4.0, h]) @ m[:3, :3] + m[3, :3], atol=1e-12)
    # Its edge neighbours' limit is lifted to h/9, so the stand-in dips below there,
    # and far from the bump the flat stand-in is its own limit surface.
    assert report.heights[report.lowest] < -0.5 * h / 9
    far = np.linalg.norm(report.points[:, :2] - report.points[report.highest, :2], axis=1) > 3
    assert np.max(np.abs(report.heights[far])) < 1e-9
    assert "max" in result.stdout and f"{5 * h / 9:.6g}" in result.stdout
    import matplotlib.image

    assert matplotlib.image.imread(str(png)).ndim == 3


def test_roll_on_the_ground_uses_limit_normals_and_no_rolling_in_the_air(tmp_path):
    slope = 0.25

    def plane(x, y):
        return slope * x

    shot = tmp_path / "plane.usda"
    t = np.linspace(0.0, 1.0, len(FRAMES))
    # Centres a radius above the tilted plane (the limit of a planar grid is the plane),
    # with a jump over frames 8-12.
    c, s = np.cos(np.radians(10.0)), np.sin(np.radians(10.0))
    normal = np.array([-slope * c, -slope * s, 1.0]) / np.sqrt(1 + slope**2)
    x, y = 3.0 + 5.0 * t, 4.0 + 2.0 * t
    base = np.stack((x, y, np.zeros_like(x)), axis=1)
    gx = c * (x + 0.5) + s * (y - 0.3)
    base[:, 2] = slope * gx - 0.2
    ball = base + 0.5 * normal
    ball[7:12, 2] += 1.0
    write_shot(shot, height=plane, ball=ball)
    out = tmp_path / "rolled.usda"
    result = run_cli("roll", shot, "--ball", "/World/Ball", "--ground", "/World/Ground",
                     "-o", out)
    assert result.returncode == 0, result.stderr
    frames = np.array(FRAMES, dtype=float)
    result_stage = Usd.Stage.Open(str(out))
    rolled = world_rotations(usd_stage.world_matrices(
        result_stage.GetPrimAtPath("/World/Ball"), frames))
    contact = np.ones(len(frames), dtype=bool)
    contact[7:12] = False
    expected = roll(ball, 0.5, normals=normal, contact=contact)
    error = quat.angle(quat.multiply(rolled, quat.conjugate(expected)))
    assert error.max() < 1e-5
    up_only = roll(ball, 0.5, normals=[0, 0, 1], contact=contact)
    assert quat.angle(quat.multiply(rolled[-1], quat.conjugate(up_only[-1]))) > 1e-3


@pytest.mark.parametrize("args, message", [
    (["--ground", "/World/Nope", "--ball", "/World/Ball"], "no prim at /World/Nope"),
    (["--ground", "/World/Ball", "--ball", "/World/Ball"], "not a UsdGeom.Mesh"),
    (["--ground", "/World/Ground"], "nothing to place"),
    (["--ground", "/World/Ground", "--ball", "/World/Ball", "--tolerance", "nan"],
     "tolerance"),
])
def test_contact_bad_input_is_a_one_line_error_and_writes_nothing(tmp_path, contact_case,
                                                                 args, message):
    shot = contact_case[0]
    out = tmp_path / "out.usda"
    result = run_cli("contact", shot, *args, "-o", out)
    assert result.returncode == 2
    assert message in error_line(result.stderr)
    assert not out.exists() and not list(tmp_path.glob(".out.*"))


def test_nan_ground_points_are_rejected_and_nothing_is_written(tmp_path):
    shot = write_shot(tmp_path / "nan.usda", ball=np.tile([3.0, 3.0, 1.0], (len(FRAMES), 1)))
    stage = Usd.Stage.Open(str(shot))
    points = UsdGeom.Mesh(stage.GetPrimAtPath("/World/Ground")).GetPointsAttr()
    values = list(points.Get())
    values[7] = Gf.Vec3f(float("nan"), 0.0, 0.0)
    points.Set(values)
    stage.GetRootLayer().Save()
    for command in (["contact", shot, "--ground", "/World/Ground", "--ball", "/World/Ball"],
                    ["roll", shot, "--ground", "/World/Ground", "--ball", "/World/Ball"]):
        out = tmp_path / "out.usda"
        result = run_cli(*command, "-o", out)
        assert result.returncode == 2 and "non-finite" in result.stderr
        assert not out.exists()
    with pytest.raises(PaloozaError, match="non-finite"):
        float_report(shot, "/World/Ground")
