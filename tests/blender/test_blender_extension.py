"""The built extension: it validates with Blender's own tool, installs through Blender's
installer into the user repository (with its wheels), registers the scripting contract,
and disables and re-enables cleanly."""

import os
import subprocess
import sys
import tomllib
import zipfile
from pathlib import Path

import addon_utils
import bpy
import pytest

import palooza

from .conftest import ZIP

MODULE = "bl_ext.user_default.palooza"
OPERATORS = ("roll_setup", "roll_bake", "roll_clear", "rig_setup", "aim_setup", "cycle_link",
             "retime", "snap_to_ground", "float_report", "dent_pull")
BLENDER_EXT = Path(bpy.utils.system_resource('SCRIPTS'), "addons_core", "bl_pkg", "cli",
                   "blender_ext.py")


def manifest():
    with zipfile.ZipFile(ZIP) as z:
        return tomllib.loads(z.read("blender_manifest.toml").decode())


def test_zip_passes_blenders_extension_validation():
    result = subprocess.run([sys.executable, str(BLENDER_EXT), "validate", str(ZIP)],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr


def test_manifest_declares_an_add_on_for_the_blender_tested():
    m = manifest()
    assert (m["schema_version"], m["id"], m["type"]) == ("1.0.0", "palooza", "add-on")
    assert m["license"] == ["SPDX:GPL-3.0-or-later"]
    assert tuple(int(x) for x in m["blender_version_min"].split(".")) == bpy.app.version
    with zipfile.ZipFile(ZIP) as z:
        names = set(z.namelist())
    linux = [w for w in m["wheels"] if "manylinux" in w or "none-any" in w]
    assert {w[2:] for w in linux} <= names  # this platform's wheels travel in its zip
    assert any("scipy" in w for w in linux) and any("potpourri3d" in w for w in linux)


def test_installer_put_the_extension_and_its_wheels_in_the_user_repository(extension):
    assert extension == {'FINISHED'}
    assert MODULE in bpy.context.preferences.addons
    user = Path(os.environ["BLENDER_USER_RESOURCES"]).resolve()
    assert user in Path(sys.modules[MODULE].__file__).resolve().parents
    assert user in Path(palooza.__file__).resolve().parents  # from its wheel, not src/


def test_every_operator_of_the_scripting_contract_is_registered(extension):
    for name in OPERATORS:
        assert getattr(bpy.ops.palooza, name).get_rna_type().identifier == f"PALOOZA_OT_{name}"
        assert 'UNDO' in getattr(bpy.types, f"PALOOZA_OT_{name}").bl_options
    assert hasattr(bpy.types, "PALOOZA_PT_tools")


def test_dent_methods_offered_are_palooza_dents():
    from palooza import dent

    offered = [m for m, *_ in sys.modules[f"{MODULE}.properties"].DENT_METHODS]
    assert offered == list(dent.METHODS) and offered[0] == dent.DEFAULT


def test_enabling_imports_no_scipy():
    """Blender's start stays light: the add-on loads scipy only when a tool needs it."""
    code = ("import bpy, addon_utils, sys; addon_utils.enable('" + MODULE + "'); "
            "print(hasattr(bpy.types, 'PALOOZA_OT_roll_setup'), "
            "sorted({m.split('.')[0] for m in sys.modules} & {'scipy', 'potpourri3d'}))")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            env=dict(os.environ))
    assert result.stdout.strip().splitlines()[-1] == "True []", result.stdout + result.stderr


@pytest.mark.usefixtures("scene")
def test_disable_removes_handlers_and_enable_restores_them():
    ours = [h for h in bpy.app.handlers.frame_change_post if h.__module__.startswith(MODULE)]
    assert ours
    addon_utils.disable(MODULE)
    assert not [h for h in bpy.app.handlers.frame_change_post
                if h.__module__.startswith(MODULE)]
    assert not hasattr(bpy.types.Object, "palooza_roll_enabled")
    assert not hasattr(bpy.types, "PALOOZA_OT_roll_setup")
    addon_utils.enable(MODULE)
    assert [h for h in bpy.app.handlers.frame_change_post if h.__module__.startswith(MODULE)]
    assert hasattr(bpy.types, "PALOOZA_OT_roll_setup")
