"""Pull dents out of a mesh file or a whole animated USD shot: ``palooza dent`` as functions.

OBJ/PLY in, a new file out; USD in, an override layer out that authors the mesh's points
on every frame. Frames are pulled with operators factored once, so results do not pop.
"""

from pathlib import Path

import numpy as np
from pxr import Usd, UsdGeom, Vt

from palooza.dent import DEFAULT, Puller, pull
from palooza.dent.pull import region_weights
from palooza.errors import PaloozaError
from palooza.io import meshio
from palooza.progress import track
from palooza.usd import layer, stage

USD_SUFFIXES = (".usd", ".usda", ".usdc")


def dent_file(input_path, output_path, region, prim_path=None, method=DEFAULT, iterations=None):
    """Pull the dents of a mesh file; returns (vertex count, region size, frame count).

    region: a path to a vertex-index file (see :func:`palooza.io.meshio.read_region`),
    or for USD the name of a per-vertex primvar of weights such as
    ``primvars:palooza:dentMask``. prim_path: the UsdGeom.Mesh to pull (USD only;
    default: the only mesh, or the only one carrying the primvar).
    """
    if Path(input_path).suffix.lower() in USD_SUFFIXES:
        return dent_shot(input_path, output_path, region, prim_path, method, iterations)
    if not Path(region).is_file():
        raise PaloozaError(f"{region}: no such region file (primvars need a USD mesh)")
    mesh = meshio.read_mesh(input_path)
    weights = region_weights(meshio.read_region(region, len(mesh.V)), len(mesh.V))
    V = pull(mesh.V, mesh.faces, weights, method=method, iterations=iterations)
    meshio.write_mesh(mesh, V, output_path)
    return len(V), int(np.count_nonzero(weights)), 1


def dent_shot(input_path, output_path, region, prim_path=None, method=DEFAULT, iterations=None):
    """Pull every time sample of a USD mesh's points and write them as a layer over the input.

    One :class:`palooza.dent.Puller` set up on the first frame pulls every frame: with
    the default method the fill is validated and factored there and applied to all
    (linear in the points, over bases refitted smoothly per frame, so the result changes
    only as much as the surroundings do); other methods run frame by frame.
    """
    shot = stage.open_stage(input_path)
    prim = _find_mesh(shot, prim_path, None if Path(region).is_file() else region)
    mesh = UsdGeom.Mesh(prim)
    counts = np.asarray(mesh.GetFaceVertexCountsAttr().Get() or [], dtype=np.int64)
    indices = np.asarray(mesh.GetFaceVertexIndicesAttr().Get() or [], dtype=np.int64)
    if len(counts) == 0 or counts.sum() != len(indices):
        raise PaloozaError(f"{prim.GetPath()}: faceVertexCounts and faceVertexIndices disagree")
    faces = np.split(indices, np.cumsum(counts)[:-1])
    points = mesh.GetPointsAttr()
    times = points.GetTimeSamples() or [None]
    frames = [_points(points, t, prim) for t in times]
    n = len(frames[0])
    if any(len(p) != n for p in frames):
        raise PaloozaError(f"{prim.GetPath()}: the point count changes over time")
    weights = _region(prim, region, n, times[0])
    puller = Puller(frames[0], faces, weights, method=method, iterations=iterations)
    results = [puller(P) for P in track(frames, "pulling dents")]
    with layer.override_stage(input_path, output_path) as out:
        attr = UsdGeom.Mesh(out.OverridePrim(prim.GetPath())).CreatePointsAttr()
        for t, X in zip(times, results, strict=True):
            value = Vt.Vec3fArray.FromNumpy(X.astype(np.float32))
            attr.Set(value) if t is None else attr.Set(value, Usd.TimeCode(t))
    return n, int(np.count_nonzero(puller.patch.weights)), len(times)


def _points(attr, t, prim):
    value = attr.Get() if t is None else attr.Get(Usd.TimeCode(t))
    if value is None:
        raise PaloozaError(f"{prim.GetPath()} has no points")
    return np.asarray(value, dtype=np.float64)


def _find_mesh(shot, prim_path, primvar):
    if prim_path is not None:
        return stage.require_prim(shot, prim_path, UsdGeom.Mesh, "a UsdGeom.Mesh")
    meshes = [p for p in shot.Traverse() if p.IsA(UsdGeom.Mesh)]
    if primvar is not None:
        meshes = [p for p in meshes if UsdGeom.PrimvarsAPI(p).HasPrimvar(_primvar_name(primvar))]
    if len(meshes) != 1:
        what = f" with primvar {primvar}" if primvar else ""
        raise PaloozaError(f"found {len(meshes)} meshes{what}: name one with --prim")
    return meshes[0]


def _primvar_name(name):
    return name[len("primvars:"):] if name.startswith("primvars:") else name


def _region(prim, region, n, time):
    if Path(region).is_file():
        return meshio.read_region(region, n)
    primvar = UsdGeom.PrimvarsAPI(prim).GetPrimvar(_primvar_name(region))
    if not primvar:
        raise PaloozaError(f"{prim.GetPath()} has no primvar {region} and no such file exists")
    code = Usd.TimeCode.Default() if time is None else Usd.TimeCode(time)
    values = primvar.ComputeFlattened(code)
    if values is None or len(values) != n:
        raise PaloozaError(f"primvar {region} must hold one weight per point ({n} values, "
                           f"vertex interpolation; got {0 if values is None else len(values)})")
    return np.asarray(values, dtype=np.float64).reshape(n, -1)[:, 0]
