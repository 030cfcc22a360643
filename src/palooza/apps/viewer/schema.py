"""The viewer's scene format, declared once: every key of ``scene.json`` and every array of
``scene.bin`` with its type, shape, units and meaning. The writer (:mod:`.package`) checks
what it writes against it, and the viewer's TypeScript types are generated from it:
``python -m palooza.apps.viewer.schema > viewer/src/sceneSchema.ts`` (a test keeps them in step).
"""

from __future__ import annotations

import re
import sys
import textwrap
from dataclasses import dataclass
from typing import Any, Protocol

import numpy as np
from numpy.typing import ArrayLike


class SchemaError(ValueError):
    """A scene that the format does not declare: a bug in the writer, not bad input."""


# --- the value types of scene.json: each checks a value and names its TypeScript type ---


Scene = dict[str, Any]


class ValueType(Protocol):
    """What each value type below is: its TypeScript type and a check of a value."""

    @property
    def ts(self) -> str: ...

    def check(self, value: Any, where: str, scene: Scene) -> None: ...


def _expect(ok: bool, value: Any, where: str, what: str) -> None:
    if not ok:
        raise SchemaError(f"{where} is {value!r}, not {what}")


@dataclass(frozen=True)
class Text:
    """A string; ``values``: the only ones allowed, if any."""

    values: tuple[str, ...] = ()

    @property
    def ts(self) -> str:
        return " | ".join(f'"{v}"' for v in self.values) or "string"

    def check(self, value: Any, where: str, scene: Scene) -> None:
        ok = isinstance(value, str) and (not self.values or value in self.values)
        _expect(ok, value, where, self.ts)


@dataclass(frozen=True)
class Number:
    ts = "number"

    def check(self, value: Any, where: str, scene: Scene) -> None:
        ok = isinstance(value, int | float) and not isinstance(value, bool)
        _expect(ok, value, where, "a number")


@dataclass(frozen=True)
class Flag:
    ts = "boolean"

    def check(self, value: Any, where: str, scene: Scene) -> None:
        _expect(isinstance(value, bool), value, where, "a boolean")


@dataclass(frozen=True)
class Numbers:
    """A list of numbers; ``length``: its fixed length, if any (a TypeScript tuple)."""

    length: int | None = None

    @property
    def ts(self) -> str:
        return "number[]" if self.length is None else f"[{', '.join(['number'] * self.length)}]"

    def check(self, value: Any, where: str, scene: Scene) -> None:
        ok = isinstance(value, list) and self.length in (None, len(value))
        _expect(ok, value, where, self.ts)
        for k, x in enumerate(value):
            Number().check(x, f"{where}[{k}]", scene)


@dataclass(frozen=True)
class ArrayRef:
    """The name of an array of ``scene.bin`` declared as ``pattern`` (see :data:`ARRAYS`)."""

    pattern: str

    @property
    def ts(self) -> str:
        return _ts_name(self.pattern)

    def check(self, value: Any, where: str, scene: Scene) -> None:
        ok = isinstance(value, str) and _matches(self.pattern, value)
        _expect(ok, value, where, f"the name of an array {self.pattern}")
        if value not in scene["arrays"]:
            raise SchemaError(f"{where} names {value}, which scene.bin does not hold")


@dataclass(frozen=True)
class Key:
    """One key of a JSON object."""

    name: str
    type: ValueType
    meaning: str
    units: str = ""
    optional: bool = False


@dataclass(frozen=True)
class Struct:
    """A JSON object with exactly the declared keys (a TypeScript interface ``name``)."""

    name: str
    meaning: str
    keys: tuple[Key, ...]

    @property
    def ts(self) -> str:
        return self.name

    def check(self, value: Any, where: str, scene: Scene) -> None:
        _expect(isinstance(value, dict), value, where, "an object")
        for name in value.keys() - {k.name for k in self.keys}:
            raise SchemaError(f"{where}.{name} is not a key of {self.name}")
        for key in self.keys:
            if key.name in value:
                key.type.check(value[key.name], f"{where}.{key.name}", scene)
            elif not key.optional:
                raise SchemaError(f"{where} has no {key.name}")


@dataclass(frozen=True)
class Many:
    """A list of ``item``, or with ``keys`` (the TypeScript type of its keys) an object of them."""

    item: ValueType
    keys: str = ""

    @property
    def ts(self) -> str:
        return f"Record<{self.keys}, {self.item.ts}>" if self.keys else f"{self.item.ts}[]"

    def check(self, value: Any, where: str, scene: Scene) -> None:
        container = dict if self.keys else list
        _expect(isinstance(value, container), value, where, f"a {container.__name__}")
        for k, x in value.items() if self.keys else enumerate(value):
            self.item.check(x, f"{where}[{k!r}]", scene)


# --- the arrays of scene.bin ---


@dataclass(frozen=True)
class Array:
    """One array of ``scene.bin``; ``{i}`` in a name is a shape's or a contact's index.

    shape: sizes, fixed (ints) or named: the names of :data:`SIZES` are checked against
    the scene, others (``points``, ``edgeIndices``...) only name what they count.
    """

    name: str
    dtype: str
    shape: tuple[int | str, ...]
    meaning: str
    units: str = ""
    optional: bool = False


DTYPES = {"f4": ("float32", "f"), "i4": ("int32", "iu")}  # wire dtype: (name, numpy kinds)

SIZES = {
    "frames": ("the exported frames", lambda scene: len(scene["frames"])),
    "groundFrames": (
        "frames if the ground animates, else 1",
        lambda scene: len(scene["frames"]) if scene["ground"]["animated"] else 1,
    ),
    "patches": ("the ground's patches", lambda scene: scene["ground"]["patchCount"]),
    "cvs": ("the ground's control vertices", lambda scene: scene["ground"]["cvCount"]),
}

ARRAYS = (
    Array("ground.cvIndex", "i4", ("patches", 16),
          "Indices into a frame's control vertices of each patch's 4 x 4 bicubic B-spline "
          "controls, 4 j + i for the i-th along s and j-th along t (PatchTable.cvs)."),
    Array("ground.cvFrames", "f4", ("groundFrames", "cvs", 3),
          "Control vertices of the drawn patch table, in world space.", "scene units"),
    Array("ground.bounds", "f4", ("groundFrames", "patches", 4),
          "Centre (world space) and radius of a sphere holding each patch.", "scene units"),
    Array("ground.cones", "f4", ("groundFrames", "patches", 4),
          "Unit axis and half-angle of a cone holding each patch's front-facing normals; "
          "a half-angle of pi means no cone.", "unit vector, radians"),
    Array("ground.curvature", "f4", ("groundFrames", "patches"),
          "Mss + 2 Mst + Mtt, a bound on each patch's second derivatives in (s, t): an "
          "n x n grid is within this / (8 n^2) of the patch.", "scene units"),
    Array("ground.edgeKey", "i4", ("patches", 4),
          "Stitching key of each patch's edges t=0, s=1, t=1, s=0: edges with one key "
          "share one tessellation level; keys run from 0 to keyCount - 1."),
    Array("ground.edgeShift", "i4", ("patches", 4),
          "log2 of each edge's key length over the patch edge's length."),
    Array("standin.points", "f4", ("groundFrames", "points", 3),
          "Points of the ground's control mesh (the polygon stand-in), in world space.",
          "scene units"),
    Array("standin.edges", "i4", ("edgeIndices",),
          "Point index pairs of the control mesh's edges, each edge once (line segments)."),
    Array("standin.triangles", "i4", ("triangleIndices",),
          "Point index triples of the control mesh's polygons cut into fans."),
    Array("shape.{i}.matrices", "f4", ("frames", 16),
          "A shape's local-to-world matrix per frame, USD row-vector order (which is "
          "three.js's column-major storage)."),
    Array("shape.{i}.points", "f4", ("points", 3),
          "A mesh shape's points at the first frame, in its local space.", "scene units",
          optional=True),
    Array("shape.{i}.triangles", "i4", ("triangleIndices",),
          "A mesh shape's point index triples (polygons cut into fans), counter-clockwise "
          "seen from the front.", optional=True),
    Array("camera.{i}.matrices", "f4", ("frames", 16),
          "A camera's camera-to-world matrix per frame, USD row-vector order, scale removed; "
          "it looks down its local -Z with +Y up, as a three.js camera does."),
    Array("camera.{i}.fov", "f4", ("frames",),
          "A camera's vertical field of view per frame: 2 atan(verticalAperture / 2 / "
          "focalLength).", "degrees"),
    Array("contact.{i}.point", "f4", ("frames", 3),
          "A contact's point nearest the ground: the ball's lowest point along the ground "
          "normal, or the bottom centre of a foot's bounding box (world space).",
          "scene units"),
    Array("contact.{i}.surface", "f4", ("frames", 3),
          "The closest point to the contact on the ground's limit surface (world space).",
          "scene units"),
    Array("contact.{i}.gap", "f4", ("frames",),
          "Signed gap from the contact to the limit surface: positive floating above it, "
          "negative sunk in.", "scene units"),
)

# --- the keys of scene.json ---

ARRAY_SPEC = Struct("ArraySpec", "Where one array lies in scene.bin.", (
    Key("offset", Number(), "Offset of its first element in scene.bin.", "bytes"),
    Key("dtype", Text(tuple(DTYPES)), "Element type, little-endian."),
    Key("shape", Numbers(), "Its shape, row-major."),
))

BOUNDS = Struct("Bounds", "An axis-aligned box.", (
    Key("min", Numbers(3), "Lowest corner.", "scene units"),
    Key("max", Numbers(3), "Highest corner.", "scene units"),
))

GROUND = Struct("GroundSpec", "The ground mesh, drawn as its Catmull-Clark limit surface.", (
    Key("path", Text(), "Prim path of the UsdGeom.Mesh."),
    Key("patchCount", Number(), "Bicubic patches drawn (the size patches)."),
    Key("cvCount", Number(), "Control vertices per frame (the size cvs)."),
    Key("keyCount", Number(), "Stitching keys that ground.edgeKey uses."),
    Key("normalSign", Number(), "1, or -1 for a left-handed mesh, whose front is the other side."),
    Key("doubleSided", Flag(), "Whether both sides are drawn (the mesh's doubleSided); its "
        "cones then cull nothing."),
    Key("animated", Flag(),
        "Whether the ground's points or transform animate: the arrays sized groundFrames "
        "then have a row per frame, else one."),
))

SHAPE = Struct("ShapeSpec", "A visible gprim of the ball or the character.", (
    Key("path", Text(), "Prim path of the gprim."),
    Key("kind", Text(("mesh", "sphere", "cube", "capsule", "cylinder", "cone")),
        "Its USD type, lower case."),
    Key("color", Numbers(3), "Its first displayColor, else its role's default.", "RGB, 0 to 1"),
    Key("opacity", Number(), "Its first displayOpacity, else 1.", "0 to 1"),
    Key("matrices", ArrayRef("shape.{i}.matrices"), "Its local-to-world matrices."),
    Key("points", ArrayRef("shape.{i}.points"), "A mesh's points.", optional=True),
    Key("triangles", ArrayRef("shape.{i}.triangles"), "A mesh's triangles.", optional=True),
    Key("radius", Number(), "Its radius attribute at the first frame, if it has one.",
        "scene units", optional=True),
    Key("height", Number(), "Its height attribute at the first frame, if it has one.",
        "scene units", optional=True),
    Key("size", Number(), "Its size attribute (a cube's edge) at the first frame, if it has one.",
        "scene units", optional=True),
    Key("axis", Text(("X", "Y", "Z")), "Its axis attribute, if it has one.", optional=True),
))

CONTACT = Struct("ContactSpec", "A point that should touch the ground: the ball or a foot.", (
    Key("name", Text(), "Name of its prim."),
    Key("point", ArrayRef("contact.{i}.point"), "Its point nearest the ground."),
    Key("surface", ArrayRef("contact.{i}.surface"), "Its closest limit-surface point."),
    Key("gap", ArrayRef("contact.{i}.gap"), "Its gap to the limit surface."),
))

CAMERA = Struct("CameraSpec", "A UsdGeom.Camera of the shot (perspective).", (
    Key("path", Text(), "Prim path of the camera."),
    Key("matrices", ArrayRef("camera.{i}.matrices"), "Its camera-to-world matrices."),
    Key("fov", ArrayRef("camera.{i}.fov"), "Its vertical field of view."),
    Key("aspect", Number(), "Its aperture's width over height at the first frame."),
))

SCENE = Struct("SceneJson", "scene.json: everything but the arrays' data.", (
    Key("name", Text(), "The shot, as it was given to the exporter."),
    Key("upAxis", Text(("Y", "Z")), "The stage's up axis."),
    Key("frames", Numbers(), "The exported frames; the size frames counts them.", "time codes"),
    Key("timeCodesPerSecond", Number(), "The stage's playback rate.", "time codes per second"),
    Key("arrays", Many(ARRAY_SPEC, "ArrayName"), "Where each array of scene.bin lies, by name."),
    Key("ground", GROUND, "The ground."),
    Key("shapes", Many(SHAPE), "The ball's and the character's visible gprims."),
    Key("contacts", Many(CONTACT), "The ball and the feet, with their gaps."),
    Key("cameras", Many(CAMERA), "The shot's perspective cameras, in stage order."),
    Key("bounds", BOUNDS, "Box of the ground mesh's points over all frames (world space)."),
))

STRUCTS = (ARRAY_SPEC, BOUNDS, GROUND, SHAPE, CONTACT, CAMERA, SCENE)


def _pattern(name: str) -> re.Pattern[str]:
    return re.compile(re.escape(name).replace(re.escape("{i}"), "(0|[1-9][0-9]*)") + "$")


def _matches(pattern: str, name: str) -> bool:
    return _pattern(pattern).match(name) is not None


def _ts_name(pattern: str) -> str:
    literal = pattern.replace("{i}", "${number}")
    return f"`{literal}`" if literal != pattern else f'"{pattern}"'


def declaration(name: str) -> Array:
    """The :class:`Array` that declares the array called ``name``."""
    for array in ARRAYS:
        if _matches(array.name, name):
            return array
    raise SchemaError(f"{name!r} is not an array that palooza.apps.viewer.schema declares")


def check_array(name: str, array: ArrayLike) -> Array:
    """Raise :class:`SchemaError` unless ``array`` may be written as ``name``: a declared
    name, a value of its dtype's kind (floats as f4, integers as i4) and of its rank and
    fixed sizes. Returns the declaration."""
    spec = declaration(name)
    array = np.asarray(array)
    shape = array.shape
    if array.dtype.kind not in DTYPES[spec.dtype][1]:
        raise SchemaError(f"{name} is declared {DTYPES[spec.dtype][0]}, not {array.dtype}")
    if len(shape) != len(spec.shape) or any(
        isinstance(d, int) and d != n for d, n in zip(spec.shape, shape, strict=True)
    ):
        raise SchemaError(f"{name} is declared {spec.shape}, not {shape}")
    return spec


def check_scene(scene: Scene, blob_size: int) -> None:
    """Raise :class:`SchemaError` unless ``scene`` (the dict of scene.json) and a blob of
    ``blob_size`` bytes are what this module declares: every key and value, each array's
    dtype, shape and extent, every array required present and every one referenced."""
    SCENE.check(scene, "scene", scene)
    arrays = scene["arrays"]
    for name, entry in arrays.items():
        spec = declaration(name)
        if entry["dtype"] != spec.dtype:
            raise SchemaError(f"{name} is declared {spec.dtype}, not {entry['dtype']}")
        shape = entry["shape"]
        sizes = [SIZES[d][1](scene) if d in SIZES else d for d in spec.shape]
        if len(shape) != len(sizes) or any(
            n != d for d, n in zip(sizes, shape, strict=True) if not isinstance(d, str)
        ):
            raise SchemaError(f"{name} has shape {shape}, declared {spec.shape} = {sizes}")
        end = entry["offset"] + 4 * int(np.prod(shape))
        if entry["offset"] < 0 or end > blob_size:
            raise SchemaError(f"{name} runs past the end of scene.bin")
    for spec in ARRAYS:
        if "{i}" not in spec.name and not spec.optional and spec.name not in arrays:
            raise SchemaError(f"scene.bin has no {spec.name}")
    referenced = {
        value
        for items, struct in ((scene["shapes"], SHAPE), (scene["contacts"], CONTACT),
                              (scene["cameras"], CAMERA))
        for item in items
        for key in struct.keys
        if isinstance(key.type, ArrayRef) and (value := item.get(key.name)) is not None
    }
    for name in arrays:
        if "{i}" in declaration(name).name and name not in referenced:
            raise SchemaError(f"no shape, contact or camera refers to array {name}")


def _doc(text, indent=""):
    """A JSDoc comment of ``text``, wrapped to 100 columns."""
    lines = textwrap.wrap(text, 96 - len(indent))
    if len(lines) == 1 and len(lines[0]) <= 90 - len(indent):
        return f"{indent}/** {lines[0]} */\n"
    return f"{indent}/**\n" + "".join(f"{indent} * {line}\n" for line in lines) + f"{indent} */\n"


def _with_units(meaning, units):
    return f"{meaning} Units: {units}." if units else meaning


def _array_doc(array):
    dims = ", ".join(str(d) for d in array.shape) + ("," if len(array.shape) == 1 else "")
    text = f"{array.name}, {DTYPES[array.dtype][0]} ({dims}): {array.meaning}"
    return _doc(_with_units(text + (" Optional." if array.optional else ""), array.units), "  ")


def _union(name, meaning, arrays):
    members = "".join(f"{_array_doc(a)}  | {_ts_name(a.name)}\n" for a in arrays)
    return f"{_doc(meaning)}export type {name} =\n{members.rstrip()};\n"


def typescript() -> str:
    """``viewer/src/sceneSchema.ts``: the scene's TypeScript types, from this module."""
    sizes = "; ".join(f"{n}, {what}" for n, (what, _) in SIZES.items())
    whole = " | ".join(
        _ts_name(a.name)
        for a in ARRAYS
        if a.dtype == "f4" and a.shape[0] not in ("frames", "groundFrames")
    )
    parts = [
        "// Generated by `python -m palooza.apps.viewer.schema > viewer/src/sceneSchema.ts` from\n"
        "// src/palooza/apps/viewer/schema.py, which documents the scene format: do not edit.\n"
        "// tests/test_viewer_schema.py fails when this file is out of date.\n",
        f"export type Dtype = {Text(tuple(DTYPES)).ts};\n",
        _union("FloatArray", "The float32 arrays of scene.bin. Sizes in their shapes: "
               f"{sizes}; other names say what they count.",
               [a for a in ARRAYS if a.dtype == "f4"]),
        _union("IntArray", "The int32 arrays of scene.bin.",
               [a for a in ARRAYS if a.dtype == "i4"]),
        _doc("The float32 arrays with a row per frame (or a single row).")
        + f"export type FrameArray = Exclude<FloatArray, {whole}>;\n",
        "export type ArrayName = FloatArray | IntArray;\n",
    ]
    for struct in STRUCTS:
        keys = "".join(
            f"{_doc(_with_units(k.meaning, k.units), '  ')}"
            f"  {k.name}{'?' if k.optional else ''}: {k.type.ts};\n"
            for k in struct.keys
        )
        parts.append(f"{_doc(struct.meaning)}export interface {struct.name} {{\n{keys}}}\n")
    return "\n".join(parts)


if __name__ == "__main__":
    sys.stdout.write(typescript())
