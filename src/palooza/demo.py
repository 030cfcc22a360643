"""``palooza.demo``, as earlier releases named it: the demo front-end, which lives in
:mod:`palooza.apps.demo`."""

from palooza.apps.demo import build, run

__all__ = ["build", "run"]
