"""``palooza rig`` and ``palooza demo`` on real USD stages."""

import numpy as np
from conftest import error_line, run_cli, write_ball_shot
from pxr import Usd

from palooza.usd import stage as usd_stage


def world_positions(path, prim, frames):
    stage = Usd.Stage.Open(str(path))
    return usd_stage.world_matrices(stage.GetPrimAtPath(prim), frames)[:, 3, :3]


def rolled_shot(tmp_path, **kwargs):
    shot = write_ball_shot(tmp_path / "shot.usda", **kwargs)
    rolled = tmp_path / "rolled.usda"
    assert run_cli("roll", shot, "--ball", "/World/Ball", "-o", rolled).returncode == 0
    return rolled


def test_rig_moves_the_character_with_the_ball_and_guides_onto_the_shell(tmp_path):
    rolled = rolled_shot(tmp_path)
    out = tmp_path / "rigged.usda"
    result = run_cli("rig", rolled, "--ball", "/World/Ball", "--character", "/World/Rhino",
                     "--guide", "/World/Rhino/Hand", "--guide", "/World/Rhino/Foot@0,-60",
                     "--roll", "/World/Rhino/Foot=10-15", "--thickness", "0.05", "-o", out)
    assert result.returncode == 0, result.stderr
    frames = np.arange(1.0, 25.0)
    ball = world_positions(out, "/World/Ball", frames)
    root = world_positions(out, "/World/Rhino", frames)
    np.testing.assert_allclose(root - ball, np.tile(root[0] - ball[0], (24, 1)), atol=1e-5)
    for limb in ("Hand", "Foot"):
        guide = world_positions(out, f"/World/Rhino/{limb}", frames)
        np.testing.assert_allclose(np.linalg.norm(guide - ball, axis=1), 0.45, atol=1e-5)
    stage = Usd.Stage.Open(str(out))
    rolls = stage.GetPrimAtPath("/World/Rhino/Foot").GetAttribute("palooza:guide:rolls")
    assert [rolls.Get(t) for t in (9.0, 10.0, 15.0, 16.0)] == [False, True, True, False]


def test_default_shell_thickness_follows_meters_per_unit(tmp_path):
    rolled = rolled_shot(tmp_path, mpu=0.01, radius=50.0)
    out = tmp_path / "rigged.usda"
    result = run_cli("rig", rolled, "--ball", "/World/Ball", "--character", "/World/Rhino",
                     "--guide", "/World/Rhino/Foot", "-o", out)
    assert result.returncode == 0, result.stderr
    frames = np.arange(1.0, 25.0)
    gap = np.linalg.norm(world_positions(out, "/World/Rhino/Foot", frames)
                         - world_positions(out, "/World/Ball", frames), axis=1)
    np.testing.assert_allclose(gap, 48.0, rtol=1e-5)  # 50 cm ball, 2 cm shell


def test_rig_bad_input_is_one_line_and_writes_nothing(tmp_path):
    rolled = rolled_shot(tmp_path)
    cases = {
        "missing guide": (["--guide", "/World/Rhino/Tail"], "no prim at /World/Rhino/Tail"),
        "thick shell": (["--thickness", "0.6"], "no room inside"),
        "unknown roll": (["--roll", "/World/X=1-3"], "not guides"),
        "bad angles": (["--guide", "/World/Rhino/Hand@x"], "AZIMUTH,ELEVATION"),
        "bad offset": (["--offset", "1,2"], "three finite numbers"),
    }
    for name, (extra, message) in cases.items():
        before = sorted(p.name for p in tmp_path.iterdir())
        result = run_cli("rig", rolled, "--ball", "/World/Ball", "--character", "/World/Rhino",
                         *extra, "-o", tmp_path / "rigged.usda")
        assert result.returncode != 0, name
        assert message in error_line(result.stderr), (name, result.stderr)
        assert sorted(p.name for p in tmp_path.iterdir()) == before, name


def test_demo_writes_its_shot_layers_and_picture(tmp_path):
    result = run_cli("demo", "--out", tmp_path / "demo")
    assert result.returncode == 0, result.stderr
    for name in ("shot.usda", "rolled.usda", "rigged.usda"):
        assert Usd.Stage.Open(str(tmp_path / "demo" / name))
    png = (tmp_path / "demo" / "demo.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    assert "rigged.usda" in result.stdout
