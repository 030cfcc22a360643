"""The embedded demo shot: a Y-up terrain stand-in, a keyed ball path, a character and a
camera.

The terrain is a coarse polygon stand-in meant to be Catmull-Clark subdivided (so its
limit surface sits below it where it is convex), the ball is keyed at a few frames,
the character stand-in has hand and foot locators for the rig's guides, and the camera
tracks the ball from behind and above.
"""

import os

import numpy as np
from pxr import Gf, Sdf, Usd, UsdGeom

from palooza.geometry.raster import look_at
from palooza.io.atomic import atomic_path

BALL = "/World/Ball"
GROUND = "/World/Ground"
CHARACTER = "/World/Rhino"
CAMERA = "/World/TrackingCamera"
LIMBS = ("LeftHand", "RightHand", "LeftFoot", "RightFoot")
BALL_RADIUS = 0.5
FIRST, LAST = 1, 96


def terrain_height(x, z):
    """Height of the stand-in's vertices: gentle hills over a plane at y = 0."""
    return 0.25 * np.sin(0.35 * x) * np.cos(0.3 * z) + 0.1 * np.sin(0.9 * x + 0.4 * z)


def grid(n=40, size=20.0):
    """Points (n+1)^2 and quad faces of an n x n terrain stand-in centred at the origin."""
    s = np.linspace(-size / 2, size / 2, n + 1)
    x, z = np.meshgrid(s, s, indexing="xy")
    points = np.stack((x, terrain_height(x, z), z), axis=-1).reshape(-1, 3)
    i, j = np.meshgrid(np.arange(n), np.arange(n), indexing="xy")
    v = (j * (n + 1) + i).ravel()
    # Counter-clockwise seen from +Y (rightHanded orientation, normals up).
    faces = np.stack((v, v + n + 1, v + n + 2, v + 1), axis=1)
    return points, faces


def ball_keys(every=8):
    """(frame, centre) keys every ``every`` frames along an S-shaped path across the
    terrain, resting on the stand-in's vertex heights."""
    frames = np.append(np.arange(FIRST, LAST, every), LAST).astype(float)
    s = (frames - FIRST) / (LAST - FIRST)
    x = -7.0 + 14.0 * s
    z = 6.0 * np.sin(2.0 * np.pi * (s - 0.5)) * (1.0 - 0.3 * s)
    y = terrain_height(x, z) + BALL_RADIUS
    return frames, np.stack((x, y, z), axis=1)


def build(path: str | os.PathLike) -> str | os.PathLike:
    """Write the demo shot to ``path`` (atomically) and return the path."""
    stage = Usd.Stage.CreateInMemory()
    UsdGeom.SetStageUpAxis(stage, UsdGeom.Tokens.y)
    UsdGeom.SetStageMetersPerUnit(stage, 1.0)
    stage.SetTimeCodesPerSecond(24.0)
    stage.SetStartTimeCode(FIRST)
    stage.SetEndTimeCode(LAST)
    world = UsdGeom.Xform.Define(stage, "/World")
    stage.SetDefaultPrim(world.GetPrim())
    _ground(stage)
    _ball(stage)
    _character(stage)
    _camera(stage)
    with atomic_path(path) as tmp:
        stage.GetRootLayer().Export(str(tmp))
    return path


def _ground(stage):
    points, faces = grid()
    mesh = UsdGeom.Mesh.Define(stage, GROUND)
    mesh.CreatePointsAttr([Gf.Vec3f(*p) for p in points.tolist()])
    mesh.CreateFaceVertexCountsAttr([4] * len(faces))
    mesh.CreateFaceVertexIndicesAttr(faces.ravel().tolist())
    mesh.CreateSubdivisionSchemeAttr(UsdGeom.Tokens.catmullClark)
    mesh.CreateDisplayColorAttr([Gf.Vec3f(0.45, 0.55, 0.35)])


def _ball(stage):
    ball = UsdGeom.Sphere.Define(stage, BALL)
    ball.CreateRadiusAttr(BALL_RADIUS)
    ball.CreateDisplayColorAttr([Gf.Vec3f(0.7, 0.85, 1.0)])
    ball.CreateDisplayOpacityAttr([0.3])
    op = ball.AddTranslateOp()
    for frame, centre in zip(*ball_keys(), strict=True):
        op.Set(Gf.Vec3d(*centre.tolist()), Usd.TimeCode(float(frame)))


def _character(stage):
    frames, centres = ball_keys()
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


def _camera(stage):
    """A 35 mm camera following the ball's keys, smoothed, from 6 units away."""
    frames, centres = ball_keys()
    every = np.arange(FIRST, LAST + 1, dtype=float)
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
