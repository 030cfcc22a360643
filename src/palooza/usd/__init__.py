"""OpenUSD scene I/O: the only package that reads ``UsdGeom`` and writes layers.

:mod:`.stage` opens shots and samples transforms, :mod:`.mesh` reads meshes,
:mod:`.ground` is a ground prim's limit surface, :mod:`.track` a prim's animated pose,
:mod:`.layer` authors results as a new layer over the input (never modified), and
:mod:`.walkcycle` writes the walk-cycle asset.
"""

from palooza.usd.ground import Ground
from palooza.usd.layer import override_stage, write_over
from palooza.usd.mesh import Polygons, polygons, subdiv_mesh
from palooza.usd.stage import open_stage, stage_info
from palooza.usd.track import Track, read_ball, read_track

__all__ = [
    "Ground",
    "Polygons",
    "Track",
    "open_stage",
    "override_stage",
    "polygons",
    "read_ball",
    "read_track",
    "stage_info",
    "subdiv_mesh",
    "write_over",
]
