"""Options and parsing shared by the commands: the shot argument, prim and output
options, numbers, frame ranges and vectors, each declared once.

Every number a user types goes through :func:`number` (a ``--option`` through the
:class:`Number` click type, a number inside a vector or guide through the function), so
NaN, infinities and out-of-range values are refused the same way in every command,
before any work starts.
"""

import math

import click
import numpy as np

from palooza.errors import PaloozaError


def _problem(text, kind, minimum, above):
    """``(value, None)`` for a good number, else ``(None, what is wrong with it)``."""
    try:
        value = kind(text)
    except (TypeError, ValueError, OverflowError):
        value = None
    good = value is not None and math.isfinite(value) and \
        (minimum is None or value >= minimum) and (above is None or value > above)
    if good:
        return value, None
    noun = "whole number" if kind is int else "number"
    if above == 0:
        wanted = f"a positive {noun}"
    elif above is not None:
        wanted = f"a finite {noun} > {above:g}"
    elif minimum is not None:
        wanted = f"a finite {noun} >= {minimum:g}"
    else:
        wanted = f"a finite {noun}"
    return None, f"must be {wanted} (got {text!r})"


def number(text, what, kind=float, minimum=None, above=None):
    """``text`` as a finite ``kind`` (float or int), at least ``minimum`` and greater than
    ``above`` where given; bad input naming ``what`` otherwise."""
    value, problem = _problem(text, kind, minimum, above)
    if problem:
        raise PaloozaError(f"{what} {problem}")
    return value


class Number(click.ParamType):
    """A click option type: a finite float (or int) in a range, checked as by
    :func:`number`; a bad value is a usage error naming the option."""

    def __init__(self, kind=float, minimum=None, above=None):
        self.kind, self.minimum, self.above = kind, minimum, above
        self.name = "integer" if kind is int else "number"

    def convert(self, value, param, ctx):
        value, problem = _problem(value, self.kind, self.minimum, self.above)
        if problem:
            self.fail(problem, param, ctx)
        return value


FINITE = Number()
POSITIVE = Number(above=0.0)
NON_NEGATIVE = Number(minimum=0.0)
COUNT = Number(int, minimum=1)


def parse_ranges(text, frames):
    """Mask over ``frames`` of the frames listed in ``text`` such as ``"30-45,80-90,100"``."""
    mask = np.zeros(len(frames), dtype=bool)
    if not text:
        return mask
    for part in text.split(","):
        part = part.strip()
        lo, _, hi = part.partition("-")
        lo = number(lo, f"bad frame range {part!r}: A")
        hi = number(hi, f"bad frame range {part!r}: B") if hi else lo
        if hi < lo:
            raise PaloozaError(f"bad frame range {part!r}: end before start")
        mask |= (frames >= lo) & (frames <= hi)
    return mask


def parse_numbers(text, what, count):
    """``count`` finite numbers from ``"a,b,..."``."""
    parts = text.split(",")
    if len(parts) != count:
        raise PaloozaError(f"{what} must be {('two', 'three')[count - 2]} finite numbers "
                           f"separated by commas (got {text!r})")
    return [number(p, what) for p in parts]


def parse_vector(text, name):
    """A 3-vector from ``"x,y,z"``."""
    return np.array(parse_numbers(text, name, 3))


def parse_axis(text, name):
    """A unit 3-vector from an axis such as ``"+Z"`` / ``"-x"`` or from ``"x,y,z"``."""
    axes = {"X": 0, "Y": 1, "Z": 2}
    token = text.strip().upper()
    if token.lstrip("+-") in axes and len(token) <= 2:
        v = np.zeros(3)
        v[axes[token[-1]]] = -1.0 if token.startswith("-") else 1.0
        return v
    v = parse_vector(text, name)
    if not np.abs(v).max() > 0.0:
        raise PaloozaError(f"{name} must not be zero (got {text!r})")
    v = v / np.abs(v).max()  # first to order 1, so the norm cannot overflow
    return v / np.linalg.norm(v)


OUTPUT_LAYER = click.option("-o", "--output", required=True, type=click.Path(dir_okay=False),
                            help="Output layer (.usda/.usdc); it sublayers SHOT.")
BALL_RADIUS = click.option("--radius", type=POSITIVE, default=None,
                           help="Ball radius in stage units; default: the UsdGeom.Sphere's "
                                "radius.")
AIR_TOLERANCE = click.option("--tolerance", type=NON_NEGATIVE, default=None,
                             help="With a ground: gaps above this are air time (stage units); "
                                  "default: 1.5 x the stand-in's largest float over the limit "
                                  "surface.")
MIN_SPEED = click.option("--min-speed", type=NON_NEGATIVE, default=None,
                         help="Hold below this speed (units per frame).")
SHOT = click.argument("shot", type=click.Path(dir_okay=False))
PRIM = click.option("--prim", required=True, help="Prim path of the character.")
STRIDE = click.option("--stride", type=POSITIVE, required=True,
                      help="Distance travelled in one full cycle (two steps), stage units.")
CYCLE_LENGTH = click.option("--cycle-length", type=POSITIVE, required=True,
                            help="Frames in one full cycle.")
