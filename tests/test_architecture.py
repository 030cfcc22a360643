"""The code layout's rules hold: layers import only downwards (import-linter contracts in
pyproject.toml), and the numeric core runs where USD and the CLI libraries are absent
(inside Blender, on a farm worker)."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).parents[1]
NUMERIC = ("palooza.geometry", "palooza.polymesh", "palooza.rolling", "palooza.rig",
           "palooza.orient", "palooza.cycle", "palooza.walkcycle", "palooza.subdiv",
           "palooza.dent")
FRONT_END_LIBRARIES = ("pxr", "click", "rich", "matplotlib")


def test_the_import_linter_contracts_are_kept():
    lint = Path(sys.executable).with_name("lint-imports")
    result = subprocess.run([str(lint), "--config", str(ROOT / "pyproject.toml")],
                            capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "broken" not in result.stdout.lower().replace("0 broken", "")


@pytest.mark.parametrize("module", NUMERIC)
def test_numeric_packages_import_with_usd_and_the_cli_libraries_absent(module):
    blocked = "; ".join(f"sys.modules[{name!r}] = None" for name in FRONT_END_LIBRARIES)
    code = f"import sys; {blocked}; import {module}; print(sorted({module}.__all__))"
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip().startswith("[")


def test_the_public_api_is_at_package_level():
    from palooza.dent import Puller, pull
    from palooza.rolling import Roller, roll
    from palooza.shot import roll_shot, roll_stage
    from palooza.subdiv import LimitSurface, Mesh
    from palooza.usd import open_stage, subdiv_mesh

    for name in (Puller, pull, Roller, roll, roll_shot, roll_stage, LimitSurface, Mesh,
                 open_stage, subdiv_mesh):
        assert callable(name)
