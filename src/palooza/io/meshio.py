"""OBJ and PLY meshes for ``palooza dent``: read positions and faces, write new positions.

Writing copies the input file and replaces only the vertex positions, so everything else
(UVs, normals, groups, materials, extra PLY properties) comes through untouched.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from palooza import limits
from palooza.errors import PaloozaError
from palooza.io.atomic import atomic_path

_PLY_TYPES = {"char": "i1", "int8": "i1", "uchar": "u1", "uint8": "u1", "short": "i2",
              "int16": "i2", "ushort": "u2", "uint16": "u2", "int": "i4", "int32": "i4",
              "uint": "u4", "uint32": "u4", "float": "f4", "float32": "f4", "double": "f8",
              "float64": "f8"}


@dataclass
class Mesh:
    """A polygon mesh read from a file: positions, faces (lists of indices) and the source."""

    V: NDArray[np.float64]
    faces: list[list[int]]
    path: Path
    _layout: dict[str, Any] = field(default_factory=dict, repr=False)


def read_mesh(path: str | os.PathLike[str]) -> Mesh:
    """Read an .obj or .ply file (PLY: ascii or binary little endian)."""
    path = Path(path)
    if not path.is_file():
        raise PaloozaError(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix == ".obj":
        return _read_obj(path)
    if suffix == ".ply":
        return _read_ply(path)
    raise PaloozaError(f"{path}: unsupported mesh format (use .obj, .ply or a USD file)")


def write_mesh(mesh: Mesh, V: ArrayLike, path: str | os.PathLike[str],
               inputs: Iterable[str | os.PathLike[str] | None] = ()) -> None:
    """Write ``mesh`` with new positions ``V`` to ``path`` (same format), atomically;
    ``path`` may be neither the mesh's own file nor one of ``inputs``."""
    path = Path(path)
    if path.suffix.lower() != mesh.path.suffix.lower():
        raise PaloozaError(f"{path}: output must have the input's format ({mesh.path.suffix})")
    writer = _write_obj if path.suffix.lower() == ".obj" else _write_ply
    limits.check_coordinates(V, path, "new position")
    with atomic_path(path, [mesh.path, *inputs]) as tmp:
        writer(mesh, np.asarray(V, dtype=np.float64), tmp)


def _read_obj(path):
    V, faces, lines = [], [], []
    text = path.read_text(errors="replace").splitlines()
    for number, line in enumerate(text):
        parts = line.split()
        if not parts:
            continue
        try:
            if parts[0] == "v":
                V.append([float(x) for x in parts[1:4]])
                lines.append(number)
            elif parts[0] == "f":
                ids = [int(p.split("/")[0]) for p in parts[1:]]
                faces.append([i - 1 if i > 0 else len(V) + i for i in ids])
        except ValueError:
            raise PaloozaError(f"{path}:{number + 1}: cannot parse {line.strip()!r}") from None
    if any(len(v) != 3 for v in V):
        raise PaloozaError(f"{path}: a vertex line has fewer than three coordinates")
    return _checked(Mesh(np.array(V, dtype=np.float64).reshape(-1, 3), faces, path,
                         {"lines": lines, "text": text}))


def _checked(mesh):
    """``mesh``, once its positions are finite and in range and its faces name its
    vertices; bad input otherwise."""
    n = len(mesh.V)
    if not n or not mesh.faces:
        raise PaloozaError(f"{mesh.path}: no vertices or no faces")
    limits.check_coordinates(mesh.V, mesh.path, "vertex coordinate")
    for number, face in enumerate(mesh.faces):
        if len(face) < 3 or min(face) < 0 or max(face) >= n:
            raise PaloozaError(f"{mesh.path}: face {number} ({len(face)} vertices) must name "
                               f"at least three of the {n} vertices")
    return mesh


def _write_obj(mesh, V, tmp):
    text = list(mesh._layout["text"])
    for row, number in enumerate(mesh._layout["lines"]):
        extra = text[number].split()[4:]
        text[number] = " ".join(["v"] + [repr(float(x)) for x in V[row]] + extra)
    Path(tmp).write_text("\n".join(text) + "\n")


def _read_ply(path):
    try:
        return _checked(_parse_ply(path))
    except PaloozaError:
        raise
    except (ValueError, IndexError, KeyError, TypeError):
        # Every way a header or body can disagree with itself (counts past the end of
        # the data, short rows, words that are not numbers) is one kind of bad input.
        raise PaloozaError(f"{path}: malformed PLY (its header and data disagree)") from None


def _parse_ply(path):
    data = path.read_bytes()
    end = data.find(b"end_header")
    if not data.startswith(b"ply") or end < 0:
        raise PaloozaError(f"{path}: not a PLY file")
    body_start = data.index(b"\n", end) + 1
    header = data[:body_start].decode("ascii", errors="replace").splitlines()
    fmt, elements = None, []
    for line in header:
        words = line.split()
        if words[:1] == ["format"]:
            fmt = words[1]
        elif words[:1] == ["element"]:
            elements.append({"name": words[1], "count": int(words[2]), "props": []})
            if elements[-1]["count"] < 0:
                raise PaloozaError(f"{path}: element {words[1]} has a negative count")
        elif words[:1] == ["property"]:
            elements[-1]["props"].append(words[1:])
    if fmt not in ("ascii", "binary_little_endian"):
        raise PaloozaError(f"{path}: PLY format {fmt!r} is not supported "
                           "(ascii or binary_little_endian)")
    if [e["name"] for e in elements[:2]] != ["vertex", "face"]:
        raise PaloozaError(f"{path}: expected a vertex element followed by a face element")
    vertex, face = elements[0], elements[1]
    names = [p[-1] for p in vertex["props"]]
    if any(p[0] == "list" for p in vertex["props"]) or not {"x", "y", "z"} <= set(names):
        raise PaloozaError(f"{path}: vertices need scalar x, y, z properties")
    try:
        dtype = np.dtype([(p[-1], "<" + _PLY_TYPES[p[0]]) for p in vertex["props"]])
        list_count, list_index = (_PLY_TYPES[t] for t in face["props"][0][1:3])
    except (KeyError, IndexError):
        raise PaloozaError(f"{path}: unsupported PLY property types") from None
    layout = {"format": fmt, "header": data[:body_start], "dtype": dtype, "names": names}
    if fmt == "ascii":
        rows = data[body_start:].decode("ascii", errors="replace").splitlines()
        verts = np.array([r.split() for r in rows[:vertex["count"]]], dtype=np.float64)
        face_rows = [r.split() for r in rows[vertex["count"]:vertex["count"] + face["count"]]]
        if len(verts) != vertex["count"] or len(face_rows) != face["count"] or \
                any(len(r) != int(r[0]) + 1 for r in face_rows):
            raise PaloozaError(f"{path}: the PLY data is shorter than its header says")
        faces = [[int(x) for x in r[1:]] for r in face_rows]
        V = verts.reshape(vertex["count"], len(names))[:, [names.index(a) for a in "xyz"]]
        layout["rows"] = rows
    else:
        table = np.frombuffer(data, dtype=dtype, count=vertex["count"], offset=body_start)
        V = np.stack([table[a].astype(np.float64) for a in "xyz"], axis=1)
        offset = body_start + table.nbytes
        faces = []
        count_t, index_t = np.dtype("<" + list_count), np.dtype("<" + list_index)
        for _ in range(face["count"]):
            k = int(np.frombuffer(data, count_t, 1, offset)[0])
            if k < 0:
                raise PaloozaError(f"{path}: a face has a negative vertex count")
            offset += count_t.itemsize
            faces.append(np.frombuffer(data, index_t, k, offset).astype(np.int64).tolist())
            offset += k * index_t.itemsize
        layout["table"] = table
        layout["rest"] = data[body_start + table.nbytes:]
    return Mesh(V, faces, path, layout)


def _write_ply(mesh, V, tmp):
    lay = mesh._layout
    if lay["format"] == "ascii":
        rows = list(lay["rows"])
        columns = [lay["names"].index(a) for a in "xyz"]
        for i in range(len(V)):
            words = rows[i].split()
            for c, x in zip(columns, V[i], strict=True):
                words[c] = repr(float(x))
            rows[i] = " ".join(words)
        Path(tmp).write_bytes(lay["header"] + ("\n".join(rows) + "\n").encode("ascii"))
        return
    table = lay["table"].copy()
    for axis, a in enumerate("xyz"):
        table[a] = V[:, axis]
    Path(tmp).write_bytes(lay["header"] + table.tobytes() + lay["rest"])


def read_region(path: str | os.PathLike[str],
                n: int) -> NDArray[np.int64] | NDArray[np.float64]:
    """Region weights from a text file: one vertex index per entry, optionally ``index weight``.

    Entries are separated by newlines (or commas/whitespace for plain index lists); ``#``
    starts a comment. Returns an (n,) weight array, or integer indices when no weight
    is given.
    """
    path = Path(path)
    text = path.read_text(errors="replace")
    lines = [re.sub(r"#.*", "", line).strip() for line in text.splitlines()]
    pairs = [line.replace(",", " ").split() for line in lines if line]
    weighted = bool(pairs) and all(len(p) == 2 for p in pairs)
    try:
        idx = np.array([int(p[0]) for p in pairs] if weighted else
                       [int(x) for p in pairs for x in p], dtype=np.int64)
        w = np.array([float(p[1]) for p in pairs]) if weighted else None
    except (ValueError, OverflowError):
        raise PaloozaError(f"{path}: region file must hold vertex indices "
                           "(optionally 'index weight' per line)") from None
    if len(idx) and (idx.min() < 0 or idx.max() >= n):
        raise PaloozaError(f"{path}: region indices out of range 0..{n - 1}")
    if w is None:
        return idx
    if not np.isfinite(w).all():
        raise PaloozaError(f"{path}: region weights must be finite")
    weights = np.zeros(n)
    weights[idx] = w
    return weights
