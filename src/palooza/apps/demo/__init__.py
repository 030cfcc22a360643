"""``palooza demo``: an embedded shot (:mod:`.scene`) and the job that runs every tool
on it (:mod:`.run`)."""

from palooza.apps.demo.run import run
from palooza.apps.demo.scene import build

__all__ = ["build", "run"]
