"""Writing results non-destructively: a new layer that sublayers the input shot.

The output layer holds only palooza's opinions (overs); opening it shows the shot with
the results applied, and the input file stays byte-for-byte the same. The file is
written to a temporary path and renamed, so a failure leaves nothing behind. No output
may overwrite a file the input depends on (its layer stack, references, payloads, value
clips and asset paths), and no non-finite value is ever authored.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Callable, Iterable, Iterator
from pathlib import Path
from typing import Any, TypeVar

import numpy as np
from numpy.typing import ArrayLike
from pxr import Gf, Sdf, Tf, Usd, UsdGeom, UsdUtils

from palooza.errors import PaloozaError
from palooza.geometry.quaternion import to_matrix
from palooza.io import progress
from palooza.io.atomic import atomic_path
from palooza.usd.stage import first_line, open_stage

R = TypeVar("R")
FilePath = str | os.PathLike[str]


def input_files(input_path: FilePath) -> list[Path]:
    """Every file the USD file at ``input_path`` depends on, itself first: its layer
    stack, references, payloads, value clips and asset-valued attributes, resolved."""
    try:
        layers, assets, _ = UsdUtils.ComputeAllDependencies(str(input_path))
    except Tf.ErrorException:
        return [Path(input_path)]
    found = [Path(input_path)]
    found += [Path(lay.realPath) for lay in layers if lay.realPath]
    return found + [Path(a) for a in assets]


@contextlib.contextmanager
def override_stage(input_path: FilePath, output_path: FilePath,
                   inputs: Iterable[FilePath | None] = (),
                   layer_data: dict[str, Any] | None = None) -> Iterator[Usd.Stage]:
    """Yield a stage whose root layer sublayers ``input_path``; save it to ``output_path``.

    The stage's edit target is that new root layer, so a stage-form job run on it
    authors only there. The sublayer is referenced relative to the output's folder so
    the pair can move together. The layer is composed and saved at a temporary path
    beside the output, then renamed; nothing is written if the body raises. The output
    may be none of the files the input depends on (:func:`input_files`) nor of
    ``inputs``, the other files the job reads. layer_data: a dict for the layer's
    ``customLayerData`` (the command line records where the layer came from there,
    :mod:`palooza.usd.provenance`).
    """
    source = open_stage(input_path).GetRootLayer()
    output_path = Path(output_path)
    if output_path.suffix not in (".usd", ".usda", ".usdc"):
        raise PaloozaError(f"{output_path}: output must end in .usda, .usdc or .usd")
    protected = [*input_files(input_path), *inputs]
    input_path = Path(input_path).resolve()
    with atomic_path(output_path, protected) as tmp:
        layer = Sdf.Layer.CreateNew(str(tmp))
        layer.subLayerPaths.append(os.path.relpath(input_path, tmp.resolve().parent))
        _copy_stage_metadata(source, layer)
        if layer_data:
            layer.customLayerData = layer_data
        yield Usd.Stage.Open(layer)
        try:
            saved = layer.Save()
        except Tf.ErrorException as exc:
            raise PaloozaError(f"{output_path}: could not write the layer "
                               f"({first_line(exc)})") from None
        if not saved:
            raise PaloozaError(f"{output_path}: could not write the layer")


def write_over(input_path: FilePath, output_path: FilePath, job: Callable[..., R], *args: Any,
               inputs: Iterable[FilePath | None] = (), layer_data: dict[str, Any] | None = None,
               **options: Any) -> R:
    """Run the stage-form ``job(stage, *args, **options)`` on a new layer over
    ``input_path`` and save it atomically to ``output_path``; returns the job's result.

    This is every job's path form: open, edit a new layer that sublayers the input,
    save (see :func:`override_stage`; ``inputs``: other files the job reads;
    ``layer_data``: the layer's ``customLayerData``).
    """
    with override_stage(input_path, output_path, inputs, layer_data) as out:
        return job(out, *args, **options)


def asset_path(shot_stage: Usd.Stage, path: FilePath) -> str:
    """How a layer authored through the stage's edit target should name the file
    ``path``: relative to that layer's folder, or absolute for an anonymous layer."""
    target = shot_stage.GetEditTarget().GetLayer()
    path = Path(path).resolve()
    if target.anonymous or not target.realPath:
        return path.as_posix()
    return Path(os.path.relpath(path, Path(target.realPath).resolve().parent)).as_posix()


def extend_end_time(shot_stage: Usd.Stage, end: float) -> None:
    """Make the stage's endTimeCode reach ``end`` where the shot authors a time range.

    Stage metadata lives on the root or session layer; it is authored only when the
    edit target is one of them, so a job editing another layer leaves the root alone.
    """
    target = shot_stage.GetEditTarget().GetLayer()
    if target not in (shot_stage.GetRootLayer(), shot_stage.GetSessionLayer()):
        return
    if shot_stage.HasAuthoredMetadata("endTimeCode") and shot_stage.GetEndTimeCode() < end:
        target.endTimeCode = float(end)


def _copy_stage_metadata(source: Sdf.Layer, layer: Sdf.Layer) -> None:
    """Root-layer metadata is not inherited from sublayers: carry the shot's over."""
    for key in ("upAxis", "metersPerUnit", "timeCodesPerSecond", "framesPerSecond",
                "startTimeCode", "endTimeCode", "defaultPrim"):
        if source.pseudoRoot.HasInfo(key):
            layer.pseudoRoot.SetInfo(key, source.pseudoRoot.GetInfo(key))


def require_finite(values: ArrayLike, prim: Usd.Prim, what: str, times: ArrayLike) -> None:
    """Bad input, before anything is authored, if ``values`` (one row per time) holds a
    NaN or infinity: palooza never writes a non-finite value."""
    times = np.asarray(times, dtype=float)
    rows = np.asarray(values, dtype=float).reshape(len(times), -1)
    bad = ~np.isfinite(rows).all(axis=1)
    if bad.any():
        t = times[int(np.argmax(bad))]
        raise PaloozaError(f"{prim.GetPath()}: the {what} computed at time {t:g} is not "
                           f"finite (is the input out of range?); nothing was written")


def set_samples(attr: Usd.Attribute, times: ArrayLike, values: ArrayLike) -> None:
    """Author ``values[i]`` on ``attr`` at ``times[i]``, all finite or none at all."""
    times = np.asarray(times, dtype=float)
    require_finite(values, attr.GetPrim(), attr.GetName(), times)
    for t, v in zip(times, np.asarray(values).tolist(), strict=True):
        attr.Set(v, Usd.TimeCode(float(t)))


def author_world_pose(prim: Usd.Prim, times: ArrayLike, positions: ArrayLike,
                      orientations: ArrayLike | None = None, parents: ArrayLike | None = None,
                      scale: ArrayLike | None = None, keep: Iterable[str] = (),
                      write: ArrayLike | None = None) -> None:
    """Override ``prim``'s transform so its world pose follows the given samples.

    positions: (N, 3) world origin per time; orientations: (N, 4) world (w, x, y, z)
    or None; parents: (N, 4, 4) parent-to-world matrices (USD row-vector convention),
    identity when None; scale: (3,) local scale kept on the prim, or None. Authors a
    translate op and, with orientations, an orient op (quatf), both time-sampled, and
    replaces the prim's xformOpOrder with them, followed by the ops in ``keep`` (the
    names of the animator's custom ops, which then compose inside the new pose). write:
    indices or a mask of the samples to author (None: all); the orientations' hemisphere
    is still chosen along every sample, so a partial write equals a full one there.
    """
    times = np.asarray(times, dtype=float)
    mask = None
    if write is not None:
        mask = np.zeros(len(times), dtype=bool)
        mask[np.asarray(write)] = True
    require_finite(positions, prim, "position", times)
    if orientations is not None:
        require_finite(orientations, prim, "orientation", times)
    xf = UsdGeom.Xformable(prim)
    n = len(times)
    world = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
    if orientations is not None:
        world[:, :3, :3] = np.swapaxes(to_matrix(orientations), 1, 2)
    world[:, 3, :3] = positions
    local = world if parents is None else world @ np.linalg.inv(np.asarray(parents, dtype=float))
    xf.ClearXformOpOrder()
    t_op = xf.AddTranslateOp(opSuffix="palooza")
    r_op = xf.AddOrientOp(opSuffix="palooza") if orientations is not None else None
    if scale is not None:
        xf.AddScaleOp(opSuffix="palooza").Set(Gf.Vec3f(*np.asarray(scale, dtype=float).tolist()))
    if keep:
        kept = [UsdGeom.XformOp(prim.GetAttribute(name)) for name in keep]
        xf.SetXformOpOrder(xf.GetOrderedXformOps() + kept)
    previous = None
    for i, t in enumerate(progress.bar(times, f"writing {prim.GetPath()}")):
        code = Usd.TimeCode(float(t))
        m = Gf.Matrix4d(local[i].tolist())
        authored = mask is None or mask[i]
        if authored:
            t_op.Set(Gf.Vec3d(*m.ExtractTranslation()), code)
        if r_op is not None:
            q = m.RemoveScaleShear().ExtractRotationQuat()
            # ExtractRotationQuat picks either sign; tools that interpolate the components
            # would spin the long way round, so each sample stays on its predecessor's side.
            if previous is not None and _quat_dot(q, previous) < 0.0:
                q = -q
            previous = q
            if authored:
                r_op.Set(Gf.Quatf(q), code)


def _quat_dot(a: Gf.Quatd, b: Gf.Quatd) -> float:
    return a.GetReal() * b.GetReal() + Gf.Dot(a.GetImaginary(), b.GetImaginary())
