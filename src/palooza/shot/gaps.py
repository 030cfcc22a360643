"""Contact gaps: how far the ball and the character's feet are from the ground's
Catmull-Clark limit surface on every frame (positive: floating above it). The viewer
shows them in its contact panel, ``palooza render`` colours them on the contact sheet.
"""

from __future__ import annotations

import re
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from pxr import Usd

from palooza.usd import gprims
from palooza.usd.ground import Ground
from palooza.usd.stage import Times, require_prim, sphere_radii, world_positions

FOOT_NAME = re.compile(r"foot|feet|toe|paw|hoof|sole", re.IGNORECASE)


@dataclass(frozen=True)
class Contact:
    """A sphere (the ball) or a point (radius 0: a foot's lowest point) per frame."""

    name: str
    centre: np.ndarray
    radius: np.ndarray
    prim: Any = None  # the Usd.Prim it was read from


def contact_targets(stage: Usd.Stage, frames: Times, ball: Usd.Prim | None,
                    character: Usd.Prim | None, paths: Iterable[str] | None,
                    up: ArrayLike) -> list[Contact]:
    """The shot's contacts: the ball (a UsdGeom.Sphere) and each foot prim.

    paths: explicit prim paths whose lowest point touches the ground; default: the
    character's descendants named like feet (foot, toe, paw, ...).
    """
    out = []
    if ball is not None and gprims.is_a(ball, "Sphere"):
        out.append(
            Contact(ball.GetName(), world_positions(ball, frames), sphere_radii(ball, frames),
                    ball)
        )
    if paths:
        feet = [require_prim(stage, p, "Imageable") for p in paths]
    elif character:
        feet = gprims.named_descendants(character, FOOT_NAME)
    else:
        feet = []
    axis = int(np.argmax(up))
    for foot in feet:
        out.append(
            Contact(foot.GetName(), gprims.lowest_points(foot, frames, axis),
                    np.zeros(len(frames)), foot)
        )
    return out


def limit_gaps(ground: Ground, frames: ArrayLike, contact: Contact, up: ArrayLike
               ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Per frame: the contact's point nearest the ground, its closest limit point, the gap.

    ground: a :class:`palooza.usd.ground.Ground` (the limit surface in world space,
    animated or not). The gap is the signed distance from the centre to the surface
    (positive on the side of ``up``) minus the radius: positive means floating,
    negative means sinking in.
    """
    hit = ground.closest_point(frames, contact.centre)
    normal = hit.normal * np.where((hit.normal @ up) < 0, -1.0, 1.0)[:, None]
    offset = contact.centre - hit.point
    side = np.where((offset * normal).sum(1) < 0, -1.0, 1.0)
    gap = side * hit.distance - contact.radius
    return contact.centre - contact.radius[:, None] * normal, hit.point, gap
