"""The public API is annotated (the package ships ``py.typed``): every function, class
and method that a package lists in ``__all__`` has annotated parameters and returns."""

import functools
import importlib
import inspect

import pytest

PUBLIC = ["palooza.rolling", "palooza.rig", "palooza.orient", "palooza.cycle",
          "palooza.walkcycle", "palooza.subdiv", "palooza.apps.render", "palooza.shot.render",
          "palooza.geometry.raster", "palooza.geometry.shapes", "palooza.usd.camera",
          "palooza.shot.roll", "palooza.shot.orient", "palooza.shot.rig", "palooza.shot.cycle",
          "palooza.shot.contact", "palooza.shot.float_report", "palooza.geometry.quaternion",
          "palooza.geometry.sphere", "palooza.apps.viewer.scene", "palooza.apps.demo",
          "palooza.dent", "palooza.dent.pull", "palooza.dent.fairing", "palooza.dent.baselines",
          "palooza.dent.geodesic", "palooza.dent.loft", "palooza.dent.operators",
          "palooza.dent.polyharmonic", "palooza.dent.rest"]


def public_callables(module_name):
    module = importlib.import_module(module_name)
    names = getattr(module, "__all__", None) or [
        n for n, v in vars(module).items()
        if not n.startswith("_") and getattr(v, "__module__", None) == module_name
        and (inspect.isfunction(v) or inspect.isclass(v))]
    for name in names:
        value = getattr(module, name)
        if inspect.isclass(value):
            # Named tuples' and dataclasses' __init__ come from their annotated fields.
            generated = issubclass(value, tuple) or hasattr(value, "__dataclass_fields__")
            for attr, member in vars(value).items():
                if isinstance(member, property | functools.cached_property):
                    member = getattr(member, "fget", None) or member.func
                if inspect.isfunction(member) and (
                        not attr.startswith("_") or (attr == "__init__" and not generated)):
                    yield f"{module_name}.{name}.{attr}", member
        elif inspect.isfunction(value):
            yield f"{module_name}.{name}", value


def unannotated(function):
    signature = inspect.signature(function)
    missing = [p.name for p in signature.parameters.values()
               if p.name not in ("self", "cls") and p.annotation is inspect.Parameter.empty]
    if signature.return_annotation is inspect.Signature.empty:
        missing.append("return")
    return missing


@pytest.mark.parametrize("module_name", PUBLIC)
def test_every_public_function_is_annotated(module_name):
    gaps = {name: unannotated(f) for name, f in public_callables(module_name)}
    gaps = {name: missing for name, missing in gaps.items() if missing}
    assert not gaps, gaps
