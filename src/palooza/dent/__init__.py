"""Dent pulling (the talk's section 4): remove skinning dents without widening them.

:func:`pull` is the one-frame entry point and :class:`Puller` the set-up-once form for
animated frames; the methods live in :mod:`.fairing` (the default), :mod:`.geodesic`
(the talk's method) and :mod:`.baselines`.
"""

from palooza.dent.pull import DEFAULT, METHODS, Puller, pull

__all__ = ["DEFAULT", "METHODS", "Puller", "pull"]
