"""Dent pulling (the talk's section 4): remove skinning dents without widening them.

:func:`pull` is the one entry point; the methods live in :mod:`.fairing` (the default),
:mod:`.geodesic` (the talk's method) and :mod:`.baselines`.
"""

from palooza.dent.pull import DEFAULT, METHODS, pull

__all__ = ["DEFAULT", "METHODS", "pull"]
