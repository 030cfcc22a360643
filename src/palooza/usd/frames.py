"""Frame ranges (``A-B[xSTEP]``): which time codes a job solves on and which it writes.

A job whose result depends on earlier frames (rolling, aiming, cycles, guides) solves
on every frame of the shot plus the range's own samples and writes only the range, so
a range's values are the full run's values on those frames; a per-frame job (contact,
float heights) solves on the range alone.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Self, overload

import numpy as np
from numpy.typing import ArrayLike, NDArray

from palooza.errors import PaloozaError

_NUMBER = r"-?\d+(?:\.\d*)?"
_FORM = re.compile(rf"^\s*({_NUMBER})\s*(?:-\s*({_NUMBER}))?\s*(?:x\s*(\d+(?:\.\d*)?))?\s*$")
_DIGITS = 9  # time codes are compared after rounding to this many decimals
Times = Sequence[float] | NDArray[np.float64]


@dataclass(frozen=True)
class FrameRange:
    """Time codes ``start, start + step, ...`` up to ``end`` (inclusive)."""

    start: float
    end: float
    step: float = 1.0

    @classmethod
    def parse(cls, text: str) -> Self:
        """``"A-B"``, ``"A-BxSTEP"`` (``x0.5`` for sub-frames) or ``"A"``."""
        match = _FORM.match(str(text))
        if match is None:
            raise PaloozaError(f"bad frame range {text!r}: expected A-B or A-BxSTEP")
        start = float(match[1])
        end = float(match[2]) if match[2] is not None else start
        step = float(match[3]) if match[3] is not None else 1.0
        if end < start:
            raise PaloozaError(f"bad frame range {text!r}: end before start")
        if not step > 0.0:
            raise PaloozaError(f"bad frame range {text!r}: the step must be positive")
        return cls(start, end, step)

    @overload
    @classmethod
    def of(cls, value: FrameRange | str) -> FrameRange: ...

    @overload
    @classmethod
    def of(cls, value: None) -> None: ...

    @classmethod
    def of(cls, value: FrameRange | str | None) -> FrameRange | None:
        """A FrameRange from a FrameRange, its text form, or None (None)."""
        return value if value is None or isinstance(value, FrameRange) else cls.parse(value)

    def __str__(self) -> str:
        text = f"{self.start:g}-{self.end:g}"
        return text if self.step == 1.0 else f"{text}x{self.step:g}"

    @property
    def subframes(self) -> bool:
        """Whether any sample falls between whole frames."""
        return not (self.start.is_integer() and self.step.is_integer())

    def times(self) -> NDArray[np.float64]:
        """(n,) the range's time codes."""
        n = math.floor((self.end - self.start) / self.step + 1e-9) + 1
        steps: NDArray[np.float64] = self.start + self.step * np.arange(n, dtype=np.float64)
        return np.round(steps, _DIGITS)

    def within(self, natural: Times, what: str) -> NDArray[np.float64]:
        """The range's times, checked to lie in the ``natural`` frames' span."""
        times = self.times()
        if times[0] < natural[0] or times[-1] > natural[-1]:
            raise PaloozaError(f"frames {self} reach outside {what}'s animated frames "
                               f"{natural[0]:g}-{natural[-1]:g}")
        return times

    def solve(self, natural: Times, what: str,
              history: bool = True) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
        """``(times, written)``: the time codes to solve on and the mask of those to write.

        history: the job depends on earlier frames, so it solves on every ``natural``
        frame as well as on the range's samples; else on the range's samples alone.
        """
        times = self.within(natural, what)
        solved = np.union1d(np.round(natural, _DIGITS), times) if history else times
        return solved, np.isin(solved, times)

    def pick(self, times: ArrayLike, what: str) -> NDArray[np.bool_]:
        """Mask of the given sample ``times`` that the range names (no new samples)."""
        times = np.asarray(times, dtype=float)
        mask = np.isin(np.round(times, _DIGITS), self.times())
        if not mask.any():
            raise PaloozaError(f"frames {self} name none of {what}'s samples "
                               f"({times[0]:g}-{times[-1]:g})")
        return mask
