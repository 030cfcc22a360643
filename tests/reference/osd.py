"""Build and run the OpenSubdiv reference program (osd_eval.cpp) for tests and benchmarks.

The program is compiled with g++ against Debian's libosd-dev once per source hash into
``build/osd/``; ``available()`` says why it cannot be when headers or g++ are missing.
"""

import hashlib
import shutil
import subprocess
from pathlib import Path

import numpy as np

SOURCE = Path(__file__).with_name("osd_eval.cpp")
BUILD = Path(__file__).resolve().parents[2] / "build" / "osd"
BOUNDARY = {"none": 0, "edgeOnly": 1, "edgeAndCorner": 2}


def available():
    """None when the reference can be built, else the reason it cannot."""
    if shutil.which("g++") is None:
        return "g++ is not installed"
    if not Path("/usr/include/opensubdiv/far/patchTableFactory.h").is_file():
        return "OpenSubdiv headers missing (apt-get install libosd-dev)"
    return None


def binary():
    """Path of the compiled reference program, building it if its source changed."""
    digest = hashlib.sha256(SOURCE.read_bytes()).hexdigest()[:16]
    exe = BUILD / f"osd_eval-{digest}"
    if not exe.is_file():
        BUILD.mkdir(parents=True, exist_ok=True)
        tmp = exe.with_suffix(".tmp")
        subprocess.run(["g++", "-O2", "-std=c++14", "-o", str(tmp), str(SOURCE), "-losdCPU"],
                       check=True, capture_output=True, text=True)
        tmp.rename(exe)
    return exe


def _crease_pairs(indices, lengths, sharpnesses):
    indices, lengths = np.asarray(indices, int), np.asarray(lengths, int)
    sharp = np.asarray(sharpnesses, float)
    if len(indices) == 0:
        return np.zeros((0, 2), int), np.zeros(0)
    starts = np.concatenate(([0], np.cumsum(lengths)))[:-1]
    pairs = np.concatenate([np.stack([indices[s:s + n - 1], indices[s + 1:s + n]], 1)
                            for s, n in zip(starts, lengths, strict=True)])
    per_edge = np.repeat(sharp, lengths - 1) if len(sharp) == len(lengths) else sharp
    return pairs, per_edge


def _input(mode, mesh, face, u, v, level):
    """Text input of osd_eval for Mesh keyword arguments ``mesh``."""
    pairs, sharp = _crease_pairs(mesh.get("crease_indices", ()), mesh.get("crease_lengths", ()),
                                 mesh.get("crease_sharpnesses", ()))
    corners = np.asarray(mesh.get("corner_indices", ()), int)
    corner_sharp = np.asarray(mesh.get("corner_sharpnesses", ()), float)
    holes = np.asarray(mesh.get("hole_indices", ()), int)
    smooth = int(mesh.get("triangle_subdivision_rule", "catmullClark") == "smooth")
    boundary = BOUNDARY[mesh.get("interpolate_boundary", "edgeAndCorner")]
    pts = np.asarray(mesh["points"], float)
    counts = np.asarray(mesh["face_vertex_counts"], int)
    idx = np.asarray(mesh["face_vertex_indices"], int)
    lines = [f"{mode} {level} {boundary} {smooth}", str(len(pts))]
    lines += [" ".join(f"{c:.17g}" for c in p) for p in pts]
    lines += [str(len(counts)), " ".join(map(str, counts)), str(len(idx)), " ".join(map(str, idx))]
    crease_lines = [f"{a} {b} {s:.9g}" for (a, b), s in zip(pairs, sharp, strict=True)]
    lines += [str(len(sharp))] + crease_lines
    lines += [str(len(corners))] + [f"{c} {s:.9g}" for c, s in zip(corners, corner_sharp,
                                                                    strict=True)]
    lines += [str(len(holes)), " ".join(map(str, holes)), str(len(face))]
    lines += [f"{f} {a:.17g} {b:.17g}" for f, a, b in zip(face, u, v, strict=True)]
    return "\n".join(lines) + "\n"


def evaluate(mesh, face, u, v, level=10):
    """OpenSubdiv's (P, dPdu, dPdv) at ptex locations for Mesh keyword arguments."""
    out = subprocess.run([str(binary())], input=_input("eval", mesh, face, u, v, level),
                         capture_output=True, text=True, check=True).stdout
    values = np.array(out.split(), dtype=float).reshape(-1, 9)
    return values[:, 0:3], values[:, 3:6], values[:, 6:9]


def bench(mesh, face, u, v, repeats=5, level=10):
    """OpenSubdiv LimitStencilTable timings, best of ``repeats``: a dict with build and
    update seconds in float (``Far::LimitStencilTable``) and double precision
    (``LimitStencilTableReal<double>``) and the table's size."""
    out = subprocess.run([str(binary()), str(repeats)],
                         input=_input("bench", mesh, face, u, v, level),
                         capture_output=True, text=True, check=True).stdout.split()
    fields = dict(zip(out[0::2], out[1::2], strict=True))
    return {k: float(v) for k, v in fields.items() if not k.endswith("_check")}
