"""Pull dents out of a mesh file or a whole animated USD shot: ``palooza dent`` as jobs.

OBJ/PLY in, a new file out; USD in, the mesh's points authored on every frame into the
stage's edit target (an override layer over the shot for the path form). Frames are
pulled with operators factored once, so results do not pop. Each job also says how far
the pull moved the region on each frame (:class:`Dented`), for reports.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import NDArray
from pxr import Usd

from palooza.dent import DEFAULT, Puller
from palooza.dent.pull import region_weights
from palooza.errors import PaloozaError
from palooza.io import meshio, progress
from palooza.usd import layer, mesh
from palooza.usd.frames import FrameRange

USD_SUFFIXES = (".usd", ".usda", ".usdc")
FilePath = str | os.PathLike[str]


class Dented(NamedTuple):
    """What a dent job did: the mesh's vertex count, the region's size (vertices with a
    weight), the frames pulled, and per pulled frame at ``times`` (``[None]``: a mesh
    without animation) the ``largest`` and the root-mean-square distance the region's
    movable vertices were moved (``rms``), in the mesh's units."""

    vertices: int
    region: int
    frames: int
    times: list[float | None]
    largest: NDArray[np.float64]
    rms: NDArray[np.float64]


def region_motion(puller: Puller, before: NDArray[np.float64],
                  after: NDArray[np.float64]) -> tuple[float, float]:
    """The (largest, root-mean-square) distance the vertices ``puller`` may move (its
    patch's vertices of non-zero weight) went from ``before`` to ``after`` ((n, 3) each)."""
    moving = puller.patch.vertices[puller.patch.weights > 0.0]
    distance = np.linalg.norm(after[moving] - before[moving], axis=1)
    return float(distance.max()), float(np.sqrt(np.mean(distance ** 2)))


def _dented(n: int, region: int, times: Sequence[float | None], puller: Puller,
            before: Sequence[NDArray[np.float64]], after: Sequence[NDArray[np.float64]]) -> Dented:
    motion = np.array([region_motion(puller, b, a) for b, a in zip(before, after, strict=True)])
    return Dented(n, region, len(times), list(times), motion[:, 0], motion[:, 1])


def dent_file(input_path: FilePath, output_path: FilePath, region: FilePath,
              prim_path: str | None = None, method: str = DEFAULT, iterations: int | None = None,
              rest: FilePath | None = None, **options: Any) -> Dented:
    """Pull the dents of a mesh file; returns what it did, a :class:`Dented`.

    region: a path to a vertex-index file (see :func:`palooza.io.meshio.read_region`),
    or for USD the name of a per-vertex primvar of weights such as
    ``primvars:palooza:dentMask``. prim_path: the UsdGeom.Mesh to pull (USD only;
    default: the only mesh, or the only one carrying the primvar). rest: a mesh file
    (OBJ/PLY) with the same vertices in the rest (bind) pose, for the rest-pose mode
    and ``deltamush`` (see :func:`palooza.dent.pull`). options: USD only, ``frames``
    (see :func:`dent_stage`) and :func:`palooza.usd.layer.write_over`'s.
    """
    if Path(input_path).suffix.lower() in USD_SUFFIXES:
        return dent_shot(input_path, output_path, region, prim_path, method, iterations,
                         rest=rest, **options)
    if options.get("frames") is not None:
        raise PaloozaError(f"{input_path}: a frame range needs an animated USD mesh")
    if not Path(region).is_file():
        raise PaloozaError(f"{region}: no such region file (primvars need a USD mesh)")
    polygons = meshio.read_mesh(input_path)
    n = len(polygons.V)
    weights = region_weights(meshio.read_region(region, n), n)
    puller = Puller(polygons.V, polygons.faces, weights, method=method, iterations=iterations,
                    rest=rest_points(rest, n))
    V = puller(polygons.V)  # what pull() does, keeping the puller to measure the motion
    meshio.write_mesh(polygons, V, output_path, inputs=[region, *([rest] if rest else [])])
    return _dented(n, int(np.count_nonzero(weights)), [None], puller, [polygons.V], [V])


def rest_points(rest: FilePath | None, n: int) -> NDArray[np.float64] | None:
    """(n, 3) rest-pose positions from the mesh file ``rest`` (None: no rest pose)."""
    if rest is None:
        return None
    V = meshio.read_mesh(rest).V
    if len(V) != n:
        raise PaloozaError(f"{rest}: the rest pose has {len(V)} vertices, the mesh {n}")
    return V


def dent_stage(shot_stage: Usd.Stage, region: FilePath, prim_path: str | None = None,
               method: str = DEFAULT, iterations: int | None = None,
               frames: FrameRange | str | None = None,
               rest: FilePath | None = None) -> Dented:
    """Pull every time sample of a USD mesh's points; author them into the edit target.

    region: a vertex-index file or a per-vertex primvar name (see :func:`dent_file`).
    One :class:`palooza.dent.Puller` set up on the first frame pulls every frame: with
    the default method the fill is validated and factored there and applied to all
    (linear in the points, over bases refitted smoothly per frame, so the result changes
    only as much as the surroundings do); other methods run frame by frame.
    frames: a :class:`~palooza.usd.frames.FrameRange` naming the points samples to pull
    and write (the Puller is still set up on the first sample). rest: a mesh file of the
    rest pose (see :func:`dent_file`). Returns what it did, a :class:`Dented`.
    """
    region_file = Path(region).is_file()
    prim = mesh.find_mesh(shot_stage, prim_path, None if region_file else str(region))
    times, samples = mesh.point_samples(prim)
    if frames is not None:
        if times[0] is None:
            raise PaloozaError(f"{prim.GetPath()}: a frame range needs animated points")
        picked = FrameRange.of(frames).pick(np.asarray(times, dtype=float), str(prim.GetPath()))
    else:
        picked = np.ones(len(times), bool)
    shape = mesh.polygons(prim, times[0])
    faces = np.split(shape.indices, np.cumsum(shape.counts)[:-1])
    n = len(samples[0])
    weights = (meshio.read_region(region, n) if region_file
               else mesh.vertex_weights(prim, str(region), n, times[0]))
    puller = Puller(samples[0], faces, weights, method=method, iterations=iterations,
                    rest=rest_points(rest, n))
    times = [t for t, keep in zip(times, picked, strict=True) if keep]
    before = [P for P, keep in zip(samples, picked, strict=True) if keep]
    results = [puller(P) for P in progress.bar(before, "pulling dents")]
    mesh.author_points(shot_stage, prim.GetPath(), times, results)
    return _dented(n, int(np.count_nonzero(puller.patch.weights)), times, puller, before,
                   results)


def dent_shot(input_path: FilePath, output_path: FilePath, region: FilePath,
              prim_path: str | None = None, method: str = DEFAULT, iterations: int | None = None,
              rest: FilePath | None = None, **options: Any) -> Dented:
    """:func:`dent_stage` on the shot at ``input_path``, written as a layer over it."""
    inputs = [f for f in (region, rest) if f is not None and Path(f).is_file()]
    return layer.write_over(input_path, output_path, dent_stage, region, prim_path, method,
                            iterations, inputs=inputs, rest=rest, **options)
