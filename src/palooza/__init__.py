"""palooza: the production tools of Disney's *Rhino-Palooza* talk for OpenUSD pipelines.

Subpackages, one per tool: :mod:`palooza.rolling` and :mod:`palooza.rig` (the hamster
ball), with shared math in :mod:`palooza.geometry` and scene I/O in :mod:`palooza.usd`.
"""

from palooza.errors import PaloozaError

__all__ = ["PaloozaError"]
__version__ = "0.1.0"
