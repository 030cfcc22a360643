"""Catmull-Clark limit surfaces with OpenUSD / OpenSubdiv semantics.

Layers, as in OpenSubdiv: subdivision rules (``rules``), topology (``topology``), patch
bases (``basis``), the patch table (``patches``, ``endcaps``, ``refine``), evaluation
(``evaluate``), queries (``queries``, ``bvh``) and patch bounds for culling
(``bounds``); :class:`Mesh` is the user-facing entry. Numeric only: no ``pxr`` here
(:func:`palooza.usd.mesh.subdiv_mesh` reads a UsdGeomMesh).
"""

from palooza.subdiv.evaluate import Evaluator
from palooza.subdiv.mesh import Mesh
from palooza.subdiv.patches import PatchTable
from palooza.subdiv.queries import Hit, LimitSurface, closest_point, raycast

__all__ = ["Evaluator", "Hit", "LimitSurface", "Mesh", "PatchTable", "closest_point", "raycast"]
