"""palooza: the production tools of Disney's *Rhino-Palooza* talk for OpenUSD pipelines.

One module or subpackage per tool: :mod:`palooza.rolling` and :mod:`palooza.rig` (the
hamster ball), :mod:`palooza.orient` and :mod:`palooza.cycle` (path tools),
:mod:`palooza.subdiv` (limit surfaces and ground contact), :mod:`palooza.apps.viewer`,
:mod:`palooza.dent`; shared math in :mod:`palooza.geometry`, scene I/O in
:mod:`palooza.usd`, shot-level jobs in :mod:`palooza.shot`.
"""

from palooza.errors import PaloozaError

__all__ = ["PaloozaError"]
__version__ = "0.1.0"
