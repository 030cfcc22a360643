"""palooza: the production tools of Disney's *Rhino-Palooza* talk for OpenUSD pipelines.

The code is in layers; each imports only from the layers below it (checked by the
import-linter contracts in ``pyproject.toml``):

1. Front-ends, :mod:`palooza.apps`: the command line, the browser viewer, the demo, the
   Blender add-on. They turn their application's objects into arrays or an open stage
   and call the layers below; no solver logic lives in them.
2. Jobs, :mod:`palooza.shot`: one per tool, each with a stage form (``roll_stage``, ...)
   that reads an open ``Usd.Stage`` and authors into its edit target, and a path form
   (``roll_shot``, ...) that writes a new layer over a shot file.
3. Scene I/O, :mod:`palooza.usd`: the only package that reads ``UsdGeom`` (meshes,
   transforms, the ground, the walk-cycle asset) and writes layers.
4. File I/O, :mod:`palooza.io`: atomic writes, mesh files, progress bars.
5. The numeric core, on plain numpy arrays, with no ``pxr``, click, rich, matplotlib or
   web server: :mod:`palooza.rolling`, :mod:`palooza.rig` (the hamster ball),
   :mod:`palooza.orient`, :mod:`palooza.cycle`, :mod:`palooza.walkcycle` (path tools),
   :mod:`palooza.subdiv` (limit surfaces and queries), :mod:`palooza.dent` (dent
   pulling), over :mod:`palooza.polymesh` (polygon-mesh checks, triangulation),
   :mod:`palooza.geometry` (quaternions, frames, paths) and
   :mod:`palooza.errors` (:class:`PaloozaError`, the one error type for bad input).
"""

from palooza.errors import PaloozaError

__all__ = ["PaloozaError"]
__version__ = "0.1.0"
