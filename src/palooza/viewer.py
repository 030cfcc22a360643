"""``palooza.viewer``, as earlier releases named it: the viewer front-end, which lives in
:mod:`palooza.apps.viewer`."""

from palooza.apps.viewer import ViewerServer, bundle_files, export_scene

__all__ = ["ViewerServer", "bundle_files", "export_scene"]
