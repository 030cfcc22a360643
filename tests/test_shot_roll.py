"""``palooza roll`` on real USD shots: round trip, stage metadata, bad input."""

import numpy as np
import pytest
from conftest import error_line, run_cli, write_ball_shot
from pxr import Gf, Sdf, Usd, UsdGeom

from palooza.geometry import quaternion as quat
from palooza.rolling import roll
from palooza.usd import stage as usd_stage


def ball_world(path, frames):
    stage = Usd.Stage.Open(str(path))
    return usd_stage.world_matrices(stage.GetPrimAtPath("/World/Ball"), frames)


@pytest.mark.parametrize("up_axis", ["Y", "Z"])
def test_roll_round_trip_keeps_the_path_and_rolls_about_the_stage_up(tmp_path, up_axis):
    shot = write_ball_shot(tmp_path / "shot.usda", up_axis=up_axis, frames=range(1, 41, 4))
    before = shot.read_bytes()
    out = tmp_path / "out" / "rolled.usda"
    result = run_cli("roll", shot, "--ball", "/World/Ball", "-o", out)
    assert result.returncode == 0, result.stderr
    assert shot.read_bytes() == before
    frames = np.arange(1.0, 38.0)
    original = ball_world(shot, frames)
    rolled = ball_world(out, frames)
    np.testing.assert_allclose(rolled[:, 3, :3], original[:, 3, :3], atol=1e-5)
    up = np.array([0.0, 0.0, 1.0]) if up_axis == "Z" else np.array([0.0, 1.0, 0.0])
    start = usd_stage.world_rotations(original)[0]
    expected = roll(original[:, 3, :3], 0.5, normals=up, start=start)
    error = quat.angle(quat.multiply(usd_stage.world_rotations(rolled), quat.conjugate(expected)))
    assert error.max() < 1e-5


def test_output_layer_sublayers_the_input_and_samples_every_frame(tmp_path, ball_shot):
    out = tmp_path / "rolled.usda"
    assert run_cli("roll", ball_shot, "--ball", "/World/Ball", "-o", out).returncode == 0
    layer = Sdf.Layer.FindOrOpen(str(out))
    assert list(layer.subLayerPaths) == ["shot.usda"]
    assert layer.timeCodesPerSecond == 24.0
    rolled = Usd.Stage.Open(str(out))
    orient = rolled.GetPrimAtPath("/World/Ball").GetAttribute("xformOp:orient:palooza")
    assert orient.GetTypeName() == Sdf.ValueTypeNames.Quatf
    assert orient.GetTimeSamples() == [float(f) for f in range(1, 25)]


def test_disabled_frames_hold_the_rotation(tmp_path, ball_shot):
    out = tmp_path / "rolled.usda"
    assert run_cli("roll", ball_shot, "--ball", "/World/Ball", "--disable", "5-10",
                   "-o", out).returncode == 0
    q = usd_stage.world_rotations(ball_world(out, np.arange(1.0, 25.0)))
    held = quat.angle(quat.multiply(q[4:10], quat.conjugate(q[3])))
    assert held.max() < 1e-6
    assert quat.angle(quat.multiply(q[10], quat.conjugate(q[9]))) > 1e-3


def test_radius_option_and_scaled_sphere(tmp_path):
    shot = write_ball_shot(tmp_path / "shot.usda", radius=0.25, parent_xform=False)
    stage = Usd.Stage.Open(str(shot))
    UsdGeom.Xformable(stage.GetPrimAtPath("/World/Ball")).AddScaleOp().Set(Gf.Vec3f(2.0))
    stage.Save()
    frames = np.arange(1.0, 25.0)
    path = ball_world(shot, frames)[:, 3, :3]
    for args, radius in (([], 0.5), (["--radius", "1.5"], 1.5)):
        out = tmp_path / f"rolled{radius}.usda"
        assert run_cli("roll", shot, "--ball", "/World/Ball", *args, "-o", out).returncode == 0
        q = usd_stage.world_rotations(ball_world(out, frames))
        assert quat.angle(q[-1]) == pytest.approx(quat.angle(roll(path, radius)[-1]), rel=1e-5)
        np.testing.assert_allclose(np.linalg.norm(ball_world(out, frames)[0, :3, :3], axis=1), 2.0,
                                   rtol=1e-6)


def _bad_shots(tmp_path):
    nan = write_ball_shot(tmp_path / "nan.usda", positions=np.full((24, 3), np.nan))
    zero = write_ball_shot(tmp_path / "zero.usda", radius=0.0)
    garbage = tmp_path / "garbage.usda"
    garbage.write_text("#usda 1.0\n( this is not usd\n")
    text = tmp_path / "notes.txt"
    text.write_text("hello\n")
    good = write_ball_shot(tmp_path / "good.usda")
    return {
        "missing prim": ([good, "--ball", "/World/Nope"], "no prim at /World/Nope"),
        "no samples": ([good, "--ball", "/World/Rhino"], "no time samples"),
        "zero radius": ([good, "--ball", "/World/Ball", "--radius", "0"], "positive"),
        "negative radius": ([good, "--ball", "/World/Ball", "--radius", "-2"], "positive"),
        "nan radius": ([good, "--ball", "/World/Ball", "--radius", "nan"], "positive"),
        "inf radius": ([good, "--ball", "/World/Ball", "--radius", "inf"], "positive"),
        "zero sphere": ([zero, "--ball", "/World/Ball"], "positive"),
        "nan positions": ([nan, "--ball", "/World/Ball"], "non-finite position"),
        "unreadable": ([garbage, "--ball", "/World/Ball"], "not a readable USD file"),
        "not usd": ([text, "--ball", "/World/Ball"], "not a readable USD file"),
        "no file": ([tmp_path / "absent.usda", "--ball", "/World/Ball"], "no such file"),
        "bad range": ([good, "--ball", "/World/Ball", "--disable", "9-x"], "bad frame range"),
        "relative path": ([good, "--ball", "World/Ball"], "absolute prim path"),
    }


def test_every_bad_input_gets_one_line_error_and_writes_nothing(tmp_path):
    for name, (args, message) in _bad_shots(tmp_path).items():
        before = sorted(p.name for p in tmp_path.iterdir())
        result = run_cli("roll", *args, "-o", tmp_path / "out.usda")
        assert result.returncode != 0, name
        assert message in error_line(result.stderr), (name, result.stderr)
        assert sorted(p.name for p in tmp_path.iterdir()) == before, name


def test_output_may_not_overwrite_the_input(ball_shot):
    before = ball_shot.read_bytes()
    result = run_cli("roll", ball_shot, "--ball", "/World/Ball", "-o", ball_shot)
    assert result.returncode != 0 and "overwrite the input" in result.stderr
    assert ball_shot.read_bytes() == before


def test_animators_custom_ops_compose_on_top_of_the_roll(tmp_path):
    shot = write_ball_shot(tmp_path / "shot.usda", parent_xform=False)
    frames = np.arange(1.0, 25.0)
    plain = tmp_path / "plain.usda"
    assert run_cli("roll", shot, "--ball", "/World/Ball", "-o", plain).returncode == 0
    stage = Usd.Stage.Open(str(shot))
    spin = UsdGeom.Xformable(stage.GetPrimAtPath("/World/Ball")).AddRotateYOp(opSuffix="custom")
    for f in frames:
        spin.Set(float(10 * f), Usd.TimeCode(f))
    stage.Save()
    out = tmp_path / "custom.usda"
    assert run_cli("roll", shot, "--ball", "/World/Ball", "-o", out).returncode == 0
    rolled = Usd.Stage.Open(str(out))
    order = UsdGeom.Xformable(rolled.GetPrimAtPath("/World/Ball")).GetXformOpOrderAttr().Get()
    assert list(order)[-1] == "xformOp:rotateY:custom"
    procedural = usd_stage.world_rotations(ball_world(plain, frames))
    custom = quat.from_axis_angle(np.tile([0.0, 1.0, 0.0], (24, 1)), np.radians(10 * frames))
    expected = quat.multiply(procedural, custom)
    error = quat.angle(quat.multiply(usd_stage.world_rotations(ball_world(out, frames)),
                                     quat.conjugate(expected)))
    assert error.max() < 1e-5
    np.testing.assert_allclose(ball_world(out, frames)[:, 3, :3],
                               ball_world(plain, frames)[:, 3, :3], atol=1e-6)
