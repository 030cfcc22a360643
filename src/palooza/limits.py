"""The limits palooza works within, checked before the work starts: a memory budget for
the arrays a job will allocate, and the range of coordinates it computes with.

Jobs estimate the size of their work from their options and the input (frames,
samples, kernel widths) and call :func:`require` before allocating; past the budget
they refuse with a one-line error that names the option and the limit. The budget is
:data:`DEFAULT_BUDGET`, raised or lowered by the ``PALOOZA_MAX_MEMORY`` environment
variable or the command line's ``palooza --max-memory`` (see docs/reliability.md).
"""

from __future__ import annotations

import os
import re
from collections.abc import Sequence
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike, NDArray

from palooza.errors import PaloozaError

DEFAULT_BUDGET = 4 * 2**30
ENVIRONMENT = "PALOOZA_MAX_MEMORY"
# Beyond this, squares of differences (speeds, distances, areas) lose all precision in
# float64 long before they overflow, and float32 USD points are kilometres apart.
MAX_COORDINATE = 1e9

# What one frame of a track costs to read, solve and author (matrices, rotations, the
# USD time samples written): the unit of the estimates for per-frame jobs.
BYTES_PER_FRAME = 1024

_UNITS = {"": 1, "K": 2**10, "M": 2**20, "G": 2**30, "T": 2**40}
_override: int | None = None
Points = TypeVar("Points", bound=ArrayLike)


def parse_size(text: str | float) -> int:
    """Bytes from ``"512M"``, ``"8G"``, ``"1.5T"`` or a plain number of bytes."""
    match = re.fullmatch(r"\s*([0-9]*\.?[0-9]+)\s*([KMGT]?)(i?B)?\s*", str(text), re.I)
    if not match:
        raise PaloozaError(f"bad memory size {text!r}: expected a number with K, M, G or T")
    size = float(match[1]) * _UNITS[match[2].upper()]
    if not size > 0:
        raise PaloozaError(f"memory size must be positive (got {text!r})")
    return int(size)


def format_size(nbytes: float) -> str:
    """``nbytes`` in the largest binary unit that keeps it at least 1 (``"59.6 GiB"``)."""
    for unit in ("TiB", "GiB", "MiB", "KiB"):
        scale = _UNITS[unit[0]]
        if nbytes >= scale:
            return f"{nbytes / scale:.3g} {unit}"
    return f"{int(nbytes)} bytes"


def set_budget(nbytes: float | None) -> None:
    """Use ``nbytes`` as the budget in this process (None: back to the environment's)."""
    global _override
    _override = None if nbytes is None else int(nbytes)


def budget() -> int:
    """The memory budget in bytes: :func:`set_budget`'s, else ``PALOOZA_MAX_MEMORY``'s,
    else :data:`DEFAULT_BUDGET`."""
    if _override is not None:
        return _override
    text = os.environ.get(ENVIRONMENT)
    return DEFAULT_BUDGET if not text else parse_size(text)


def require(nbytes: float, what: str) -> None:
    """Refuse work estimated to need ``nbytes`` of memory when that exceeds the budget.

    what: the cause in the user's terms, naming the option or input, e.g.
    ``"smoothing 1e+09 (a 7e+09-frame kernel)"``.
    """
    limit = budget()
    if not nbytes <= limit:
        raise PaloozaError(f"{what} would need {format_size(nbytes)}, over the memory budget "
                           f"of {format_size(limit)} (raise it with palooza --max-memory or "
                           f"{ENVIRONMENT})")


def check_coordinates(points: Points, what: object, noun: str = "coordinate",
                      times: Sequence[float] | NDArray[Any] | None = None) -> Points:
    """Bad input unless every value of ``points`` is finite and within
    :data:`MAX_COORDINATE`; returns ``points``. The message reads "``what`` has a
    non-finite ``noun``", with the time of the bad row when ``times`` are given."""
    values = np.asarray(points, dtype=float)
    rows = values.reshape(len(values), -1) if values.ndim else values.reshape(1, 1)
    with np.errstate(invalid="ignore"):
        bad = ~(np.abs(rows) <= MAX_COORDINATE)
    if bad.any():
        row = int(np.argmax(bad.any(axis=1)))
        value = rows[row][bad[row]][0]
        at = "" if times is None else f" at time {times[row]:g}"
        kind = f"a non-finite {noun} ({value:g})" if not np.isfinite(value) else \
            f"a {noun} of {value:g}"
        raise PaloozaError(f"{what} has {kind.replace('nan', 'NaN')}{at}: palooza works "
                           f"with finite coordinates within +-{MAX_COORDINATE:g}")
    return points
