"""palooza as a Blender extension: the talk's tools in the 3D view (sidebar tab
"palooza"), as operators with undo over palooza's numeric core.

A front-end like the command line: it turns Blender objects into arrays, calls
:mod:`palooza.rolling`, :mod:`palooza.rig`, :mod:`palooza.orient`,
:mod:`palooza.cycle`, :mod:`palooza.subdiv` and :mod:`palooza.dent`, and writes the
results back. The palooza package and the wheels it needs ship inside the extension.
"""

import bpy

from . import handlers, operators, panel, properties

_CLASSES = properties.CLASSES + operators.CLASSES + panel.CLASSES


def register():
    for cls in _CLASSES:
        bpy.utils.register_class(cls)
    properties.register()
    handlers.register()


def unregister():
    handlers.unregister()
    properties.unregister()
    for cls in reversed(_CLASSES):
        bpy.utils.unregister_class(cls)
