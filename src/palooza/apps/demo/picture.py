"""The demo's picture: the ball's path from above, its rolling shown by a marked point.

A point fixed on the ball's surface (at the top at the first frame) is drawn at regular
frames; rolling without slipping makes it cycle over and under as the ball travels.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from typing import TypeVar

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from numpy.typing import NDArray  # noqa: E402

from palooza.geometry import quaternion as quat  # noqa: E402
from palooza.io.atomic import atomic_path  # noqa: E402

PathT = TypeVar("PathT", bound=str | os.PathLike[str])


def render(path: PathT, centres: NDArray[np.float64], orientations: NDArray[np.float64],
           radius: float, up: NDArray[np.float64],
           guides: Iterable[tuple[str, NDArray[np.float64]]] = (), every: int = 4) -> PathT:
    """Write a PNG: path from above (x, z) with the marked point, and its height over time."""
    marker = centres + radius * quat.rotate(orientations, up)
    fig, (top, side) = plt.subplots(1, 2, figsize=(11, 4.6), width_ratios=(1.2, 1))
    top.plot(centres[:, 0], centres[:, 2], color="0.4", lw=1, label="ball centre")
    picked = slice(None, None, every)
    for c, m in zip(centres[picked], marker[picked], strict=True):
        top.add_patch(plt.Circle((c[0], c[2]), radius, fill=False, lw=0.5, color="0.7"))
        top.plot([c[0], m[0]], [c[2], m[2]], color="tab:red", lw=0.8)
    top.scatter(marker[picked, 0], marker[picked, 2], s=10, color="tab:red",
                label="marked surface point", zorder=3)
    for name, track in guides:
        top.plot(track[:, 0], track[:, 2], lw=0.8, label=name)
    top.set_aspect("equal")
    top.set_title("Ball path from above")
    top.set_xlabel("x")
    top.set_ylabel("z")
    top.legend(loc="upper left", fontsize=7)
    height = (marker - centres) @ up / radius
    side.plot(np.arange(len(height)), height, color="tab:red")
    side.set_title("Marked point height above centre (radii)")
    side.set_xlabel("frame index")
    side.set_ylim(-1.1, 1.1)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return path
