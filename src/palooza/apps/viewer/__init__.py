"""The interactive viewer: exports a shot's ground patches, actors and contact gaps for
the browser bundle (built from ``viewer/`` into ``static/``) and serves them locally.
"""

from palooza.apps.viewer.scene import export_scene
from palooza.apps.viewer.server import ViewerServer, bundle_files

__all__ = ["ViewerServer", "bundle_files", "export_scene"]
