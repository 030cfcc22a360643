"""A shot's cameras: the ``UsdGeom.Camera`` prims and their animated view.

What the software renderer (``palooza render``) looks through when the shot has a
camera; the viewer lists the same prims in its camera menu.
"""

import numpy as np
from numpy.typing import ArrayLike
from pxr import Usd, UsdGeom

from palooza.errors import PaloozaError
from palooza.usd.stage import require_prim, world_matrices


def shot_cameras(stage: Usd.Stage) -> list[str]:
    """Paths of the stage's ``UsdGeom.Camera`` prims, in stage order."""
    return [str(p.GetPath()) for p in stage.Traverse() if p.IsA(UsdGeom.Camera)]


def camera_views(stage: Usd.Stage, path: str, frames: ArrayLike
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The camera at ``path`` over ``frames``: ``(camera_to_world (F, 4, 4), tan_half_width
    (F,), aspect (F,))``, matrices in USD's row-vector convention with the camera looking
    down its local -Z, ``tan_half_width`` the tangent of half the horizontal field of
    view (horizontalAperture / 2 / focalLength), ``aspect`` the aperture's width over
    height. Orthographic cameras are refused."""
    prim = require_prim(stage, path, "Camera", "a UsdGeom.Camera")
    camera = UsdGeom.Camera(prim)
    frames = np.asarray(frames, dtype=float)
    tan_half = np.empty(len(frames))
    aspect = np.empty(len(frames))
    for i, t in enumerate(frames):
        code = Usd.TimeCode(float(t))
        if camera.GetProjectionAttr().Get(code) != UsdGeom.Tokens.perspective:
            raise PaloozaError(f"{path} is not a perspective camera")
        width = float(camera.GetHorizontalApertureAttr().Get(code))
        height = float(camera.GetVerticalApertureAttr().Get(code))
        focal = float(camera.GetFocalLengthAttr().Get(code))
        if not (width > 0 and height > 0 and focal > 0):
            raise PaloozaError(f"{path}: aperture and focal length must be positive")
        tan_half[i] = 0.5 * width / focal
        aspect[i] = width / height
    matrices = world_matrices(prim, frames)
    # The view is the rotation and position of the camera; a scale in its transform
    # would only scale its space.
    matrices[:, :3, :3] /= np.linalg.norm(matrices[:, :3, :3], axis=2, keepdims=True)
    return matrices, tan_half, aspect
