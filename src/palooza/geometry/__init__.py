"""Shared math over numpy arrays: quaternions, aim frames, sphere coordinates, paths,
a software z-buffer (``raster``) and triangle meshes of USD's implicit gprims
(``shapes``). Submodules load on first use (``path`` brings scipy, which a Blender
add-on should not pay for at start)."""

__all__ = ["frames", "path", "quaternion", "raster", "shapes", "sphere"]
