"""Fixtures of the Blender suite: headless ``bpy`` (the .venv-blender of ``make test``)
with the built extension installed through Blender's own installer into a temporary
user folder, and scenes built from scratch in each test.

Run as ``.venv-blender/bin/python -m pytest --confcutdir=tests/blender tests/blender``;
under the main environment (no ``bpy``) these tests are not collected.
"""

import importlib.util
import os
import tempfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
ZIP = ROOT / "dist" / "palooza-0.1.0-linux_x64.zip"

if importlib.util.find_spec("bpy") is None:
    collect_ignore_glob = ["test_*.py"]
else:
    # Blender reads its user folders once, when bpy is imported: point them at a
    # temporary folder so the extension never lands in the real ~/.config/blender.
    os.environ["BLENDER_USER_RESOURCES"] = tempfile.mkdtemp(prefix="palooza-blender-")
    import bpy


_installed = {}


def install():
    """Install and enable the extension from the zip, as a user would."""
    if not ZIP.exists():
        raise pytest.UsageError(f"{ZIP} is missing: run `make blender`")
    _installed["result"] = bpy.ops.extensions.package_install_files(
        filepath=str(ZIP), repo="user_default", enable_on_install=True)


def pytest_configure(config):
    """Install before the test modules (which import the palooza the extension
    carries) are collected."""
    if importlib.util.find_spec("bpy") is not None:
        install()


@pytest.fixture(scope="session")
def extension():
    """The installer's result."""
    return _installed["result"]


@pytest.fixture
def scene(extension):
    """An empty scene with frames 1..60 and the extension enabled."""
    bpy.ops.wm.read_homefile(use_empty=True)
    s = bpy.context.scene
    s.frame_start, s.frame_end = 1, 60
    s.frame_set(1)
    return s
