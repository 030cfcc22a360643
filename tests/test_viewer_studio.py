"""The viewer on studio assets and habits, in headless Chromium: leftHanded and doubleSided
grounds, the shot's cameras, the keyboard, and reloading a shot that changed on disk."""

import time

import numpy as np
import pytest
from pxr import Gf, Usd, UsdGeom
from viewer_support import (
    SHOT_PRIMS,
    browser,
    grid_mesh,
    require_browser,
    rolling_hills,
    screenshot_rgb,
    viewer_page,
    write_shot,
)

from palooza.apps.viewer.scene import export_scene
from palooza.apps.viewer.server import ViewerServer, bundle_files
from palooza.apps.viewer.watch import ShotWatcher, version_file
from palooza.geometry.quaternion import from_matrix
from palooza.geometry.raster import look_at

require_browser()

BACKGROUND, SURFACE = (0.0, 0.0, 1.0), (1.0, 0.0, 0.0)
FLAT = {"shading": "flat", "standin": "off", "actors": False, "contacts": False,
        "background": BACKGROUND, "surfaceColor": SURFACE, "panels": False}


@pytest.fixture(scope="module")
def chromium():
    with browser() as b:
        yield b


def surface_mask(page):
    return np.all(screenshot_rgb(page) == np.array(SURFACE) * 255, axis=-1)


def twin_shots(tmp_path, **attrs):
    """A hilly ground as authored rightHanded and its twin: the same surface with every
    face's vertices reversed and ``orientation = leftHanded`` (its front the same side),
    both with the extra mesh attributes ``attrs``."""
    points, counts, indices = grid_mesh(8, height=rolling_hills)
    reversed_faces = indices.reshape(-1, 4)[:, ::-1].reshape(-1)
    shots = []
    for name, faces, orientation in (("right", indices, "rightHanded"),
                                     ("left", reversed_faces, "leftHanded")):
        path = write_shot(tmp_path / f"{name}.usda", points, counts, faces)
        stage = Usd.Stage.Open(str(path))
        mesh = UsdGeom.Mesh(stage.GetPrimAtPath("/World/Ground"))
        mesh.CreateOrientationAttr(orientation)
        for key, value in attrs.items():
            mesh.GetPrim().GetAttribute(key).Set(value)
        stage.GetRootLayer().Save()
        shots.append(path)
    return shots


def test_a_left_handed_ground_draws_the_same_pixels_as_its_right_handed_twin(chromium, tmp_path):
    masks = []
    for shot in twin_shots(tmp_path):
        with viewer_page(chromium, shot, size=(480, 320)) as (page, _):
            page.evaluate("d => palooza.setDisplay(d)", FLAT)
            page.evaluate("palooza.setCamera([-9, 7, -9], [2, -1, 2])")
            masks.append(surface_mask(page))
    right, left = masks
    assert right.mean() > 0.3
    # The same surface; only the ptex faces' (u, v) and so the grid diagonals differ.
    assert (right != left).mean() < 0.002


def test_a_double_sided_ground_is_drawn_from_below_and_a_single_sided_one_is_not(chromium,
                                                                                 tmp_path):
    drawn = {}
    for sided in (False, True):
        (tmp_path / str(sided)).mkdir()
        shot, _ = twin_shots(tmp_path / str(sided), doubleSided=sided)
        with viewer_page(chromium, shot, size=(320, 240)) as (page, pkg):
            assert pkg.meta["ground"]["doubleSided"] is sided
            page.evaluate("d => palooza.setDisplay(d)", FLAT)
            stats = page.evaluate("palooza.setCamera([0, -25, 0.01], [0, 0, 0])")
            drawn[sided] = (surface_mask(page).mean(), stats["culledBack"])
    assert drawn[True][0] > 0.5 and drawn[True][1] == 0
    assert drawn[False][0] == 0 and drawn[False][1] > 0


def camera_shot(tmp_path, frames=(1, 30)):
    """A shot whose stage runs over ``frames`` with a ball keyed on its first 5 frames only
    and /World/Cam dollying along x over the whole range."""
    points, counts, indices = grid_mesh(6, height=rolling_hills)
    centres = np.stack([np.linspace(-3, 3, 5), np.full(5, 2.0), np.zeros(5)], axis=1)
    shot = write_shot(tmp_path / "cam.usda", points, counts, indices, ball=(0.5, centres),
                      frames=frames)
    stage = Usd.Stage.Open(str(shot))
    stage.SetTimeCodesPerSecond(12.0)
    cam = UsdGeom.Camera.Define(stage, "/World/Cam")
    cam.CreateFocalLengthAttr(24.0)
    cam.CreateVerticalApertureAttr(20.0)
    op = cam.AddTransformOp()
    for f in range(frames[0], frames[1] + 1):
        eye = (-10.0 + 0.5 * f, 6.0, 14.0)
        op.Set(Gf.Matrix4d(look_at(eye, (0, 0, 0), (0, 1, 0)).tolist()), f)
    stage.GetRootLayer().Save()
    return shot


def test_the_camera_menu_looks_through_the_shot_cameras_with_their_animation(chromium, tmp_path):
    shot = camera_shot(tmp_path)
    with viewer_page(chromium, shot) as (page, pkg):
        assert [c["path"] for c in pkg.meta["cameras"]] == ["/World/Cam"]
        orbit = page.evaluate("palooza.cameraState")
        page.select_option("#controls select", label="/World/Cam")
        page.evaluate("palooza.renderNow()")
        assert page.evaluate("palooza.view") == "/World/Cam"
        seen = []
        for frame in (1, 11):
            page.evaluate(f"palooza.setFrame({frame})")
            seen.append(page.evaluate("palooza.cameraState"))
        page.select_option("#controls select", label="orbit")
        back = page.evaluate("palooza.cameraState")
    for frame, state in zip((1, 11), seen, strict=True):
        np.testing.assert_allclose(state["position"], [-10 + 0.5 * frame, 6, 14], atol=1e-4)
        expected = look_at([-10 + 0.5 * frame, 6, 14], (0, 0, 0), (0, 1, 0))
        q = from_matrix(expected[:3, :3].T)   # (w, x, y, z); three.js gives (x, y, z, w)
        assert abs(np.dot(q, [state["quaternion"][3], *state["quaternion"][:3]])) > 1 - 1e-6
        assert state["fov"] == pytest.approx(np.degrees(2 * np.arctan(10.0 / 24.0)), rel=1e-5)
    np.testing.assert_allclose(back["position"], orbit["position"], atol=1e-9)


def test_keys_step_jump_and_play_over_the_stage_frame_range(chromium, tmp_path):
    shot = camera_shot(tmp_path)
    with viewer_page(chromium, shot) as (page, pkg):
        # The stage's range, not the ball's 5 keyed frames; its rate plays.
        assert pkg.meta["frames"] == list(range(1, 31))
        assert pkg.meta["timeCodesPerSecond"] == 12.0
        page.click("#view")
        frames = []
        for key in ("ArrowRight", "ArrowRight", "Shift+ArrowRight", "ArrowLeft", "End",
                    "Shift+ArrowLeft", "Home", "ArrowLeft"):
            page.keyboard.press(key)
            frames.append(page.evaluate("palooza.frame"))
        assert frames == [2, 3, 13, 12, 30, 20, 1, 1]
        page.keyboard.press(" ")
        assert page.evaluate("palooza.playing")
        page.wait_for_function("palooza.frame >= 3", timeout=10_000)
        page.keyboard.press(" ")
        assert not page.evaluate("palooza.playing")
        stopped = page.evaluate("palooza.frame")
        time.sleep(0.3)
        assert page.evaluate("palooza.frame") == stopped


def move_ball(shot, dx):
    stage = Usd.Stage.Open(str(shot))
    op = UsdGeom.Xformable(stage.GetPrimAtPath("/World/Ball")).GetOrderedXformOps()[0]
    for t in op.GetTimeSamples():
        op.Set(op.Get(t) + Gf.Vec3d(dx, 0, 0), t)
    stage.GetRootLayer().Save()


@pytest.mark.parametrize("auto", [True, False])
def test_a_shot_changed_on_disk_reloads_keeping_the_camera_and_frame(chromium, tmp_path, auto):
    shot = camera_shot(tmp_path)

    def export():
        return export_scene(shot, **SHOT_PRIMS).files()

    server = ViewerServer(bundle_files(), dict(export(), **{"version.json": version_file(0, auto)}))
    watcher = ShotWatcher(shot, export, server, auto=auto)
    with server:
        page = chromium.new_page(viewport={"width": 480, "height": 320})
        page.goto(server.url)
        page.wait_for_function("window.palooza?.ready", timeout=120_000)
        page.select_option("#controls select", label="/World/Cam")
        page.evaluate("palooza.setFrame(4)")
        before = page.evaluate("[palooza.cameraState, palooza.gaps]")
        move_ball(shot, 1.0)
        assert watcher.check()
        if not auto:
            page.wait_for_function(
                "document.querySelector('#controls button').textContent.includes('changed')",
                timeout=10_000)
            assert page.evaluate("palooza.stats.reloads") == 0
            page.click("#controls button")
        page.wait_for_function("palooza.stats.reloads === 1", timeout=20_000)
        after = page.evaluate("[palooza.cameraState, palooza.gaps, palooza.frame, palooza.view]")
        page.close()
    assert after[2] == 4 and after[3] == "/World/Cam"
    assert after[0] == before[0]
    # The ball moved along x over the hills: its gap to the ground is another one.
    assert after[1][0]["gap"] != pytest.approx(before[1][0]["gap"], abs=1e-4)
    assert not watcher.check()   # nothing changed since
