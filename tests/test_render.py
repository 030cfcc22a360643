"""``palooza render``: contact sheets drawn in software, checked on their pixels: the ball
moves and turns from frame to frame, the feet show their gap, the camera is the shot's."""

import numpy as np
import pytest
from conftest import run_cli
from matplotlib.image import imread
from pxr import Gf, Usd, UsdGeom
from viewer_support import grid_mesh, write_shot

from palooza.errors import PaloozaError
from palooza.geometry.raster import look_at, project, rasterize
from palooza.shot.render import gap_colors, render_stage
from palooza.usd.frames import FrameRange

RADIUS = 1.0
# Rolling a twelfth of a turn per frame: sampled every 2 frames, the six gores turn by
# half a gore, so each picture of the ball differs from the one before.
STEP = RADIUS * 2 * np.pi / 12
FRAMES = (1, 13)


def add_camera(path, eye, target):
    stage = Usd.Stage.Open(str(path))
    camera = UsdGeom.Camera.Define(stage, "/World/Cam")
    camera.CreateFocalLengthAttr(30.0)
    camera.CreateHorizontalApertureAttr(36.0)
    camera.CreateVerticalApertureAttr(27.0)
    camera.AddTransformOp().Set(Gf.Matrix4d(look_at(eye, target, (0, 1, 0)).tolist()))
    stage.GetRootLayer().Save()


@pytest.fixture(scope="module")
def rolling_shot(tmp_path_factory):
    """A ball rolling along +x over a flat ground, seen from the front (+z), before and
    after ``palooza roll``."""
    tmp = tmp_path_factory.mktemp("render")
    n = FRAMES[1] - FRAMES[0] + 1
    centres = np.stack([-6 + STEP * np.arange(n), np.full(n, RADIUS), np.zeros(n)], axis=1)
    shot = write_shot(tmp / "shot.usda", *grid_mesh(8, size=24.0), ball=(RADIUS, centres),
                      frames=FRAMES)
    add_camera(shot, eye=(0.0, 2.0, 16.0), target=(0.0, 1.0, 0.0))
    rolled = tmp / "rolled.usda"
    assert run_cli("roll", shot, "--ball", "/World/Ball", "-o", rolled).returncode == 0
    return shot, rolled


def ball_crops(images, size=40):
    """Per frame: the ball's centre in pixels (of its red markings) and a crop around it."""
    out = []
    for image in images.astype(float) / 255:
        red = (image[..., 0] > 0.45) & (image[..., 1] < 0.25) & (image[..., 2] < 0.25)
        ys, xs = np.nonzero(red)
        assert len(xs) > 50
        centre = np.array([xs.mean(), ys.mean()])
        cy, cx = np.round(centre[::-1]).astype(int)
        out.append((centre, red[cy - size:cy + size, cx - size:cx + size]))
    return out


def test_the_sheet_shows_the_ball_in_new_places_and_orientations(rolling_shot, tmp_path):
    _, rolled = rolling_shot
    frames = tmp_path / "frames"
    out = tmp_path / "sheet.png"
    result = run_cli("render", rolled, "--frames", "1-13x2", "--frame-dir", frames, "-o", out)
    assert result.returncode == 0, result.stderr
    assert "drew 7 frames (1-13) through /World/Cam" in result.stdout
    sheet = imread(out)
    assert sheet.shape[1] >= 4 * 400
    images = np.stack([(imread(p)[..., :3] * 255).astype(np.uint8)
                       for p in sorted(frames.glob("rolled.*.png"))])
    assert len(images) == 7
    crops = ball_crops(images)
    xs = np.array([c[0][0] for c in crops])
    assert (np.diff(xs) > 10).all()   # the ball travels to the right across the picture
    for (_, a), (_, b) in zip(crops, crops[1:], strict=False):
        assert (a ^ b).mean() > 0.05   # and its markings turn


def test_without_rolling_the_markings_keep_their_look(rolling_shot):
    # The control for the test above: the same path unrolled gives the same picture of
    # the ball on every frame, so the change there is the ball's rotation.
    shot, _ = rolling_shot
    stage = Usd.Stage.Open(str(shot))
    pictures = render_stage(stage, np.arange(1.0, 14.0, 2.0), "/World/Ground", "/World/Ball")
    crops = ball_crops(pictures.images)
    for (_, a), (_, b) in zip(crops, crops[1:], strict=False):
        assert (a ^ b).mean() < 0.02
    assert pictures.camera == "/World/Cam"


def test_feet_are_coloured_by_their_gap_to_the_limit_surface(tmp_path):
    shot = write_shot(tmp_path / "shot.usda", *grid_mesh(6, size=12.0), frames=(1, 1))
    stage = Usd.Stage.Open(str(shot))
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)   # the gap is red from 5 cm
    UsdGeom.Xform.Define(stage, "/World/Rhino")
    for name, lift in (("LeftFoot", 0.0), ("RightFoot", 0.5)):
        foot = UsdGeom.Cube.Define(stage, f"/World/Rhino/{name}")
        foot.CreateSizeAttr(1.0)
        foot.AddTranslateOp().Set(Gf.Vec3d(-1.5 if lift == 0 else 1.5, 0.5 + lift, 0.0))
    stage.GetRootLayer().Save()
    add_camera(shot, eye=(0.0, 3.0, 8.0), target=(0.0, 0.5, 0.0))
    pictures = render_stage(Usd.Stage.Open(str(shot)), [1.0], "/World/Ground",
                            character="/World/Rhino")
    np.testing.assert_allclose(pictures.gaps["LeftFoot"], [0.0], atol=1e-6)
    np.testing.assert_allclose(pictures.gaps["RightFoot"], [0.5], atol=1e-6)
    image = pictures.images[0].astype(float) / 255
    half = image.shape[1] // 2
    green = (image[..., 1] > image[..., 0] + 0.3) & (image[..., 1] > image[..., 2] + 0.3)
    red = (image[..., 0] > image[..., 1] + 0.3) & (image[..., 0] > image[..., 2] + 0.3)
    assert green[:, :half].sum() > 200 and green[:, half:].sum() == 0
    assert red[:, half:].sum() > 200 and red[:, :half].sum() == 0


def test_gap_colours_run_from_green_touching_to_red_at_full_scale():
    c = gap_colors([0.0, 0.05, -0.05, 0.2], 0.05)
    assert c[0, 1] > 0.7 and c[0, 0] < 0.2
    np.testing.assert_allclose(c[1], c[2])
    np.testing.assert_allclose(c[1], c[3])
    assert c[1, 0] > 0.85 and c[1, 1] < 0.15


def test_without_a_camera_the_framing_camera_keeps_the_ball_in_every_picture(tmp_path):
    n = 9
    centres = np.stack([np.linspace(-5, 5, n), np.full(n, RADIUS), np.linspace(2, -2, n)], 1)
    shot = write_shot(tmp_path / "shot.usda", *grid_mesh(8, size=24.0), ball=(RADIUS, centres),
                      frames=(1, n))
    pictures = render_stage(Usd.Stage.Open(str(shot)), np.arange(1.0, n + 1), "/World/Ground",
                            "/World/Ball")
    assert pictures.camera is None
    xs = [c[0][0] for c in ball_crops(pictures.images, size=5)]
    assert xs[0] < pictures.images.shape[2] / 3 and xs[-1] > 2 * pictures.images.shape[2] / 3


def test_the_rasteriser_keeps_the_nearest_triangle_and_leaves_the_rest_empty():
    points = np.array([[-1, -1, -5], [1, -1, -5], [0, 1, -5],
                       [-1, -1, -3], [0, 1, -3], [1, -1, -3]], dtype=float)
    xy, depth = project(points, np.eye(4), np.tan(np.radians(30)), 64, 48)
    ids, inv = rasterize(xy, depth, [[0, 1, 2], [3, 4, 5]], 64, 48)
    assert ids[24, 32] == 1 and inv[24, 32] == pytest.approx(1 / 3)
    assert ids[0, 0] == -1 and inv[0, 0] == 0
    assert (ids == 0).sum() == 0   # the far triangle is hidden: the near one is larger


@pytest.mark.parametrize("text, frames", [("5", [5]), ("1-4", [1, 2, 3, 4]),
                                          ("1001-1017x8", [1001, 1009, 1017])])
def test_frame_specs(text, frames):
    np.testing.assert_array_equal(FrameRange.parse(text).times(), frames)


@pytest.mark.parametrize("text", ["4-1", "1-9x0", "a-b", "1-9x"])
def test_bad_frame_specs_are_refused(text):
    with pytest.raises(PaloozaError, match="bad frame range"):
        FrameRange.parse(text)
