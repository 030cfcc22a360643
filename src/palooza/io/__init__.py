"""File I/O shared by the jobs and front-ends: writes that never leave a half-written
file behind, and progress bars on a terminal."""

from palooza.io.atomic import atomic_path

__all__ = ["atomic_path"]
