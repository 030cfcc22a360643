"""Options and parsing shared by the commands: the shot argument, prim and output
options, frame ranges and vectors, each declared once."""

import click
import numpy as np

from palooza.errors import PaloozaError


def parse_ranges(text, frames):
    """Mask over ``frames`` of the frames listed in ``text`` such as ``"30-45,80-90,100"``."""
    mask = np.zeros(len(frames), dtype=bool)
    if not text:
        return mask
    for part in text.split(","):
        part = part.strip()
        try:
            lo, _, hi = part.partition("-")
            lo = float(lo)
            hi = float(hi) if hi else lo
        except ValueError:
            raise PaloozaError(f"bad frame range {part!r}: expected A-B or A") from None
        if hi < lo:
            raise PaloozaError(f"bad frame range {part!r}: end before start")
        mask |= (frames >= lo) & (frames <= hi)
    return mask


def parse_vector(text, name):
    """A 3-vector from ``"x,y,z"``."""
    try:
        v = np.array([float(x) for x in text.split(",")])
    except ValueError:
        v = np.array([])
    if v.shape != (3,) or not np.all(np.isfinite(v)):
        raise PaloozaError(f"{name} must be three finite numbers x,y,z (got {text!r})")
    return v


def parse_axis(text, name):
    """A unit 3-vector from an axis such as ``"+Z"`` / ``"-x"`` or from ``"x,y,z"``."""
    axes = {"X": 0, "Y": 1, "Z": 2}
    token = text.strip().upper()
    if token.lstrip("+-") in axes and len(token) <= 2:
        v = np.zeros(3)
        v[axes[token[-1]]] = -1.0 if token.startswith("-") else 1.0
        return v
    v = parse_vector(text, name)
    if not np.linalg.norm(v) > 0.0:
        raise PaloozaError(f"{name} must not be zero (got {text!r})")
    return v / np.linalg.norm(v)


OUTPUT_LAYER = click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
                            help="Output layer (.usda/.usdc); it sublayers SHOT.")
BALL_RADIUS = click.option("--radius", type=float, default=None,
                           help="Ball radius in stage units; default: the UsdGeom.Sphere's "
                                "radius.")
AIR_TOLERANCE = click.option("--tolerance", type=float, default=None,
                             help="With a ground: gaps above this are air time (stage units); "
                                  "default: 1.5 x the stand-in's largest float over the limit "
                                  "surface.")
SHOT = click.argument("shot", type=click.Path(dir_okay=False))
PRIM = click.option("--prim", required=True, help="Prim path of the character.")
STRIDE = click.option("--stride", type=float, required=True,
                      help="Distance travelled in one full cycle (two steps), stage units.")
CYCLE_LENGTH = click.option("--cycle-length", type=float, required=True,
                            help="Frames in one full cycle.")
