"""The public API is annotated (the package ships ``py.typed``): every public function,
class and method of every public module has annotated parameters and returns, and mypy
finds no error in the annotated code."""

import functools
import importlib
import inspect
import subprocess
import sys
from pathlib import Path

import pytest

import palooza

ROOT = Path(__file__).parents[1]
SOURCE = Path(palooza.__file__).parent

# Modules left out of the walk, each with the reason; keep this list short.
EXCLUDED = {
    "palooza.apps.cli": "command-line internals: click commands, no Python API",
    "palooza.apps.blender": "imports bpy (runs inside Blender only); Blender calls it, not users",
}


def public_modules():
    """Every module of the package with no ``_`` in its dotted name, less the exclusions.

    Read from the source tree, not with pkgutil on ``palooza.__path__``: see MODULES."""
    names = []
    for path in sorted(SOURCE.rglob("*.py")):
        parts = ("palooza", *path.relative_to(SOURCE).with_suffix("").parts)
        names.append(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return [name for name in names
            if not any(part.startswith("_") for part in name.split("."))
            and not any(name == e or name.startswith(e + ".") for e in EXCLUDED)]


# Imported once, at collection.
MODULES = {name: importlib.import_module(name) for name in public_modules()}


def written_here(function):
    """Whether palooza's source defines the function (not dataclass or namedtuple code)."""
    return Path(function.__code__.co_filename).is_relative_to(SOURCE)


def methods(cls):
    """The methods a class defines, its properties' accessors and wrapped methods too."""
    for attr, member in vars(cls).items():
        if isinstance(member, staticmethod | classmethod):
            member = member.__func__
        if isinstance(member, functools.cached_property):
            member = member.func
        accessors = ((member.fget, member.fset, member.fdel) if isinstance(member, property)
                     else (member,))
        for function in accessors:
            function = inspect.unwrap(function) if callable(function) else function
            if inspect.isfunction(function):
                yield attr, function


def public_callables(module_name):
    """The module's ``__all__`` (or what it defines with a public name), as functions:
    each function, and each public or special method of each class."""
    module = MODULES[module_name]
    names = getattr(module, "__all__", None) or [
        n for n, v in vars(module).items()
        if not n.startswith("_") and getattr(v, "__module__", None) == module_name
        and (inspect.isfunction(v) or inspect.isclass(v))]
    for name in names:
        value = getattr(module, name)
        if inspect.isclass(value):
            for attr, member in methods(value):
                special = attr.startswith("__") and attr.endswith("__")
                if (special or not attr.startswith("_")) and written_here(member):
                    yield f"{module_name}.{name}.{attr}", member
        elif inspect.isfunction(value) and written_here(inspect.unwrap(value)):
            yield f"{module_name}.{name}", inspect.unwrap(value)


def unannotated(function):
    signature = inspect.signature(function)
    parameters = list(signature.parameters.values())
    if parameters and parameters[0].name in ("self", "cls"):
        parameters = parameters[1:]
    missing = [p.name for p in parameters if p.annotation is inspect.Parameter.empty]
    if signature.return_annotation is inspect.Signature.empty:
        missing.append("return")
    return missing


def test_the_walk_reaches_every_layer_of_the_package():
    modules = list(MODULES)
    for name in ("palooza.io.atomic", "palooza.usd.layer", "palooza.apps.viewer.server",
                 "palooza.apps.batch.run", "palooza.subdiv.basis", "palooza.dent.fairing"):
        assert name in modules
    assert not [m for m in modules if m.startswith("palooza.apps.cli")]


@pytest.mark.parametrize("module_name", list(MODULES))
def test_every_public_function_is_annotated(module_name):
    gaps = {name: unannotated(f) for name, f in public_callables(module_name)}
    gaps = {name: missing for name, missing in gaps.items() if missing}
    assert not gaps, gaps


def test_mypy_finds_no_type_error():
    result = subprocess.run([sys.executable, "-m", "mypy"], capture_output=True, text=True,
                            cwd=ROOT, timeout=600)
    assert "No module named mypy" not in result.stderr, "mypy is in the dev extra (.[dev])"
    assert result.returncode == 0, result.stdout + result.stderr
