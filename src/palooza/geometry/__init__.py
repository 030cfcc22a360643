"""Shared math over numpy arrays: quaternions, aim frames, sphere coordinates, paths."""

from palooza.geometry import frames, path, quaternion, sphere

__all__ = ["frames", "path", "quaternion", "sphere"]
