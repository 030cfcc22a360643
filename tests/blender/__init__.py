"""The Blender suite: headless bpy tests of the extension (see conftest.py)."""
