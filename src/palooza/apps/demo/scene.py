"""The embedded demo shot: a Y-up terrain stand-in, a keyed ball path, a character and a
camera.

The terrain is a coarse polygon stand-in meant to be Catmull-Clark subdivided (so its
limit surface sits below it where it is convex), the ball is keyed at a few frames,
and the character stand-in has hand and foot locators for the rig's guides, and the
camera tracks the ball from behind and above. :class:`Variation` makes other shots of
the same kind (benchmarks, batch tests): other hills, another path, another length.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pxr import Gf, Sdf, Usd, UsdGeom

from palooza.geometry.raster import look_at
from palooza.io.atomic import atomic_path

PathT = TypeVar("PathT", bound=str | os.PathLike[str])
BALL = "/World/Ball"
GROUND = "/World/Ground"
CHARACTER = "/World/Rhino"
CAMERA = "/World/TrackingCamera"
LIMBS = ("LeftHand", "RightHand", "LeftFoot", "RightFoot")
BALL_RADIUS = 0.5
FIRST, LAST = 1, 96


@dataclass(frozen=True)
class Variation:
    """A demo-like shot: hill heights and frequencies, the path's sway and turns, its
    last frame. The defaults are the demo shot."""

    hills: tuple[float, float, float, float, float, float] = (0.25, 0.35, 0.3, 0.1, 0.9, 0.4)
    sway: float = 6.0
    turns: float = 1.0
    last: int = LAST

    @classmethod
    def random(cls, seed: int | None, frames: tuple[int, int] = (100, 500)) -> Variation:
        """A varied shot from ``seed``: hills, path and a length in ``frames``."""
        rng = np.random.default_rng(seed)
        hills = (rng.uniform(0.1, 0.4), rng.uniform(0.2, 0.6), rng.uniform(0.2, 0.6),
                 rng.uniform(0.0, 0.15), rng.uniform(0.5, 1.2), rng.uniform(0.2, 0.6))
        return cls(hills, rng.uniform(2.0, 7.0), rng.uniform(0.5, 2.0),
                   int(rng.integers(frames[0], frames[1] + 1)))


def terrain_height(x: ArrayLike, z: ArrayLike,
                   variation: Variation = Variation()) -> NDArray[np.float64]:
    """Height of the stand-in's vertices: gentle hills over a plane at y = 0."""
    a, fx, fz, b, gx, gz = variation.hills
    x, z = np.asarray(x, dtype=float), np.asarray(z, dtype=float)
    return a * np.sin(fx * x) * np.cos(fz * z) + b * np.sin(gx * x + gz * z)


def grid(n: int = 40, size: float = 20.0, variation: Variation = Variation()
         ) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Points (n+1)^2 and quad faces of an n x n terrain stand-in centred at the origin."""
    s = np.linspace(-size / 2, size / 2, n + 1)
    x, z = np.meshgrid(s, s, indexing="xy")
    points = np.stack((x, terrain_height(x, z, variation), z), axis=-1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="xy")
    v = (j * (n + 1) + i).ravel()
    # Counter-clockwise seen from +Y (rightHanded orientation, normals up).
    faces = np.stack((v, v + n + 1, v + n + 2, v + 1), axis=1)
    return points, faces


def ball_keys(every: int = 8, variation: Variation = Variation()
              ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """(frame, centre) keys every ``every`` frames along an S-shaped path across the
    terrain, resting on the stand-in's vertex heights."""
    last = variation.last
    frames = np.append(np.arange(FIRST, last, every), last).astype(float)
    s = (frames - FIRST) / (last - FIRST)
    x = -7.0 + 14.0 * s
    z = variation.sway * np.sin(2.0 * np.pi * variation.turns * (s - 0.5)) * (1.0 - 0.3 * s)
    y = terrain_height(x, z, variation) + BALL_RADIUS
    return frames, np.stack((x, y, z), axis=1)


def build(path: PathT, variation: Variation = Variation()) -> PathT:
    """Write the demo shot (or a ``variation`` of it) to ``path`` (atomically) and
    return the path."""
    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    stage.SetTimeCodesPerSecond(24.0)
    stage.SetStartTimeCode(FIRST)
    stage.SetEndTimeCode(variation.last)
    world = UsdGeom.Xform.Define(stage, "/World")
    stage.SetDefaultPrim(world.GetPrim())
    _ground(stage, variation)
    _ball(stage, variation)
    _character(stage, variation)
    _camera(stage, variation)
    with atomic_path(path) as tmp:
        stage.GetRootLayer().Export(str(tmp))
    return path


def _ground(stage, variation):
    points, faces = grid(variation=variation)
    mesh = UsdGeom.Mesh.Define(stage, GROUND)
    mesh.CreatePointsAttr([Gf.Vec3f(*p) for p in points.tolist()])
    mesh.CreateFaceVertexCountsAttr([4] * len(faces))
    mesh.CreateFaceVertexIndicesAttr(faces.ravel().tolist())
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.catmullClark)
    mesh.CreateDisplayColorAttr([Gf.Vec3f(0.45, 0.55, 0.35)])


def _ball(stage, variation):
    ball = UsdGeom.Sphere.Define(stage, BALL)
    ball.CreateRadiusAttr(BALL_RADIUS)
    ball.CreateDisplayColorAttr([Gf.Vec3f(0.7, 0.85, 1.0)])
    ball.CreateDisplayOpacityAttr([0.3])
    op = ball.AddTranslateOp()
    for frame, centre in zip(*ball_keys(variation=variation), strict=True):
        op.Set(Gf.Vec3d(*centre.tolist()), Usd.TimeCode(float(frame)))


def _character(stage, variation):
    frames, centres = ball_keys(variation=variation)
    rhino = UsdGeom.Xform.Define(stage, CHARACTER)
    rhino.AddTranslateOp().Set(Gf.Vec3d(*(centres[0] + [0.0, -0.1, 0.0]).tolist()))
    body = UsdGeom.Capsule.Define(stage, f"{CHARACTER}/Body")
    body.CreateRadiusAttr(0.16)
    body.CreateHeightAttr(0.2)
    body.CreateAxisAttr(UsdGeom.Tokens.z)
    body.CreateDisplayColorAttr([Gf.Vec3f(0.6, 0.6, 0.62)])
    limbs = {
        "LeftHand": (0.25, 0.1, 0.3), "RightHand": (-0.25, 0.1, 0.3),
        "LeftFoot": (0.2, -0.35, -0.1), "RightFoot": (-0.2, -0.35, -0.1),
    }
    for name, offset in limbs.items():
        limb = UsdGeom.Sphere.Define(stage, Sdf.Path(CHARACTER).AppendChild(name))
        limb.CreateRadiusAttr(0.04)
        limb.AddTranslateOp().Set(Gf.Vec3d(*offset))


def _camera(stage, variation):
    """A 35 mm camera following the ball's keys, smoothed, from 6 units away."""
    frames, centres = ball_keys(variation=variation)
    every = np.arange(FIRST, variation.last + 1, dtype=float)
    path = np.stack([np.interp(every, frames, centres[:, k]) for k in range(3)], axis=1)
    kernel = np.exp(-0.5 * (np.arange(-12, 13) / 6.0) ** 2)
    padded = np.pad(path, ((12, 12), (0, 0)), mode="edge")
    smooth = np.stack([np.convolve(padded[:, k], kernel / kernel.sum(), mode="valid")
                       for k in range(3)], axis=1)
    camera = UsdGeom.Camera.Define(stage, CAMERA)
    camera.CreateFocalLengthAttr(35.0)
    camera.CreateHorizontalApertureAttr(36.0)
    camera.CreateVerticalApertureAttr(27.0)
    camera.CreateClippingRangeAttr(Gf.Vec2f(0.1, 1000.0))
    op = camera.AddTransformOp()
    for t, target in zip(every, smooth, strict=True):
        eye = target + [2.5, 3.0, 5.0]
        op.Set(Gf.Matrix4d(look_at(eye, target, (0.0, 1.0, 0.0)).tolist()), Usd.TimeCode(t))
