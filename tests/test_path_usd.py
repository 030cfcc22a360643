"""``palooza orient``, ``cycle`` and ``retime`` on real USD shots, read back with pxr."""

import numpy as np
import pytest
from pxr import Gf, Sdf, Usd, UsdGeom

from palooza.apps.cli import main
from palooza.apps.demo import scene
from palooza.apps.demo.run import WALK
from palooza.apps.demo.run import run as run_demo
from palooza.cycle import cycle_frames
from palooza.geometry import quaternion as quat
from palooza.geometry.path import keyed_curve
from palooza.shot.cycle import CYCLE_FRAME, SOURCE_TIME, clip_times
from palooza.usd import stage as usd_stage
from palooza.usd.walkcycle import FEET, write_walk_cycle
from palooza.walkcycle import feet, stance_slide

STRIDE, LENGTH = 1.0, 20.0


def walk_path(n=150, radius=12.0, up_axis="Y"):
    """Accelerating walk on a circle of ``radius`` (ground plane of the up axis)."""
    t = np.arange(n, dtype=float)
    theta = (0.02 * t + 1.5e-4 * t**2) / radius
    a, b = radius * np.sin(theta), radius * (1 - np.cos(theta))
    zero = np.zeros(n)
    return np.stack((a, zero, b), axis=1) if up_axis == "Y" else np.stack((a, b, zero), axis=1)


def write_shot(path, positions, up_axis="Y", cycle=None, first=1001.0):
    """A shot with /World/Character keyed on every frame, optionally referencing a cycle."""
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, up_axis)
    stage.SetTimeCodesPerSecond(24.0)
    stage.SetStartTimeCode(first)
    stage.SetEndTimeCode(first + len(positions) - 1)
    UsdGeom.Xform.Define(stage, "/World")
    character = UsdGeom.Xform.Define(stage, "/World/Character")
    if cycle is not None:
        character.GetPrim().GetReferences().AddReference(cycle.name)
    op = character.AddTranslateOp()
    for i, p in enumerate(positions):
        op.Set(Gf.Vec3d(*map(float, p)), first + i)
    stage.GetRootLayer().Save()
    return path


def run(*args):
    with pytest.raises(SystemExit) as exit_info:
        main([str(a) for a in args])
        raise SystemExit(0)
    return exit_info.value.code


def world(stage, path, times):
    cache = UsdGeom.XformCache()
    prim = stage.GetPrimAtPath(path)
    out = []
    for t in times:
        cache.SetTime(Usd.TimeCode(float(t)))
        out.append(np.array(cache.GetLocalToWorldTransform(prim)))
    return np.array(out)


@pytest.mark.parametrize("up_axis, forward, up", [("Y", "+Z", (0, 1, 0)), ("Z", "+X", (0, 0, 1))])
def test_orient_writes_an_override_layer_facing_the_motion(tmp_path, up_axis, forward, up):
    p = walk_path(up_axis=up_axis)
    shot = write_shot(tmp_path / "shot.usda", p, up_axis=up_axis)
    before = shot.read_bytes()
    out = tmp_path / "oriented.usda"
    assert run("orient", shot, "--prim", "/World/Character", "--forward", forward, "-o", out) == 0
    assert shot.read_bytes() == before
    stage = Usd.Stage.Open(str(out))
    assert UsdGeom.GetStageUpAxis(stage) == up_axis
    frames = 1001.0 + np.arange(len(p))
    m = world(stage, "/World/Character", frames)
    np.testing.assert_allclose(m[:, 3, :3], p, atol=1e-9)
    axis = {"+Z": 2, "+X": 0}[forward]
    d = np.diff(p, axis=0)
    expected = np.vstack((d[:1], d)) / np.linalg.norm(np.vstack((d[:1], d)), axis=1)[:, None]
    # The orient op is a quatf, and USD turns it into a rotation through acos(w): near the
    # identity a float32 w leaves about 3e-4 radians of the angle.
    np.testing.assert_allclose(m[:, axis, :3], expected, atol=5e-4)
    np.testing.assert_allclose(m[:, {"Y": 1, "Z": 2}[up_axis], :3],
                               np.tile(up, (len(p), 1)), atol=1e-6)


def test_orient_follows_the_ball_when_given_one(tmp_path):
    p = walk_path(60)
    stage = Usd.Stage.CreateNew(str(tmp_path / "shot.usda"))
    UsdGeom.Xform.Define(stage, "/World")
    ball = UsdGeom.Sphere.Define(stage, "/World/Ball")
    op = ball.AddTranslateOp()
    for i, x in enumerate(p):
        op.Set(Gf.Vec3d(*map(float, x)), float(i))
    UsdGeom.Xform.Define(stage, "/World/Character").AddTranslateOp().Set(Gf.Vec3d(5, 0, 5))
    stage.GetRootLayer().Save()
    out = tmp_path / "out.usda"
    assert run("orient", tmp_path / "shot.usda", "--prim", "/World/Character", "--ball",
               "/World/Ball", "-o", out) == 0
    m = world(Usd.Stage.Open(str(out)), "/World/Character", np.arange(60.0))
    np.testing.assert_allclose(m[:, 3, :3], np.tile([5.0, 0.0, 5.0], (60, 1)), atol=1e-12)
    d = p[-1] - p[-2]
    np.testing.assert_allclose(m[-1, 2, :3], d / np.linalg.norm(d), atol=1e-6)


def test_cycle_asset_is_played_by_value_clips_at_the_linked_cycle_time(tmp_path):
    write_walk_cycle(tmp_path / "walk.usda", STRIDE, LENGTH)
    p = walk_path()
    shot = write_shot(tmp_path / "shot.usda", p, cycle=tmp_path / "walk.usda")
    out = tmp_path / "cycled.usda"
    assert run("cycle", shot, "--prim", "/World/Character", "--stride", STRIDE,
               "--cycle-length", LENGTH, "-o", out) == 0
    stage = Usd.Stage.Open(str(out))
    clips = Usd.ClipsAPI(stage.GetPrimAtPath("/World/Character"))
    assert clips.GetClipAssetPaths()[0].path == "walk.usda"
    asset = Usd.Stage.Open(str(tmp_path / "walk.usda"))
    phase = cycle_frames(p, STRIDE, LENGTH, normals=(0, 1, 0), wrap=False)
    assert phase[-1] > 3 * LENGTH  # several loops, so wraps are exercised
    frames = 1001.0 + np.arange(len(p))
    for name in FEET:
        played = stage.GetPrimAtPath(f"/World/Character/{name}").GetAttribute(
            "xformOp:translate")
        source = asset.GetPrimAtPath(f"/WalkCycle/{name}").GetAttribute("xformOp:translate")
        for t, c in zip(frames, np.mod(phase, LENGTH), strict=True):
            np.testing.assert_allclose(played.Get(t), source.Get(c), atol=1e-9)
    # Between frames the clip time follows the phase, wrapping at the exact crossing.
    wrap = int(np.argmax(np.diff(np.floor(phase / LENGTH)) > 0))
    a, b = phase[wrap], phase[wrap + 1]
    crossing = frames[wrap] + (np.ceil(a / LENGTH) * LENGTH - a) / (b - a)
    foot = stage.GetPrimAtPath("/World/Character/LeftFoot").GetAttribute("xformOp:translate")
    start = asset.GetPrimAtPath("/WalkCycle/LeftFoot").GetAttribute("xformOp:translate")
    np.testing.assert_allclose(foot.Get(crossing), start.Get(0.0), atol=1e-9)


def test_linked_cycle_on_the_oriented_shot_keeps_feet_planted_in_usd(tmp_path):
    write_walk_cycle(tmp_path / "walk.usda", STRIDE, LENGTH)
    p = walk_path()
    shot = write_shot(tmp_path / "shot.usda", p, cycle=tmp_path / "walk.usda")
    assert run("orient", shot, "--prim", "/World/Character", "-o", tmp_path / "o.usda") == 0
    assert run("cycle", tmp_path / "o.usda", "--prim", "/World/Character", "--stride", STRIDE,
               "--cycle-length", LENGTH, "-o", tmp_path / "c.usda") == 0
    stage = Usd.Stage.Open(str(tmp_path / "c.usda"))
    frames = 1001.0 + np.arange(len(p))
    feet_world = np.stack([world(stage, f"/World/Character/{n}", frames)[:, 3, :3]
                           for n in FEET], axis=1)
    phase = cycle_frames(p, STRIDE, LENGTH, normals=(0, 1, 0), wrap=False)
    _, step = feet(phase, STRIDE, LENGTH)
    assert stance_slide(feet_world, step) < 0.01 * STRIDE
    # The same feet without the link (the asset on its own clock) slide a lot.
    unlinked = Usd.Stage.Open(str(tmp_path / "o.usda"))
    loose = np.stack([world(unlinked, f"/World/Character/{n}", frames)[:, 3, :3]
                      for n in FEET], axis=1)
    assert stance_slide(loose, step) > 0.05 * STRIDE


def test_an_asset_given_on_the_command_line_is_attached_below_the_character(tmp_path):
    (tmp_path / "cycles").mkdir()
    write_walk_cycle(tmp_path / "cycles" / "walk.usda", STRIDE, LENGTH)
    p = walk_path(60)
    shot = write_shot(tmp_path / "shot.usda", p)
    out = tmp_path / "out" / "walking.usda"
    assert run("cycle", shot, "--prim", "/World/Character", "--stride", STRIDE,
               "--cycle-length", LENGTH, "--asset", tmp_path / "cycles" / "walk.usda",
               "-o", out) == 0
    stage = Usd.Stage.Open(str(out))
    holder = stage.GetPrimAtPath("/World/Character/Cycle")
    assert Usd.ClipsAPI(holder).GetClipAssetPaths()[0].path == "../cycles/walk.usda"
    asset = Usd.Stage.Open(str(tmp_path / "cycles" / "walk.usda"))
    source = asset.GetPrimAtPath("/WalkCycle/RightFoot").GetAttribute("xformOp:translate")
    played = stage.GetPrimAtPath("/World/Character/Cycle/RightFoot").GetAttribute(
        "xformOp:translate")
    phase = cycle_frames(p, STRIDE, LENGTH, normals=(0, 1, 0))
    for t, c in zip(1001.0 + np.arange(60), phase, strict=True):
        np.testing.assert_allclose(played.Get(t), source.Get(c), atol=1e-9)
    assert Usd.Stage.Open(str(shot)).GetPrimAtPath("/World/Character/Cycle").IsValid() is False


def test_without_a_cycle_asset_the_cycle_frame_is_a_time_sampled_attribute(tmp_path):
    p = walk_path(80)
    shot = write_shot(tmp_path / "shot.usda", p)
    out = tmp_path / "cycled.usdc"
    assert run("cycle", shot, "--prim", "/World/Character", "--stride", 1.5,
               "--cycle-length", 24, "--start", 3, "-o", out) == 0
    stage = Usd.Stage.Open(str(out))
    attr = stage.GetPrimAtPath("/World/Character").GetAttribute(CYCLE_FRAME)
    expected = cycle_frames(p, 1.5, 24, normals=(0, 1, 0), start=3.0)
    frames = 1001.0 + np.arange(80)
    np.testing.assert_allclose([attr.Get(t) for t in frames], expected, atol=1e-12)
    assert attr.GetTimeSamples() == list(frames)


def test_clip_times_wrap_both_ways_with_jump_discontinuities():
    pairs = clip_times(np.array([0.0, 1.0, 2.0, 3.0]), np.array([8.0, 10.0, 12.0, 9.0]),
                       10.0, 100.0)
    assert pairs == [(0.0, 108.0), (1.0, 110.0), (1.0, 100.0), (2.0, 102.0),
                     (2 + 2 / 3, 100.0), (2 + 2 / 3, 110.0), (3.0, 109.0)]


def test_retime_writes_the_path_at_the_cycle_speed(tmp_path):
    t = np.arange(40, dtype=float)
    keys = np.stack((4 * np.sin((t / 40) ** 2 * 3), np.zeros(40), 3 * (t / 40) ** 3), axis=1)
    shot = write_shot(tmp_path / "shot.usda", keys)
    out = tmp_path / "retimed.usda"
    assert run("retime", shot, "--prim", "/World/Character", "--stride", 1.2,
               "--cycle-length", 24, "--ease", 4, "-o", out) == 0
    stage = Usd.Stage.Open(str(out))
    prim = stage.GetPrimAtPath("/World/Character")
    source_attr = prim.GetAttribute(SOURCE_TIME)
    frames = np.array(source_attr.GetTimeSamples())
    np.testing.assert_array_equal(frames, 1001.0 + np.arange(len(frames)))
    source = np.array([source_attr.Get(f) for f in frames])
    assert source[0] == 1001.0 and source[-1] == pytest.approx(1040.0)
    positions = world(stage, "/World/Character", frames)[:, 3, :3]
    np.testing.assert_allclose(positions, keyed_curve(keys)(source - 1001.0), atol=1e-6)
    steps = np.linalg.norm(np.diff(positions, axis=0), axis=1)
    np.testing.assert_allclose(steps[5:-5], 1.2 / 24, rtol=5e-3)  # chords of the arcs
    assert stage.GetEndTimeCode() == frames[-1]
    rotations = usd_stage.world_rotations(world(stage, "/World/Character", frames))
    np.testing.assert_allclose(rotations, np.tile(quat.IDENTITY, (len(frames), 1)), atol=1e-6)


@pytest.mark.parametrize(
    "args, message",
    [
        (["orient", "{shot}", "--prim", "/World/Nobody"], "no prim at /World/Nobody"),
        (["orient", "{shot}", "--prim", "/World/Character", "--forward", "+Y"], "perpendicular"),
        (["orient", "{shot}", "--prim", "/World/Character", "--forward", "sideways"],
         "--forward"),
        (["cycle", "{shot}", "--prim", "/World/Character", "--stride", "-1", "--cycle-length",
          "24"], "stride"),
        (["retime", "{shot}", "--prim", "/World/Character", "--stride", "1", "--cycle-length",
          "0"], "cycle-length"),
        (["retime", "{missing}", "--prim", "/World/Character", "--stride", "1",
          "--cycle-length", "24"], "no such file"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_writes_nothing(tmp_path, capsys, args, message):
    shot = write_shot(tmp_path / "shot.usda", walk_path(20))
    before = shot.read_bytes()
    out = tmp_path / "out.usda"
    argv = [a.format(shot=shot, missing=tmp_path / "missing.usda") for a in args]
    assert run(*argv, "-o", out) == 2
    err = " ".join(capsys.readouterr().err.split())  # rich wraps long lines to the terminal
    assert err.startswith("error:") and message in err
    assert not out.exists() and shot.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["shot.usda"]


def test_two_animated_references_are_ambiguous(tmp_path):
    write_walk_cycle(tmp_path / "a.usda", STRIDE, LENGTH)
    write_walk_cycle(tmp_path / "b.usda", STRIDE, LENGTH)
    shot = write_shot(tmp_path / "shot.usda", walk_path(20), cycle=tmp_path / "a.usda")
    layer = Sdf.Layer.FindOrOpen(str(shot))
    stage = Usd.Stage.Open(layer)
    stage.GetPrimAtPath("/World/Character").GetReferences().AddReference("b.usda")
    layer.Save()
    assert run("cycle", shot, "--prim", "/World/Character", "--stride", 1, "--cycle-length",
               20, "-o", tmp_path / "out.usda") == 2


def test_demo_character_faces_the_ball_motion_and_walks_at_its_speed(tmp_path):
    files = run_demo(tmp_path)
    stage = Usd.Stage.Open(str(files["walking"]))
    frames = np.arange(float(scene.FIRST), scene.LAST + 1.0)
    rhino = world(stage, scene.CHARACTER, frames)
    ball = world(stage, scene.BALL, frames)[:, 3, :3]
    travel = np.diff(ball, axis=0) * [1, 0, 1]
    forward = rhino[1:, 2, :3]
    facing = np.einsum("ij,ij->i", forward, travel / np.linalg.norm(travel, axis=1)[:, None])
    assert np.median(facing) > 0.99 and facing.min() > 0.5
    np.testing.assert_allclose(rhino[:, 1, :3], np.tile([0.0, 1.0, 0.0], (len(frames), 1)),
                               atol=1e-6)
    phase = cycle_frames(rhino[:, 3, :3], WALK["stride"], WALK["cycle_length"],
                         normals=(0, 1, 0))
    asset = Usd.Stage.Open(str(files["cycle"]))
    source = asset.GetPrimAtPath("/WalkCycle/LeftFoot").GetAttribute("xformOp:translate")
    played = stage.GetPrimAtPath(f"{scene.CHARACTER}/Cycle/LeftFoot").GetAttribute(
        "xformOp:translate")
    for t, c in zip(frames[::7], phase[::7], strict=True):
        np.testing.assert_allclose(played.Get(t), source.Get(c), atol=1e-9)
