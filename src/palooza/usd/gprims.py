"""What a viewer needs of a shot's gprims: which are drawn, their display colour, their
world bounds, and the prims under a character whose names match a pattern.
"""

from __future__ import annotations

import re
from collections.abc import Collection, Iterable, Iterator, Sequence
from typing import Any

import numpy as np
from numpy.typing import NDArray
from pxr import Usd, UsdGeom


def is_a(prim: Usd.Prim, schema: str) -> bool:
    """Whether ``prim`` is valid and of the UsdGeom schema named ``schema`` ("Sphere", ...)."""
    return bool(prim) and prim.IsValid() and prim.IsA(getattr(UsdGeom, schema))


def visible_gprims(prim: Usd.Prim, type_names: Collection[str]) -> list[Usd.Prim]:
    """The prims at and below ``prim`` whose type is in ``type_names`` and that are not
    invisible (visibility computed through their ancestors)."""
    return [p for p in Usd.PrimRange(prim) if p.GetTypeName() in type_names
            and UsdGeom.Imageable(p).ComputeVisibility() != UsdGeom.Tokens.invisible]


def display(prim: Usd.Prim, default: Iterable[float]) -> tuple[list[float], float]:
    """The gprim's first displayColor (else ``default``) and displayOpacity (else 1)."""
    gprim = UsdGeom.Gprim(prim)
    color, opacity = gprim.GetDisplayColorAttr(), gprim.GetDisplayOpacityAttr()
    color = color.Get() if color and color.HasAuthoredValue() else None
    opacity = opacity.Get() if opacity and opacity.HasAuthoredValue() else None
    return (
        [float(x) for x in color[0]] if color else list(default),
        float(opacity[0]) if opacity else 1.0,
    )


def attributes(prim: Usd.Prim, names: Iterable[str], time: float) -> dict[str, Any]:
    """``{name: value}`` of the prim's attributes ``names`` at ``time`` (None where unset)."""
    code = Usd.TimeCode(float(time))
    return {name: prim.GetAttribute(name).Get(code) for name in names}


def named_descendants(prim: Usd.Prim, pattern: re.Pattern[str]) -> list[Usd.Prim]:
    """Imageable descendants of ``prim`` whose name matches the regular expression
    ``pattern``, outermost only (a match inside a match is left out)."""
    def ancestors(p: Usd.Prim) -> Iterator[Usd.Prim]:
        p = p.GetParent()
        while p and p != prim:
            yield p
            p = p.GetParent()

    return [p for p in Usd.PrimRange(prim) if p != prim and pattern.search(p.GetName())
            and p.IsA(UsdGeom.Imageable)
            and not any(pattern.search(a.GetName()) for a in ancestors(p))]


def lowest_points(prim: Usd.Prim, frames: Sequence[float] | NDArray[np.float64],
                  axis: int) -> NDArray[np.float64]:
    """(F, 3) centre of the bottom of the prim's world bounding box (default and render
    purposes) at each frame; ``axis`` is the up axis's index."""
    out = np.empty((len(frames), 3))
    for i, t in enumerate(frames):
        cache = UsdGeom.BBoxCache(
            Usd.TimeCode(float(t)), [UsdGeom.Tokens.default_, UsdGeom.Tokens.render]
        )
        box = cache.ComputeWorldBound(prim).ComputeAlignedRange()
        lo, hi = np.array(box.GetMin()), np.array(box.GetMax())
        out[i] = 0.5 * (lo + hi)
        out[i, axis] = lo[axis]
    return out
