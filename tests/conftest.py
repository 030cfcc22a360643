"""Shared fixtures: real USD shots written to temporary folders, the real CLI, and a
squeezed limb and a dented sphere for the dent tools."""

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from dent_cases import grid_faces
from hypothesis import settings
from pxr import Gf, Usd, UsdGeom

# In CI the property tests draw the same examples every run, so a run's verdict is the
# code's, not the draw's; elsewhere each run explores new ones (and prints a failure's
# reproduction blob).
settings.register_profile("ci", derandomize=True, print_blob=True)
if os.environ.get("CI"):
    settings.load_profile("ci")


def write_ball_shot(path, up_axis="Y", frames=range(1, 25), radius=0.5, parent_xform=True,
                    positions=None, tcps=24.0, mpu=1.0):
    """A shot with /World/Ball (a Sphere) keyed on ``frames``, optionally under a moved,
    rotated parent, and an unanimated /World/Rhino with two limb locators."""
    stage = Usd.Stage.CreateNew(str(path))
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.z if up_axis == "Z" else UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, mpu)
    stage.SetTimeCodesPerSecond(tcps)
    world = UsdGeom.Xform.Define(stage, "/World")
    if parent_xform:
        world.AddTranslateOp().Set(Gf.Vec3d(1.0, 2.0, 3.0))
        world.AddRotateYOp().Set(30.0)
    ball = UsdGeom.Sphere.Define(stage, "/World/Ball")
    ball.CreateRadiusAttr(radius)
    op = ball.AddTranslateOp()
    frames = list(frames)
    if positions is None:
        t = np.linspace(0.0, 2.0, len(frames))
        positions = np.stack((3 * t, np.full_like(t, 0.5), np.sin(2 * t)), axis=1)
        if up_axis == "Z":
            positions = positions[:, [0, 2, 1]]
    for f, p in zip(frames, positions, strict=True):
        op.Set(Gf.Vec3d(*map(float, p)), Usd.TimeCode(float(f)))
    rhino = UsdGeom.Xform.Define(stage, "/World/Rhino")
    rhino.AddTranslateOp().Set(Gf.Vec3d(*map(float, positions[0])))
    for name, offset in {"Hand": (0.2, 0.1, 0.2), "Foot": (0.1, -0.3, 0.0)}.items():
        limb = UsdGeom.Xform.Define(stage, f"/World/Rhino/{name}")
        limb.AddTranslateOp().Set(Gf.Vec3d(*offset))
    stage.GetRootLayer().Save()
    return Path(path)


@pytest.fixture
def ball_shot(tmp_path):
    return write_ball_shot(tmp_path / "shot.usda")


def run_cli(*args, cwd=None):
    """Run the installed ``palooza`` command line for real; returns the CompletedProcess."""
    return subprocess.run([sys.executable, "-m", "palooza", *map(str, args)],
                          capture_output=True, text=True, cwd=cwd, timeout=300)


def error_line(stderr):
    """The one ``error: ...`` line of a failed command's stderr; a usage error may add
    click's ``Try 'palooza X --help' for help.`` under it, and nothing else is allowed."""
    lines = stderr.strip().splitlines()
    if len(lines) == 2 and lines[1].startswith("Try 'palooza ") and \
            lines[1].endswith(" --help' for help."):
        lines = lines[:1]
    assert len(lines) == 1 and lines[0].startswith("error: "), stderr
    return lines[0]


def squeezed_limb(nu=40, nv=60, seed=0):
    """An elliptic cylinder (semi-axes 0.3, 0.2), turned and moved off the axes, whose
    band |z| < 0.35 is squeezed toward the axis by up to 30%; the region |z| < 0.45."""
    rng = np.random.default_rng(seed)
    u, z = np.linspace(0.0, 2 * np.pi, nu, endpoint=False), np.linspace(-1.0, 1.0, nv)
    U, Z = (c.ravel() for c in np.meshgrid(u, z))
    U = U + rng.uniform(-0.25, 0.25, U.shape) * (u[1] - u[0])
    rest = np.c_[0.3 * np.cos(U), 0.2 * np.sin(U), Z]
    squeeze = 1.0 - 0.3 * np.clip(1.0 - (Z / 0.35) ** 2, 0.0, None) ** 3
    dented = rest * np.c_[squeeze, squeeze, np.ones_like(Z)]
    turn = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    return (rest @ turn.T + [0.5, -1.0, 2.0], dented @ turn.T + [0.5, -1.0, 2.0],
            grid_faces(nu, nv, periodic_u=True), np.abs(Z) < 0.45)


def dented_sphere_patch(n=41, depth=0.08, jitter=0.0, seed=3, compact=False):
    """A 1-radius sphere patch over 100 x 100 degrees, a Gaussian pit pressed in at its
    middle along the normals; (truth, dented, faces, region). ``jitter``: each vertex
    moved along the sphere by up to that share of the grid step (an irregular mesh);
    ``compact``: a pit of compact support instead, 0 from halfway to the region's edge."""
    lon, lat = np.meshgrid(np.linspace(-0.87, 0.87, n), np.linspace(-0.87, 0.87, n))
    step = 1.74 / (n - 1)
    move = np.random.default_rng(seed).uniform(-jitter * step, jitter * step, (2, n, n))
    lon, lat = lon + move[0], lat + move[1]
    truth = np.stack((np.cos(lat) * np.sin(lon), np.sin(lat), np.cos(lat) * np.cos(lon)),
                     axis=-1).reshape(-1, 3)
    r2 = (lon ** 2 + lat ** 2).ravel() / 0.2 ** 2
    pit = np.clip(1.0 - r2 / 1.5, 0.0, None) ** 3 if compact else np.exp(-r2)
    dented = truth * (1.0 - depth * pit)[:, None]
    return truth, dented, grid_faces(n, n), r2 < 6.0


def dented_torus(nu=40, nv=100, width=0.27, depth=0.05, jitter=0.0, seed=5, major=1.0):
    """A torus (radii ``major`` and 0.4) meshed on a grid of its angles, a pit stretched
    along the ring on its outer side; (truth, dented, faces, region). ``jitter``: each
    vertex moved along the torus by up to that share of the grid step (an irregular
    mesh)."""
    u = np.linspace(0, 2 * np.pi, nu, endpoint=False)
    U, W = (c.ravel() for c in np.meshgrid(u, np.linspace(0, 2 * np.pi, nv, endpoint=False)))
    move = np.random.default_rng(seed).uniform(-jitter, jitter, (2, nu * nv))
    U, W = U + move[0] * 2 * np.pi / nu, W + move[1] * 2 * np.pi / nv
    N = np.c_[np.cos(U) * np.cos(W), np.cos(U) * np.sin(W), np.sin(U)]
    truth = major * np.c_[np.cos(W), np.sin(W), 0 * W] + 0.4 * N
    r = np.hypot(0.4 * np.angle(np.exp(1j * (U - 0.6))),
                 (1 + 0.4 * np.cos(U)) * np.angle(np.exp(1j * W)) / 2.5)
    dented = truth - (depth * np.clip(1 - (r / width) ** 2, 0, None) ** 3)[:, None] * N
    idx = np.arange(nu * nv).reshape(nv, nu)
    a, b, d = idx, np.roll(idx, -1, axis=1), np.roll(idx, -1, axis=0)
    c = np.roll(b, -1, axis=0)
    F = np.concatenate([np.stack((a, b, c), -1).reshape(-1, 3),
                        np.stack((a, c, d), -1).reshape(-1, 3)])
    return truth, dented, F, r < 1.6 * width


def assert_follows_rigid_motion(base, V, atol=1e-9):
    """A dent base set up on V gives, on V turned and moved, its result on V turned and
    moved (to ``atol``)."""
    angle = np.radians(35.0)
    R = np.array([[np.cos(angle), 0.0, np.sin(angle)], [0.0, 1.0, 0.0],
                  [-np.sin(angle), 0.0, np.cos(angle)]])
    shift = np.array([0.3, -1.2, 2.0])
    np.testing.assert_allclose(base(V @ R.T + shift), base(V) @ R.T + shift, rtol=0, atol=atol)
